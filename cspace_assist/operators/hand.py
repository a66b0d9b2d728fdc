"""The simulated person at the console: a clock, a hand on its inputs, eyes on its view.

The pieces every simulated participant (`cspace_assist.operators.simulated`) is made of: a
`SimulatedClock` that the simulation advances, a `Hand` that presses, drags, scrolls and types
on a console and reads its `View` (nothing else of it), and a `Pointer` that runs along a way
at a person's speed with a person's imprecision.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.scene import Scene
from ..core.study_io import PANES
from ..core.torus import TWO_PI, short_difference, wrap
from .console import Console, TrialLock
from .session import OperatorSession
from .view import View

__all__ = ["CSPACE_GRIP", "Hand", "Pointer", "SimulatedClock", "cells_at", "new_console",
           "next_update", "point_at", "refused_cell", "step_rule_params", "wheel_toward"]


class SimulatedClock:
    """A clock that the simulation advances by hand: ``now`` seconds.

    Examples
    --------
    >>> clock = SimulatedClock()
    >>> clock.now += 0.05
    >>> clock()
    0.05
    """

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        """Return ``now``."""
        return self.now


class Hand:
    """The simulated person at the console: their hand on its inputs, their eyes on its view.

    A grip is (pane, button, joint): what the hand holds. Taking another grip lets the one
    held go and presses again where the new one begins, as a person does. What they see is
    the console's `View` (`seen`), read afresh after each input and each tick: a simulated
    participant reads nothing else of the console, only what its condition shows.
    """

    def __init__(self, console: Console, scene: Scene, p: dict[str, float]):
        self.console = console
        #: The arm they steer, and their steps: radians an update, and scene units in tip mode.
        self.arm = scene.arm
        self.step, self.tip_step = p["step"], p.get("tip_step", p["step"])
        self.grip: tuple[str, int, int] | None = None
        self._seen: tuple[float, View] | None = None  # (clock, view) since the last input

    def seen(self) -> View:
        """Return the console's view now, as this participant's interface reads it."""
        now = self.console.clock()
        if self._seen is None or self._seen[0] != now:
            self._seen = (now, self.console.view(since=0))
        return self._seen[1]

    @property
    def q(self) -> np.ndarray:
        """Return the arm's configuration as the view shows it, (n,) radians."""
        return self.seen().theta[-1]

    def going(self) -> bool:
        """Return whether the run goes on: not reached, not over, not struck (as shown)."""
        view = self.seen()
        return not (view.reached or view.over or view.struck)

    def drag(self, grip: tuple[str, int, int], press_at: np.ndarray,
             point: np.ndarray) -> bool:
        """Hold ``grip`` (pressed at ``press_at``), drag to ``point``; return if the arm moved.

        An arm that waits for itself (a top speed) follows on: that counts as moving, not as a
        refusal. Told by the view alone (`View.waiting`), as a page is.
        """
        console = self.console
        if self.grip != grip:
            self.let_go()
            console.press(grip[0], press_at, button=grip[1])
            self.grip = grip
        return self._moved(lambda: console.drag(grip[0], point))

    def scroll(self, notches: int) -> bool:
        """Turn the wheel over C-space by ``notches``; return whether the arm turned or waited."""
        return self._moved(lambda: self.console.scroll("cspace", notches))

    def _moved(self, act: Callable[[], object]) -> bool:
        """Make the input ``act``; return whether the view shows the arm moved or following on.

        The input's own result is not read: a page never gets it.
        """
        before = len(self.seen().theta)
        act()
        self._seen = None
        after = self.seen()
        return len(after.theta) != before or after.waiting

    def key(self, key: str) -> None:
        """Let go, and press ``key``."""
        self.let_go()
        self.console.key(key)
        self._seen = None

    def let_go(self) -> None:
        """Release the button held, if any."""
        if self.grip is not None:
            self.console.release(self.grip[0])
            self.grip = None
            self._seen = None


def step_rule_params(defaults: dict[str, float], params: dict[str, float],
            trial: TrialLock | None) -> dict[str, float]:
    """Return an operator's parameters: the defaults, the caller's, and a trial's step rule.

    Under a study trial's lock the simulated participant moves as a person does: at the
    lock's step, tip step and key rate (`TrialLock`), whatever else was asked.
    """
    p = {**defaults, **params}
    if trial is not None:
        p.update(step=trial.step, rate=trial.key_rate)
        if "tip_step" in p:
            p["tip_step"] = trial.tip_step
    return p


def next_update(console: Console, dt: float, max_time: float) -> bool:
    """Advance the simulated clock ``dt`` s and tick the console; False once past ``max_time``.

    The clock counts updates (``k * dt``), so that a sum of ``dt`` never overshoots it.
    """
    clock = console.clock
    updates = round(clock.now / dt) + 1
    if updates * dt > max_time + 1e-9:
        return False
    clock.now = updates * dt
    console.tick()
    return True


def new_console(scene: Scene, trial: TrialLock | None, panes: tuple[str, ...] = PANES,
             **session: object) -> Console:
    """Return a console over a new session of ``scene`` on a `SimulatedClock`.

    ``panes``: those shown outside a trial (a trial shows its lock's).
    """
    clock = SimulatedClock()
    return Console(OperatorSession(scene, clock=clock, **session), trial=trial, clock=clock,
                   panes=panes)


def cells_at(angles: np.ndarray | float, resolution: int) -> np.ndarray:
    """Return the cells (int, the shape of ``angles``) that hold these angles (radians)."""
    return np.floor(wrap(np.asarray(angles, dtype=float)) / (TWO_PI / resolution)).astype(
        int) % resolution


def refused_cell(q: np.ndarray, toward: np.ndarray, resolution: int) -> tuple[int, ...]:
    """Return the cell the arm at ``q`` was refused entering, heading for ``toward`` (n,).

    The cell one cell's width on from ``q`` along the way to ``toward`` (its largest joint
    change a cell): a step of the arm may be shorter than a cell.
    """
    d = short_difference(q, toward)
    size = float(np.abs(d).max())
    ahead = q if size == 0.0 else q + d / size * (TWO_PI / resolution)
    return tuple(int(c) for c in cells_at(ahead, resolution))


class Pointer:
    """Where the simulated person's pointer is along a way: ``speed`` rad/s, with a wobble.

    The pointer runs along the way (K, n) by arc length, plus a smooth random error of about
    ``wobble`` rad in the (theta1, theta2) the hand drags (none once it has reached the way's
    end); theta3 (three links) is the wheel's, turned a notch at a time, without wobble.
    """

    def __init__(self, way: np.ndarray, rng: np.random.Generator, p: dict[str, float]):
        self.way, self.rng, self.p = way, rng, p
        self.arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(way, axis=0),
                                                                   axis=1))])
        self.progress, self.error = 0.0, np.zeros(way.shape[1])
        self._wobbles = np.arange(way.shape[1]) < 2
        self.point = way[0]

    @property
    def at(self) -> float:
        """Return how far along the way the pointer is, radians of arc."""
        return min(self.progress, float(self.arc[-1]))

    @property
    def at_end(self) -> bool:
        """Return whether the pointer has reached the way's end."""
        return self.progress >= self.arc[-1]

    def advance(self, dt: float) -> np.ndarray:
        """Move on by ``dt`` seconds; return the pointer, shape (n,), radians (unwrapped)."""
        self.progress += self.p["speed"] * dt
        at = self.at
        here = np.array([np.interp(at, self.arc, self.way[:, k])
                         for k in range(self.way.shape[1])])
        self.error = 0.9 * self.error + self._wobbles * self.rng.normal(
            0.0, self.p["wobble"] * np.sqrt(1 - 0.9**2), len(here))
        self.point = here + self.error * (not self.at_end)
        return self.point

    def ahead(self) -> np.ndarray:
        """Return the way from the pointer's place on it to its end, shape (K', n)."""
        here = [np.array([np.interp(self.at, self.arc, self.way[:, k])
                          for k in range(self.way.shape[1])])]
        return np.array(here + list(self.way[self.arc > self.at]))


CSPACE_GRIP = ("cspace", 1, 0)


def point_at(hand: Hand, pointer: np.ndarray, step: float) -> bool:
    """Drag the C-point toward ``pointer`` (n,); return whether it moved.

    The slice's angles by the drag; theta3 (three links) by the wheel, a notch (``step``
    rad) when it is half a step away or more.
    """
    moved = hand.drag(CSPACE_GRIP, wrap(hand.q[:2]), wrap(pointer[:2]))
    if len(pointer) > 2:
        moved |= wheel_toward(hand, float(pointer[2]), step)
    return moved


def wheel_toward(hand: Hand, theta3: float, step: float) -> bool:
    """Turn the wheel a notch toward ``theta3`` (the short way) if it is half a step away."""
    gap = float(short_difference(hand.q[2], theta3))
    if abs(gap) < step / 2:
        return False
    return hand.scroll(int(np.sign(gap)))
