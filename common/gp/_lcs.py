"""LCS of two prefix strings, the aligned masks and the GSynGP distance (thesis 3.1).

Only main symbols take part: two nodes align when their symbols are equal,
whatever their parameters (the extended crossover merges those instead).
The alignment is a sequence of columns; each column holds an A node, a B
node, or both. Both-and-common is an LCS symbol; both-and-not-common is a
diagonal step of Algorithm 3.1 over two non-common symbols (the thesis's
``F_``/``T_`` markers in both masks); a lone A or B node faces a blank.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

__all__ = ["align", "distance_from_alignment", "lcs_table"]

IntArray = npt.NDArray[np.int32]
Int64Array = npt.NDArray[np.int64]


@njit(cache=True)
def lcs_table(a: IntArray, b: IntArray) -> IntArray:
    """C[i, j] = length of the LCS of a[:i] and b[:j] (classic O(nm) DP)."""
    n, m = a.shape[0], b.shape[0]
    c = np.zeros((n + 1, m + 1), dtype=np.int32)
    for i in range(1, n + 1):
        ai = a[i - 1]
        for j in range(1, m + 1):
            if ai == b[j - 1]:
                c[i, j] = c[i - 1, j - 1] + 1
            elif c[i - 1, j] >= c[i, j - 1]:
                c[i, j] = c[i - 1, j]
            else:
                c[i, j] = c[i, j - 1]
    return c


@njit(cache=True)
def align(a: IntArray, b: IntArray) -> tuple[Int64Array, Int64Array, npt.NDArray[np.bool_]]:
    """Walk the LCS matrix back into aligned columns, in Algorithm 3.1's order.

    Returns ``(col_a, col_b, common)``: the A and B node index of each column
    (−1 for a blank) and whether the column is an LCS symbol. Tests are made
    in the thesis's order: unmatched diagonal, A only, B only, match.
    """
    c = lcs_table(a, b)
    i, j = a.shape[0], b.shape[0]
    cap = i + j
    col_a = np.empty(cap, dtype=np.int64)
    col_b = np.empty(cap, dtype=np.int64)
    common = np.empty(cap, dtype=np.bool_)
    k = 0
    while i >= 1 or j >= 1:
        if i > 0 and j > 0 and c[i - 1, j - 1] == c[i, j]:
            col_a[k], col_b[k], common[k] = i - 1, j - 1, False
            i -= 1
            j -= 1
        elif i > 0 and c[i - 1, j] == c[i, j]:
            col_a[k], col_b[k], common[k] = i - 1, -1, False
            i -= 1
        elif j > 0 and c[i, j - 1] == c[i, j]:
            col_a[k], col_b[k], common[k] = -1, j - 1, False
            j -= 1
        else:  # c[i-1, j-1] == c[i, j] - 1: a[i-1] == b[j-1] is an LCS symbol
            col_a[k], col_b[k], common[k] = i - 1, j - 1, True
            i -= 1
            j -= 1
        k += 1
    return col_a[:k][::-1].copy(), col_b[:k][::-1].copy(), common[:k][::-1].copy()


@njit(cache=True)
def distance_from_alignment(a: IntArray, b: IntArray, arity: IntArray, col_a: Int64Array,
                            col_b: Int64Array, common: npt.NDArray[np.bool_]) -> int:
    """Equation 3.1: D = i + d + r_f + r_t (docs/gp.md, "GSynGP as implemented", 4-5).

    i = min(B_f, B_t), d = min(A_f, A_t), r_f = A_f − d, r_t = A_t − d, with
    A_f, A_t (B_f, B_t) the function and terminal symbols of A (B) outside
    the LCS. For binary trees this equals (|A| + |B|) / 2 − |LCS|.
    """
    af = at = bf = bt = 0
    for k in range(col_a.shape[0]):
        if common[k]:
            continue
        if col_a[k] >= 0:
            if arity[a[col_a[k]]] > 0:
                af += 1
            else:
                at += 1
        if col_b[k] >= 0:
            if arity[b[col_b[k]]] > 0:
                bf += 1
            else:
                bt += 1
    ins = min(bf, bt)
    dele = min(af, at)
    return ins + dele + (af - dele) + (at - dele)
