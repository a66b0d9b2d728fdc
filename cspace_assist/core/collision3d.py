"""Collision analysis of a spatial arm among 3-D obstacles, certified along a motion.

Exact at a configuration, and a motion accepted only if certified along its whole length. The
geometry engine is FCL (python-fcl): boxes, spheres, cylinders and capsules as they are,
meshes by their convex hulls. `Collider` is built once per scene (the links' and obstacles'
FCL objects, the link pairs checked: not adjacent in the chain and not allowed by the scene);
`Collider.clearances` gives each link's distance to the obstacles and each checked pair's
distance, less the scene's padding (a shape grown by ``p`` is at distance ``d - p``; contact
counts as collision). `Collider.segment_is_free` certifies a motion as the planar check
does: from a configuration whose clearances exceed how far each link can move over the rest
of the motion (`cspace_assist.core.motion_bound3d`), the motion is free; otherwise it is
split in two and each half certified, down to `MAX_SPLITS` levels, and refused past them.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .motion_bound3d import link_motion_bound, reach_table
from .scene3d import Scene3D
from .urdf import UrdfShape, link_frames

__all__ = ["MAX_SPLITS", "Collider"]

#: The deepest the certified motion check splits a motion (2**MAX_SPLITS pieces at most).
MAX_SPLITS = 16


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


def _transform(frame: np.ndarray):
    import fcl

    return fcl.Transform(frame[:3, :3], frame[:3, 3])


class Collider:
    """The collision analysis of one 3-D scene (built once; `clearances` per configuration).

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
        self._links = [(k, shape, fcl.CollisionObject(_geometry(shape)))
                       for k, link in enumerate(owners)
                       for shape in scene.robot.collisions.get(link, ())]
        self._obstacles = [fcl.CollisionObject(_geometry(shape), _transform(shape.frame))
                           for shape in scene.obstacles]
        parent_of = {j.child: j.parent for j in self.chain}
        pairs = []
        for a in range(len(self._links)):
            for b in range(a + 1, len(self._links)):
                ka, kb = self._links[a][0], self._links[b][0]
                la, lb = owners[ka], owners[kb]
                if (ka == kb or parent_of.get(la) == lb or parent_of.get(lb) == la
                        or frozenset({la, lb}) in scene.allowed_pairs):
                    continue
                pairs.append((a, b))
        self._pairs = pairs
        self._reach = reach_table(self.chain, scene.robot.collisions, scene.padding)

    @cached_property
    def _distance(self):
        import fcl

        request = fcl.DistanceRequest()

        def distance(first, second) -> float:
            return float(fcl.distance(first, second, request, fcl.DistanceResult()))
        return distance

    def clearances(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return each link's clearance to the obstacles (J + 1,) and each checked pair's (P,).

        Metres, less the padding; the chain's joints' child links in order, the root last (a
        link without shapes: infinite); at most 0 in contact.
        """
        frames = np.concatenate([link_frames(self.chain, q, self.scene.fixed, self.steered),
                                 np.eye(4)[None]])
        for k, shape, obj in self._links:
            obj.setTransform(_transform(frames[k] @ shape.frame))
        padding = self.scene.padding
        links = np.full(len(self.chain) + 1, np.inf)
        for k, _, obj in self._links:
            for obstacle in self._obstacles:
                links[k] = min(links[k], self._distance(obj, obstacle) - padding)
        pairs = np.array([self._distance(self._links[a][2], self._links[b][2]) - 2 * padding
                          for a, b in self._pairs])
        return links, pairs

    def is_free(self, q: np.ndarray) -> bool:
        """Return whether the arm at ``q`` (steered angles, radians) touches nothing."""
        links, pairs = self.clearances(q)
        return bool((links > 0).all() and (pairs > 0).all())

    def segment_is_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Return whether the motion from ``a`` to ``b`` (straight in joint space) is certified.

        From each piece's start, certified when every link's clearance exceeds how far it can
        move to the piece's end (a pair's, the sum of both links'); else split in two, down to
        `MAX_SPLITS` levels (refused past them). The ends must be free.
        """
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        pieces = [(a, b, 0)]
        while pieces:
            start, end, depth = pieces.pop()
            links, pairs = self.clearances(start)
            if not ((links > 0).all() and (pairs > 0).all()):
                return False
            bound = np.append(link_motion_bound(self._reach, self._moving_change(end - start)),
                              0.0)  # the root does not move
            pair_bound = np.array([bound[self._links[i][0]] + bound[self._links[j][0]]
                                   for i, j in self._pairs])
            if (bound < links).all() and (pair_bound < pairs).all():
                continue
            if depth >= MAX_SPLITS:
                return False
            middle = 0.5 * (start + end)
            pieces += [(start, middle, depth + 1), (middle, end, depth + 1)]
        return self.is_free(b)

    def _moving_change(self, dq: np.ndarray) -> np.ndarray:
        """Return the change of every moving joint of the chain (held ones 0) for ``dq``."""
        change = dict(zip(self.steered, dq, strict=True))
        return np.array([change.get(j.name, 0.0) for j in self.chain if j.moves])
