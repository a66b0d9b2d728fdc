"""The bugs' walks: along a line until blocked, and round a boundary on the lattice.

The boundary is followed on a lattice of step ``h = 2 pi / M`` anchored at the hit point, so
the lattice closes round the torus and every boundary walk returns to a state it has been in:
the walk always ends (`follow_boundary`). With the scene's sensor the walk runs compiled
(`planners.bug_walk`, the same moves), with any other in Python (`walk_boundary` chooses).
Bug2's leave rule for its M-line (`m_line`, `m_line_leave`) stops a walk where it meets the
line; a walk in the mirror ``(theta1, -theta2)`` (`Mirrored`) keeps the obstacle on the left.
A walk spends a `Budget` of steps and time.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from cspace_assist.core.torus import (
    TWO_PI,
)

from .bug_boundary import Boundary
from .bug_sensors import SceneSensor, Sensor
from .bug_walk import MOVES, SCAN

__all__ = ["BATCH", "FLIP", "MOVE_UNITS", "Budget", "Mirrored", "Point", "check_lattice",
           "follow_boundary", "line_leg", "m_line", "m_line_leave", "travel", "walk_boundary",
           "walk_line"]


#: The eight lattice moves (`planners.bug_walk.MOVES`) as unit vectors.
MOVE_UNITS = MOVES / np.linalg.norm(MOVES, axis=1, keepdims=True)

#: Points of a line walk asked of the sensor at once.
BATCH = 32


class Budget:
    """What a run may spend: steps (``max_steps``) until a time (``deadline``, perf_counter s)."""

    def __init__(self, deadline: float, max_steps: int):
        self.deadline, self.max_steps, self.steps = deadline, max_steps, 0

    def spend(self, n: int = 1) -> str | None:
        """Spend ``n`` steps; return ``"failed"`` or ``"timeout"`` when spent, else None."""
        self.steps += n
        if self.steps > self.max_steps:
            return "failed"
        if self.steps % 256 < n and time.perf_counter() > self.deadline:
            return "timeout"
        return None


def walk_line(sensor: Sensor, p: np.ndarray, d: np.ndarray,
              step: float) -> tuple[list[np.ndarray], bool]:
    """Walk from ``p`` along displacement ``d`` until blocked; return the points and success."""
    n = max(1, math.ceil(np.abs(d).max() / step))
    points: list[np.ndarray] = []
    for first in range(1, n + 1, BATCH):
        ks = np.arange(first - 1, min(first + BATCH, n + 1))
        qs = p + d * (ks / n)[:, None]
        qs[0] = points[-1] if points else p
        blocked = sensor.first_blocked(qs)
        if blocked >= 0:
            points.extend(qs[1: blocked + 1])
            return points, False
        points.extend(qs[1:])
    return points, True


Point = tuple[float, float]


def follow_boundary(sensor: Sensor, hit: np.ndarray, heading: np.ndarray, step: float,
                    budget: Budget, leave: Callable[[Point, Point], bool] | None = None
                    ) -> tuple[np.ndarray, int, str | None]:
    """Follow the boundary from ``hit`` with the obstacle on the right, until the walk repeats.

    Returns the walked points (K, 2) unwrapped (``points[0]`` is the hit point), the index ``j``
    at which the walk closed (``points[-1]`` is ``points[j]`` modulo 2pi), and a status:
    None, ``"enclosed"`` (no free move at all), ``"left"`` (``leave(previous, point)`` said
    so after a move: Bug2's leave rule) or the budget's.
    """
    k0 = int(np.argmax(MOVE_UNITS @ heading))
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


def walk_boundary(sensor: Sensor, hit: np.ndarray, heading: np.ndarray, step: float,
                  budget: Budget, ends: tuple[np.ndarray, np.ndarray] | None = None,
                  mirrored: bool = False) -> tuple[np.ndarray, int, str | None]:
    """Follow the boundary from ``hit`` as `follow_boundary` does, compiled where it can be.

    With the obstacle on the right, or with ``mirrored`` on the left (the walk then runs in
    the mirror ``(theta1, -theta2)``); ``heading`` (2,) is the blocked direction; ``ends``
    (origin, goal) of an M-line: Bug2's leave rule for it. The scene's sensor walks compiled
    (`SceneSensor.follow_boundary`), any other in Python; the same moves either way.
    """
    flip = FLIP if mirrored else np.ones(2)
    hit, heading = hit * flip, heading * flip
    heading = heading / np.abs(heading).max()
    line = None if ends is None else m_line(ends[0] * flip, ends[1] * flip, hit)
    if isinstance(sensor, SceneSensor):
        walked = sensor.follow_boundary(hit, int(np.argmax(MOVE_UNITS @ heading)), step,
                                        budget, line, float(flip[1]))
        if walked is not None:
            walk, j, stop = walked
            return walk * flip, j, stop
    seen = Mirrored(sensor) if mirrored else sensor
    leave = None if line is None else m_line_leave(seen, line, step)
    walk, j, stop = follow_boundary(seen, hit, heading, step, budget, leave)
    return walk * flip, j, stop


def travel(boundary: Boundary, s_from: int, s_to: int) -> list[np.ndarray]:
    """Return the points along the boundary from step ``s_from`` (excluded) to ``s_to``."""
    direction = 1 if s_to >= s_from else -1
    return [boundary.position(s) for s in range(s_from + direction, s_to + direction, direction)]


def check_lattice(step: float) -> None:
    """Raise ValueError unless the lattice of ``step`` closes round the torus."""
    m = TWO_PI / step
    if abs(m - round(m)) > 1e-9:
        raise ValueError(f"2 pi / step must be an integer, got {m}")


def line_leg(sensor: Sensor, path: list[np.ndarray], goal: np.ndarray, step: float,
             budget: Budget) -> tuple[str, str] | None:
    """Walk from ``path[-1]`` straight toward ``goal``, extending ``path`` (Bug1 and Bug2).

    Returns how the run ends, ``(status, message)``: reached, or the budget spent; None when
    the walk hit an obstacle at ``path[-1]``.
    """
    points, arrived = walk_line(sensor, path[-1], goal - path[-1], step)
    path.extend(points)
    if arrived:
        return "solved", ""
    stop = budget.spend(len(points))
    return (stop, "budget spent on a line") if stop else None


def m_line(origin: np.ndarray, goal: np.ndarray, hit: np.ndarray) -> np.ndarray:
    """Return Bug2's M-line ``origin -> goal`` after a hit at ``hit``, for its leave rule.

    ``(ox, oy, gx, gy, ux, uy, length, hit_gap)``: the ends, the unit direction, the length
    and the hit point's distance to the goal; shape (8,).
    """
    (ox, oy), (gx, gy) = origin.tolist(), goal.tolist()
    length = math.hypot(gx - ox, gy - oy)
    ux, uy = ((gx - ox) / length, (gy - oy) / length) if length > 0 else (0.0, 0.0)
    return np.array([ox, oy, gx, gy, ux, uy, length, math.hypot(gx - hit[0], gy - hit[1])])


def m_line_leave(sensor: Sensor, line: np.ndarray,
                 step: float) -> Callable[[Point, Point], bool]:
    """Return Bug2's leave rule for an M-line (`m_line`).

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


class Mirrored:
    """A sensor seen in the mirror ``(theta1, theta2) -> (theta1, -theta2)``.

    Following a boundary with the obstacle on the right in the mirror follows it with the
    obstacle on the left in the scene.
    """

    def __init__(self, sensor: Sensor):
        self._sensor = sensor

    @property
    def queries(self) -> int:
        """Return the questions the sensor was asked."""
        return self._sensor.queries

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Ask the sensor `Sensor.first_free` in the mirror."""
        return self._sensor.first_free(p * FLIP, candidates * FLIP)

    def first_blocked(self, points: np.ndarray) -> int:
        """Ask the sensor `Sensor.first_blocked` in the mirror."""
        return self._sensor.first_blocked(points * FLIP)


#: The mirror ``(theta1, theta2) -> (theta1, -theta2)`` as a factor.
FLIP = np.array([1.0, -1.0])
