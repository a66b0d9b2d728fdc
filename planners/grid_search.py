"""Breadth-first search over the free cells of a torus grid, compiled (numba).

On a map of T^n with 2n face neighbours glued across the faces, a breadth-first search finds
shortest paths in the paper's metric (`planners.grid_optimum`). Compiled, it walks the grid
directly, with no graph built, and stops as soon as every sink is reached: at 512 x 512 about
a millisecond where building scipy's graph took about 15 ms.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["breadth_first", "warm_up"]


@numba.njit(cache=True)
def _breadth_first(free: np.ndarray, shape: np.ndarray, source: int,
                   sinks: np.ndarray) -> np.ndarray:
    size = free.size
    dims = len(shape)
    strides = np.ones(dims, dtype=np.int64)
    for k in range(dims - 2, -1, -1):
        strides[k] = strides[k + 1] * shape[k + 1]
    pred = np.full(size, -1, dtype=np.int64)
    queue = np.empty(size, dtype=np.int64)
    pred[source] = source
    queue[0] = source
    head, tail = 0, 1
    left = 0
    for s in sinks:
        if pred[s] < 0:
            left += 1
    while head < tail and left > 0:
        node = queue[head]
        head += 1
        for k in range(dims - 1, -1, -1):  # the last axis first, as the graph's steps were
            coordinate = (node // strides[k]) % shape[k]
            for step in (1, -1):
                moved = (coordinate + step) % shape[k]
                neighbour = node + (moved - coordinate) * strides[k]
                if free[neighbour] and pred[neighbour] < 0:
                    pred[neighbour] = node
                    queue[tail] = neighbour
                    tail += 1
                    for s in sinks:
                        if s == neighbour:
                            left -= 1
    return pred


def breadth_first(free: np.ndarray, source: int, sinks: np.ndarray) -> np.ndarray:
    """Return the predecessors of a breadth-first search from ``source`` over ``free`` cells.

    Parameters
    ----------
    free : ndarray of bool, shape (N,) * n
        The cells that may be entered; face neighbours are glued across the faces.
    source : int
        The start cell, as an index into ``free.ravel()``.
    sinks : ndarray of int
        Cells to reach (flat indices); the search stops when all are reached.

    Returns
    -------
    ndarray of int64, shape (N ** n,)
        ``pred[c]`` is the cell before ``c`` on a shortest way from ``source`` (``source``
        for itself), -1 for a cell the search did not reach.
    """
    flat = np.require(free, dtype=np.bool_, requirements=["C", "W"]).ravel()
    return _breadth_first(flat, np.array(free.shape, dtype=np.int64), int(source),
                          np.require(sinks, dtype=np.int64, requirements=["C", "W"]))


def warm_up() -> None:
    """Compile the search and the core's kernels, or load them from the cache, now.

    See `cspace_assist.core.kernels.warm_up`; `planners.plan` calls it once per process.
    """
    from cspace_assist.core import kernels

    kernels.warm_up()
    breadth_first(np.ones((2, 2), dtype=bool), 0, np.array([3]))
