"""The operator console: what an interface decides that is not drawing, headless.

One console per interface session, over an `OperatorSession` (the rules of teleoperation). This
first part owns a study trial's lock and clock, what is visible, and the messages; an interface
(the matplotlib figure today; a notebook widget, a web page or a gamepad alike) asks it and
draws what it says, so the same decisions hold everywhere and are tested without a window.

- A trial (`TrialLock`) allows its condition's control modes only and shows its panes only;
  `Console.allows` answers a mode and says why not, `Console.shows` a pane.
- The trial's clock: `Console.tick` ends the trial when the target is reached or the time is
  up (`Console.over`), and keeps the time left, shown as its own field of the status line.
- Messages: `Console.say`; a message stays at least `MESSAGE_HOLD_S` seconds (an empty one,
  an accepted move, does not wipe it sooner; another message replaces it at once).
- `Console.status_fields`: the status line, field by field.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from ..core.study_io import PANES
from .session import OperatorSession

__all__ = ["MESSAGE_HOLD_S", "Console", "TrialLock"]

#: Seconds a message stays before an empty one may clear it.
MESSAGE_HOLD_S = 3.0


@dataclass(frozen=True)
class TrialLock:
    """A study trial as an interface runs it.

    Parameters
    ----------
    modes : tuple of str
        The control modes the trial allows (of "cspace", "joint", "tip"); the first is the
        one it starts in.
    instruction : str
        Shown above the panes (the trial's number and what to do).
    time_limit_s : float
        Seconds from the console's start; the trial ends then.
    panes : tuple of str
        The panes shown (of `PANES`): a W-space trial shows no C-space at all.
    """

    modes: tuple[str, ...]
    instruction: str
    time_limit_s: float
    panes: tuple[str, ...] = PANES


class Console:
    """The decisions of one interface session over ``session`` (see the module docstring).

    Parameters
    ----------
    session : OperatorSession
    trial : TrialLock, optional
        Locks the session to a study trial's modes, panes and time; the session starts in
        the trial's first mode.
    clock : callable, optional
        Seconds, for the trial's time and the messages' hold (`time.monotonic`).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> console = Console(OperatorSession(load_scene("open")),
    ...                   trial=TrialLock(("joint", "tip"), "Trial 1", 60.0, ("wspace",)))
    >>> console.allows("cspace"), console.shows("cspace"), console.message
    (False, False, 'this trial allows joint and tip modes only')
    """

    def __init__(self, session: OperatorSession, *, trial: TrialLock | None = None,
                 clock: Callable[[], float] = time.monotonic):
        self.session = session
        self.trial = trial
        self.clock = clock
        self.message = ""
        self._message_at = -float("inf")
        #: Whether the trial has ended (reached, or out of time).
        self.over = False
        #: The trial's seconds left at the last tick (None without a trial).
        self.time_left: float | None = None
        self.began = clock()
        if trial is not None:
            session.set_mode(trial.modes[0])

    def say(self, message: str) -> None:
        """Put ``message`` in the status line, keeping the one there if it is too young.

        An empty message clears the line only after `MESSAGE_HOLD_S` seconds.
        """
        now = self.clock()
        if message or now - self._message_at >= MESSAGE_HOLD_S:
            if message != self.message:
                self._message_at = now
            self.message = message

    def allows(self, mode: str) -> bool:
        """Return whether the control ``mode`` may be used now; if not, say why."""
        if self.trial is None or mode in self.trial.modes:
            return True
        modes = self.trial.modes
        self.say(f"this trial allows {' and '.join(modes)} mode{'s' if len(modes) > 1 else ''}"
                 " only")
        return False

    def shows(self, pane: str) -> bool:
        """Return whether the pane (of `PANES`) is shown."""
        return self.trial is None or pane in self.trial.panes

    def tick(self) -> bool:
        """Advance the trial's clock; return whether the trial ended now.

        It ends when the target is reached or the time is up, saying which.
        """
        if self.trial is None or self.over:
            return False
        self.time_left = self.trial.time_limit_s - (self.clock() - self.began)
        if not (self.session.reached or self.time_left <= 0):
            return False
        self.over = True
        self.say("target reached: trial done" if self.session.reached else "time is up")
        return True

    def status_fields(self, known_fraction: float | None = None) -> list[str]:
        """Return the status line's fields: mode, time, length, refused moves, and the rest.

        ``known_fraction`` is shown when given (incomplete information); then the trial's
        time left, REACHED, and the message.
        """
        s = self.session
        fields = [f"mode {s.mode}" + (" +assist" if s.assist else ""),
                  f"time {s.elapsed:6.1f} s", f"length {s.path_length:7.3f} rad",
                  f"refused {s.moves_refused}"]
        if known_fraction is not None:
            fields.append(f"known {100 * known_fraction:4.1f}%")
        if self.time_left is not None:
            fields.append(f"{max(self.time_left, 0.0):.0f} s left")
        if s.reached:
            fields.append("REACHED")
        if self.message:
            fields.append(self.message)
        return fields
