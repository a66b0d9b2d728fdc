"""Compiled kernels of moving obstacles: where a keyframed motion is, and the check in time.

One implementation of a motion's timing (`local_time`, `pose_at`, `segment_end`) serves
both `cspace_assist.core.motion.Motion` and the compiled certificate `first_contact`, which
runs the conservative advancement of `cspace_assist.core.spacetime` without leaving compiled
code: at each instant it places the moving obstacles' edges, measures each link's clearance
from each obstacle (`cspace_assist.core.kernels`' segment-to-edges distance, zero inside or
across), and advances by the time in which the clearance could be used up.

A motion is given as arrays: its keyframe ``times`` (K,), ``poses`` (K, 3) (dx, dy, angle),
``repeat`` (`REPEAT_CODES`), ``pivot`` (2,) and ``speeds`` (K - 1,), each keyframe segment's
point-speed bound.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .kernels import _segment_to_edges

__all__ = ["REPEAT_CODES", "certified_until", "first_contact", "local_time", "pose_at",
           "segment_end"]

#: A motion's ``repeat`` as the kernels take it.
REPEAT_CODES = {"hold": 0, "loop": 1, "bounce": 2}


@numba.njit(cache=True)
def local_time(times: np.ndarray, repeat: int, t: float) -> float:
    """Return the time along the keyframes that time ``t`` (s) plays, in [0, period]."""
    end = times[len(times) - 1]
    t = max(t, 0.0)
    if end <= 0.0 or repeat == 0:
        return min(t, end)
    if repeat == 1:
        return np.fmod(t, end)
    u = np.fmod(t, 2.0 * end)
    return u if u <= end else 2.0 * end - u


@numba.njit(cache=True)
def pose_at(times: np.ndarray, poses: np.ndarray, repeat: int, t: float) -> np.ndarray:
    """Return (dx, dy, angle) at time ``t``, linear between keyframes, shape (3,)."""
    u = local_time(times, repeat, t)
    count = len(times)
    k = min(max(np.searchsorted(times, u, side="right") - 1, 0), count - 1)
    if k == count - 1:
        return poses[k].copy()
    w = (u - times[k]) / (times[k + 1] - times[k])
    return poses[k] + w * (poses[k + 1] - poses[k])


@numba.njit(cache=True)
def segment_end(times: np.ndarray, repeat: int, t: float) -> float:
    """Return when the keyframe segment playing at ``t`` ends (s, later than ``t``).

    ``inf`` when the motion holds still from ``t`` on.
    """
    count = len(times)
    end = times[count - 1]
    t = max(t, 0.0)
    if end <= 0.0 or (repeat == 0 and t >= end):
        return math.inf
    cycle = 0.0 if repeat == 0 else math.floor(t / end)
    base = cycle * end
    u = t - base
    if repeat == 2 and int(cycle) % 2 == 1:  # a bounce's way back
        below = max(np.searchsorted(times, end - u, side="left") - 1, 0)
        out = base + end - times[below]
    else:
        after = min(np.searchsorted(times, u, side="right"), count - 1)
        out = base + times[after]
    return out if out > t else np.nextafter(t, math.inf)


@numba.njit(cache=True)
def _segment_speed(times: np.ndarray, repeat: int, speeds: np.ndarray, lo: float,
                   hi: float) -> float:
    """Return the speed bound over ``[lo, hi]``, a window within one keyframe segment."""
    if len(speeds) == 0:
        return 0.0
    u = local_time(times, repeat, 0.5 * (lo + hi))
    if repeat == 0 and u >= times[len(times) - 1]:
        return 0.0
    k = min(max(np.searchsorted(times, u, side="right") - 1, 0), len(speeds) - 1)
    return speeds[k]


@numba.njit(cache=True)
def first_contact(a: np.ndarray, b: np.ndarray, t0: float, t1: float, lengths: np.ndarray,
                  radius: float, link_speeds: np.ndarray, edges: np.ndarray,
                  offsets: np.ndarray, obstacle_of: np.ndarray, times: np.ndarray,
                  poses: np.ndarray, counts: np.ndarray, repeats: np.ndarray,
                  pivots: np.ndarray, speeds: np.ndarray, spreads: np.ndarray,
                  margin: float, max_steps: int) -> tuple[float, int]:
    """Certify the motion from ``a`` at ``t0`` to ``b`` at ``t1``; return where it stops.

    Parameters
    ----------
    a, b : ndarray, shape (n,)
        Configurations, radians; ``t1 > t0``, seconds.
    lengths : ndarray, shape (n,)
    radius : float
        The links' radius.
    link_speeds : ndarray, shape (n,)
        The fastest any point of each link moves on the motion (units a second).
    edges : ndarray, shape (E, 4)
        Every obstacle's edges where it is at rest, obstacle by obstacle.
    offsets : ndarray of int, shape (J + 1,)
        Obstacle ``j``'s edges are ``edges[offsets[j]:offsets[j + 1]]``.
    obstacle_of : ndarray of int, shape (M,)
        The obstacle each motion moves.
    times, poses, counts, repeats, pivots, speeds, spreads : ndarray
        The motions, padded: times (M, K), poses (M, K, 3), counts (M,) keyframes each,
        repeats (M,) (`REPEAT_CODES`), pivots (M, 2), speeds (M, K - 1), spreads (M,)
        (`Motion.spread`, scene units).
    margin : float
        A clearance below it is contact.
    max_steps : int
        Steps before the check gives up.

    Returns
    -------
    (float, int)
        ``(nan, -1)`` when the whole motion is certified free; otherwise the first time a
        clearance below the margin was measured (or where it gave up) and the index of the
        obstacle nearest the arm then.

    Notes
    -----
    A link ``clear`` from a moving obstacle at ``tau`` stays clear of it, wherever it goes,
    while the link's own motion has not used up ``clear - spread``; and, within the
    obstacle's keyframe segment, while the two speeds together have not used up ``clear``.
    Each pair takes the longer of the two certificates: a fast motion of small spread (a
    wobble) is certified by the first, without stepping through its keyframe segments.
    """
    dof = len(a)
    count = len(offsets) - 1
    placed = edges.copy()
    motion_at = np.full(count, -1, dtype=np.int64)
    for m in range(len(obstacle_of)):
        motion_at[obstacle_of[m]] = m
    q = np.empty(dof)
    until_of = np.empty(len(obstacle_of))
    tau = t0
    nearest = -1
    for _ in range(max_steps):
        s = (tau - t0) / (t1 - t0)
        for k in range(dof):
            q[k] = a[k] + (b[k] - a[k]) * s
        # Where the moving obstacles are now, and until when their segments last.
        for m in range(len(obstacle_of)):
            c = counts[m]
            until_of[m] = min(t1, segment_end(times[m, :c], repeats[m], tau))
        for m in range(len(obstacle_of)):
            c = counts[m]
            dx, dy, angle = pose_at(times[m, :c], poses[m, :c], repeats[m], tau)
            cos, sin = math.cos(angle), math.sin(angle)
            px, py = pivots[m, 0], pivots[m, 1]
            j = obstacle_of[m]
            for e in range(offsets[j], offsets[j + 1]):
                for p in range(2):
                    x, y = edges[e, 2 * p] - px, edges[e, 2 * p + 1] - py
                    placed[e, 2 * p] = cos * x - sin * y + px + dx
                    placed[e, 2 * p + 1] = sin * x + cos * y + py + dy
        # Each link against each obstacle: the step that no pair's clearance can use up, and
        # the segment ends the pairs certified by their speeds need.
        step = math.inf
        until = t1
        least = math.inf
        x = y = absolute = 0.0
        for k in range(dof):
            absolute += q[k]
            nx, ny = x + lengths[k] * math.cos(absolute), y + lengths[k] * math.sin(absolute)
            for j in range(count):
                clear = _segment_to_edges(x, y, nx, ny,
                                          placed[offsets[j]:offsets[j + 1]]) - radius
                if clear < least:
                    least, nearest = clear, j
                m = motion_at[j]
                own = link_speeds[k]
                if m < 0:
                    if own > 0.0:
                        step = min(step, (clear - margin) / own)
                    continue
                c = counts[m]
                rate = own + _segment_speed(times[m, :c], repeats[m], speeds[m, :c - 1], tau,
                                            until_of[m])
                by_speed = (clear - margin) / rate if rate > 0.0 else math.inf
                far = clear - spreads[m] - margin
                by_spread = -math.inf if far <= 0.0 else far / own if own > 0.0 else math.inf
                if by_spread >= min(by_speed, until_of[m] - tau):
                    step = min(step, by_spread)
                else:
                    step = min(step, by_speed)
                    until = min(until, until_of[m])
            x, y = nx, ny
        if least < margin:
            return tau, nearest
        if tau >= t1:
            return math.nan, -1
        if step == math.inf and until >= t1:  # nothing moves: what is clear now stays clear
            return math.nan, -1
        after = certified_until(tau, step, until)
        if after <= tau:  # no instant after tau is certified: refused (a motion too fast)
            return tau, nearest
        tau = after
    return tau, nearest


@numba.njit(cache=True)
def certified_until(tau: float, step: float, until: float) -> float:
    """Return the next instant the check in time measures at, never past what is certified.

    The clearances at ``tau`` certify ``[tau, tau + step]`` (``step`` >= 0, s, real-valued);
    ``until`` (> ``tau``) is where the obstacles' speed bounds end (a keyframe segment's end,
    or the motion's). The sum ``tau + step`` rounded to the nearest double may lie past the
    certified instant; then the double below it is taken. A result equal to ``tau`` means no
    later double is certified: the motion is faster than time's resolution at ``tau`` can
    certify (a motion over a few ulps, say), and the check refuses it rather than jump.
    """
    if until - tau <= step:
        return until
    after = tau + step
    if after - tau > step:
        after = np.nextafter(after, -math.inf)
    return after


def warm_up() -> None:
    """Compile the kernels (or load them from numba's cache)."""
    times = np.array([0.0, 1.0])
    poses = np.zeros((2, 3))
    edges = np.array([[2.0, 0.0, 2.0, 1.0], [2.0, 1.0, 2.5, 0.0], [2.5, 0.0, 2.0, 0.0]])
    segment_end(times, 1, 0.5)
    first_contact(np.zeros(2), np.ones(2), 0.0, 1.0, np.ones(2), 0.0, np.ones(2), edges,
                  np.array([0, 3]), np.array([0]), times[None], poses[None], np.array([2]),
                  np.array([1]), np.zeros((1, 2)), np.ones((1, 1)), np.zeros(1), 1e-9, 10)
