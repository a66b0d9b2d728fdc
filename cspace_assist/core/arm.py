"""The planar revolute arm of n links: parameters, forward and inverse kinematics.

Conventions (DESIGN.md): angles in radians; ``theta1`` is link 1 measured from the +x axis,
counter-clockwise; ``theta_k`` is link k relative to link k-1. The shoulder J1 sits at the
origin. Arms of two to six links (`DOFS`); nothing here assumes a number.

The elbow branches of the inverse kinematics are named by the sign of ``sin(theta2)``:
``"down"`` is the paper's eq. 1 (``theta2 = arccos(...)`` in ``[0, pi]``), ``"up"`` its mirror
(``theta2`` in ``(-pi, 0)``). With the tip to the right of the base, "up" puts the elbow above
the line from base to tip. An arm of three or more links takes, besides the tip position, the
tip's orientation ``phi`` (the absolute angle of the last link) and, for four links or more,
the hand's shape ``hand`` (``theta4 .. theta_n``: links 3 to n held as one rigid hand); eqs.
1-2 are solved for the wrist point J3, the tip less the hand (three links:
``tip - l3 (cos phi, sin phi)``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np

from .checks import check_config, check_configs
from .errors import InputError, OutOfReachError
from .torus import short_difference, torus_distance

__all__ = [
    "DOFS",
    "LINK_LENGTHS",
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
#: The numbers of links an arm may have.
DOFS: tuple[int, ...] = (2, 3, 4, 5, 6)
#: The lengths a link may have (scene units), in a scene file and in the library alike.
LINK_LENGTHS = (1e-2, 1e2)

#: Relative slack on the reach annulus, so a point computed by forward kinematics at a fully
#: stretched or folded arm is still accepted by the inverse.
_REACH_RTOL = 1e-9


@dataclass(frozen=True, init=False)
class Arm:
    """A planar revolute arm of two to six links.

    Parameters
    ----------
    l1, l2 : float, optional
        The two links of a two-link arm (scene length units); ``Arm(1.0, 0.8)`` and
        ``Arm(l1=1.0, l2=0.8, link_radius=0.05)`` keep the two-link form.
    link_radius : float
        Half the thickness of each link: a link is the capsule of points within
        ``link_radius`` of its centre segment. Zero means ideal line segments.
    links : sequence of float, optional
        All link lengths, shoulder first: ``Arm(links=(1.0, 0.8, 0.5))``. Given instead of
        ``l1`` and ``l2``.

    Examples
    --------
    >>> Arm(links=(1.0, 0.8, 0.5)).dof
    3
    >>> Arm(1.0, 0.8) == Arm(links=(1.0, 0.8))
    True
    """

    links: tuple[float, ...]
    link_radius: float

    def __init__(self, l1: float | None = None, l2: float | None = None,
                 link_radius: float = 0.0, *, links: tuple[float, ...] | None = None):
        if links is None:
            links = (1.0 if l1 is None else l1, 0.8 if l2 is None else l2)
        elif l1 is not None or l2 is not None:
            raise InputError("give the arm's links either as l1, l2 or as links=, not both")
        try:
            numbers = [*links, link_radius]
        except TypeError:
            numbers = [links, link_radius]
        if not all(isinstance(v, (int, float, np.integer, np.floating))
                   and not isinstance(v, (bool, np.bool_)) for v in numbers):
            raise InputError(f"arm links and link_radius must be numbers, got {links!r}, "
                             f"{link_radius!r}")
        lengths, radius = tuple(float(v) for v in links), float(link_radius)
        if len(lengths) not in DOFS:
            raise InputError(f"an arm has {DOFS[0]} to {DOFS[-1]} links, got {len(lengths)}")
        if not all(np.isfinite(v) for v in (*lengths, radius)):
            raise InputError(f"arm links and link_radius must be finite, got {lengths}, {radius}")
        low, high = LINK_LENGTHS
        if not all(low <= v <= high for v in lengths):
            raise InputError(f"arm link lengths must be in [{low:g}, {high:g}], got {lengths}")
        if not 0 <= radius <= min(lengths):
            raise InputError(f"arm.link_radius must be in [0, {min(lengths):g}] (the shortest "
                             f"link), got {radius}")
        object.__setattr__(self, "links", lengths)
        object.__setattr__(self, "link_radius", radius)

    def __repr__(self) -> str:
        return f"Arm(links={self.links}, link_radius={self.link_radius})"

    @cached_property
    def lengths(self) -> np.ndarray:
        """Return the link lengths as a float64 array of shape (n,)."""
        return np.array(self.links)

    @property
    def dof(self) -> int:
        """Return the number of joints (and links)."""
        return len(self.links)

    @property
    def l1(self) -> float:
        """Return the length of link 1."""
        return self.links[0]

    @property
    def l2(self) -> float:
        """Return the length of link 2."""
        return self.links[1]

    @property
    def reach(self) -> tuple[float, float]:
        """Return the inner and outer radius of the tip's work space.

        ``(|l1 - l2|, l1 + l2)`` for two links; in general ``(max(0, 2 max(l) - sum(l)),
        sum(l))``.
        """
        total = sum(self.links)
        return max(0.0, 2 * max(self.links) - total), total


def joints_from_config(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Return the positions of every joint and of the tip (paper eqs. 3-4 for two links).

    Parameters
    ----------
    arm : Arm
    q : array_like, shape (n,) or (N, n)
        Joint angles in radians, ``n = arm.dof``.

    Returns
    -------
    ndarray, shape (n + 1, 2) or (N, n + 1, 2)
        ``[J1, J2, ..., P]``: the shoulder (always the origin), the other joints and the
        endpoint, in scene length units.
    """
    q = np.asarray(q, dtype=float)
    single = q.ndim == 1
    qs = check_configs(q, arm.dof)
    # Each link as a complex number of its length and absolute angle; the joints are their sums.
    steps = arm.lengths * np.exp(1j * qs.cumsum(axis=1))
    joints = np.zeros((len(qs), arm.dof + 1, 2))
    tips = steps.cumsum(axis=1)
    joints[:, 1:, 0], joints[:, 1:, 1] = tips.real, tips.imag
    return joints[0] if single else joints


def tip_from_config(arm: Arm, q: np.ndarray) -> np.ndarray:
    """Return the endpoint ``(x, y)`` of shape (2,) or (N, 2) for ``q`` of shape (n,) or (N, n)."""
    return joints_from_config(arm, q)[..., -1, :]


def _two_link_inverse(l1: float, l2: float, pts: np.ndarray) -> np.ndarray:
    """Return both solutions (N, 2 branches, 2) of eqs. 1-2 for points (N, 2) within reach."""
    x, y = pts[:, 0], pts[:, 1]
    r = np.hypot(x, y)
    cos2 = np.clip((r**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    solutions = []
    for t2 in (np.arccos(cos2), -np.arccos(cos2)):
        t1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2))
        solutions.append(np.stack([t1, t2], axis=-1))
    return np.stack(solutions, axis=1)


def configs_from_tip(arm: Arm, xy: np.ndarray, phi: float | np.ndarray | None = None,
                     hand: np.ndarray | None = None) -> np.ndarray:
    """Return both inverse-kinematics solutions (paper eqs. 1-2).

    Parameters
    ----------
    arm : Arm
    xy : array_like, shape (2,) or (N, 2)
        Endpoint positions in scene length units.
    phi : float or array_like of shape (N,), optional
        For an arm of three or more links (required there): the tip's orientation, the
        absolute angle of the last link, radians.
    hand : array_like, shape (n - 3,), optional
        For four links or more (required there): the relative angles ``theta4 .. theta_n``
        the hand keeps, radians. Eqs. 1-2 are solved for the wrist point J3, the tip less
        the hand's links.

    Returns
    -------
    ndarray, shape (2, n) or (N, 2, n)
        For each point, the configurations ``[down, up]`` (see `ELBOWS`), angles wrapped to
        ``[0, 2pi)``. At the boundary of the work space the two coincide.

    Raises
    ------
    OutOfReachError
        If a point (for three links or more: its wrist point) is out of the two first links'
        reach.
    InputError
        If ``phi`` or ``hand`` is missing where it is needed or given where it is not.

    Examples
    --------
    >>> arm = Arm(links=(1.0, 0.8, 0.5, 0.3))
    >>> q = np.array([0.3, 0.9, -0.4, 0.6])
    >>> both = configs_from_tip(arm, tip_from_config(arm, q), q.sum(), hand=q[3:])
    >>> bool(np.allclose(tip_from_config(arm, both), tip_from_config(arm, q)))
    True
    """
    pts = np.asarray(xy, dtype=float)
    single = pts.ndim == 1
    pts = pts[None, :] if single else pts
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"endpoint positions have shape (2,) or (N, 2), got {np.shape(xy)}")
    if (arm.dof >= 3) != (phi is not None):
        need = ("an arm of three or more links needs the tip's orientation phi" if arm.dof >= 3
                else "phi is the tip's orientation of three or more links; a two-link arm "
                     "takes none")
        raise InputError(need)
    if (arm.dof >= 4) != (hand is not None):
        raise InputError("an arm of four or more links needs the hand's angles theta4.. "
                         "(links 3 to n held)" if arm.dof >= 4 else
                         "the hand's angles are for arms of four or more links")
    held = np.zeros(0) if hand is None else check_config(hand, arm.dof - 3)
    l1, l2 = arm.links[:2]
    if phi is not None:
        angles = np.broadcast_to(np.asarray(phi, dtype=float), (len(pts),))
        # Absolute angles of links 3..n: the last is phi, each one before less the next joint.
        behind = np.concatenate([np.cumsum(held[::-1])[::-1], [0.0]])
        absolute = angles[:, None] - behind[None, :]  # (N, n - 2)
        reach = arm.lengths[2:] * np.exp(1j * absolute)
        offset = reach.sum(axis=1)
        wrist = pts - np.stack([offset.real, offset.imag], axis=1)
    else:
        wrist = pts
    r = np.hypot(wrist[:, 0], wrist[:, 1])
    inner, outer = abs(l1 - l2), l1 + l2
    tol = _REACH_RTOL * outer
    bad = ~((r >= inner - tol) & (r <= outer + tol))
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        what = "wrist point" if phi is not None else "point"
        raise OutOfReachError(
            f"{what} ({wrist[i, 0]:.4g}, {wrist[i, 1]:.4g}) at distance {r[i]:.4g} is out of "
            f"reach: the arm reaches {inner:.4g} <= r <= {outer:.4g}"
        )
    out = _two_link_inverse(l1, l2, wrist)
    if phi is not None:
        t3 = absolute[:, :1] - out[..., 0] - out[..., 1]
        rest = np.broadcast_to(held, (*out.shape[:2], len(held)))
        out = np.concatenate([out, t3[..., None], rest], axis=-1)
    out = np.mod(out, 2 * np.pi)
    return out[0] if single else out


def config_from_tip(arm: Arm, xy: np.ndarray, elbow: Elbow,
                    phi: float | np.ndarray | None = None,
                    hand: np.ndarray | None = None) -> np.ndarray:
    """Return the configuration, shape (n,) or (N, n), that puts the tip at ``xy`` with ``elbow``.

    ``phi`` and ``hand`` as in `configs_from_tip` (three links or more; four or more).

    Raises
    ------
    OutOfReachError
        If a point is out of reach.
    InputError
        If ``elbow`` is not ``"up"`` or ``"down"``.
    """
    if elbow not in ELBOWS:
        raise InputError(f"elbow must be 'up' or 'down', got {elbow!r}")
    return configs_from_tip(arm, xy, phi, hand)[..., ELBOWS.index(elbow), :]


def config_from_tip_nearest(arm: Arm, xy: np.ndarray, current: np.ndarray,
                            phi: float | None = None, hand: np.ndarray | None = None
                            ) -> np.ndarray:
    """Return the inverse-kinematics solution nearest to ``current`` on the torus.

    Parameters
    ----------
    arm : Arm
    xy : array_like, shape (2,)
        The endpoint to reach.
    current : array_like, shape (n,)
        The present configuration; the returned one is unwrapped next to it, so that
        ``result - current`` is the short joint motion.
    phi : float, optional
        The tip's orientation, for three links or more.
    hand : array_like, shape (n - 3,), optional
        The hand's angles, for four links or more (`configs_from_tip`).

    Returns
    -------
    ndarray, shape (n,)
    """
    current = check_config(current, arm.dof)
    both = configs_from_tip(arm, check_config(xy, 2), phi, hand)
    best = both[int(np.argmin(torus_distance(both, current)))]
    return current + short_difference(current, best)


def elbow_of_config(q: np.ndarray) -> Elbow:
    """Return ``"down"`` if ``sin(theta2) >= 0`` and ``"up"`` otherwise, for ``q`` of shape (n,)."""
    return "down" if np.sin(check_config(q)[1]) >= 0 else "up"
