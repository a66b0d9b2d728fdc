"""Cartesian jogging of a URDF arm's tool: the tool point's Jacobian and damped least squares.

Real arms are teleoperated by jogging the tool (MoveIt Servo): the operator moves a target
point, and the joints follow by damped least-squares inverse kinematics over the steered
joints, ``dq = J^T (J J^T + lambda^2 I)^-1 dx``, which stays bounded near singularities (where
plain inverse kinematics asks for unbounded joint speeds) at the price of lagging there.

The Jacobian is the tool point's (the chain's last link's origin, metres) with respect to the
steered joints (radians): a revolute joint with world axis ``a`` at ``o`` moves the point
``p`` at ``a x (p - o)`` per radian. `cspace_assist.core.collision3d.Collider.frames_many`
gives the frames; the tests check it against finite differences of the forward kinematics.
"""

from __future__ import annotations

import numpy as np

from .collision3d import Collider

__all__ = ["DLS_DAMPING", "jog_step", "tool_jacobian", "tool_point"]

#: The damping of the least squares, metres: about the tool displacement below which the
#: joints lag behind the request near a singularity.
DLS_DAMPING = 0.05


def tool_point(collider: Collider, q: np.ndarray) -> np.ndarray:
    """Return the tool point (the chain's last link's origin) at ``q`` (m,), (3,) metres."""
    return collider.frames_many(np.asarray(q, dtype=float)[None])[0, len(collider.chain) - 1,
                                                                  :3, 3]


def tool_jacobian(collider: Collider, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the tool point (3,) and its Jacobian (3, m), metres per radian, at ``q`` (m,)."""
    frames = collider.frames_many(np.asarray(q, dtype=float)[None])[0]
    point = frames[len(collider.chain) - 1, :3, 3]
    columns = []
    for name in collider.steered:
        k = next(i for i, joint in enumerate(collider.chain) if joint.name == name)
        axis = frames[k, :3, :3] @ collider.chain[k].axis  # turning about itself: unchanged
        columns.append(np.cross(axis, point - frames[k, :3, 3]))
    return point, np.array(columns).T


def jog_step(collider: Collider, q: np.ndarray, displacement: np.ndarray, max_change: float,
             damping: float = DLS_DAMPING) -> np.ndarray:
    """Return the joint change (m,) radians that moves the tool by ``displacement`` (3,) metres.

    Damped least squares (see the module), scaled down so that the largest joint change is
    at most ``max_change`` radians. Not certified: the caller's rules accept or refuse it.
    """
    _, jacobian = tool_jacobian(collider, q)
    gram = jacobian @ jacobian.T + damping ** 2 * np.eye(3)
    change = jacobian.T @ np.linalg.solve(gram, np.asarray(displacement, dtype=float))
    largest = float(np.abs(change).max())
    return change * (max_change / largest) if largest > max_change else change
