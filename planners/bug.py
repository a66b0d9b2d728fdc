"""Bug1 and Bug2 (Lumelsky and Stepanov) for a point moving on the C-space torus.

Bug2 (`bug2`) shares Bug1's sensor, line walk and boundary following, with the M-line leave
rule in place of Bug1's full circuit; what follows describes Bug1.

Bug1 is sensor-based: it never reads the C-space map, it only asks whether configurations next
to its current one are free (each question is counted). It moves along the straight line
toward the target T; on a hit at H it turns left and follows the obstacle's boundary (the
obstacle on its right) all the way round back to H, remembering the boundary point L closest to
T; it goes to L by the shorter way along the boundary and leaves toward T (the paper, section
3.2). It reports that T cannot be reached when the way from L toward T is blocked. Its path is
at most ``D + 1.5 * sum(P)``: D the distance from S to T, P the perimeters of the obstacles
met, all in the paper's metric.

On the torus, Bug1 runs in the unwrapped plane, where T has a copy ``T + 2 pi k`` for every
integer pair ``k``, and heads for one copy at a time, first the nearest:

- The boundary is followed on a lattice of step ``h = 2 pi / M`` anchored at H, so the lattice
  closes round the torus and every boundary walk returns to a state it has been in: the walk
  always ends. A boundary that closes without winding round the torus is an ordinary closed
  curve. One that winds round it by ``w = (w1, w2)`` (an obstacle that wraps the torus, such as
  the band of theta1 that link 1 blocks) is, unwrapped, an endless curve repeating every
  ``2 pi w``; one period tells all of it, and L is the point nearest T over all its periods.
- When the way from L toward the current copy of T is blocked, that copy lies on the obstacle's
  side of this boundary: inside it for a closed curve traced clockwise (then every copy is
  inside a copy of the curve, and none can be reached), outside it for a closed curve traced
  counter-clockwise (Bug1 is shut in a pocket), to its right for an endless one. Bug1
  then heads for the nearest copy of T that no boundary met so far shuts off, from the point of
  this boundary nearest to it; when every copy near by is shut off, T cannot be reached.

In a scene, the sensor (`SceneSensor`) calls a move free only when the certified segment
check would accept it, so every move Bug1 makes is certified; the whole path is certified again
at the end. With the scene's sensor Bug1 and Bug2 follow a boundary in compiled code
(`planners.bug_walk`, the same moves as the walk here, Bug2's leave rule included); with any
other `Sensor` they walk in Python.

The parts: the sensors (`planners.bug_sensors`), the torus boundary geometry
(`planners.bug_boundary`) and the walks (`planners.bug_follow`); here, Bug1 and Bug2.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cspace_assist.core.scene import Scene
from cspace_assist.core.sensing import KnownMap, known_along
from cspace_assist.core.torus import (
    TWO_PI,
    path_length,
    short_difference,
    torus_distance,
)

from .bug_boundary import Boundary, copy_key, is_open_copy, leave_point, nearest_open
from .bug_follow import Budget, check_lattice, line_leg, travel, walk_boundary
from .bug_sensors import SceneSensor, Sensor
from .result import PlanResult, finish

__all__ = ['Bug1Outcome', 'bug1', 'bug1_path', 'bug2', 'bug2_path']


@dataclass
class Bug1Outcome:
    """The raw outcome of `bug1_path`: status, the path (N, 2) and the boundaries met."""

    status: str
    path: np.ndarray
    boundaries: list[Boundary]
    target_switches: int
    message: str = ""


def bug1_path(sensor: Sensor, start: np.ndarray, target: np.ndarray, *, step: float,
              time_limit: float = 10.0, max_steps: int = 2_000_000) -> Bug1Outcome:
    """Run Bug1 from ``start`` to ``target`` with a sensor; see the module docstring.

    Parameters
    ----------
    sensor : Sensor
        The only source of knowledge about obstacles.
    start, target : ndarray, shape (2,)
        Configurations in radians.
    step : float
        Lattice step, radians; ``2 pi / step`` must be an integer.
    time_limit : float
        Seconds before Bug1 gives up with ``"timeout"``.
    max_steps : int
        Moves before Bug1 gives up with ``"failed"``.

    Returns
    -------
    Bug1Outcome
        ``path`` is unwrapped, start first; it ends on a copy of the target when
        ``status == "solved"``.
    """
    check_lattice(step)
    budget = Budget(time.perf_counter() + time_limit, max_steps)
    path = [np.asarray(start, dtype=float)]
    boundaries: list[Boundary] = []
    target = np.asarray(target, dtype=float)
    goal = path[0] + short_difference(path[0], target)
    shut: set[tuple[int, int]] = set()
    opened: dict[tuple[tuple[int, int], int], bool] = {}
    goal_key = copy_key(goal, target)
    switches = 0

    def outcome(status: str, message: str = "") -> Bug1Outcome:
        return Bug1Outcome(status, np.array(path), boundaries, switches, message)

    while True:
        ended = line_leg(sensor, path, goal, step, budget)
        if ended:
            return outcome(*ended)
        walk, j, stop = walk_boundary(sensor, path[-1], goal - path[-1], step, budget)
        if stop == "enclosed":
            return outcome("no_path", "no free move from the hit point")
        path.extend(walk[1:])
        if stop:
            return outcome(stop, "budget spent on a boundary")
        cycle = walk[j:]
        boundary = Boundary(cycle, cycle[-1] - cycle[0])
        boundaries.append(boundary)
        here = len(cycle) - 1  # the walk ended one period on: step K of the curve
        while True:
            choice = leave_point(boundary, target, lambda k: is_open_copy(k, target, boundaries,
                                                                          shut, opened))
            if choice is None:
                return outcome("no_path", "every copy of the target near by is shut off")
            leave, goal = choice
            # The shorter way along the boundary: to this point, or to it one turn on or back.
            k = len(cycle) - 1
            turns = min(range(here // k - 1, here // k + 2),
                        key=lambda j: abs(boundary.arc_at(leave + j * k) - boundary.arc_at(here)))
            leave, goal = leave + turns * k, goal + turns * boundary.period
            if copy_key(goal, target) != goal_key:
                goal_key = copy_key(goal, target)
                switches += 1
            path.extend(travel(boundary, here, leave))
            here = leave
            d = goal - path[-1]
            first = path[-1] + d * (step / np.abs(d).max()) if d.any() else path[-1]
            if not d.any() or sensor.first_free(path[-1], first[None]) == 0:
                break
            # Blocked toward this copy: by Bug1's argument it lies on the obstacle's side.
            shut.add(copy_key(goal, target))
            stop = budget.spend()
            if stop:
                return outcome(stop, "budget spent choosing a copy of the target")


def bug1(scene: Scene, *, resolution: int = 512, time_limit: float = 10.0) -> PlanResult:
    """Run Bug1 on the scene's task with lattice step ``2 pi / resolution``.

    Returns
    -------
    PlanResult
        ``validity_checks`` counts the sensor's answers; ``details`` gives the step, the
        number of obstacles met with their perimeters and windings, how often Bug1 switched to
        another copy of the target (the bound holds while it heads for one), and the bound
        ``D + 1.5 * sum(perimeters)`` in the paper's metric.
    """
    step = TWO_PI / resolution
    sensor = SceneSensor(scene)
    began = time.perf_counter()
    outcome = bug1_path(sensor, scene.start.config, scene.target.config, step=step,
                        time_limit=time_limit)
    elapsed = time.perf_counter() - began
    perimeters = [b.perimeter for b in outcome.boundaries]
    distance = float(torus_distance(scene.start.config, scene.target.config))
    details = {
        "step": step,
        "obstacles_met": len(outcome.boundaries),
        "perimeters": perimeters,
        "windings": [b.winding for b in outcome.boundaries],
        "target_switches": outcome.target_switches,
        "bound": distance + 1.5 * sum(perimeters),
        "walked_length": path_length(outcome.path) if len(outcome.path) > 1 else 0.0,
    }
    if outcome.message:
        details["message"] = outcome.message
    path = outcome.path if outcome.status == "solved" else None
    known, details["sensing_s"] = known_at_end(scene, outcome.path, sensor, resolution)
    return finish(scene, "bug1", outcome.status, path, elapsed, sensor.queries, known=known,
                  **details)


def known_at_end(scene: Scene, walked: np.ndarray, sensor: SceneSensor,
                 resolution: int) -> tuple[KnownMap, float]:
    """Return what the arm knew at the end of a Bug walk, and the seconds spent finding out.

    Bug decides from its own contact sensor; what the scene's information model makes known
    along the walk (`cspace_assist.core.sensing.known_along`, with the sensor's contacts) is
    reported, timed apart from the planning.
    """
    began = time.perf_counter()
    known = known_along(scene, walked, np.array(sensor.contacts).reshape(-1, 2), resolution)
    return known, time.perf_counter() - began


def bug2_path(sensor: Sensor, start: np.ndarray, target: np.ndarray, *, step: float,
              time_limit: float = 10.0, max_steps: int = 2_000_000) -> Bug1Outcome:
    """Run Bug2 (Lumelsky and Stepanov's M-line rule) on the torus; see `bug2`.

    Parameters and result as `bug1_path`; ``message`` says how a run without a path ended.
    """
    check_lattice(step)
    budget = Budget(time.perf_counter() + time_limit, max_steps)
    path = [np.asarray(start, dtype=float)]
    target = np.asarray(target, dtype=float)
    boundaries: list[Boundary] = []
    shut: set[tuple[int, int]] = set()  # copies proved unreachable
    tried: set[tuple[int, int]] = set()  # copies whose M-line ran round a winding boundary
    opened: dict[tuple[tuple[int, int], int], bool] = {}

    def is_open(key: tuple[int, int]) -> bool:
        return key not in tried and is_open_copy(key, target, boundaries, shut, opened)

    origin = path[0]
    goal = path[0] + short_difference(path[0], target)
    switches = 0

    def outcome(status: str, message: str = "") -> Bug1Outcome:
        return Bug1Outcome(status, np.array(path), boundaries, switches, message)

    while True:
        ended = line_leg(sensor, path, goal, step, budget)
        if ended:
            return outcome(*ended)
        # Follow the boundary with the obstacle on the right; round a boundary that winds round
        # the torus without leaving, the way to the M-line may lie behind: then follow it the
        # other way from here (the M-line moved by the period, so that it lies as it did).
        walk, j, stop = walk_boundary(sensor, path[-1], goal - path[-1], step, budget,
                                      (origin, goal))
        if stop is None and (walk[-1] != walk[j]).any():
            period = walk[-1] - walk[j]
            if not Boundary(walk[j:], period).shuts_off(goal):
                path.extend(walk[1:])
                origin, goal = origin + period, goal + period
                walk, j, stop = walk_boundary(sensor, path[-1], goal - path[-1], step, budget,
                                              (origin, goal), mirrored=True)
        if stop == "enclosed":
            return outcome("no_path", "no free move from the hit point")
        path.extend(walk[1:])
        if stop == "left":
            continue
        if stop:
            return outcome(stop, "budget spent on a boundary")
        # Round the boundary and back without leaving: Bug2's rule proves this copy of T
        # unreachable when the boundary is a closed curve; one that winds round the torus
        # proves it only if the copy lies on the obstacle's side (`Boundary.shuts_off`).
        cycle = walk[j:]
        boundary = Boundary(cycle, cycle[-1] - cycle[0])
        boundaries.append(boundary)
        key = copy_key(goal, target)
        if boundary.closed or boundary.shuts_off(goal):
            shut.add(key)
        else:
            tried.add(key)
        found = nearest_open(path[-1], target, is_open)
        if found is None:
            if tried - shut:
                return outcome("failed", "the M-lines to the copies of the target near by ran "
                                         "round boundaries that wind round the torus")
            return outcome("no_path", "Bug2's rule shuts off every copy of the target near by")
        origin, goal = path[-1], found
        switches += 1


def bug2(scene: Scene, *, resolution: int = 512, time_limit: float = 10.0) -> PlanResult:
    """Run Bug2 on the scene's task with lattice step ``2 pi / resolution``.

    Bug2 heads along the M-line, the straight line from where it began to the nearest copy of
    the target T on the unwrapped torus; on a hit it follows the boundary (obstacle on the
    right, as `bug1`) until it meets the M-line nearer to T than the hit point with a free way
    toward T, and leaves there. Back round the boundary without leaving, T's copy is
    unreachable by Bug2's rule (for a boundary that winds round the torus, only if the copy is
    on the obstacle's side); Bug2 then takes a new M-line from where it is to the nearest copy
    not shut off, and reports ``"no_path"`` when every copy near by is shut off. Its decisions
    use its contact sensor only (`SceneSensor`); ``known`` is what the scene's information
    model made known along the walk, timed apart as ``details["sensing_s"]``.
    """
    step = TWO_PI / resolution
    sensor = SceneSensor(scene)
    began = time.perf_counter()
    outcome = bug2_path(sensor, scene.start.config, scene.target.config, step=step,
                        time_limit=time_limit)
    elapsed = time.perf_counter() - began
    details: dict[str, object] = {
        "step": step,
        "obstacles_circled": len(outcome.boundaries),
        "m_lines": outcome.target_switches + 1,
        "walked_length": path_length(outcome.path) if len(outcome.path) > 1 else 0.0,
    }
    if outcome.message:
        details["message"] = outcome.message
    path = outcome.path if outcome.status == "solved" else None
    known, details["sensing_s"] = known_at_end(scene, outcome.path, sensor, resolution)
    return finish(scene, "bug2", outcome.status, path, elapsed, sensor.queries, known=known,
                  **details)
