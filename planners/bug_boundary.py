"""The torus boundary geometry of the bugs: boundaries met, and the copies of T they shut off.

On the torus the bugs run in the unwrapped plane, where T has a copy ``T + 2 pi k`` for every
integer pair ``k``. A boundary followed on the lattice is a closed curve, or (for an obstacle
that wraps round the torus) one period ``2 pi w`` of an endless curve (`Boundary`). A copy of T
is shut off by a boundary when it lies on the obstacle's side (`Boundary.shuts_off`): inside a
closed curve traced clockwise, outside one traced counter-clockwise, to the right of an endless
one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cspace_assist.core.torus import (
    TWO_PI,
    arc_lengths,
    short_difference,
)

__all__ = ["Boundary", "copy_key", "is_open_copy", "leave_point", "nearest_open", "signed_area",
           "winding_number"]


@dataclass
class Boundary:
    """One boundary met: a closed curve, or one period of an endless one.

    ``points``: the cycle walked, (K + 1, 2), ``points[-1] = points[0] + period``; ``period``:
    ``2 pi w`` (zero for a closed curve); ``perimeter``: the cycle's length in the paper's metric.
    """

    points: np.ndarray
    period: np.ndarray

    @property
    def closed(self) -> bool:
        """Return whether the boundary is a closed curve (it winds round the torus zero times)."""
        return not self.period.any()

    @property
    def winding(self) -> tuple[int, int]:
        """Return the times ``(w1, w2)`` the boundary winds round the torus along each angle."""
        w = np.round(self.period / TWO_PI).astype(int)
        return int(w[0]), int(w[1])

    @property
    def perimeter(self) -> float:
        """Return the length of one cycle in the paper's metric, radians."""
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
            if signed_area(pts) >= 0:  # counter-clockwise: Bug1 is shut in, x must be inside
                return winding_number(pts, x) == 0
            # Clockwise round an obstacle: a copy of x inside any copy of the curve means that
            # every copy of x is inside a copy of the curve.
            lo = np.floor((pts.min(axis=0) - x) / TWO_PI).astype(int)
            hi = np.ceil((pts.max(axis=0) - x) / TWO_PI).astype(int)
            return any(winding_number(pts, x + TWO_PI * np.array([i, j])) != 0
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
        return winding_number(polygon, x) != 0


def winding_number(polygon: np.ndarray, x: np.ndarray) -> int:
    """Winding number of the closed polygon (K, 2) round the point ``x``."""
    angles = np.arctan2(polygon[:, 1] - x[1], polygon[:, 0] - x[0])
    turns = short_difference(angles, np.roll(angles, -1))
    return int(np.round(turns.sum() / TWO_PI))


def signed_area(polygon: np.ndarray) -> float:
    """Return the signed area of a closed polygon (K, 2): positive counter-clockwise."""
    x, y = polygon[:, 0], polygon[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def copy_key(x: np.ndarray, target: np.ndarray) -> tuple[int, int]:
    """Which copy ``target + 2 pi k`` of the target ``x`` is: the integer pair ``k``."""
    k = np.round((x - target) / TWO_PI).astype(int)
    return int(k[0]), int(k[1])


def is_open_copy(key: tuple[int, int], target: np.ndarray, boundaries: list[Boundary],
                 shut: set[tuple[int, int]],
                 opened: dict[tuple[tuple[int, int], int], bool]) -> bool:
    """Whether the copy ``key`` of the target is shut off by no boundary met so far."""
    if key in shut:
        return False
    cached = opened.get((key, len(boundaries)))
    if cached is None:
        x = target + TWO_PI * np.array(key)
        cached = not any(b.shuts_off(x) for b in boundaries)
        opened[(key, len(boundaries))] = cached
    return cached


def leave_point(boundary: Boundary, target: np.ndarray,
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
    keys = np.round((copies[order] - target) / TWO_PI).astype(np.int64)  # as copy_key
    # Whether a copy is open depends on its key alone: ask once per key, nearest first.
    span = int(np.abs(keys).max()) * 2 + 1
    _, first = np.unique(keys[:, 0] * span + keys[:, 1], return_index=True)
    for i in np.sort(first):
        if is_open((int(keys[i, 0]), int(keys[i, 1]))):
            return int(order[i]) // len(shifts), copies[order[i]]
    return None


def nearest_open(here: np.ndarray, target: np.ndarray,
                 is_open: Callable[[tuple[int, int]], bool]) -> np.ndarray | None:
    """Return the nearest copy of ``target`` to ``here`` that is open, among the nine near."""
    nearest = here + short_difference(here, target)
    shifts = TWO_PI * np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)])
    copies = nearest + shifts
    for k in np.argsort(np.linalg.norm(copies - here, axis=1), kind="stable"):
        if is_open(copy_key(copies[k], target)):
            return copies[k]
    return None
