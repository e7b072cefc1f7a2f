"""The engine's whole state and its exact JSON / bytes form.

Floats are written with Python's shortest round-trip repr (non-finite ones
as the strings "inf", "-inf", "nan") and the PCG64 state as decimal strings,
so a restored state continues bit-for-bit and the JSON stays strict.
Genomes are stored compactly: symbol ids plus the filled parameter cells in
node order (the primitive set says which columns each symbol fills).
"""

from __future__ import annotations

import json
import math
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from common.gp._genome import Genome
from common.gp._primitives import PrimitiveSet

__all__ = ["GPState", "state_from_bytes", "state_from_json", "state_to_bytes", "state_to_json"]

_FORMAT = "plumeforge.gp.state/1"


@dataclass(frozen=True, eq=False)
class GPState:
    """Population after ``generation`` tells, its fitness, and the genomes awaiting fitness.

    ``pending`` is what :meth:`GPEngine.ask` returns; ``rng_state`` is the
    numpy PCG64 state that the next :meth:`GPEngine.tell` continues from.
    ``mean_steps`` is the mean number of GSynGP steps per crossover in the
    breeding of ``pending`` (0 for SGP), thesis 3.2.2.3. ``extra`` is free-form
    JSON-ready metadata (e.g. a coordinator's run id) that ``tell`` carries forward.
    """

    config: dict[str, Any]
    pset_name: str
    generation: int
    population: tuple[Genome, ...]
    fitness: npt.NDArray[np.float64]
    pending: tuple[Genome, ...]
    rng_state: dict[str, Any]
    evaluations: int = 0
    mean_steps: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def best(self) -> tuple[Genome, float]:
        """Best genome of the current population and its fitness."""
        if not self.population:
            raise ValueError("no population yet: tell the fitness of the first ask")
        i = int(np.argmin(self.fitness))
        return self.population[i], float(self.fitness[i])

    def mean_size(self) -> float:
        """Mean number of nodes in the current population (the bloat measure)."""
        return float(np.mean([len(g) for g in self.population])) if self.population else 0.0


def _f(x: float) -> float | str:
    return x if math.isfinite(x) else str(x)


def _unf(x: float | str) -> float:
    return float(x)


def _genome_out(pset: PrimitiveSet, g: Genome) -> dict[str, Any]:
    # the used cells in row-major order; vectorised, as a state holds ~1000 genomes
    return {"s": g.sym.tolist(), "p": g.par[pset.used_columns()[g.sym]].tolist()}


def _genome_in(pset: PrimitiveSet, d: dict[str, Any]) -> Genome:
    sym = np.asarray(d["s"], dtype=np.int32)
    par = np.full((sym.shape[0], pset.n_columns), np.nan)
    mask = pset.used_columns()[sym]
    vals = np.asarray(d["p"], dtype=np.float64)
    if vals.shape != (int(mask.sum()),):
        raise ValueError(f"genome has {vals.size} parameter values, its symbols need "
                         f"{int(mask.sum())}")
    par[mask] = vals
    return Genome(sym, par)


def _rng_out(state: dict[str, Any]) -> dict[str, Any]:
    return {k: (_rng_out(v) if isinstance(v, dict) else
                str(v) if isinstance(v, int) and not isinstance(v, bool) else v)
            for k, v in state.items()}


def _rng_in(state: dict[str, Any]) -> dict[str, Any]:
    return {k: (_rng_in(v) if isinstance(v, dict) else
                int(v) if isinstance(v, str) and k != "bit_generator" else v)
            for k, v in state.items()}


def state_to_json(pset: PrimitiveSet, state: GPState) -> dict[str, Any]:
    """JSON-ready dict of the whole state."""
    return {
        "format": _FORMAT,
        "config": state.config,
        "pset": state.pset_name,
        "generation": state.generation,
        "population": [_genome_out(pset, g) for g in state.population],
        "fitness": [_f(float(x)) for x in state.fitness],
        "pending": [_genome_out(pset, g) for g in state.pending],
        "rng_state": _rng_out(state.rng_state),
        "evaluations": state.evaluations,
        "mean_steps": state.mean_steps,
        "extra": state.extra,
    }


def state_from_json(pset: PrimitiveSet, data: dict[str, Any]) -> GPState:
    """Inverse of :func:`state_to_json`; checks the format and the primitive set."""
    if data.get("format") != _FORMAT:
        raise ValueError(f"not a GP state ({data.get('format')!r}, expected {_FORMAT!r})")
    if data["pset"] != pset.name:
        raise ValueError(f"state is for primitive set {data['pset']!r}, not {pset.name!r}")
    return GPState(
        config=dict(data["config"]),
        pset_name=data["pset"],
        generation=int(data["generation"]),
        population=tuple(_genome_in(pset, g) for g in data["population"]),
        fitness=np.array([_unf(x) for x in data["fitness"]], dtype=np.float64),
        pending=tuple(_genome_in(pset, g) for g in data["pending"]),
        rng_state=_rng_in(data["rng_state"]),
        evaluations=int(data["evaluations"]),
        mean_steps=float(data["mean_steps"]),
        extra=dict(data.get("extra", {})),
    )


def state_to_bytes(pset: PrimitiveSet, state: GPState) -> bytes:
    """zlib-compressed JSON, for a database blob."""
    return zlib.compress(json.dumps(state_to_json(pset, state), separators=(",", ":"),
                                    allow_nan=False).encode())


def state_from_bytes(pset: PrimitiveSet, blob: bytes) -> GPState:
    """Inverse of :func:`state_to_bytes`."""
    return state_from_json(pset, json.loads(zlib.decompress(blob)))
