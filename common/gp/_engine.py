"""Ask/tell GP engine (SGP, G1, GR, GH) with no I/O inside.

``init(seed)`` builds the initial population as *pending* genomes; ``ask``
returns the pending genomes (pure: asking twice gives the same list);
``tell`` takes their fitness (minimised), applies survival and breeds the
next pending genomes. All randomness comes from the PCG64 state stored in
:class:`GPState`, so a coordinator that persists the state after every tell
and evaluates genomes anywhere gets the same run as an in-process loop.

One generation (thesis 3.2.1.1, 4.2; docs/gp.md, "The ask/tell engine"): the new population is the
``elite_size`` best of the old one plus ``population_size − elite_size`` new
genomes: 35 random immigrants (ramped half-and-half), 15 elitist immigrants
(mutated copies of the best), and the rest by two size-2 tournaments,
crossover with p = 0.7 (else a copy of the first parent) and mutation
(always for a copy, p = 0.3 after crossover). The immigrants thus take the
places of the worst offspring, and no evaluation is spent on offspring that
survival would throw away.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from common.gp._config import GPConfig
from common.gp._genome import Genome
from common.gp._gsyngp import gsyngp_crossover
from common.gp._init import ramped_half_and_half
from common.gp._mutation import node_mutation
from common.gp._primitives import PrimitiveSet
from common.gp._sgp import subtree_crossover
from common.gp._state import GPState
from common.selection import elite_indices, tournament

__all__ = ["GPEngine"]


class GPEngine:
    """Stateless operator bundle: a primitive set plus a :class:`GPConfig`."""

    def __init__(self, pset: PrimitiveSet, config: GPConfig) -> None:
        self.pset = pset
        self.config = config

    def init(self, seed: int) -> GPState:
        """State with the initial ramped half-and-half population pending."""
        rng = np.random.default_rng(seed)
        c = self.config
        pending = ramped_half_and_half(self.pset, rng, c.population_size,
                                       c.init_min_depth, c.init_max_depth)
        return GPState(config=c.to_dict(), pset_name=self.pset.name, generation=0,
                       population=(), fitness=np.empty(0), pending=tuple(pending),
                       rng_state=dict(rng.bit_generator.state))

    def ask(self, state: GPState) -> list[Genome]:
        """Genomes whose fitness the next :meth:`tell` expects, in that order."""
        self._check(state)
        return list(state.pending)

    def tell(self, state: GPState, fitness: Sequence[float] | npt.NDArray[np.float64]
             ) -> GPState:
        """New state: survival with the told fitness, then the next pending genomes."""
        self._check(state)
        f = np.asarray(fitness, dtype=np.float64)
        if f.shape != (len(state.pending),):
            raise ValueError(f"expected {len(state.pending)} fitness values, got {f.shape}")
        f = np.where(np.isnan(f), np.inf, f)  # NaN never wins a tournament
        if state.population:
            keep = elite_indices(state.fitness, self.config.elite_size)
            population = tuple(state.population[i] for i in keep) + state.pending
            fit = np.concatenate((state.fitness[keep], f))
        else:
            population, fit = state.pending, f
        rng = np.random.default_rng()
        rng.bit_generator.state = state.rng_state
        pending, mean_steps = self._breed(population, fit, rng)
        return GPState(config=state.config, pset_name=state.pset_name,
                       generation=state.generation + 1, population=population, fitness=fit,
                       pending=tuple(pending), rng_state=dict(rng.bit_generator.state),
                       evaluations=state.evaluations + f.shape[0], mean_steps=mean_steps,
                       extra=dict(state.extra))

    def _check(self, state: GPState) -> None:
        if state.config != self.config.to_dict() or state.pset_name != self.pset.name:
            raise ValueError("state was made by an engine with another config or primitive set")

    def _breed(self, population: tuple[Genome, ...], fitness: npt.NDArray[np.float64],
               rng: np.random.Generator) -> tuple[list[Genome], float]:
        c, pset = self.config, self.pset
        n_rand, n_elit = c.immigrants
        n_var = c.offspring_per_generation - n_rand - n_elit
        parents = tournament(fitness, rng, 2 * n_var, c.tournament_size).reshape(n_var, 2)
        cross = rng.random(n_var) < c.crossover_rate
        mutate = rng.random(n_var) < c.mutation_rate
        out: list[Genome] = []
        steps = 0
        for k in range(n_var):
            a, b = population[parents[k, 0]], population[parents[k, 1]]
            if cross[k]:
                if c.algorithm == "sgp":
                    child = subtree_crossover(pset, a, b, rng, c.max_depth, c.inner_node_bias)
                else:
                    res = gsyngp_crossover(pset, a, b, rng, c.algorithm, c.max_depth)
                    child, steps = res.child, steps + res.steps
                if mutate[k]:
                    child = node_mutation(pset, child, rng, c.mutation)
            else:
                child = node_mutation(pset, a, rng, c.mutation)
            out.append(child)
        out += ramped_half_and_half(pset, rng, n_rand, c.init_min_depth, c.init_max_depth)
        best = population[int(np.argmin(fitness))]
        out += [node_mutation(pset, best, rng, c.mutation) for _ in range(n_elit)]
        n_cross = int(cross.sum())
        return out, (steps / n_cross if n_cross and c.algorithm != "sgp" else 0.0)
