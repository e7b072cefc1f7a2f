"""Numba kernel of the GSynGP crossover (thesis Algorithms 3.1–3.5; docs/gp.md,
"GSynGP as implemented").

One step makes a copy of A one operation closer to B, using the aligned
columns of :func:`align`:

* delete — drop one non-common function and one non-common terminal of A;
* insert — add one non-common function and one non-common terminal of B,
  each at its own column;
* replace-F / replace-T — drop a non-common symbol of A and add one of B of
  the same kind at B's column, merging their parameters (extended GSynGP).

An inserted B node sharing a column with a kept A node goes right after it.
Inserted symbols sit in B's order between the same LCS symbols, so the LCS
grows by the number inserted and D(O, B) ≤ D(A, B) − 1 after every step.
Pairs of an operation are tried in random order and the first that parses
into a valid tree (no missing or spare genes, depth within the limit) is
that operation's candidate; operations are tried in random order and the
first with a candidate wins — the same distribution as "pick one valid candidate at
random" among the operations (Algorithm 3.2 and the 25 % remark of 3.1),
without building the losers.

Randomness: numba's own generator, seeded once per call from a seed the
caller draws from its numpy Generator (ARCHITECTURE: explicit randomness).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

from common.gp._kernels import is_valid_tree
from common.gp._lcs import align, distance_from_alignment

__all__ = ["gsyngp_kernel", "merge_rows"]

IntArray = npt.NDArray[np.int32]
I64 = npt.NDArray[np.int64]
FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

_DELETE, _INSERT, _REPLACE_F, _REPLACE_T = 0, 1, 2, 3


@njit(cache=True)
def merge_rows(nd_row: FloatArray, ni_row: FloatArray, categorical: BoolArray,
               pick: int) -> FloatArray:
    """Parameters of the node replacing N_d by N_i (thesis 3.1, extended GSynGP;
    docs/gp.md, "GSynGP as implemented", item 6).

    Start from N_i's row (parameters only in N_d are dropped, only in N_i
    copied); shared numeric parameters take the mean; of the shared
    categorical ones, the ``pick``-th (k = 1) comes from N_d, the rest from N_i.
    """
    out = ni_row.copy()
    seen = 0
    for c in range(out.shape[0]):
        if np.isnan(nd_row[c]) or np.isnan(ni_row[c]):
            continue
        if categorical[c]:
            if seen == pick:
                out[c] = nd_row[c]
            seen += 1
        else:
            out[c] = 0.5 * (nd_row[c] + ni_row[c])
    return out


@njit(cache=True)
def _shared_categorical(nd_row: FloatArray, ni_row: FloatArray, categorical: BoolArray) -> int:
    n = 0
    for c in range(nd_row.shape[0]):
        if categorical[c] and not np.isnan(nd_row[c]) and not np.isnan(ni_row[c]):
            n += 1
    return n


@njit(cache=True)
def _emit(a_sym: IntArray, b_sym: IntArray, col_a: I64, col_b: I64, d1: int, d2: int,
          i1: int, i2: int, out: IntArray) -> int:
    """Write the offspring's symbols (A minus columns d1, d2 plus B at i1, i2) into out."""
    n = 0
    for k in range(col_a.shape[0]):
        if col_a[k] >= 0 and k != d1 and k != d2:
            out[n] = a_sym[col_a[k]]
            n += 1
        if k == i1 or k == i2:  # noqa: SIM109 - plain compares for numba
            out[n] = b_sym[col_b[k]]
            n += 1
    return n


@njit(cache=True)
def _first_valid(p_cols: I64, q_cols: I64, op: int, a_sym: IntArray, b_sym: IntArray,
                 col_a: I64, col_b: I64, arity: IntArray, max_depth: int, buf: IntArray) -> int:
    """Index (p * len(q) + q) of a random valid pair of the operation, or −1."""
    nq = q_cols.shape[0]
    slots = np.empty(buf.shape[0] + 1, dtype=np.int64)
    parent_depth = np.empty(buf.shape[0] + 1, dtype=np.int64)
    total = p_cols.shape[0] * nq
    order = np.arange(total)
    for t in range(total):
        r = t + np.random.randint(0, total - t)
        order[t], order[r] = order[r], order[t]
        p, q = p_cols[order[t] // nq], q_cols[order[t] % nq]
        if op == _DELETE:
            n = _emit(a_sym, b_sym, col_a, col_b, p, q, -1, -1, buf)
        elif op == _INSERT:
            n = _emit(a_sym, b_sym, col_a, col_b, -1, -1, p, q, buf)
        else:
            n = _emit(a_sym, b_sym, col_a, col_b, p, -1, q, -1, buf)
        if is_valid_tree(buf, n, arity, max_depth, slots, parent_depth):
            return order[t]
    return -1


@njit(cache=True)
def _build(a_sym: IntArray, a_par: FloatArray, b_sym: IntArray, b_par: FloatArray,
           col_a: I64, col_b: I64, d1: int, d2: int, i1: int, i2: int, merge: bool,
           categorical: BoolArray) -> tuple[IntArray, FloatArray]:
    """The offspring with parameters; a replace (``merge``) merges N_d = A[d1] into B[i1]."""
    n = a_sym.shape[0] - (d1 >= 0) - (d2 >= 0) + (i1 >= 0) + (i2 >= 0)
    sym = np.empty(n, dtype=np.int32)
    par = np.empty((n, a_par.shape[1]), dtype=np.float64)
    m = 0
    for k in range(col_a.shape[0]):
        if col_a[k] >= 0 and k != d1 and k != d2:
            sym[m] = a_sym[col_a[k]]
            par[m] = a_par[col_a[k]]
            m += 1
        if k == i1 or k == i2:  # noqa: SIM109 - plain compares for numba
            sym[m] = b_sym[col_b[k]]
            if merge:
                nd, ni = a_par[col_a[d1]], b_par[col_b[k]]
                n_cat = _shared_categorical(nd, ni, categorical)
                pick = np.random.randint(0, n_cat) if n_cat > 0 else 0
                par[m] = merge_rows(nd, ni, categorical, pick)
            else:
                par[m] = b_par[col_b[k]]
            m += 1
    return sym, par


@njit(cache=True)
def _marked(col: I64, common: BoolArray, syms: IntArray, arity: IntArray,
            functions: bool) -> I64:
    """Columns whose non-common symbol (of this side) is a function / a terminal."""
    out = np.empty(col.shape[0], dtype=np.int64)
    n = 0
    for k in range(col.shape[0]):
        if col[k] >= 0 and not common[k] and (arity[syms[col[k]]] > 0) == functions:
            out[n] = k
            n += 1
    return out[:n]


@njit(cache=True)
def _step(a_sym: IntArray, a_par: FloatArray, b_sym: IntArray, b_par: FloatArray,
          arity: IntArray, categorical: BoolArray, max_depth: int, col_a: I64, col_b: I64,
          common: BoolArray) -> tuple[bool, IntArray, FloatArray]:
    """One GSynGP operation; (False, A, A's params) when no candidate is valid."""
    fa = _marked(col_a, common, a_sym, arity, True)
    ta = _marked(col_a, common, a_sym, arity, False)
    fb = _marked(col_b, common, b_sym, arity, True)
    tb = _marked(col_b, common, b_sym, arity, False)
    buf = np.empty(a_sym.shape[0] + 2, dtype=np.int32)
    for op in np.random.permutation(4):
        if op == _DELETE:
            p_cols, q_cols = fa, ta
        elif op == _INSERT:
            p_cols, q_cols = fb, tb
        elif op == _REPLACE_F:
            p_cols, q_cols = fa, fb
        else:
            p_cols, q_cols = ta, tb
        idx = _first_valid(p_cols, q_cols, op, a_sym, b_sym, col_a, col_b, arity, max_depth,
                           buf)
        if idx < 0:
            continue
        p, q = p_cols[idx // q_cols.shape[0]], q_cols[idx % q_cols.shape[0]]
        if op == _DELETE:
            sym, par = _build(a_sym, a_par, b_sym, b_par, col_a, col_b, p, q, -1, -1,
                              False, categorical)
        elif op == _INSERT:
            sym, par = _build(a_sym, a_par, b_sym, b_par, col_a, col_b, -1, -1, p, q,
                              False, categorical)
        else:
            sym, par = _build(a_sym, a_par, b_sym, b_par, col_a, col_b, p, -1, q, -1,
                              True, categorical)
        return True, sym, par
    return False, a_sym.copy(), a_par.copy()


@njit(cache=True)
def gsyngp_kernel(a_sym: IntArray, a_par: FloatArray, b_sym: IntArray, b_par: FloatArray,
                  arity: IntArray, categorical: BoolArray, mode: int, max_steps: int,
                  max_depth: int, seed: int) -> tuple[IntArray, FloatArray, int, int]:
    """Iterated GSynGP crossover; returns (sym, par, steps taken, D(A, B)).

    ``mode``: 0 = G1 (one step), 1 = GR (round(U(0,1)·D/2) steps, at least
    1), 2 = GH (round(D/2), at least 1), 3 = exactly ``max_steps`` steps.
    Candidates deeper than ``max_depth`` are invalid (Table 3.1's limit of 17
    is common to both algorithms). Iteration stops early when the offspring
    reaches B or no step is valid.
    """
    np.random.seed(seed)
    col_a, col_b, common = align(a_sym, b_sym)
    d0 = distance_from_alignment(a_sym, b_sym, arity, col_a, col_b, common)
    if mode == 0:
        target = 1
    elif mode == 1:
        target = max(1, int(np.floor(np.random.random() * d0 / 2.0 + 0.5)))
    elif mode == 2:
        target = max(1, int(np.floor(d0 / 2.0 + 0.5)))
    else:
        target = max_steps
    sym, par = a_sym.copy(), a_par.copy()
    steps = 0
    d = d0
    while steps < target and d > 0:
        ok, sym2, par2 = _step(sym, par, b_sym, b_par, arity, categorical, max_depth,
                               col_a, col_b, common)
        if not ok:
            break
        sym, par = sym2, par2
        steps += 1
        col_a, col_b, common = align(sym, b_sym)
        d = distance_from_alignment(sym, b_sym, arity, col_a, col_b, common)
    return sym, par, steps, d0
