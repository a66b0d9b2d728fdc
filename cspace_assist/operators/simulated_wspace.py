"""The simulated W-space participant: a person moving the arm in W-space (the paper's Table 1).

See `cspace_assist.operators.simulated` for the model; `wspace_operator` runs it.
"""

from __future__ import annotations

import numpy as np

from ..core.arm import joints_from_config, tip_from_config
from ..core.scene import Scene
from ..core.torus import short_difference
from .console import Console, TrialLock
from .hand import Hand, new_console, next_update, step_rule_params

__all__ = ["WSPACE_DEFAULTS", "wspace_operator"]

#: Parameters of the W-space operator: updates per second, endpoint step (scene units), joint
#: step (rad), refused updates before back-tracking, back-tracking updates (swinging the
#: joints; dragging the endpoint with tip mode alone), give-up time (s).
WSPACE_DEFAULTS = {"rate": 20.0, "tip_step": 0.03, "step": 0.03, "patience": 8,
                   "backtrack": 100, "tip_backtrack": 25, "max_time": 120.0}


def _turn_joint(hand: Hand, k: int, angle: float) -> bool:
    """Drag link ``k`` (0-based) so that joint ``k`` turns toward ``angle``; return if it moved.

    The hand presses on the link as W-space shows it, a third of the way from its joint, and
    drags the pointer to where the link's end would be at ``angle``.
    """
    if hand.seen().mode == "tip":
        hand.key("j")  # the left button would drag the endpoint in tip mode
    joints = hand.seen().world.joints
    on_link = joints[k] + (joints[k + 1] - joints[k]) / 3.0
    turned = hand.q.copy()
    turned[k] = angle
    return hand.drag(("wspace", 1, k + 1), on_link,
                     joints_from_config(hand.arm, turned)[k + 1])


def _turn_joints(hand: Hand, goal: np.ndarray) -> bool:
    """Turn one joint toward ``goal`` in joint mode: the farther first, the other if refused.

    A step that is refused is tried again a quarter as long (a person nudges the link in a
    narrow place) before the other joint is tried. Returns whether the arm moved.
    """
    q = hand.q
    for scale in (1.0, 0.25):
        for k in np.argsort(-np.abs(goal - q)):
            d = goal[k] - q[k]
            if abs(d) >= 1e-12 and _turn_joint(
                    hand, int(k), q[k] + np.sign(d) * min(abs(d), scale * hand.step)):
                return True
    return False


def _drag_tip(hand: Hand, toward: np.ndarray) -> bool:
    """Drag the endpoint one ``tip_step`` toward ``toward`` (middle button); return if it moved."""
    tip = hand.seen().world.joints[-1]
    d = np.asarray(toward, dtype=float) - tip
    dist = float(np.linalg.norm(d))
    pointer = tip + d * min(1.0, hand.tip_step / dist) if dist > 0 else tip
    return hand.drag(("wspace", 2, 0), tip, pointer)


def _other_elbow(q: np.ndarray, target: np.ndarray) -> bool:
    """Return whether the elbow bends the other way from the target's (by the sign of sin).

    A straight elbow (``|sin theta2| < 0.05``) at either end bends neither way.
    """
    here, there = np.sin(q[1]), np.sin(target[1])
    return min(abs(here), abs(there)) > 0.05 and (here > 0) != (there > 0)


def wspace_operator(scene: Scene, seed: int, modes: tuple[str, ...] = ("joint", "tip"), *,
                    trial: TrialLock | None = None, **params: float) -> Console:
    """Simulate a person moving the arm in W-space; see the module docstring.

    Parameters
    ----------
    scene : Scene
    seed : int
        Seed of the operator's back-tracking choices.
    modes : tuple of str
        The control modes they may use (a study condition's): ``("joint", "tip")``, the
        paper's W-space control, or one of them. With tip mode alone they drag the endpoint
        only, back-tracking toward a random point within reach; with joint mode alone they
        turn one joint at a time.
    trial : TrialLock, optional
        A study trial's lock, under which the console runs (its modes are the ones used).
    **params
        Any of `WSPACE_DEFAULTS`.
    """
    p = step_rule_params(WSPACE_DEFAULTS, params, trial)
    rng = np.random.default_rng(seed)
    modes = trial.modes if trial is not None else modes
    tip, joint = "tip" in modes, "joint" in modes
    console = new_console(scene, trial, ("wspace",), step=p["step"], tip_step=p["tip_step"],
                       mode="tip" if tip else "joint")  # W-space only, as in the paper
    hand = Hand(console, scene, p)
    dt = 1.0 / p["rate"]
    target = hand.seen().targets[0]  # as W-space shows it
    target_tip = tip_from_config(hand.arm, target)
    reach = hand.arm.reach[1]
    stuck, backtrack, detour, by_joints = 0, 0, target, 0
    while hand.going() and next_update(console, dt, p["max_time"]):
        q = hand.q
        toward = q + short_difference(q, target)  # the target's angles, the short way round
        if backtrack > 0:
            moved = _turn_joints(hand, detour) if joint else _drag_tip(hand, detour)
            backtrack -= 1
        elif joint and tip and _other_elbow(q, target):  # tip mode keeps the elbow: turn it
            step = np.sign(toward[1] - q[1]) * min(abs(toward[1] - q[1]), hand.step)
            moved = _turn_joint(hand, 1, q[1] + step)
        elif joint and by_joints > 0:  # after a dead end: the joints toward T's angles
            moved = _turn_joints(hand, toward)
            by_joints -= 1
        elif tip and np.linalg.norm(hand.seen().world.joints[-1] - target_tip) > 0.05:
            moved = _drag_tip(hand, target_tip)
        elif joint:
            moved = _turn_joints(hand, toward)
        else:  # tip mode only, the endpoint on T's: the last small steps of the endpoint
            moved = _drag_tip(hand, target_tip)
        stuck = 0 if moved else stuck + 1
        if stuck >= p["patience"]:
            # A dead end: swing the joints (or the endpoint) somewhere else, then try again.
            detour = (hand.q + rng.uniform(-np.pi, np.pi, hand.arm.dof) if joint
                      else rng.uniform(-reach, reach, 2))
            backtrack = int(p["backtrack"] if joint else p["tip_backtrack"])
            stuck, by_joints = 0, backtrack
    hand.let_go()
    return console
