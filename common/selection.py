"""Selection shared by the GP and GA engines: tournaments, elites, immigrants (minimising)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["check_room", "elite_indices", "immigrant_counts", "resolve_immigrants", "tournament"]


def tournament(fitness: npt.NDArray[np.float64], rng: np.random.Generator, n: int,
               size: int = 2) -> npt.NDArray[np.intp]:
    """Winners of ``n`` tournaments of ``size`` entrants drawn with replacement.

    Fitness is minimised; a tie goes to the entrant drawn first.
    """
    entrants = rng.integers(fitness.shape[0], size=(n, size))
    return entrants[np.arange(n), np.argmin(fitness[entrants], axis=1)]


def elite_indices(fitness: npt.NDArray[np.float64], k: int) -> npt.NDArray[np.intp]:
    """Indices of the ``k`` best (lowest) fitness values, best first, stable on ties."""
    return np.argsort(fitness, kind="stable")[:k]


def immigrant_counts(population_size: int, random_share: float = 0.07,
                     elitist_share: float = 0.03) -> tuple[int, int]:
    """Random and elitist immigrants per generation: 35 and 15 at population 500.

    The thesis gives them as 7 % and 3 % of the population (3.2.1.1, 4.2);
    other sizes scale by those shares, rounded half up.
    """
    def share(p: float) -> int:
        return int(np.floor(p * population_size + 0.5))

    return share(random_share), share(elitist_share)


def resolve_immigrants(population_size: int, random_immigrants: int | None,
                       elitist_immigrants: int | None) -> tuple[int, int]:
    """(random, elitist) immigrants: the given counts, else the thesis's shares."""
    r, e = immigrant_counts(population_size)
    return (r if random_immigrants is None else random_immigrants,
            e if elitist_immigrants is None else elitist_immigrants)


def check_room(population_size: int, elite_size: int, immigrants: tuple[int, int]) -> None:
    """ValueError unless variation still makes at least one offspring per generation."""
    n_rand, n_elit = immigrants
    if min(n_rand, n_elit) < 0 or population_size - elite_size - n_rand - n_elit < 1:
        raise ValueError(f"population_size {population_size} leaves no room for variation "
                         f"after elite {elite_size} and immigrants {n_rand}+{n_elit}")
