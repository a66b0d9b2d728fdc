"""The operator's interactive figure: W-space beside C-space, driven by the mouse.

One controller (`OperatorFigure`) turns matplotlib events into calls on an `OperatorSession`
and redraws the moving artists (arm, traces, C-point, status line) by blitting; the obstacles
and the C-space map are drawn once. Controls, as in the paper:

- press and drag in the C-space pane: the C-point follows the pointer under the step limit and
  the collision rule, wrapping across the square's edges;
- in the W-space pane, the left button near a joint turns that joint toward the pointer
  (joint mode) and the middle button drags the endpoint (tip mode); in tip mode the left button
  drags the endpoint too;
- shift-click in W-space sets the target to that endpoint position;
- keys: ``c``, ``j``, ``t`` choose the mode, ``a`` toggles the assist, ``u`` undoes, ``r``
  starts over, ``e`` exports; the buttons under the panes do the same.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np

from .arm import joints_from_config, tip_from_config
from .cspace_map import compute_cspace
from .errors import CspaceAssistError
from .plotting import COLOURS, plot_cspace, plot_workspace
from .session import OperatorSession
from .torus import wrapped_pieces

__all__ = ["AUTOSAVE_EVERY", "OperatorFigure"]

#: With autosave, the recording is written after this many new samples.
AUTOSAVE_EVERY = 25
#: Updates made for one pointer event while dragging: the arm keeps up with a moving pointer,
#: each update still at most one step.
_UPDATES_PER_EVENT = 8


def _broken_line(pieces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Join pieces into one polyline with NaN breaks, for one Line2D."""
    if not pieces:
        return np.array([]), np.array([])
    joined = np.concatenate([np.vstack([p, [np.nan, np.nan]]) for p in pieces])
    return joined[:, 0], joined[:, 1]


class OperatorFigure:
    """The interactive figure of one operator session.

    Parameters
    ----------
    session : OperatorSession
    figure : matplotlib Figure, optional
        Drawn into; a new pyplot figure by default (a window, with an interactive backend).
    resolution : int
        Cells of the C-space map along each axis.
    record : path-like, optional
        Where `export` writes (JSON, and CSV beside it); ``operator-<scene>.json`` by default.
    autosave : bool
        Save the recording to ``record`` as it grows (every `AUTOSAVE_EVERY` moves and when
        the target is reached), so that a crash or a closed window loses nothing.
    """

    def __init__(self, session: OperatorSession, figure: Any = None, *, resolution: int = 512,
                 record: str | os.PathLike[str] | None = None, autosave: bool = False):
        if figure is None:
            import matplotlib.pyplot as plt

            figure = plt.figure(figsize=(12, 6.4))
        self.session = session
        self.figure = figure
        self.record = Path(record) if record else Path(f"operator-{session.scene.name}.json")
        self.message = ""
        self.autosave = autosave
        self._saved_at = 0
        self._drag: str | None = None
        self._joint = 1
        self._background = None
        self.ax_w, self.ax_c = figure.subplots(1, 2)
        figure.subplots_adjust(left=0.06, right=0.9, bottom=0.2, top=0.92, wspace=0.25)
        self.cmap = compute_cspace(session.scene, resolution)
        plot_workspace(session.scene, self.ax_w)
        plot_cspace(self.cmap, self.ax_c)
        colour = COLOURS["arm"]
        (self._arm,) = self.ax_w.plot([], [], "-o", color=colour, lw=3, ms=5, animated=True)
        (self._tip_trace,) = self.ax_w.plot([], [], ":", color=colour, lw=1, animated=True)
        (self._c_trace,) = self.ax_c.plot([], [], "-", color=colour, lw=1.5, animated=True)
        (self._c_point,) = self.ax_c.plot([], [], "o", color=colour, ms=8, mec="white",
                                          animated=True)
        self._status = figure.text(0.06, 0.04, "", fontsize=10, family="monospace",
                                   animated=True)
        self._buttons = self._make_buttons()
        canvas = figure.canvas
        self._connections = [
            canvas.mpl_connect("button_press_event", self.on_press),
            canvas.mpl_connect("motion_notify_event", self.on_motion),
            canvas.mpl_connect("button_release_event", self.on_release),
            canvas.mpl_connect("key_press_event", self.on_key),
            canvas.mpl_connect("draw_event", self._on_draw),
        ]
        self.update_artists()

    def _make_buttons(self) -> list[Any]:
        from matplotlib.widgets import Button

        actions = [("C-space", lambda _: self.set_mode("cspace")),
                   ("Joint", lambda _: self.set_mode("joint")),
                   ("Tip", lambda _: self.set_mode("tip")),
                   ("Undo", lambda _: self._after(self.session.undo().message)),
                   ("Export", lambda _: self.export())]
        buttons = []
        for i, (label, action) in enumerate(actions):
            ax = self.figure.add_axes((0.06 + 0.1 * i, 0.09, 0.09, 0.05))
            button = Button(ax, label)
            button.on_clicked(action)
            buttons.append(button)
        return buttons

    # -- events -------------------------------------------------------------------------------

    def on_press(self, event: Any) -> None:
        """Start a drag in C-space or W-space, or set the target with shift-click."""
        if event.xdata is None:
            return
        point = np.array([event.xdata, event.ydata])
        if event.inaxes is self.ax_c:
            self.session.set_mode("cspace")
            self._drag = "cspace"
        elif event.inaxes is self.ax_w:
            if event.key == "shift":
                self._set_target(point)
                return
            if event.button == 2 or (event.button == 1 and self.session.mode == "tip"):
                self.session.set_mode("tip")
                self._drag = "tip"
            elif event.button == 1:
                self.session.set_mode("joint")
                self._joint = self.session.joint_near(point)
                self._drag = "joint"
        if self._drag:
            self._follow(point)

    def on_motion(self, event: Any) -> None:
        """Move the arm toward the pointer while a drag is on."""
        if self._drag and event.xdata is not None:
            expected = self.ax_c if self._drag == "cspace" else self.ax_w
            if event.inaxes is expected:
                self._follow(np.array([event.xdata, event.ydata]))

    def on_release(self, event: Any) -> None:
        """End the drag."""
        self._drag = None

    def on_key(self, event: Any) -> None:
        """Handle the keyboard: c, j, t (modes), a (assist), u (undo), r (reset), e (export)."""
        key = event.key
        if key in ("c", "j", "t"):
            self.set_mode({"c": "cspace", "j": "joint", "t": "tip"}[key])
        elif key == "a":
            self.session.assist = not self.session.assist
            self._after(f"assist {'on' if self.session.assist else 'off'}")
        elif key == "u":
            self._after(self.session.undo().message)
        elif key == "r":
            self.session.reset()
            self._after("back at the start")
        elif key == "e":
            self.export()

    # -- actions ------------------------------------------------------------------------------

    def set_mode(self, mode: str) -> None:
        """Choose the control mode."""
        self.session.set_mode(mode)
        self._after(f"{mode} mode")

    def _follow(self, point: np.ndarray) -> None:
        message = ""
        for _ in range(_UPDATES_PER_EVENT):
            if self._drag == "cspace":
                move = self.session.request_config(point)
            elif self._drag == "tip":
                move = self.session.request_tip(point)
            else:
                move = self.session.request_joint(self._joint, point)
            message = move.message
            if not move.accepted:
                break
        self._after(message)

    def _set_target(self, point: np.ndarray) -> None:
        try:
            self.session.set_target_xy(point)
        except CspaceAssistError as exc:
            self._after(str(exc))
            return
        # The obstacles are unchanged: redraw both panes' poses on the same map.
        self.cmap = dataclasses.replace(self.cmap, scene=self.session.scene)
        for ax, draw, moving in ((self.ax_w, plot_workspace, (self._arm, self._tip_trace)),
                                 (self.ax_c, plot_cspace, (self._c_trace, self._c_point))):
            ax.cla()
            draw(self.session.scene if ax is self.ax_w else self.cmap, ax)
            for line in moving:
                ax.add_line(line)
        self._after("target set")
        self.figure.canvas.draw_idle()

    def export(self) -> list[Path]:
        """Write the recording as JSON at ``record`` and as CSV beside it; return the paths."""
        files = [self.record, self.record.with_suffix(".csv")]
        try:
            for file in files:
                self.session.export(file)
        except (CspaceAssistError, OSError) as exc:
            self._after(f"not exported: {exc}")
            return []
        self._saved_at = len(self.session.samples[0])
        self._after(f"exported {files[0]} and {files[1].name}")
        return files

    def _autosave(self) -> None:
        count = len(self.session.samples[0])
        due = count - self._saved_at >= AUTOSAVE_EVERY or (self.session.reached
                                                            and count > self._saved_at)
        if self.autosave and due:
            try:
                self.session.export(self.record)
                self._saved_at = count
            except (CspaceAssistError, OSError) as exc:
                self.message = f"autosave failed: {exc}"

    # -- drawing ------------------------------------------------------------------------------

    def status(self) -> str:
        """Return the status line: mode, time, path length, refused moves, reached."""
        s = self.session
        parts = [f"mode {s.mode}" + (" +assist" if s.assist else ""),
                 f"time {s.elapsed:6.1f} s", f"length {s.path_length:7.3f} rad",
                 f"refused {s.moves_refused}"]
        if s.reached:
            parts.append("REACHED")
        if self.message:
            parts.append(self.message)
        return " | ".join(parts)

    def update_artists(self) -> None:
        """Set the moving artists from the session's state."""
        scene, (_, theta) = self.session.scene, self.session.samples
        joints = joints_from_config(scene.arm, theta[-1])
        self._arm.set_data(joints[:, 0], joints[:, 1])
        tips = tip_from_config(scene.arm, theta)
        self._tip_trace.set_data(tips[:, 0], tips[:, 1])
        self._c_trace.set_data(*_broken_line(wrapped_pieces(theta)))
        last = wrapped_pieces(theta[-1:])[0][-1]
        self._c_point.set_data([last[0]], [last[1]])
        self._status.set_text(self.status())

    def _after(self, message: str) -> None:
        self.message = message
        self._autosave()
        self.update_artists()
        self._blit()

    def _on_draw(self, event: Any) -> None:
        canvas = self.figure.canvas
        if getattr(canvas, "supports_blit", False):
            self._background = canvas.copy_from_bbox(self.figure.bbox)
        self._draw_moving()

    def _draw_moving(self) -> None:
        for artist in (self._arm, self._tip_trace, self._c_trace, self._c_point, self._status):
            self.figure.draw_artist(artist)

    def _blit(self) -> None:
        canvas = self.figure.canvas
        if self._background is None:
            canvas.draw_idle()
            return
        canvas.restore_region(self._background)
        self._draw_moving()
        canvas.blit(self.figure.bbox)
