"""Replanning among moving obstacles: at every tick, the shortest way on the maze of now.

The planner sees the world as it is at each instant and no further: at every tick (the time
the arm takes to cross one cell at its top speed, ``h / speed``) it computes the map of now
(`cspace_assist.core.moving_map.MovingMap`), searches the shortest way over its free cells from
the arm's cell to the target's (`planners.grid_search.shortest_ways`), and moves toward the
way's next cell (in the target's cell, toward the target itself), at most ``speed * tick``
radians in the paper's metric. Each motion is
certified over its tick in space and time before the arm makes it; a motion that is not, and
a tick with no way, leave the arm at rest, which is certified too. When not even rest is
certified, an obstacle strikes the arm: the plan ends ``"failed"`` with ``details["struck"]``
(the time), its path certified up to the last tick. It ends ``"solved"`` at the target, and
``"timeout"`` at the horizon or the time limit. Blind to where the obstacles are going, it is
the baseline the planners that look ahead in time (`planners.time_optimum`) are measured
against.
"""

from __future__ import annotations

import math
import time

import numpy as np

from cspace_assist.core.cspace_map import cell_centres, check_resolution, default_resolution
from cspace_assist.core.errors import InputError
from cspace_assist.core.moving_map import MovingMap
from cspace_assist.core.scene import Scene, target_configs
from cspace_assist.core.spacetime import TOP_JOINT_SPEED, segment_is_free_in_time
from cspace_assist.core.torus import short_difference

from .grid_search import shortest_ways
from .result import PlanResult, finish

__all__ = ["MAX_TICKS", "replan_in_time"]

#: The most ticks one plan takes (the horizon is cut to them).
MAX_TICKS = 100_000


def replan_in_time(scene: Scene, *, resolution: int | None = None,
                   speed: float = TOP_JOINT_SPEED, horizon: float = 60.0,
                   time_limit: float = math.inf) -> PlanResult:
    """Plan on the maze of now at every tick; see the module docstring.

    Parameters
    ----------
    scene : Scene
        Its obstacles may move.
    resolution : int, optional
        Cells per joint axis; the arm's default when omitted.
    speed : float
        The arm's top joint speed, rad/s in the paper's metric.
    horizon, time_limit : float
        Seconds of the world, and seconds of planning.

    Returns
    -------
    PlanResult
        With ``times``; ``details``: ``ticks``, ``tick`` (s), ``waits`` (ticks at rest),
        ``struck`` (s, when struck), ``resolution``, ``speed``.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> result = replan_in_time(load_scene("moving-gate"), resolution=128)
    >>> result.status, result.valid
    ('solved', True)
    """
    dof = scene.arm.dof
    n = check_resolution(default_resolution(dof) if resolution is None else resolution, dof)
    if not (0 < speed <= 1e3 and math.isfinite(speed)):
        raise InputError(f"replan-in-time: speed must be in (0, 1000] rad/s, got {speed!r}")
    began = time.perf_counter()
    maps = MovingMap(scene, n)
    tick = 2 * math.pi / n / speed
    reach = speed * tick
    centres = cell_centres(n)
    targets = target_configs(scene)
    shape = (n,) * dof
    q, t = scene.start.config.copy(), 0.0
    times, path = [0.0], [q.copy()]
    waits, struck, status = 0, None, "timeout"
    for _ in range(min(MAX_TICKS, math.ceil(horizon / tick))):
        if np.abs(short_difference(q, targets)).sum(axis=1).min() <= 1e-12:  # on the target
            status = "solved"
            break
        if time.perf_counter() - began > time_limit:
            break
        cmap = maps.at(t)
        source = int(np.ravel_multi_index(cmap.cell_of(q), shape))
        sinks = np.array([np.ravel_multi_index(cmap.cell_of(g), shape) for g in targets],
                         dtype=np.int64)
        ways = [w for w in shortest_ways(~cmap.occupied, source, sinks) if len(w)]
        moved = False
        if ways:
            k = min(range(len(ways)), key=lambda i: len(ways[i]))
            way = ways[k]
            toward = (targets[k] if len(way) == 1 else
                      centres[np.array(np.unravel_index(way[1], shape))])
            step = short_difference(q, toward)
            size = float(np.abs(step).sum())
            new = q + step * min(1.0, reach / size) if size > 0 else q
            if segment_is_free_in_time(scene, q, new, t, t + tick):
                q, moved = new, True
        if not moved:
            waits += 1
            if not segment_is_free_in_time(scene, q, q, t, t + tick):
                struck = t + tick
                status = "failed"
                break
        t += tick
        times.append(t)
        path.append(q.copy())
    details = {"ticks": len(times) - 1, "tick": tick, "waits": waits, "resolution": n,
               "speed": speed, **({"struck": struck} if struck is not None else {})}
    return finish(scene, "replan-in-time", status, np.array(path),
                  time.perf_counter() - began, len(times) - 1, times=np.array(times), **details)
