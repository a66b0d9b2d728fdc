"""Steering by keys held down: which way the arm goes at the next update, and when.

The console's steering keys (`Console.key`, `Console.key_release`) press and release keys of
a `KeySteering`; at each tick it gives the direction of the keys held, at most `key_rate`
updates a second, a fresh press at once and a held key repeating after
`KEY_REPEAT_DELAY_S`, as a keyboard does. The direction is what
`OperatorSession.request_direction` takes: ``(right - left, up - down[, turn])``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..core.study_io import STEP_RULE

__all__ = ["ARROWS", "KEY_RATE_HZ", "KEY_REPEAT_DELAY_S", "TURN", "WASD", "KeySteering"]

#: Updates a second while a steering key is held; the console's ticks come at this rate.
KEY_RATE_HZ = STEP_RULE["key_rate"]
#: Seconds a steering key is held before it repeats, as a system's keyboard waits: a tap is
#: one step.
KEY_REPEAT_DELAY_S = 0.25
#: The arrow keys' directions: (right - left, up - down).
ARROWS = {"right": (1, 0), "left": (-1, 0), "up": (0, 1), "down": (0, -1)}
#: WASD's, when it steers.
WASD = {"d": (1, 0), "a": (-1, 0), "w": (0, 1), "s": (0, -1)}
#: Three links: theta3 down and up (or the tip's orientation, in tip mode).
TURN = {"[": (0, 0, -1), "]": (0, 0, 1)}


class KeySteering:
    """The steering keys held down, and when the next update is due.

    Parameters
    ----------
    clock : callable
        Seconds.
    key_rate : float
        Updates a second while a key is held.

    Examples
    --------
    >>> now = [0.0]
    >>> keys = KeySteering(lambda: now[0])
    >>> keys.press("right"); keys.direction(three=False, pressed=True).tolist()
    [1.0, 0.0]
    >>> now[0] = 0.1; keys.direction(three=False) is None  # not repeating yet
    True
    >>> now[0] = 0.3; keys.direction(three=False).tolist()
    [1.0, 0.0]
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic,
                 key_rate: float = KEY_RATE_HZ):
        self.clock = clock
        self.key_rate = key_rate
        #: The steering keys held down.
        self.held: set[str] = set()
        #: Whether WASD steers (then ``a`` and ``s`` are not assist and sketch).
        self.wasd = False
        self._moved_at = -float("inf")
        self._pressed_at = -float("inf")  # the last fresh press of a steering key

    def keys(self, three: bool) -> dict[str, tuple[int, ...]]:
        """Return the steering keys: key -> direction; ``three``: an arm of three or more."""
        return {**ARROWS, **(WASD if self.wasd else {}), **(TURN if three else {})}

    def press(self, key: str) -> None:
        """Hold ``key`` down, freshly pressed now."""
        self.held.add(key)
        self._pressed_at = self.clock()

    def release(self, key: str) -> None:
        """Let ``key`` go."""
        self.held.discard(key)

    def direction(self, three: bool, *, pressed: bool = False) -> np.ndarray | None:
        """Return the direction of the keys held if an update is due now, else None.

        A key just ``pressed`` always moves once: three quick presses are three updates, even
        when an interface hands them over in one burst. A key held repeats after
        `KEY_REPEAT_DELAY_S`, then at most `key_rate` a second (with a margin for a timer's
        jitter). Shape (2,) or (3,): the held keys' directions summed.
        """
        keys = self.keys(three)
        held = [keys[k] for k in self.held if k in keys]
        now = self.clock()
        if not held:
            return None
        if not pressed and (now - self._moved_at < 0.8 / self.key_rate
                            or now - self._pressed_at < KEY_REPEAT_DELAY_S):
            return None
        self._moved_at = now
        width = max(len(h) for h in held)
        return np.sum([np.pad(h, (0, width - len(h))) for h in held], axis=0).astype(float)
