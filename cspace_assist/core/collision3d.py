"""Collision analysis of a spatial arm among 3-D obstacles, certified along a motion.

Exact at a configuration, and a motion accepted only if certified along its whole length.
Capsules and spheres against boxes, spheres and capsules are measured by compiled kernels of
our own (`cspace_assist.core.kernels3d`, exact); every other pair of shapes by FCL
(python-fcl: cylinders as they are, meshes by their convex hulls), less `FCL_MARGIN`.
`Collider` is built once per scene (the shapes, the link pairs checked: not adjacent in the
chain and not allowed by the scene); `Collider.clearances` gives each link's distance to the
obstacles and each checked pair's distance, less the scene's padding (a shape grown by ``p``
is at distance ``d - p``; contact counts as collision). `Collider.segment_is_free` certifies a
motion as DESIGN.md says: from the start, it advances by the share of the motion over which
no link can move as far as its clearance (`cspace_assist.core.motion_bound3d`), and no pair
as far as theirs, until the end; a share below `SMALLEST_SHARE` is refused.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .kernels3d import arm_distances, arm_touches, axis_depths, certify_motion, chain_frames
from .motion_bound3d import link_motion_bound, reach_table
from .scene3d import Scene3D
from .urdf import UrdfShape

__all__ = ["DEPTH_SAMPLES", "FCL_MARGIN", "ROUND_KINDS", "SMALLEST_SHARE", "Collider"]

#: The least share of a motion one step of the certified check advances (2**16 steps at
#: most); a motion that needs less (closer than the check resolves) is refused.
SMALLEST_SHARE = 2.0 ** -16
#: The shapes the compiled kernels measure as capsules (a sphere: one of length 0).
ROUND_KINDS = ("capsule", "sphere")
#: Metres taken off every distance FCL gives: its GJK overestimates a distance by up to
#: about 0.4 mm (capsules against boxes and hulls, measured against the exact kernels), and
#: a clearance must never be larger than the true one. Closer than this counts as contact.
FCL_MARGIN = 1e-3
#: Points along a capsule's axis whose depth in a box certifies a cell blocked
#: (`Collider.blocked_many`).
DEPTH_SAMPLES = 9


def _bodies(chain: tuple, root: str) -> tuple[dict[str, str], dict[str, str]]:
    """Return each chain link's rigid body, and each body's parent body across its joint.

    Links joined by fixed joints move as one body (named by its first link: the root, or a
    moving joint's child); two bodies are adjacent when one moving joint joins them. A link
    is never checked against its own body or an adjacent one (DESIGN.md: adjacent links).
    """
    body = {root: root}
    above: dict[str, str] = {}
    for joint in chain:
        if joint.moves:
            body[joint.child] = joint.child
            above[joint.child] = body[joint.parent]
        else:
            body[joint.child] = body[joint.parent]
    return body, above


def _geometry(shape: UrdfShape):
    """Return the FCL geometry of a shape, in its own frame."""
    import fcl

    if shape.kind == "box":
        return fcl.Box(*shape.size)
    if shape.kind == "sphere":
        return fcl.Sphere(float(shape.size[0]))
    if shape.kind == "cylinder":
        return fcl.Cylinder(float(shape.size[0]), float(shape.size[1]))
    if shape.kind == "capsule":
        return fcl.Capsule(float(shape.size[0]), float(shape.size[1]))
    from scipy.spatial import ConvexHull

    hull = ConvexHull(shape.hull)
    faces = np.column_stack([np.full(len(hull.simplices), 3), hull.simplices]).ravel()
    return fcl.Convex(shape.hull, len(hull.simplices), faces)


def _relative_reach(reach: np.ndarray, pair_links: np.ndarray,
                    moving: np.ndarray) -> np.ndarray:
    """Return how far each pair's later link can move relative to its earlier, per joint.

    ``reach`` (M, J): `reach_table`; ``pair_links`` (P, 2): each pair's links (the root J);
    ``moving`` (M,): the moving joints' places in the chain. The joints up to the earlier
    link's move both links as one rigid body, which keeps their distance: only the joints
    after it count, each by its reach to the later link. Returns (P, M): times the joints'
    changes' sizes, a bound on the change of the pair's distance.
    """
    order = np.where(pair_links == reach.shape[1], -1, pair_links)  # the root before all
    earlier, later = order.min(axis=1), order.max(axis=1)
    return np.where(moving[None, :] > earlier[:, None], reach[:, later].T, 0.0)


def _axis_ends(shape: UrdfShape) -> np.ndarray:
    """Return a capsule's or a sphere's axis ends in the frame it is given in, (2, 3) metres.

    A link's shape in its link's frame; an obstacle in the world's.
    """
    half = float(shape.size[1]) / 2 if shape.kind == "capsule" else 0.0
    ends = np.array([[0.0, 0.0, -half], [0.0, 0.0, half]])
    return ends @ shape.frame[:3, :3].T + shape.frame[:3, 3]


def _transform(frame: np.ndarray):
    import fcl

    return fcl.Transform(frame[:3, :3], frame[:3, 3])


class Collider:
    """The collision analysis of one 3-D scene (built once; `clearances` per configuration).

    Capsules and spheres of the links against box, sphere and capsule obstacles, and
    against each other, are measured exactly by the compiled kernels
    (`kernels3d.arm_distances`); every other pair of shapes by FCL, less `FCL_MARGIN`.

    Examples
    --------
    >>> from cspace_assist.core.scene3d import SCENE3D_FORMAT, scene3d_from_dict
    >>> scene = scene3d_from_dict({
    ...     "format": SCENE3D_FORMAT, "name": "a box",
    ...     "arm": {"urdf": "elbow3", "joints": ["base", "shoulder", "elbow"]},
    ...     "obstacles": [{"box": {"size": [0.2, 0.2, 0.2]}, "pose": {"xyz": [0.5, 0, 0.3]}}],
    ...     "start": {"theta": [3.0, 0.0, 0.0]}, "target": {"theta": [0.0, 0.0, 0.0]}})
    >>> collider = Collider(scene)
    >>> collider.is_free(scene.start), collider.is_free(scene.target)  # facing away, into it
    (True, False)
    """

    def __init__(self, scene: Scene3D):
        import fcl

        self.scene = scene
        self.chain = scene.chain
        self.steered = scene.steered
        # Each link's shapes by the link's index: the chain's joints' children, then the root
        # (index J: it does not move).
        owners = [joint.child for joint in self.chain] + [scene.robot.root]
        shapes = [(k, shape) for k, link in enumerate(owners)
                  for shape in scene.robot.collisions.get(link, ())]
        self._link_of = np.array([k for k, _ in shapes], dtype=np.int64)
        self._shapes = [shape for _, shape in shapes]
        self._objects = [fcl.CollisionObject(_geometry(shape)) for _, shape in shapes]
        self._shape_frames = np.array([shape.frame for _, shape in shapes]).reshape(-1, 4, 4)
        rounded = np.array([shape.kind in ROUND_KINDS for _, shape in shapes], dtype=bool)
        self._capsules = np.flatnonzero(rounded)
        self._capsule_ends = np.array([_axis_ends(shapes[i][1]) for i in self._capsules]
                                      ).reshape(-1, 2, 3)
        self._capsule_radius = np.array([float(shapes[i][1].size[0]) for i in self._capsules])
        boxes = [shape for shape in scene.obstacles if shape.kind == "box"]
        self._box_inverse = np.array([np.linalg.inv(b.frame) for b in boxes]).reshape(-1, 4, 4)
        self._box_half = np.array([b.size / 2 for b in boxes]).reshape(-1, 3)
        round_obstacles = [shape for shape in scene.obstacles if shape.kind in ROUND_KINDS]
        self._round_ends = np.array([_axis_ends(r) for r in round_obstacles]).reshape(-1, 2, 3)
        self._round_radius = np.array([float(r.size[0]) for r in round_obstacles])
        # FCL's share: a link's other shapes against every obstacle, its capsules against
        # the obstacles of other kinds (cylinders, meshes).
        placed = [(o.kind == "box" or o.kind in ROUND_KINDS,
                   fcl.CollisionObject(_geometry(o), _transform(o.frame)))
                  for o in scene.obstacles]
        self._fcl_obstacles = [(i, obstacle) for i in range(len(shapes))
                               for compiled, obstacle in placed
                               if not (rounded[i] and compiled)]
        body, above = _bodies(self.chain, scene.robot.root)
        pairs = []
        for a in range(len(shapes)):
            for b in range(a + 1, len(shapes)):
                la, lb = owners[shapes[a][0]], owners[shapes[b][0]]
                ba, bb = body[la], body[lb]
                if (ba == bb or above.get(ba) == bb or above.get(bb) == ba
                        or frozenset({la, lb}) in scene.allowed_pairs):
                    continue  # one rigid body, or two a joint joins: never checked
                pairs.append((a, b))
        self._pairs = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        in_kernel = rounded[self._pairs].all(axis=1) if pairs else np.zeros(0, dtype=bool)
        capsule_index = np.full(len(shapes), -1, dtype=np.int64)
        capsule_index[self._capsules] = np.arange(len(self._capsules))
        self._kernel_pairs = np.flatnonzero(in_kernel)
        self._kernel_pair_capsules = capsule_index[self._pairs[in_kernel]].reshape(-1, 2)
        self._fcl_pairs = np.flatnonzero(~in_kernel)
        self._reach = reach_table(self.chain, scene.robot.collisions, scene.padding)
        self._origins = np.array([j.origin for j in self.chain]).reshape(-1, 4, 4)
        self._axes = np.array([j.axis if j.moves else np.zeros(3) for j in self.chain]
                              ).reshape(-1, 3)
        names = [j.name for j in self.chain]
        self._angles = np.array([scene.fixed.get(name, 0.0) for name in names])
        self._steered_index = np.array([names.index(name) for name in self.steered],
                                       dtype=np.int64)
        # The chain with the held joints turned into their origins (a joint held at its
        # angle is a fixed one there): only the steered joints turn per configuration.
        steered = np.zeros(len(names), dtype=bool)
        steered[self._steered_index] = True
        self._held_origins = self._origins.copy()
        for j in np.flatnonzero(~steered & (np.abs(self._axes).sum(axis=1) > 0)):
            self._held_origins[j] = chain_frames(self._origins[j:j + 1], self._axes[j:j + 1],
                                                 self._angles[None, j:j + 1])[0, 0]
        self._held_axes = np.where(steered[:, None], self._axes, 0.0)
        self._moving = np.array([j.moves for j in self.chain], dtype=bool)
        # Each steered joint's place among the moving joints (`link_motion_bound`'s order).
        self._steered_moving = (np.cumsum(self._moving) - 1)[self._steered_index]
        self._pair_reach = _relative_reach(self._reach, self._link_of[self._pairs],
                                           np.flatnonzero(self._moving))
        self._certify_args = (
            self._held_origins, self._held_axes, np.flatnonzero(self._moving), self._reach,
            self._link_of[self._capsules], self._capsule_ends, self._capsule_radius,
            self._box_inverse, self._box_half, self._round_ends, self._round_radius,
            self._kernel_pair_capsules, self._pair_reach, float(scene.padding), SMALLEST_SHARE)

    @property
    def compiled_only(self) -> bool:
        """Return whether the compiled kernels measure every pair of shapes (FCL none)."""
        return not (self._fcl_obstacles or len(self._fcl_pairs))

    @cached_property
    def _distance(self):
        import fcl

        request = fcl.DistanceRequest()

        def distance(first, second) -> float:
            return float(fcl.distance(first, second, request, fcl.DistanceResult())) - FCL_MARGIN
        return distance

    def frames_many(self, q: np.ndarray) -> np.ndarray:
        """Return every link's frame for configurations ``q`` (M, m), (M, J + 1, 4, 4).

        The chain's joints' child links in order, the root last (the identity); metres.
        """
        angles = np.repeat(self._angles[None], len(q), axis=0)
        angles[:, self._steered_index] = q
        frames = np.empty((len(q), len(self.chain) + 1, 4, 4))
        frames[:, :-1] = chain_frames(self._origins, self._axes, angles)
        frames[:, -1] = np.eye(4)
        return frames

    def clearances_many(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return `clearances` for configurations ``q`` (M, m): (M, J + 1) and (M, P)."""
        return self._measure(q, self._fcl_distances)

    def _measure(self, q: np.ndarray, fcl_share) -> tuple[np.ndarray, np.ndarray]:
        """Return the kernels' clearances at ``q`` (M, m), FCL's share by ``fcl_share``."""
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, dtype=float)))
        frames, obstacles, between = self._capsule_distances(q)
        padding = self.scene.padding
        links = np.full((len(q), len(self.chain) + 1), np.inf)
        for c, k in enumerate(self._link_of[self._capsules]):
            links[:, k] = np.minimum(links[:, k], obstacles[:, c] - padding)
        pairs = np.empty((len(q), len(self._pairs)))
        pairs[:, self._kernel_pairs] = between - 2 * padding
        if not self.compiled_only:
            for m in range(len(q)):
                self._place(frames[m])
                fcl_share(links[m], pairs[m])
        return links, pairs

    @cached_property
    def _convex_faces(self) -> np.ndarray:
        """Return the convex obstacles' faces in the world, (O, F, 4).

        Boxes, meshes' hulls, and for a cylinder the prism of 16 sides inscribed in it (a
        point inside the prism is inside the cylinder at least as deep).

        Each face ``n . x + d <= 0`` inside, ``n`` a unit normal; padded with ``(0, 0, 0,
        -inf)`` (`kernels3d.axis_depths`).
        """
        from scipy.spatial import ConvexHull

        faces = []
        for shape in self.scene.obstacles:
            if shape.kind == "box":
                local = np.concatenate([np.vstack([np.eye(3), -np.eye(3)]),
                                        -np.tile(shape.size / 2, 2)[:, None]], axis=1)
            elif shape.kind == "mesh":
                local = ConvexHull(shape.hull).equations  # unit normals, outward
            elif shape.kind == "cylinder":  # the prism of 16 sides inscribed: inside it
                radius, length = shape.size
                turns = np.arange(16) * 2 * np.pi / 16
                sides = np.stack([np.cos(turns), np.sin(turns), np.zeros(16),
                                  np.full(16, -radius * np.cos(np.pi / 16))], axis=1)
                caps = np.array([[0.0, 0.0, 1.0, -length / 2], [0.0, 0.0, -1.0, -length / 2]])
                local = np.concatenate([sides, caps])
            else:
                continue
            rotation, origin = shape.frame[:3, :3], shape.frame[:3, 3]
            normals = local[:, :3] @ rotation.T
            faces.append(np.concatenate([normals, (local[:, 3] - normals @ origin)[:, None]],
                                        axis=1))
        count = max((len(f) for f in faces), default=1)
        padded = np.tile(np.array([0.0, 0.0, 0.0, -np.inf]), (len(faces), count, 1))
        for o, f in enumerate(faces):
            padded[o, :len(f)] = f
        return padded

    def _capsule_distances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the links' frames at ``q`` (M, m) and the kernels' `arm_distances` there."""
        frames = self.frames_many(q)
        return (frames, *arm_distances(
            frames, self._link_of[self._capsules], self._capsule_ends, self._capsule_radius,
            self._box_inverse, self._box_half, self._round_ends, self._round_radius,
            self._kernel_pair_capsules))

    def _place(self, frames: np.ndarray) -> None:
        """Put the links' FCL objects where the links' ``frames`` (J + 1, 4, 4) say."""
        for i, obj in enumerate(self._objects):
            obj.setTransform(_transform(frames[self._link_of[i]] @ self._shape_frames[i]))

    def _fcl_distances(self, links: np.ndarray, pairs: np.ndarray) -> None:
        """Lower ``links`` and fill ``pairs`` with FCL's distances (less `FCL_MARGIN`)."""
        padding = self.scene.padding
        for i, obstacle in self._fcl_obstacles:
            k = self._link_of[i]
            links[k] = min(links[k], self._distance(self._objects[i], obstacle) - padding)
        for p in self._fcl_pairs:
            a, b = self._pairs[p]
            pairs[p] = self._distance(self._objects[a], self._objects[b]) - 2 * padding

    def _fcl_contacts(self, links: np.ndarray, pairs: np.ndarray) -> None:
        """Set ``links`` and ``pairs`` to 0 where FCL finds contact, else +inf (pairs)."""
        import fcl

        if self.scene.padding > 0:  # grown shapes: their contact is a distance's
            self._fcl_distances(links, pairs)
            return
        request = fcl.CollisionRequest()
        for i, obstacle in self._fcl_obstacles:
            if fcl.collide(self._objects[i], obstacle, request, fcl.CollisionResult()):
                links[self._link_of[i]] = 0.0
        for p in self._fcl_pairs:
            a, b = self._pairs[p]
            pairs[p] = 0.0 if fcl.collide(self._objects[a], self._objects[b], request,
                                          fcl.CollisionResult()) else np.inf

    def clearances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return each link's clearance to the obstacles (J + 1,) and each checked pair's (P,).

        Metres, less the padding; the chain's joints' child links in order, the root last (a
        link without shapes: infinite); at most 0 in contact.
        """
        links, pairs = self.clearances_many(np.asarray(q, dtype=float)[None])
        return links[0], pairs[0]

    def free_many(self, q: np.ndarray) -> np.ndarray:
        """Return whether the arm at each configuration of ``q`` (M, m) touches nothing, (M,).

        Exact: FCL's share by its contact test (its distances are for certifying motions);
        with the compiled kernels alone, their contact test (`kernels3d.arm_touches`: the
        same distances, each configuration stopping at its first contact).
        """
        if self.compiled_only:
            q = np.atleast_2d(np.asarray(q, dtype=float))
            angles = np.repeat(self._angles[None], len(q), axis=0)
            angles[:, self._steered_index] = q
            return ~arm_touches(angles, self._held_origins, self._held_axes,
                                self._link_of[self._capsules],
                                self._capsule_ends, self._capsule_radius, self._box_inverse,
                                self._box_half, self._round_ends, self._round_radius,
                                self._kernel_pair_capsules, self.scene.padding)
        links, pairs = self._measure(q, self._fcl_contacts)
        return (links > 0).all(axis=1) & (pairs > 0).all(axis=1)

    def blocked_many(self, q: np.ndarray, half: np.ndarray) -> np.ndarray:
        """Return whether every configuration within ``half`` of each of ``q`` touches, (M,).

        ``q`` (M, m) steered angles, ``half`` (m,) radians each way per steered joint (a map
        cell's half widths round its centre). Certified by the compiled capsules alone: a
        capsule whose axis lies within its radius (and the padding) of an obstacle, or of a
        capsule it is checked against, by more than any of its points can move within the
        cell (`link_motion_bound`, the pairs' relative bound) touches it everywhere there; so
        does one a point of whose axis lies inside a box, a mesh's hull or a cylinder by that
        much less its radius (of `DEPTH_SAMPLES` points along it: `kernels3d.axis_depths`).
        Not where only a link shape that is not a capsule or a ball touches: its depth is not
        measured.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        change = self._moving_change(np.abs(np.asarray(half, dtype=float)))
        moves = np.append(link_motion_bound(self._reach, change), 0.0)  # the root: still
        frames, obstacles, between = self._capsule_distances(q)
        padding = self.scene.padding
        moved = moves[self._link_of[self._capsules]]
        deep = (obstacles - padding + moved <= 0).any(axis=1)
        inside = axis_depths(frames, self._link_of[self._capsules], self._capsule_ends,
                             self._convex_faces, DEPTH_SAMPLES)
        deep |= ((inside > 0) & (moved <= inside + self._capsule_radius + padding)).any(axis=1)
        pair_moves = self._pair_reach[self._kernel_pairs] @ change
        return deep | (between - 2 * padding + pair_moves <= 0).any(axis=1)

    def is_free(self, q: np.ndarray) -> bool:
        """Return whether the arm at ``q`` (steered angles, radians) touches nothing."""
        return bool(self.free_many(np.asarray(q, dtype=float)[None])[0])

    def segment_is_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Return whether the motion from ``a`` to ``b`` (straight in joint space) is certified.

        From the start, each step advances by the share of the motion over which no link can
        move as far as its clearance (`link_motion_bound`) and no pair's later link as far
        relative to the earlier (by the joints between them alone, `_relative_reach`), until
        the end, which must be free; a step of less than `SMALLEST_SHARE` is refused.
        """
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if self.compiled_only:  # the same rule, compiled whole (`kernels3d.certify_motion`)
            ends = np.repeat(self._angles[None], 2, axis=0)
            ends[:, self._steered_index] = (a, b)
            return bool(certify_motion(ends[0], ends[1], *self._certify_args))
        change = np.abs(self._moving_change(b - a))
        bounds = np.append(link_motion_bound(self._reach, change), 0.0)  # the root: still
        pair_bounds = self._pair_reach @ change
        s = 0.0
        while True:
            links, pairs = self.clearances(a + s * (b - a))
            if not ((links > 0).all() and (pairs > 0).all()):
                return False
            if s >= 1.0:
                return True
            with np.errstate(divide="ignore"):
                share = min(np.min(links / bounds, initial=np.inf),
                            np.min(pairs / pair_bounds, initial=np.inf))
            if share < SMALLEST_SHARE:
                return False
            s = min(1.0, s + share)

    def link_shapes(self, frames: np.ndarray) -> list[tuple[UrdfShape, np.ndarray]]:
        """Return each link shape and its frame in the world (4, 4), for drawing.

        ``frames``: the links' frames of one configuration (`frames_many`'s, (J + 1, 4, 4)).
        """
        return [(shape, frames[k] @ shape.frame)
                for k, shape in zip(self._link_of.tolist(), self._shapes, strict=True)]

    def path_is_free(self, path: np.ndarray) -> bool:
        """Return whether every segment of ``path`` (K, m) is certified (`segment_is_free`)."""
        path = np.asarray(path, dtype=float)
        if len(path) == 0 or not self.is_free(path[0]):
            return False
        return all(self.segment_is_free(a, b) for a, b in zip(path[:-1], path[1:],
                                                              strict=True))

    def motions_are_free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Return whether each motion from ``a[i]`` to ``b[i]`` (M, m) is certified, (M,)."""
        return np.array([self.segment_is_free(x, y) for x, y in zip(a, b, strict=True)],
                        dtype=bool)

    def _moving_change(self, dq: np.ndarray) -> np.ndarray:
        """Return the change of every moving joint of the chain (held ones 0) for ``dq``."""
        change = np.zeros(int(self._moving.sum()))
        change[self._steered_moving] = dq
        return change
