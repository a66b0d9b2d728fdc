"""The operator's session: the arm under an operator's control, with no matplotlib in it.

The session applies the paper's rules (sections 2.1 and 3.1) to every request: it moves from
the current configuration in the direction of the request by at most one step per update, and
a motion that the certified segment check does not accept is refused and the arm waits. With
``assist`` on (beyond the paper), a refused step slides along the obstacle instead: the session
takes the certified part of the step, or its component along one joint, that goes furthest
toward the request.

Requests, as in the paper's interface:

- `request_config`: C-space control; the C-point moves toward a configuration the short way
  round the torus, so it wraps across the square's edges.
- `request_joint`: W-space joint mode; joint k turns so that its link points at a point.
- `request_tip`: W-space tip mode; the endpoint moves toward a point by at most ``tip_step``
  and inverse kinematics keeps the current elbow branch (and, for three links, the tip's
  orientation phi). Near the edge of the reach the inverse is ill-conditioned (a pixel of
  pointer motion can swing the elbow), so the point is first pulled inside the reach by
  `TIP_REACH_MARGIN` and no joint moves more than `OperatorSession.tip_joint_bound` per
  update.
- `request_phi`: three links, tip mode; link 3 turns about the tip (held where it is) toward
  an orientation, by at most ``step`` radians per update.

The session owns every other rule of teleoperation too, so that a headless driver gets them
all: edits of the environment (`add_obstacle`, `move_obstacle`, `delete_obstacle`, refused
when the obstacle would touch the arm; obstacles keep their names), the sketch's offer
(`sketch_offer`), "plan from here" (`plan_from_here`), setting the target (`set_target`,
`set_target_xy` for any arm) and "reached" (`reached`: within
`cspace_assist.core.scene.REACH_TOLERANCE` of any of the target's configurations). It keeps
the C-space map of its scene (`cmap`), recomputed after every edit, and what the operator
knows of it under the scene's information model (`known`, a
`cspace_assist.core.sensing.KnownMap`: updated at every configuration the arm takes, and at
the contact of every refused motion; begun afresh when the environment is edited). The
computer still refuses every colliding motion: it knows the world, only the operator's view
is limited.

Every accepted motion is recorded with its time; `export` writes the recording in the path
formats (it is certified again on export). The figure drives a session; the tests and the bench
drive the same session headless.
"""

from __future__ import annotations

import itertools
import math
import os
import time
from collections import Counter
from collections.abc import Callable
from typing import Literal

import numpy as np

from ..core.arm import config_from_tip, elbow_of_config, joints_from_config, tip_from_config
from ..core.checks import check_config
from ..core.collision import is_free, segment_is_free, segments_are_free
from ..core.cspace_map import CSpaceMap
from ..core.errors import InputError, OutOfReachError
from ..core.path_io import CONTROL_MODES, PathRecord, write_path
from ..core.scene import Pose, Scene, is_reached
from ..core.sensing import KnownMap
from ..core.spacetime import TOP_JOINT_SPEED, first_contact
from ..core.torus import short_difference
from .environment import Edit, Offer, added, deleted, moved, sketch_offer
from .maps import SessionMaps
from .moves import MAX_LEAD_S, Move, move_times
from .samples import Samples
from .tip_control import target_pose, tip_joint_bound, within_reach
from .world import WARNING_HORIZON_S, Strike, Threat, WarningShade, WorldClock, threat_at

__all__ = ["EVADE_MAX_STEPS", "REST_SAMPLE_S", "Mode", "OperatorSession"]

Mode = Literal["cspace", "joint", "tip"]

#: Among moving obstacles: the arm at rest is recorded at most this often (seconds).
REST_SAMPLE_S = 0.05
#: With `OperatorSession.evade` on, the longest move out of an obstacle's way the computer
#: looks for, in steps.
EVADE_MAX_STEPS = 20


class OperatorSession:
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
        self._scene = scene
        self._maps = SessionMaps(resolution)
        self._shade = WarningShade()
        self._threat: tuple | None = None  # (what, threat) of `threat`, for one instant
        self.obstacle_names = [f"O{k + 1}" for k in range(len(scene.obstacles))]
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

    @property
    def scene(self) -> Scene:
        """Return the scene: the arm, the obstacles as edited so far, the start and target."""
        return self._scene

    @scene.setter
    def scene(self, scene: Scene) -> None:
        if (scene.obstacles, scene.arm, scene.motions) != (
                self._scene.obstacles, self._scene.arm, self._scene.motions):
            self._maps.obstacles_changed()
        self._scene = scene

    @property
    def resolution(self) -> int | None:
        """Return the cells per axis of `cmap` (None: the arm's default)."""
        return self._maps.resolution

    @resolution.setter
    def resolution(self, resolution: int | None) -> None:
        if resolution != self._maps.resolution:
            self._maps.resolution = resolution
            self._maps.obstacles_changed()

    @property
    def cmap(self) -> CSpaceMap:
        """Return the C-space map of the scene (computed once per change of the obstacles).

        Among moving obstacles: the map of where they are now (`world`): the fixed obstacles'
        cells kept, the moving ones' computed afresh
        (`cspace_assist.core.moving_map.MovingMap`).
        """
        return self._maps.cmap(self._scene, self.elapsed)

    def reset(self) -> None:
        """Start over: the arm at the scene's start, an empty recording, zero counters.

        The clock starts again (the task shown afresh); among moving obstacles the world's
        with it (at the scene's time 0).
        """
        self._samples = Samples(self.scene.start.config)
        self._modes: list[str | None] = []  # None: a sample of the arm at rest
        self.world_clock.restart()
        #: Where and when a moving obstacle struck the arm, or None.
        self.struck: Strike | None = None
        self._history: list[np.ndarray] = []
        self._elbow: str | None = None  # the branch tip mode keeps while the arm is straight
        self.moves_requested = 0
        self.moves_refused = 0
        self.moves_evaded = 0
        self._sense_afresh()

    def _sense_afresh(self) -> None:
        """Forget what was sensed; sense at the arm's configuration from the next `known`."""
        self._maps.forget(self.config)

    @property
    def known(self) -> KnownMap:
        """Return what the operator knows of C-space under the scene's information model.

        A `cspace_assist.core.sensing.KnownMap`, brought up to date when read
        (`SessionMaps.known`).
        """
        return self._maps.known(self.scene, self.elapsed)

    def set_mode(self, mode: Mode) -> None:
        """Choose the control mode: ``"cspace"``, ``"joint"`` or ``"tip"``."""
        if mode not in CONTROL_MODES:
            raise InputError(f"mode must be one of {', '.join(CONTROL_MODES)}, got {mode!r}")
        self.mode = mode

    @property
    def config(self) -> np.ndarray:
        """Return the current configuration, shape (n,), unwrapped radians."""
        return self._samples.last_config.copy()

    @property
    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """Return the recording: times (N,) in seconds and configurations (N, n) unwrapped."""
        return self._samples.times, self._samples.configs

    @property
    def sample_count(self) -> int:
        """Return the number of recorded samples (without building the arrays)."""
        return len(self._samples)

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

    def set_paused(self, paused: bool) -> None:
        """Freeze the world's clock, or let it run on from where it was (moving obstacles).

        While paused the obstacles stand still; the arm's moves are certified among them as
        they stand (each an instant of the world's time).
        """
        if self.scene.moving:
            self.world_clock.pause(paused)

    def show_world_at(self, t: float) -> None:
        """Hold the world's clock at time ``t`` (seconds): a replay shows the world then.

        The world is left paused there; static scenes: nothing to do.
        """
        if self.scene.moving:
            self.world_clock.show_at(t)

    def warning_cells(self, horizon: float = WARNING_HORIZON_S) -> np.ndarray | None:
        """Return the free cells a moving obstacle may block within ``horizon`` seconds.

        Shape (N,) * n bool, on the map of now (`cmap`; `WarningShade.cells`). None for a
        static scene.
        """
        if not self.scene.moving:
            return None
        cmap = self.cmap
        return self._shade.cells(self._scene, self.elapsed, horizon, cmap.resolution,
                                 cmap.occupied)

    @property
    def world(self) -> Scene:
        """Return the scene as it is now: the obstacles where they are at the world's time."""
        return self._scene.at(self.elapsed) if self._scene.moving else self._scene

    def advance(self) -> Strike | None:
        """Bring a moving world up to now; return the strike if an obstacle hit the arm.

        The arm at rest since the last sample is certified over the time passed (an obstacle
        can strike a still arm) and recorded at most every `REST_SAMPLE_S` seconds, so the
        recording says where the arm stood when. A strike (the first instant the check could
        not clear the arm) ends the session's moves; the recording stops just before it.
        Static scenes: nothing to do.
        """
        if not self.scene.moving or self.struck is not None:
            return self.struck
        if self.elapsed - self._samples.last_time >= REST_SAMPLE_S:
            self._rest_until(self.elapsed)
        return self.struck

    def hold(self) -> None:
        """Record the arm at rest until now (a trial's end: its time up, the arm still).

        Among moving obstacles the rest is certified first, as `advance` does; nothing is
        recorded after a strike or while the recording runs ahead of the clock.
        """
        if self.struck is None and self.elapsed > self._samples.last_time:
            self._rest_until(self.elapsed)

    def _rest_until(self, now: float) -> None:
        """Record the arm at rest from the last sample to ``now``, certified; or the strike."""
        q = self.config
        contact = (first_contact(self.scene, q, q, self._samples.last_time, now)
                   if self.scene.moving else None)
        if contact is None:
            self._record_rest(q, now)
        else:
            self._strike(q, *contact)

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
        (`threat`), the computer looks for the smallest move out of its way: in steps of
        ``step`` (1 to `EVADE_MAX_STEPS`) along the 3^n - 1 directions of the joints (each
        joint +, - or still), the first place at which the arm at rest is certified free for
        the horizon. It makes the move's first step, certified over its interval like every
        move, recorded as assisted (mode ``"evade"``, counted in ``moves_evaded``); the next
        tick looks again. None when evade is off, nothing threatens, or no such move is found.
        """
        if not (self.evade and self.scene.moving) or self.struck is not None:
            return None
        if self.threat(horizon) is None:
            return None
        q, now = self.config, self.elapsed
        dof = self.scene.arm.dof
        directions = np.array([d for d in itertools.product((-1.0, 0.0, 1.0), repeat=dof)
                               if any(d)])
        directions /= np.linalg.norm(directions, axis=1)[:, None]
        for steps in range(1, EVADE_MAX_STEPS + 1):
            for d in directions:
                away = q + d * steps * self.step
                first = q + d * self.step
                if first_contact(self.scene, away, away, now, now + horizon) is not None:
                    continue
                if not self._certified(q, first, now):
                    continue
                self._history.append(q)
                self._record(first, now, mode="evade")
                self.moves_evaded += 1
                return Move(True, self.config, "evaded")
        return None

    def _strike(self, q: np.ndarray, tau: float, obstacle: int) -> None:
        """Note the strike by ``obstacle`` at time ``tau``, the arm at rest at ``q``.

        The recording keeps the arm's rest up to the last instant certified before the strike
        (a microsecond to 10 ms earlier), so what is recorded stays certified and exportable;
        the strike itself is in `struck` (and the export's metrics).
        """
        t0 = self._samples.last_time
        for early in (1e-6, 1e-4, 1e-3, 1e-2):
            if tau - early > t0 and first_contact(self.scene, q, q, t0, tau - early) is None:
                self._record_rest(q, tau - early)
                break
        self.struck = Strike(float(tau), obstacle, self.obstacle_names[obstacle])

    def _record_rest(self, q: np.ndarray, t: float) -> None:
        self._samples.append(float(t), q)
        self._modes.append(None)

    @property
    def path_length(self) -> float:
        """Return the recorded path's length in the paper's metric, radians."""
        return self._samples.path_length

    @property
    def reached(self) -> bool:
        """Return whether the arm reaches the task (`cspace_assist.core.scene.is_reached`).

        Within `cspace_assist.core.scene.REACH_TOLERANCE` of any target configuration: a
        target given as (x, y) counts as reached with either elbow.
        """
        return is_reached(self.scene, self.config)

    def set_target(self, q: np.ndarray) -> None:
        """Make configuration ``q`` (shape (n,)) the target."""
        self.scene = self.scene.replace(target=Pose.at(check_config(q, self.scene.arm.dof)))

    def set_target_xy(self, xy: np.ndarray, elbow: str | None = None,
                      phi: float | None = None) -> None:
        """Make the endpoint position ``xy`` the target, with ``elbow`` (default: the current).

        Either elbow counts as reaching the target (`cspace_assist.core.scene.target_configs`); if
        the preferred elbow's configuration collides and the other's does not, the target's
        configuration (the one planners head for) is the other's. For three links or more
        ``phi`` is the tip's orientation, the arm's present one by default; four links or more
        keep the hand's present angles (`cspace_assist.core.arm.configs_from_tip`), and the
        target is then given by its angles (the only pose of such an arm in the scene format).

        Raises
        ------
        OutOfReachError
            If the point is out of reach.
        InputError
            If the arm collides there with either elbow; the target is left as it was.
        """
        pose = target_pose(self.world, self.config, check_config(xy, 2), elbow, phi)
        self.scene = self.scene.replace(target=pose)

    def _hand(self) -> np.ndarray | None:
        """Return the hand's angles tip mode holds (theta4..: four links or more), or None."""
        return self.config[3:] if self.scene.arm.dof >= 4 else None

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
        if not (isinstance(fraction, (int, float)) and 0.0 < fraction <= 1.0):
            raise InputError(f"fraction must be in (0, 1], got {fraction!r}")
        d = check_config(direction)
        dof = self.scene.arm.dof
        if len(d) not in (2, 3) or (len(d) == 3 and dof < 3 and d[2] != 0):
            raise InputError(f"a direction has 2 components (3 for three links), got {len(d)}")
        if len(set(joints)) != 3 or not all(0 <= j < max(dof, 3) for j in joints):
            raise InputError(f"the keys' joints must be three distinct joints, got {joints}")
        size = float(np.linalg.norm(d))
        if size == 0.0:
            return Move(False, self.config)
        unit = d / size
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
        point = check_config(xy, 2)
        q = self.config
        if joint not in range(1, len(q) + 1):
            raise InputError(f"joint must be one of 1 to {len(q)}, got {joint!r}")
        here = joints_from_config(self.scene.arm, q)[joint - 1]
        absolute = math.atan2(point[1] - here[1], point[0] - here[0])
        goal = q.copy()
        k = joint - 1
        goal[k] = q[k] + short_difference(q[k], absolute - q[:k].sum())
        return self._step_toward(goal)

    def request_tip(self, xy: np.ndarray) -> Move:
        """Move the endpoint toward ``xy`` by at most ``tip_step``, keeping the elbow branch.

        A point beyond the outer reach is pulled onto it (less `TIP_REACH_MARGIN`), so the arm
        stretches toward the pointer; a point inside the inner reach circle, where the arm
        cannot go, is refused with a message, not an exception. No joint moves more than
        `tip_joint_bound` in one update.
        """
        arm = self.scene.arm
        q = self.config
        tip = tip_from_config(arm, q)
        goal_tip = within_reach(arm, q, check_config(xy))
        d = goal_tip - tip
        dist = float(np.linalg.norm(d))
        if dist < 1e-12:
            return Move(False, q)
        new_tip = tip + d * min(1.0, self.tip_step / dist)
        phi = float(q.sum()) if arm.dof >= 3 else None  # three links or more: phi held
        return self._move_tip_to(new_tip, phi)

    def request_phi(self, phi: float) -> Move:
        """Turn the hand about the tip toward the orientation ``phi`` (radians), tip held.

        Three links or more, tip mode: the last link's absolute angle turns by at most
        ``step`` per update (links 3 to n as one rigid hand), the elbow branch kept, no joint
        moving more than `tip_joint_bound`; the same refusals as every move.
        """
        arm, q = self.scene.arm, self.config
        if arm.dof < 3:
            return Move(False, q, "the tip's orientation turns for three links or more")
        here = float(q.sum())
        turn = float(short_difference(here, float(phi)))
        if abs(turn) < 1e-12:
            return Move(False, q)
        return self._move_tip_to(tip_from_config(arm, q),
                                 here + float(np.clip(turn, -self.step, self.step)),
                                 "the wrist cannot go round the tip there")

    def _move_tip_to(self, tip: np.ndarray, phi: float | None, why: str | None = None) -> Move:
        """Move toward the configuration that puts the tip at ``tip`` (orientation ``phi``).

        The elbow branch kept, no joint moving more than `tip_joint_bound` (ill-conditioned
        near the reach's edge: a bounded step); a point the arm cannot reach is refused, saying
        ``why`` (the inverse kinematics' reason by default).
        """
        q = self.config
        try:
            goal = config_from_tip(self.scene.arm, tip, self._tip_elbow(q), phi, self._hand())
        except OutOfReachError as exc:
            self.moves_requested += 1
            self.moves_refused += 1
            return Move(False, q, f"out of reach: {why or exc}")
        change = short_difference(q, goal)
        largest = float(np.abs(change).max())
        if largest > self.tip_joint_bound:
            change *= self.tip_joint_bound / largest
        return self._attempt(q + change)

    @property
    def tip_joint_bound(self) -> float:
        """Return the largest joint change of one tip-mode update, radians (`tip_joint_bound`)."""
        return tip_joint_bound(self.scene.arm, self.tip_step)

    def _tip_elbow(self, q: np.ndarray) -> str:
        """Return the elbow branch to keep: the configuration's, unless the arm is straight."""
        if abs(math.sin(q[1])) > 1e-6 or self._elbow is None:
            self._elbow = elbow_of_config(q)
        return self._elbow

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
        why = self._waits(now)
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

    # -- the environment ----------------------------------------------------------------------

    def _edit(self, obstacles: tuple, names: list[str], message: str) -> Edit:
        """Replace the obstacles unless one would touch the arm where it is now."""
        if self.scene.moving:
            return Edit(False, "refused: the obstacles move; change them in the scene file")
        scene = self.scene.replace(obstacles=tuple(obstacles))
        if not is_free(scene, self.config):
            return Edit(False, "refused: the obstacle would hit the arm")
        self.scene = scene
        self.obstacle_names = names
        self._sense_afresh()  # the world changed: what was sensed may no longer hold
        return Edit(True, message)

    def add_obstacle(self, polygon: object) -> Edit:
        """Add a polygon as an obstacle named ``O<next number>``; refused on the arm."""
        edited = added(self.scene.obstacles, self.obstacle_names, polygon)
        return edited if isinstance(edited, Edit) else self._edit(*edited)

    def move_obstacle(self, index: int, offset: np.ndarray) -> Edit:
        """Move obstacle ``index`` by ``offset`` (scene units); refused onto the arm."""
        return self._edit(*moved(self.scene.obstacles, self.obstacle_names, index, offset))

    def delete_obstacle(self, index: int) -> Edit:
        """Remove obstacle ``index``; the others keep their names."""
        return self._edit(*deleted(self.scene.obstacles, self.obstacle_names, index))

    def replace_scene(self, scene: Scene) -> None:
        """Start over in another scene: its obstacles named afresh, the recording empty."""
        self.scene = scene
        self.obstacle_names = [f"O{k + 1}" for k in range(len(scene.obstacles))]
        self.reset()

    # -- assistance -------------------------------------------------------------------------

    def sketch_offer(self, stroke: np.ndarray, width: int = 12) -> Offer:
        """Check a sketched path and offer a certified one near it (`environment.sketch_offer`).

        ``stroke`` (K, n) radians; ``width`` the corridor round it, in cells of `cmap`.
        """
        return sketch_offer(self.scene, self.cmap, self.config, stroke, width)

    def plan_from_here(self, name: str, **options: object) -> object:
        """Run planner ``name`` from the arm's configuration to the target; see `planners.plan`.

        The session's map resolution is used by the planners that take one, unless given.
        """
        from planners import PLANNERS, plan

        record = PLANNERS.get(name)
        if record is not None and "resolution" in record.options:
            options.setdefault("resolution", self.cmap.resolution)
        return plan(self.scene.starting_at(self.config), name, **options)

    # -- the rules --------------------------------------------------------------------------

    def _step_toward(self, goal: np.ndarray) -> Move:
        """Take one step of at most ``step`` from the current configuration toward ``goal``."""
        q = self.config
        d = goal - q
        dist = float(np.linalg.norm(d))
        if dist < 1e-12:  # there already, but for rounding
            return Move(False, q)
        return self._attempt(q + d * min(1.0, self.step / dist))

    def _times(self, a: np.ndarray, b: np.ndarray, now: float) -> tuple[float, float]:
        """Return when the motion from ``a`` to ``b``, requested at ``now``, starts and ends."""
        return move_times(a, b, now, self._samples.last_time, self.top_speed)

    def _waits(self, now: float) -> str | None:
        """Return why a move requested at ``now`` cannot start, or None if it can.

        "" while the arm is still on its way (the recording more than `MAX_LEAD_S` ahead of
        the clock: the request waits, said nowhere); a message while the world is paused.
        """
        if self.paused:
            return "the world is paused: space lets it run on (a move takes time)"
        speed = self.top_speed
        if speed is not None and self._samples.last_time > now + MAX_LEAD_S:
            return ""
        return None

    def _certified(self, a: np.ndarray, b: np.ndarray, now: float) -> bool:
        """Return whether the motion from ``a`` to ``b``, requested at ``now``, is certified.

        Among moving obstacles, over its times (`_times`), the arm at rest before it starts.
        """
        if not self.scene.moving:
            return segment_is_free(self.scene, a, b)
        start, end = self._times(a, b, now)
        last = self._samples.last_time
        if start > last and first_contact(self.scene, a, a, last, start) is not None:
            return False
        return segment_is_free(self.scene, a, b, start, end)

    def _attempt(self, new: np.ndarray) -> Move:
        """Accept the motion to ``new`` if it is certified; otherwise slide or wait."""
        q, now = self.config, self.elapsed
        why = self._waits(now)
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
            slide = self._slide(q, new - q, now)
            if slide is not None:
                self._history.append(q)
                self._record(q + slide, now)
                return Move(True, self.config, slid=True)
        self.moves_refused += 1
        if self.scene.information.model == "tactile":  # felt where the motion would touch
            self._maps.touched(q, new)
        return Move(False, q, "would collide")

    def _slide(self, q: np.ndarray, d: np.ndarray, now: float) -> np.ndarray | None:
        """Return the certified move that goes furthest along ``d``: part of it or one joint."""
        fractions = (0.5, 0.25, 0.125)
        options = [d * f for f in fractions]
        for axis in range(len(d)):
            along = np.zeros(len(d))
            along[axis] = d[axis]
            options += [along * f for f in (1.0, *fractions)]
        options = np.array([o for o in options if np.dot(o, d) > 0])
        if not len(options):
            return None
        if self.scene.moving:
            free = np.array([self._certified(q, q + o, now) for o in options], dtype=bool)
        else:
            free = segments_are_free(self.scene, np.broadcast_to(q, options.shape),
                                     q + options)
        if not free.any():
            return None
        progress = np.where(free, options @ d, -np.inf)
        return options[int(np.argmax(progress))]

    def _record(self, new: np.ndarray, now: float, mode: str | None = None) -> None:
        """Record the move to ``new`` requested at ``now``, made in ``mode`` (the control mode's).

        At its times (`_times`): with a top speed, the arm's rest until the move starts first.
        """
        q = self.config
        start, end = self._times(q, new, now)
        if start > self._samples.last_time:
            self._record_rest(q, start)
        self._maps.visited(new)
        self._samples.append(end, new)
        self._modes.append(mode or self.mode)

    # -- export -----------------------------------------------------------------------------

    def export(self, file: str | os.PathLike[str],
               extra: dict[str, object] | None = None) -> PathRecord:
        """Write the recording as path JSON or CSV (by suffix), atomically; return the record.

        The control mode recorded is the one used for most moves; all modes used and the
        counters go into the metrics, with ``extra`` (a study's condition, trial, ...).
        """
        used = Counter(m for m in self._modes if m is not None)
        steered = Counter({m: c for m, c in used.items() if m in CONTROL_MODES})
        mode = steered.most_common(1)[0][0] if steered else self.mode
        t, theta = self.samples
        metrics = {**(extra or {}), "moves_requested": self.moves_requested,
                   "moves_refused": self.moves_refused, "reached": self.reached,
                   "modes_used": sorted(used)}
        if self.scene.moving:
            metrics["struck"] = None if self.struck is None else {
                "obstacle": self.struck.obstacle, "t": self.struck.t}
            metrics["moves_evaded"] = self.moves_evaded  # the computer's, with evade on
        return write_path(file, self.scene, theta, t, source="operator", control_mode=mode,
                          extra_metrics=metrics)
