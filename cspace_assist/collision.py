"""Exact collision checks of configurations and certified checks of motions.

The single-state check (`is_free`) is exact and uses shapely; it is the validity checker that
planners call. `segment_is_free` certifies a whole straight C-space motion, as DESIGN.md's safety
invariant demands; see its docstring for the argument and the margin.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from .arm import Arm, joints_from_config
from .checks import check_config, check_configs
from .errors import InputError
from .scene import Scene

__all__ = [
    "CONTACT_MARGIN",
    "are_free",
    "clearance",
    "is_free",
    "link_clearances",
    "motion_bounds",
    "motion_reach",
    "path_is_free",
    "segment_is_free",
    "segments_are_free",
]

#: Clearance (scene length units) below which a certified motion check counts the arm as
#: touching an obstacle.
CONTACT_MARGIN = 1e-5

#: A straight motion is refined by halving at most this many times; a gap still uncovered after
#: that means the arm passes within about ``2**-48`` of the motion's length of an obstacle
#: (far below `CONTACT_MARGIN`), and the motion is refused.
_MAX_REFINEMENTS = 48
#: The certified check starts from samples this far apart (radians, in the joint that moves
#: more): long motions then need fewer rounds (1.1 to 1.4 times faster per OMPL motion:
#: benchmarks/bench_segment_check.py).
_FIRST_SPACING = 0.1


def _arm_polylines(scene: Scene, qs: np.ndarray) -> np.ndarray:
    """Return the arm's centre lines (shoulder-elbow-tip) as an (N,) array of LineStrings."""
    return shapely.linestrings(joints_from_config(scene.arm, qs))


def is_free(scene: Scene, q: np.ndarray) -> bool:
    """Return whether the arm at configuration ``q`` (shape (2,), radians) touches no obstacle.

    Exact: the arm's links (capsules of radius ``scene.arm.link_radius``) are tested against the
    obstacles with shapely; touching counts as collision. This is the validity checker that
    planners call once per state, so it computes the joints with scalar math (eqs. 3-4).
    """
    t1, t2 = check_config(q).tolist()
    arm = scene.arm
    elbow = (arm.l1 * math.cos(t1), arm.l1 * math.sin(t1))
    tip = (elbow[0] + arm.l2 * math.cos(t1 + t2), elbow[1] + arm.l2 * math.sin(t1 + t2))
    return not _hits(scene, shapely.LineString([(0.0, 0.0), elbow, tip]))


def are_free(scene: Scene, qs: np.ndarray) -> np.ndarray:
    """Return, for a batch of configurations of shape (N, 2), a bool array of shape (N,).

    Element ``i`` is `is_free` of ``qs[i]``, computed in one vectorised shapely call.
    """
    return ~_hits(scene, _arm_polylines(scene, check_configs(qs)))


def _hits(scene: Scene, lines: object) -> np.ndarray:
    if not scene.obstacles:
        return np.zeros(np.shape(lines), dtype=bool)
    radius = scene.arm.link_radius
    if radius > 0:
        return shapely.dwithin(lines, scene.obstacle_union, radius)
    return shapely.intersects(lines, scene.obstacle_union)


def link_clearances(scene: Scene, qs: np.ndarray) -> np.ndarray:
    """Return each link's clearance from the obstacles.

    Parameters
    ----------
    scene : Scene
    qs : array_like, shape (N, 2) or (2,)

    Returns
    -------
    ndarray, shape (N, 2) or (2,)
        Distance (scene length units) from link 1 and from link 2 to the nearest obstacle, less
        the link radius: zero or negative means contact. ``inf`` when there are no obstacles.
    """
    single = np.ndim(qs) == 1
    joints = joints_from_config(scene.arm, check_configs(qs))
    if not scene.obstacles:
        out = np.full((len(joints), 2), np.inf)
    else:
        # Segments shoulder-elbow and elbow-tip, shape (N, 2 links, 2 points, 2).
        links = np.empty((len(joints), 2, 2, 2))
        links[:, 0] = joints[:, 0:2]
        links[:, 1] = joints[:, 1:3]
        out = shapely.distance(shapely.linestrings(links), scene.obstacle_union)
        out -= scene.arm.link_radius
    return out[0] if single else out


def clearance(scene: Scene, q: np.ndarray) -> np.ndarray | float:
    """Return the arm's clearance: the smaller of `link_clearances`, a float or shape (N,)."""
    c = link_clearances(scene, q).min(axis=-1)
    return float(c) if np.ndim(c) == 0 else c


def motion_reach(arm: Arm, clearances: np.ndarray, displacements: np.ndarray) -> np.ndarray:
    """Return how much of a straight motion one configuration's clearance certifies.

    Parameters
    ----------
    arm : Arm
    clearances : ndarray, shape (K, 2)
        `link_clearances` at a configuration on each motion.
    displacements : ndarray, shape (K, 2)
        Each motion's whole joint change ``b - a``, radians.

    Returns
    -------
    ndarray, shape (K,)
        ``r`` such that the arm stays at least ``CONTACT_MARGIN / 2`` clear on the part of the
        motion within ``r`` (in units of the motion's parameter ``s`` in ``[0, 1]``) of that
        configuration; ``inf`` for a motion that does not move. See `segments_are_free`.
    """
    d = np.asarray(displacements, dtype=float)
    bound = np.stack(motion_bounds(arm, d[:, 0], d[:, 1]), axis=1)
    with np.errstate(divide="ignore"):
        return ((clearances - CONTACT_MARGIN / 2) / bound).min(axis=1)


def motion_bounds(arm: Arm, d1: float | np.ndarray, d2: float | np.ndarray) -> tuple:
    """Return how far a joint change ``(d1, d2)`` (radians) can move any point of each link.

    No point of link 1 moves more than ``l1 |d1|`` and no point of link 2 more than
    ``(l1 + l2) |d1| + l2 |d2|`` (scene units): each arc is longer than its chord. Floats or
    arrays of one shape.
    """
    return arm.l1 * abs(d1), (arm.l1 + arm.l2) * abs(d1) + arm.l2 * abs(d2)


def segments_are_free(scene: Scene, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Certify straight C-space motions; return a bool array of shape (K,).

    Motion ``k`` runs on the straight line from ``starts[k]`` to ``ends[k]`` in the unwrapped
    joint plane (not the short way round: use `cspace_assist.torus.straight_displacements` to
    choose). It is accepted only if no configuration on it collides.

    Parameters
    ----------
    scene : Scene
    starts, ends : array_like, shape (K, 2)
        Joint angles in radians.

    Returns
    -------
    ndarray of bool, shape (K,)

    Notes
    -----
    The certificate: for a joint change ``(d1, d2)`` no point of link 1 moves more than
    ``l1 |d1|`` and no point of link 2 more than ``(l1 + l2) |d1| + l2 |d2|`` (each arc is longer
    than its chord). So if link ``i`` has clearance ``c_i`` at parameter ``s`` of the motion
    ``q(s) = a + s (b - a)``, it stays clear on ``|s' - s| < (c_i - m / 2) / M_i``, ``M_i``
    being that bound for the whole motion. Samples are added where these intervals leave a gap,
    halving the gaps each round, until ``[0, 1]`` is covered. Any sample with clearance below the
    margin ``m = CONTACT_MARGIN`` (1e-5 scene units) is treated as contact and refuses the
    motion, so an accepted motion keeps at least ``m / 2`` from every obstacle along its whole
    length, however thin the obstacle.
    """
    a, b = check_configs(starts), check_configs(ends)
    if a.shape != b.shape:
        raise InputError(f"starts and ends differ in shape: {a.shape} vs {b.shape}")
    margin = CONTACT_MARGIN
    d = b - a
    free = np.ones(len(a), dtype=bool)
    seg, s, reach = np.empty(0, dtype=int), np.empty(0), np.empty(0)
    # First samples: both ends and every _FIRST_SPACING rad between, in one call.
    pieces = np.maximum(1, np.ceil(np.abs(d).max(axis=1) / _FIRST_SPACING)).astype(int)
    new_seg = np.repeat(np.arange(len(a)), pieces + 1)
    starts_at = np.repeat(np.cumsum(pieces + 1) - (pieces + 1), pieces + 1)
    new_s = (np.arange(len(new_seg)) - starts_at) / np.repeat(pieces, pieces + 1)
    for _ in range(_MAX_REFINEMENTS + 1):
        c = link_clearances(scene, a[new_seg] + new_s[:, None] * d[new_seg])
        free[new_seg[c.min(axis=1) < margin]] = False
        new_reach = motion_reach(scene.arm, c, d[new_seg])
        seg, s = np.concatenate([seg, new_seg]), np.concatenate([s, new_s])
        reach = np.concatenate([reach, new_reach])
        keep = free[seg]
        seg, s, reach = seg[keep], s[keep], reach[keep]
        order = np.lexsort((s, seg))
        seg, s, reach = seg[order], s[order], reach[order]
        same = seg[1:] == seg[:-1]
        gap = same & (reach[:-1] + reach[1:] < s[1:] - s[:-1])
        if not gap.any():
            return free
        new_seg, new_s = seg[:-1][gap], 0.5 * (s[:-1][gap] + s[1:][gap])
    free[np.unique(new_seg)] = False
    return free


def segment_is_free(scene: Scene, a: np.ndarray, b: np.ndarray) -> bool:
    """Return whether the straight motion from ``a`` to ``b`` (shape (2,)) is certified free.

    See `segments_are_free` for the certificate and its margin.
    """
    return bool(segments_are_free(scene, check_config(a)[None], check_config(b)[None])[0])


def path_is_free(scene: Scene, path: np.ndarray) -> bool:
    """Return whether every segment of an unwrapped (N, 2) path is certified free.

    A path of one sample is free if that configuration has clearance of at least the margin.
    Consecutive samples more than pi apart in a joint are taken as given (the long way), so a
    wrapped path must be unwrapped first (`cspace_assist.torus.unwrap_path`).
    """
    qs = check_configs(path)
    if len(qs) == 1:
        return bool(clearance(scene, qs[0]) >= CONTACT_MARGIN)
    return bool(segments_are_free(scene, qs[:-1], qs[1:]).all())

