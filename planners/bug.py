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
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from cspace_assist.core.collision import (
    CONTACT_MARGIN,
    certificate_arguments,
    clearance_reader,
    motion_coefficients,
    motion_reach,
    segments_are_free,
)
from cspace_assist.core.scene import Scene
from cspace_assist.core.sensing import SENSING_STEP, KnownMap, known_along
from cspace_assist.core.torus import (
    TWO_PI,
    arc_lengths,
    path_length,
    short_difference,
    torus_distance,
)

from .bug_walk import CLOSED, ENCLOSED, GOING, LEFT, MOVES, SCAN, BoundaryWalk, walk_chunk
from .result import PlanResult, finish

__all__ = ["Bug1Outcome", "PointSensor", "SceneSensor", "Sensor", "bug1", "bug1_path", "bug2",
           "bug2_path"]

#: The eight lattice moves (`planners.bug_walk.MOVES`) as unit vectors.
_MOVE_UNITS = MOVES / np.linalg.norm(MOVES, axis=1, keepdims=True)
_BATCH = 32
#: A move is checked only if each end's clearance covers at least this share of it.
_MIN_REACH = 0.25
#: Rounding slack on the covering test, in units of the move.
_SLACK = 1e-9


class Sensor(Protocol):
    """What Bug1 may ask: whether short moves from where it is are free.

    ``queries`` counts the collision questions asked so far.
    """

    queries: int

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Return the first of ``candidates`` (K, 2) reachable from ``p`` freely, or -1."""
        ...

    def first_blocked(self, points: np.ndarray) -> int:
        """Return the first ``k`` whose move ``points[k] -> points[k + 1]`` is blocked, or -1."""
        ...


class PointSensor:
    """A sensor from a plain validity function of configurations (K, 2) -> bool (K,).

    A move counts as free when its end is free: the lattice step is the resolution.
    """

    def __init__(self, is_free: Callable[[np.ndarray], np.ndarray]):
        self._is_free = is_free
        self.queries = 0

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Return the first candidate that is free, or -1."""
        self.queries += len(candidates)
        free = np.flatnonzero(np.asarray(self._is_free(candidates), dtype=bool))
        return int(free[0]) if len(free) else -1

    def first_blocked(self, points: np.ndarray) -> int:
        """Return the first ``k`` with ``points[k + 1]`` not free, or -1."""
        self.queries += len(points) - 1
        blocked = np.flatnonzero(~np.asarray(self._is_free(points[1:]), dtype=bool))
        return int(blocked[0]) if len(blocked) else -1


class SceneSensor:
    """The sensor of a scene: a move is free only when the certified check would accept it.

    It reads the clearance of each configuration it is asked about (one query each, cached).
    A move ``a -> b`` is certified at once when the two end clearances cover it, by the bound of
    `cspace_assist.core.collision.segments_are_free`; when they do not but both ends are clear, the
    move gets the full certified check (one more query).
    """

    def __init__(self, scene: Scene):
        self.scene = scene
        self.queries = 0
        #: Where moves were refused (what a tactile arm feels): the first refused end of a
        #: question, kept when `SENSING_STEP` or more from the last kept (bounded by the walk).
        self.contacts: list[tuple[float, float]] = []
        self._clearance: dict[tuple[float, float], np.ndarray] = {}
        self._clearances_of = clearance_reader(scene)
        # motion_bounds of a two-link move (d1, d2): (c11 |d1|, c12 |d1| + c22 |d2|)
        (self._c11, self._c12), (_, self._c22) = motion_coefficients(scene.arm).tolist()
        self._walk_arguments = certificate_arguments(scene)
        self._walk_rule = np.array([self._c11, self._c12, self._c22, _MIN_REACH, _SLACK,
                                    CONTACT_MARGIN])

    def _read(self, keys: list[tuple[float, float]]) -> None:
        """Read and cache the clearances of the configurations not read yet."""
        missing = [k for k in dict.fromkeys(keys) if k not in self._clearance]
        if missing:
            self.queries += len(missing)
            found = self._clearances_of(np.array(missing)).tolist()
            self._clearance.update(zip(missing, found, strict=True))

    def _clearances(self, qs: np.ndarray) -> np.ndarray:
        keys = list(map(tuple, qs.tolist()))
        self._read(keys)
        return np.array([self._clearance[k] for k in keys])

    def _moves(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the masks (certified, unsure) of moves a -> b, each of shape (K,).

        A move is certified when its end clearances cover it
        (`cspace_assist.core.collision.motion_reach`). It is "unsure", and worth the full check,
        when each end's clearance covers at least a quarter of the move; a move with an end
        closer to contact than that is refused unchecked, which keeps Bug1 a fraction of a step
        off the boundary instead of grazing it.
        """
        arm = self.scene.arm
        ca, cb = self._clearances(a), self._clearances(b)
        d = b - a
        ra, rb = motion_reach(arm, ca, d), motion_reach(arm, cb, d)
        clear = (ra >= _MIN_REACH) & (rb >= _MIN_REACH)
        certified = clear & (ra + rb >= 1.0 + _SLACK)
        return certified, clear & ~certified

    def _felt(self, q: tuple[float, float]) -> None:
        if not self.contacts or max(abs(q[0] - self.contacts[-1][0]),
                                    abs(q[1] - self.contacts[-1][1])) >= SENSING_STEP:
            self.contacts.append(q)

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Return the first candidate reachable from ``p`` by a certified move, or -1.

        The test of `_moves` in scalar arithmetic (it runs once per boundary step), with the
        midpoint read when the ends leave a gap; the unsure moves before the first certified
        one get the full check in one batch.
        """
        c11, c12, c22 = self._c11, self._c12, self._c22
        here, points = tuple(p.tolist()), list(map(tuple, candidates.tolist()))
        self._read([here, *points])
        (px, py), cp = here, self._clearance[here]
        certified, unsure = len(points), []
        for i, (qx, qy) in enumerate(points):
            d1, d2 = abs(qx - px), abs(qy - py)
            bounds = (c11 * d1, c12 * d1 + c22 * d2)  # motion_bounds, in scalar arithmetic
            rb = _reach(self._clearance[(qx, qy)], bounds)
            if rb < _MIN_REACH:
                continue
            ra = _reach(cp, bounds)
            if ra < _MIN_REACH:
                continue
            if ra + rb < 1.0 + _SLACK:
                # The ends leave a gap: the midpoint's clearance may close it (the certified
                # check's second round), else the move gets the full check below.
                mid = ((px + qx) / 2, (py + qy) / 2)
                self._read([mid])
                cm = self._clearance[mid]
                rm = _reach(cm, bounds)
                if not (min(cm) >= CONTACT_MARGIN and ra + rm >= 0.5 + _SLACK
                        and rm + rb >= 0.5 + _SLACK):
                    unsure.append(i)
                    continue
            certified = i
            break
        if unsure:
            self.queries += len(unsure)
            ok = segments_are_free(self.scene, np.broadcast_to(p, (len(unsure), 2)),
                                   candidates[unsure])
            if ok.any():
                certified = min(certified, unsure[int(np.argmax(ok))])
        if certified > 0:
            self._felt(points[0])
        return certified if certified < len(points) else -1

    def follow_boundary(self, hit: np.ndarray, first_move: int, step: float, budget: _Budget,
                        line: np.ndarray | None = None,
                        flip: float = 1.0) -> tuple[np.ndarray, int, str | None] | None:
        """Follow a boundary as `_follow_boundary` does, compiled (`planners.bug_walk`).

        The same moves and the same result; None where the kernels do not check the scene
        (then `_follow_boundary` walks in Python). ``first_move``: the index of the blocked
        heading among the eight moves; ``line``: Bug2's leave rule (`_m_line`), None for
        none; ``flip``: -1 to walk in the mirror (``hit``, ``line`` and the result in it).
        """
        if self._walk_arguments is None:
            return None
        walk = BoundaryWalk(np.asarray(hit, dtype=float), first_move, step, flip,
                            np.empty(0) if line is None else line)
        while True:
            last = self.contacts[-1] if self.contacts else (math.nan, math.nan)
            felt, status, closing, taken, queries = walk_chunk(
                walk, budget.max_steps - budget.steps, self._walk_arguments, self._walk_rule,
                np.array(last), SENSING_STEP)
            self.queries += queries
            self.contacts.extend(map(tuple, felt.tolist()))
            stop = budget.spend(taken) if taken else None
            if status == CLOSED:
                return walk.points(), closing, None
            if status == ENCLOSED and walk.walked == 0:
                return hit[None, :], 0, "enclosed"
            if status != GOING or stop:
                ended = {ENCLOSED: "enclosed", LEFT: "left"}.get(status, stop)
                return walk.points(), walk.walked, ended

    def first_blocked(self, points: np.ndarray) -> int:
        """Return the first ``k`` whose move is not certified free, or -1."""
        certified, unsure = self._moves(points[:-1], points[1:])
        ask = np.flatnonzero(unsure)
        if len(ask):
            self.queries += len(ask)
            certified[ask] = segments_are_free(self.scene, points[:-1][ask], points[1:][ask])
        blocked = np.flatnonzero(~certified)
        if len(blocked):
            self._felt(tuple(points[blocked[0] + 1].tolist()))
            return int(blocked[0])
        return -1


def _reach(clearances: list[float], bounds: tuple[float, float]) -> float:
    """Scalar `cspace_assist.core.collision.motion_reach` of one configuration for one move."""
    half = CONTACT_MARGIN / 2
    (c1, c2), (m1, m2) = clearances, bounds
    r1 = (c1 - half) / m1 if m1 > 0 else (math.inf if c1 >= half else -math.inf)
    r2 = (c2 - half) / m2 if m2 > 0 else (math.inf if c2 >= half else -math.inf)
    return r1 if r1 < r2 else r2


@dataclass
class _Boundary:
    """One boundary met: a closed curve, or one period of an endless one.

    ``points``: the cycle walked, (K + 1, 2), ``points[-1] = points[0] + period``; ``period``:
    ``2 pi w`` (zero for a closed curve); ``perimeter``: the cycle's length in the paper's metric.
    """

    points: np.ndarray
    period: np.ndarray

    @property
    def closed(self) -> bool:
        return not self.period.any()

    @property
    def winding(self) -> tuple[int, int]:
        w = np.round(self.period / TWO_PI).astype(int)
        return int(w[0]), int(w[1])

    @property
    def perimeter(self) -> float:
        return float(arc_lengths(self.points)[-1])

    def position(self, s: int) -> np.ndarray:
        """Return the point ``s`` steps along the curve from ``points[0]`` (any integer ``s``)."""
        turns, i = divmod(s, len(self.points) - 1)
        return self.points[i] + turns * self.period

    def arc_at(self, s: int) -> float:
        """Return the length along the curve from ``points[0]`` to step ``s`` (signed)."""
        arc = arc_lengths(self.points)
        turns, i = divmod(s, len(self.points) - 1)
        return float(turns * arc[-1] + arc[i])

    def shuts_off(self, x: np.ndarray) -> bool:
        """Return whether ``x`` lies on the obstacle's side of this boundary (see module)."""
        pts = self.points[:-1]
        if self.closed:
            if _signed_area(pts) >= 0:  # counter-clockwise: Bug1 is shut in, x must be inside
                return _winding_number(pts, x) == 0
            # Clockwise round an obstacle: a copy of x inside any copy of the curve means that
            # every copy of x is inside a copy of the curve.
            lo = np.floor((pts.min(axis=0) - x) / TWO_PI).astype(int)
            hi = np.ceil((pts.max(axis=0) - x) / TWO_PI).astype(int)
            return any(_winding_number(pts, x + TWO_PI * np.array([i, j])) != 0
                       for i in range(lo[0], hi[0] + 1) for j in range(lo[1], hi[1] + 1))
        # The endless curve over three periods, closed far off to its right; x moved by whole
        # periods next to the middle one. Inside that polygon means right of the curve.
        along = self.period / (self.period @ self.period)
        x = x - np.round((x - pts.mean(axis=0)) @ along) * self.period
        curve = np.concatenate([pts - self.period, pts, pts + self.period,
                                pts[:1] + 2 * self.period])
        right = np.array([self.period[1], -self.period[0]]) / np.linalg.norm(self.period)
        far = 100.0 * right
        polygon = np.concatenate([curve, [curve[-1] + far, curve[0] + far]])
        return _winding_number(polygon, x) != 0


def _winding_number(polygon: np.ndarray, x: np.ndarray) -> int:
    """Winding number of the closed polygon (K, 2) round the point ``x``."""
    angles = np.arctan2(polygon[:, 1] - x[1], polygon[:, 0] - x[0])
    turns = short_difference(angles, np.roll(angles, -1))
    return int(np.round(turns.sum() / TWO_PI))


def _signed_area(polygon: np.ndarray) -> float:
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@dataclass
class Bug1Outcome:
    """The raw outcome of `bug1_path`: status, the path (N, 2) and the boundaries met."""

    status: str
    path: np.ndarray
    boundaries: list[_Boundary]
    target_switches: int
    message: str = ""


class _Budget:
    def __init__(self, deadline: float, max_steps: int):
        self.deadline, self.max_steps, self.steps = deadline, max_steps, 0

    def spend(self, n: int = 1) -> str | None:
        self.steps += n
        if self.steps > self.max_steps:
            return "failed"
        if self.steps % 256 < n and time.perf_counter() > self.deadline:
            return "timeout"
        return None


def _walk_line(sensor: Sensor, p: np.ndarray, d: np.ndarray,
               step: float) -> tuple[list[np.ndarray], bool]:
    """Walk from ``p`` along displacement ``d`` until blocked; return the points and success."""
    n = max(1, math.ceil(np.abs(d).max() / step))
    points: list[np.ndarray] = []
    for first in range(1, n + 1, _BATCH):
        ks = np.arange(first - 1, min(first + _BATCH, n + 1))
        qs = p + d * (ks / n)[:, None]
        qs[0] = points[-1] if points else p
        blocked = sensor.first_blocked(qs)
        if blocked >= 0:
            points.extend(qs[1: blocked + 1])
            return points, False
        points.extend(qs[1:])
    return points, True


Point = tuple[float, float]


def _follow_boundary(sensor: Sensor, hit: np.ndarray, heading: np.ndarray, step: float,
                     budget: _Budget, leave: Callable[[Point, Point], bool] | None = None
                     ) -> tuple[np.ndarray, int, str | None]:
    """Follow the boundary from ``hit`` with the obstacle on the right, until the walk repeats.

    Returns the walked points (K, 2) unwrapped (``points[0]`` is the hit point), the index ``j``
    at which the walk closed (``points[-1]`` is ``points[j]`` modulo 2pi), and a status:
    None, ``"enclosed"`` (no free move at all), ``"left"`` (``leave(previous, point)`` said
    so after a move: Bug2's leave rule) or the budget's.
    """
    k0 = int(np.argmax(_MOVE_UNITS @ heading))
    m = round(TWO_PI / step)

    def first_free(a: int, b: int, moves: list[int]) -> int:
        """Return the first of ``moves`` (direction indices) free from cell (a, b), or -1."""
        cell = np.array([a, b])
        i = sensor.first_free(hit + step * cell, hit + step * (cell + MOVES[moves]))
        return moves[i] if i >= 0 else -1

    hx, hy = float(hit[0]), float(hit[1])
    # Turn left from the blocked heading: the first free move counter-clockwise from it.
    k = first_free(0, 0, [(k0 + i) % 8 for i in range(8)])
    if k < 0:
        return hit[None, :], 0, "enclosed"
    a = b = 0
    cells = [(0, 0)]
    seen: dict[tuple[int, int, int], int] = {}
    while True:
        a, b = a + int(MOVES[k][0]), b + int(MOVES[k][1])
        cells.append((a, b))
        if leave is not None and leave((hx + step * cells[-2][0], hy + step * cells[-2][1]),
                                       (hx + step * a, hy + step * b)):
            return hit + step * np.array(cells, dtype=float), len(cells) - 1, "left"
        state = (a % m, b % m, k)
        if state in seen:
            return hit + step * np.array(cells, dtype=float), seen[state], None
        seen[state] = len(cells) - 1
        stop = budget.spend()
        if stop:
            return hit + step * np.array(cells, dtype=float), len(cells) - 1, stop
        k = first_free(a, b, [(k + s) % 8 for s in SCAN.tolist()])
        if k < 0:
            return hit + step * np.array(cells, dtype=float), len(cells) - 1, "enclosed"


def _walk_boundary(sensor: Sensor, hit: np.ndarray, heading: np.ndarray, step: float,
                   budget: _Budget, m_line: tuple[np.ndarray, np.ndarray] | None = None,
                   mirrored: bool = False) -> tuple[np.ndarray, int, str | None]:
    """Follow the boundary from ``hit`` as `_follow_boundary` does, compiled where it can be.

    With the obstacle on the right, or with ``mirrored`` on the left (the walk then runs in
    the mirror ``(theta1, -theta2)``); ``heading`` (2,) is the blocked direction; ``m_line``
    (origin, goal): Bug2's leave rule for that M-line. The scene's sensor walks compiled
    (`SceneSensor.follow_boundary`), any other in Python; the same moves either way.
    """
    flip = _FLIP if mirrored else np.ones(2)
    hit, heading = hit * flip, heading * flip
    heading = heading / np.abs(heading).max()
    line = None if m_line is None else _m_line(m_line[0] * flip, m_line[1] * flip, hit)
    if isinstance(sensor, SceneSensor):
        walked = sensor.follow_boundary(hit, int(np.argmax(_MOVE_UNITS @ heading)), step,
                                        budget, line, float(flip[1]))
        if walked is not None:
            walk, j, stop = walked
            return walk * flip, j, stop
    seen = _Mirrored(sensor) if mirrored else sensor
    leave = None if line is None else _m_line_leave(seen, line, step)
    walk, j, stop = _follow_boundary(seen, hit, heading, step, budget, leave)
    return walk * flip, j, stop


def _travel(boundary: _Boundary, s_from: int, s_to: int) -> list[np.ndarray]:
    """Return the points along the boundary from step ``s_from`` (excluded) to ``s_to``."""
    direction = 1 if s_to >= s_from else -1
    return [boundary.position(s) for s in range(s_from + direction, s_to + direction, direction)]


def _copy_key(x: np.ndarray, target: np.ndarray) -> tuple[int, int]:
    """Which copy ``target + 2 pi k`` of the target ``x`` is: the integer pair ``k``."""
    k = np.round((x - target) / TWO_PI).astype(int)
    return int(k[0]), int(k[1])


def _is_open(key: tuple[int, int], target: np.ndarray, boundaries: list[_Boundary],
             shut: set[tuple[int, int]], opened: dict[tuple[tuple[int, int], int], bool]) -> bool:
    """Whether the copy ``key`` of the target is shut off by no boundary met so far."""
    if key in shut:
        return False
    cached = opened.get((key, len(boundaries)))
    if cached is None:
        x = target + TWO_PI * np.array(key)
        cached = not any(b.shuts_off(x) for b in boundaries)
        opened[(key, len(boundaries))] = cached
    return cached


def _leave_point(boundary: _Boundary, target: np.ndarray,
                 is_open: Callable[[tuple[int, int]], bool]) -> tuple[int, np.ndarray] | None:
    """Return the step of the boundary nearest to an open copy of the target, and that copy.

    Looks at the curve's points (one period) and, for each, the nine copies round its nearest
    one; None when all of those are shut off.
    """
    pts = boundary.points[:-1]
    nearest = pts + short_difference(pts, target)
    shifts = TWO_PI * np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)])
    copies = (nearest[:, None, :] + shifts[None, :, :]).reshape(-1, 2)
    dist = np.abs(copies - np.repeat(pts, len(shifts), axis=0)).sum(axis=1)
    order = np.argsort(dist, kind="stable")
    keys = np.round((copies[order] - target) / TWO_PI).astype(np.int64)  # as _copy_key
    # Whether a copy is open depends on its key alone: ask once per key, nearest first.
    span = int(np.abs(keys).max()) * 2 + 1
    _, first = np.unique(keys[:, 0] * span + keys[:, 1], return_index=True)
    for i in np.sort(first):
        if is_open((int(keys[i, 0]), int(keys[i, 1]))):
            return int(order[i]) // len(shifts), copies[order[i]]
    return None


def _check_lattice(step: float) -> None:
    """Raise ValueError unless the lattice of ``step`` closes round the torus."""
    m = TWO_PI / step
    if abs(m - round(m)) > 1e-9:
        raise ValueError(f"2 pi / step must be an integer, got {m}")


def _line_leg(sensor: Sensor, path: list[np.ndarray], goal: np.ndarray, step: float,
              budget: _Budget) -> tuple[str, str] | None:
    """Walk from ``path[-1]`` straight toward ``goal``, extending ``path`` (Bug1 and Bug2).

    Returns how the run ends, ``(status, message)``: reached, or the budget spent; None when
    the walk hit an obstacle at ``path[-1]``.
    """
    points, arrived = _walk_line(sensor, path[-1], goal - path[-1], step)
    path.extend(points)
    if arrived:
        return "solved", ""
    stop = budget.spend(len(points))
    return (stop, "budget spent on a line") if stop else None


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
    _check_lattice(step)
    budget = _Budget(time.perf_counter() + time_limit, max_steps)
    path = [np.asarray(start, dtype=float)]
    boundaries: list[_Boundary] = []
    target = np.asarray(target, dtype=float)
    goal = path[0] + short_difference(path[0], target)
    shut: set[tuple[int, int]] = set()
    opened: dict[tuple[tuple[int, int], int], bool] = {}
    goal_key = _copy_key(goal, target)
    switches = 0

    def outcome(status: str, message: str = "") -> Bug1Outcome:
        return Bug1Outcome(status, np.array(path), boundaries, switches, message)

    while True:
        ended = _line_leg(sensor, path, goal, step, budget)
        if ended:
            return outcome(*ended)
        walk, j, stop = _walk_boundary(sensor, path[-1], goal - path[-1], step, budget)
        if stop == "enclosed":
            return outcome("no_path", "no free move from the hit point")
        path.extend(walk[1:])
        if stop:
            return outcome(stop, "budget spent on a boundary")
        cycle = walk[j:]
        boundary = _Boundary(cycle, cycle[-1] - cycle[0])
        boundaries.append(boundary)
        here = len(cycle) - 1  # the walk ended one period on: step K of the curve
        while True:
            choice = _leave_point(boundary, target, lambda k: _is_open(k, target, boundaries,
                                                                         shut, opened))
            if choice is None:
                return outcome("no_path", "every copy of the target near by is shut off")
            leave, goal = choice
            # The shorter way along the boundary: to this point, or to it one turn on or back.
            k = len(cycle) - 1
            turns = min(range(here // k - 1, here // k + 2),
                        key=lambda j: abs(boundary.arc_at(leave + j * k) - boundary.arc_at(here)))
            leave, goal = leave + turns * k, goal + turns * boundary.period
            if _copy_key(goal, target) != goal_key:
                goal_key = _copy_key(goal, target)
                switches += 1
            path.extend(_travel(boundary, here, leave))
            here = leave
            d = goal - path[-1]
            first = path[-1] + d * (step / np.abs(d).max()) if d.any() else path[-1]
            if not d.any() or sensor.first_free(path[-1], first[None]) == 0:
                break
            # Blocked toward this copy: by Bug1's argument it lies on the obstacle's side.
            shut.add(_copy_key(goal, target))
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
    known, details["sensing_s"] = _known(scene, outcome.path, sensor, resolution)
    return finish(scene, "bug1", outcome.status, path, elapsed, sensor.queries, known=known,
                  **details)


def _known(scene: Scene, walked: np.ndarray, sensor: SceneSensor,
           resolution: int) -> tuple[KnownMap, float]:
    """Return what the arm knew at the end of a Bug walk, and the seconds spent finding out.

    Bug decides from its own contact sensor; what the scene's information model makes known
    along the walk (`cspace_assist.core.sensing.known_along`, with the sensor's contacts) is
    reported, timed apart from the planning.
    """
    began = time.perf_counter()
    known = known_along(scene, walked, np.array(sensor.contacts).reshape(-1, 2), resolution)
    return known, time.perf_counter() - began


def _m_line(origin: np.ndarray, goal: np.ndarray, hit: np.ndarray) -> np.ndarray:
    """Return Bug2's M-line ``origin -> goal`` after a hit at ``hit``, for its leave rule.

    ``(ox, oy, gx, gy, ux, uy, length, hit_gap)``: the ends, the unit direction, the length
    and the hit point's distance to the goal; shape (8,).
    """
    (ox, oy), (gx, gy) = origin.tolist(), goal.tolist()
    length = math.hypot(gx - ox, gy - oy)
    ux, uy = ((gx - ox) / length, (gy - oy) / length) if length > 0 else (0.0, 0.0)
    return np.array([ox, oy, gx, gy, ux, uy, length, math.hypot(gx - hit[0], gy - hit[1])])


def _m_line_leave(sensor: Sensor, line: np.ndarray,
                  step: float) -> Callable[[Point, Point], bool]:
    """Return Bug2's leave rule for an M-line (`_m_line`).

    A boundary move ``p -> q`` leaves when it meets the M-line (crosses it, or ends within
    half a step of it) between its ends, at a point at least a step nearer to the goal than
    the hit point, and the first step from ``q`` toward the goal is free. Scalar arithmetic:
    it is asked at every step of a boundary walk (`planners.bug_walk` does the same, compiled).
    """
    ox, oy, gx, gy, ux, uy, length, hit_gap = line.tolist()

    def leave(p: Point, q: Point) -> bool:
        side_p = (p[1] - oy) * ux - (p[0] - ox) * uy  # the normal (-uy, ux)
        side_q = (q[1] - oy) * ux - (q[0] - ox) * uy
        if side_p * side_q > 0 and abs(side_q) > step / 2:
            return False
        along = (q[0] - ox) * ux + (q[1] - oy) * uy
        dx, dy = gx - q[0], gy - q[1]
        if not 0.0 <= along <= length or math.sqrt(dx * dx + dy * dy) > hit_gap - step:
            return False
        span = max(abs(dx), abs(dy))
        if span == 0.0:
            return True  # on the goal
        first = (q[0] + dx * (step / span), q[1] + dy * (step / span))
        return sensor.first_free(np.array(q), np.array([first])) == 0

    return leave


def _nearest_open(here: np.ndarray, target: np.ndarray,
                  is_open: Callable[[tuple[int, int]], bool]) -> np.ndarray | None:
    """Return the nearest copy of ``target`` to ``here`` that is open, among the nine near."""
    nearest = here + short_difference(here, target)
    shifts = TWO_PI * np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)])
    copies = nearest + shifts
    for k in np.argsort(np.linalg.norm(copies - here, axis=1), kind="stable"):
        if is_open(_copy_key(copies[k], target)):
            return copies[k]
    return None


def bug2_path(sensor: Sensor, start: np.ndarray, target: np.ndarray, *, step: float,
              time_limit: float = 10.0, max_steps: int = 2_000_000) -> Bug1Outcome:
    """Run Bug2 (Lumelsky and Stepanov's M-line rule) on the torus; see `bug2`.

    Parameters and result as `bug1_path`; ``message`` says how a run without a path ended.
    """
    _check_lattice(step)
    budget = _Budget(time.perf_counter() + time_limit, max_steps)
    path = [np.asarray(start, dtype=float)]
    target = np.asarray(target, dtype=float)
    boundaries: list[_Boundary] = []
    shut: set[tuple[int, int]] = set()  # copies proved unreachable
    tried: set[tuple[int, int]] = set()  # copies whose M-line ran round a winding boundary
    opened: dict[tuple[tuple[int, int], int], bool] = {}

    def is_open(key: tuple[int, int]) -> bool:
        return key not in tried and _is_open(key, target, boundaries, shut, opened)

    origin = path[0]
    goal = path[0] + short_difference(path[0], target)
    switches = 0

    def outcome(status: str, message: str = "") -> Bug1Outcome:
        return Bug1Outcome(status, np.array(path), boundaries, switches, message)

    while True:
        ended = _line_leg(sensor, path, goal, step, budget)
        if ended:
            return outcome(*ended)
        # Follow the boundary with the obstacle on the right; round a boundary that winds round
        # the torus without leaving, the way to the M-line may lie behind: then follow it the
        # other way from here (the M-line moved by the period, so that it lies as it did).
        walk, j, stop = _walk_boundary(sensor, path[-1], goal - path[-1], step, budget,
                                       (origin, goal))
        if stop is None and (walk[-1] != walk[j]).any():
            period = walk[-1] - walk[j]
            if not _Boundary(walk[j:], period).shuts_off(goal):
                path.extend(walk[1:])
                origin, goal = origin + period, goal + period
                walk, j, stop = _walk_boundary(sensor, path[-1], goal - path[-1], step, budget,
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
        # proves it only if the copy lies on the obstacle's side (`_Boundary.shuts_off`).
        cycle = walk[j:]
        boundary = _Boundary(cycle, cycle[-1] - cycle[0])
        boundaries.append(boundary)
        key = _copy_key(goal, target)
        if boundary.closed or boundary.shuts_off(goal):
            shut.add(key)
        else:
            tried.add(key)
        found = _nearest_open(path[-1], target, is_open)
        if found is None:
            if tried - shut:
                return outcome("failed", "the M-lines to the copies of the target near by ran "
                                         "round boundaries that wind round the torus")
            return outcome("no_path", "Bug2's rule shuts off every copy of the target near by")
        origin, goal = path[-1], found
        switches += 1


class _Mirrored:
    """A sensor seen in the mirror ``(theta1, theta2) -> (theta1, -theta2)``.

    Following a boundary with the obstacle on the right in the mirror follows it with the
    obstacle on the left in the scene.
    """

    def __init__(self, sensor: Sensor):
        self._sensor = sensor

    @property
    def queries(self) -> int:
        return self._sensor.queries

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        return self._sensor.first_free(p * _FLIP, candidates * _FLIP)

    def first_blocked(self, points: np.ndarray) -> int:
        return self._sensor.first_blocked(points * _FLIP)


_FLIP = np.array([1.0, -1.0])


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
    known, details["sensing_s"] = _known(scene, outcome.path, sensor, resolution)
    return finish(scene, "bug2", outcome.status, path, elapsed, sensor.queries, known=known,
                  **details)
