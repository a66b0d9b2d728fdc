"""The world's clock among moving obstacles, and what it tells the operator of them.

A `WorldClock` keeps the world's time: it runs from when the task is shown (`start`), stops
while paused (`pause`) and may be held at any time (`show_at`: a replay shows the world
then). The console owns it and the session asks it for the time (`OperatorSession.elapsed`):
the session keeps the rules of motion (every move certified over its times, the arm at rest
certified as the world goes on: `rest_or_strike`). `WarningShade` gives the cells an obstacle
may block within the warning horizon, and `threat_at` which obstacle will strike an arm
standing still.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from ..core.cspace_map import occupied_by
from ..core.scene import Scene
from ..core.spacetime import first_contact

__all__ = ["WARNING_HORIZON_S", "WARNING_REFRESH_S", "WARNING_SAMPLES", "Strike", "Threat",
           "WarningShade", "WorldClock", "rest_or_strike", "threat_at"]

#: Seconds ahead that an obstacle about to strike the arm is warned of, and shaded.
WARNING_HORIZON_S = 1.0
#: Instants of the warning horizon at which a moving obstacle's places are swept.
WARNING_SAMPLES = 11
#: Seconds a warning shade is kept (it is swept this much beyond the horizon).
WARNING_REFRESH_S = 0.25


@dataclass(frozen=True)
class Strike:
    """A moving obstacle struck the arm: at time ``t`` (s), obstacle ``obstacle`` (its name)."""

    t: float
    obstacle: int
    name: str

    @property
    def message(self) -> str:
        """Return what the operator is told."""
        return f"struck by {self.name} at {self.t:.2f} s"


@dataclass(frozen=True)
class Threat:
    """A moving obstacle will strike the arm where it stands in ``seconds`` (its name)."""

    seconds: float
    obstacle: int
    name: str

    @property
    def message(self) -> str:
        """Return the warning the operator is shown."""
        return f"{self.name} strikes in {self.seconds:.1f} s"


class WorldClock:
    """The world's time, seconds from when the task was shown; it may pause and be held.

    Parameters
    ----------
    clock : callable
        Returns seconds (`time.monotonic`; a simulation's own clock).

    Examples
    --------
    >>> now = [10.0]
    >>> world = WorldClock(lambda: now[0])
    >>> now[0] = 12.5; world.now
    2.5
    >>> world.pause(True); now[0] = 20.0; world.now, world.paused
    (2.5, True)
    >>> world.pause(False); now[0] = 21.0; world.now
    3.5
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic):
        self.clock = clock
        self.restart()

    def restart(self) -> None:
        """Make now time 0, running."""
        self._began = self.clock()
        self._paused_at: float | None = None

    @property
    def now(self) -> float:
        """Return the world's time, seconds."""
        return (self._paused_at if self._paused_at is not None else self.clock()) - self._began

    @property
    def paused(self) -> bool:
        """Return whether the world's time stands still."""
        return self._paused_at is not None

    def pause(self, paused: bool) -> None:
        """Stop the world's time, or let it run on from where it stood."""
        if paused == self.paused:
            return
        if paused:
            self._paused_at = self.clock()
        else:
            self._began += self.clock() - self._paused_at
            self._paused_at = None

    def show_at(self, t: float) -> None:
        """Hold the world's time at ``t`` seconds (paused there)."""
        now = self.clock()
        self._began, self._paused_at = now - float(t), now


class WarningShade:
    """The cells a moving obstacle may block soon, swept a few times a second and kept."""

    def __init__(self) -> None:
        self._kept: tuple | None = None  # (what, when, cells)

    def cells(self, scene: Scene, now: float, horizon: float, resolution: int,
              occupied: np.ndarray) -> np.ndarray:
        """Return the free cells a moving obstacle may block within ``horizon`` seconds.

        Shape (N,) * n bool, on the map of now (``occupied``, at ``resolution``): the region
        each moving obstacle sweeps, its places at `WARNING_SAMPLES` instants grown by half
        the way its points can go between two (its speed bound), so every cell it can reach
        is among them (a superset: a warning, not a certificate).

        The region is swept over the horizon and `WARNING_REFRESH_S` more, and kept that
        long: until then it holds every cell of the horizon from now (a frame of the figure
        pays for the sweep a few times a second, not every frame).
        """
        key = (scene, resolution, horizon)
        kept = self._kept
        if kept is None or kept[0] != key or not kept[1] <= now <= kept[1] + WARNING_REFRESH_S:
            ahead = horizon + WARNING_REFRESH_S
            times = np.linspace(now, now + ahead, WARNING_SAMPLES)
            swept = []
            for m in scene.motions:
                base = scene.obstacles[m.obstacle]
                reach = min(m.speed_bound(now, now + ahead) * (times[1] - times[0]) / 2,
                            m.spread)  # `MovingMap.swept`'s bound
                places = shapely.union_all([m.moved(base, t) for t in times])
                # Mitred corners hold the round ones (and keep the edges few for the map).
                swept.append(places.buffer(reach, join_style="mitre", mitre_limit=2.0))
            cells = occupied_by(scene.at(now), tuple(swept), resolution)
            kept = self._kept = (key, now, cells)
        return kept[2] & ~occupied


def threat_at(scene: Scene, q: np.ndarray, now: float, horizon: float,
              names: Sequence[str]) -> Threat | None:
    """Return the obstacle that will strike the arm standing at ``q`` within ``horizon`` s.

    ``q`` (n,) radians, ``now`` the world's time; ``names`` the obstacles' names. None when
    none will.
    """
    contact = first_contact(scene, q, q, now, now + horizon)
    if contact is None:
        return None
    return Threat(contact[0] - now, contact[1], names[contact[1]])


def rest_or_strike(scene: Scene, q: np.ndarray, last: float, now: float,
                   names: Sequence[str]) -> tuple[float | None, Strike | None]:
    """Return until when the arm at rest at ``q`` from ``last`` is certified, and any strike.

    Seconds. Static scenes, or no obstacle striking the arm by ``now``: ``(now, None)``. A
    strike (the first instant the check could not clear the arm): the last instant certified
    before it (a microsecond to 10 ms earlier, so what is recorded stays certified and
    exportable; None if none is) and the `Strike`, named by ``names``.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> rest_or_strike(load_scene("paper-fig3"), np.zeros(2), 0.0, 1.5, ["O1"])
    (1.5, None)
    """
    contact = first_contact(scene, q, q, last, now) if scene.moving else None
    if contact is None:
        return now, None
    tau, obstacle = contact
    for early in (1e-6, 1e-4, 1e-3, 1e-2):
        if tau - early > last and first_contact(scene, q, q, last, tau - early) is None:
            return tau - early, Strike(float(tau), obstacle, names[obstacle])
    return None, Strike(float(tau), obstacle, names[obstacle])
