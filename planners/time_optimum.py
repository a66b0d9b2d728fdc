"""The reference among moving obstacles: the earliest arrival over cells x time steps.

The arm moves at most ``speed`` radians a second in the paper's metric
(`cspace_assist.core.spacetime.TOP_JOINT_SPEED` by default: a held steering key's speed).
Time is cut into steps of ``dt = h / speed`` (``h`` the cell side), so that in a step the arm
either waits in its cell or moves to a face neighbour; a way over cells and steps is then a
motion within the speed limit. A cell may be held, entered or left during step ``k`` (from
``T_k`` to ``T_k + dt``) when it is free in the map swept over the step
(`cspace_assist.core.moving_map.MovingMap.swept`: every place an obstacle takes then).

The search runs forward in time, layer by layer: ``reach[k]`` holds the cells the arm can be
in at ``T_k``, and ``reach[k + 1]`` the cells free over step ``k`` that are, or neighbour, a
cell of ``reach[k]`` free over it. The first layer that holds a target cell gives the
earliest arrival at this resolution and speed; the way back walks the layers from it,
waiting where it can. The start is joined to its cell's centre before the first step (in
``n dt / 2``, the time the arm needs for the way), the target cell's centre to the target
after the last.

The timed path is certified in space and time
(`cspace_assist.core.spacetime.path_is_free_in_time`). A cell centre free over a step does not
prove every configuration the arm passes free, so a path that fails the check is searched
again on maps grown by one cell, then two (``grown_cells``). Outcomes: ``"solved"``;
``"no_path"`` when no layer holds a cell any more (every way is struck at this resolution and
speed), when the world is still after its last keyframes and the layers stop growing, or when
the fixed obstacles alone separate start and target (the lower bound is infinite);
``"timeout"`` at the horizon or the time limit. ``details`` gives the lower bounds: on the
path's length, `planners.grid_optimum.lower_bound` of the fixed obstacles alone (every path
among moving obstacles is one among the fixed ones), and on the arrival, that length over the
speed.

The layers are kept as bits: ``ceil(horizon / dt)`` layers of ``N^n / 8`` bytes, at most
`MAX_LAYER_BYTES` (refused with the estimate beyond it).
"""

from __future__ import annotations

import math
import time

import numpy as np

from cspace_assist.core.cspace_map import (
    cell_centres,
    check_memory,
    check_resolution,
    default_resolution,
)
from cspace_assist.core.errors import InputError
from cspace_assist.core.moving_map import MovingMap
from cspace_assist.core.scene import REACH_TOLERANCE, Scene, target_configs
from cspace_assist.core.spacetime import TOP_JOINT_SPEED

from .grid_optimum import grow, lower_bound
from .result import PlanResult, finish

__all__ = ["DEFAULT_HORIZON_S", "MAX_HORIZON_S", "MAX_LAYER_BYTES", "finest_resolution",
           "layer_bytes", "optimal_in_time"]

#: Seconds of the world searched by default, and at most.
DEFAULT_HORIZON_S = 60.0
MAX_HORIZON_S = 3600.0
#: The most memory the search's layers may take, bytes (one bit a cell and step).
MAX_LAYER_BYTES = 1 << 28


def _layer_count(horizon: float, dt: float) -> int:
    return max(1, math.ceil(horizon / dt))


def layer_bytes(dof: int, resolution: int, horizon: float, speed: float) -> int:
    """Return the bytes the search's layers take: one bit a cell and time step.

    Examples
    --------
    >>> layer_bytes(2, 128, 60.0, 0.4)  # 489 steps of 128^2 cells
    1001472
    """
    dt = 2 * math.pi / resolution / speed
    return _layer_count(horizon, dt) * math.ceil(resolution**dof / 8)


def finest_resolution(dof: int, horizon: float, speed: float, at_most: int) -> int | None:
    """Return the finest map of at most ``at_most`` cells an axis whose layers fit, or None.

    Tried: ``at_most``, then three quarters and halves of it down to 16 cells; the layers fit
    within `MAX_LAYER_BYTES`. A coarser map gives a later or no arrival, never an uncertified
    one (every path is checked in space and time).

    Examples
    --------
    >>> finest_resolution(2, 60.0, 0.4, 128), finest_resolution(3, 200.0, 0.4, 128)
    (128, 96)
    >>> finest_resolution(4, 3600.0, 30.0, 128) is None  # an hour at 30 rad/s: no map fits
    True
    """
    n = at_most
    while n >= 16:
        for size in (n, 3 * n // 4):
            if size >= 16 and layer_bytes(dof, size, horizon, speed) <= MAX_LAYER_BYTES:
                return size
        n //= 2
    return None


def optimal_in_time(scene: Scene, *, resolution: int | None = None,
                    speed: float = TOP_JOINT_SPEED, horizon: float = DEFAULT_HORIZON_S,
                    time_limit: float = math.inf, max_growth: int = 2) -> PlanResult:
    """Plan the earliest certified arrival among moving obstacles; see the module docstring.

    Parameters
    ----------
    scene : Scene
        Its obstacles may move (a static scene is a still world: the arrival then follows a
        shortest way on the map).
    resolution : int, optional
        Cells per joint axis; the arm's default when omitted.
    speed : float
        The arm's top joint speed, radians a second in the paper's metric.
    horizon : float
        Seconds of the world searched.
    time_limit : float
        Seconds for the search (status ``"timeout"`` past them).
    max_growth : int
        Growths of the maps tried when a path fails the certified check.

    Returns
    -------
    PlanResult
        With ``times``; ``details``: ``arrival_time`` and ``min_clearance`` (certified
        paths), ``lower_bound`` (rad), ``arrival_lower_bound`` (s), ``resolution``, ``dt``
        (s), ``layers`` (searched), ``grown_cells``, ``speed``.

    Raises
    ------
    InputError
        If the layers would take more than `MAX_LAYER_BYTES` (the estimate named).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> result = optimal_in_time(load_scene("moving-gate"), resolution=128)
    >>> result.status, result.valid, result.details["arrival_time"] > 4.0  # the gate out by then
    ('solved', True, True)
    """
    dof = scene.arm.dof
    n = check_resolution(default_resolution(dof) if resolution is None else resolution, dof)
    if not (0 < speed <= 1e3 and math.isfinite(speed)):
        raise InputError(f"optimal-in-time: speed must be in (0, 1000] rad/s, got {speed!r}")
    if not 0 < horizon <= MAX_HORIZON_S:
        raise InputError(f"optimal-in-time: horizon must be in (0, {MAX_HORIZON_S:g}] s, got "
                         f"{horizon!r}")
    dt = 2 * math.pi / n / speed
    layers = _layer_count(horizon, dt)
    need = layer_bytes(dof, n, horizon, speed)
    if need > MAX_LAYER_BYTES:
        raise InputError(
            f"optimal-in-time: a horizon of {horizon:g} s at resolution {n} and {speed:g} rad/s "
            f"is {layers} time steps of {n}^{dof} cells, {need / 2**20:.0f} MiB of layers (at "
            f"most {MAX_LAYER_BYTES / 2**20:.0f} MiB): take a shorter horizon, a coarser map or "
            "a higher speed")
    check_memory(need + 8 * n**dof, f"resolution {n}: optimal-in-time")
    began = time.perf_counter()
    deadline = began + time_limit
    bound = lower_bound(scene.fixed_part(), n)
    details = {"lower_bound": bound, "arrival_lower_bound": bound / speed, "resolution": n,
               "dt": dt, "speed": speed,
               "reach_lower_bound": lower_bound(scene.fixed_part(), n, within=REACH_TOLERANCE)}
    if bound == math.inf:
        return finish(scene, "optimal-in-time", "no_path", None, time.perf_counter() - began,
                      0, **details, stopped="the fixed obstacles separate start and target")
    search = _Search(MovingMap(scene, n), dt, layers, deadline)
    for growth in range(max_growth + 1):
        times, path, status, why = search.run(growth)
        result = finish(scene, "optimal-in-time", status, path, time.perf_counter() - began,
                        n**dof, times=times, **details,
                        grown_cells=growth, layers=search.layers_searched,
                        **({"stopped": why} if why else {}))
        if status != "solved" or result.valid:
            break
    return result


class _Search:
    """The layered search of `optimal_in_time` over the maps of one scene."""

    def __init__(self, maps: MovingMap, dt: float, layers: int, deadline: float):
        scene = maps.scene
        self.maps, self.dt, self.layers, self.deadline = maps, dt, layers, deadline
        self.dof = scene.arm.dof
        self.lead = self.dof * dt / 2  # the way from the start to its cell's centre
        self.start = scene.start.config
        self.targets = target_configs(scene)
        self.centres = cell_centres(maps.resolution)
        self.layers_searched = 0
        #: After this time (s) the world stands still: every motion holds its last keyframe.
        self.still_after = (max((m.period for m in scene.motions), default=0.0) if all(
            m.repeat == "hold" for m in scene.motions) else math.inf)

    def _cell(self, q: np.ndarray) -> tuple[int, ...]:
        n = self.maps.resolution
        return tuple(int(c) for c in np.floor(np.mod(q, 2 * math.pi) / (2 * math.pi) * n) % n)

    def _free(self, t0: float, t1: float, growth: int) -> np.ndarray:
        """Return the cells free over ``[t0, t1]`` on maps grown by ``growth`` cells."""
        return ~grow(self.maps.swept(t0, t1), growth)

    def _time(self, k: int) -> float:
        return self.lead + k * self.dt

    def run(self, growth: int) -> tuple[np.ndarray | None, np.ndarray | None, str, str]:
        """Return (times, path, status, why) of the search on maps grown by ``growth`` cells."""
        shape = (self.maps.resolution,) * self.dof
        start_cell = self._cell(self.start)
        sinks = [(self._cell(q), q) for q in self.targets]
        reach = np.zeros(shape, dtype=bool)
        if self._free(0.0, self._time(0), growth)[start_cell]:
            reach[start_cell] = True
        kept: list[np.ndarray] = []  # held[k] = reach[k] & free over step k, as bits
        for k in range(self.layers):
            self.layers_searched = max(self.layers_searched, k + 1)
            t = self._time(k)
            for cell, q in sinks:
                if reach[cell] and self._free(t, t + self.lead, growth)[cell]:
                    return self._way(kept, shape, cell, q, k)
            if time.perf_counter() > self.deadline:
                return None, None, "timeout", f"the time limit passed at the world's {t:.2f} s"
            free = self._free(t, t + self.dt, growth)
            held = reach & free
            if not held.any():
                return None, None, "no_path", (f"every way is struck by the world's {t:.2f} s "
                                               "(at this resolution and speed)")
            kept.append(np.packbits(held, axis=None))
            grown = held.copy()
            for axis in range(self.dof):
                grown |= np.roll(held, 1, axis=axis) | np.roll(held, -1, axis=axis)
            nxt = grown & free
            if t > self.still_after and np.array_equal(nxt, reach):
                return None, None, "no_path", ("the world is still and no way leads further "
                                               "(at this resolution)")
            reach = nxt
        return None, None, "timeout", (f"no arrival within the horizon of "
                                       f"{self._time(self.layers):.0f} s")

    def _way(self, kept: list[np.ndarray], shape: tuple[int, ...], cell: tuple[int, ...],
             target: np.ndarray, arrival: int) -> tuple[np.ndarray, np.ndarray, str, str]:
        """Return the timed way back from ``cell`` at layer ``arrival``, waiting where it can."""
        size = math.prod(shape)
        cells = [cell]
        for k in range(arrival - 1, -1, -1):
            held = np.unpackbits(kept[k], count=size).reshape(shape).astype(bool)
            here = cells[-1]
            if held[here]:
                cells.append(here)
                continue
            for axis in reversed(range(self.dof)):
                for step in (1, -1):
                    near = list(here)
                    near[axis] = (near[axis] + step) % shape[axis]
                    if held[tuple(near)]:
                        here = tuple(near)
                        break
                else:
                    continue
                break
            cells.append(here)
        cells.reverse()
        centres = self.centres[np.array(cells)]
        times = np.concatenate([[0.0], self._time(np.arange(arrival + 1)),
                                [self._time(arrival) + self.lead]])
        path = np.concatenate([self.start[None], centres, np.asarray(target)[None]])
        keep = _without_inner_waits(path)
        return times[keep], path[keep], "solved", ""


def _without_inner_waits(path: np.ndarray) -> np.ndarray:
    """Return which samples to keep: of a run of equal samples (a wait), its first and last."""
    same_before = np.r_[False, (path[1:] == path[:-1]).all(axis=1)]
    same_after = np.r_[(path[1:] == path[:-1]).all(axis=1), False]
    return ~(same_before & same_after)
