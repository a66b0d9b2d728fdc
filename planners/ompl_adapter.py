"""OMPL's sampling planners over (SO2)^n: the only module that imports ``ompl``.

C-space is a compound of n ``SO2StateSpace`` with unit weights, one per joint, so OMPL's
distance is the paper's metric. The adapter takes a plain validity function of a configuration
and returns plain arrays; no OMPL type leaves this module.

Reproducibility: OMPL's random generators take their seeds from one generator per process.
Each run reseeds it first (``seed + 1``: OMPL refuses 0; OMPL would log that sampling had
started already, and its log is off), so the generators the run creates (the sampler's, the
planner's, the simplifier's) are seeded the same way whenever the run comes: the same seed
gives the same path in any process and in any order. Planners that use the whole time limit
(``rrtstar``, ``prmstar``) or grow their roadmap in a second thread (``prm``) still depend on
timing: the same seed gives the same run only when they end for the same reason at the same
point.

Bounds: every run happens in this process, bounded in time by its time limit and in memory
by a budget of `MAX_CHECKS` calls of the validity and motion checks: OMPL keeps at most a
state or two for each check it asks, and past the budget every check answers "not free", so
the planner adds no state. The termination condition stops a planner at the time limit or at
the budget, whichever comes first; the planners of `THREADED_PLANNERS` (PRM's, which grow
their roadmap in a second thread, where a termination condition written in Python would wait
for the interpreter's lock for ever) stop at the time limit alone, adding nothing past the
budget. The simplification after the solve is bounded by the path's length. (Runs had been
made in a forked child for the seed; the fork and the wait for the child cost three times the
planning itself.)

Motion checks: OMPL's own motion validator samples a motion every `CHECK_RESOLUTION` of the
space's extent, so a path may graze an obstacle corner between two samples and then fail the
certified check afterwards. Given ``motion_is_valid`` (the default in `planners.plan`), the
adapter installs it as OMPL's motion validator instead, so that every edge a planner keeps, and
every shortcut the simplifier takes, is certified as it is made. The paths are still
re-checked afterwards.

Among moving obstacles (`run_ompl_in_time`) the space is OMPL's ``SpaceTimeStateSpace`` over
the same joints (its ST-RRT* has no Python bindings in OMPL 2.x): a motion is valid only
forward in time, within the arm's speed, and certified in space and time; the goal is the
target at any time from the earliest possible arrival on.

OMPL's log lines are switched off. A run's OMPL objects are all freed when it returns (no
reference cycle holds them), so nanobind has no leak to report at the interpreter's exit.
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cspace_assist.core.torus import short_difference

__all__ = ["EXCLUDED_PLANNERS", "MAX_CHECKS", "OMPL_PLANNERS", "OMPL_PLANNERS_IN_TIME",
           "THREADED_PLANNERS", "TIMING_DEPENDENT", "OmplRun", "run_ompl", "run_ompl_in_time"]

#: Planner name (lower case, as on the command line) -> OMPL class in ``ompl.geometric``.
OMPL_PLANNERS: dict[str, str] = {
    "rrt": "RRT",
    "rrtconnect": "RRTConnect",
    "prm": "PRM",
    "rrtstar": "RRTstar",
    "prmstar": "PRMstar",
    "fmt": "FMT",
    "bfmt": "BFMT",
}

#: Planners whose runs depend on timing, not only on the seed (see the module docstring).
TIMING_DEPENDENT: tuple[str, ...] = ("prm", "prmstar", "rrtstar")
#: Planners that call the checks from a second thread (see the module docstring).
THREADED_PLANNERS: tuple[str, ...] = ("prm", "prmstar")
#: OMPL planners left out, and why.
EXCLUDED_PLANNERS: dict[str, str] = {
    "informedrrtstar": "informed sampling needs a bounded real vector space; raises on SO2 x SO2",
    "sorrtstar": "informed sampling; raises on SO2 x SO2",
    "bitstar": "informed sampling; raises on SO2 x SO2",
    "aorrtc": "informed sampling; raises on SO2 x SO2",
    "kpiece1, bkpiece1, lbkpiece1": "need a projection evaluator; SO2 x SO2 has no default one",
    "est, sbl, lazyprm": "no Python bindings in the ompl wheel",
}

#: Motion checks are sampled every this fraction of the space's extent (2pi here): about
#: 0.031 rad, two and a half cells of a 512 x 512 map. Every path is certified afterwards.
CHECK_RESOLUTION = 0.005
#: Most calls of the validity and motion checks in one run: the run's termination condition
#: stops the planner there (about 100 MB of OMPL's states at most).
MAX_CHECKS = 500_000


@dataclass(frozen=True)
class OmplRun:
    """What one OMPL run returned, in plain arrays.

    ``raw``: the solution path before simplification, shape (N, n), wrapped to (-pi, pi];
    ``simplified``: after ``simplifySolution`` (None when not asked for or unsolved);
    ``exact``: whether OMPL reached the goal; ``solve_time`` and ``simplify_time`` in seconds
    (simplification: ``reduceVertices`` then ``ropeShortcutPath``, both deterministic);
    ``checks``: calls of the validity function; ``motion_checks``: calls of the motion
    validity function (0 when OMPL's sampled one was used); ``error``: a message if OMPL
    raised.
    """

    raw: np.ndarray
    simplified: np.ndarray | None
    exact: bool
    solve_time: float
    simplify_time: float
    checks: int
    motion_checks: int = 0
    error: str | None = None
    raw_times: np.ndarray | None = None
    simplified_times: np.ndarray | None = None


#: Each joint's span: None for a circle (SO2), or its limits (radians, a bounded line).
Limits = tuple[tuple[float, float] | None, ...]


def _values(state: object, limits: Limits) -> list[float]:
    """Return an OMPL state's angles: an SO2's value, or a bounded line's coordinate."""
    return [state[k].value if span is None else state[k][0] for k, span in enumerate(limits)]


def _states(path: object, limits: Limits) -> np.ndarray:
    return np.array([_values(path.getState(i), limits) for i in range(path.getStateCount())],
                    dtype=float).reshape(-1, len(limits))


def _config(state: object, limits: Limits) -> np.ndarray:
    return np.array(_values(state, limits))


def _short_way(a: object, b: object, limits: Limits) -> tuple[np.ndarray, np.ndarray]:
    """Return the configurations of OMPL states ``a`` and ``b``, ``b`` the short way from ``a``.

    The short way round a circle; along a bounded joint, straight. In plain floats (a motion
    validator's call: numpy's ufuncs on two angles cost more).
    """
    qa, qb = _values(a, limits), _values(b, limits)
    qb = [y if span is not None else x + (y - x + math.pi) % (2 * math.pi) - math.pi
          for x, y, span in zip(qa, qb, limits, strict=True)]
    return np.array(qa), np.array(qb)


def _spent(counts: list[int]) -> bool:
    """Return whether the run's checks (``counts``: states, motions) used up `MAX_CHECKS`."""
    return counts[0] + counts[1] >= MAX_CHECKS


def _solve(setup: object, time_limit: float, counts: list[int], threaded: bool) -> float:
    """Solve under the run's termination condition (see the module docstring); return seconds.

    ``counts`` holds the calls of the checks so far; ``threaded``: the planner calls them
    from a second thread (the time limit alone then).
    """
    from ompl import base as ob

    began = time.perf_counter()
    if threaded:
        setup.solve(float(time_limit))
    else:
        deadline = began + float(time_limit)
        setup.solve(ob.PlannerTerminationCondition(
            lambda: _spent(counts) or time.perf_counter() >= deadline))
    return time.perf_counter() - began


def _joint_space(limits: Limits, seed: int) -> object:
    """Silence OMPL, seed it (``seed + 1``: it refuses 0) and return the joints' space.

    One subspace a joint, unit weights: SO2 for a circle, a bounded line for a joint with
    limits, so that OMPL's distance is the paper's metric.
    """
    from ompl import base as ob
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    ou.RNG.setSeed(int(seed) + 1)
    space = ob.CompoundStateSpace()
    for span in limits:
        if span is None:
            space.addSubspace(ob.SO2StateSpace(), 1.0)
            continue
        line, bounds = ob.RealVectorStateSpace(1), ob.RealVectorBounds(1)
        bounds.setLow(float(span[0]))
        bounds.setHigh(float(span[1]))
        line.setBounds(bounds)
        space.addSubspace(line, 1.0)
    return space


def _plan_here(is_valid: Callable[[np.ndarray], bool],
               motion_is_valid: Callable[[np.ndarray, np.ndarray], bool] | None,
               start: np.ndarray, target: np.ndarray, planner: str, seed: int,
               time_limit: float, simplify: bool, limits: Limits) -> OmplRun:
    from ompl import base as ob
    from ompl import geometric as og

    dof = len(start)
    space = _joint_space(limits, seed)
    setup = og.SimpleSetup(space)
    counts = [0, 0]  # state checks, motion checks

    def checker(state: object) -> bool:
        counts[0] += 1
        return not _spent(counts) and bool(is_valid(_config(state, limits)))

    setup.setStateValidityChecker(checker)
    information = setup.getSpaceInformation()
    information.setStateValidityCheckingResolution(CHECK_RESOLUTION)

    class CertifiedMotions(ob.MotionValidator):
        def checkMotion(self, a: object, b: object) -> bool:  # noqa: N802 (OMPL's name)
            counts[1] += 1
            return not _spent(counts) and bool(motion_is_valid(*_short_way(a, b, limits)))

    if motion_is_valid is not None:
        validator = CertifiedMotions(information)  # kept alive by this frame while OMPL plans
        information.setMotionValidator(validator)
    states = [space.allocState() for _ in range(1 + len(target))]
    for state, q in zip(states, (start, *target), strict=True):
        for k, span in enumerate(limits):
            if span is None:
                state[k].value = float(q[k])
            else:
                state[k][0] = float(q[k])
        space.enforceBounds(state)
    if len(target) == 1:
        setup.setStartAndGoalStates(states[0], states[1])
    else:  # any of the target's configurations (both elbows of a target given as x, y)
        goal = ob.GoalStates(information)
        for state in states[1:]:
            goal.addState(state)
        setup.setStartState(states[0])
        setup.setGoal(goal)
    setup.setPlanner(getattr(og, OMPL_PLANNERS[planner])(setup.getSpaceInformation()))
    solve_time = _solve(setup, time_limit, counts, planner in THREADED_PLANNERS)
    exact = bool(setup.haveExactSolutionPath())
    raw = _states(setup.getSolutionPath(), limits) if exact else np.empty((0, dof))
    simplified, simplify_time = None, 0.0
    if exact and simplify:
        began = time.perf_counter()
        path = setup.getSolutionPath()
        simplifier = setup.getPathSimplifier()
        simplifier.reduceVertices(path)
        simplifier.ropeShortcutPath(path)
        simplify_time = time.perf_counter() - began
        simplified = _states(path, limits)
    return OmplRun(raw, simplified, exact, solve_time, simplify_time, *counts)


#: The planners `run_ompl_in_time` takes: those that grow a tree forward from the start (a
#: goal in space and time has no state to grow a second tree from).
OMPL_PLANNERS_IN_TIME: dict[str, str] = {"rrt": "RRT"}


def _plan_here_in_time(is_valid_at: Callable[[np.ndarray, float], bool],
                       motion_is_valid: Callable[[np.ndarray, float, np.ndarray, float], bool],
                       start: np.ndarray, target: np.ndarray, planner: str, seed: int,
                       time_limit: float, speed: float, earliest: float, horizon: float,
                       simplify: bool) -> OmplRun:
    from ompl import base as ob
    from ompl import geometric as og

    dof = len(start)
    circles = (None,) * dof
    joints = _joint_space(circles, seed)
    space = ob.SpaceTimeStateSpace(joints, float(speed))
    space.setTimeBounds(0.0, float(horizon))
    setup = og.SimpleSetup(space)
    information = setup.getSpaceInformation()
    counts = [0, 0]  # state checks, motion checks
    rng = np.random.default_rng(seed)

    def config(state: object) -> np.ndarray:
        return _config(state[0], circles)

    def checker(state: object) -> bool:
        counts[0] += 1
        return not _spent(counts) and bool(is_valid_at(config(state), state[1].position))

    class ForwardMotions(ob.MotionValidator):
        """Forward in time, within the speed limit, certified in space and time."""

        def checkMotion(self, a: object, b: object) -> bool:  # noqa: N802 (OMPL's name)
            counts[1] += 1
            ta, tb = a[1].position, b[1].position
            qa, qb = _short_way(a[0], b[0], circles)
            if _spent(counts) or not tb > ta or (
                    np.abs(qb - qa).sum() > speed * (tb - ta) * (1 + 1e-9)):
                return False
            return bool(motion_is_valid(qa, ta, qb, tb))

    class Arrival(ob.GoalSampleableRegion):
        """The target's configurations at any time from the earliest arrival on."""

        def distanceGoal(self, state: object) -> float:  # noqa: N802 (OMPL's name)
            return float(np.abs(short_difference(config(state), target)).sum(axis=1).min())

        def sampleGoal(self, state: object) -> None:  # noqa: N802 (OMPL's name)
            q = target[rng.integers(len(target))]
            for k in range(dof):
                state[0][k].value = float(q[k])
            joints.enforceBounds(state[0])
            state[1].position = float(rng.uniform(earliest, horizon))

        def maxSampleCount(self) -> int:  # noqa: N802 (OMPL's name)
            return 1 << 30

    setup.setStateValidityChecker(checker)
    validator = ForwardMotions(information)  # kept alive by this frame while OMPL plans
    information.setMotionValidator(validator)
    goal = Arrival(information)
    goal.setThreshold(1e-9)
    first = space.allocState()
    for k in range(dof):
        first[0][k].value = float(start[k])
    joints.enforceBounds(first[0])
    first[1].position = 0.0
    setup.setStartState(first)
    setup.setGoal(goal)
    setup.setPlanner(getattr(og, OMPL_PLANNERS_IN_TIME[planner])(information))
    solve_time = _solve(setup, time_limit, counts, False)

    def timed(path: object) -> tuple[np.ndarray, np.ndarray]:
        count = path.getStateCount()
        states = [path.getState(i) for i in range(count)]
        return (np.array([config(x) for x in states], dtype=float).reshape(-1, dof),
                np.array([x[1].position for x in states], dtype=float))

    exact = bool(setup.haveExactSolutionPath())
    raw, raw_times = timed(setup.getSolutionPath()) if exact else (np.empty((0, dof)),
                                                                    np.empty(0))
    simplified = simplified_times = None
    simplify_time = 0.0
    if exact and simplify:
        began = time.perf_counter()
        path = setup.getSolutionPath()
        setup.getPathSimplifier().reduceVertices(path)
        simplify_time = time.perf_counter() - began
        simplified, simplified_times = timed(path)
    return OmplRun(raw, simplified, exact, solve_time, simplify_time, *counts,
                   raw_times=raw_times, simplified_times=simplified_times)


def run_ompl_in_time(is_valid_at: Callable[[np.ndarray, float], bool],
                     motion_is_valid: Callable[[np.ndarray, float, np.ndarray, float], bool],
                     start: np.ndarray, target: np.ndarray, planner: str, *, speed: float,
                     earliest: float, horizon: float, seed: int = 0,
                     time_limit: float = 1.0, simplify: bool = True) -> OmplRun:
    """Plan in space and time with an OMPL planner over ``SpaceTimeStateSpace``.

    A state is a configuration (n SO2 spaces, the paper's metric) and a time in [0,
    ``horizon``] s; the goal is any of the target's configurations at any time from
    ``earliest`` on (sampled uniformly). A motion is valid only forward in time, at most
    ``speed`` radians a second, and certified by ``motion_is_valid(qa, ta, qb, tb)`` (``qb``
    the short way from ``qa``). ``simplify`` runs OMPL's ``reduceVertices`` (its shortcuts
    keep to the motion check). Bounded and seeded as `run_ompl` is.

    Parameters
    ----------
    is_valid_at : callable
        ``is_valid_at(q, t)``: whether the configuration (n,) is free at time t.
    start : array_like, shape (n,)
    target : array_like, shape (n,) or (K, n)
    planner : str
        A key of `OMPL_PLANNERS_IN_TIME`.

    Returns
    -------
    OmplRun
        ``raw_times`` (and ``simplified_times``) give each state's time.
    """
    if planner not in OMPL_PLANNERS_IN_TIME:
        raise KeyError(planner)
    start = np.asarray(start, float)
    args = (is_valid_at, motion_is_valid, start, np.asarray(target, float).reshape(
        -1, len(start)), planner, seed, time_limit, speed, earliest, horizon, simplify)
    return _in_this_process(_plan_here_in_time, args, len(start))


def run_ompl(is_valid: Callable[[np.ndarray], bool], start: np.ndarray, target: np.ndarray,
             planner: str, *, motion_is_valid: Callable[[np.ndarray, np.ndarray], bool]
             | None = None, seed: int = 0, time_limit: float = 1.0,
             simplify: bool = True, limits: Limits | None = None) -> OmplRun:
    """Plan from ``start`` to ``target`` with an OMPL planner; see the module docstring.

    Parameters
    ----------
    is_valid : callable
        Takes a configuration of shape (n,) (radians) and says whether it is free.
    start : array_like, shape (n,)
        One angle per joint; n joint spaces are compounded (``limits``).
    target : array_like, shape (n,) or (K, n)
        The goal; several configurations (both elbows of a target given as x, y) make OMPL's
        ``GoalStates``: reaching any of them solves the task.
    planner : str
        A key of `OMPL_PLANNERS`.
    motion_is_valid : callable, optional
        Takes two configurations ``a``, ``b`` of shape (n,), ``b`` the short way from ``a``
        (so it may lie outside (-pi, pi]), and says whether the straight motion between them is
        free. None: OMPL's sampled motion check.
    seed : int
        Non-negative; the same seed gives the same run.
    time_limit : float
        Seconds for ``solve``; simplification comes after it and is timed apart.
    simplify : bool
        Also run OMPL's path simplification.
    limits : tuple, optional
        Each joint's span: None for a circle (SO2, the default for every joint), or its
        limits (radians): a bounded line, along which ``b`` is ``b`` itself.
    """
    if planner not in OMPL_PLANNERS:
        raise KeyError(planner)
    start = np.asarray(start, float)
    limits = (None,) * len(start) if limits is None else tuple(limits)
    return _in_this_process(_plan_here, (is_valid, motion_is_valid, start, np.asarray(
        target, float).reshape(-1, len(start)), planner, seed, time_limit, simplify, limits),
        len(start))


def _in_this_process(plan_here: Callable[..., OmplRun], args: tuple, dof: int) -> OmplRun:
    """Return ``plan_here(*args)``, an error of OMPL's or of a callback as a failed run."""
    try:
        return plan_here(*args)
    except Exception as exc:  # reported in the run, which the caller turns into "failed"
        return OmplRun(np.empty((0, dof)), None, False, 0.0, 0.0, 0, error=(
            f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"))
