"""Planning for a 3-D arm's scene (``scene@3``): OMPL over the steered joints, and the optimum.

``plan3d(scene, name)`` plans from the scene's start to its target over the steered joints:

- the OMPL planners of `OMPL_PLANNERS` over one subspace a joint (SO2 for a continuous joint,
  a bounded line for a joint with limits: `ompl_adapter.run_ompl`'s ``limits``), every motion
  they keep certified as they plan (`Collider.segment_is_free`);
- ``optimal``: the shortest path in the paper's metric over the free cells of the steered
  joints' map (`compute_cspace3d`: face neighbours, each step a cell's width; a continuous
  axis glued round, a limited one not), through the cells' centres; a step the certified
  check refuses takes its cell out of the map, and the search runs again (at most
  `MAX_REPAIRS` times).

Every path is certified segment by segment before the result calls it valid (the safety
invariant), and measured in the paper's metric. The result is the planners' `PlanResult`.

`lower_bound3d` gives a certified lower bound on every collision-free path's length, as
`planners.grid_optimum.lower_bound` does for planar arms: over the grid's corners, on the
cells that are not certified blocked (`Collider.blocked_many`).
"""

from __future__ import annotations

import itertools
import time

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from cspace_assist.core.collision3d import Collider
from cspace_assist.core.cspace_map3d import (
    axis_centres,
    axis_spans,
    cell_of,
    compute_cspace3d,
    short_change,
)
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene3d import Scene3D

from .ompl_adapter import OMPL_PLANNERS, run_ompl
from .result import PlanResult

__all__ = ["BOUND_RESOLUTION_3D", "MAX_REPAIRS", "PLANNERS_3D", "RESOLUTION_3D", "lower_bound3d",
           "plan3d",
           "shortest_cells", "unwrapped"]

#: The planners of a 3-D scene.
PLANNERS_3D: tuple[str, ...] = ("optimal", *OMPL_PLANNERS)
#: The optimum's map's cells per steered joint by default: two joints, three.
RESOLUTION_3D = {2: 128, 3: 48}
#: How often the optimum takes out a cell the certified check refused and searches again.
MAX_REPAIRS = 64
#: The lower bound's map's cells per steered joint by default (finer cells certify more of
#: them blocked: ur5-shelf's bound 1.80 rad at 128, 2.38 at 256, 2.79 at 512, its optimum
#: 3.03; 0.1, 0.8 and 3.9 s).
BOUND_RESOLUTION_3D = {2: 256, 3: 48}


def unwrapped(path: np.ndarray, limits: tuple) -> np.ndarray:
    """Return ``path`` (K, m) with each continuous joint's angles continuous (no 2 pi jumps)."""
    path = np.array(path, dtype=float).reshape(len(path), -1)
    for k, span in enumerate(limits):
        if span is None and len(path) > 1:
            steps = (np.diff(path[:, k]) + np.pi) % (2 * np.pi) - np.pi
            path[1:, k] = path[0, k] + np.cumsum(steps)
    return path


def plan3d(scene: Scene3D, name: str, *, seed: int = 0, time_limit: float = 1.0,
           resolution: int | None = None, simplify: bool = True,
           collider: Collider | None = None) -> PlanResult:
    """Plan ``scene``'s task with planner ``name`` (of `PLANNERS_3D`); see the module.

    Raises
    ------
    InputError
        For another planner, or a target given as a tool point (planned to by its angles
        only, in this version).
    """
    if name not in PLANNERS_3D:
        raise InputError(f"planner {name!r} does not plan 3-D scenes; these do: "
                         f"{', '.join(PLANNERS_3D)}")
    if scene.target is None:
        raise InputError(f"{scene.name}: a target given as a tool point is planned to by "
                         "its angles only in this version; give target.theta")
    collider = collider or Collider(scene)
    collider.segment_is_free(scene.start, scene.start)  # its kernels loaded before the clock
    began = time.perf_counter()
    if name == "optimal":
        n = RESOLUTION_3D.get(scene.dof, 16) if resolution is None else resolution
        status, path, checks, details = _optimal(scene, collider, n)
    else:
        run = run_ompl(collider.is_free, scene.start, scene.target, name,
                       motion_is_valid=collider.segment_is_free, seed=seed,
                       time_limit=time_limit, simplify=simplify, limits=scene.limits)
        checks = run.checks + run.motion_checks
        details = {"state_checks": run.checks, "motion_checks": run.motion_checks,
                   "motion_check": "certified"}
        path = run.simplified if run.simplified is not None else run.raw
        if run.error is not None:
            status, path, details["error"] = "failed", None, run.error
        elif not run.exact:
            status = "timeout" if run.solve_time >= 0.9 * time_limit else "failed"
            path = None
        else:
            status = "solved"
    elapsed = time.perf_counter() - began
    return _result(scene, collider, name, status, path, elapsed, checks, seed, details)


def _result(scene: Scene3D, collider: Collider, name: str, status: str,
            path: np.ndarray | None, elapsed: float, checks: int, seed: int,
            details: dict) -> PlanResult:
    """Return the `PlanResult` of ``path``, certified and measured (NaN without a path)."""
    if path is None or len(path) == 0:
        return PlanResult(name, status, np.empty((0, scene.dof)), elapsed, checks, False,
                          float("nan"), float("nan"), seed, details)
    path = unwrapped(path, scene.limits)
    path += scene.start - path[0]  # OMPL's angles in (-pi, pi]: the turns the start had
    path[0], path[-1] = scene.start, path[-1] + short_change(path[-1], scene.target, scene.limits)
    steps = np.diff(path, axis=0)
    return PlanResult(name, status, path, elapsed, checks, collider.path_is_free(path),
                      float(np.abs(steps).sum()), float(np.linalg.norm(steps, axis=1).sum()),
                      seed, details)


def _optimal(scene: Scene3D, collider: Collider, n: int
             ) -> tuple[str, np.ndarray | None, int, dict]:
    """Return the status, a shortest certified path over the cells' centres, and more.

    The checks made and the details; "no_path" when the map joins no cells of the start's
    and the target's.
    """
    occupied = compute_cspace3d(scene, n, collider)
    free = ~occupied
    centres = axis_centres(scene, n)
    widths = [(high - low) / n for low, high in axis_spans(scene)]
    start, target = cell_of(scene, scene.start, n), cell_of(scene, scene.target, n)
    checks, details = occupied.size, {"resolution": n}
    if not (free[start] and free[target]):
        details["why"] = "the start's or the target's cell is blocked at this resolution"
        return "failed", None, checks, details
    for repair in range(MAX_REPAIRS + 1):
        details["repairs"] = repair
        cells = shortest_cells(free, widths, scene.limits, start, target)
        if cells is None:
            size = " x ".join([str(n)] * scene.dof)
            details["why"] = (f"no path on the {size} map (a passage narrower than a cell "
                              "can be missed: a finer --resolution may find one)")
            return "no_path", None, checks, details
        way = np.array([[centres[k][c[k]] for k in range(scene.dof)] for c in cells])
        path = unwrapped(np.concatenate([scene.start[None], way, scene.target[None]]),
                         scene.limits)
        turns = _turns(path)
        failed = None
        for k in range(len(turns) - 1):
            checks += 1
            if not collider.segment_is_free(path[turns[k]], path[turns[k + 1]]):
                failed = k
                break
        if failed is None:
            return "solved", path[turns], checks, details
        # Take out an inner cell of the refused piece (path[i] is cells[i - 1]), search again.
        inner = [cells[i - 1] for i in range(turns[failed + 1], turns[failed] - 1, -1)
                 if 1 <= i <= len(cells) and cells[i - 1] not in (start, target)]
        if not inner:
            break
        free[inner[0]] = False
    details["why"] = "the certified check refused the way through the cells' centres"
    return "failed", None, checks, details


def _turns(path: np.ndarray) -> list[int]:
    """Return the indices of ``path`` (K, m) where it turns, its ends among them."""
    steps = np.sign(np.round(np.diff(path, axis=0), 12))
    return [0, *[k for k in range(1, len(path) - 1) if (steps[k] != steps[k - 1]).any()],
            len(path) - 1]


def shortest_cells(free: np.ndarray, widths: list[float], limits: tuple,
                    start: tuple[int, ...], target: tuple[int, ...]
                    ) -> list[tuple[int, ...]] | None:
    """Return the cells of a shortest way over ``free`` face neighbours, or None.

    Each step costs its axis's cell width (radians): the paper's metric between centres.
    """
    index = np.arange(free.size).reshape(free.shape)
    rows, cols, weights = [], [], []
    for axis, (width, span) in enumerate(zip(widths, limits, strict=True)):
        ahead = np.roll(index, -1, axis=axis)
        both = free & np.roll(free, -1, axis=axis)
        if span is not None:  # a limited axis does not wrap
            last = [slice(None)] * free.ndim
            last[axis] = -1
            both[tuple(last)] = False
        rows.append(index[both])
        cols.append(ahead[both])
        weights.append(np.full(int(both.sum()), width))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(free.size, free.size)).tocsr()
    source, sink = int(index[start]), int(index[target])
    distances, before = dijkstra(graph, directed=False, indices=source,
                                 return_predecessors=True)
    if not np.isfinite(distances[sink]):
        return None
    way = [sink]
    while way[-1] != source:
        way.append(int(before[way[-1]]))
    return [tuple(int(c) for c in np.unravel_index(k, free.shape)) for k in reversed(way)]


def lower_bound3d(scene: Scene3D, resolution: int | None = None, within: float = 0.0,
                  collider: Collider | None = None) -> float:
    """Return a certified lower bound on the length of every collision-free path of the task.

    In the paper's metric (L1 over the steered joints, a continuous joint the short way
    round), radians; ``inf`` when no path can exist. ``within``: of every path to any
    configuration within ``within`` of the target (a run that counts as reached), the bound
    less ``within`` (the triangle inequality), never below 0.

    Every collision-free path lies in F, the union of the closed cells of the map that are
    not certified blocked (`Collider.blocked_many`: every configuration of a blocked cell
    collides). F is a union of grid boxes, so an L1-shortest path between two of its corners
    runs along grid lines (the Hanan grid's lines are grid lines here, whatever each axis's
    width), and its length is the corners' distance ``G`` in the graph of grid edges in F.
    For corners ``c`` of the start's cell and ``c'`` of the target's, ``d(s, t) >= G(c, c')
    - |s - c| - |t - c'|``; the bound is the largest over the corners, and at least the
    distance with no obstacles.

    Raises
    ------
    InputError
        For a target given as a tool point.
    """
    if scene.target is None:
        raise InputError(f"{scene.name}: a lower bound is to the target's angles")
    collider = collider or Collider(scene)
    m = scene.dof
    n = BOUND_RESOLUTION_3D.get(m, 16) if resolution is None else resolution
    spans = axis_spans(scene)
    widths = np.array([(high - low) / n for low, high in spans])
    wraps = [span is None for span in scene.limits]
    grids = np.meshgrid(*axis_centres(scene, n), indexing="ij")
    centres = np.stack([g.ravel() for g in grids], axis=1)
    possible = ~collider.blocked_many(centres, widths / 2).reshape((n,) * m)
    free_space = float(np.abs(short_change(scene.start, scene.target, scene.limits)).sum())
    shape = tuple(n if wrap else n + 1 for wrap in wraps)  # corners per axis
    index = np.arange(int(np.prod(shape))).reshape(shape)
    rows, cols, weights = [], [], []
    for axis in range(m):
        # The edge from corner c along ``axis`` is in F when a cell sharing it is: the
        # cell c_a along the axis, c_b or c_b - 1 along each other axis b.
        near = possible
        for other in range(m):
            if other != axis:
                near = _either_side(near, other, wraps[other])
        ahead = np.roll(index, -1, axis=axis)
        if not wraps[axis]:  # corners 0 .. n - 1 have an edge on; corner n none
            keep = [slice(None)] * m
            keep[axis] = slice(0, n)
            here, there = index[tuple(keep)], ahead[tuple(keep)]
        else:
            here, there = index, ahead
        rows.append(here[near])
        cols.append(there[near])
        weights.append(np.full(int(near.sum()), widths[axis]))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(index.size, index.size)).tocsr()
    start_nodes, start_away = _corners(scene, scene.start, n, widths, wraps, index)
    target_nodes, target_away = _corners(scene, scene.target, n, widths, wraps, index)
    steps = dijkstra(graph, directed=False, indices=start_nodes)[:, target_nodes]
    spans_between = steps - start_away[:, None] - target_away[None, :]
    bound = max(float(spans_between.max()), free_space) * (1 - 1e-9)
    return max(bound - within, 0.0) if np.isfinite(bound) else bound


def _either_side(cells: np.ndarray, axis: int, wraps: bool) -> np.ndarray:
    """Return, per corner along ``axis``, whether the cell after it or before it is set.

    A continuous axis: n corners, wrapped; a limited one: n + 1, the ends with one cell.
    """
    if wraps:
        return cells | np.roll(cells, 1, axis=axis)
    pad = [(0, 0)] * cells.ndim
    pad[axis] = (0, 1)
    after = np.pad(cells, pad)  # corner c: cell c (none past the last)
    pad[axis] = (1, 0)
    return after | np.pad(cells, pad)  # or cell c - 1 (none before the first)


def _corners(scene: Scene3D, q: np.ndarray, n: int, widths: np.ndarray, wraps: list[bool],
             index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the corners of ``q``'s cell as graph nodes, and their L1 distances to ``q``."""
    spans = axis_spans(scene)
    cell = np.array(cell_of(scene, q, n))
    low = np.array([lo for lo, _ in spans])
    here = np.array([(q[k] - low[k]) % (2 * np.pi) if wraps[k] else q[k] - low[k]
                     for k in range(len(q))])
    offsets = np.array(list(itertools.product((0, 1), repeat=len(q))))
    corners = cell + offsets
    away = np.abs(here - corners * widths).sum(axis=1)
    for k, wrap in enumerate(wraps):
        if wrap:
            corners[:, k] %= n
    return index[tuple(corners.T)], away
