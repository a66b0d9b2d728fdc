"""The replay of a 3-D scene's recording: played back as a player plays it, read-only.

A `ReplayConsole3D` takes the 3-D figure's inputs as a `Console3D` does (keys, pane events,
ticks) and makes the same `View3D`, through the sample shown (`Panes3D`), but it has no
method that changes a recording, steers an arm or writes a file. Its keys are the replay's
of the key registry (``"replay"`` context: space plays and pauses, left and right step a
sample, ``[`` and ``]`` seek a tenth, home, end, q closes), on the shared `Playback`. Each
segment is certified again when the replay opens (`Collider.segment_is_free`); the status
line counts those that fail, and says where the first does.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..core.collision3d import Collider
from ..core.cspace_map3d import is_reached3d
from ..core.path_io3d import Path3DRecord
from ..core.scene3d import Scene3D
from ..core.text import counted
from . import keymap
from .console3d import JOG_KEYS
from .panes3d import Panes3D, View3D
from .playback import Playback, Played, playback_times

__all__ = ["ReplayConsole3D"]


class ReplayConsole3D(Played):
    """A 3-D recording played back (see the module).

    Parameters
    ----------
    scene : Scene3D
        The recording's scene (`Path3DRecord.is_of` it).
    record : Path3DRecord
    clock : callable, optional
        Seconds, for the playback (`time.monotonic`).
    skip_idle : bool
        Play pauses longer than `cspace_assist.operators.playback.IDLE_GAP_S` as that long.
    resolution : int, optional
        Cells per steered joint of the C-space pane's map.
    collider : Collider, optional
        The scene's collision analysis (made here by default).
    """

    def __init__(self, scene: Scene3D, record: Path3DRecord, *,
                 clock: Callable[[], float] = time.monotonic, skip_idle: bool = True,
                 resolution: int | None = None, collider: Collider | None = None):
        self.scene, self.record = scene, record
        self.collider = collider or Collider(scene)
        self.closed = False
        self.message = ""
        self.panes3d = Panes3D(scene, self.collider, resolution)
        #: The playback: the samples shown, playing or not (`Playback`).
        self.playback = Playback(playback_times(record.t, skip_idle), clock)
        theta = record.theta
        bad = np.array([not self.collider.segment_is_free(a, b)
                        for a, b in zip(theta[:-1], theta[1:], strict=True)], dtype=bool)
        #: How many segments fail the certified check, and the first of them (or None).
        self.uncertified = int(bad.sum())
        self.first_refused = int(np.argmax(bad)) if bad.any() else None

    @property
    def ticking(self) -> bool:
        """Return whether the interface must tick the console: while it plays."""
        return self.playback.playing

    # -- the player (`Played`'s methods, on `Playback`) -----------------------------------

    def close(self) -> None:
        """Ask the interface to close."""
        self.closed = True
        self.playback.stop()

    # -- inputs -----------------------------------------------------------------------------

    def key(self, key: str) -> None:
        """Take a key: the player's (the key registry's); another key says it does nothing."""
        if self.closed:
            return
        action = keymap.lookup(key, "replay")
        if action is not None:
            self.message = ""
            action.handler(self, keymap.KeyPress(key, None, None))
        elif key in JOG_KEYS or key in ("u", "r"):  # the live console's keys
            self.message = (f"a replay: {key} does nothing here (space plays, left and right "
                            "step, [ ] seek, home, q closes)")

    def press(self, pane: str, point: np.ndarray, *, button: int = 1) -> None:
        """Say that there is nothing to steer."""
        if button == 1:
            self.message = "a replay: nothing to steer (space plays, q closes)"

    def drag(self, pane: str, point: np.ndarray) -> None:
        """Nothing to drag in a replay."""

    def release(self, pane: str | None = None) -> None:
        """Nothing to release in a replay."""

    def scroll(self, pane: str, notches: int) -> None:
        """Say that there is nothing to turn."""
        self.press(pane, np.zeros(2))

    # -- the view ---------------------------------------------------------------------------

    def status_fields(self, tool: np.ndarray) -> list[str]:
        """Return the status line's fields: source, time, sample, playing, tool, refused.

        ``tool``: the tool point of the sample shown, (3,) metres.
        """
        record, k = self.record, self.playback.samples - 1
        speed = self.playback.speed
        fields = [f"replay {record.source}", f"time {record.t[k] - record.t[0]:6.1f} s",
                  f"sample {k + 1}/{len(record.t)}",
                  "playing" + (f" x{speed:g}" if speed != 1.0 else "")
                  if self.playback.playing else "paused (space plays)",
                  f"tool {tool[0]:+.3f} {tool[1]:+.3f} {tool[2]:+.3f} m"]
        if is_reached3d(self.scene, record.theta[k]):
            fields.append("REACHED")
        if self.first_refused is not None:
            first = self.first_refused
            fields.append(f"{counted(self.uncertified, 'segment')} NOT certified, the first at "
                          f"{record.t[first] - record.t[0]:.2f} s, sample {first + 1}")
        if self.message:
            fields.append(self.message)
        return fields

    def view(self) -> View3D:
        """Return what to draw: the arm at the sample shown, the trace up to it."""
        theta = self.record.theta[:self.playback.samples]
        return self.panes3d.view(theta[-1], theta, lambda tool: tuple(self.status_fields(tool)),
                                 self.message, is_reached3d(self.scene, theta[-1]),
                                 controls=False)
