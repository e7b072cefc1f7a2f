"""The engine's whole state and its exact JSON / bytes form.

JSON (for an API): floats are written with Python's shortest round-trip repr
(non-finite ones as the strings "inf", "-inf", "nan") and the PCG64 state as
decimal strings, so a restored state continues bit-for-bit and the JSON stays
strict. Genomes are stored compactly: symbol ids plus the filled parameter
cells in node order (the primitive set says which columns each symbol fills).

Bytes (for a database blob, format 2): an uncompressed numpy ``.npz`` archive
holding the same content as flat arrays (every genome's size, all symbol ids
back to back, all filled parameter cells back to back, the fitness as
float64) and the rest as a JSON header. For 1,000 genomes of g1_stable_corner
it is written in ~1.7 ms and read in ~5 ms, against ~11 and ~33 for
compressed JSON, and is ~2.5x larger (~190 KB; a run keeps one, overwritten
each generation). Blobs of format 1, zlib-compressed JSON, are still read.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
import zlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from common.gp._genome import Genome, GenomeError, params_matrix
from common.gp._primitives import PrimitiveSet

__all__ = ["GPState", "state_from_bytes", "state_from_json", "state_to_bytes", "state_to_json"]

_FORMAT = "plumeforge.gp.state/1"  # the JSON form (and format-1 blobs)
_BLOB_FORMAT = "plumeforge.gp.state/2"
_ZIP_MAGIC = b"PK\x03\x04"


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
    return Genome(sym, params_matrix(pset, sym, d["p"]))


def _rng_out(state: dict[str, Any]) -> dict[str, Any]:
    return {k: (_rng_out(v) if isinstance(v, dict) else
                str(v) if isinstance(v, int) and not isinstance(v, bool) else v)
            for k, v in state.items()}


def _rng_in(state: dict[str, Any]) -> dict[str, Any]:
    return {k: (_rng_in(v) if isinstance(v, dict) else
                int(v) if isinstance(v, str) and k != "bit_generator" else v)
            for k, v in state.items()}


def _check_format(pset: PrimitiveSet, fmt: object, expected: str, pset_name: object) -> None:
    if fmt != expected:
        raise ValueError(f"not a GP state ({fmt!r}, expected {expected!r})")
    if pset_name != pset.name:
        raise ValueError(f"state is for primitive set {pset_name!r}, not {pset.name!r}")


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
    _check_format(pset, data.get("format"), _FORMAT, data.get("pset"))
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


def _pack(pset: PrimitiveSet, genomes: tuple[Genome, ...], name: str
          ) -> dict[str, npt.NDArray[Any]]:
    sizes = np.array([len(g) for g in genomes], dtype=np.int32)
    if not genomes:
        return {f"{name}_sizes": sizes, f"{name}_sym": np.zeros(0, np.int32),
                f"{name}_par": np.zeros(0)}
    sym = np.concatenate([g.sym for g in genomes])
    par = np.concatenate([g.par for g in genomes])
    n_symbols = pset.used_columns().shape[0]  # ids stored in the smallest dtype holding them
    return {f"{name}_sizes": sizes, f"{name}_sym": sym.astype(np.min_scalar_type(n_symbols)),
            f"{name}_par": par[pset.used_columns()[sym]]}


def _unpack(pset: PrimitiveSet, arrays: Any, name: str) -> tuple[Genome, ...]:
    sizes = arrays[f"{name}_sizes"].astype(np.int64)
    sym = arrays[f"{name}_sym"].astype(np.int32)
    if sizes.sum() != sym.size or (sizes < 1).any():
        raise ValueError(f"{name}: genome sizes add up to {int(sizes.sum())}, "
                         f"there are {sym.size} symbols")
    if not sizes.size:
        return ()
    try:  # all genomes at once: their nodes are back to back
        par = params_matrix(pset, sym, arrays[f"{name}_par"])
    except GenomeError as err:
        raise ValueError(f"{name}: {err}") from None
    bounds = np.cumsum(sizes)[:-1]
    return tuple(Genome(s, p) for s, p in zip(np.split(sym, bounds), np.split(par, bounds),
                                              strict=True))


def state_to_bytes(pset: PrimitiveSet, state: GPState) -> bytes:
    """The state as a database blob (format 2, see the module's docstring)."""
    header = {"format": _BLOB_FORMAT, "config": state.config, "pset": state.pset_name,
              "generation": state.generation, "rng_state": _rng_out(state.rng_state),
              "evaluations": state.evaluations, "mean_steps": state.mean_steps,
              "extra": state.extra}
    text = json.dumps(header, separators=(",", ":"), allow_nan=False).encode()
    arrays: dict[str, npt.NDArray[Any]] = {
        "header": np.frombuffer(text, dtype=np.uint8),
        "fitness": np.asarray(state.fitness, dtype=np.float64),
        **_pack(pset, state.population, "population"),
        **_pack(pset, state.pending, "pending")}
    buffer = io.BytesIO()
    np.savez(buffer, allow_pickle=False, **arrays)
    return buffer.getvalue()


def state_from_bytes(pset: PrimitiveSet, blob: bytes) -> GPState:
    """Inverse of :func:`state_to_bytes`; reads format-1 blobs (zlib JSON) too."""
    if not blob.startswith(_ZIP_MAGIC):
        return state_from_json(pset, json.loads(zlib.decompress(blob)))
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as arrays:
            header = json.loads(arrays["header"].tobytes())
            _check_format(pset, header.get("format"), _BLOB_FORMAT, header.get("pset"))
            fitness = arrays["fitness"].astype(np.float64)
            population = _unpack(pset, arrays, "population")
            pending = _unpack(pset, arrays, "pending")
    except KeyError as err:
        raise ValueError(f"GP state blob lacks {err}") from None
    except (OSError, EOFError, zipfile.BadZipFile) as err:
        raise ValueError(f"GP state blob is damaged: {err}") from None
    if fitness.shape != (len(population),):
        raise ValueError(f"{fitness.size} fitness values for {len(population)} genomes")
    return GPState(config=dict(header["config"]), pset_name=header["pset"],
                   generation=int(header["generation"]), population=population,
                   fitness=fitness, pending=pending, rng_state=_rng_in(header["rng_state"]),
                   evaluations=int(header["evaluations"]),
                   mean_steps=float(header["mean_steps"]), extra=dict(header["extra"]))
