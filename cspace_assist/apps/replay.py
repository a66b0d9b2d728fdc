"""Playing a recorded path back in the operator's figure."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..core.collision import segments_are_free
from ..core.path_io import PathRecord

__all__ = ["IDLE_GAP_S", "ReplayPlayer", "playback_times"]

#: With skip-idle, a pause longer than this (seconds) is played as this long.
IDLE_GAP_S = 1.0


def playback_times(t: np.ndarray, skip_idle: bool = True) -> np.ndarray:
    """Return when each sample is shown in a replay, seconds from the first, shape (N,).

    With ``skip_idle`` a pause longer than `IDLE_GAP_S` between two samples is played as
    `IDLE_GAP_S`; the recording's own times are not changed.
    """
    gaps = np.diff(np.asarray(t, dtype=float), prepend=float(t[0]))
    if skip_idle:
        gaps = np.minimum(gaps, IDLE_GAP_S)
    return np.cumsum(gaps)


class ReplayPlayer:
    """Show a recording in an `OperatorFigure` as it was at any moment, or play it in time.

    Segments that fail the certified check are marked with red crosses in C-space (drawn with
    the static panes) and counted in the status line.

    Parameters
    ----------
    ui : OperatorFigure
    record : PathRecord
    skip_idle : bool
        See `playback_times`.
    """

    def __init__(self, ui: Any, record: PathRecord, *, skip_idle: bool = True):
        self.ui = ui
        self.record = record
        self.shown_at = playback_times(record.t, skip_idle)
        theta = record.theta
        bad = (~segments_are_free(ui.session.scene, theta[:-1], theta[1:]) if len(theta) > 1
               else np.zeros(0, dtype=bool))
        self.uncertified = int(bad.sum())
        if bad.any():
            ui.set_overlay("uncertified", 0.5 * (theta[:-1][bad] + theta[1:][bad]), "collision")

    def frame(self, t: float) -> int:
        """Show the recording ``t`` seconds of playback in; return the samples shown."""
        record = self.record
        count = max(1, int(np.searchsorted(self.shown_at, t, side="right")))
        warning = (f" | {self.uncertified} segment{'s' if self.uncertified != 1 else ''} NOT "
                   "certified (red crosses)" if self.uncertified else "")
        self.ui.show(record.theta[:count], f"replay {record.source} | time "
                     f"{record.t[count - 1] - record.t[0]:6.1f} s | sample "
                     f"{count}/{len(record.t)}{warning}")
        return count

    def start(self, speed: float = 1.0) -> Any:
        """Play at ``speed`` times real time; return the running timer."""
        began = time.monotonic()
        timer = self.ui.figure.canvas.new_timer(interval=30)

        def tick() -> None:
            if self.frame(speed * (time.monotonic() - began)) >= len(self.record.t):
                timer.stop()

        timer.add_callback(tick)
        timer.start()
        return timer
