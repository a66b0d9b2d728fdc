"""The operator's session: the arm under an operator's control, with no matplotlib in it.

The session applies the paper's rules (sections 2.1 and 3.1) to every request: it moves from
the current configuration toward the request's goal (`cspace_assist.operators.requests`:
C-space, keys and sticks, joint and tip mode, the tip's orientation) by at most one step per
update, and a motion that the certified segment check does not accept (`moves.certified`) is
refused and the arm waits. With ``assist`` on (beyond the paper), a refused step slides along
the obstacle instead (`moves.slide`).

The session owns every other rule of teleoperation too, so that a headless driver gets them
all. Its base, `cspace_assist.operators.environment.SessionEnvironment`, keeps the world the
arm moves in: edits of the environment (refused when the obstacle would touch the arm;
obstacles keep their names), the sketch's offer, "plan from here", the target and "reached",
the C-space map of the scene and what the operator knows of it under the scene's information
model. The session keeps the arm's motion: the moving world's rest, strike and evasion
(`cspace_assist.operators.world`), undo, the recording and its export. The computer still
refuses every colliding motion: it knows the world, only the operator's view is limited.

Every accepted motion is recorded with its time; `export` writes the recording in the path
formats (it is certified again on export). Consoles drive a session; the tests and the bench
drive the same session headless.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from typing import Literal

import numpy as np

from ..core.arm import joints_from_config, tip_from_config
from ..core.checks import check_config
from ..core.errors import InputError, OutOfReachError
from ..core.path_io import CONTROL_MODES, PathRecord, write_path
from ..core.scene import Scene
from ..core.spacetime import TOP_JOINT_SPEED
from ..core.torus import short_difference
from .environment import SessionEnvironment
from .moves import Move, certified, slide, waits
from .requests import (
    evasion,
    joint_goal,
    phi_toward,
    tip_toward,
    unit_direction,
)
from .samples import Recorded, Samples
from .tip_control import TipSteering, tip_joint_bound
from .world import (
    WARNING_HORIZON_S,
    Strike,
    Threat,
    WorldClock,
    rest_or_strike,
    threat_at,
)

__all__ = ["REST_SAMPLE_S", "Mode", "OperatorSession"]

Mode = Literal["cspace", "joint", "tip"]

#: Among moving obstacles: the arm at rest is recorded at most this often (seconds).
REST_SAMPLE_S = 0.05


class OperatorSession(SessionEnvironment, Recorded):
    """An operator moving the arm of a scene, under the computer's collision rule.

    Parameters
    ----------
    scene : Scene
    step : float
        Largest joint motion per update in C-space and joint mode (radians, Euclidean).
    tip_step : float
        Largest endpoint motion per update in tip mode (scene units).
    mode : {"cspace", "joint", "tip"}
        The control mode recorded with the moves (see `set_mode`).
    assist : bool
        Slide along obstacles instead of stopping at them.
    evade : bool
        Among moving obstacles, let the computer move the arm out of an obstacle's way when
        one would strike it where it stands (`evade_if_threatened`); off by default.
    clock : callable
        Returns seconds; the recording's times count from the session's start (or reset, or
        `start_clock`): when the task is shown, so that the time to complete it includes the
        time to think before the first move, as the paper's does.
    world_clock : WorldClock, optional
        The clock the session asks for the time (`elapsed`), the world's among moving
        obstacles: its console's (`cspace_assist.operators.world`); one over ``clock`` by
        default.
    resolution : int, optional
        Cells per axis of the session's C-space map (`cmap`); the arm's default when omitted.
    top_speed : float, optional
        The arm's top speed, radians a second in the paper's metric (the sum over joints of
        ``|dtheta_k|``; a study's step times its key rate). Each move then takes at least its
        length over the top speed: it starts when requested (or when the arm arrives from the
        last one) and is recorded when it ends, a rest recorded before it; a request while the
        recording runs more than `MAX_LEAD_S` ahead of the clock waits (refused, not
        counted). Moving scenes take `cspace_assist.core.spacetime.TOP_JOINT_SPEED` when it
        is not given (the planners over time race at it); static ones none (a move takes no
        time of its own).
    """

    def __init__(self, scene: Scene, *, step: float = 0.02, tip_step: float = 0.02,
                 mode: Mode = "cspace", assist: bool = False, evade: bool = False,
                 clock: Callable[[], float] = time.monotonic, resolution: int | None = None,
                 top_speed: float | None = None, world_clock: WorldClock | None = None):
        if not (step > 0 and tip_step > 0):
            raise InputError(f"step and tip_step must be positive, got {step}, {tip_step}")
        if scene.moving and scene.information.model != "complete":
            raise InputError(f"scene {scene.name!r}: moving obstacles are steered among with "
                             "complete information only")
        super().__init__(scene, resolution)
        self._threat: tuple | None = None  # (what, threat) of `threat`, for one instant
        self.step = float(step)
        self.tip_step = float(tip_step)
        self.assist = assist
        self.evade = evade
        self.top_speed = top_speed
        #: The world's clock (among moving obstacles; the session's time in any scene).
        self.world_clock = world_clock or WorldClock(clock)
        self.set_mode(mode)
        self.reset()

    # -- state ------------------------------------------------------------------------------

    def reset(self) -> None:
        """Start over: the arm at the scene's start, an empty recording, zero counters.

        The clock starts again (the task shown afresh); among moving obstacles the world's
        with it (at the scene's time 0).
        """
        self._samples = Samples(self.scene.start.config)
        self.world_clock.restart()
        #: Where and when a moving obstacle struck the arm, or None.
        self.struck: Strike | None = None
        self._history: list[np.ndarray] = []
        self._tip = TipSteering()  # keeps the elbow branch while the arm is straight
        self.moves_requested = 0
        self.moves_refused = 0
        self.moves_evaded = 0
        self._sense_afresh()

    def set_mode(self, mode: Mode) -> None:
        """Choose the control mode: ``"cspace"``, ``"joint"`` or ``"tip"``."""
        if mode not in CONTROL_MODES:
            raise InputError(f"mode must be one of {', '.join(CONTROL_MODES)}, got {mode!r}")
        self.mode = mode

    @property
    def elapsed(self) -> float:
        """Return the seconds since the session (or its reset, or `start_clock`) began.

        Among moving obstacles: the world's time.
        """
        return self.world_clock.now

    def start_clock(self) -> None:
        """Make now time 0: the task is shown now (an interface calls it at its first frame).

        Only before the first move; among moving obstacles the world starts now too.
        """
        if len(self._samples) == 1 and self.struck is None:
            self.world_clock.restart()

    @property
    def top_speed(self) -> float | None:
        """Return the arm's top speed (rad/s, the paper's metric), or None (see the class)."""
        if self._top_speed is None and self.scene.moving:
            return TOP_JOINT_SPEED
        return self._top_speed

    @top_speed.setter
    def top_speed(self, speed: float | None) -> None:
        if speed is not None and not (math.isfinite(speed) and speed > 0):
            raise InputError(f"top_speed must be a positive number of rad/s, got {speed}")
        self._top_speed = None if speed is None else float(speed)

    @property
    def paused(self) -> bool:
        """Return whether the world's clock is paused (moving obstacles, for teaching)."""
        return self.world_clock.paused

    def advance(self) -> Strike | None:
        """Bring a moving world up to now; return the strike if an obstacle hit the arm.

        The arm at rest is certified as the world goes on and recorded at most every
        `REST_SAMPLE_S` seconds (`world.rest_or_strike`); a strike ends the session's moves.
        """
        if not self.scene.moving or self.struck is not None:
            return self.struck
        if self.elapsed - self._samples.last_time >= REST_SAMPLE_S:
            self._rest_until(self.elapsed)
        return self.struck

    def hold(self) -> None:
        """Record the arm at rest until now, certified as by `advance` (a trial's end)."""
        if self.struck is None and self.elapsed > self._samples.last_time:
            self._rest_until(self.elapsed)

    def _rest_until(self, now: float) -> None:
        """Record the arm at rest from the last sample to ``now``, or until just before a strike."""
        q = self.config
        rest, self.struck = rest_or_strike(self.scene, q, self._samples.last_time, now,
                                           self.obstacle_names)
        if rest is not None:
            self._samples.append(rest, q)

    def threat(self, horizon: float = WARNING_HORIZON_S) -> Threat | None:
        """Return the obstacle that will strike the arm where it stands within ``horizon`` s.

        None in a static scene, when no strike is within the horizon, or after a strike.
        """
        if not self.scene.moving or self.struck is not None:
            return None
        now = self.elapsed
        key = (self._scene, now, len(self._samples), horizon)  # asked again within an instant
        if self._threat is None or self._threat[0] != key:
            self._threat = (key, threat_at(self.scene, self.config, now, horizon,
                                           self.obstacle_names))
        return self._threat[1]

    def evade_if_threatened(self, horizon: float = WARNING_HORIZON_S) -> Move | None:
        """With `evade` on, move the arm one step out of the way of an obstacle about to strike.

        When an obstacle would strike the arm where it stands within ``horizon`` seconds
        (`threat`), the computer looks for the smallest move out of its way
        (`requests.evasion`) and makes its first step, certified over its interval like every
        move, recorded as assisted (mode ``"evade"``, counted in ``moves_evaded``); the next
        tick looks again. None when evade is off, nothing threatens, or no such move is found.
        """
        if not (self.evade and self.scene.moving) or self.struck is not None:
            return None
        if self.threat(horizon) is None:
            return None
        q, now = self.config, self.elapsed
        first = evasion(self.scene, q, now, self.step, horizon,
                        lambda a, b: self._certified(a, b, now))
        if first is None:
            return None
        self._history.append(q)
        self._record(first, now, mode="evade")
        self.moves_evaded += 1
        return Move(True, self.config, "evaded")

    # -- requests ---------------------------------------------------------------------------

    def request_config(self, q: np.ndarray) -> Move:
        """Move toward configuration ``q`` the short way round the torus, one step at most."""
        return self._step_toward(self.config + short_difference(self.config, check_config(q)))

    def request_direction(self, direction: np.ndarray,
                          joints: tuple[int, int, int] = (0, 1, 2), fraction: float = 1.0
                          ) -> Move:
        """Move one update in a direction given by keys, ``(right - left, up - down[, turn])``.

        C-space and joint mode: joint ``joints[0]`` (theta1 by default) grows to the right,
        ``joints[1]`` upward and ``joints[2]`` with ``turn`` (three links or more), one
        ``step`` in all (a diagonal shares it); tip mode: the endpoint moves by ``tip_step``
        in W-space, or with ``turn`` alone the tip's orientation by ``step``. ``fraction``
        (0, 1] of the step: an analog stick's deflection (keys: a whole step). The same step
        rule and refusals as every request.
        """
        dof = self.scene.arm.dof
        unit = unit_direction(direction, dof, joints, fraction)
        if unit is None:
            return Move(False, self.config)
        if self.mode == "tip":
            q = self.config
            if not unit[:2].any():  # the third key alone: turn the tip's orientation
                return self.request_phi(float(q.sum()) + np.sign(unit[2]) * self.step * fraction)
            return self.request_tip(tip_from_config(self.scene.arm, q) + unit[:2] /
                                    np.linalg.norm(unit[:2]) * self.tip_step * fraction)
        change = np.zeros(max(dof, 3))
        change[list(joints[:len(unit)])] = unit * self.step * fraction
        return self._step_toward(self.config + change[:dof])

    def joint_near(self, xy: np.ndarray) -> int:
        """Return the joint (1: shoulder, 2: elbow, 3: wrist) nearest to the point ``xy``."""
        joints = joints_from_config(self.scene.arm, self.config)
        return int(np.argmin(np.linalg.norm(joints[:-1] - check_config(xy, 2), axis=1))) + 1

    def request_joint(self, joint: int, xy: np.ndarray) -> Move:
        """Turn ``joint`` (1 to n) so that its link points at ``xy``, one step at most."""
        return self._step_toward(joint_goal(self.scene.arm, self.config, joint, xy))

    def request_tip(self, xy: np.ndarray) -> Move:
        """Move the endpoint toward ``xy`` by at most ``tip_step``, keeping the elbow branch.

        A point beyond the outer reach is pulled onto it (less `TIP_REACH_MARGIN`), so the arm
        stretches toward the pointer; a point inside the inner reach circle, where the arm
        cannot go, is refused with a message, not an exception. No joint moves more than
        `tip_joint_bound` in one update.
        """
        arm, q = self.scene.arm, self.config
        tip = tip_toward(arm, q, xy, self.tip_step)
        if tip is None:
            return Move(False, q)
        return self._move_tip_to(tip, float(q.sum()) if arm.dof >= 3 else None)  # phi held

    def request_phi(self, phi: float) -> Move:
        """Turn the hand about the tip toward the orientation ``phi`` (radians), tip held.

        Three links or more, tip mode: the last link's absolute angle turns by at most
        ``step`` per update (links 3 to n as one rigid hand), the elbow branch kept, no joint
        moving more than `tip_joint_bound`; the same refusals as every move.
        """
        arm, q = self.scene.arm, self.config
        if arm.dof < 3:
            return Move(False, q, "the tip's orientation turns for three links or more")
        turned = phi_toward(q, phi, self.step)
        if turned is None:
            return Move(False, q)
        return self._move_tip_to(tip_from_config(arm, q), turned,
                                 "the wrist cannot go round the tip there")

    def _move_tip_to(self, tip: np.ndarray, phi: float | None, why: str | None = None) -> Move:
        """Move toward the tip at ``tip`` (orientation ``phi``) by `TipSteering.step_to`.

        A point the arm cannot reach is refused, saying ``why`` (the inverse kinematics'
        reason by default).
        """
        q = self.config
        try:
            new = self._tip.step_to(self.scene.arm, q, tip, phi, self.tip_step)
        except OutOfReachError as exc:
            self.moves_requested += 1
            self.moves_refused += 1
            return Move(False, q, f"out of reach: {why or exc}")
        return self._attempt(new)

    @property
    def tip_joint_bound(self) -> float:
        """Return the largest joint change of one tip-mode update, radians (`tip_joint_bound`)."""
        return tip_joint_bound(self.scene.arm, self.tip_step)

    def execute(self, path: np.ndarray, max_updates: int = 100_000) -> list[Move]:
        """Follow a path of configurations (N, n) under the same rules, update by update.

        Each waypoint is requested until the arm is on it; the walk stops at the first refused
        update (the arm waits there). Returns the updates made.
        """
        moves: list[Move] = []
        for waypoint in np.atleast_2d(np.asarray(path, dtype=float)):
            while np.abs(short_difference(self.config, waypoint)).max() > 1e-12:
                if len(moves) >= max_updates:
                    return moves
                move = self.request_config(waypoint)
                moves.append(move)
                if not move.accepted:
                    return moves
        return moves

    def undo(self) -> Move:
        """Move back to where the last accepted move started (itself a recorded motion).

        The way back is certified again: the obstacles may have changed since.
        """
        if not self._history:
            return Move(False, self.config, "nothing to undo")
        if self.struck is not None:
            return Move(False, self.config, self.struck.message)
        now = self.elapsed
        why = waits(self.paused, self.top_speed, self._samples.last_time, now)
        if why is not None:
            return Move(False, self.config, why, waited=not why)
        if not self._certified(self.config, self._history[-1], now):
            return Move(False, self.config, "the way back would collide")
        back = self._history.pop()
        distance = float(np.abs(back - self.config).sum())
        self._record(back, now)
        left = len(self._history)
        return Move(True, self.config, f"undo: back {distance:.3f} rad ({left} more "
                                       f"move{'' if left == 1 else 's'} to undo; hold u)")

    def replace_scene(self, scene: Scene) -> None:
        """Start over in another scene: its obstacles named afresh, the recording empty."""
        self.scene = scene
        self.obstacle_names = [f"O{k + 1}" for k in range(len(scene.obstacles))]
        self.reset()

    # -- the rules --------------------------------------------------------------------------

    def _step_toward(self, goal: np.ndarray) -> Move:
        """Take one step of at most ``step`` from the current configuration toward ``goal``."""
        q = self.config
        d = goal - q
        dist = float(np.linalg.norm(d))
        if dist < 1e-12:  # there already, but for rounding
            return Move(False, q)
        return self._attempt(q + d * min(1.0, self.step / dist))

    def _certified(self, a: np.ndarray, b: np.ndarray, now: float) -> bool:
        """Return whether the motion from ``a`` to ``b``, requested at ``now``, is certified."""
        return certified(self.scene, a, b, now, self._samples.last_time, self.top_speed)

    def _attempt(self, new: np.ndarray) -> Move:
        """Accept the motion to ``new`` if it is certified; otherwise slide or wait."""
        q, now = self.config, self.elapsed
        why = waits(self.paused, self.top_speed, self._samples.last_time, now)
        if why is not None:
            return Move(False, q, why, waited=not why)
        self.moves_requested += 1
        if self.struck is not None or self.advance() is not None:
            self.moves_refused += 1
            return Move(False, q, self.struck.message)
        if self._certified(q, new, now):
            self._history.append(q)
            self._record(new, now)
            return Move(True, self.config)
        if self.assist:
            along = slide(self.scene, q, new - q, lambda a, b: self._certified(a, b, now))
            if along is not None:
                self._history.append(q)
                self._record(q + along, now)
                return Move(True, self.config, slid=True)
        self.moves_refused += 1
        if self.scene.information.model == "tactile":  # felt where the motion would touch
            self._maps.touched(q, new)
        return Move(False, q, "would collide")

    def _record(self, new: np.ndarray, now: float, mode: str | None = None) -> None:
        """Record the move to ``new`` requested at ``now``, made in ``mode`` (the control mode's).

        At its times (`Samples.append_move`): with a top speed, the arm's rest until the move
        starts first.
        """
        self._maps.visited(new)
        self._samples.append_move(new, now, self.top_speed, mode or self.mode)

    # -- export -----------------------------------------------------------------------------

    def export_trajectory(self, file: str | os.PathLike[str], max_velocity: float,
                          max_acceleration: float) -> object:
        """Write the recording as a joint trajectory (`core.trajectory.write_trajectory`)."""
        from ..core.trajectory import write_trajectory

        return write_trajectory(file, self.scene, self.samples[1], max_velocity,
                                max_acceleration)

    def export(self, file: str | os.PathLike[str],
               extra: dict[str, object] | None = None) -> PathRecord:
        """Write the recording as path JSON or CSV (by suffix), atomically; return the record.

        The control mode recorded is the one used for most moves; all modes used and the
        counters go into the metrics, with ``extra`` (a study's condition, trial, ...).
        """
        t, theta = self.samples
        metrics = {**(extra or {}), "moves_requested": self.moves_requested,
                   "moves_refused": self.moves_refused, "reached": self.reached,
                   "modes_used": self._samples.modes_used}
        if self.scene.moving:
            metrics["struck"] = None if self.struck is None else {
                "obstacle": self.struck.obstacle, "t": self.struck.t}
            metrics["moves_evaded"] = self.moves_evaded  # the computer's, with evade on
        return write_path(file, self.scene, theta, t, source="operator",
                          control_mode=self._samples.control_mode(self.mode),
                          extra_metrics=metrics)
