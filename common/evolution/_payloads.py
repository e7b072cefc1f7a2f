"""Payloads: the JSON form of an individual, as jobs carry it and the store keeps it.

A tree is ``{"sym": [...], "params": [...]}`` (its symbol ids, and the values
of the parameter cells those symbols use); a GA vector is ``{"genes": [df,
r, tau]}``. Equal canonical JSON, equal individuals (:func:`payload_sha256`).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np

from common.gp import Genome, PrimitiveSet, params_matrix, validate

__all__ = ["genome_of_payload", "payload_of_genome", "payload_sha256"]


def payload_of_genome(genome: Genome) -> dict[str, Any]:
    """Compact JSON form: the symbol ids, and the values of the parameter cells the
    symbols use, row by row (a valid genome's non-NaN cells; the primitive set says
    which). 16 KB for a job of 64 trees, 3.5x less than a matrix with nulls, and 10x
    faster to decode (docs/measurements/service-log.md)."""
    return {"sym": genome.sym.tolist(), "params": genome.par[~np.isnan(genome.par)].tolist()}


def genome_of_payload(pset: PrimitiveSet, payload: dict[str, Any]) -> Genome:
    """Inverse of :func:`payload_of_genome`; raises GenomeError/ValueError when malformed.

    Also reads the older form ``{"sym": [...], "par": [[...]]}`` (one row per node,
    None for a cell it does not use), which databases written before still hold.
    """
    sym = np.asarray(payload["sym"], dtype=np.int32)
    if "params" not in payload:
        cells = np.array(payload["par"], dtype=object).reshape(len(sym), pset.n_columns)
        cells[cells == None] = np.nan  # noqa: E711 - elementwise test on an object array
        genome = Genome(sym, cells.astype(np.float64))
    else:
        genome = Genome(sym, params_matrix(pset, sym, payload["params"]))
    validate(pset, genome)
    return genome


def payload_sha256(payload: dict[str, Any]) -> str:
    """Hash of a payload's canonical JSON: equal hashes, equal individuals."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
