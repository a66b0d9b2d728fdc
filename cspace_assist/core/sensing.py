"""Incomplete information: what an arm's sensors reveal, and the C-space map they make known.

The information models of DESIGN.md (`cspace_assist.core.scene.Information`):

- ``complete``: the operator knows every obstacle (the paper's interface);
- ``proximity`` with range R: every point of an obstacle within R of any link (of its capsule)
  becomes known, wherever the arm has been;
- ``tactile``: a motion that would collide stops at contact, and the obstacles within
  `TACTILE_REACH` of the arm there become known (the touched point and the boundary near it).

What is known in W-space is a shapely geometry, the sensed parts of the obstacles. What is
known in C-space is a `KnownMap`: ``state`` of the map's shape, -1 unknown, 0 known free, 1 known
blocked. Its guarantees, at the centre of every cell (the map's convention):

- known blocked: the arm at the centre touches a sensed part, which is part of an obstacle, so
  the centre collides (computed exactly from the sensed parts' edges, as
  `cspace_assist.core.cspace_map.compute_cspace`, for the new parts only at each update);
- known free: the centre lies in a certified-free ball round a configuration the arm occupied:
  with clearances ``c_k`` of link k there, no point of link k moves more than
  ``motion_bounds(arm, d)[k]`` for a joint change d, so ``motion_bounds(arm, d) < c - margin``
  (`cspace_assist.core.collision.CONTACT_MARGIN`) proves the centre at ``q + d`` free.
"""

from __future__ import annotations

import numpy as np
import shapely

from .arm import joints_from_config
from .checks import check_config, check_configs
from .collision import CONTACT_MARGIN, link_clearances, motion_coefficients
from .cspace_map import check_resolution, default_resolution, occupied_by
from .kernels import MAX_KERNEL_EDGES, configuration_clearances, edges_of, mark_free_ball
from .scene import Information, Scene
from .torus import wrap

__all__ = ["SENSING_STEP", "TACTILE_REACH", "KnownMap", "known_along", "sensed_at",
           "sensing_samples", "stop_at_contact"]

#: What a touch reveals: the obstacles within this distance (scene units) of the arm at contact.
TACTILE_REACH = 0.05
#: Along a path, the configurations sensed are at most this far apart (radians, each joint).
SENSING_STEP = 0.05


def sensing_samples(path: np.ndarray, step: float = SENSING_STEP) -> np.ndarray:
    """Return configurations along a path at most ``step`` apart: where the arm is sensed.

    ``path`` (K, n) unwrapped radians. The samples are the path's points at every ``step`` of
    joint motion along it (the largest joint's change, summed over the segments), and its
    last point: (M, n), the first and last points of the path kept.
    """
    qs = check_configs(path)
    arc = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(qs, axis=0)).max(axis=1))])
    if len(qs) == 1 or arc[-1] == 0.0:
        return qs[:1]
    at = np.append(np.arange(0.0, arc[-1], step), arc[-1])  # at most arc / step + 2 samples
    return np.stack([np.interp(at, arc, qs[:, k]) for k in range(qs.shape[1])], axis=1)


def stop_at_contact(scene: Scene, a: np.ndarray, b: np.ndarray,
                    tolerance: float = 1e-4) -> np.ndarray:
    """Return how far along the straight motion ``a -> b`` the arm gets before contact.

    The configuration, shape (n,), at the largest fraction of the motion whose part up to it is
    certified free (`cspace_assist.core.collision.segment_is_free`), found by bisection to
    within ``tolerance`` radians of joint motion; ``b`` if the whole motion is free, ``a`` if
    no part of it is.
    """
    from .collision import segment_is_free

    a, b = check_config(a, scene.arm.dof), check_config(b, scene.arm.dof)
    if segment_is_free(scene, a, b):
        return b
    lo, hi = 0.0, 1.0
    span = float(np.abs(b - a).max())
    while (hi - lo) * span > tolerance:  # at most log2(span / tolerance) rounds
        mid = 0.5 * (lo + hi)
        if segment_is_free(scene, a, a + mid * (b - a)):
            lo = mid
        else:
            hi = mid
    return a + lo * (b - a)


def _sensed_parts(scene: Scene, qs: np.ndarray, reach: float) -> shapely.Geometry:
    """Return the obstacle points within ``reach`` of the arm at any of ``qs`` (K, n).

    Each arm's capsules grown by ``reach`` are cut with the obstacles first, then the small
    pieces are joined (much faster than joining K bodies). The grown capsules are polygons
    inscribed in the exact ones, so what is returned lies within the obstacles and within
    ``reach`` of the arm.
    """
    lines = shapely.linestrings(joints_from_config(scene.arm, qs))
    bodies = shapely.buffer(lines, scene.arm.link_radius + reach, quad_segs=8)
    pieces = shapely.intersection(bodies, scene.obstacle_union)
    return shapely.union_all(pieces[~shapely.is_empty(pieces)])


def sensed_at(scene: Scene, q: np.ndarray, information: Information | None = None, *,
              contact: bool = False) -> shapely.Geometry:
    """Return the parts of the obstacles the arm senses at configuration ``q``, or at several.

    Parameters
    ----------
    scene : Scene
    q : array_like, shape (n,) or (K, n)
        One configuration, or K of them (what is sensed at any of them).
    information : Information, optional
        The scene's own by default.
    contact : bool
        Whether the arm is touching an obstacle here (a refused motion stopped at ``q``):
        only then does tactile sensing reveal anything.

    Returns
    -------
    shapely geometry
        Polygons (possibly empty), each within an obstacle.
    """
    info = scene.information if information is None else information
    qs = check_configs(q, scene.arm.dof)
    if not scene.obstacles:
        return shapely.Polygon()
    if info.model == "complete":
        return scene.obstacle_union
    if info.model == "proximity":
        reach = info.range
    elif contact:
        reach = TACTILE_REACH
    else:
        return shapely.Polygon()
    return _sensed_parts(scene, qs, reach)


class KnownMap:
    """What the operator knows of C-space: ``state`` -1 unknown, 0 known free, 1 known blocked.

    See the module docstring for the guarantees. Start with nothing known, then call `visit`
    for every configuration the arm occupies (and `touch` where a motion stopped at contact).

    Parameters
    ----------
    scene : Scene
    resolution : int, optional
        Cells per axis; the arm's default when omitted.
    information : Information, optional
        The scene's own by default.
    occupied : ndarray of bool, optional
        The scene's map at this resolution, if the caller has it: complete information then
        takes it instead of computing it again.
    """

    def __init__(self, scene: Scene, resolution: int | None = None,
                 information: Information | None = None, occupied: np.ndarray | None = None):
        dof = scene.arm.dof
        self.scene = scene
        self.information = scene.information if information is None else information
        self.resolution = check_resolution(
            default_resolution(dof) if resolution is None else resolution, dof)
        self._state = np.full((self.resolution,) * dof, -1, dtype=np.int8)
        self._pending: list[shapely.Geometry] = []  # sensed pieces not yet in the map
        self.sensed: shapely.Geometry = shapely.Polygon()
        #: The sensed pieces in the order they were sensed; `sensed` is their union.
        self.pieces: list[shapely.Geometry] = []
        self._coefficients = motion_coefficients(scene.arm)
        self._occupied = occupied  # the scene's map, if already computed (complete information)
        self._all_known = False
        #: Counts the updates that changed `state` or `sensed` (a display redraws on a change).
        self.updates = 0
        self._edges: tuple[int, np.ndarray] | None = None  # (pieces, edges of sensed)
        self._sensed_obstacles: set[int] = set()
        self._pieces_counted = 0  # of `pieces`, those `sensed_obstacles` has looked at

    @property
    def state(self) -> np.ndarray:
        """Return the map: -1 unknown, 0 known free, 1 known blocked, shape (N,) * n int8.

        The exact map of the obstacle parts sensed since the last reading is computed now, in
        one pass (a planner that senses at every motion reads it once per plan).
        """
        if self._pending:
            pieces, self._pending = tuple(self._pending), []
            self._state[occupied_by(self.scene, pieces, self.resolution)] = 1
        return self._state

    def collides(self, qs: np.ndarray, since: int = 0) -> bool:
        """Return whether the arm at any of ``qs`` (K, n) touches what was sensed.

        Only the pieces sensed from ``pieces[since]`` on are tested (all by default). Exact, in
        W-space (the sensed parts are parts of obstacles, so such a configuration collides);
        compiled over the pieces' edges, shapely beyond `MAX_KERNEL_EDGES`.
        """
        qs = check_configs(qs, self.scene.arm.dof)
        if len(self.pieces) <= since or not len(qs):
            return False
        if since == 0:
            if self._edges is None or self._edges[0] != len(self.pieces):
                self._edges = (len(self.pieces), edges_of(self.sensed))
            geometry, edges = self.sensed, self._edges[1]
        else:
            geometry = shapely.union_all(self.pieces[since:])
            edges = edges_of(geometry)
        arm = self.scene.arm
        if len(edges) <= MAX_KERNEL_EDGES:
            clear = configuration_clearances(qs, arm.lengths, arm.link_radius, edges)
            return bool((clear <= 0).any())
        lines = shapely.linestrings(joints_from_config(arm, qs))
        return bool(shapely.dwithin(lines, geometry, arm.link_radius).any())

    def cells_of(self, qs: np.ndarray) -> np.ndarray:
        """Return the cells, shape (K, n) int, of configurations ``qs`` (K, n), radians."""
        qs = check_configs(qs, self.scene.arm.dof)
        h = 2 * np.pi / self.resolution
        return np.floor(wrap(qs) / h).astype(int) % self.resolution

    @property
    def known_fraction(self) -> float:
        """Return the fraction of cells known (free or blocked)."""
        return float((self.state >= 0).mean())

    def visit(self, q: np.ndarray) -> None:
        """Learn at a configuration the arm occupies: its sensed obstacles, its free ball.

        With complete information the first visit makes the whole map known (the exact map:
        its occupied centres blocked, the others free); later visits add nothing.
        """
        self.visit_all(np.asarray(q, dtype=float)[None])

    def visit_all(self, qs: np.ndarray) -> None:
        """Learn at K configurations (K, n) at once: as K visits, with one sensing update.

        The obstacle parts sensed at all of them are added together, so that the exact map of
        the new parts is computed once (a drag's updates between two redraws, a planner's
        stretch of motion).
        """
        qs = check_configs(qs, self.scene.arm.dof)
        if not len(qs):
            return
        if self.information.model == "complete":
            if not self._all_known:
                occupied = (occupied_by(self.scene, self.scene.obstacles, self.resolution)
                            if self._occupied is None else self._occupied)
                self._state[...] = occupied.astype(np.int8)
                self.sensed = self.scene.obstacle_union
                self._all_known = True
                self.updates += 1
            return
        clearances = link_clearances(self.scene, qs)
        if self.information.model == "proximity":
            # An arm farther than the range from every obstacle senses nothing: only the
            # others are cut with the obstacles (the same parts, without their shapely work).
            near = clearances.min(axis=1) <= self.information.range
            if near.any():
                self._learn(sensed_at(self.scene, qs[near], self.information))
        for q, clear in zip(qs, clearances - CONTACT_MARGIN, strict=True):
            self._free_ball(q, clear)

    def touch(self, q: np.ndarray) -> None:
        """Learn at a contact: a motion that would collide stopped at ``q`` (tactile only)."""
        self.touch_all(np.asarray(q, dtype=float)[None])

    def touch_all(self, qs: np.ndarray) -> None:
        """Learn at K contacts (K, n) at once, with one sensing update (tactile only)."""
        if self.information.model != "tactile":
            return
        qs = check_configs(qs, self.scene.arm.dof)
        if len(qs):
            self._learn(sensed_at(self.scene, qs, self.information, contact=True))

    def sensed_obstacles(self) -> frozenset[int]:
        """Return the indices of the obstacles of which a part of positive area is known.

        Only the pieces sensed since the last call are looked at, each against the obstacles
        not yet counted whose bounds it meets.
        """
        obstacles = self.scene.obstacles
        for piece in self.pieces[self._pieces_counted:]:
            unseen = [k for k in range(len(obstacles)) if k not in self._sensed_obstacles]
            if not unseen:
                break
            near = shapely.intersects(np.array([obstacles[k] for k in unseen]), piece)
            self._sensed_obstacles.update(
                k for k, hit in zip(unseen, near, strict=True)
                if hit and shapely.intersection(obstacles[k], piece).area > 0)
        self._pieces_counted = len(self.pieces)
        return frozenset(self._sensed_obstacles)

    def _learn(self, parts: shapely.Geometry) -> None:
        """Add sensed obstacle parts; mark the cells their new pieces block."""
        new = shapely.difference(parts, self.sensed) if not self.sensed.is_empty else parts
        pieces = tuple(p for p in shapely.get_parts(new)
                       if p.geom_type == "Polygon" and p.area > 0)
        if not pieces:
            return
        self.sensed = shapely.union_all([self.sensed, *pieces])
        self._pending.extend(pieces)  # mapped when `state` is read
        self.pieces.extend(pieces)
        self.updates += 1

    def _free_ball(self, q: np.ndarray, clear: np.ndarray) -> None:
        """Mark known free the cell centres in the certified-free ball round ``q``.

        ``clear``: the clearance of each link at ``q`` less the contact margin, shape (n,).
        """
        if clear.min() <= 0:
            return
        coeff = self._coefficients
        h = 2 * np.pi / self.resolution
        # Along axis i no joint change larger than min over k >= i of c_k / C[i, k] can stay
        # clear, which bounds the window of cells to test.
        with np.errstate(divide="ignore"):
            half = np.array([np.min(np.where(coeff[i, i:] > 0, clear[i:] / coeff[i, i:],
                                             np.inf)) for i in range(len(q))])
        half = np.minimum(half, np.pi)  # at most the whole circle
        here = wrap(q)
        first = np.floor((here - half) / h - 0.5).astype(int)
        counts = np.ceil((here + half) / h - 0.5).astype(int) - first + 1
        # Bounded: at most N + 2 cells a side, 512^2 or 128^3 by default; only the cells not
        # known yet are tested (a drag's balls overlap). The known-free cells never conflict
        # with pending pieces.
        if mark_free_ball(self._state, first, counts, here, coeff, clear):
            self.updates += 1


def known_along(scene: Scene, path: np.ndarray, contacts: np.ndarray | None = None,
                resolution: int | None = None,
                information: Information | None = None) -> KnownMap:
    """Return what the arm knows after moving along ``path`` (K, n), and feeling ``contacts``.

    The path is sensed at `sensing_samples`; ``contacts`` (M, n) are the configurations where
    a motion was refused at contact (tactile sensing; thinned to one per `SENSING_STEP` of
    joint motion, in the order given). One sensing update for all of them.
    """
    known = KnownMap(scene, resolution, information)
    known.visit_all(sensing_samples(path))
    if contacts is not None and len(contacts):
        kept = [np.asarray(contacts[0], dtype=float)]
        for q in np.asarray(contacts[1:], dtype=float):
            if np.abs(q - kept[-1]).max() >= SENSING_STEP:
                kept.append(q)
        known.touch_all(np.array(kept))
    return known
