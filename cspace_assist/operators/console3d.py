"""The operator console of a 3-D scene: inputs in, a read-only `View3D` out, no matplotlib.

As the planar console (`cspace_assist.operators.console`) does for planar arms, it turns an
interface's inputs into requests of its session (`Session3D`) and says what to draw:

- a press and drag on the ``"cspace"`` pane sets the goal the C-point follows, one step a
  tick (the pane shows the map of the first two steered joints; for three, the slice at the
  third joint's angle, which the wheel turns, and the overview of the whole map);
- the arrow keys jog the tool along x and y, page up and page down along z (Cartesian
  jogging: `Session3D.request_tool`), a step a key press (a held key repeats);
- ``u`` undoes the last move, ``r`` starts over (not in a study's trial);
- in a study's trial (`TrialLock`, as the planar console's): only the condition's control
  (``"cspace"``: the C-space pane; ``"tool"``: jogging) and panes, the step rule (step, tool
  step, top speed), the time limit; the trial ends when the target is reached or the time is
  up, and space, enter or q (or `TRIAL_END_PAUSE_S`) goes on;
- the recording policy (`RecordingPolicy`, as the planar console's) autosaves the recording
  as it grows and writes the export set (JSON, CSV, the trajectory of every joint) when the
  interface closes (`Console3D.interface_closed`).

`Console3D.view` gives a `View3D`: the arm's link shapes where they are, the tool and the
target's tool point, the C-space pane's cells and points (None where the pane is not shown),
the status line, the instruction and the message.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.study_io import PANES
from .moves import MAX_LEAD_S
from .panes3d import MAP_RESOLUTION_3D, Panes3D, View3D
from .recording import RecordingPolicy
from .session3d import Session3D
from .trial import TrialLock, TrialRun

__all__ = ["CONTROLS_3D", "JOG_KEYS", "MAP_RESOLUTION_3D", "Console3D", "View3D"]

#: The controls of a 3-D scene's console (a trial's modes): the C-point, and jogging.
CONTROLS_3D = ("cspace", "tool")

#: The keys that jog the tool, and the unit direction each gives (x, y, z in the world).
JOG_KEYS = {"right": (1, 0, 0), "left": (-1, 0, 0), "up": (0, 1, 0), "down": (0, -1, 0),
            "pageup": (0, 0, 1), "pagedown": (0, 0, -1)}


class Console3D:
    """The console of one `Session3D`: inputs and ticks in, `View3D` out; see the module.

    Parameters
    ----------
    session : Session3D
    resolution : int, optional
        Cells per steered joint of the C-space map (`MAP_RESOLUTION_3D` by default).
    recording : RecordingPolicy, optional
    trial : TrialLock, optional
        A study's trial: its modes (of `CONTROLS_3D`), panes, step rule and time limit.
    clock : callable, optional
        Seconds, for the trial's time (the session's clock by default).
    """

    def __init__(self, session: Session3D, resolution: int | None = None,
                 recording: RecordingPolicy | None = None, *, trial: TrialLock | None = None,
                 clock: Callable[[], float] | None = None):
        self.session = session
        #: What becomes of the recording: autosaved as it grows, exported on close.
        self.recording = recording or RecordingPolicy()
        self._closed_down = False
        self.trial = trial
        self.clock = clock or session.clock
        #: The trial's clock: when the task was shown, the time left, the end (`TrialRun`).
        self.run = TrialRun(trial, self.clock)
        #: Whether the interface was asked to close (a trial over and its end shown).
        self.closed = False
        self.panes = PANES if trial is None else trial.panes
        self.modes = CONTROLS_3D if trial is None else trial.modes
        if trial is not None:  # the trial's step rule, whoever drives the console
            session.step, session.tool_step = trial.step, trial.tip_step
            session.top_speed = trial.top_speed
        #: What is drawn beside the arm: the C-space pane and the overview (`Panes3D`).
        self.panes3d = Panes3D(session.scene, session.collider, resolution, self.panes)
        self._goal: np.ndarray | None = None
        self._held = False
        self.message = ""

    # -- inputs -----------------------------------------------------------------------------

    def start(self) -> None:
        """Start the clocks now: the task is shown (an interface calls it at its first frame).

        The trial's time and the recording's count from now, before the first move only.
        """
        if self.session.sample_count == 1:
            self.run.began = self.clock()
            self.session.start_clock()

    def _allows(self, control: str) -> bool:
        """Return whether ``control`` (of `CONTROLS_3D`) steers now: the trial's, not over."""
        return (control in self.modes and not self.run.over
                and (control != "cspace" or "cspace" in self.panes))

    def press(self, pane: str, point: np.ndarray, *, button: int = 1) -> None:
        """Take a press on ``pane`` at ``point``: on C-space with the left button, the goal."""
        if pane == "cspace" and button == 1 and self._allows("cspace"):
            self._held = True
            self._aim(point)

    def drag(self, pane: str, point: np.ndarray) -> None:
        """Take the pointer dragged to ``point`` (the pane's radians): the goal, while held."""
        if self._held and pane == "cspace" and self._allows("cspace"):
            self._aim(point)

    def release(self, pane: str | None = None) -> None:
        """Let go of the C-point: it stops where it is."""
        self._held, self._goal = False, None

    def _aim(self, point: np.ndarray) -> None:
        """Make the pane's ``point`` (2,) radians the goal of the first two steered joints."""
        point = np.asarray(point, dtype=float)
        if point.shape != (2,) or not np.isfinite(point).all():
            return
        q = self.session.config
        goal = q.copy()
        goal[:2] = self.panes3d.unfolded(point, q[:2])
        self._goal = goal

    def key(self, key: str) -> None:
        """Take a key: jog the tool, undo, start over, go on after a trial (see the module)."""
        session = self.session
        if self.run.over:
            if key in ("space", " ", "enter", "q"):
                self.closed = True
        elif key in JOG_KEYS and self._allows("tool"):
            move = session.request_tool(np.array(JOG_KEYS[key], dtype=float)
                                        * session.tool_step)
            self._after(move.message)
        elif key == "u":
            self._after(session.undo().message)
        elif key == "r" and self.trial is None:
            session.reset()
            self.message = "started over"

    def scroll(self, pane: str, notches: int) -> None:
        """Turn the third steered joint by ``notches`` steps (three steered joints)."""
        session = self.session
        if (pane != "cspace" or session.scene.dof < 3 or notches == 0
                or not self._allows("cspace")):
            return
        for _ in range(min(abs(int(notches)), 20)):
            change = np.zeros(session.scene.dof)
            change[2] = np.sign(notches)
            move = session.request_direction(change)
            self._after(move.message)
            if not move.accepted:
                break

    def tick(self) -> bool:
        """Advance the C-point one step toward the goal held by the pointer, if any.

        In a trial: it ends when the target is reached or the time is up, saying which; its
        end stays `TRIAL_END_PAUSE_S` seconds (or until space), and then the interface is
        asked to close (`closed`). Returns whether the trial ended now.
        """
        if self._goal is not None and not self.run.over:
            self._after(self.session.request_config(self._goal).message)
        if self.run.closing:
            self.closed = True
        ended = self.run.end_if_due(self.session.reached, None)
        if ended is None:
            return False
        self.release()
        if not self.session.reached:  # the arm at rest to the trial's end (its time up)
            self.session.hold()
        self.message = ended
        return True

    @property
    def ticking(self) -> bool:
        """Return whether the console needs its ticks now.

        While the pointer holds the C-point, and while a trial runs (its time goes on).
        """
        return self._goal is not None or (self.trial is not None and not self.closed)

    def export_trial(self, file: object, extra: dict[str, object]) -> None:
        """Write a study trial's recording to ``file``, with the trial's fields ``extra``.

        A trial left before it ended is recorded to now, the arm at rest since its last move.
        """
        if not (self.run.over or self.session.reached):
            self.session.hold()
        self.session.export(file, extra=extra)

    def interface_closed(self) -> list:
        """Write the export set as the interface goes, once (`RecordingPolicy.at_close`).

        Returns the files written (certified again as they are).
        """
        if self._closed_down:
            return []
        self._closed_down = True
        files, self.message = self.recording.at_close(self.session)
        return files

    def _after(self, message: str) -> None:
        """Say ``message``, and save the recording when it is due (autosave)."""
        self.message = self.recording.after_change(self.session) or message

    # -- the view ---------------------------------------------------------------------------

    def view(self) -> View3D:
        """Return what to draw now (`Panes3D.view` at the arm's configuration)."""
        session = self.session
        waiting = (session.top_speed is not None
                   and session.samples[0][-1] > session.elapsed + MAX_LEAD_S)
        return self.panes3d.view(session.config, session.samples[1],
                                 lambda tool: tuple(self.status_fields(tool)), self.message,
                                 session.reached, self.run.instruction(session.reached, False),
                                 waiting)

    def status_fields(self, tool: np.ndarray) -> list[str]:
        """Return the status line's fields: time, length, refused moves, ``tool``, REACHED.

        ``tool``: the tool point now, (3,) metres.
        """
        s = self.session
        left = self.run.time_left
        fields = [f"time {s.elapsed:6.1f} s", *([] if left is None else
                                                 [f"left {max(left, 0.0):5.1f} s"]),
                  f"length {s.path_length:7.3f} rad",
                  f"refused {s.moves_refused}",
                  f"tool {tool[0]:+.3f} {tool[1]:+.3f} {tool[2]:+.3f} m"]
        if s.scene.dof >= 3:
            fields.append(f"{s.scene.steered[2]} {s.config[2]:.2f}")
        if s.reached:
            fields.append("REACHED")
        if self.message:
            fields.append(self.message)
        return fields
