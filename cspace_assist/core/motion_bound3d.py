"""How far any point of a spatial arm's links can move for a change of its joints' angles.

A motion between two configurations is certified by checking each link's clearance against a
bound on how far any of its points can move (the issue's rule, as for the planar arms): a
point of link L moves, when joint j before it turns by ``|dtheta_j|``, at most ``|dtheta_j|``
times its distance from joint j's axis, and that distance is at most the distance from the
joint's origin, itself at most the chain's length from joint j to link L's frame plus the
farthest point of L's geometry from that frame (`reach_table`: the triangle inequality, for
every configuration, so that one table serves every motion). Summed over the joints before
L (`link_motion_bound`), it bounds the displacement of every point of L along the whole
motion, whatever the angles between.

Examples
--------
>>> from cspace_assist.core.urdf import BUNDLED_ARMS, read_urdf
>>> robot = read_urdf(BUNDLED_ARMS["elbow3"])
>>> reach = reach_table(robot.chain(), robot.collisions)
>>> link_motion_bound(reach, np.array([0.0, 0.0, 0.1])).round(4).tolist()  # the elbow alone
[0.0, 0.0, 0.0325, 0.03]
"""

from __future__ import annotations

import numpy as np

from .urdf import UrdfJoint, UrdfShape

__all__ = ["link_motion_bound", "reach_table", "shape_extent"]


def shape_extent(shape: UrdfShape) -> float:
    """Return the farthest any point of ``shape`` lies from its link's frame's origin, metres.

    Boxes by their corners, spheres, cylinders and capsules by their axis's ends and their
    radius (a cylinder's rim at its ends), meshes by their hull's vertices.

    Examples
    --------
    >>> shape = UrdfShape("capsule", np.eye(4), np.array([0.1, 1.0]))
    >>> shape_extent(shape)  # half its length and a hemisphere
    0.6
    """
    frame = shape.frame
    if shape.kind == "box":
        half = shape.size / 2
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
        return float(np.linalg.norm(corners @ frame[:3, :3].T + frame[:3, 3], axis=1).max())
    if shape.kind == "mesh":
        points = shape.hull @ frame[:3, :3].T + frame[:3, 3]
        return float(np.linalg.norm(points, axis=1).max())
    radius = float(shape.size[0])
    half = 0.0 if shape.kind == "sphere" else float(shape.size[1]) / 2
    ends = np.array([[0.0, 0.0, -half], [0.0, 0.0, half]]) @ frame[:3, :3].T + frame[:3, 3]
    return float(np.linalg.norm(ends, axis=1).max()) + radius


def reach_table(chain: tuple[UrdfJoint, ...], collisions: dict[str, tuple[UrdfShape, ...]],
                padding: float = 0.0) -> np.ndarray:
    """Return, for each moving joint and each joint's child link, a bound on their distance.

    Shape (M, J): row m for the chain's m-th moving joint, column k for the child link of the
    chain's k-th joint: the farthest any point of that link (its collision shapes, grown by
    ``padding`` metres; its frame's origin without shapes) can lie from the moving joint's
    origin in any configuration; 0 for a link before the joint (it does not move with it).
    """
    moving = [k for k, joint in enumerate(chain) if joint.moves]
    offsets = np.array([float(np.linalg.norm(joint.origin[:3, 3])) for joint in chain])
    extents = np.array([max((shape_extent(s) for s in collisions.get(joint.child, ())),
                            default=0.0) + padding for joint in chain])
    table = np.zeros((len(moving), len(chain)))
    for m, j in enumerate(moving):
        for k in range(j, len(chain)):
            # From joint j's origin: the offsets of the joints after it, to link k's frame.
            table[m, k] = offsets[j + 1:k + 1].sum() + extents[k]
    return table


def link_motion_bound(reach: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """Return how far any point of each link can move for the moving joints' changes ``dq``.

    ``reach``: `reach_table`, (M, J); ``dq`` (M,) radians, each moving joint's change along
    the motion (any path between: only its size counts). Returns (J,) metres.
    """
    return np.abs(np.asarray(dq, dtype=float)) @ reach
