"""Certified collision checks in space and time, among moving obstacles.

The safety invariant over time (DESIGN.md): the arm moving linearly in joint space from ``a``
at ``t0`` to ``b`` at ``t1`` must clear every obstacle at every instant, an arm at rest too
(``a == b``: an obstacle can strike a still arm).

The certificate is conservative advancement in time. At time ``tau`` the arm is at
``q(tau)`` and link ``k`` has clearance ``d_jk`` from obstacle ``j`` (where it is then). No
point of link ``k`` moves faster than ``v_k = M_k(|b - a|) / (t1 - t0)`` (the motion bound of
`cspace_assist.core.collision.motion_bounds`, spread over the duration), and no point of
obstacle ``j`` faster than ``v_j`` (`cspace_assist.core.motion.Motion.speed_bound` over
``[t0, t1]``; 0 for a fixed obstacle). The distance ``d_jk`` from link ``k`` to obstacle
``j`` therefore shrinks by at most ``(v_k + v_j) dt`` in a time ``dt``, so the arm stays
clear of every obstacle until ``tau + min_jk (d_jk - m) / (v_k + v_j)``; the check advances
there and measures again, until ``t1`` is covered. A clearance below the margin ``m``
(`CONTACT_MARGIN`) is contact and refuses the motion; a motion that would need more than
`MAX_TIME_STEPS` steps (the arm within a hair of an obstacle for long) is refused too.
An obstacle's speed bound is taken over the keyframe segment it is in (each step ends where
a segment does: `cspace_assist.core.motion.Motion.segment_end`), so that an obstacle that
holds still between its moves costs no more than a fixed one while it holds.

The advancement runs compiled (`cspace_assist.core.timed_kernels.first_contact`, the links
against each obstacle's edges placed at each instant); obstacles of more than
`cspace_assist.core.kernels.MAX_KERNEL_EDGES` edges are measured by shapely instead.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from . import timed_kernels
from .arm import joints_from_config
from .checks import check_config, check_configs
from .collision import CONTACT_MARGIN, is_free, motion_bounds
from .errors import InputError
from .kernels import MAX_KERNEL_EDGES, _f64, edges_of
from .scene import Scene

__all__ = ["CLEARANCE_EVERY_S", "MAX_CLEARANCE_SAMPLES", "MAX_TIME_STEPS", "TOP_JOINT_SPEED",
           "clearances_at", "first_contact", "is_free_at", "least_clearance",
           "path_is_free_in_time", "segment_is_free_in_time"]

#: Most steps the check in time takes for one motion before it refuses it.
MAX_TIME_STEPS = 100_000
#: The arm's top joint speed among moving obstacles, radians a second in the paper's metric
#: (the sum over joints of |dtheta_k| / dt): what a held steering key of the console gives
#: (0.02 rad a tick at 20 ticks a second), so that the planners over time and the operators
#: race at one speed.
TOP_JOINT_SPEED = 0.4
#: `least_clearance` measures a timed path at its samples and this often between them
#: (seconds), at most `MAX_CLEARANCE_SAMPLES` instants in all.
CLEARANCE_EVERY_S = 0.01
MAX_CLEARANCE_SAMPLES = 4000


def clearances_at(scene: Scene, q: np.ndarray, t: float) -> np.ndarray:
    """Return each link's clearance from each obstacle at time ``t``, shape (K, n), units.

    The distance from link ``k``'s centre segment at configuration ``q`` to obstacle ``j``
    where it is at ``t``, less the link radius: zero or less is contact.
    """
    return _clearances(scene, np.array(scene.obstacles, dtype=object),
                       check_config(q, scene.arm.dof), float(t))


def is_free_at(scene: Scene, q: np.ndarray, t: float) -> bool:
    """Return whether the arm at ``q`` touches no obstacle at time ``t`` (exact).

    Examples
    --------
    >>> from cspace_assist import Arm, Pose, Scene
    >>> from cspace_assist.core.motion import Keyframe, Motion
    >>> post = shapely.box(1.5, -1.0, 1.7, -0.8)  # it rises through the stretched arm
    >>> rise = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
    ...                            Keyframe(2.0, (0.0, 2.0), 0.0)], "hold")
    >>> scene = Scene("s", Arm(), (post,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
    ...               motions=(rise,))
    >>> is_free_at(scene, [0.0, 0.0], 0.0), is_free_at(scene, [0.0, 0.0], 1.0)
    (True, False)
    """
    return is_free(scene.at(_time(t, "t")), q)


def segment_is_free_in_time(scene: Scene, a: np.ndarray, b: np.ndarray, t0: float,
                            t1: float) -> bool:
    """Return whether the motion from ``a`` at ``t0`` to ``b`` at ``t1`` is certified free.

    See the module docstring for the certificate. ``a == b`` checks the arm at rest over the
    interval; ``t0 == t1`` is an instant: the arm at rest then is checked, and a motion
    (``a != b``) in no time is refused, as is one too fast for the resolution of time at
    ``t0`` to certify (over a few ulps of ``t0``, say).

    Raises
    ------
    InputError
        If a time is not finite, or ``t1 < t0``.

    Examples
    --------
    >>> from cspace_assist import Arm, Pose, Scene
    >>> from cspace_assist.core.motion import Keyframe, Motion
    >>> post = shapely.box(1.5, -1.0, 1.7, -0.8)
    >>> rise = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
    ...                            Keyframe(2.0, (0.0, 2.0), 0.0)], "hold")
    >>> scene = Scene("s", Arm(), (post,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
    ...               motions=(rise,))
    >>> still = [0.0, 0.0]
    >>> segment_is_free_in_time(scene, still, still, 0.0, 0.5)  # the post still below
    True
    >>> segment_is_free_in_time(scene, still, still, 0.0, 1.5)  # it strikes the still arm
    False
    """
    return first_contact(scene, a, b, t0, t1) is None


def first_contact(scene: Scene, a: np.ndarray, b: np.ndarray, t0: float,
                  t1: float) -> tuple[float, int] | None:
    """Return where the certificate stops on the motion from ``a`` at ``t0`` to ``b`` at ``t1``.

    None when the whole motion is certified free; otherwise ``(tau, obstacle)``: the first
    time the check measured a clearance below the margin (or, after `MAX_TIME_STEPS`, where
    it gave up), and the index of the obstacle nearest the arm then. Every instant before
    ``tau`` is certified free.

    Examples
    --------
    >>> from cspace_assist import Arm, Pose, Scene
    >>> from cspace_assist.core.motion import Keyframe, Motion
    >>> post = shapely.box(1.5, -1.0, 1.7, -0.8)  # its top reaches y = 0 at t = 0.8 s
    >>> rise = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
    ...                            Keyframe(2.0, (0.0, 2.0), 0.0)], "hold")
    >>> scene = Scene("s", Arm(), (post,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
    ...               motions=(rise,))
    >>> tau, obstacle = first_contact(scene, [0.0, 0.0], [0.0, 0.0], 0.0, 2.0)
    >>> round(tau, 3), obstacle
    (0.8, 0)
    """
    dof = scene.arm.dof
    a, b = check_config(a, dof), check_config(b, dof)
    t0, t1 = _time(t0, "t0"), _time(t1, "t1")
    if t1 < t0:
        raise InputError(f"a motion ends before it starts: t0 {t0:g} s, t1 {t1:g} s")
    if t1 == t0:  # an instant: the arm at rest then; no motion takes no time
        if np.array_equal(a, b) and is_free(scene.at(t0), a):
            return None
        return t0, _nearest_obstacle(scene, a, t0)
    with np.errstate(over="ignore"):  # a motion over a few ulps: its speed bound inf
        link_speeds = motion_bounds(scene.arm, np.abs(b - a)) / (t1 - t0)
    for m in scene.motions:
        if m.repeat == "loop" and not m.closed and not math.isfinite(m.speed_bound(t0, t1)):
            return t0, m.obstacle  # a loop that jumps across its restart: no bound
    arrays = scene.timed_arrays
    if arrays is None:
        return _first_contact_by_shapely(scene, a, b, t0, t1, link_speeds)
    tau, obstacle = timed_kernels.first_contact(
        _f64(a), _f64(b), t0, t1, _f64(scene.arm.links), float(scene.arm.link_radius),
        _f64(link_speeds), *arrays, CONTACT_MARGIN, MAX_TIME_STEPS)
    return None if math.isnan(tau) else (float(tau), int(obstacle))


def timed_arrays(scene: Scene) -> tuple[np.ndarray, ...] | None:
    """Return the obstacles and motions as `timed_kernels.first_contact` takes them.

    ``(edges, offsets, obstacle_of, times, poses, counts, repeats, pivots, speeds,
    spreads)``; None
    when the obstacles have more than `MAX_KERNEL_EDGES` edges (shapely measures then).
    Read it as ``scene.timed_arrays``, computed once per scene.
    """
    pieces = [edges_of(o) for o in scene.obstacles]
    offsets = np.cumsum([0, *(len(p) for p in pieces)]).astype(np.int64)
    if offsets[-1] > MAX_KERNEL_EDGES:
        return None
    motions = scene.motions
    width = max((len(m.keyframes) for m in motions), default=1)
    times = np.zeros((len(motions), width))
    poses = np.zeros((len(motions), width, 3))
    speeds = np.zeros((len(motions), max(width - 1, 1)))
    for i, m in enumerate(motions):
        count = len(m.keyframes)
        times[i, :count] = [k.t for k in m.keyframes]
        poses[i, :count] = [[*k.offset, k.angle] for k in m.keyframes]
        speeds[i, :count - 1] = m.segment_speeds
    return (_f64(np.concatenate(pieces) if pieces else np.empty((0, 4))), offsets,
            np.array([m.obstacle for m in motions], dtype=np.int64), times, poses,
            np.array([len(m.keyframes) for m in motions], dtype=np.int64),
            np.array([m.repeat_code for m in motions], dtype=np.int64),
            _f64(np.reshape([m.pivot for m in motions], (-1, 2))), speeds,
            _f64(np.array([m.spread for m in motions], dtype=float)))


def _first_contact_by_shapely(scene: Scene, a: np.ndarray, b: np.ndarray, t0: float,
                              t1: float, link_speeds: np.ndarray) -> tuple[float, int] | None:
    """`first_contact` for obstacles of many edges: the same advancement, shapely measuring."""
    base = np.array(scene.obstacles, dtype=object)
    tau = t0
    nearest = -1
    with np.errstate(divide="ignore", invalid="ignore"):  # a link at rest: no step from it
        for _ in range(MAX_TIME_STEPS):
            q = a + (b - a) * ((tau - t0) / (t1 - t0))
            clear = _clearances(scene, base, q, tau)
            nearest = int(np.argmin(clear.min(axis=1))) if len(clear) else -1
            if (clear < CONTACT_MARGIN).any():
                return tau, nearest
            if tau >= t1:
                return None
            # The kernel's rule (`timed_kernels.first_contact`, Notes), obstacle by obstacle.
            steps = np.where(link_speeds > 0, (clear - CONTACT_MARGIN) / link_speeds, np.inf)
            until = t1
            for m in scene.motions:
                ends = min(t1, m.segment_end(tau))
                rate = link_speeds + m.speed_bound(tau, ends)
                clear_m = clear[m.obstacle]
                by_speed = np.where(rate > 0, (clear_m - CONTACT_MARGIN) / rate, np.inf)
                far = clear_m - m.spread - CONTACT_MARGIN
                by_spread = np.where(far <= 0, -np.inf,
                                     np.where(link_speeds > 0, far / link_speeds, np.inf))
                spread_wins = by_spread >= np.minimum(by_speed, ends - tau)
                steps[m.obstacle] = np.where(spread_wins, by_spread, by_speed)
                if not spread_wins.all():
                    until = min(until, ends)
            step = float(steps.min()) if steps.size else math.inf
            if until >= t1 and step == math.inf:  # nothing moves: what is clear stays clear
                return None
            after = timed_kernels.certified_until(tau, step, until)
            if after <= tau:  # no instant after tau is certified: refused (a motion too fast)
                return tau, nearest
            tau = after
    return tau, nearest


def _nearest_obstacle(scene: Scene, q: np.ndarray, t: float) -> int:
    """Return the index of the obstacle nearest the arm at ``q`` at time ``t`` (-1: none)."""
    clear = clearances_at(scene, q, t)
    return int(np.argmin(clear.min(axis=1))) if len(clear) else -1


def _clearances(scene: Scene, base: np.ndarray, q: np.ndarray, t: float) -> np.ndarray:
    """Return `clearances_at` with the obstacles' geometries given (``base``, shape (K,))."""
    joints = joints_from_config(scene.arm, q)
    links = shapely.linestrings(np.stack([joints[:-1], joints[1:]], axis=1))
    if not len(base):
        return np.zeros((0, scene.arm.dof))
    world = base.copy()
    for m in scene.motions:
        world[m.obstacle] = m.moved(base[m.obstacle], t)
    return shapely.distance(world[:, None], links[None, :]) - scene.arm.link_radius


def path_is_free_in_time(scene: Scene, t: np.ndarray, path: np.ndarray) -> bool:
    """Return whether a timed path (times (N,), configurations (N, n)) is certified free.

    The arm moves linearly from each sample to the next over their times; one sample is the
    arm at that instant. Times must not decrease.

    Examples
    --------
    >>> from cspace_assist import Arm, Pose, Scene
    >>> from cspace_assist.core.motion import Keyframe, Motion
    >>> post = shapely.box(1.5, -1.0, 1.7, -0.8)
    >>> rise = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
    ...                            Keyframe(2.0, (0.0, 2.0), 0.0)], "hold")
    >>> scene = Scene("s", Arm(), (post,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
    ...               motions=(rise,))
    >>> down = [[0.5, 0.0], [0.0, 0.0]]  # the arm comes down before the post rises, or after
    >>> path_is_free_in_time(scene, [0.0, 0.4], down), path_is_free_in_time(scene, [0.0, 1.6], down)
    (True, False)
    """
    times = np.asarray(t, dtype=float)
    qs = np.asarray(path, dtype=float)
    if len(times) != len(qs) or not len(qs):
        raise InputError(f"a timed path has as many times as samples, got {len(times)} and "
                         f"{len(qs)}")
    if len(qs) == 1:
        return is_free_at(scene, qs[0], times[0])
    if (np.diff(times) < 0).any():
        raise InputError("a timed path's times must not decrease")
    return all(first_contact(scene, qs[k], qs[k + 1], times[k], times[k + 1]) is None
               for k in range(len(qs) - 1))


def least_clearance(scene: Scene, t: np.ndarray, path: np.ndarray) -> float:
    """Return the least clearance of the arm from any obstacle along a timed path, units.

    Measured (not certified) at each sample's time and every `CLEARANCE_EVERY_S` seconds
    between, at most `MAX_CLEARANCE_SAMPLES` instants, evenly spread over a longer path: a
    figure for the bench's table (how close the run came), the certificate being
    `path_is_free_in_time`. ``inf`` without obstacles.

    Parameters
    ----------
    t : array_like, shape (N,)
        Non-decreasing times, seconds.
    path : array_like, shape (N, n)
        Unwrapped configurations, radians; linear between samples.
    """
    times = np.asarray(t, dtype=float)
    qs = check_configs(path, scene.arm.dof) if len(times) else np.empty((0, scene.arm.dof))
    if len(qs) != len(times) or not np.isfinite(times).all() or (np.diff(times) < 0).any():
        raise InputError("a timed path has as many finite, non-decreasing times as samples")
    if not len(scene.obstacles) or not len(times):
        return math.inf
    count = int(min(MAX_CLEARANCE_SAMPLES, max(len(times),
                    math.ceil((times[-1] - times[0]) / CLEARANCE_EVERY_S) + 1)))
    instants = np.union1d(times, np.linspace(times[0], times[-1], count))
    instants = instants[np.linspace(0, len(instants) - 1, min(len(instants), count)).astype(int)]
    least = math.inf
    for tau in instants:
        k = min(int(np.searchsorted(times, tau, side="right")) - 1, len(times) - 2)
        k = max(k, 0)
        span = times[k + 1] - times[k] if len(times) > 1 else 0.0
        u = (tau - times[k]) / span if span > 0 else 0.0
        q = qs[k] if len(times) == 1 else qs[k] + (qs[k + 1] - qs[k]) * u
        least = min(least, float(clearances_at(scene, q, tau).min()))
    return least


def _time(value: object, field: str) -> float:
    """Return a time in seconds as a float, refusing what is not a finite number."""
    try:
        t = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{field} must be a time in seconds, got {value!r}") from None
    if not math.isfinite(t):
        raise InputError(f"{field} must be a finite time in seconds, got {t}")
    return t
