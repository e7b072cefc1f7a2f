"""Ask/tell GA over bounded real vectors (EI and IDB, thesis 4.3.1), no I/O inside.

Same contract as the GP engine: ``init(seed)`` makes the initial population
pending; ``ask`` returns the pending vectors (pure); ``tell`` takes their
fitness (minimised), keeps the `elite_size` best of the old population plus
all the new vectors, and breeds the next pending ones. All randomness comes
from the PCG64 state in :class:`GAState`.

- Initial population: a Latin hypercube over the bounds (scipy.stats.qmc),
  so every gene's domain is covered in `population_size` equal strata.
- Variation: size-2 tournaments pick two parents; with p = crossover_rate
  the child is the arithmetic mix α·a + (1 − α)·b (α = 0.5), else a copy
  of a; each gene then mutates with p = 1 % by N(0, (width/10)²).
- Immigrants replace the last offspring: random ones uniform over the
  bounds, elitist ones copies of the best with ≥ 1 gene mutated (a copy
  with 1 %-per-gene mutation alone would nearly always be the best itself).
- Bounds: a gene leaving its domain is clipped back onto it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from scipy.stats import qmc

from common.ga._config import GAConfig
from common.ga._state import GAState
from common.selection import elite_indices, tournament

__all__ = ["GAEngine"]


class GAEngine:
    """Stateless operator bundle around a :class:`GAConfig`."""

    def __init__(self, config: GAConfig) -> None:
        self.config = config
        self.lo = np.array([b[0] for b in config.bounds])
        self.hi = np.array([b[1] for b in config.bounds])

    def init(self, seed: int) -> GAState:
        """State with the Latin-hypercube initial population pending."""
        rng = np.random.default_rng(seed)
        c = self.config
        unit = qmc.LatinHypercube(d=len(c.genes), rng=rng).random(c.population_size)
        pending = qmc.scale(unit, self.lo, self.hi)
        return GAState(config=c.to_dict(), generation=0, population=np.empty((0, len(c.genes))),
                       fitness=np.empty(0), pending=pending,
                       rng_state=dict(rng.bit_generator.state))

    def ask(self, state: GAState) -> npt.NDArray[np.float64]:
        """Vectors [n, genes] whose fitness the next :meth:`tell` expects, in that order."""
        self._check(state)
        return state.pending.copy()

    def tell(self, state: GAState, fitness: Sequence[float] | npt.NDArray[np.float64]
             ) -> GAState:
        """New state: survival with the told fitness, then the next pending vectors."""
        self._check(state)
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (state.pending.shape[0],):
            raise ValueError(f"expected {state.pending.shape[0]} fitness values, got {f.shape}")
        f = np.where(np.isnan(f), np.inf, f)  # NaN never wins a tournament
        if state.population.shape[0]:
            keep = elite_indices(state.fitness, self.config.elite_size)
            population = np.concatenate((state.population[keep], state.pending))
            fit = np.concatenate((state.fitness[keep], f))
        else:
            population, fit = state.pending.copy(), f
        rng = np.random.default_rng()
        rng.bit_generator.state = state.rng_state
        pending = self._breed(population, fit, rng)
        return GAState(config=state.config, generation=state.generation + 1,
                       population=population, fitness=fit, pending=pending,
                       rng_state=dict(rng.bit_generator.state),
                       evaluations=state.evaluations + f.shape[0])

    def _check(self, state: GAState) -> None:
        if state.config != self.config.to_dict():
            raise ValueError("state was made by an engine with another config")

    def _mutate(self, x: npt.NDArray[np.float64], rng: np.random.Generator,
                force_one: bool) -> npt.NDArray[np.float64]:
        c = self.config
        mask = rng.random(x.shape) < c.mutation_rate
        if force_one:
            rows = np.flatnonzero(~mask.any(axis=1))
            mask[rows, rng.integers(x.shape[1], size=rows.size)] = True
        sigma = c.sigma_fraction * (self.hi - self.lo)
        noise = rng.normal(0.0, 1.0, x.shape) * sigma
        return np.clip(np.where(mask, x + noise, x), self.lo, self.hi)

    def _breed(self, population: npt.NDArray[np.float64], fitness: npt.NDArray[np.float64],
               rng: np.random.Generator) -> npt.NDArray[np.float64]:
        c = self.config
        n_rand, n_elit = c.immigrants
        n_var = c.population_size - c.elite_size - n_rand - n_elit
        parents = tournament(fitness, rng, 2 * n_var, c.tournament_size).reshape(n_var, 2)
        cross = rng.random(n_var) < c.crossover_rate
        a, b = population[parents[:, 0]], population[parents[:, 1]]
        children = np.where(cross[:, None], c.alpha * a + (1.0 - c.alpha) * b, a)
        children = self._mutate(children, rng, force_one=False)
        randoms = self.lo + rng.random((n_rand, len(c.genes))) * (self.hi - self.lo)
        best = np.repeat(population[int(np.argmin(fitness))][None, :], n_elit, axis=0)
        return np.concatenate((children, randoms, self._mutate(best, rng, force_one=True)))
