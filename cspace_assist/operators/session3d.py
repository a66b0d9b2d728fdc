"""The operator's session for a URDF arm among 3-D obstacles (``scene@3``), headless.

The paper's rules, in three dimensions: each request moves the arm from where it is toward
the request's goal by at most one step per update, and a motion that the certified check
(`Collider.segment_is_free`) does not accept is refused and the arm waits. A request past a
limited joint's limit is refused too. The requests:

- in C-space (the steered joints' space): `request_config` (toward a configuration, the short
  way round a continuous joint) and `request_direction` (keys: a direction in joint space);
- in W-space: `request_tool`, Cartesian jogging of the tool point by damped least squares
  (`cspace_assist.core.jogging`), how real arms are teleoperated today (MoveIt Servo), and
  `request_tool_to`, toward a point.

Every accepted motion is recorded with its time (`Samples`); with a top speed (a study's step
rule, as for planar arms: `cspace_assist.operators.moves.move_times`) a move takes its length
over it, and a request while the arm is still on its way waits. `export` writes the recording
as a 3-D path file (`cspace_assist.core.path_io3d.write_path3d`, certified again).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

import numpy as np

from ..core.collision3d import Collider
from ..core.cspace_map3d import is_reached3d, short_change
from ..core.errors import InputError
from ..core.jogging import jog_step, tool_point
from ..core.path_io3d import write_path3d, write_trajectory3d
from ..core.scene3d import Scene3D
from .moves import Move, waits
from .samples import Recorded, Samples

__all__ = ["INERT_JOG", "Session3D"]

#: What a jog says that the steered joints cannot make at all (their motion does not reach
#: that direction: e.g. across the plane of two parallel joints).
INERT_JOG = "the steered joints do not move the tool that way here"


class Session3D(Recorded):
    """An operator moving the arm of a 3-D scene, under the computer's collision rule.

    Parameters
    ----------
    scene : Scene3D
    step : float
        Largest joint motion per update in C-space (radians, Euclidean over the steered joints).
    tool_step : float
        Largest tool motion per update when jogging (metres).
    clock : callable
        Returns seconds; the recording's times count from the session's start (or reset, or
        `start_clock`).
    top_speed : float, optional
        The arm's top speed, rad/s in the paper's metric (the sum over the steered joints of
        ``|dtheta_k|``): each move then takes at least its length over it (a study's
        ``step * key_rate``); None: a move takes no time of its own.
    collider : Collider, optional
        The scene's collision analysis (made here by default).

    Examples
    --------
    >>> from cspace_assist.core.scene3d import read_scene3d
    >>> session = Session3D(read_scene3d("ur5-shelf"), clock=lambda: 0.0)
    >>> session.request_direction(np.array([0.0, 1.0])).accepted, session.config.round(2)
    (True, array([-2.2 ,  0.42]))
    """

    def __init__(self, scene: Scene3D, *, step: float = 0.02, tool_step: float = 0.01,
                 clock: Callable[[], float] = time.monotonic, top_speed: float | None = None,
                 collider: Collider | None = None):
        if not (step > 0 and tool_step > 0):
            raise InputError(f"step and tool_step must be positive, got {step}, {tool_step}")
        if top_speed is not None and not (math.isfinite(top_speed) and top_speed > 0):
            raise InputError(f"top_speed must be a positive number of rad/s, got {top_speed}")
        self.scene = scene
        self.step, self.tool_step = float(step), float(tool_step)
        self.collider = collider or Collider(scene)
        self.clock = clock
        self.top_speed = top_speed
        self._low = np.array([-np.inf if s is None else s[0] for s in scene.limits])
        self._high = np.array([np.inf if s is None else s[1] for s in scene.limits])
        self.reset()

    def reset(self) -> None:
        """Start over: the arm at the scene's start, an empty recording, zero counters."""
        self._samples = Samples(self.scene.start)
        self._began = self.clock()
        self._history: list[np.ndarray] = []
        self.moves_requested = 0
        self.moves_refused = 0

    @property
    def elapsed(self) -> float:
        """Return the seconds since the session (or its reset, or `start_clock`) began."""
        return self.clock() - self._began

    def start_clock(self) -> None:
        """Make now time 0 (the task is shown now), before the first move only."""
        if len(self._samples) == 1:
            self._began = self.clock()

    def hold(self) -> None:
        """Record the arm at rest until now (a trial's end)."""
        if self.elapsed > self._samples.last_time:
            self._samples.append(self.elapsed, self.config)

    @property
    def tool(self) -> np.ndarray:
        """Return the tool point now, (3,) metres."""
        return tool_point(self.collider, self.config)

    def short_change(self, q: np.ndarray) -> np.ndarray:
        """Return the change to ``q`` (m,): the short way round a continuous joint."""
        return short_change(self.config, q, self.scene.limits)

    @property
    def reached(self) -> bool:
        """Return whether the arm reaches the target (`is_reached3d`: the paper's metric)."""
        return is_reached3d(self.scene, self.config)

    def request_config(self, q: np.ndarray) -> Move:
        """Move toward configuration ``q`` (m,), one ``step`` at most."""
        d = self.short_change(q)
        size = float(np.linalg.norm(d))
        if size < 1e-12:
            return Move(False, self.config)
        return self._attempt(self.config + d * min(1.0, self.step / size), "cspace")

    def request_direction(self, direction: np.ndarray, fraction: float = 1.0) -> Move:
        """Move one update along ``direction`` (m,) in joint space, ``fraction`` of a step."""
        d = np.asarray(direction, dtype=float)
        size = float(np.linalg.norm(d))
        if not (size > 0 and np.isfinite(size) and 0 < fraction <= 1):
            return Move(False, self.config)
        return self._attempt(self.config + d / size * self.step * fraction, "cspace")

    def request_tool(self, displacement: np.ndarray) -> Move:
        """Jog the tool by ``displacement`` (3,) metres, at most ``tool_step`` (`jog_step`).

        No joint moves more than ``step`` radians in one update. A jog the steered joints
        cannot make at all (a direction their motion does not reach) moves nothing and is
        not counted.
        """
        d = np.asarray(displacement, dtype=float)
        size = float(np.linalg.norm(d))
        if not (size > 0 and np.isfinite(size)):
            return Move(False, self.config)
        d = d * min(1.0, self.tool_step / size)
        q = self.config
        change = jog_step(self.collider, q, d, self.step)
        if not np.abs(change).max() > 1e-12:  # the steered joints cannot move the tool so
            return Move(False, q, INERT_JOG)
        return self._attempt(q + change, "tool")

    def request_tool_to(self, point: np.ndarray) -> Move:
        """Jog the tool toward ``point`` (3,) metres, one update (`request_tool`)."""
        return self.request_tool(np.asarray(point, dtype=float) - self.tool)

    def undo(self) -> Move:
        """Move back to where the last accepted move started, certified again."""
        if not self._history:
            return Move(False, self.config, "nothing to undo")
        back = self._history[-1]
        if not self.collider.segment_is_free(self.config, back):
            return Move(False, self.config, "the way back would collide")
        why = waits(False, self.top_speed, self._samples.last_time, self.elapsed)
        if why is not None:
            return Move(False, self.config, why, waited=True)
        self._history.pop()
        self._record(back, "cspace")
        return Move(True, self.config, "undo")

    def _attempt(self, new: np.ndarray, mode: str) -> Move:
        """Accept the motion to ``new`` if it is within the limits and certified.

        A request while the arm is still on its way (a top speed) waits, not counted.
        """
        q = self.config
        if waits(False, self.top_speed, self._samples.last_time, self.elapsed) is not None:
            return Move(False, q, waited=True)
        self.moves_requested += 1
        if ((new < self._low) | (new > self._high)).any():
            self.moves_refused += 1
            return Move(False, q, "at the joint's limit")
        if not self.collider.segment_is_free(q, new):
            self.moves_refused += 1
            return Move(False, q, "would collide")
        self._history.append(q)
        self._record(new, mode)
        return Move(True, self.config)

    def _record(self, new: np.ndarray, mode: str) -> None:
        """Record the move to ``new`` at its times (`Samples.append_move`)."""
        self._samples.append_move(new, self.elapsed, self.top_speed, mode)

    def export(self, file: str | os.PathLike[str],
               extra: dict[str, object] | None = None) -> dict[str, object]:
        """Write the recording as a 3-D path file (JSON or CSV by suffix); return its record."""
        t, theta = self.samples
        metrics = {**(extra or {}), "moves_requested": self.moves_requested,
                   "moves_refused": self.moves_refused, "reached": self.reached,
                   "modes_used": self._samples.modes_used}
        return write_path3d(file, self.scene, theta, t, source="operator",
                            extra_metrics=metrics, collider=self.collider)

    def export_trajectory(self, file: str | os.PathLike[str], max_velocity: float,
                          max_acceleration: float) -> object:
        """Write the recording as a trajectory of every joint (`write_trajectory3d`)."""
        return write_trajectory3d(file, self.scene, self.samples[1], max_velocity,
                                  max_acceleration, collider=self.collider)
