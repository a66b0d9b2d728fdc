"""Motion planners that the operator is compared with, behind one registry and one interface.

``plan(scene, name, **options)`` runs any planner of `PLANNERS` and returns a `PlanResult`:

- ``bug1`` and ``bug2``: Lumelsky and Stepanov's sensor-based Bug1 and Bug2 for a point on the
  C-space torus (two-link arms);
- ``replan``: plan on what the arm's sensors made known, move, sense, plan again (any arm);
- ``optimal`` (the paper's metric) and ``optimal-euclidean``: the shortest path on the map;
- ``rrt``, ``rrtconnect``, ``prm`` and the other OMPL planners of `OMPL_PLANNERS`;
- among moving obstacles (``Planner.in_time``; the others refuse such a scene):
  ``optimal-in-time``, the earliest arrival over cells x time steps (`planners.time_optimum`),
  ``replan-in-time``, the shortest way on the maze of now at every tick
  (`planners.replanning_in_time`), and ``rrt-in-time``, OMPL's RRT over
  ``SpaceTimeStateSpace``; their results carry ``times`` and are certified in space and time.

Every planner is one record of `planners.registry`, registered here, in one place; a planner
registered from anywhere else (`register`) is planned, listed and benched the same way.
Every path is certified with `cspace_assist.core.collision.path_is_free` before it is called valid;
OMPL's planners also certify each motion as they plan, unless asked to sample it as OMPL does.
No planner imports matplotlib; only `planners.ompl_adapter` imports ompl.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Literal

import numpy as np

from cspace_assist.core import kernels, timed_kernels
from cspace_assist.core.arm import DOFS
from cspace_assist.core.checks import MAX_SEED
from cspace_assist.core.collision import is_free, motion_checker, segment_is_free, state_checker
from cspace_assist.core.cspace_map import MAX_MAP_JOINTS
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene import Scene, target_configs
from cspace_assist.core.spacetime import TOP_JOINT_SPEED
from cspace_assist.core.torus import path_length, short_difference, torus_distance, unwrap_path

from . import bug_walk, grid_search
from .bug import bug1, bug2
from .grid_optimum import optimal
from .ompl_adapter import (
    EXCLUDED_PLANNERS,
    OMPL_PLANNERS,
    OMPL_PLANNERS_IN_TIME,
    THREADED_PLANNERS,
    run_ompl,
    run_ompl_in_time,
)
from .registry import FAMILIES, PLANNERS, Option, Planner, register, unregister
from .replanning import replan
from .replanning_in_time import replan_in_time
from .result import STATUSES, PlanResult, finish
from .time_optimum import DEFAULT_HORIZON_S, MAX_HORIZON_S, optimal_in_time

__all__ = [
    "EXCLUDED_PLANNERS",
    "FAMILIES",
    "MAX_SEED",
    "MAX_TIME_LIMIT_S",
    "MOTION_CHECKS",
    "OMPL_PLANNERS",
    "PLANNERS",
    "STATUSES",
    "Option",
    "PlanResult",
    "Planner",
    "bug1",
    "bug2",
    "optimal",
    "plan",
    "register",
    "replan",
    "replan_in_time",
    "unregister",
    "warm_up",
]

MotionCheck = Literal["certified", "sampled"]
#: The longest time limit of one run, seconds.
MAX_TIME_LIMIT_S = 3600.0
#: How OMPL may check motions while it plans (see `plan`).
MOTION_CHECKS: tuple[MotionCheck, ...] = ("certified", "sampled")



def _anchored(path: np.ndarray, start: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Return OMPL's path (wrapped to (-pi, pi]) unwrapped from the scene's own start.

    It ends on the target configuration (of any elbow) that OMPL reached: snapped to it when
    OMPL's goal state is it up to rounding, joined to it otherwise.
    """
    qs = unwrap_path(np.concatenate([start[None], path[1:]]))
    gaps = short_difference(qs[-1], targets)
    gap = gaps[int(np.argmin(np.abs(gaps).sum(axis=1)))]
    if np.abs(gap).max() < 1e-9:
        qs[-1] += gap
        return qs
    return np.concatenate([qs, (qs[-1] + gap)[None]])


def _ompl_in_time(scene: Scene, name: str, seed: int, time_limit: float, simplify: bool,
                  speed: float, horizon: float) -> PlanResult:
    start, targets = scene.start.config, target_configs(scene)
    earliest = float(torus_distance(start, targets).min()) / speed  # the straight way
    label = f"{name}-in-time"
    if earliest > horizon:
        return finish(scene, label, "timeout", None, 0.0, 0, seed, stopped=(
            f"the target is {earliest:.1f} s away at {speed:g} rad/s, beyond the horizon"))
    run = run_ompl_in_time(lambda q, t: is_free(scene, q, t),
                           lambda a, ta, b, tb: segment_is_free(scene, a, b, ta, tb),
                           start, targets, name, speed=speed, earliest=earliest,
                           horizon=horizon, seed=seed, time_limit=time_limit, simplify=simplify)
    counts = {"state_checks": run.checks, "motion_checks": run.motion_checks, "speed": speed}
    checks = run.checks + run.motion_checks
    if run.error is not None or not run.exact:
        status = "failed" if run.error is not None or run.solve_time < 0.9 * time_limit else (
            "timeout")
        return finish(scene, label, status, None, run.solve_time, checks, seed,
                      **({"error": run.error} if run.error else {}), **counts)
    raw = _anchored(run.raw, start, targets)
    raw_times = run.raw_times if len(raw) == len(run.raw_times) else np.r_[
        run.raw_times, run.raw_times[-1]]
    details = {"raw_path_length": path_length(raw), "simplify_time": run.simplify_time,
               **counts}
    if run.simplified is not None:
        simplified = _anchored(run.simplified, start, targets)
        if len(simplified) == len(run.simplified_times):
            result = finish(scene, label, "solved", simplified, run.solve_time, checks, seed,
                            times=run.simplified_times, **details)
            if result.valid:
                return result
    return finish(scene, label, "solved", raw, run.solve_time, checks, seed, times=raw_times,
                  **details)


def _ompl(scene: Scene, name: str, seed: int, time_limit: float, simplify: bool,
          motion_check: MotionCheck) -> PlanResult:
    start, targets = scene.start.config, target_configs(scene)
    certified = motion_check == "certified"
    run = run_ompl(state_checker(scene), start, targets, name,
                   motion_is_valid=motion_checker(scene) if certified else None, seed=seed,
                   time_limit=time_limit, simplify=simplify)
    elapsed = run.solve_time  # OMPL's convention: simplification is timed apart
    checks = run.checks + run.motion_checks  # states, and motions when certified
    counts = {"motion_check": motion_check, "state_checks": run.checks,
              "motion_checks": run.motion_checks}
    if run.error is not None:
        return finish(scene, name, "failed", None, elapsed, checks, seed, error=run.error,
                      **counts)
    if not run.exact:
        status = "timeout" if run.solve_time >= 0.9 * time_limit else "failed"
        return finish(scene, name, status, None, elapsed, checks, seed, **counts)

    def anchored(path: np.ndarray) -> np.ndarray:
        return _anchored(path, start, targets)

    raw = anchored(run.raw)
    details = {"raw_path_length": path_length(raw), "solve_time": run.solve_time,
               "simplify_time": run.simplify_time, "simplified": run.simplified is not None,
               **counts}
    if run.simplified is not None:
        simplified = anchored(run.simplified)
        details["simplified_path_length"] = path_length(simplified)
        result = finish(scene, name, "solved", simplified, elapsed, checks, seed, **details)
        if result.valid:
            return result
        details["repair"] = "the simplified path failed the certified check; the raw path is kept"
    return finish(scene, name, "solved", raw, elapsed, checks, seed, **details)


SEED = Option("seed", int, 0, "seed of the sampling planner; the same seed, the same run",
              low=0, high=MAX_SEED)
TIME_LIMIT = Option("time_limit", float, 1.0, "seconds the planner may take", low=0.0,
                    high=MAX_TIME_LIMIT_S, low_open=True)
#: The seed a deterministic planner takes, so that one set of options serves every planner.
UNUSED_SEED = Option("seed", int, 0, "accepted and recorded; this planner is deterministic, "
                     "so the seed does not change its result", low=0, high=MAX_SEED)
REFERENCE_TIME_LIMIT = Option("time_limit", float, 60.0, "seconds for the map, the search "
                              "and the lower bound (status timeout past them)", low=0.0,
                              high=MAX_TIME_LIMIT_S, low_open=True)
RESOLUTION = Option("resolution", int, None, "cells of the map along each joint axis (512 for "
                    "two links, 128 for three by default)", low=4, high=16384)
SIMPLIFY = Option("simplify", bool, True, "simplify OMPL's path (shortcuts, certified)")
SPEED = Option("speed", float, TOP_JOINT_SPEED, "the arm's top joint speed, rad/s in the "
               "paper's metric (a held steering key's by default)", low=0.0, high=1000.0,
               low_open=True)
HORIZON = Option("horizon", float, DEFAULT_HORIZON_S, "seconds of the moving world searched",
                 low=0.0, high=MAX_HORIZON_S, low_open=True)
MOTION_CHECK = Option("motion_check", str, "certified", "how OMPL checks a motion while it "
                      "plans: certified, or sampled as OMPL does", choices=MOTION_CHECKS)


def _options(*options: Option) -> dict[str, Option]:
    return {o.name: o for o in options}


def _seeded(result: PlanResult, seed: int) -> PlanResult:
    """Return a deterministic planner's result with the seed it was given recorded."""
    return dataclasses.replace(result, seed=seed)


def _bug(planner: Any) -> Any:
    def run(scene: Scene, resolution: int | None, time_limit: float, seed: int) -> PlanResult:
        return _seeded(planner(scene, resolution=resolution or 512, time_limit=time_limit),
                       seed)
    return run


def _replan(scene: Scene, resolution: int | None, time_limit: float, seed: int) -> PlanResult:
    return _seeded(replan(scene, resolution=resolution, time_limit=time_limit), seed)


def _optimal(metric: str) -> Any:
    def run(scene: Scene, resolution: int | None, time_limit: float, seed: int) -> PlanResult:
        return _seeded(optimal(scene, resolution=resolution, metric=metric,
                               time_limit=time_limit), seed)
    return run


def _optimal_in_time(scene: Scene, resolution: int | None, speed: float, horizon: float,
                     time_limit: float, seed: int) -> PlanResult:
    return _seeded(optimal_in_time(scene, resolution=resolution, speed=speed, horizon=horizon,
                                   time_limit=time_limit), seed)


def _replan_in_time(scene: Scene, resolution: int | None, speed: float, horizon: float,
                    time_limit: float, seed: int) -> PlanResult:
    return _seeded(replan_in_time(scene, resolution=resolution, speed=speed, horizon=horizon,
                                  time_limit=time_limit), seed)


def _sampling_in_time(name: str) -> Any:
    def run(scene: Scene, seed: int, time_limit: float, simplify: bool, speed: float,
            horizon: float) -> PlanResult:
        return _ompl_in_time(scene, name, seed, time_limit, simplify, speed, horizon)
    return run


def _sampling(name: str) -> Any:
    def run(scene: Scene, seed: int, time_limit: float, simplify: bool,
            motion_check: MotionCheck) -> PlanResult:
        return _ompl(scene, name, seed, time_limit, simplify, motion_check)
    return run


#: The arms the map-based planners take: as many joints as the map has (MAX_MAP_JOINTS).
MAP_DOFS = tuple(d for d in DOFS if d <= MAX_MAP_JOINTS)
_SENSOR_OPTIONS = _options(RESOLUTION, TIME_LIMIT, UNUSED_SEED)
_REFERENCE_OPTIONS = _options(RESOLUTION, REFERENCE_TIME_LIMIT, UNUSED_SEED)
register(Planner("bug1", "sensor-based", "Bug1 on the torus, sensing only near its current "
                 "configuration", (2,), _SENSOR_OPTIONS, _bug(bug1), key="1", colour="#ff7f0e"))
register(Planner("bug2", "sensor-based", "Bug2 on the torus: the M-line to the nearest copy of "
                 "the target, left where it is met nearer", (2,), _SENSOR_OPTIONS, _bug(bug2),
                 key="5", colour="#e377c2"))
register(Planner("replan", "sensor-based", "plan on what is known, the unknown taken as free; "
                 "move, sense, plan again (repeated search)", MAP_DOFS, _SENSOR_OPTIONS, _replan,
                 key="6", colour="#bcbd22"))
register(Planner("optimal", "reference", "shortest path on the C-space map in the paper's "
                 "metric (the reference)", MAP_DOFS, _REFERENCE_OPTIONS, _optimal("l1"),
                 key="4", colour="#17becf"))
register(Planner("optimal-euclidean", "reference", "shortest path on the C-space map in the "
                 "Euclidean metric", MAP_DOFS, _REFERENCE_OPTIONS, _optimal("euclidean")))
for _name, _cls in OMPL_PLANNERS.items():
    _keys = {"rrtconnect": ("2", "#9467bd"), "prm": ("3", "#8c564b")}.get(_name, (None, None))
    _bound = ("in this process; the time limit bounds it, and past the budget of checks it "
              "adds nothing (a second thread grows its roadmap)" if _name in THREADED_PLANNERS
              else "in this process; stops at the time limit or the budget of checks")
    register(Planner(_name, "sampling", f"OMPL {_cls}, {_bound}", DOFS,
                     _options(SEED, TIME_LIMIT, SIMPLIFY, MOTION_CHECK), _sampling(_name),
                     *_keys))
register(Planner("optimal-in-time", "reference", "the earliest arrival among moving obstacles, "
                 "over cells x time steps at the arm's top speed (the reference in time)",
                 MAP_DOFS, _options(RESOLUTION, SPEED, HORIZON, REFERENCE_TIME_LIMIT,
                                    UNUSED_SEED), _optimal_in_time, in_time=True))
register(Planner("replan-in-time", "sensor-based", "among moving obstacles: the shortest way "
                 "on the maze of now at every tick, blind to where the obstacles go", MAP_DOFS,
                 _options(RESOLUTION, SPEED, HORIZON, TIME_LIMIT, UNUSED_SEED), _replan_in_time,
                 in_time=True))
for _name, _cls in OMPL_PLANNERS_IN_TIME.items():
    register(Planner(f"{_name}-in-time", "sampling", f"OMPL {_cls} over SpaceTimeStateSpace: "
                     "forward in time, within the speed limit, certified in time; in this "
                     "process, stops at the time limit or the budget of checks", DOFS,
                     _options(SEED, TIME_LIMIT, SIMPLIFY, SPEED, HORIZON),
                     _sampling_in_time(_name), in_time=True))


def plan(scene: Scene, name: str, **options: Any) -> PlanResult:
    """Run the planner ``name`` on the scene's task.

    Parameters
    ----------
    scene : Scene
    name : str
        A key of `PLANNERS`.
    **options
        The planner's options (``PLANNERS[name].options``): for the OMPL planners ``seed``,
        ``time_limit`` (s), ``simplify`` and ``motion_check`` ("certified", or "sampled" as
        OMPL samples a motion, so that a path may graze an obstacle between samples and then
        fail the certified check that every path gets afterwards); for Bug1 ``resolution``
        (its step is ``2 pi / resolution``) and ``time_limit``; for the optimum ``resolution``.

    Raises
    ------
    InputError
        For an unknown planner, an arm the planner does not take ("bug1 plans for two-link
        arms only"), an option it does not take (named) or a bad value.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> plan(load_scene("open"), "optimal", resolution=64).status
    'solved'
    """
    record = PLANNERS.get(name)
    if record is None:
        raise InputError(f"unknown planner {name!r}; the planners are: {', '.join(PLANNERS)}")
    if not record.takes(scene.arm.dof):
        raise InputError(f"{name} plans for {record.arms()} arms only")
    if scene.moving and not record.in_time:
        in_time = ", ".join(n for n, p in PLANNERS.items() if p.in_time)
        moving = ", ".join(f"O{m.obstacle + 1}" for m in scene.motions)
        raise InputError(f"{name} plans static scenes; scene {scene.name!r} has moving "
                         f"obstacles ({moving}): plan it in time ({in_time})")
    checked = record.check_options(options)
    _warm_up()  # compiled before any time limit runs
    return record.run(scene, **checked)


@functools.cache
def _warm_up() -> None:
    warm_up()


def warm_up() -> None:
    """Compile the kernels of the core and of the planners, or load them from numba's cache.

    Call it before timing anything and before forking workers: a child process then inherits
    the compiled code instead of compiling it within its own time limit. `plan` calls it once
    per process.

    Examples
    --------
    >>> warm_up()  # once per process: then planning times count planning only
    """
    kernels.warm_up()
    timed_kernels.warm_up()
    grid_search.warm_up()
    bug_walk.warm_up()
