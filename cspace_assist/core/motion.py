"""Moving obstacles: keyframed motions, where each obstacle is at a time, how fast it moves.

A `Motion` moves one obstacle of a scene (DESIGN.md, scene@2 ``"motions"``): at time ``t``
(seconds) the obstacle is its geometry rotated by ``angle(t)`` (radians, counter-clockwise)
about ``pivot``, then translated by ``offset(t)``; both are linear between keyframes, whose
times start at 0 and increase. After the last keyframe ``hold`` keeps it there, ``loop``
starts again from the first (``t`` modulo the last time; a loop must end where it began, or
the obstacle would jump), ``bounce`` runs the keyframes backwards and forwards.

Speed bounds: no point of the obstacle moves faster than ``|offset'| + |angle'| * R``, with
``R`` the distance from the pivot to the obstacle's farthest vertex, per keyframe segment
(`Motion.speed_bound`): what the certified checks in time need
(`cspace_assist.core.collision.segment_is_free` with times).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from . import timed_kernels

__all__ = ["CLOSED_LOOP_SLACK", "MAX_KEYFRAMES", "MAX_SPEED", "MAX_TIME_S", "MAX_TURN_RATE",
           "REPEATS", "Keyframe", "Motion"]

#: How a motion goes on after its last keyframe.
REPEATS: tuple[str, ...] = ("loop", "bounce", "hold")
#: Bounds a scene file's motions are checked against.
MAX_KEYFRAMES = 1000
MAX_TIME_S = 1e6
#: The fastest translation (scene units a second) and rotation (radians a second) a keyframe
#: segment may have.
MAX_SPEED = 100.0
MAX_TURN_RATE = 100.0
#: The most (scene units) a loop's restart may move any point of its obstacle and still be a
#: loop without a jump (`Motion.closed`): whole turns written in floats, a hundredth of the
#: check's contact margin.
CLOSED_LOOP_SLACK = 1e-7


@dataclass(frozen=True)
class Keyframe:
    """An obstacle's pose at a time: ``t`` seconds, ``offset`` (dx, dy), ``angle`` radians."""

    t: float
    offset: tuple[float, float]
    angle: float


@dataclass(frozen=True)
class Motion:
    """The keyframed motion of one obstacle; see the module docstring.

    Parameters
    ----------
    obstacle : int
        Its index in the scene's obstacles.
    pivot : (float, float)
        The centre of rotation, scene units.
    keyframes : tuple of Keyframe
        At least one; times from 0, increasing.
    repeat : {"loop", "bounce", "hold"}
    reach : float
        The distance from the pivot to the obstacle's farthest vertex (`Motion.of`).

    Examples
    --------
    >>> gate = shapely.box(0.0, 1.0, 0.2, 1.4)
    >>> motion = Motion.of(gate, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
    ...                              Keyframe(2.0, (1.0, 0.0), 0.0)], "bounce")
    >>> motion.pose_at(3.0)  # on its way back
    ((0.5, 0.0), 0.0)
    >>> motion.speed_bound(0.0, 1.0)
    0.5
    """

    obstacle: int
    pivot: tuple[float, float]
    keyframes: tuple[Keyframe, ...]
    repeat: str
    reach: float

    @classmethod
    def of(cls, geometry: BaseGeometry, obstacle: int, keyframes: list[Keyframe],
           repeat: str, pivot: tuple[float, float] | None = None) -> Motion:
        """Return the motion of ``geometry`` (about its centroid unless ``pivot`` is given)."""
        if pivot is None:
            centre = geometry.centroid
            pivot = (float(centre.x), float(centre.y))
        points = shapely.get_coordinates(geometry)
        reach = float(np.hypot(*(points - np.array(pivot)).T).max()) if len(points) else 0.0
        return cls(obstacle, (float(pivot[0]), float(pivot[1])), tuple(keyframes), repeat,
                   reach)

    @cached_property
    def _times(self) -> np.ndarray:
        return np.array([k.t for k in self.keyframes], dtype=float)

    @cached_property
    def _poses(self) -> np.ndarray:
        """Return (K, 3): dx, dy, angle per keyframe."""
        return np.array([[*k.offset, k.angle] for k in self.keyframes], dtype=float)

    @cached_property
    def closed(self) -> bool:
        """Return whether the last keyframe's placement is the first's (a loop without a jump).

        The same offset, and the angle the first's turned by a whole number of turns (a
        spinning obstacle: 0 to 2 pi), within a rotation that moves no point of the obstacle
        by more than `CLOSED_LOOP_SLACK` (scene units; far below the contact margin).

        Examples
        --------
        >>> bar = shapely.box(0.5, -0.01, 1.5, 0.01)
        >>> spin = Motion.of(bar, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
        ...                           Keyframe(1.0, (0.0, 0.0), 2 * math.pi)], "loop", (0, 0))
        >>> spin.closed, spin.pose_at(1.5) == spin.pose_at(0.5)
        (True, True)
        """
        first, last = self._poses[0], self._poses[-1]
        turn = float(last[2] - first[2])
        residual = abs(turn - 2 * math.pi * round(turn / (2 * math.pi)))
        return bool(np.array_equal(first[:2], last[:2])
                    and residual * max(self.reach, 1.0) <= CLOSED_LOOP_SLACK)

    @property
    def period(self) -> float:
        """Return the last keyframe's time, seconds (0 for a single keyframe)."""
        return float(self._times[-1])

    def local_time(self, t: float) -> float:
        """Return the time along the keyframes that time ``t`` (seconds) plays, in [0, period]."""
        return float(timed_kernels.local_time(self._times, self.repeat_code, float(t)))

    @property
    def repeat_code(self) -> int:
        """Return ``repeat`` as the compiled kernels take it (`timed_kernels.REPEAT_CODES`)."""
        return timed_kernels.REPEAT_CODES[self.repeat]

    def segment_end(self, t: float) -> float:
        """Return the time (s) at which the keyframe segment playing at ``t`` ends.

        Within a segment the obstacle moves at one speed (`segment_speeds`); ``inf`` when it
        holds still from ``t`` on. Always later than ``t``.

        Examples
        --------
        >>> gate = shapely.box(0.0, 1.0, 0.2, 1.4)
        >>> motion = Motion.of(gate, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
        ...                              Keyframe(1.0, (0.0, 0.0), 0.0),
        ...                              Keyframe(3.0, (1.0, 0.0), 0.0)], "bounce")
        >>> motion.segment_end(0.5), motion.segment_end(1.0), motion.segment_end(4.0)
        (1.0, 3.0, 5.0)
        """
        return float(timed_kernels.segment_end(self._times, self.repeat_code, float(t)))

    def pose_at(self, t: float) -> tuple[tuple[float, float], float]:
        """Return ``(offset, angle)`` at time ``t``, interpolated between keyframes."""
        dx, dy, angle = timed_kernels.pose_at(self._times, self._poses, self.repeat_code,
                                              float(t))
        return (float(dx), float(dy)), float(angle)

    def placement(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the rigid motion to time ``t`` as ``(turn, shift)``, (2, 2) and (2,).

        A point ``xy`` (row vectors) goes to ``xy @ turn + shift``: turned about the pivot
        by the angle, then moved by the offset.
        """
        (dx, dy), angle = self.pose_at(t)
        c, s = math.cos(angle), math.sin(angle)
        pivot = np.array(self.pivot)
        turn = np.array([[c, s], [-s, c]])  # row vectors: (x, y) @ turn rotates by angle
        return turn, pivot + np.array([dx, dy]) - pivot @ turn

    def moved(self, geometry: BaseGeometry, t: float) -> BaseGeometry:
        """Return ``geometry`` where the motion puts it at time ``t``."""
        (dx, dy), angle = self.pose_at(t)
        if not (angle or dx or dy):
            return geometry
        turn, shift = self.placement(t)
        return shapely.transform(geometry, lambda xy: xy @ turn + shift)

    @cached_property
    def segment_speeds(self) -> np.ndarray:
        """Return each keyframe segment's point-speed bound, shape (K - 1,), units a second."""
        if len(self.keyframes) < 2:
            return np.zeros(0)
        gaps = np.diff(self._times)
        moves = np.diff(self._poses, axis=0)
        return (np.hypot(moves[:, 0], moves[:, 1]) + np.abs(moves[:, 2]) * self.reach) / gaps

    @cached_property
    def spread(self) -> float:
        """Return how far any point of the obstacle is, at any time, from itself at another.

        Scene units: the widest spread of the keyframes' offsets plus that of their angles
        times `reach` (the placements between keyframes interpolate theirs; a rotation by
        ``da`` about the pivot moves a point at ``r`` from it by at most ``da * r``). It bounds
        the swept region of a fast motion of small amplitude, where its speed alone would not
        (a box wobbling 90 um at 90 units/s).

        Examples
        --------
        >>> box = shapely.box(0.0, 1.0, 0.2, 1.2)
        >>> wobble = Motion.of(box, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
        ...                             Keyframe(1e-6, (9e-5, 0.0), 0.0),
        ...                             Keyframe(2e-6, (0.0, 0.0), 0.0)], "loop")
        >>> round(wobble.spread, 9), round(wobble.top_speed, 9)
        (9e-05, 90.0)
        """
        poses = self._poses
        offsets = poses[:, :2]
        widest = float(np.hypot(*(offsets[:, None, :] - offsets[None, :, :]).T).max())
        return widest + float(np.ptp(poses[:, 2])) * self.reach

    @property
    def top_speed(self) -> float:
        """Return the fastest any point of the obstacle moves, scene units a second."""
        return float(self.segment_speeds.max(initial=0.0))

    @property
    def top_speeds(self) -> tuple[float, float]:
        """Return the fastest translation (units/s) and rotation (rad/s) of any segment."""
        if len(self.keyframes) < 2:
            return 0.0, 0.0
        gaps = np.diff(self._times)
        moves = np.diff(self._poses, axis=0)
        return (float((np.hypot(moves[:, 0], moves[:, 1]) / gaps).max()),
                float((np.abs(moves[:, 2]) / gaps).max()))

    def speed_bound(self, t0: float, t1: float) -> float:
        """Return a bound on how fast any point of the obstacle moves during [t0, t1].

        The fastest keyframe segment the window plays (`_played`); after a held last
        keyframe, 0; ``inf`` across the restart of a loop that ends elsewhere than it began
        (the obstacle jumps: the scene format refuses such a loop).
        """
        speeds = self.segment_speeds
        if not len(speeds):
            return 0.0
        times = self._times
        top = 0.0
        played = self._played(max(float(t0), 0.0), max(float(t1), 0.0))
        if self.repeat == "loop" and len(played) > 1 and not self.closed:
            return math.inf  # the obstacle jumps back to its first keyframe: no bound
        for lo, hi in played:
            first = min(max(int(np.searchsorted(times, lo, side="right")) - 1, 0),
                        len(speeds) - 1)
            last = min(max(int(np.searchsorted(times, hi, side="left")) - 1, first),
                       len(speeds) - 1)
            top = max(top, float(speeds[first:last + 1].max()))
        return top

    def _played(self, t0: float, t1: float) -> list[tuple[float, float]]:
        """Return the intervals of keyframe time that the window [t0, t1] plays.

        The window is cut where a loop starts again or a bounce turns; each piece plays one
        interval, forwards or backwards. A window longer than two periods plays them all.
        """
        end = self.period
        if self.repeat == "hold":
            return [(min(t0, end), min(t1, end))] if t0 < end else []
        if t1 - t0 >= 2.0 * end:
            return [(0.0, end)]
        out = []
        a = t0
        for _ in range(4):  # a window shorter than two periods has at most three pieces
            k = math.floor(a / end)
            b = min(t1, (k + 1) * end)
            if self.repeat == "loop" or k % 2 == 0:
                out.append((max(a - k * end, 0.0), min(b - k * end, end)))
            else:  # a bounce's way back
                out.append((max((k + 1) * end - b, 0.0), min((k + 1) * end - a, end)))
            if b >= t1:
                return out
            a = max(b, np.nextafter(a, math.inf))
        return [(0.0, end)]  # rounding left pieces over: every segment, to be safe
