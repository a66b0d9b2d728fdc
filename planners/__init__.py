"""Motion planners that the operator is compared with, behind one interface.

``plan(scene, name, ...)`` runs any of them and returns a `PlanResult`:

- ``bug1``: Lumelsky and Stepanov's sensor-based Bug1 for a point on the C-space torus;
- ``optimal`` (the paper's metric) and ``optimal-euclidean``: the shortest path on the map;
- ``rrt``, ``rrtconnect``, ``prm`` and the other OMPL planners of `OMPL_PLANNERS`.

Every path is certified with `cspace_assist.collision.path_is_free` before it is called valid;
OMPL's planners also certify each motion as they plan, unless asked to sample it as OMPL does.
No planner imports matplotlib; only `planners.ompl_adapter` imports ompl.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from cspace_assist.collision import is_free, segment_is_free
from cspace_assist.errors import InputError
from cspace_assist.scene import Scene
from cspace_assist.torus import path_length, short_difference, unwrap_path

from .bug import bug1
from .grid_optimum import optimal
from .ompl_adapter import EXCLUDED_PLANNERS, OMPL_PLANNERS, run_ompl
from .result import STATUSES, PlanResult, finish

__all__ = [
    "EXCLUDED_PLANNERS",
    "MAX_SEED",
    "MAX_TIME_LIMIT_S",
    "MOTION_CHECKS",
    "OMPL_PLANNERS",
    "PLANNERS",
    "STATUSES",
    "PlanResult",
    "bug1",
    "optimal",
    "plan",
]

MotionCheck = Literal["certified", "sampled"]
#: The longest time limit of one run, seconds.
MAX_TIME_LIMIT_S = 3600.0
#: Seeds are 0 to this; OMPL takes a 32-bit seed and is given ``seed + 1``.
MAX_SEED = 2**31 - 2
#: How OMPL may check motions while it plans (see `plan`).
MOTION_CHECKS: tuple[MotionCheck, ...] = ("certified", "sampled")

#: Every planner name `plan` takes, with a one-line description.
PLANNERS: dict[str, str] = {
    "bug1": "Bug1 on the torus, sensing only near its current configuration",
    "optimal": "shortest path on the C-space map in the paper's metric (the reference)",
    "optimal-euclidean": "shortest path on the C-space map in the Euclidean metric",
    **{name: f"OMPL {cls}" for name, cls in OMPL_PLANNERS.items()},
}


def _ompl(scene: Scene, name: str, seed: int, time_limit: float, simplify: bool,
          motion_check: MotionCheck) -> PlanResult:
    start, target = scene.start.config, scene.target.config
    certified = motion_check == "certified"
    run = run_ompl(lambda q: is_free(scene, q), start, target, name,
                   motion_is_valid=(lambda a, b: segment_is_free(scene, a, b)) if certified
                   else None, seed=seed, time_limit=time_limit, simplify=simplify)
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
        # OMPL's states are wrapped to (-pi, pi]: unwrap from the scene's own start.
        qs = unwrap_path(np.concatenate([start[None], path[1:]]))
        gap = short_difference(qs[-1], target)
        if np.abs(gap).max() < 1e-9:  # OMPL's goal state, up to rounding: snap it
            qs[-1] += gap
            return qs
        return np.concatenate([qs, (qs[-1] + gap)[None]])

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


def plan(scene: Scene, name: str, *, seed: int = 0, time_limit: float = 1.0,
         simplify: bool = True, resolution: int = 512,
         motion_check: MotionCheck = "certified") -> PlanResult:
    """Run the planner ``name`` on the scene's task.

    Parameters
    ----------
    scene : Scene
    name : str
        A key of `PLANNERS`.
    seed : int
        For the sampling planners; Bug1 and the optimum are deterministic.
    time_limit : float
        Seconds; bounds every planner.
    simplify : bool
        Simplify OMPL paths (raw and simplified lengths are both in ``details``).
    resolution : int
        Map resolution of the optimum, and Bug1's step ``2 pi / resolution``.
    motion_check : {"certified", "sampled"}
        How OMPL checks a motion while it plans: with the certified segment check, or with
        OMPL's own, which samples it (so that a path may graze an obstacle between samples and
        then fail the certified check that every path gets afterwards).

    Raises
    ------
    InputError
        For an unknown planner name or a bad setting.
    """
    if name not in PLANNERS:
        raise InputError(f"unknown planner {name!r}; the planners are: {', '.join(PLANNERS)}")
    if not 0 <= seed <= MAX_SEED:
        raise InputError(f"seed must be from 0 to {MAX_SEED}, got {seed}")
    if not 0 < time_limit <= MAX_TIME_LIMIT_S:
        raise InputError(f"time limit must be more than 0 and at most {MAX_TIME_LIMIT_S:g} s, "
                         f"got {time_limit}")
    if motion_check not in MOTION_CHECKS:
        raise InputError(f"motion check must be one of {', '.join(MOTION_CHECKS)}, "
                         f"got {motion_check!r}")
    if name == "bug1":
        return bug1(scene, resolution=resolution, time_limit=time_limit)
    if name in ("optimal", "optimal-euclidean"):
        metric = "l1" if name == "optimal" else "euclidean"
        return optimal(scene, resolution=resolution, metric=metric)
    return _ompl(scene, name, seed, time_limit, simplify, motion_check)
