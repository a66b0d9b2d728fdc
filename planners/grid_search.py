"""Shortest ways over the free cells of a torus grid, compiled (numba).

On a map of T^n with 2n face neighbours glued across the faces, a shortest way in steps is a
shortest path in the paper's metric (`planners.grid_optimum`). The search is A* with the
torus L1 distance to the nearest sink as its heuristic: it never overestimates (each step
changes one cell index by one) and it is consistent, so each cell is settled at its shortest
distance, and the search stops when every sink is settled. Steps cost 1 and the heuristic
changes by at most 1 a step, so the open cells' priorities span three consecutive values:
three stacks, one per value modulo 3, serve as the priority queue (the newest first among
equals, which keeps the search going straight where nothing is in the way). In open space it
settles a band along the way instead of the whole diamond a breadth-first search covers.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["MAX_GUIDING_SINKS", "shortest_ways", "warm_up"]

#: With more sinks than this the heuristic (a minimum over the sinks) is left out: the search
#: is then breadth-first, every cell within the farthest sink's distance settled.
MAX_GUIDING_SINKS = 16


@numba.njit(cache=True, inline="always")
def _heuristic(coords: np.ndarray, shape: np.ndarray, targets: np.ndarray) -> int:
    """Return the torus L1 distance, in steps, from cell ``coords`` to the nearest target."""
    best = 1 << 62
    for t in range(targets.shape[0]):
        total = 0
        for k in range(len(shape)):
            d = abs(coords[k] - targets[t, k])
            total += min(d, shape[k] - d)
        best = min(best, total)
    return best if targets.shape[0] else 0


@numba.njit(cache=True)
def _shortest_ways(free: np.ndarray, shape: np.ndarray, source: int,
                   sinks: np.ndarray, guiding: np.ndarray) -> np.ndarray:
    size = free.size
    dims = len(shape)
    strides = np.ones(dims, dtype=np.int64)
    for k in range(dims - 2, -1, -1):
        strides[k] = strides[k + 1] * shape[k + 1]
    targets = np.empty((len(guiding), dims), dtype=np.int64)
    for t in range(len(guiding)):
        for k in range(dims):
            targets[t, k] = (guiding[t] // strides[k]) % shape[k]
    pred = np.full(size, -1, dtype=np.int64)
    steps = np.full(size, -1, dtype=np.int64)
    settled = np.zeros(size, dtype=np.bool_)
    is_sink = np.zeros(size, dtype=np.bool_)
    left = 0
    for s in sinks:
        if not is_sink[s]:
            is_sink[s] = True
            left += 1
    # The three stacks of open cells share one pool of entries, linked from the top of each
    # stack down. A cell is entered at most three times (its first way is at most two steps
    # longer than its shortest, by the heuristic's consistency), so 3 * size entries suffice.
    pool = np.empty(3 * size, dtype=np.int64)
    below = np.empty(3 * size, dtype=np.int64)
    top = np.full(3, -1, dtype=np.int64)
    used = 0
    coords = np.empty(dims, dtype=np.int64)
    for k in range(dims):
        coords[k] = (source // strides[k]) % shape[k]
    priority = _heuristic(coords, shape, targets)
    steps[source], pred[source] = 0, source
    pool[0], below[0], top[priority % 3], used = source, -1, 0, 1
    empty_in_a_row = 0
    while left > 0 and empty_in_a_row < 3:
        which = priority % 3
        if top[which] < 0:
            priority += 1
            empty_in_a_row += 1
            continue
        empty_in_a_row = 0
        entry = top[which]
        node, top[which] = pool[entry], below[entry]
        if settled[node]:
            continue  # an older entry of a cell settled from a shorter way
        settled[node] = True
        if is_sink[node]:
            left -= 1
        rest = node
        for k in range(dims):
            coords[k] = rest // strides[k]
            rest -= coords[k] * strides[k]
        for k in range(dims - 1, -1, -1):
            coordinate = coords[k]
            for step in (1, -1):
                moved = coordinate + step
                if moved == shape[k]:
                    moved = 0
                elif moved < 0:
                    moved = shape[k] - 1
                neighbour = node + (moved - coordinate) * strides[k]
                if not free[neighbour] or settled[neighbour]:
                    continue
                if 0 <= steps[neighbour] <= steps[node] + 1:
                    continue
                steps[neighbour] = steps[node] + 1
                pred[neighbour] = node
                coords[k] = moved
                f = (steps[neighbour] + _heuristic(coords, shape, targets)) % 3
                coords[k] = coordinate
                pool[used], below[used], top[f] = neighbour, top[f], used
                used += 1
    for cell in range(size):
        if not settled[cell]:
            pred[cell] = -1
    return pred


def shortest_ways(free: np.ndarray, source: int, sinks: np.ndarray) -> np.ndarray:
    """Return the predecessors on shortest ways from ``source`` over ``free`` cells.

    Parameters
    ----------
    free : ndarray of bool, shape (N,) * n
        The cells that may be entered; face neighbours are glued across the faces.
    source : int
        The start cell, as an index into ``free.ravel()``.
    sinks : ndarray of int
        Cells to reach (flat indices); the search stops when all are settled.

    Returns
    -------
    ndarray of int64, shape (N ** n,)
        ``pred[c]`` is the cell before ``c`` on a shortest way from ``source`` (``source``
        for itself) for every cell the search settled, every reachable sink among them; -1
        elsewhere.
    """
    flat = np.require(free, dtype=np.bool_, requirements=["C", "W"]).ravel()
    sinks = np.require(sinks, dtype=np.int64, requirements=["C", "W"])
    guiding = sinks if len(sinks) <= MAX_GUIDING_SINKS else sinks[:0].copy()
    return _shortest_ways(flat, np.array(free.shape, dtype=np.int64), int(source), sinks,
                          guiding)


def warm_up() -> None:
    """Compile the search, or load it from numba's cache, now (see `planners.warm_up`)."""
    shortest_ways(np.ones((2, 2), dtype=bool), 0, np.array([3]))
