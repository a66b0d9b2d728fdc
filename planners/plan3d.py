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
"""

from __future__ import annotations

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

__all__ = ["MAX_REPAIRS", "PLANNERS_3D", "RESOLUTION_3D", "plan3d", "shortest_cells", "unwrapped"]

#: The planners of a 3-D scene.
PLANNERS_3D: tuple[str, ...] = ("optimal", *OMPL_PLANNERS)
#: The optimum's map's cells per steered joint by default: two joints, three.
RESOLUTION_3D = {2: 128, 3: 48}
#: How often the optimum takes out a cell the certified check refused and searches again.
MAX_REPAIRS = 64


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
