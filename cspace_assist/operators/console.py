"""The operator console: everything an interface decides that is not drawing, headless.

One console per interface session, over an `OperatorSession` (the rules of teleoperation).
An interface (the matplotlib figure; a notebook widget, a web page or a gamepad alike) turns
its events into the console's inputs and draws the console's `View`; the same decisions then
hold everywhere, for people and for the simulated participants, and are tested without a
window.

Inputs:

- pane events: `Console.press`, `Console.drag`, `Console.release` at a point on a pane
  (``"wspace"``: x, y in scene units; ``"cspace"``: the slice's two joints' angles in radians,
  theta1 and theta2 unless ``p`` chose another pair), and `Console.scroll` (over C-space, for
  three links or more: the joint after the slice's pair, a step a notch);
- keys: `Console.key` (with the pane and point under the pointer, for the keys that act
  there) and `Console.key_release`;
- the clock: `Console.tick`, at `Console.key_rate` while `View.ticking` (held steering keys,
  a sketch's offer played, a trial's countdown, a moving world: each tick moves it
  on, `OperatorSession.advance`, and a strike ends a trial);
- its primitives, which the keys and an interface's buttons call: `set_mode`, `use`,
  `set_target`, `edit`, `export`, `close`, `interface_closed`; the commands made of them
  (undo, reset, a random scene, a planner's path, the typed target, the toggles) are in
  `cspace_assist.operators.commands`.

State it owns: the tools (`cspace_assist.operators.tools`), the trial's lock and clock
(`TrialLock`, `TrialRun`), what is visible, the recording policy
(`cspace_assist.operators.recording`), the keys held (`KeySteering`), the planners' paths,
the messages (`MessageLine`) and the view's assembly (`ViewMaker`). Keys act through the key
registry (`cspace_assist.operators.keymap.press`).

A replay is not a console that steers: it is a `cspace_assist.operators.replay.ReplayConsole`,
which has no method that writes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..core.errors import CspaceAssistError
from ..core.study_io import PANES
from . import commands, keymap
from .environment import Edit
from .moves import Move
from .recording import RecordingPolicy
from .session import OperatorSession
from .slicing import Slice
from .status import status_fields
from .steering import KEY_RATE_HZ, KEY_REPEAT_DELAY_S, KeySteering
from .tools import TOOLS, Tool
from .trial import TRIAL_END_PAUSE_S, TrialLock, TrialRun
from .view import MessageLine, Overlay, View
from .viewing import ViewMaker

__all__ = ["KEY_RATE_HZ", "KEY_REPEAT_DELAY_S",
           "TRIAL_END_PAUSE_S", "Console", "TrialLock"]

_PANE_NAMES = {"wspace": "W-space", "cspace": "C-space"}


class Console:
    """The decisions of one interface session over ``session`` (see the module docstring).

    Parameters
    ----------
    session : OperatorSession
    trial : TrialLock, optional
        Locks the console to a study trial's modes, panes and time; the session starts in
        the trial's first mode.
    clock : callable, optional
        Seconds, for the trial's time, the messages' hold and the key rate
        (`time.monotonic`).
    recording : RecordingPolicy, optional
        Where the recording goes (`export`) and when it is saved; nothing is written
        unasked by default.
    panes : tuple of str, optional
        The panes shown outside a trial (of `PANES`, all by default); a trial shows its
        lock's.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> console = Console(OperatorSession(load_scene("open")),
    ...                   trial=TrialLock(("joint", "tip"), "Trial 1", 60.0, ("wspace",)))
    >>> console.press("cspace", np.zeros(2))
    >>> console.view().message
    'C-space is not shown in this trial: steer the arm in W-space'
    >>> console.key("c")
    >>> console.message
    'this trial allows joint and tip modes only'
    """

    def __init__(self, session: OperatorSession, *, trial: TrialLock | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 recording: RecordingPolicy | None = None, panes: tuple[str, ...] = PANES):
        unknown = set(panes) - set(PANES)
        if unknown:
            raise ValueError(f"not a pane: {sorted(unknown)} (the panes are {', '.join(PANES)})")
        self.session = session
        self.trial = trial
        self._panes_shown = tuple(panes)
        self.clock = clock
        self.recording = recording or RecordingPolicy()
        self._closed_down = False  # whether `interface_closed` ran
        #: Whether the last input's update waits for the arm (`View.waiting`).
        self.waiting = False
        #: The status line's message, which stays a while (`MessageLine`).
        self.line = MessageLine(clock)
        #: The trial's clock: when the task was shown, the time left, the end (`TrialRun`).
        self.run = TrialRun(trial, clock)
        #: Whether the interface was asked to close.
        self.closed = False
        self.tools: dict[str, Tool] = {name: tool(self) for name, tool in TOOLS.items()}
        self.tool: Tool = self.tools["steer"]
        #: The steering keys held down (`KeySteering`: their rate is the ticks').
        self.steering = KeySteering(clock)
        self.random_seed = 0
        self.overlays: list[Overlay] = []
        self.target_text = ""
        #: The C-space pane's slice: three links or more cycle its pair of joints.
        self.slice = Slice(session.scene.arm.dof)
        #: Among moving obstacles, whether the C-space pane shows the warning shade.
        self.shade = True
        #: The view's assembly, and what changed for each of its readers.
        self.viewing = ViewMaker()
        if trial is not None:  # the trial's step rule, whoever drives the console
            session.set_mode(trial.modes[0])
            session.step, session.tip_step = trial.step, trial.tip_step
            session.top_speed = trial.top_speed
            self.key_rate = trial.key_rate

    def start(self) -> None:
        """Start the clocks now: the task is shown (an interface calls it at its first frame).

        The trial's time and the recording's (a moving world's too) count from now, so that
        the time to complete a task includes the time to think before the first move. Only
        before the first move. Outside a trial a moving world waits, paused, for space: its
        first frame on screen is its time 0.
        """
        if self.session.sample_count == 1:
            self.run.began = self.clock()
            self.session.start_clock()
            self.viewing.mark("status")
            if self.trial is None and self.session.scene.moving:  # the person starts it
                self.session.world_clock.pause(True)
                self.say("the world waits for you: space starts it")

    # -- what is allowed and shown ----------------------------------------------------------

    @property
    def shown(self) -> tuple[int, int]:
        """Return the joints the C-space slice shows (0-based; `Slice.shown`)."""
        return self.slice.shown

    @property
    def turned(self) -> int | None:
        """Return the joint the wheel and ``[`` ``]`` turn, or None (`Slice.turned`)."""
        return self.slice.turned

    def in_slice(self, points: np.ndarray) -> np.ndarray:
        """Return points of the slice, (2,) or (K, 2) radians, as configurations (n,) or (K, n).

        The slice's joints take the points' angles, the others the arm's present ones.
        """
        return self.slice.configurations(points, self.session.config)

    def cycle_slice(self) -> None:
        """Show the next pair of joints in the C-space slice: (1, 2), (2, 3), ..., (n, 1).

        The wheel and ``[`` ``]`` then turn the joint after the pair; the other joints keep
        their angles (the slice goes through the arm's configuration).
        """
        if not self.slice.next():
            self.say("two links: the C-space pane shows all of C-space")
            return
        self.changed("scene")
        self.say(f"the slice shows θ{self.shown[0] + 1} and θ{self.shown[1] + 1}; the wheel "
                 f"turns θ{self.turned + 1}")

    def allows(self, mode: str) -> bool:
        """Return whether the control ``mode`` may be used now; if not, say why."""
        if self.trial is None or mode in self.trial.modes:
            return True
        modes = self.trial.modes
        self.say(f"this trial allows {' and '.join(modes)} mode{'s' if len(modes) > 1 else ''}"
                 " only")
        return False

    def shows(self, pane: str) -> bool:
        """Return whether the pane (of `PANES`) is shown.

        The overview is of a C-space of three or more joints, beside its slice: never for two.
        """
        if pane == "overview" and (self.session.scene.arm.dof < 3 or not self.shows("cspace")):
            return False
        return pane in (self._panes_shown if self.trial is None else self.trial.panes)

    def in_trial(self, what: str = "not during a trial") -> bool:
        """Return whether a trial runs; if so, say that ``what`` is not for it."""
        if self.trial is None:
            return False
        self.say(what)
        return True

    # -- messages and changes ---------------------------------------------------------------

    def say(self, message: str) -> None:
        """Put ``message`` in the status line, keeping the one there if it is too young.

        An empty message clears the line only after `MESSAGE_HOLD_S` seconds (`MessageLine`).
        """
        self.line.say(message)

    @property
    def message(self) -> str:
        """Return the status line's message."""
        return self.line.text

    def changed(self, *what: str) -> None:
        """Note what changed for the next view (of `CHANGES`); the tools call it."""
        self.viewing.mark(*what)

    def add_overlay(self, kind: str, label: str, path: np.ndarray,
                    colour: str | None = None) -> None:
        """Show a path (K, n) over the panes; see `Overlay`."""
        self.overlays.append(Overlay(kind, label, np.asarray(path, dtype=float), colour))
        self.viewing.mark("overlays")

    def clear_overlays(self, *kinds: str) -> None:
        """Stop showing the overlays of these kinds."""
        kept = [o for o in self.overlays if o.kind not in kinds]
        if len(kept) != len(self.overlays):
            self.overlays = kept
            self.viewing.mark("overlays")

    # -- pane events ------------------------------------------------------------------------

    def takes_input(self) -> bool:
        """Return whether an input may act: not after the trial, nor once closed."""
        return not (self.run.over or self.closed)

    def press(self, pane: str, point: np.ndarray, *, button: int = 1,
              shift: bool = False) -> Move | None:
        """Take a press of ``button`` at ``point`` on ``pane`` (see `Tool.press`).

        A press stops a played offer and does nothing else; one on a hidden pane says why.
        Returns the last update made, if any.
        """
        if not self.takes_input() or self.tool.interrupt():
            return self.after(None)
        if not self.shows(pane):
            self.say(f"{_PANE_NAMES.get(pane, pane)} is not shown in this trial: steer the "
                     "arm in W-space")
            return self.after(None)
        if shift and self.in_trial():
            return self.after(None)
        return self.after(self.tool.press(pane, np.asarray(point, dtype=float), button, shift))

    def drag(self, pane: str, point: np.ndarray, *, shift: bool = False) -> Move | None:
        """Take a pointer motion with a button down; return the last update made, if any.

        ``shift`` held during a tip drag of a three-link arm turns the tip's orientation.
        """
        if not self.takes_input():
            return None
        return self.after(self.tool.drag(pane, np.asarray(point, dtype=float), shift))

    def scroll(self, pane: str, notches: int) -> Move | None:
        """Take a turn of the wheel over ``pane`` (`commands.turn_wheel`); return its update."""
        if not self.takes_input() or self.tool.interrupt():
            return None
        return self.after(commands.turn_wheel(self, pane, notches))

    def release(self, pane: str | None = None) -> None:
        """Take the release of the button on ``pane``, or off every pane (None)."""
        self.tool.release(pane)
        self.after(None)

    def after(self, move: Move | None) -> Move | None:
        """Save the recording if it is due (the recording policy); return ``move``.

        Notes whether ``move`` (an input's last update) waits for the arm (`View.waiting`).
        """
        self.waiting = move is not None and move.waited
        failed = self.recording.after_change(self.session)
        if failed:
            self.say(failed)
        return move

    # -- keys -------------------------------------------------------------------------------

    @property
    def key_rate(self) -> float:
        """Return the updates a second while a steering key is held, and the ticks' rate."""
        return self.steering.key_rate

    @key_rate.setter
    def key_rate(self, rate: float) -> None:
        self.steering.key_rate = rate

    def key(self, key: str, pane: str | None = None, point: np.ndarray | None = None, *,
            repeat: bool = False) -> None:
        """Take a key press: its action in the key registry (`keymap.press`).

        ``pane`` and ``point`` are under the pointer, for the keys that act there (``x``);
        ``repeat``: the key's autorepeat while it is held down (an interface that can tell).
        """
        keymap.press(self, keymap.KeyPress(key, pane, point), repeat=repeat)

    def steer_key(self, key: str) -> None:
        """Take a fresh press of a steering key: one update now, more while it is held."""
        self.steering.press(key)
        self._steer_by_keys(pressed=True)

    def key_release(self, key: str) -> None:
        """Stop steering with a key when it is let go."""
        self.steering.release(key)

    def _steer_by_keys(self, *, pressed: bool = False) -> None:
        """Make one update in the direction of the keys held, when one is due (`KeySteering`)."""
        due = self.steering.direction(self.session.scene.arm.dof >= 3, pressed=pressed)
        if due is not None:
            direction, share = due
            self.say(self.session.request_direction(direction, self.slice.steered,
                                                    share).message)

    def stick(self, axes: np.ndarray) -> None:
        """Take an analog stick's deflection: (2,) or (3,), across, up, turn, in [-1, 1].

        The arm goes that way while it is deflected, at the key rate, a share of a step as
        large as the deflection beyond the dead zone (`KeySteering.set_stick`): its speed
        proportional to it, up to the top speed. A centred stick stops it.
        """
        if not self.takes_input():
            return
        self.steering.set_stick(axes)

    # -- the clock --------------------------------------------------------------------------

    def tick(self) -> bool:
        """Advance the console's clock: the trial's, a held key's, a played offer's.

        Among moving obstacles the world moves on (`OperatorSession.advance`): a strike is
        said, and ends a trial as struck. The trial ends when the target is reached, the time
        is up or the arm was struck, saying which (the instruction too); the end stays on
        screen `TRIAL_END_PAUSE_S` seconds, or until space, enter or q, and then the interface
        is asked to close. Returns whether the trial ended now.
        """
        if not self.run.over:
            struck = self.session.advance()
            if struck is not None and self.message != struck.message:
                self.say(struck.message)
                self.steering.stop()
            elif self.session.evade_if_threatened() is not None:
                self.say("evade: the computer moved the arm out of the way")
            self._steer_by_keys()
            self.tool.tick()
            self.after(None)
        if self.run.closing and not self.closed:
            self.close()
        session = self.session
        ended = self.run.end_if_due(session.reached, session.struck)
        if ended is None:
            return False
        self.steering.stop()
        if not session.reached:  # the arm at rest to the trial's end (its time up)
            session.hold()
        self.say(ended)
        self.viewing.mark("scene")  # the instruction says how it ended
        return True

    # -- commands ---------------------------------------------------------------------------

    def use(self, name: str, *, announce: bool = True) -> None:
        """Switch to the tool ``name`` (of `TOOLS`), leaving the one in use.

        In a trial only steering is allowed. ``announce`` says so in the status line.
        """
        if name != "steer" and self.in_trial():
            return
        self.tool.leave()
        self.tool = self.tools[name]
        if announce:
            self.say(f"{name} tool")

    def set_mode(self, mode: str) -> None:
        """Choose the control mode; a tool in use is left."""
        if not self.allows(mode):
            return
        self.session.set_mode(mode)
        self.tool.leave()
        self.tool = self.tools["steer"]
        self.say(f"{mode} mode")

    def set_target(self, point: np.ndarray, phi: float | None = None) -> None:
        """Make the endpoint position ``point`` the target (the session refuses a collision).

        ``phi``: the tip's orientation for three links or more (the present one by default).
        """
        if self.in_trial() or not self.takes_input():
            return
        try:
            self.session.set_target_xy(point, phi=phi)
        except CspaceAssistError as exc:
            self.say(str(exc))
            return
        self.target_text = f"{point[0]:.3g}, {point[1]:.3g}" + (
            f", {phi:.3g}" if phi is not None else "")
        self.clear_overlays("planner")  # they went to the old target
        self.changed("scene")
        self.say("target set")

    def edit(self, change: Callable[[OperatorSession], Edit]) -> bool:
        """Make an edit of the environment through the session; say what it did.

        An accepted edit takes the planners' paths away (they were planned among the old
        obstacles).
        """
        if self.in_trial():
            return False
        done = change(self.session)
        if done.accepted:
            self.clear_overlays("planner")
            self.changed("scene")
        self.say(done.message)
        return done.accepted

    def export(self) -> list:
        """Write the export set (the recording policy's); return the paths written."""
        files, message = self.recording.export(self.session)
        self.say(message)
        return files

    def export_trial(self, file: Any, extra: dict[str, object]) -> None:
        """Write a study trial's recording to ``file``, with the trial's fields ``extra``.

        A trial left before it ended (the window closed, a simulated participant giving up)
        is recorded to now, the arm at rest since its last move.
        """
        if not (self.run.over or self.session.reached):
            self.session.hold()
        self.session.export(file, extra=extra)

    def close(self) -> None:
        """Ask the interface to close."""
        self.closed = True
        self.steering.stop()
        self.tool.interrupt()
        self.viewing.mark("closed")

    def interface_closed(self) -> list:
        """Close as the interface went (its window closed, its page left); return the files.

        The recording policy writes what it writes then (`RecordingPolicy.at_close`), once:
        an interface that says so again writes nothing more.
        """
        if self._closed_down:
            return []
        self._closed_down = True
        if not self.closed:
            self.close()
        files, message = self.recording.at_close(self.session)
        if message:
            self.say(message)
        return files

    # -- the view ---------------------------------------------------------------------------

    def status_fields(self) -> list[str]:
        """Return the status line's fields (`status.status_fields`)."""
        return status_fields(self.session, self.shown, in_trial=self.trial is not None,
                             time_left=self.run.time_left, message=self.message)

    @property
    def ticking(self) -> bool:
        """Return whether the console needs its ticks now."""
        return not self.closed and (self.steering.active or self.tool.busy or
                                    self.trial is not None or
                                    (self.session.scene.moving and not self.run.over))

    @property
    def instruction(self) -> str:
        """Return the trial's instruction, and once it ended how (`TrialRun.instruction`)."""
        return self.run.instruction(self.session.reached, self.session.struck is not None)

    def theta(self) -> np.ndarray:
        """Return the configurations shown, (N, n): the recording so far."""
        return self.session.samples[1]

    def view(self, since: int | None = None) -> View:
        """Return what to draw, and what changed since the reader's last view (`ViewMaker`).

        ``since``: the reader's token, `View.token` of its last view (0 for a new reader);
        None is the console's own reader's.
        """
        return self.viewing.view(self, since)
