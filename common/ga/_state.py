"""GA state: everything a run needs to continue, as exact JSON bytes."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["GAState", "ga_state_from_bytes", "ga_state_to_bytes"]

_FORMAT = "plumeforge.ga-state/1"


@dataclass(frozen=True)
class GAState:
    """Population after the last tell, its fitness, the pending vectors, the generator."""

    config: dict[str, Any]
    generation: int
    population: np.ndarray  # float64 [n, genes]
    fitness: np.ndarray  # float64 [n]
    pending: np.ndarray  # float64 [m, genes]
    rng_state: dict[str, Any]
    evaluations: int = 0


def _floats(a: np.ndarray) -> list[Any]:
    # JSON has no inf: a NaN fitness was told as inf; keep it as a string
    return [v if np.isfinite(v) else repr(float(v)) for v in a.astype(float).tolist()] \
        if a.ndim == 1 else [_floats(row) for row in a]


def _array(rows: list[Any], genes: int) -> np.ndarray:
    if not rows:
        return np.empty((0, genes))
    return np.array([[float(v) for v in r] for r in rows], dtype=np.float64)


def ga_state_to_bytes(state: GAState) -> bytes:
    """UTF-8 JSON; Python's float repr round-trips every float64 exactly."""
    return json.dumps({
        "format": _FORMAT, "config": state.config, "generation": state.generation,
        "population": _floats(state.population), "fitness": _floats(state.fitness),
        "pending": _floats(state.pending), "rng_state": state.rng_state,
        "evaluations": state.evaluations,
    }, sort_keys=True).encode()


def ga_state_from_bytes(data: bytes) -> GAState:
    """Inverse of :func:`ga_state_to_bytes`."""
    d = json.loads(data)
    if d.get("format") != _FORMAT:
        raise ValueError(f"not a GA state (format {d.get('format')!r}, expected {_FORMAT!r})")
    genes = len(d["config"]["genes"])
    return GAState(config=d["config"], generation=int(d["generation"]),
                   population=_array(d["population"], genes),
                   fitness=np.array([float(v) for v in d["fitness"]], dtype=np.float64),
                   pending=_array(d["pending"], genes), rng_state=d["rng_state"],
                   evaluations=int(d["evaluations"]))
