"""Simulated operators: models of a person at the controls, for the bench. Always "simulated".

Both drive an `OperatorSession` under the same rules as a person at the figure, with a clock
that advances ``1 / rate`` seconds per update, and return the session.

- `cspace_operator`: a person in C-space with the whole maze in view (the paper's section 3).
  They see a way round the virtual obstacles (the shortest on a 512 x 512 map), and move the
  pointer along it at ``speed`` rad/s with some imprecision: the pointer wanders off the way by
  a smooth random error of about ``wobble`` rad. When the arm has been refused for ``patience``
  updates in a row, they look again and pick a new way from where the arm is; if they see none
  from there, they back off the way they came (undo), one update at a time, ``patience`` times
  at most, looking again after each. With no way from the start they give up at once.
- `sensing_operator`: the same person in C-space with incomplete information (the scene's
  ``information`` model): they see only what the arm sensed (`OperatorSession.known`), and head
  along the shortest way that takes the unknown as free (`planners.replanning.way_on_known`),
  with the same pointer model. They look at the known map every ``look_every`` updates and
  pick a new way when what was sensed blocks the rest of theirs, as well as after
  ``patience`` refusals. When the known map shows no way at all, it proves that there is none
  and they stop.
- `wspace_operator`: a person in W-space (the paper's section 2, and its Table 1). They drag
  the endpoint toward the target's endpoint in tip mode, one ``tip_step`` per update, then turn
  the joints toward the target's angles, the short way round. In joint mode they turn one
  joint at a time, as a person dragging one link does: the one farther from the target's
  angle, the other when that is refused, and a quarter step when both are (a nudge in a
  narrow place). Tip mode keeps the elbow as it bends, so when it bends the other way from
  the target's they first turn the elbow over in joint mode. After ``patience`` refused
  updates in a row (a dead end) they back-track: they swing the joints toward a random
  configuration for ``backtrack`` updates, then turn the joints toward the target for as
  many before dragging the endpoint again. Given a study condition's modes they use those
  only (`wspace_operator`'s ``modes``): with tip mode alone they back-track by dragging the
  endpoint toward a random point for ``tip_backtrack`` updates. They give up after
  ``max_time`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.scene import Scene, target_configs
from ..core.sensing import sensing_samples
from ..core.torus import short_difference
from .session import Move, OperatorSession

__all__ = ["CSPACE_DEFAULTS", "SENSING_DEFAULTS", "WSPACE_DEFAULTS", "cspace_operator",
           "sensing_operator", "wspace_operator"]

#: Parameters of the C-space operator: updates per second, pointer speed (rad/s), pointer
#: imprecision (rad), refused updates before looking again, give-up time (s), arm step (rad).
CSPACE_DEFAULTS = {"rate": 20.0, "speed": 0.6, "wobble": 0.03, "patience": 10,
                   "max_time": 120.0, "step": 0.03}
#: Parameters of the C-space operator with incomplete information: those of `CSPACE_DEFAULTS`,
#: and how many updates pass between two looks at the known map.
SENSING_DEFAULTS = {**CSPACE_DEFAULTS, "look_every": 5}
#: Parameters of the W-space operator: updates per second, endpoint step (scene units), joint
#: step (rad), refused updates before back-tracking, back-tracking updates (swinging the
#: joints; dragging the endpoint with tip mode alone), give-up time (s).
WSPACE_DEFAULTS = {"rate": 20.0, "tip_step": 0.03, "step": 0.03, "patience": 8,
                   "backtrack": 100, "tip_backtrack": 25, "max_time": 120.0}


class _Clock:
    """A clock that the simulation advances by hand."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _way_round(scene: Scene, q: np.ndarray) -> np.ndarray | None:
    """Return the way the C-space operator sees from ``q``: the shortest path on the map."""
    from planners.grid_optimum import optimal

    result = optimal(scene.starting_at(q), resolution=512, bound=False)
    if result.status != "solved":
        return None
    return q + (result.path - result.path[0])


def cspace_operator(scene: Scene, seed: int, **params: float) -> OperatorSession:
    """Simulate a person steering the C-point through the maze; see the module docstring.

    Parameters
    ----------
    scene : Scene
    seed : int
        Seed of the operator's imprecision.
    **params
        Any of `CSPACE_DEFAULTS`.
    """
    p = {**CSPACE_DEFAULTS, **params}
    return _steer(scene, seed, p, lambda session: _way_round(scene, session.config))


def sensing_operator(scene: Scene, seed: int, **params: float) -> OperatorSession:
    """Simulate a person in C-space who sees only what the arm sensed; see the module docstring.

    Parameters
    ----------
    scene : Scene
        Its ``information`` is what the arm senses.
    seed : int
        Seed of the operator's imprecision.
    **params
        Any of `SENSING_DEFAULTS`.
    """
    from planners.replanning import way_on_known

    p = {**SENSING_DEFAULTS, **params}
    targets = target_configs(scene)

    def look(session: OperatorSession) -> np.ndarray | None:
        return way_on_known(session.known, session.config, targets)

    return _steer(scene, seed, p, look, sensing=True)


def _steer(scene: Scene, seed: int, p: dict[str, float],
           look: Callable[[OperatorSession], np.ndarray | None], *,
           sensing: bool = False) -> OperatorSession:
    """Drive a session along the ways ``look`` shows, with the pointer model of the module."""
    rng = np.random.default_rng(seed)
    clock = _Clock()
    session = OperatorSession(scene, step=p["step"], mode="cspace", clock=clock)
    dt = 1.0 / p["rate"]

    def arc_of(way: np.ndarray | None) -> np.ndarray | None:
        if way is None:
            return None
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(way, axis=0), axis=1))])

    way = look(session)
    arc = arc_of(way)
    error, progress, stuck, lost, updates = np.zeros(2), 0.0, 0, 0, 0
    while not session.reached and clock.now < p["max_time"]:
        clock.now += dt
        if way is None:  # no way seen from here: back off the way it came, and look again
            lost += 1
            if sensing or lost > p["patience"] or not session.undo().accepted:
                break  # with incomplete information, no way on the known map proves none
            way, progress, stuck = look(session), 0.0, 0
            arc = arc_of(way)
            continue
        lost = 0
        progress += p["speed"] * dt
        # The pointer: where the way is after ``progress`` rad of it, plus a smooth error.
        at = min(progress, arc[-1])
        pointer = np.array([np.interp(at, arc, way[:, k]) for k in range(2)])
        error = 0.9 * error + rng.normal(0.0, p["wobble"] * np.sqrt(1 - 0.9**2), 2)
        move = session.request_config(pointer + error * (at < arc[-1]))
        stuck = 0 if move.accepted else stuck + 1
        updates += 1
        blocked = sensing and updates % int(p["look_every"]) == 0 and _blocked_ahead(
            session, way, arc, at)
        if stuck >= p["patience"] or blocked:
            way, progress, stuck = look(session), 0.0, 0
            arc = arc_of(way)
    return session


def _blocked_ahead(session: OperatorSession, way: np.ndarray, arc: np.ndarray,
                   at: float) -> bool:
    """Return whether what the arm sensed blocks the way after ``at`` rad of it."""
    ahead = [np.array([np.interp(at, arc, way[:, k]) for k in range(way.shape[1])])]
    ahead += list(way[arc > at])
    return len(ahead) > 1 and session.known.collides(sensing_samples(np.array(ahead)))


def _turn_joints(session: OperatorSession, goal: np.ndarray) -> Move:
    """Turn one joint toward ``goal`` in joint mode: the farther first, the other if refused.

    A step that is refused is tried again a quarter as long (a person nudges the link in a
    narrow place) before the other joint is tried.
    """
    session.set_mode("joint")
    q = session.config
    move = Move(False, q)
    for scale in (1.0, 0.25):
        for k in np.argsort(-np.abs(goal - q)):
            d = goal[k] - q[k]
            if abs(d) < 1e-12:
                continue
            one = q.copy()
            one[k] += np.sign(d) * min(abs(d), scale * session.step)
            move = session.request_config(one)
            if move.accepted:
                return move
    return move


def _other_elbow(q: np.ndarray, target: np.ndarray) -> bool:
    """Return whether the elbow bends the other way from the target's (by the sign of sin).

    A straight elbow (``|sin theta2| < 0.05``) at either end bends neither way.
    """
    here, there = np.sin(q[1]), np.sin(target[1])
    return min(abs(here), abs(there)) > 0.05 and (here > 0) != (there > 0)


def wspace_operator(scene: Scene, seed: int, modes: tuple[str, ...] = ("joint", "tip"),
                    **params: float) -> OperatorSession:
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
    **params
        Any of `WSPACE_DEFAULTS`.
    """
    from ..core.arm import tip_from_config

    p = {**WSPACE_DEFAULTS, **params}
    rng = np.random.default_rng(seed)
    clock = _Clock()
    tip, joint = "tip" in modes, "joint" in modes
    session = OperatorSession(scene, step=p["step"], tip_step=p["tip_step"],
                              mode="tip" if tip else "joint", clock=clock)
    dt = 1.0 / p["rate"]
    target = target_configs(scene)[0]
    target_tip = tip_from_config(scene.arm, target)
    reach = scene.arm.reach[1]
    stuck, backtrack, detour, by_joints = 0, 0, target, 0
    while not session.reached and clock.now < p["max_time"]:
        clock.now += dt
        q = session.config
        toward = q + short_difference(q, target)  # the target's angles, the short way round
        if backtrack > 0:
            move = (_turn_joints(session, detour) if joint else session.request_tip(detour))
            backtrack -= 1
        elif joint and tip and _other_elbow(q, target):
            session.set_mode("joint")  # tip mode keeps the elbow: turn it over first
            move = session.request_config(np.array([q[0], toward[1]]))
        elif joint and by_joints > 0:  # after a dead end: the joints toward T's angles
            move = _turn_joints(session, toward)
            by_joints -= 1
        elif tip and np.linalg.norm(tip_from_config(scene.arm, q) - target_tip) > 0.05:
            session.set_mode("tip")
            move = session.request_tip(target_tip)
        elif joint:
            move = _turn_joints(session, toward)
        else:  # tip mode only, the endpoint on T's: the last small steps of the endpoint
            move = session.request_tip(target_tip)
        stuck = 0 if move.accepted else stuck + 1
        if stuck >= p["patience"]:
            # A dead end: swing the joints (or the endpoint) somewhere else, then try again.
            detour = (session.config + rng.uniform(-np.pi, np.pi, 2) if joint
                      else rng.uniform(-reach, reach, 2))
            backtrack = int(p["backtrack"] if joint else p["tip_backtrack"])
            stuck, by_joints = 0, backtrack
    return session
