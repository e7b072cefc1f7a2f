"""Engine parameters, defaulting to the thesis's Tables 3.1 and 4.2."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Literal

from common.selection import check_room, resolve_immigrants

__all__ = ["Algorithm", "GPConfig"]

Algorithm = Literal["sgp", "g1", "gr", "gh"]
_ALGORITHMS = ("sgp", "g1", "gr", "gh")


@dataclass(frozen=True)
class GPConfig:
    """Everything the evolutionary loop needs besides the primitive set and fitness.

    ``random_immigrants`` / ``elitist_immigrants`` default (None) to 7 % and
    3 % of the population: 35 and 15 at 500 (thesis 3.2.1.1).
    ``mutation`` picks the chapter-3 (50/50, σ = 10 % of the domain) or
    chapter-4 (25/75, σ = max(0.1, |v|/2)) node mutation.
    """

    algorithm: Algorithm = "g1"
    population_size: int = 500
    crossover_rate: float = 0.7
    mutation_rate: float = 0.3
    elite_size: int = 3
    tournament_size: int = 2
    init_min_depth: int = 2
    init_max_depth: int = 6
    max_depth: int = 17
    inner_node_bias: float = 0.9
    random_immigrants: int | None = None
    elitist_immigrants: int | None = None
    mutation: Literal["chapter3", "chapter4"] = "chapter4"

    def __post_init__(self) -> None:
        if self.algorithm not in _ALGORITHMS:
            raise ValueError(f"algorithm must be one of {_ALGORITHMS}, got {self.algorithm!r}")
        if self.mutation not in ("chapter3", "chapter4"):
            raise ValueError(f"mutation must be 'chapter3' or 'chapter4', got {self.mutation!r}")
        for name in ("crossover_rate", "mutation_rate", "inner_node_bias"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        if self.tournament_size < 1 or self.elite_size < 0:
            raise ValueError("tournament_size must be >= 1 and elite_size >= 0")
        if not 1 <= self.init_min_depth <= self.init_max_depth <= self.max_depth:
            raise ValueError("need 1 <= init_min_depth <= init_max_depth <= max_depth, got "
                             f"{self.init_min_depth}, {self.init_max_depth}, {self.max_depth}")
        check_room(self.population_size, self.elite_size, self.immigrants)

    @property
    def immigrants(self) -> tuple[int, int]:
        """(random, elitist) immigrants per generation."""
        return resolve_immigrants(self.population_size, self.random_immigrants,
                                  self.elitist_immigrants)

    @property
    def offspring_per_generation(self) -> int:
        """New genomes per generation: everything but the elite."""
        return self.population_size - self.elite_size

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-ready)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GPConfig:
        """Inverse of :meth:`to_dict`."""
        return cls(**data)
