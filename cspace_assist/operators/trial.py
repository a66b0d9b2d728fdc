"""A study trial as an interface runs it: its lock, its clock, and what the end of it says.

`TrialLock` locks a console to a trial's control modes, panes, time and step rule
(`Console(trial=...)`); `TrialRun` is the trial's clock on the console (when it began, the
time left, whether and when it ended); `ended_instruction` is the instruction once the trial
is over.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..core.study_io import PANES, STEP_RULE

__all__ = ["TRIAL_END_PAUSE_S", "TrialLock", "TrialRun", "ended_instruction"]

#: Seconds the end of a trial stays on screen ("reached", "time is up") before the next
#: begins; space, enter or q go on at once.
TRIAL_END_PAUSE_S = 3.0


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
        Seconds from when the task is shown (`Console.start`); the trial ends then.
    panes : tuple of str
        The panes shown (of `PANES`): a W-space trial shows no C-space at all.
    step, tip_step, key_rate : float
        The step rule (`cspace_assist.core.study_io.STEP_RULE`): radians an update, scene
        units an update in tip mode, updates a second. The console moves its session under
        it whoever drives it, the arm's top speed ``step * key_rate``.

    Examples
    --------
    >>> lock = TrialLock(("tip",), "Trial 3 of 8: tip mode", 120.0, ("wspace",))
    >>> lock.modes[0], lock.panes, lock.top_speed
    ('tip', ('wspace',), 0.4)
    """

    modes: tuple[str, ...]
    instruction: str
    time_limit_s: float
    panes: tuple[str, ...] = PANES
    step: float = STEP_RULE["step"]
    tip_step: float = STEP_RULE["tip_step"]
    key_rate: float = STEP_RULE["key_rate"]

    @property
    def top_speed(self) -> float:
        """Return the arm's top speed under the step rule, rad/s in the paper's metric."""
        return self.step * self.key_rate


def ended_instruction(lock: TrialLock, reached: bool, struck: bool) -> str:
    """Return the instruction of a trial that is over: how it ended and how it goes on.

    Examples
    --------
    >>> ended_instruction(TrialLock(("cspace",), "Trial 2 of 8: steer to T", 60.0), True, False)
    'Trial 2 of 8: REACHED. Space goes on (or wait 3 s)'
    """
    outcome = "REACHED" if reached else "STRUCK" if struck else "TIME IS UP"
    return (f"{lock.instruction.split(':')[0]}: {outcome}. Space goes on (or wait "
            f"{TRIAL_END_PAUSE_S:g} s)")


class TrialRun:
    """A trial's clock on a console: when the task was shown, the time left, the end.

    Without a lock (no trial) it never ends. Attributes: ``began`` (the clock's seconds when
    the task was shown), ``time_left`` (seconds at the last `end_if_due`, None without a
    trial), ``over`` and ``ended_at``.

    Examples
    --------
    >>> now = [0.0]
    >>> run = TrialRun(TrialLock(("cspace",), "Trial 1", 10.0), lambda: now[0])
    >>> now[0] = 4.0; run.end_if_due(reached=False, struck=None), run.time_left
    (None, 6.0)
    >>> now[0] = 10.0; run.end_if_due(reached=False, struck=None), run.over
    ('time is up', True)
    """

    def __init__(self, lock: TrialLock | None, clock: Callable[[], float]):
        self.lock, self.clock = lock, clock
        self.began = clock()
        self.time_left: float | None = None
        self.over = False
        self.ended_at = math.inf

    def end_if_due(self, reached: bool, struck: Any) -> str | None:
        """Return how the trial ended if it ends now (reached, time up, struck), or None."""
        if self.lock is None or self.over:
            return None
        self.time_left = self.lock.time_limit_s - (self.clock() - self.began)
        if not (reached or self.time_left <= 0 or struck is not None):
            return None
        self.over, self.ended_at = True, self.clock()
        return ("target reached: trial done" if reached else
                f"{struck.message}: trial over" if struck is not None else "time is up")

    @property
    def closing(self) -> bool:
        """Return whether the end has stayed on screen `TRIAL_END_PAUSE_S` seconds."""
        return self.over and self.clock() - self.ended_at >= TRIAL_END_PAUSE_S

    def instruction(self, reached: bool, struck: bool) -> str:
        """Return the trial's instruction, and once it ended how, and how it goes on."""
        if self.lock is None:
            return ""
        return ended_instruction(self.lock, reached, struck) if self.over else (
            self.lock.instruction)
