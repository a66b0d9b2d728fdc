"""Exact collision checks of configurations and certified checks of motions.

The single-state check (`is_free`) is exact; it is the validity checker that planners call.
`segment_is_free` certifies a whole straight C-space motion, as DESIGN.md's safety invariant
demands; see its docstring for the argument and the margin. Both rest on the links' clearances,
computed by the compiled kernels of `cspace_assist.core.kernels` over the obstacles' edges
(shapely, the oracle of the tests, for obstacles of more than ``MAX_KERNEL_EDGES`` edges).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np
import shapely

from .arm import Arm, joints_from_config
from .checks import check_config, check_configs
from .errors import InputError
from .kernels import (
    MAX_KERNEL_EDGES,
    clearances_of,
    configuration_clearances,
    motions_are_free,
    motions_of,
    segment_clearances,
)
from .scene import Scene

__all__ = [
    "CONTACT_MARGIN",
    "are_free",
    "certificate_arguments",
    "clearance",
    "clearance_reader",
    "is_free",
    "link_clearances",
    "motion_bounds",
    "motion_coefficients",
    "motion_checker",
    "motion_reach",
    "path_is_free",
    "segment_is_free",
    "segments_are_free",
    "shapely_link_clearances",
    "state_checker",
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
    """Return the arm's centre lines (shoulder, joints, tip) as an (N,) array of LineStrings."""
    return shapely.linestrings(joints_from_config(scene.arm, qs))


def is_free(scene: Scene, q: np.ndarray, t: float | None = None) -> bool:
    """Return whether the arm at configuration ``q`` (shape (n,), radians) touches no obstacle.

    Exact: the arm's links (capsules of radius ``scene.arm.link_radius``) against the
    obstacles; touching counts as collision. This is the validity checker that planners call
    once per state, so it computes the joints with scalar math (eqs. 3-4). Among moving
    obstacles (``scene.motions``) it needs the time ``t``, seconds
    (`cspace_assist.core.spacetime.is_free_at`); a static scene ignores it.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("paper-fig3")
    >>> is_free(scene, scene.start.config), is_free(scene, [4.8, 0.39])
    (True, False)
    """
    if scene.motions:
        if t is None:
            scene.require_static("a check without a time")
        from .spacetime import is_free_at

        return is_free_at(scene, q, t)
    angles = check_config(q, scene.arm.dof).tolist()
    x = y = absolute = 0.0
    points = [(0.0, 0.0)]
    for length, angle in zip(scene.arm.links, angles, strict=True):
        absolute += angle
        x, y = x + length * math.cos(absolute), y + length * math.sin(absolute)
        points.append((x, y))
    if _compiled(scene):
        joints = np.array(points)[None]
        return bool(segment_clearances(joints, scene.obstacle_edges).min() >
                    scene.arm.link_radius)
    return not _hits(scene, shapely.LineString(points))


def are_free(scene: Scene, qs: np.ndarray) -> np.ndarray:
    """Return, for a batch of configurations of shape (N, n), a bool array of shape (N,).

    Element ``i`` is `is_free` of ``qs[i]``, computed in one call (a static scene).
    """
    scene.require_static("a check without a time")
    qs = check_configs(qs, scene.arm.dof)
    if _compiled(scene):
        return link_clearances(scene, qs).min(axis=1) > 0
    return ~_hits(scene, _arm_polylines(scene, qs))


def _compiled(scene: Scene) -> bool:
    """Return whether the compiled kernels check this scene (obstacles of few enough edges)."""
    return bool(scene.obstacles) and len(scene.obstacle_edges) <= MAX_KERNEL_EDGES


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
    qs : array_like, shape (N, n) or (n,)

    Returns
    -------
    ndarray, shape (N, n) or (n,)
        Distance (scene length units) from each link to the nearest obstacle, less the link
        radius: zero or negative means contact. ``inf`` when there are no obstacles.
    """
    scene.require_static("a clearance without a time")
    single = np.ndim(qs) == 1
    dof = scene.arm.dof
    qs = check_configs(qs, dof)
    if not scene.obstacles:
        out = np.full((len(qs), dof), np.inf)
    elif _compiled(scene):
        out = configuration_clearances(qs, scene.arm.lengths, scene.arm.link_radius,
                                       scene.obstacle_edges)
    else:
        out = _shapely_clearances(scene, joints_from_config(scene.arm, qs))
    return out[0] if single else out


def clearance_reader(scene: Scene) -> Callable[[np.ndarray], np.ndarray]:
    """Return `link_clearances` of the scene as a function of (K, n) float64 arrays, unchecked.

    For hot loops that pass well-formed configurations (a sensor's thousands of small
    batches): the checks and dispatch of `link_clearances` are done once, here.
    """
    dof = scene.arm.dof
    if not scene.obstacles:
        return lambda qs: np.full((len(qs), dof), np.inf)
    if _compiled(scene):
        return clearances_of(scene.arm.lengths, scene.arm.link_radius, scene.obstacle_edges)
    return lambda qs: _shapely_clearances(scene, joints_from_config(scene.arm, qs))


def state_checker(scene: Scene) -> Callable[[np.ndarray], bool]:
    """Return `is_free` of the scene as a function of one configuration, unchecked.

    For a planner's validity callback, called thousands of times with well-formed
    configurations (n,) float64: the dispatch and the arrays are prepared once, here (about
    3 us a call against 13 us for `is_free` on the built-in scenes).
    """
    if not _compiled(scene):
        return lambda q: is_free(scene, q)
    clearances = clearance_reader(scene)
    return lambda q: bool(clearances(q.reshape(1, -1)).min() > 0)


def motion_checker(scene: Scene) -> Callable[[np.ndarray, np.ndarray], bool]:
    """Return `segment_is_free` of the scene as a function of ``(a, b)``, unchecked.

    As `state_checker`, for a planner's motion callback: ``a`` and ``b`` (n,) float64.
    """
    arguments = certificate_arguments(scene)
    if arguments is None:
        return lambda a, b: segment_is_free(scene, a, b)
    motions = motions_of(*arguments)
    return lambda a, b: bool(motions(a.reshape(1, -1), b.reshape(1, -1))[0])


def shapely_link_clearances(scene: Scene, qs: np.ndarray) -> np.ndarray:
    """Return `link_clearances` of configurations (N, n) by shapely: the kernels' oracle."""
    return _shapely_clearances(scene, joints_from_config(scene.arm, check_configs(qs)))


def _shapely_clearances(scene: Scene, joints: np.ndarray) -> np.ndarray:
    """Return `link_clearances` from the joints (N, n + 1, 2), by shapely."""
    links = np.empty((len(joints), scene.arm.dof, 2, 2))  # each link's two ends
    links[:, :, 0] = joints[:, :-1]
    links[:, :, 1] = joints[:, 1:]
    return shapely.distance(shapely.linestrings(links), scene.obstacle_union) - \
        scene.arm.link_radius


def clearance(scene: Scene, q: np.ndarray) -> np.ndarray | float:
    """Return the arm's clearance: the smaller of `link_clearances`, a float or shape (N,).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("paper-fig3")
    >>> round(clearance(scene, scene.start.config), 3)
    0.119
    """
    c = link_clearances(scene, q).min(axis=-1)
    return float(c) if np.ndim(c) == 0 else c


def motion_reach(arm: Arm, clearances: np.ndarray, displacements: np.ndarray) -> np.ndarray:
    """Return how much of a straight motion one configuration's clearance certifies.

    Parameters
    ----------
    arm : Arm
    clearances : ndarray, shape (K, n)
        `link_clearances` at a configuration on each motion.
    displacements : ndarray, shape (K, n)
        Each motion's whole joint change ``b - a``, radians.

    Returns
    -------
    ndarray, shape (K,)
        ``r`` such that the arm stays at least ``CONTACT_MARGIN / 2`` clear on the part of the
        motion within ``r`` (in units of the motion's parameter ``s`` in ``[0, 1]``) of that
        configuration; ``inf`` for a motion that does not move. See `segments_are_free`.
    """
    bound = motion_bounds(arm, displacements)
    with np.errstate(divide="ignore"):
        return ((clearances - CONTACT_MARGIN / 2) / bound).min(axis=1)


def motion_coefficients(arm: Arm) -> np.ndarray:
    """Return the (n, n) matrix ``C`` with ``C[i, k]`` the reach from joint i+1 to link k+1's end.

    ``C[i, k] = l_i + ... + l_k`` for ``i <= k`` and 0 otherwise (0-based), so that
    ``|d| @ C`` is `motion_bounds`. Read-only (one per arm, kept).
    """
    return _coefficients(arm.links)


@lru_cache(maxsize=64)
def _coefficients(links: tuple[float, ...]) -> np.ndarray:
    lengths = np.asarray(links)
    upper = np.triu(np.ones((len(links), len(links))))
    out = upper * (upper * lengths[None, :]).cumsum(axis=1)
    out.flags.writeable = False
    return out


def motion_bounds(arm: Arm, displacements: np.ndarray) -> np.ndarray:
    """Return how far a joint change can move any point of each link (scene units).

    Parameters
    ----------
    arm : Arm
    displacements : array_like, shape (..., n)
        Joint changes, radians.

    Returns
    -------
    ndarray, shape (..., n)
        For link ``k``: ``sum over joints i <= k of |d_i|`` times the length from joint ``i``
        to link ``k``'s end (`motion_coefficients`): turning joint ``i`` moves every point of
        link ``k`` along an arc of at most that radius, and each arc is longer than its chord.
        Two links: ``l1 |d1|`` and ``(l1 + l2) |d1| + l2 |d2|``.
    """
    return np.abs(np.asarray(displacements, dtype=float)) @ motion_coefficients(arm)


def segments_are_free(scene: Scene, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Certify straight C-space motions; return a bool array of shape (K,).

    Motion ``k`` runs on the straight line from ``starts[k]`` to ``ends[k]`` in the unwrapped
    joint space (not the short way round: use `cspace_assist.core.torus.straight_displacements` to
    choose). It is accepted only if no configuration on it collides.

    Parameters
    ----------
    scene : Scene
    starts, ends : array_like, shape (K, n)
        Joint angles in radians.

    Returns
    -------
    ndarray of bool, shape (K,)

    Notes
    -----
    The certificate: for a joint change ``d`` no point of link ``k`` moves more than
    ``M_k = sum over i <= k of |d_i| (l_i + ... + l_k)`` (`motion_bounds`; for two links
    ``l1 |d1|`` and ``(l1 + l2) |d1| + l2 |d2|``), each arc being longer than its chord. So if
    link ``i`` has clearance ``c_i`` at parameter ``s`` of the motion
    ``q(s) = a + s (b - a)``, it stays clear on ``|s' - s| < (c_i - m / 2) / M_i``, ``M_i``
    being that bound for the whole motion. Samples are added where these intervals leave a gap,
    halving the gaps each round, until ``[0, 1]`` is covered. Any sample with clearance below the
    margin ``m = CONTACT_MARGIN`` (1e-5 scene units) is treated as contact and refuses the
    motion, so an accepted motion keeps at least ``m / 2`` from every obstacle along its whole
    length, however thin the obstacle.
    """
    scene.require_static("a check of motions without times")
    a, b = check_configs(starts, scene.arm.dof), check_configs(ends, scene.arm.dof)
    if a.shape != b.shape:
        raise InputError(f"starts and ends differ in shape: {a.shape} vs {b.shape}")
    arguments = certificate_arguments(scene)
    if arguments is not None:
        return motions_are_free(a, b, *arguments)
    return _segments_are_free(scene, a, b, link_clearances)


def certificate_arguments(scene: Scene) -> tuple | None:
    """Return what the compiled certificate takes besides the motions, or None.

    ``(lengths, link_radius, motion_coefficients, obstacle_edges, CONTACT_MARGIN,
    first_spacing, max_refinements)`` for `cspace_assist.core.kernels.motions_are_free` (and
    compiled callers of `cspace_assist.core.kernels.certify_motions`: the arrays are C-ordered,
    writable float64, the coefficients a copy); None for a scene the kernels do not check (no
    obstacles, or more than `MAX_KERNEL_EDGES` edges).
    """
    if not _compiled(scene):
        return None
    arm = scene.arm
    return (arm.lengths, arm.link_radius, np.array(motion_coefficients(arm)),
            scene.obstacle_edges, CONTACT_MARGIN, _FIRST_SPACING, _MAX_REFINEMENTS)


def _segments_are_free(scene: Scene, a: np.ndarray, b: np.ndarray,
                       clearances: Callable[[Scene, np.ndarray], np.ndarray]) -> np.ndarray:
    """Return `segments_are_free` in numpy, over ``clearances(scene, qs)``.

    The certificate's loop as it was before the compiled kernels: the check of scenes with very
    many edges, and over shapely's clearances (`shapely_link_clearances`) the benchmark's
    baseline.
    """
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
        c = clearances(scene, a[new_seg] + new_s[:, None] * d[new_seg])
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


def segment_is_free(scene: Scene, a: np.ndarray, b: np.ndarray, t0: float | None = None,
                    t1: float | None = None) -> bool:
    """Return whether the straight motion from ``a`` to ``b`` (shape (n,)) is certified free.

    See `segments_are_free` for the certificate and its margin. Among moving obstacles
    (``scene.motions``) the motion runs from ``a`` at time ``t0`` to ``b`` at ``t1``, seconds,
    and is certified at every instant (`cspace_assist.core.spacetime`); a static scene
    ignores the times.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("paper-fig3")
    >>> q = scene.start.config
    >>> segment_is_free(scene, q, q + [0.1, 0.0]), segment_is_free(scene, q, q + [2.0, 0.0])
    (True, False)
    """
    if scene.motions:
        if t0 is None or t1 is None:
            scene.require_static("a check of a motion without times")
        from .spacetime import segment_is_free_in_time

        return segment_is_free_in_time(scene, a, b, t0, t1)
    dof = scene.arm.dof
    return bool(segments_are_free(scene, check_config(a, dof)[None],
                                  check_config(b, dof)[None])[0])


def path_is_free(scene: Scene, path: np.ndarray) -> bool:
    """Return whether every segment of an unwrapped (N, n) path is certified free.

    A path of one sample is free if that configuration has clearance of at least the margin.
    Consecutive samples more than pi apart in a joint are taken as given (the long way), so a
    wrapped path must be unwrapped first (`cspace_assist.core.torus.unwrap_path`).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("paper-fig3")
    >>> q = scene.start.config
    >>> path_is_free(scene, [q, q + [0.1, 0.0], q + [0.1, 0.1]])
    True
    """
    qs = check_configs(path, scene.arm.dof)
    if len(qs) == 1:
        return bool(clearance(scene, qs[0]) >= CONTACT_MARGIN)
    return bool(segments_are_free(scene, qs[:-1], qs[1:]).all())

