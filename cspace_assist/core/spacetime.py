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
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from .arm import joints_from_config
from .checks import check_config
from .collision import CONTACT_MARGIN, motion_bounds, segment_is_free
from .errors import InputError
from .scene import Scene

__all__ = ["MAX_TIME_STEPS", "clearances_at", "first_contact", "is_free_at",
           "path_is_free_in_time", "segment_is_free_in_time"]

#: Most steps the check in time takes for one motion before it refuses it.
MAX_TIME_STEPS = 100_000


def clearances_at(scene: Scene, q: np.ndarray, t: float) -> np.ndarray:
    """Return each link's clearance from each obstacle at time ``t``, shape (K, n), units.

    The distance from link ``k``'s centre segment at configuration ``q`` to obstacle ``j``
    where it is at ``t``, less the link radius: zero or less is contact.
    """
    joints = joints_from_config(scene.arm, check_config(q, scene.arm.dof))
    links = shapely.linestrings(np.stack([joints[:-1], joints[1:]], axis=1))
    world = np.array(scene.at(float(t)).obstacles, dtype=object)
    if not len(world):
        return np.zeros((0, scene.arm.dof))
    return shapely.distance(world[:, None], links[None, :]) - scene.arm.link_radius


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
    from .collision import is_free

    return is_free(scene.at(_time(t, "t")), q)


def segment_is_free_in_time(scene: Scene, a: np.ndarray, b: np.ndarray, t0: float,
                            t1: float) -> bool:
    """Return whether the motion from ``a`` at ``t0`` to ``b`` at ``t1`` is certified free.

    See the module docstring for the certificate. ``a == b`` checks the arm at rest over the
    interval; ``t0 == t1`` is an instant (the static check among the obstacles then).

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
    if t1 == t0:  # an instant: the obstacles stand still while the arm moves
        if segment_is_free(scene.at(t0), a, b):
            return None
        return t0, int(np.argmin(clearances_at(scene, a, t0).min(axis=1, initial=np.inf)))
    # Each link's points move at most this fast (scene units a second), each obstacle's at
    # most its bound over the whole motion: rates[j, k] for obstacle j and link k.
    link_speeds = motion_bounds(scene.arm, np.abs(b - a)) / (t1 - t0)
    speeds = np.zeros(len(scene.obstacles))
    for m in scene.motions:
        speeds[m.obstacle] = m.speed_bound(t0, t1)
    rates = speeds[:, None] + link_speeds[None, :]
    moving = rates > 0
    tau = t0
    for _ in range(MAX_TIME_STEPS):
        q = a + (b - a) * ((tau - t0) / (t1 - t0))
        clear = clearances_at(scene, q, tau)
        nearest = int(np.argmin(clear.min(axis=1))) if len(clear) else -1
        if (clear < CONTACT_MARGIN).any() or not np.isfinite(rates).all():
            return tau, nearest  # contact, or an obstacle that jumps: it cannot be outrun
        if tau >= t1 or not moving.any():  # nothing moves: what is clear now stays clear
            return None
        step = float(((clear[moving] - CONTACT_MARGIN) / rates[moving]).min())
        tau = min(t1, tau + step) if tau + step > tau else math.nextafter(tau, math.inf)
    return tau, nearest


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


def _time(value: object, field: str) -> float:
    """Return a time in seconds as a float, refusing what is not a finite number."""
    try:
        t = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{field} must be a time in seconds, got {value!r}") from None
    if not math.isfinite(t):
        raise InputError(f"{field} must be a finite time in seconds, got {t}")
    return t
