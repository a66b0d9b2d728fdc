"""The optimal reference: the shortest collision-free path on the C-space map of the torus T^n.

In the paper's metric (``sum_k |dtheta_k|``) moves between face-neighbouring cells are exact: a
diagonal move costs as much as its side moves, so a shortest way in steps over the free cells
(2n neighbours, glued across the faces; `planners.grid_search`, A*) is a shortest path at the
map's resolution. In the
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
import math
import time
from typing import Literal

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from cspace_assist.core.collision import CONTACT_MARGIN, clearance, segments_are_free
from cspace_assist.core.cspace_map import CSpaceMap, cell_centres, compute_cspace
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene import REACH_TOLERANCE, Scene, target_configs
from cspace_assist.core.torus import (
    euclidean_length,
    path_length,
    short_difference,
    subdivide,
    torus_distance,
    unwrap_path,
    wrap,
)

from .grid_search import edge_distances, shortest_ways
from .result import PlanResult, finish

__all__ = ["PEAK_BYTES_PER_CELL", "STAGE_S_PER_CELL", "certified_path_on_map", "corridor",
           "grow", "lower_bound", "memory_estimate", "optimal", "shortest_path_on_map"]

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
    """Return the map with every obstacle grown by ``cells`` cells (all neighbours), wrapped.

    Each growth by one cell is separable: along each axis in turn, a cell is taken when it or
    a neighbour along that axis is (the 3^n box, as a binary dilation with a full structure).
    """
    out = occupied
    for _ in range(cells):
        for axis in range(occupied.ndim):
            out = out | np.roll(out, 1, axis=axis) | np.roll(out, -1, axis=axis)
    return out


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
    start : array_like, shape (n,)
    target : array_like, shape (n,) or (K, n)
        Configurations, radians; each is joined to the nearest free cell within
        ``entry_radius`` cells of its own (1: its 8 or 26 neighbours). With K targets, the
        path goes to the nearest (one search for all).
    free : ndarray of bool, shape (N,) * n, optional
        The cells the path may use; ``~cmap.occupied`` by default.
    metric : {"l1", "euclidean"}
    entry_radius : int

    Returns
    -------
    ndarray, shape (K, n) or None
        Unwrapped configurations from ``start`` to (a copy of) the target, not yet certified;
        None when no path joins them.
    """
    free = ~cmap.occupied if free is None else free
    start = np.asarray(start, dtype=float)
    targets = np.atleast_2d(np.asarray(target, dtype=float))
    source = _entry_cell(cmap, free, start, entry_radius)
    if source is None:
        return None
    sinks = [_entry_cell(cmap, free, goal, entry_radius) for goal in targets]
    entered = np.array([s for s in sinks if s is not None], dtype=np.int64)
    if metric == "l1":
        found = shortest_ways(free, source, entered)
    else:
        _, pred = dijkstra(_graph(free, metric), directed=False, indices=source,
                           return_predecessors=True)
        found = [_way_back(pred, source, sink) for sink in entered]
    way_to = dict(zip(entered.tolist(), found, strict=True))
    centres = cell_centres(cmap.resolution)
    paths = []
    for goal, sink in zip(targets, sinks, strict=True):
        if sink is None or not len(way_to[sink]):
            continue
        cells = centres[np.stack(np.unravel_index(way_to[sink], free.shape), axis=1)]
        path = unwrap_path(np.concatenate([start[None], cells]))
        end = path[-1] + short_difference(path[-1], goal)
        paths.append(_drop_collinear(np.concatenate([path, end[None]])))
    if not paths:
        return None
    lengths = [path_length(p) if metric == "l1" else euclidean_length(p) for p in paths]
    return paths[int(np.argmin(lengths))]


def _way_back(pred: np.ndarray, source: int, sink: int) -> np.ndarray:
    """Return the cells from ``source`` to ``sink`` by scipy's predecessors (empty: none)."""
    if sink != source and pred[sink] < 0:
        return np.empty(0, dtype=np.int64)
    nodes = [sink]
    while nodes[-1] != source:  # at most the number of cells
        nodes.append(int(pred[nodes[-1]]))
    return np.array(nodes[::-1], dtype=np.int64)


def corridor(cmap: CSpaceMap, stroke: np.ndarray, width: int) -> np.ndarray:
    """Return the cells within ``width`` cells of a stroke, shape (N,) * n bool, on the torus.

    ``stroke`` (K, n) is a sketched path (unwrapped or not); its segments are sampled every
    half cell. A path inside the corridor keeps the stroke's way round the obstacles.
    """
    samples = subdivide(unwrap_path(np.asarray(stroke, dtype=float)), cmap.cell_size / 2)
    cells = cmap.cells_of(samples)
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


#: Peak bytes per map cell of the optimum with its lower bound, by joints and metric: the
#: largest of tracemalloc's peaks at 256 to 768 cells (two joints: 72 and 105 bytes), 40 to
#: 96 (three: 73 and 332) and 20 to 40 (four: 74, and 960 for the Euclidean search alone,
#: its 80 neighbours a cell), rounded up by about a tenth (tests/test_optimum_limits.py holds
#: it against measured peaks).
PEAK_BYTES_PER_CELL = {(2, "l1"): 80, (2, "euclidean"): 115, (3, "l1"): 80,
                       (3, "euclidean"): 370, (4, "l1"): 80, (4, "euclidean"): 1150}
#: Seconds per map cell of the stages that cannot be stopped once started: the lower bound's
#: search (compiled, `planners.grid_search.edge_distances`) and the Euclidean metric's
#: Dijkstra (scipy, with its graph), by joints (measured here: 0.13e-6, 0.51e-6 and 0.46e-6
#: to 0.71e-6 s for the bound, 1.0e-6 to 1.6e-6, 5.3e-6 to 11e-6 and 2.3e-6 to 8.7e-6 s for
#: Dijkstra, rounded down). The time limit refuses to start one whose cells would not fit in
#: the time left.
STAGE_S_PER_CELL = {("lower_bound", 2): 0.1e-6, ("lower_bound", 3): 0.4e-6,
                    ("lower_bound", 4): 0.4e-6, ("euclidean", 2): 0.8e-6,
                    ("euclidean", 3): 4.0e-6, ("euclidean", 4): 2.0e-6}


def _stage_s(stage: str, dof: int, n: int) -> float:
    """Return the predicted seconds of an unstoppable stage at ``n`` cells per axis."""
    return STAGE_S_PER_CELL[stage, dof] * n**dof


def memory_estimate(dof: int, resolution: int, metric: Metric = "l1") -> int:
    """Return the estimated peak memory of `optimal` with its lower bound, bytes.

    The map, the search and the lower bound's corner edges and distances together
    (`PEAK_BYTES_PER_CELL`).

    Examples
    --------
    >>> memory_estimate(2, 512) / 2**20  # MiB
    20.0
    """
    return PEAK_BYTES_PER_CELL[dof, metric] * resolution**dof


def optimal(scene: Scene, *, resolution: int | None = None, metric: Metric = "l1",
            max_growth: int = 2, max_repairs: int = 4, bound: bool = True,
            time_limit: float = math.inf) -> PlanResult:
    """Plan the shortest path on the C-space map; see the module docstring.

    Parameters
    ----------
    scene : Scene
    resolution : int, optional
        Cells along each joint axis; the optimum is exact at this resolution. By default
        `cspace_assist.core.cspace_map.default_resolution` of the arm (512 for two links, 128 for
        three).
    metric : {"l1", "euclidean"}
        The paper's metric (A* over face neighbours) or the Euclidean one (Dijkstra, all
        neighbours).
    max_growth, max_repairs : int
        See `certified_path_on_map`.
    bound : bool
        Also compute `lower_bound` (0.1 to 0.4 s at 512, part of the planning time and also
        given alone as ``details["lower_bound_s"]``), given as ``details["lower_bound"]``
        in the paper's metric: with the certified path's length it brackets the length of
        every collision-free path. ``inf`` proves that there is none (a failed search is then
        reported as ``"no_path"``).
    time_limit : float
        Seconds for everything (the map, the search toward each of the target's
        configurations, the lower bound). Each stage starts only with time left (one that
        cannot be stopped only if its cells, at `STAGE_S_PER_CELL`, fit in it); otherwise
        the status is ``"timeout"``, with the path found so far and ``details["stopped"]``
        saying where.

    Returns
    -------
    PlanResult
        To the nearest of the target's configurations (both elbows of a target given as x,
        y). ``status`` ``"no_path"`` when start and target lie in different free components of
        the exact map; ``details`` gives ``resolution``, ``metric``, ``grown_cells`` and
        ``blocked_cells`` (cells blocked by repairs).

    Raises
    ------
    InputError
        If the map, the search and the lower bound would not fit in the memory available
        (`memory_estimate`).
    """
    from cspace_assist.core.cspace_map import check_memory, check_resolution, default_resolution

    name = "optimal" if metric == "l1" else "optimal-euclidean"
    dof = scene.arm.dof
    n = check_resolution(default_resolution(dof) if resolution is None else resolution, dof)
    check_memory(memory_estimate(dof, n, metric), f"resolution {n}: {name}")
    began = time.perf_counter()
    deadline = began + time_limit
    cmap = compute_cspace(scene, n)
    # To the nearest of the target's configurations (both elbows of a target given as x, y).
    found = []
    for target in target_configs(scene):
        left = deadline - time.perf_counter()
        if left <= 0 or metric == "euclidean" and _stage_s("euclidean", dof, n) > left:
            break
        found.append(certified_path_on_map(cmap, scene.start.config, target, metric=metric,
                                           max_growth=max_growth, max_repairs=max_repairs))
    solved = [f for f in found if f[0] is not None]
    lengths = [(path_length(f[0]) if metric == "l1" else euclidean_length(f[0])) for f in solved]
    path, status, details = (solved[int(np.argmin(lengths))] if solved else
                             next((f for f in found if f[1] == "failed"),
                                  found[0] if found else (None, "timeout", {})))
    if len(found) < len(target_configs(scene)):
        status = "timeout"
        details["stopped"] = "the search toward every target configuration did not fit in time"
    if bound and status != "timeout":
        left = deadline - time.perf_counter()
        if (scene, n) in _BOUNDS or _stage_s("lower_bound", dof, n) < left:
            stage = time.perf_counter()
            details["lower_bound"] = lower_bound(scene, n)
            details["reach_lower_bound"] = lower_bound(scene, n, within=REACH_TOLERANCE)
            details["lower_bound_s"] = time.perf_counter() - stage
            if details["lower_bound"] == np.inf and status != "solved":  # proved: no path
                status = "no_path"
        else:
            status = "timeout"
            details["stopped"] = (f"the lower bound's search over {n**dof} cells would not "
                                  f"end in the {max(left, 0):.3g} s left")
    return finish(scene, name, status, path, time.perf_counter() - began, cmap.occupied.size,
                  resolution=cmap.resolution, metric=metric, **details)


#: The lower bound is lowered by this fraction, so that a path as short as it can be (the
#: straight way) is not shorter than it by a rounding of its sum.
_ROUNDING = 1e-12


def lower_bound(scene: Scene, resolution: int | None = None, within: float = 0.0) -> float:
    """Return a certified lower bound on the length of every collision-free path of the task.

    ``within`` > 0: of every collision-free path from the start to any configuration within
    ``within`` (the paper's metric, radians) of a target configuration: what a run that counts
    as reached (`cspace_assist.core.scene.REACH_TOLERANCE`) may have walked, so that a ratio
    of a reached run's length to this bound is never below 1. Over the grid's cells that meet
    that region: for a cell ``C`` with corners ``c'``, every configuration ``e`` in it has
    ``d(s, e) >= max G(c, c') h - |s - c| - n h`` (``n h`` the cell's L1 diameter, bounding
    ``|e - c'|``); the bound is the least over the cells, and at least ``|s - t| - within``.

    Computed once per scene and resolution in a process (0.1 to 0.4 s at 512, four
    breadth-first searches of the corner graph), then remembered.

    In the paper's metric (L1 on the torus), radians; ``inf`` when no path can exist. Every
    collision-free path lies in F, the union of the closed cells that are not certified
    blocked (`cspace_assist.core.cspace_map.blocked_cells`: every configuration of a blocked
    cell collides). F is a union of grid squares, so an L1-shortest path between two of its
    corners runs along grid lines (in a rectilinear domain some L1-shortest path lies on the
    Hanan grid, whose lines are grid lines here), and its length is the corners' distance
    ``G`` in the graph of grid edges that lie in F. The start ``s`` and the target ``t`` lie in
    closed cells of F, so for corners ``c`` of ``s``'s cell and ``c'`` of ``t``'s,
    ``d(s, t) >= G(c, c') - |s - c| - |t - c'|`` (the triangle inequality, the in-cell L1
    distances bounding the geodesic ones); the bound is the largest of these over the corners,
    and at least the torus distance ``|s - t|``. For a target given as x, y, the smaller over
    its configurations.
    """
    from cspace_assist.core.cspace_map import check_resolution, default_resolution

    scene.require_static("a lower bound (the fixed obstacles' bounds every path in time)")
    dof = scene.arm.dof
    n = check_resolution(default_resolution(dof) if resolution is None else resolution, dof)
    if not (math.isfinite(within) and 0 <= within <= 1.0):
        raise InputError(f"within must be in [0, 1] rad, got {within}")
    key = (scene, n, float(within))
    if key not in _BOUNDS:
        if len(_BOUNDS) >= _MAX_BOUNDS:
            _BOUNDS.pop(next(iter(_BOUNDS)))  # the oldest
        _BOUNDS[key] = _lower_bound(scene, n) if within == 0 else _reach_bound(scene, n, within)
    return _BOUNDS[key]


#: The lower bounds computed in this process, by (scene, resolution, within): at most
#: `_MAX_BOUNDS`.
_BOUNDS: dict[tuple[Scene, int, float], float] = {}
_MAX_BOUNDS = 64


def _reach_bound(scene: Scene, n: int, within: float) -> float:
    """Return `lower_bound` to the region within ``within`` of the targets (see there)."""
    from cspace_assist.core.cspace_map import blocked_cells

    dof = scene.arm.dof
    h = 2 * np.pi / n
    edges = corner_edges(~blocked_cells(scene, n))
    offsets = np.array(list(itertools.product((0, 1), repeat=dof)))  # a cell's corners
    start = wrap(scene.start.config)
    start_cell = np.floor(start / h).astype(int) % n
    start_nodes = np.ravel_multi_index(tuple(((start_cell + offsets) % n).T), edges.shape[1:])
    start_away = np.abs(start - (start_cell + offsets) * h).sum(axis=1)
    bounds = []
    for target in target_configs(scene):
        here = wrap(target)
        reach = int(math.ceil(within / h)) + 1
        near = np.floor(here / h).astype(int) + np.array(list(itertools.product(
            range(-reach, reach + 1), repeat=dof)))
        # A cell's L1 distance from the target: the short way to its box along each axis.
        low = short_difference(here, near * h)
        gap = np.maximum(0.0, np.maximum(low, -(low + h))).sum(axis=1)
        cells = near[gap <= within] % n
        corners = (cells[:, None, :] + offsets[None]) % n  # (C, 2^n, n)
        sinks = np.ravel_multi_index(tuple(corners.reshape(-1, dof).T), edges.shape[1:])
        steps = edge_distances(edges, start_nodes, sinks).astype(float)
        steps[steps < 0] = np.inf
        spans = (steps * h - start_away[:, None]).max(axis=0).reshape(len(cells), -1)
        region = float(spans.max(axis=1).min()) - dof * h
        bounds.append(max(region, float(torus_distance(scene.start.config, target)) - within,
                          0.0))
    return min(bounds) * (1 - _ROUNDING)


def _lower_bound(scene: Scene, n: int) -> float:
    from cspace_assist.core.cspace_map import blocked_cells

    dof = scene.arm.dof
    h = 2 * np.pi / n
    edges = corner_edges(~blocked_cells(scene, n))
    offsets = np.array(list(itertools.product((0, 1), repeat=dof)))  # a cell's corners

    def corners(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return a configuration's cell corners as nodes and their L1 distances to it."""
        here = wrap(q)
        cell = np.floor(here / h).astype(int) % n
        away = np.abs(here - (cell + offsets) * h).sum(axis=1)
        return np.ravel_multi_index(tuple(((cell + offsets) % n).T), edges.shape[1:]), away

    start_nodes, start_away = corners(scene.start.config)
    bounds = []
    for target in target_configs(scene):
        target_nodes, target_away = corners(target)
        steps = edge_distances(edges, start_nodes, target_nodes).astype(float)
        steps[steps < 0] = np.inf  # no way between two corners: no path (an infinite bound)
        spans = steps * h - start_away[:, None] - target_away[None, :]
        bounds.append(max(float(spans.max()), float(torus_distance(scene.start.config,
                                                                     target))))
    return min(bounds) * (1 - _ROUNDING)


def corner_edges(possible: np.ndarray) -> np.ndarray:
    """Return which edges of the grid's corners lie in F, per axis: shape (n,) + possible.shape.

    Corner ``c`` sits at ``c h``; the edge from ``c`` to ``c + e_a`` (along axis ``a``) is in F
    when any of the cells that share it (index ``c_a`` along ``a``, ``c_b`` or ``c_b - 1`` along
    each other axis ``b``) is. On the torus.

    Examples
    --------
    >>> possible = np.zeros((4, 4), dtype=bool)
    >>> possible[1, 1] = True  # one cell: the four edges of its square
    >>> [sorted(map(tuple, np.argwhere(e).tolist())) for e in corner_edges(possible)]
    [[(1, 1), (1, 2)], [(1, 1), (2, 1)]]
    """
    edges = np.empty((possible.ndim, *possible.shape), dtype=bool)
    for axis in range(possible.ndim):
        # The union over shifts of 0 or 1 along each other axis, one axis at a time.
        near = possible
        for other in range(possible.ndim):
            if other != axis:
                near = _or_with_previous(near, other)
        edges[axis] = near
    return edges


def _or_with_previous(cells: np.ndarray, axis: int) -> np.ndarray:
    """Return ``cells | np.roll(cells, 1, axis)`` (each cell or the one before it, wrapped)."""
    out = cells.copy()
    after = [slice(None)] * cells.ndim
    before = [slice(None)] * cells.ndim
    after[axis], before[axis] = slice(1, None), slice(None, -1)
    out[tuple(after)] |= cells[tuple(before)]
    after[axis], before[axis] = slice(0, 1), slice(-1, None)
    out[tuple(after)] |= cells[tuple(before)]
    return out
