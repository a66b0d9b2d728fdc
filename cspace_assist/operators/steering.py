"""Steering by keys held down or a stick: which way the arm goes at the next update, and when.

One steering input for the keyboard and a gamepad. The console's steering keys
(`Console.key`, `Console.key_release`) press and release keys of a `KeySteering`, and an
analog stick (`Console.stick`: a gamepad's, through a web page) sets its deflection; at each
tick it gives the direction of the keys held, or else of the stick, at most `key_rate`
updates a second, a fresh key press at once and a held key repeating after
`KEY_REPEAT_DELAY_S`, as a keyboard does. The direction is what
`OperatorSession.request_direction` takes: ``(right - left, up - down[, turn])``, with the
share of a step: a key's is a whole step, a stick's its deflection beyond the dead zone
(`STICK_DEAD_ZONE`), so the arm's speed is proportional to it up to the top speed.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..core.study_io import STEP_RULE

__all__ = ["ARROWS", "KEY_RATE_HZ", "KEY_REPEAT_DELAY_S", "STICK_DEAD_ZONE", "TURN", "WASD",
           "KeySteering"]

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
#: A stick's deflection below this (of 1) is none: a stick at rest is never quite centred.
STICK_DEAD_ZONE = 0.15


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
    >>> keys.press("right"); keys.direction(three=False, pressed=True)[0].tolist()
    [1.0, 0.0]
    >>> now[0] = 0.1; keys.direction(three=False) is None  # not repeating yet
    True
    >>> now[0] = 0.3; keys.direction(three=False)[0].tolist()
    [1.0, 0.0]
    >>> keys.release("right"); keys.set_stick([0.0, 0.575]); now[0] = 0.4
    >>> direction, share = keys.direction(three=False); direction.round(3).tolist(), round(share, 3)
    ([0.0, 0.5], 0.5)
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic,
                 key_rate: float = KEY_RATE_HZ):
        self.clock = clock
        self.key_rate = key_rate
        #: The steering keys held down.
        self.held: set[str] = set()
        #: Whether WASD steers (then ``a`` and ``s`` are not assist and sketch).
        self.wasd = False
        #: The stick's deflection beyond the dead zone, (3,): across, up, turn, each in
        #: [-1, 1].
        self.stick = np.zeros(3)
        self._moved_at = -float("inf")
        self._pressed_at = -float("inf")  # the last fresh press of a steering key

    @property
    def active(self) -> bool:
        """Return whether a key is held or the stick deflected (the console ticks then)."""
        return bool(self.held) or bool(self.stick.any())

    def stop(self) -> None:
        """Let every key go and centre the stick."""
        self.held.clear()
        self.stick = np.zeros(3)

    def set_stick(self, axes: np.ndarray) -> None:
        """Set the stick's deflection: ``axes`` (2,) or (3,), across, up and turn, in [-1, 1].

        Each axis's deflection below `STICK_DEAD_ZONE` is none; beyond it, it is rescaled to
        reach 1 at full deflection.
        """
        a = np.clip(np.asarray(axes, dtype=float), -1.0, 1.0)
        live = np.abs(a) > STICK_DEAD_ZONE
        scaled = np.where(live, np.sign(a) * (np.abs(a) - STICK_DEAD_ZONE)
                          / (1.0 - STICK_DEAD_ZONE), 0.0)
        self.stick = np.pad(scaled, (0, 3 - len(scaled)))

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

    def direction(self, three: bool, *, pressed: bool = False
                  ) -> tuple[np.ndarray, float] | None:
        """Return the direction and the share of a step if an update is due now, else None.

        The keys held first: a key just ``pressed`` always moves once (three quick presses
        are three updates, even when an interface hands them over in one burst); a key held
        repeats after `KEY_REPEAT_DELAY_S`, then at most `key_rate` a second (with a margin
        for a timer's jitter); their directions summed, (2,) or (3,), a whole step. Else the
        stick, at most `key_rate` a second: its deflection, (3,) (turn only with ``three``),
        and its size (at most 1) as the share of a step.
        """
        keys = self.keys(three)
        held = [keys[k] for k in self.held if k in keys]
        now = self.clock()
        stick = self.stick if three else np.append(self.stick[:2], 0.0)
        if not held and not stick.any():
            return None
        repeating = now - self._pressed_at >= KEY_REPEAT_DELAY_S
        if not pressed and (now - self._moved_at < 0.8 / self.key_rate
                            or (held and not repeating)):
            return None
        self._moved_at = now
        if held:
            width = max(len(h) for h in held)
            return np.sum([np.pad(h, (0, width - len(h))) for h in held],
                          axis=0).astype(float), 1.0
        share = float(np.linalg.norm(stick[:2])) if stick[:2].any() else abs(float(stick[2]))
        return (stick if three else stick[:2]), min(1.0, share)
