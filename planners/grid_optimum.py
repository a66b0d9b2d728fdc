"""The optimal reference: the shortest collision-free path on the C-space map of the torus T^n.

In the paper's metric (``sum_k |dtheta_k|``) moves between face-neighbouring cells are exact: a
diagonal move costs as much as its side moves, so a breadth-first search over the free cells
(2n neighbours, glued across the faces) finds a shortest path at the map's resolution. In the
Euclidean metric, Dijkstra's algorithm runs over all ``3^n - 1`` neighbours (a move across k
axes costs ``h sqrt k``), which overestimates a straight diagonal course by at most 8.2% in
2-D.

The path joins cell centres; the start and the target are linked to the nearest free cell
round their own. It is then certified with the segment check. A free cell centre does not prove
that the whole move to its neighbour is free, so a path that fails the check is planned again
on the map with the cells where it touches blocked (a virtual obstacle thinner than a cell
occupies no cell centre), up to ``max_repairs`` times; if that does not give a certified path,
every obstacle is grown by one cell, and then two, the start and the target being linked to the
nearest free cell within ``1 + growth`` cells (a configuration close to an obstacle would
otherwise be cut off by the growth). The growth used is reported as ``grown_cells``, the cells
blocked as ``blocked_cells``.
"""

from __future__ import annotations

import itertools
import time
from typing import Literal

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order, dijkstra

from cspace_assist.core.collision import CONTACT_MARGIN, clearance, segments_are_free
from cspace_assist.core.cspace_map import CSpaceMap, cell_centres, compute_cspace
from cspace_assist.core.scene import Scene, target_configs
from cspace_assist.core.torus import euclidean_length, path_length, short_difference, unwrap_path

from .result import PlanResult, finish

__all__ = ["certified_path_on_map", "corridor", "grow", "optimal", "shortest_path_on_map"]

Metric = Literal["l1", "euclidean"]


def _steps(dims: int, metric: Metric) -> list[tuple[tuple[int, ...], float]]:
    """Return each neighbour step stored once, with its length in cells.

    Face steps first, the last axis first (in 2-D: up, then right); for the Euclidean metric
    then every diagonal whose first non-zero component is positive (in 2-D: (1, 1), (1, -1)).
    """
    sides = [tuple(int(a == axis) for a in range(dims)) for axis in reversed(range(dims))]
    steps = [(s, 1.0) for s in sides]
    if metric == "euclidean":
        for s in itertools.product((1, 0, -1), repeat=dims):
            nonzero = [v for v in s if v]
            if len(nonzero) >= 2 and nonzero[0] > 0:
                steps.append((s, float(np.sqrt(len(nonzero)))))
    return steps


def grow(occupied: np.ndarray, cells: int) -> np.ndarray:
    """Return the map with every obstacle grown by ``cells`` cells (all neighbours), wrapped."""
    if cells == 0:
        return occupied
    padded = np.pad(occupied, cells, mode="wrap")
    structure = np.ones((3,) * occupied.ndim, bool)
    grown = ndimage.binary_dilation(padded, structure=structure, iterations=cells)
    return grown[(slice(cells, -cells),) * occupied.ndim]


def _graph(free: np.ndarray, metric: Metric) -> csr_matrix:
    """Return the neighbour graph of the free cells, nodes numbered in C order of the cells.

    Each edge is stored once (`_steps`); the searches treat the graph as undirected. Built
    directly in CSR form.
    """
    size = free.size
    index = np.arange(size).reshape(free.shape)
    steps = _steps(free.ndim, metric)
    flat = free.ravel()
    axes = tuple(range(free.ndim))
    neighbours = np.stack([np.roll(index, tuple(-v for v in s), axis=axes).ravel()
                           for s, _ in steps], axis=1)
    mask = flat[:, None] & flat[neighbours]
    weights = np.broadcast_to([w for _, w in steps], mask.shape)[mask]
    indptr = np.concatenate([[0], np.cumsum(mask.sum(axis=1))])
    return csr_matrix((weights, neighbours[mask], indptr), shape=(size, size))


def _entry_cell(cmap: CSpaceMap, free: np.ndarray, q: np.ndarray,
                radius: int = 1) -> int | None:
    """Return the free cell (node index) nearest to ``q`` within ``radius`` cells of its own."""
    n = cmap.resolution
    offsets = np.arange(-radius, radius + 1)
    axes = [(c + offsets) % n for c in cmap.cell_of(q)]
    near = free[np.ix_(*axes)]
    if not near.any():
        return None
    centres = cell_centres(n)
    found = np.nonzero(near)
    cells = np.stack([axis[k] for axis, k in zip(axes, found, strict=True)], axis=1)
    gaps = short_difference(q, centres[cells])
    best = cells[int(np.argmin(np.sqrt((gaps**2).sum(axis=1))))]
    return int(np.ravel_multi_index(tuple(best), free.shape))


def shortest_path_on_map(cmap: CSpaceMap, start: np.ndarray, target: np.ndarray, *,
                         free: np.ndarray | None = None, metric: Metric = "l1",
                         entry_radius: int = 1) -> np.ndarray | None:
    """Return the shortest path between two configurations over the free cells of a map.

    Parameters
    ----------
    cmap : CSpaceMap
    start, target : array_like, shape (n,)
        Configurations, radians; each is joined to the nearest free cell within
        ``entry_radius`` cells of its own (1: its 8 or 26 neighbours).
    free : ndarray of bool, shape (N,) * n, optional
        The cells the path may use; ``~cmap.occupied`` by default.
    metric : {"l1", "euclidean"}
    entry_radius : int

    Returns
    -------
    ndarray, shape (K, n) or None
        Unwrapped configurations from ``start`` to (a copy of) ``target``, not yet certified;
        None when no path joins them.
    """
    free = ~cmap.occupied if free is None else free
    start, target = np.asarray(start, dtype=float), np.asarray(target, dtype=float)
    source = _entry_cell(cmap, free, start, entry_radius)
    sink = _entry_cell(cmap, free, target, entry_radius)
    if source is None or sink is None:
        return None
    graph = _graph(free, metric)
    if metric == "l1":
        _, pred = breadth_first_order(graph, source, directed=False, return_predecessors=True)
    else:
        _, pred = dijkstra(graph, directed=False, indices=source, return_predecessors=True)
    if sink != source and pred[sink] < 0:
        return None
    nodes = [sink]
    while nodes[-1] != source:
        nodes.append(int(pred[nodes[-1]]))
    nodes = np.array(nodes[::-1])
    cells = cell_centres(cmap.resolution)[np.stack(np.unravel_index(nodes, free.shape), axis=1)]
    path = unwrap_path(np.concatenate([start[None], cells]))
    end = path[-1] + short_difference(path[-1], target)
    return _drop_collinear(np.concatenate([path, end[None]]))


def corridor(cmap: CSpaceMap, stroke: np.ndarray, width: int) -> np.ndarray:
    """Return the cells within ``width`` cells of a stroke, shape (N,) * n bool, on the torus.

    ``stroke`` (K, n) is a sketched path (unwrapped or not); its segments are sampled every
    half cell. A path inside the corridor keeps the stroke's way round the obstacles.
    """
    qs = np.asarray(stroke, dtype=float)
    h = cmap.cell_size
    pieces = [qs[:1]]
    for a, b in zip(qs[:-1], qs[1:], strict=True):
        d = short_difference(a, b)
        k = max(1, int(np.ceil(np.abs(d).max() / (h / 2))))
        pieces.append(a + np.linspace(0, 1, k + 1)[1:, None] * d)
    cells = cmap.cells_of(np.concatenate(pieces))
    mask = np.zeros_like(cmap.occupied)
    mask[tuple(cells.T)] = True
    return grow(mask, width)


def _drop_collinear(path: np.ndarray, max_segment: float = 1.0) -> np.ndarray:
    """Remove samples in the middle of straight runs; the path's course is unchanged.

    Runs are still broken every ``max_segment`` radians of arc length, so that consecutive
    samples stay well under pi apart, as an unwrapped path requires.
    """
    if len(path) < 3:
        return path
    step = np.diff(path, axis=0)
    length = np.linalg.norm(step, axis=1)
    unit = step / np.maximum(length[:, None], 1e-300)
    turn = np.abs(unit[1:] - unit[:-1]).max(axis=1) > 1e-9
    milestone = np.diff(np.floor(np.cumsum(length) / max_segment)) > 0
    keep = np.concatenate([[True], turn | milestone, [True]])
    return path[keep]


def _block_contacts(cmap: CSpaceMap, free: np.ndarray, starts: np.ndarray,
                    ends: np.ndarray) -> int:
    """Mark as not free the cells where motions that failed the certified check touch.

    Such a contact lies between cell centres (a virtual obstacle thinner than a cell, or a
    corner that a move between two free centres cuts). Each motion ``starts[k]`` to ``ends[k]``
    (shape (K, n)) is sampled every eighth of a cell; the cells of the samples in contact, or
    of the sample nearest to contact if none is, are blocked in ``free`` (changed in place).
    Returns how many cells were newly blocked.
    """
    step = cmap.cell_size / 8
    before = int(free.sum())
    for a, b in zip(starts, ends, strict=True):
        n = int(np.ceil(np.abs(b - a).max() / step)) + 1
        qs = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        c = clearance(cmap.scene, qs)
        touching = qs[c < CONTACT_MARGIN] if (c < CONTACT_MARGIN).any() else qs[[np.argmin(c)]]
        cells = cmap.cells_of(touching)
        free[tuple(cells.T)] = False
    return before - int(free.sum())


def certified_path_on_map(cmap: CSpaceMap, start: np.ndarray, target: np.ndarray, *,
                          within: np.ndarray | None = None, metric: Metric = "l1",
                          max_growth: int = 2,
                          max_repairs: int = 4) -> tuple[np.ndarray | None, str, dict]:
    """Return the shortest path on the map that passes the certified check, if one is found.

    Repairs, then growth, as the module docstring says.

    Parameters
    ----------
    cmap : CSpaceMap
    start, target : array_like, shape (n,)
        Configurations, radians.
    within : ndarray of bool, shape (N,) * n, optional
        The only cells the path may use besides being free (a corridor); all by default.
    metric : {"l1", "euclidean"}
    max_growth : int
        How many cells the obstacles may be grown by when a path fails the certified check.
    max_repairs : int
        How many times, at each growth, the cells where a path failed the check are blocked
        and the path planned again.

    Returns
    -------
    path : ndarray, shape (K, n), or None
        Unwrapped and certified; None without one.
    status : {"solved", "no_path", "failed"}
        ``"no_path"`` when the map itself (before any repair or growth) joins no path.
    details : dict
        ``grown_cells`` and ``blocked_cells`` (cells blocked by the last growth's repairs).
    """
    start, target = np.asarray(start, dtype=float), np.asarray(target, dtype=float)
    blocked = 0
    for grown in range(max_growth + 1):
        free, blocked = ~grow(cmap.occupied, grown), 0
        if within is not None:
            free &= within
        for _ in range(max_repairs + 1):
            path = shortest_path_on_map(cmap, start, target, free=free, metric=metric,
                                        entry_radius=1 + grown)
            details = {"grown_cells": grown, "blocked_cells": blocked}
            if path is None:
                return None, "no_path" if grown == 0 and blocked == 0 else "failed", details
            ok = segments_are_free(cmap.scene, path[:-1], path[1:])
            if ok.all():
                return path, "solved", details
            newly = _block_contacts(cmap, free, path[:-1][~ok], path[1:][~ok])
            if newly == 0:  # the same path again: grow instead
                break
            blocked += newly
    return None, "failed", {"grown_cells": max_growth, "blocked_cells": blocked}


def optimal(scene: Scene, *, resolution: int | None = None, metric: Metric = "l1",
            max_growth: int = 2, max_repairs: int = 4) -> PlanResult:
    """Plan the shortest path on the C-space map; see the module docstring.

    Parameters
    ----------
    scene : Scene
    resolution : int, optional
        Cells along each joint axis; the optimum is exact at this resolution. By default
        `cspace_assist.core.cspace_map.default_resolution` of the arm (512 for two links, 64 for
        three).
    metric : {"l1", "euclidean"}
        The paper's metric (breadth-first search) or the Euclidean one (Dijkstra, all
        neighbours).
    max_growth, max_repairs : int
        See `certified_path_on_map`.

    Returns
    -------
    PlanResult
        To the nearest of the target's configurations (both elbows of a target given as x,
        y). ``status`` ``"no_path"`` when start and target lie in different free components of
        the exact map; ``details`` gives ``resolution``, ``metric``, ``grown_cells`` and
        ``blocked_cells`` (cells blocked by repairs).
    """
    name = "optimal" if metric == "l1" else "optimal-euclidean"
    began = time.perf_counter()
    cmap = compute_cspace(scene, resolution)
    # To the nearest of the target's configurations (both elbows of a target given as x, y).
    found = [certified_path_on_map(cmap, scene.start.config, target, metric=metric,
                                   max_growth=max_growth, max_repairs=max_repairs)
             for target in target_configs(scene)]
    solved = [f for f in found if f[0] is not None]
    lengths = [(path_length(f[0]) if metric == "l1" else euclidean_length(f[0])) for f in solved]
    path, status, details = (solved[int(np.argmin(lengths))] if solved else
                             next((f for f in found if f[1] == "failed"), found[0]))
    return finish(scene, name, status, path, time.perf_counter() - began,
                  cmap.occupied.size, resolution=cmap.resolution, metric=metric, **details)
