"""The replay: a recording played back as a player plays it, read-only.

A `ReplayConsole` takes an interface's inputs as a `Console` does (keys, pane events, ticks)
and makes the same `View`, but it has no method that changes a recording, steers an arm or
writes a file: its keys (the key registry's ``"replay"`` context) play and pause, step a
sample, seek, go home or to the end, and close. Among moving obstacles the world is shown at
the recording's time of the sample shown, and a recording struck by an obstacle (a segment the
check in time refuses) says where.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ..core.collision import segment_is_free, segments_are_free
from ..core.path_io import PathRecord
from ..core.study_io import PANES
from ..core.text import counted
from . import keymap
from .console import KEY_RATE_HZ
from .panes import PaneCache
from .playback import IDLE_GAP_S, Playback, Played, playback_times
from .session import OperatorSession
from .slicing import Slice
from .view import ChangeLog, MessageLine, Overlay, View

__all__ = ["IDLE_GAP_S", "ReplayConsole", "playback_times"]

def uncertified_segments(record: PathRecord) -> np.ndarray:
    """Return which segments of a recording fail the certified check, bool shape (N - 1,).

    Among moving obstacles each segment is certified over its samples' times.
    """
    theta, scene = record.theta, record.scene
    if len(theta) < 2:
        return np.zeros(0, dtype=bool)
    if scene.moving:
        return np.array([not segment_is_free(scene, theta[k], theta[k + 1], record.t[k],
                                             record.t[k + 1]) for k in range(len(theta) - 1)],
                        dtype=bool)
    return ~segments_are_free(scene, theta[:-1], theta[1:])


class ReplayConsole(Played):
    """A recording played back (see the module docstring).

    Parameters
    ----------
    session : OperatorSession
        The session on the recording's scene that holds what is drawn with it (the map, and
        among moving obstacles the world at the replay's time); never steered.
    record : PathRecord
        The recording.
    clock : callable, optional
        Seconds, for the playback and the messages' hold (`time.monotonic`).
    skip_idle : bool
        Play pauses longer than `IDLE_GAP_S` as `IDLE_GAP_S` (static scenes: among moving
        obstacles the world plays in the recording's time).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from cspace_assist import load_scene, write_path
    >>> scene = load_scene("open")
    >>> file = pathlib.Path(tempfile.mkdtemp()) / "steps.json"
    >>> steps = [scene.start.config + [0.0, 0.1 * k] for k in range(5)]
    >>> record = write_path(file, scene, steps, [0.0, 0.5, 1.0, 1.5, 2.0], source="example")
    >>> replay = ReplayConsole(OperatorSession(scene, resolution=32), record)
    >>> replay.key("end"); replay.view().status[2]
    'sample 5/5'
    >>> replay.key("left"); replay.key("u"); replay.message
    'a replay: u does nothing here (space plays, left and right step, [ ] seek, home, q closes)'
    """

    def __init__(self, session: OperatorSession, record: PathRecord, *,
                 clock: Callable[[], float] = time.monotonic, skip_idle: bool = True):
        self.session = session
        self.record = record
        self.clock = clock
        self.key_rate = KEY_RATE_HZ
        self.slice = Slice(record.scene.arm.dof)
        self.closed = False
        self.line = MessageLine(clock)
        self._log = ChangeLog("scene", "overlays", "pose", "status")
        self._panes = PaneCache()
        self._own_token = 0
        self._status: tuple[str, ...] = ()  # the status line last viewed
        #: The playback: the samples shown, playing or not (`Playback`).
        self.playback = Playback(playback_times(record.t, skip_idle and not record.scene.moving),
                                 clock, self._log.mark, self._show_world_at)
        bad = uncertified_segments(record)
        self.uncertified = int(bad.sum())
        #: The first segment refused (its index), or None: among moving obstacles, a strike.
        self.first_refused = int(np.argmax(bad)) if bad.any() else None
        theta = record.theta
        self.overlays: tuple[Overlay, ...] = (
            (Overlay("uncertified", "uncertified", 0.5 * (theta[:-1][bad] + theta[1:][bad])),)
            if bad.any() else ())

    # -- what is shown ----------------------------------------------------------------------

    @property
    def duration_s(self) -> float:
        """Return the playback's length, seconds."""
        return self.playback.duration_s

    @property
    def speed(self) -> float:
        """Return the playback's speed (1: real time)."""
        return self.playback.speed

    @property
    def shown(self) -> tuple[int, int]:
        """Return the joints the C-space slice shows (0-based; `Slice.shown`)."""
        return self.slice.shown

    @property
    def turned(self) -> int | None:
        """Return the joint after the slice's pair, or None (`Slice.turned`)."""
        return self.slice.turned

    @property
    def message(self) -> str:
        """Return the status line's message."""
        return self.line.text

    def shows(self, pane: str) -> bool:
        """Return whether the pane is shown: the overview for three joints or more."""
        return pane != "overview" or self.record.scene.arm.dof >= 3

    def in_slice(self, points: np.ndarray) -> np.ndarray:
        """Return points of the slice, (2,) or (K, 2), as configurations (n,) or (K, n).

        The other joints take the angles of the sample shown.
        """
        return self.slice.configurations(points, self.record.theta[self.playback.samples - 1])

    def say(self, message: str) -> None:
        """Put ``message`` in the status line (see `MessageLine`)."""
        self.line.say(message)

    # -- the player (`Played`'s methods, on `Playback`) -----------------------------------

    def _show_world_at(self, position: float) -> None:
        """Among moving obstacles, show the world at the recording's time of ``position``."""
        if self.record.scene.moving:
            self.session.world_clock.show_at(float(self.record.t[0]) + position)

    def close(self) -> None:
        """Ask the interface to close."""
        self.closed = True
        self.playback.stop()
        self._log.mark("closed")

    # -- inputs -----------------------------------------------------------------------------

    def key(self, key: str, pane: str | None = None, point: np.ndarray | None = None, *,
            repeat: bool = False) -> None:
        """Take a key: the player's (the key registry's); a console's key says it does nothing."""
        if self.closed:
            return
        action = keymap.lookup(key, "replay")
        if action is not None:
            action.handler(self, keymap.KeyPress(key, pane, point))
        elif any(key in a.keys for a in keymap.ACTIONS + keymap.planner_actions()):
            self.say(f"a replay: {key} does nothing here (space plays, left and right step, "
                     "[ ] seek, home, q closes)")

    def key_release(self, key: str) -> None:
        """Nothing is held in a replay."""

    def press(self, pane: str, point: np.ndarray, *, button: int = 1,
              shift: bool = False) -> None:
        """Say that there is nothing to steer."""
        self.say("a replay: nothing to steer (space plays, q closes)")

    def drag(self, pane: str, point: np.ndarray, *, shift: bool = False) -> None:
        """Nothing to drag in a replay."""

    def release(self, pane: str | None = None) -> None:
        """Nothing to release in a replay."""

    def scroll(self, pane: str, notches: int) -> None:
        """Say that there is nothing to turn."""
        self.press(pane, np.zeros(2))

    # -- the view ---------------------------------------------------------------------------

    def status_fields(self) -> list[str]:
        """Return the status line's fields: source, time, sample, playing, what is refused."""
        record, k = self.record, self.playback.samples - 1
        fields = [f"replay {record.source}", f"time {record.t[k] - record.t[0]:6.1f} s",
                  f"sample {k + 1}/{len(record.t)}",
                  "playing" + (f" x{self.speed:g}" if self.speed != 1.0 else "")
                  if self.playing else "paused (space plays)"]
        if self.first_refused is not None:
            first = self.first_refused
            where = "STRUCK" if record.scene.moving else "NOT certified"
            fields.append(f"{counted(self.uncertified, 'segment')} {where} (red crosses), the "
                          f"first at {record.t[first] - record.t[0]:.2f} s, sample {first + 1}")
        if self.message:
            fields.append(self.message)
        return fields

    def view(self, since: int | None = None) -> View:
        """Return what to draw, and what changed since the reader's last view (`Console.view`).

        The panes are drawn through the sample shown.
        """
        status = tuple(self.status_fields())
        if status != self._status:
            self._status = status
            self._log.mark("status")
        changed, token = self._log.since(self._own_token if since is None else since)
        if since is None:
            self._own_token = token
        theta = self.record.theta[:self.playback.samples]
        cspace, overview, world, targets = self._panes.panes(self.session, self.slice,
                                                              self.shows, at=theta[-1])
        return View(
            theta=theta, status=status, message=self.message,
            message_left_s=self.line.left_s, instruction="",
            panes=tuple(p for p in PANES if self.shows(p)), controls=False,
            overlays=self.overlays, tool="replay", target_text="", dragged=None,
            ticking=self.playing, closed=self.closed, changed=changed, token=token,
            shown=self.shown, turned=self.turned, cspace=cspace, overview=overview, world=world,
            targets=targets, scene=self.session.scene)
