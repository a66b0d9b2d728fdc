"""Shortest ways over the free cells of a torus grid, compiled (numba).

Two searches: `shortest_ways` over cells (the optimum's way), and `edge_distances`, a
breadth-first search over the grid's corners joined by the edges that lie in the free space
(the optimum's lower bound).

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

__all__ = ["MAX_GUIDING_SINKS", "edge_distances", "shortest_ways", "warm_up"]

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
def _shortest_ways(free: np.ndarray, shape: np.ndarray, source: int, sinks: np.ndarray,
                   guiding: np.ndarray, before: np.ndarray, reached: np.ndarray,
                   state: np.ndarray, pool: np.ndarray,
                   below: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dims = len(shape)
    strides = np.ones(dims, dtype=np.int64)
    for k in range(dims - 2, -1, -1):
        strides[k] = strides[k + 1] * shape[k + 1]
    targets = np.empty((len(guiding), dims), dtype=np.int64)
    for t in range(len(guiding)):
        for k in range(dims):
            targets[t, k] = (guiding[t] // strides[k]) % shape[k]
    # before: the cell before, + 1; reached: steps from the source, + 1 (int32: a map has at
    # most 16384^2 = 2^28 cells); state: 1 a sink not settled, 2 settled; all zero at first
    # (0: none). pool and below: the stacks' entries.
    left = 0
    for s in sinks:
        if state[s] == 0:
            state[s] = 1
            left += 1
    # The three stacks of open cells share one pool of entries, linked from the top of each
    # stack down.
    top = np.full(3, -1, dtype=np.int64)
    used = 0
    coords = np.empty(dims, dtype=np.int64)
    for k in range(dims):
        coords[k] = (source // strides[k]) % shape[k]
    priority = _heuristic(coords, shape, targets)
    reached[source], before[source] = 1, source + 1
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
        if state[node] == 2:
            continue  # an older entry of a cell settled from a shorter way
        if state[node] == 1:
            left -= 1
        state[node] = 2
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
                if not free[neighbour] or state[neighbour] == 2:
                    continue
                if 0 < reached[neighbour] <= reached[node] + 1:
                    continue
                reached[neighbour] = reached[node] + 1
                before[neighbour] = node + 1
                coords[k] = moved
                f = (reached[neighbour] - 1 + _heuristic(coords, shape, targets)) % 3
                coords[k] = coordinate
                pool[used], below[used], top[f] = neighbour, top[f], used
                used += 1
    # Each sink's way, source first, one after the other; none for a sink not settled. Then
    # the work arrays are left as they were given, all zero (only entered cells and sinks were
    # written), so that the next search may take them again.
    offsets = np.zeros(len(sinks) + 1, dtype=np.int64)
    for i in range(len(sinks)):
        offsets[i + 1] = offsets[i] + (reached[sinks[i]] if state[sinks[i]] == 2 else 0)
    ways = np.empty(offsets[-1], dtype=np.int64)
    for i in range(len(sinks)):
        cell = sinks[i]
        for j in range(offsets[i + 1] - 1, offsets[i] - 1, -1):
            ways[j] = cell
            cell = np.int64(before[cell]) - 1
    for entry in range(used):
        cell = pool[entry]
        before[cell], reached[cell], state[cell] = 0, 0, 0
    for s in sinks:
        state[s] = 0
    return ways, offsets


def shortest_ways(free: np.ndarray, source: int, sinks: np.ndarray) -> list[np.ndarray]:
    """Return a shortest way from ``source`` over ``free`` cells to each of ``sinks``.

    Parameters
    ----------
    free : ndarray of bool, shape (N,) * n
        The cells that may be entered; face neighbours are glued across the faces.
    source : int
        The start cell, as an index into ``free.ravel()``.
    sinks : ndarray of int, shape (K,)
        Cells to reach (flat indices); the search stops when all are settled.

    Returns
    -------
    list of K ndarrays of int64
        The cells of each sink's way (flat indices), ``source`` first and the sink last, each
        a face neighbour of the one before; empty for a sink that cannot be reached. The
        search costs what it settles, not the map's size.
    """
    flat = np.require(free, dtype=np.bool_, requirements=["C", "W"]).ravel()
    sinks = np.require(sinks, dtype=np.int64, requirements=["C", "W"])
    guiding = sinks if len(sinks) <= MAX_GUIDING_SINKS else sinks[:0].copy()
    ways, offsets = _shortest_ways(flat, np.array(free.shape, dtype=np.int64), int(source),
                                   sinks, guiding, *_work_arrays(flat.size))
    return [ways[offsets[i]:offsets[i + 1]] for i in range(len(sinks))]


#: `edge_distances` searches from this many sources at once: one bit of a word each.
_SOURCES_AT_ONCE = 16


@numba.njit(cache=True)
def _edge_distances(edges: np.ndarray, shape: np.ndarray, sources: np.ndarray,
                    sinks: np.ndarray, reached: np.ndarray, fresh: np.ndarray,
                    arrived: np.ndarray, level: np.ndarray, after: np.ndarray) -> np.ndarray:
    # A breadth-first search from up to 16 sources at once, level by level, source i being
    # bit i of a corner's words: reached (the sources that have reached it), fresh (those
    # that reached it at this level), arrived (at the next). level / after: the corners of
    # this level and the next (room for every corner). All words zero on entry. Sources a
    # few edges apart (a cell's corners) reach most corners within a few levels of each
    # other, so a corner is taken a few times, not once a source.
    dims = len(shape)
    strides = np.ones(dims, dtype=np.int64)
    for k in range(dims - 2, -1, -1):
        strides[k] = strides[k + 1] * shape[k + 1]
    out = np.full((len(sources), len(sinks)), -1, dtype=np.int64)
    sink = np.zeros(len(reached), dtype=np.bool_)
    for j in range(len(sinks)):
        sink[sinks[j]] = True
    for first in range(0, len(sources), _SOURCES_AT_ONCE):
        count = min(_SOURCES_AT_ONCE, len(sources) - first)
        left = count * len(sinks)
        here = 0
        for i in range(count):
            node = sources[first + i]
            if reached[node] == 0:
                level[here] = node
                here += 1
            reached[node] |= np.uint16(1 << i)
            fresh[node] |= np.uint16(1 << i)
        steps = 0
        while here > 0 and left > 0:
            for e in range(here):  # the sinks this level reaches
                node = level[e]
                if sink[node]:
                    for j in range(len(sinks)):
                        if sinks[j] == node:
                            for i in range(count):
                                if fresh[node] >> i & 1 and out[first + i, j] < 0:
                                    out[first + i, j] = steps
                                    left -= 1
            there = 0
            for e in range(here):
                node = level[e]
                bits = fresh[node]
                fresh[node] = 0
                for k in range(dims):
                    coordinate = (node // strides[k]) % shape[k]
                    up = node + strides[k] if coordinate + 1 < shape[k] else (
                        node - coordinate * strides[k])
                    down = node - strides[k] if coordinate > 0 else (
                        node + (shape[k] - 1) * strides[k])
                    # The edge from a corner to the next along axis k is edges[k, corner].
                    # (Up and down written out: an inlined helper made the search four
                    # times slower.)
                    if edges[k, node]:
                        new = bits & ~reached[up]
                        if new:
                            reached[up] |= new
                            if arrived[up] == 0:
                                after[there] = up
                                there += 1
                            arrived[up] |= new
                    if edges[k, down]:
                        new = bits & ~reached[down]
                        if new:
                            reached[down] |= new
                            if arrived[down] == 0:
                                after[there] = down
                                there += 1
                            arrived[down] |= new
            for e in range(there):  # the next level's words become this level's
                node = after[e]
                fresh[node] = arrived[node]
                arrived[node] = 0
                level[e] = node
            here = there
            steps += 1
        if first + count < len(sources):  # words zero again for the next sources
            reached[:] = 0
            fresh[:] = 0
    return out


def edge_distances(edges: np.ndarray, sources: np.ndarray, sinks: np.ndarray) -> np.ndarray:
    """Return the fewest edges from each source corner to each sink corner of a torus grid.

    Parameters
    ----------
    edges : ndarray of bool, shape (n,) + (N,) * n
        ``edges[k]`` marks, at each corner, whether the edge from it to the next corner along
        axis k may be walked (glued across the faces); the edges are undirected.
    sources, sinks : ndarray of int, shape (S,) and (K,)
        Corners as flat indices into ``edges[k].ravel()``.

    Returns
    -------
    ndarray of int64, shape (S, K)
        The distances in edges; -1 where a sink cannot be reached. Each search stops when it
        has reached every sink, so it costs what it settles.

    Examples
    --------
    >>> ring = np.ones((2, 4, 4), dtype=bool)  # every edge of a 4 x 4 torus
    >>> edge_distances(ring, np.array([0]), np.array([0, 5, 10])).tolist()
    [[0, 2, 4]]
    """
    dims = edges.shape[0]
    flat = np.require(edges.reshape(dims, -1), dtype=np.bool_, requirements=["C"])
    size = flat.shape[1]  # the work arrays: 15 bytes a corner
    words = [np.zeros(size, dtype=np.uint16) for _ in range(3)]
    return _edge_distances(flat, np.array(edges.shape[1:], dtype=np.int64),
                           np.require(sources, dtype=np.int64), np.require(sinks, dtype=np.int64),
                           *words, np.empty(size, dtype=np.int32), np.empty(size, dtype=np.int32))


#: Maps of at most this many cells keep their search's work arrays between searches (about
#: 9 bytes a cell, and the stacks' entries as far as they were ever used).
CACHED_CELLS = 1 << 22
_work: dict[int, tuple[np.ndarray, ...]] = {}


def _work_arrays(size: int) -> tuple[np.ndarray, ...]:
    """Return zeroed work arrays for a search over ``size`` cells (the last size's are kept).

    Numpy's zeros come from the system as zero pages when first touched, and the search
    leaves them zero again, so that a search costs what it settles, not the map's size,
    and a map searched again pays no page faults. A cell is entered at most three times
    (its first way is at most two steps longer than its shortest, by the heuristic's
    consistency): 3 * size stack entries.
    """
    arrays = _work.get(size)
    if arrays is None:
        arrays = (np.zeros(size, dtype=np.int32), np.zeros(size, dtype=np.int32),
                  np.zeros(size, dtype=np.int8), np.empty(3 * size, dtype=np.int64),
                  np.empty(3 * size, dtype=np.int64))
        _work.clear()
        if size <= CACHED_CELLS:
            _work[size] = arrays
    return arrays


def warm_up() -> None:
    """Compile the search, or load it from numba's cache, now (see `planners.warm_up`)."""
    shortest_ways(np.ones((2, 2), dtype=bool), 0, np.array([3]))
    edge_distances(np.ones((2, 2, 2), dtype=bool), np.array([0]), np.array([3]))
