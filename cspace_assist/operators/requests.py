"""The operator's requests as goals: where each asks the arm to go in one update.

`cspace_assist.operators.session.OperatorSession` takes each goal one certified step at a
time; these functions only say where the step heads, from the arm's configuration ``q``
(radians, (n,)):

- C-space control: toward a configuration the short way round the torus, so the C-point
  wraps across the square's edges (the session's `request_config`).
- Keys and sticks: a direction ``(right - left, up - down[, turn])`` (`unit_direction`).
- W-space joint mode: joint k turns so that its link points at a point (`joint_goal`).
- W-space tip mode: the endpoint toward a point by at most ``tip_step`` (`tip_toward`),
  inverse kinematics keeping the elbow branch and (three links or more) the tip's orientation
  phi, no joint moving more than the bound of a tip update (`tip_control.TipSteering`); the tip's
  orientation turned about the tip (`phi_toward`).
- Among moving obstacles: the smallest move out of the way of an obstacle about to strike
  (`evasion`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from ..core.arm import Arm, joints_from_config, tip_from_config
from ..core.checks import check_config
from ..core.errors import InputError
from ..core.scene import Scene
from ..core.spacetime import first_contact
from ..core.torus import short_difference
from .tip_control import within_reach

__all__ = ["EVADE_MAX_STEPS", "evasion", "joint_goal", "phi_toward",
           "tip_toward", "unit_direction"]

#: With `OperatorSession.evade` on, the longest move out of an obstacle's way the computer
#: looks for, in steps.
EVADE_MAX_STEPS = 20


def unit_direction(direction: np.ndarray, dof: int, joints: tuple[int, int, int],
                   fraction: float) -> np.ndarray | None:
    """Return a keys' or a stick's direction as a unit vector, (2,) or (3,); None if zero.

    Raises
    ------
    InputError
        If ``fraction`` is not in (0, 1], the direction has not 2 components (3 for three
        links), or ``joints`` are not three distinct joints of the arm.
    """
    if not (isinstance(fraction, (int, float)) and 0.0 < fraction <= 1.0):
        raise InputError(f"fraction must be in (0, 1], got {fraction!r}")
    d = check_config(direction)
    if len(d) not in (2, 3) or (len(d) == 3 and dof < 3 and d[2] != 0):
        raise InputError(f"a direction has 2 components (3 for three links), got {len(d)}")
    if len(set(joints)) != 3 or not all(0 <= j < max(dof, 3) for j in joints):
        raise InputError(f"the keys' joints must be three distinct joints, got {joints}")
    size = float(np.linalg.norm(d))
    return None if size == 0.0 else d / size


def joint_goal(arm: Arm, q: np.ndarray, joint: int, xy: np.ndarray) -> np.ndarray:
    """Return the configuration in which ``joint`` (1 to n) points its link at ``xy``.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> arm = load_scene("paper-fig3").arm
    >>> joint_goal(arm, np.zeros(2), 1, np.array([0.0, 1.0])).round(3).tolist()
    [1.571, 0.0]
    """
    point = check_config(xy, 2)
    if joint not in range(1, len(q) + 1):
        raise InputError(f"joint must be one of 1 to {len(q)}, got {joint!r}")
    here = joints_from_config(arm, q)[joint - 1]
    absolute = math.atan2(point[1] - here[1], point[0] - here[0])
    goal = q.copy()
    k = joint - 1
    goal[k] = q[k] + short_difference(q[k], absolute - q[:k].sum())
    return goal


def tip_toward(arm: Arm, q: np.ndarray, xy: np.ndarray, tip_step: float) -> np.ndarray | None:
    """Return where the endpoint goes in one tip-mode update toward ``xy``, or None if there.

    At most ``tip_step`` from where it is; a point beyond the outer reach is pulled onto it
    (`within_reach`), so the arm stretches toward the pointer.
    """
    tip = tip_from_config(arm, q)
    d = within_reach(arm, q, check_config(xy)) - tip
    dist = float(np.linalg.norm(d))
    if dist < 1e-12:
        return None
    return tip + d * min(1.0, tip_step / dist)


def phi_toward(q: np.ndarray, phi: float, step: float) -> float | None:
    """Return the tip's orientation one update toward ``phi`` (radians), or None if there."""
    here = float(q.sum())
    turn = float(short_difference(here, float(phi)))
    if abs(turn) < 1e-12:
        return None
    return here + float(np.clip(turn, -step, step))


def evasion(scene: Scene, q: np.ndarray, now: float, step: float, horizon: float,
            certified: Callable[[np.ndarray, np.ndarray], bool]) -> np.ndarray | None:
    """Return the first step of the smallest move out of a moving obstacle's way, or None.

    In steps of ``step`` (1 to `EVADE_MAX_STEPS`) along the 3^n - 1 directions of the joints
    (each joint +, - or still): the first place at which the arm at rest is free of every
    obstacle from ``now`` for ``horizon`` seconds, and whose first step ``certified(q, first)``
    accepts.
    """
    directions = np.array([d for d in itertools.product((-1.0, 0.0, 1.0), repeat=len(q))
                           if any(d)])
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    for steps in range(1, EVADE_MAX_STEPS + 1):
        for d in directions:
            away = q + d * steps * step
            if first_contact(scene, away, away, now, now + horizon) is not None:
                continue
            first = q + d * step
            if certified(q, first):
                return first
    return None
