"""The planar revolute-revolute arm: parameters, forward and inverse kinematics.

Conventions (DESIGN.md): angles in radians; ``theta1`` is link 1 measured from the +x axis,
counter-clockwise; ``theta2`` is link 2 relative to link 1. The shoulder J1 sits at the origin.

The elbow branches of the inverse kinematics are named by the sign of ``sin(theta2)``:
``"down"`` is the paper's eq. 1 (``theta2 = arccos(...)`` in ``[0, pi]``), ``"up"`` its mirror
(``theta2`` in ``(-pi, 0)``). With the tip to the right of the base, "up" puts the elbow above
the line from base to tip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .checks import check_config, check_configs
from .errors import InputError, OutOfReachError
from .torus import short_difference, torus_distance

__all__ = [
    "ELBOWS",
    "Arm",
    "config_from_tip",
    "config_from_tip_nearest",
    "configs_from_tip",
    "elbow_of_config",
    "joints_from_config",
    "tip_from_config",
]

Elbow = Literal["up", "down"]
ELBOWS: tuple[Elbow, Elbow] = ("down", "up")

#: Relative slack on the reach annulus, so a point computed by forward kinematics at a fully
#: stretched or folded arm is still accepted by the inverse.
_REACH_RTOL = 1e-9


@dataclass(frozen=True)
class Arm:
    """A planar two-link revolute arm.

    Parameters
    ----------
    l1, l2 : float
        Link lengths, in scene length units; both positive.
    link_radius : float
        Half the thickness of each link: a link is the capsule of points within
        ``link_radius`` of its centre segment. Zero means ideal line segments.
    """

    l1: float = 1.0
    l2: float = 0.8
    link_radius: float = 0.0

    def __post_init__(self) -> None:
        for name in ("l1", "l2", "link_radius"):
            value = getattr(self, name)
            if not np.isfinite(value):
                raise InputError(f"arm.{name} must be finite, got {value!r}")
        if self.l1 <= 0 or self.l2 <= 0:
            raise InputError(f"arm link lengths must be positive, got l1={self.l1}, l2={self.l2}")
        if self.link_radius < 0:
            raise InputError(f"arm.link_radius must be >= 0, got {self.link_radius}")

    @property
    def reach(self) -> tuple[float, float]:
        """Return the inner and outer radius ``(|l1 - l2|, l1 + l2)`` of the work space."""
        return abs(self.l1 - self.l2), self.l1 + self.l2


def joints_from_config(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Return the positions of shoulder, elbow and tip (paper eqs. 3-4).

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (2,) or (N, 2)
        Joint angles ``(theta1, theta2)`` in radians.

    Returns
    -------
    ndarray, shape (3, 2) or (N, 3, 2)
        ``[J1, J2, P]``: the shoulder (always the origin), the elbow and the endpoint, in scene
        length units.
    """
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qs = check_configs(q)
    t1, t12 = qs[:, 0], qs[:, 0] + qs[:, 1]
    joints = np.zeros((len(qs), 3, 2))
    joints[:, 1, 0] = arm.l1 * np.cos(t1)
    joints[:, 1, 1] = arm.l1 * np.sin(t1)
    joints[:, 2, 0] = joints[:, 1, 0] + arm.l2 * np.cos(t12)
    joints[:, 2, 1] = joints[:, 1, 1] + arm.l2 * np.sin(t12)
    return joints[0] if single else joints


def tip_from_config(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Return the endpoint ``(x, y)`` of shape (2,) or (N, 2) for ``q`` of shape (2,) or (N, 2)."""
    return joints_from_config(arm, q)[..., 2, :]


def configs_from_tip(arm: Arm, xy: np.ndarray) -> np.ndarray:
    """Return both inverse-kinematics solutions (paper eqs. 1-2).

    Parameters
    ----------
    arm : Arm
    xy : array_like, shape (2,) or (N, 2)
        Endpoint positions in scene length units.

    Returns
    -------
    ndarray, shape (2, 2) or (N, 2, 2)
        For each point, the configurations ``[down, up]`` (see `ELBOWS`), angles wrapped to
        ``[0, 2pi)``. At the boundary of the work space the two coincide.

    Raises
    ------
    OutOfReachError
        If a point is outside ``|l1 - l2| <= r <= l1 + l2``.
    """
    pts = np.asarray(xy, dtype=float)
    single = pts.ndim == 1
    pts = pts[None, :] if single else pts
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"endpoint positions have shape (2,) or (N, 2), got {np.shape(xy)}")
    x, y = pts[:, 0], pts[:, 1]
    r = np.hypot(x, y)
    inner, outer = arm.reach
    tol = _REACH_RTOL * outer
    bad = ~((r >= inner - tol) & (r <= outer + tol))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise OutOfReachError(
            f"point ({x[i]:.4g}, {y[i]:.4g}) at distance {r[i]:.4g} is out of reach: "
            f"the arm reaches {inner:.4g} <= r <= {outer:.4g}"
        )
    cos2 = np.clip((r**2 - arm.l1**2 - arm.l2**2) / (2 * arm.l1 * arm.l2), -1.0, 1.0)
    solutions = []
    for t2 in (np.arccos(cos2), -np.arccos(cos2)):
        t1 = np.arctan2(y, x) - np.arctan2(arm.l2 * np.sin(t2), arm.l1 + arm.l2 * np.cos(t2))
        solutions.append(np.stack([t1, t2], axis=-1))
    out = np.mod(np.stack(solutions, axis=1), 2 * np.pi)
    return out[0] if single else out


def config_from_tip(arm: Arm, xy: np.ndarray, elbow: Elbow) -> np.ndarray:
    """Return the configuration, shape (2,) or (N, 2), that puts the tip at ``xy`` with ``elbow``.

    Raises
    ------
    OutOfReachError
        If a point is out of reach.
    InputError
        If ``elbow`` is not ``"up"`` or ``"down"``.
    """
    if elbow not in ELBOWS:
        raise InputError(f"elbow must be 'up' or 'down', got {elbow!r}")
    return configs_from_tip(arm, xy)[..., ELBOWS.index(elbow), :]


def config_from_tip_nearest(arm: Arm, xy: np.ndarray, current: np.ndarray) -> np.ndarray:
    """Return the inverse-kinematics solution nearest to ``current`` on the torus.

    Parameters
    ----------
    arm : Arm
    xy : array_like, shape (2,)
        The endpoint to reach.
    current : array_like, shape (2,)
        The present configuration; the returned one is unwrapped next to it, so that
        ``result - current`` is the short joint motion.

    Returns
    -------
    ndarray, shape (2,)
    """
    current = check_config(current)
    both = configs_from_tip(arm, check_config(xy))
    best = both[int(np.argmin(torus_distance(both, current)))]
    return current + short_difference(current, best)


def elbow_of_config(q: np.ndarray) -> Elbow:
    """Return ``"down"`` if ``sin(theta2) >= 0`` and ``"up"`` otherwise, for ``q`` of shape (2,)."""
    return "down" if np.sin(check_config(q)[1]) >= 0 else "up"
