"""Numba kernels on prefix strings: validity, subtree extents, depths and heights.

A prefix string of symbol ids is a valid tree when the running count of open
argument slots (start 1, each node adds ``arity − 1``) stays positive until
the last node and ends at exactly 0 — no missing and no spare genes, the
check GSynGP applies to every candidate (thesis 3.1).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from numba import njit

__all__ = [
    "is_valid_prefix",
    "is_valid_tree",
    "node_depths",
    "subtree_ends",
    "subtree_heights",
]

IntArray = npt.NDArray[np.int32]


@njit(cache=True)
def is_valid_prefix(sym: IntArray, arity: IntArray) -> bool:
    """True when ``sym`` parses into exactly one tree."""
    need = 1
    for i in range(sym.shape[0]):
        if need <= 0:
            return False
        need += arity[sym[i]] - 1
    return sym.shape[0] > 0 and need == 0


@njit(cache=True)
def is_valid_tree(sym: IntArray, n: int, arity: IntArray, max_depth: int,
                  slots: npt.NDArray[np.int64], parent_depth: npt.NDArray[np.int64]) -> bool:
    """True when ``sym[:n]`` parses into one tree of depth ≤ ``max_depth``.

    ``slots`` and ``parent_depth`` are scratch arrays of length ≥ n + 1, passed
    in so the GSynGP candidate loop allocates them once.
    """
    need = 1
    top = 0
    for i in range(n):
        if need <= 0:
            return False
        if top == 0:
            d = 0
        else:
            d = parent_depth[top - 1] + 1
            slots[top - 1] -= 1
            if slots[top - 1] == 0:
                top -= 1
        if d > max_depth:
            return False
        a = arity[sym[i]]
        if a > 0:
            slots[top] = a
            parent_depth[top] = d
            top += 1
        need += a - 1
    return n > 0 and need == 0


@njit(cache=True)
def subtree_ends(sym: IntArray, arity: IntArray) -> npt.NDArray[np.int64]:
    """``ends[i]``: one past the last node of the subtree rooted at node ``i``."""
    n = sym.shape[0]
    ends = np.empty(n, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    top = 0
    for i in range(n - 1, -1, -1):
        a = arity[sym[i]]
        if a == 0:
            ends[i] = i + 1
        else:
            last = i
            for _ in range(a):
                top -= 1
                last = stack[top]
            ends[i] = ends[last]
        stack[top] = i
        top += 1
    return ends


@njit(cache=True)
def node_depths(sym: IntArray, arity: IntArray) -> npt.NDArray[np.int64]:
    """Depth of every node; the root has depth 0 (Koza's convention, limit 17)."""
    n = sym.shape[0]
    depth = np.empty(n, dtype=np.int64)
    slots = np.empty(n + 1, dtype=np.int64)  # open child slots per stacked parent
    parent_depth = np.empty(n + 1, dtype=np.int64)
    top = 0
    for i in range(n):
        if top == 0:
            depth[i] = 0
        else:
            depth[i] = parent_depth[top - 1] + 1
            slots[top - 1] -= 1
            if slots[top - 1] == 0:
                top -= 1
        a = arity[sym[i]]
        if a > 0:
            slots[top] = a
            parent_depth[top] = depth[i]
            top += 1
    return depth


@njit(cache=True)
def subtree_heights(sym: IntArray, arity: IntArray) -> npt.NDArray[np.int64]:
    """Height of the subtree rooted at every node (a leaf has height 0)."""
    n = sym.shape[0]
    height = np.empty(n, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    top = 0
    for i in range(n - 1, -1, -1):
        a = arity[sym[i]]
        h = 0
        for _ in range(a):
            top -= 1
            if height[stack[top]] + 1 > h:
                h = height[stack[top]] + 1
        height[i] = h
        stack[top] = i
        top += 1
    return height
