"""A recording's playback clock: which sample a replay shows, as a player plays it.

`Playback` keeps the position (seconds of playback) and the samples shown, and plays, pauses,
seeks, steps a sample and goes home or to the end, on a clock. The replays of planar and 3-D
recordings (`cspace_assist.operators.replay`, `cspace_assist.operators.replay3d`) each hold
one and draw the samples it shows (it knows nothing of what is drawn), and take the player's
methods from `Played`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["IDLE_GAP_S", "Playback", "Played", "playback_times"]

#: With skip-idle, a pause of a replayed recording longer than this (seconds) plays this long.
IDLE_GAP_S = 1.0


def playback_times(t: np.ndarray, skip_idle: bool = True) -> np.ndarray:
    """Return when each sample is shown in a replay, seconds from the first, shape (N,).

    With ``skip_idle`` a pause longer than `IDLE_GAP_S` between two samples is played as
    `IDLE_GAP_S`; the recording's own times are not changed.

    Examples
    --------
    >>> playback_times(np.array([0.0, 0.5, 10.0, 10.5])).tolist()
    [0.0, 0.5, 1.5, 2.0]
    """
    gaps = np.diff(np.asarray(t, dtype=float), prepend=float(t[0]))
    if skip_idle:
        gaps = np.minimum(gaps, IDLE_GAP_S)
    return np.cumsum(gaps)


class Playback:
    """Which of a recording's samples a replay shows, and its playing.

    Parameters
    ----------
    shown_at : ndarray, shape (N,)
        When each sample is shown, seconds of playback from the first (`playback_times`).
    clock : callable
        Seconds.
    changed : callable, optional
        Told ``"pose"`` when the samples shown change and ``"status"`` when playing starts
        or stops (a replay's change log).
    moved : callable, optional
        Told every position sought, seconds of playback (a moving world shown then).

    Examples
    --------
    >>> now = [0.0]
    >>> playback = Playback(np.array([0.0, 1.0, 2.0]), lambda: now[0])
    >>> playback.play(); now[0] = 1.5; playback.tick(); playback.samples
    2
    >>> now[0] = 9.0; playback.tick(); playback.samples, playback.playing
    (3, False)
    """

    def __init__(self, shown_at: np.ndarray, clock: Callable[[], float],
                 changed: Callable[[str], None] | None = None,
                 moved: Callable[[float], None] | None = None):
        self.shown_at = np.asarray(shown_at, dtype=float)
        self.clock = clock
        self.speed = 1.0
        self._changed = changed or (lambda what: None)
        self._moved = moved or (lambda position: None)
        #: The number of samples shown (1 to N), and the seconds of playback shown.
        self.samples = 1
        self.position = 0.0
        self._playing_from: tuple[float, float] | None = None  # (clock, position) at play
        self.seek(0.0)

    @property
    def duration_s(self) -> float:
        """Return the playback's length, seconds."""
        return float(self.shown_at[-1])

    @property
    def playing(self) -> bool:
        """Return whether it plays."""
        return self._playing_from is not None

    def start(self) -> None:
        """Take the first frame's showing: a playback playing from its start plays from now."""
        if self._playing_from is not None and self.position == 0.0:
            self._playing_from = (self.clock(), 0.0)

    def play(self, speed: float | None = None) -> None:
        """Play from the sample shown (at the end: from the start), ``speed`` times real time."""
        if speed is not None:
            self.speed = float(speed)
        if self.samples >= len(self.shown_at):
            self.seek(0.0)
        self._playing_from = (self.clock(), self.position)
        self._changed("status")

    def pause(self) -> None:
        """Stop playing at the sample shown."""
        if self._playing_from is not None:
            self.tick()
            self._playing_from = None
            self._changed("status")

    def toggle_play(self) -> None:
        """Play, or pause."""
        if self.playing:
            self.pause()
        else:
            self.play()

    def seek(self, t: float) -> int:
        """Show the recording ``t`` seconds of playback in (clamped); return the samples shown.

        Playing, it plays on from there.
        """
        self.position = min(max(float(t), 0.0), self.duration_s)
        if self._playing_from is not None:
            self._playing_from = (self.clock(), self.position)
        samples = max(1, int(np.searchsorted(self.shown_at, self.position, side="right")))
        if samples != self.samples:
            self.samples = samples
            self._changed("pose")
        self._moved(self.position)
        return self.samples

    def seek_by(self, fraction: float) -> None:
        """Seek by ``fraction`` of the playback's length, back (negative) or on."""
        self.seek(self.position + fraction * self.duration_s)

    def step(self, samples: int) -> None:
        """Pause and show ``samples`` samples on (negative: back)."""
        self.pause()
        index = min(max(self.samples - 1 + int(samples), 0), len(self.shown_at) - 1)
        self.seek(float(self.shown_at[index]))

    def home(self) -> None:
        """Pause at the start."""
        self.pause()
        self.seek(0.0)

    def end(self) -> None:
        """Pause at the last sample."""
        self.pause()
        self.seek(self.duration_s)

    def tick(self) -> None:
        """Move the playback on to the clock; at the last sample it stops."""
        if self._playing_from is not None:
            began, position = self._playing_from
            self.seek(position + self.speed * (self.clock() - began))
            if self.position >= self.duration_s:
                self._playing_from = None
                self._changed("status")

    def stop(self) -> None:
        """Stop playing, without moving on (the interface closes)."""
        self._playing_from = None


class Played:
    """The player's methods of a replay, on its `Playback` (in ``playback``).

    The replays of planar and 3-D recordings share these; the key registry's replay keys
    call them.
    """

    playback: Playback

    @property
    def playing(self) -> bool:
        """Return whether the replay plays."""
        return self.playback.playing

    def start(self) -> None:
        """Take the first frame's showing: a replay playing from its start plays from now."""
        self.playback.start()

    def play(self, speed: float | None = None) -> None:
        """Play from the sample shown (at the end: from the start), ``speed`` times real time."""
        self.playback.play(speed)

    def pause(self) -> None:
        """Stop playing at the sample shown."""
        self.playback.pause()

    def toggle_play(self) -> None:
        """Play, or pause."""
        self.playback.toggle_play()

    def seek(self, t: float) -> int:
        """Show the recording ``t`` seconds of playback in (clamped); return the samples shown."""
        return self.playback.seek(t)

    def seek_by(self, fraction: float) -> None:
        """Seek by ``fraction`` of the playback's length, back (negative) or on."""
        self.playback.seek_by(fraction)

    def step(self, samples: int) -> None:
        """Pause and show ``samples`` samples on (negative: back)."""
        self.playback.step(samples)

    def home(self) -> None:
        """Pause at the start."""
        self.playback.home()

    def end(self) -> None:
        """Pause at the last sample."""
        self.playback.end()

    def tick(self) -> bool:
        """Move the playback on to the clock; at the last sample it stops. Returns False."""
        self.playback.tick()
        return False
