"""Tip mode's geometry: where the endpoint may be asked to go, and how far a joint may turn.

The session's tip requests (`OperatorSession.request_tip`, `request_phi`, `set_target_xy`)
keep the rules; this module computes what they need of the arm's kinematics.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.arm import ELBOWS, Arm, config_from_tip, elbow_of_config, joints_from_config
from ..core.collision import are_free
from ..core.errors import InputError
from ..core.scene import Pose, Scene
from ..core.torus import short_difference

__all__ = ["TIP_JOINT_FACTOR", "TIP_REACH_MARGIN", "TipSteering", "target_pose",
           "tip_joint_bound", "within_reach"]

#: Tip mode keeps the endpoint this fraction of the arm's reach inside the outer reach: the
#: elbow then stays bent by at least about 0.28 rad (for l1 = 1, l2 = 0.8), where a pixel of
#: pointer motion moves it by 0.03 rad at most, and keeps its branch; a fully stretched arm
#: would swing and flip between elbows with every pixel (1.7 rad of elbow motion for 0.3 rad
#: of shoulder motion along the edge, in tests/test_session.py).
TIP_REACH_MARGIN = 1e-2
#: See `tip_joint_bound`.
TIP_JOINT_FACTOR = 3.0


def tip_joint_bound(arm: Arm, tip_step: float) -> float:
    """Return the largest joint change of one tip-mode update, radians.

    `TIP_JOINT_FACTOR` times what a tip step (scene units) costs the shorter of links 1 and
    2: never reached where the inverse kinematics is well conditioned, it bounds the swing
    near singularities.
    """
    return TIP_JOINT_FACTOR * tip_step / min(arm.l1, arm.l2)


class TipSteering:
    """Tip mode's update: the configuration that moves the tip toward where it is asked.

    The elbow branch is kept (the configuration's, or while the arm is straight the one it
    last bent to), four links or more keep the hand's angles, and no joint moves more than
    `tip_joint_bound` in one update (ill-conditioned near the reach's edge: a bounded step).
    """

    def __init__(self) -> None:
        self._elbow: str | None = None

    def step_to(self, arm: Arm, q: np.ndarray, tip: np.ndarray, phi: float | None,
                tip_step: float) -> np.ndarray:
        """Return where one update from ``q`` (n,) goes toward the tip at ``tip`` (2,).

        ``phi``: the tip's orientation (three links or more), radians.

        Raises
        ------
        OutOfReachError
            If the arm cannot put the tip there.
        """
        if abs(math.sin(q[1])) > 1e-6 or self._elbow is None:
            self._elbow = elbow_of_config(q)
        goal = config_from_tip(arm, tip, self._elbow, phi, q[3:] if arm.dof >= 4 else None)
        change = short_difference(q, goal)  # the short way, no joint over the bound
        largest, bound = float(np.abs(change).max()), tip_joint_bound(arm, tip_step)
        return q + (change * (bound / largest) if largest > bound else change)


def within_reach(arm: Arm, q: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Return the point ``xy`` (2,) pulled inside the outer reach by `TIP_REACH_MARGIN`.

    For three links or more with the orientation (and the hand) held at the configuration
    ``q`` (n,), the reach is the wrist's: the wrist point J3, ``xy`` less the hand, is pulled
    inside links 1 and 2's outer reach.
    """
    if arm.dof >= 3:
        joints = joints_from_config(arm, q)
        hand = joints[-1] - joints[2]  # from the wrist J3 to the tip
        outer = (arm.links[0] + arm.links[1]) * (1.0 - TIP_REACH_MARGIN)
        wrist = xy - hand
        r = float(np.hypot(*wrist))
        return (wrist * (outer / r) if r > outer else wrist) + hand
    limit = arm.reach[1] * (1.0 - TIP_REACH_MARGIN)
    r = float(np.hypot(*xy))
    return xy * (limit / r) if r > limit else xy


def target_pose(world: Scene, q: np.ndarray, point: np.ndarray, elbow: str | None,
                phi: float | None) -> Pose:
    """Return the target pose of an endpoint position, the arm at ``q`` (n,) now.

    The preferred ``elbow`` (default: the arm's present one) unless its configuration
    collides in ``world`` and the other's does not; for three links or more ``phi`` is the
    tip's orientation (the arm's present one by default), and four links or more keep the
    hand's present angles (then the pose is given by its angles alone: the only pose of such
    an arm in the scene format).

    Raises
    ------
    OutOfReachError
        If the point is out of reach.
    InputError
        If the arm collides there with either elbow.
    """
    arm = world.arm
    if arm.dof >= 3 and phi is None:
        phi = float(q.sum())
    hand = q[3:] if arm.dof >= 4 else None
    preferred = elbow or elbow_of_config(q)
    order = [preferred] + [e for e in ELBOWS if e != preferred]
    candidates = np.array([config_from_tip(arm, point, e, phi, hand) for e in order])
    free = are_free(world, candidates)
    if not free.any():
        raise InputError(f"target ({point[0]:.3g}, {point[1]:.3g}): the arm collides there "
                         "with either elbow")
    k = int(np.argmax(free))
    theta = tuple(float(v) for v in candidates[k])
    return (Pose(theta) if hand is not None else
            Pose(theta, (float(point[0]), float(point[1])), order[k], phi))
