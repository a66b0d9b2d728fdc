"""The operator's interactive figure: W-space beside C-space, driven by the mouse.

One controller (`OperatorFigure`) turns matplotlib events into calls on an `OperatorSession`
and redraws the moving artists (arm, traces, C-point, status line) by blitting; the obstacles
and the C-space map are drawn once. Controls, as in the paper:

- press and drag in the C-space pane: the C-point follows the pointer under the step limit and
  the collision rule, wrapping across the square's edges;
- in the W-space pane, the left button near a joint turns that joint toward the pointer
  (joint mode) and the middle button drags the endpoint (tip mode); in tip mode the left button
  drags the endpoint too;
- shift-click in W-space, or ``x, y`` typed in the target box, sets the target to that
  endpoint position (refused where the arm would collide with either elbow);
- keys: ``c``, ``j``, ``t`` choose the mode (and leave any tool), ``a`` toggles the assist,
  ``u`` undoes (hold it to keep undoing), ``r`` starts over, ``e`` exports, Escape leaves any
  tool, ``q`` closes; the buttons under the panes do the same. No other key of matplotlib's
  acts in this figure (its key handler is disconnected for this figure only);
- sketch (``s``): drag a whole path on the C-space pane, or click waypoints and press
  ``enter``; the computer marks where it would collide, offers the shortest collision-free path
  within a corridor round the stroke (so it keeps the stroke's way round the obstacles), and
  ``enter`` executes it under the same rules;
- planners: ``1`` Bug1, ``2`` RRTConnect, ``3`` PRM, ``4`` the optimum, each from the current
  configuration, drawn in both panes in its own colour, with its length in the legend;
- environments: ``n`` a new random scene (its seed in the status line); ``o`` then clicks in
  W-space add a polygon's vertices and ``enter`` adds it; in edit mode (``m``) dragging an
  obstacle moves it and ``x`` deletes the one under the pointer. The map is recomputed at once;
  a change that would put an obstacle on the arm is refused. Obstacles keep their names
  (``O3`` stays ``O3`` when ``O2`` is deleted).

With autosave, the recording is saved every `AUTOSAVE_EVERY` moves, whenever the target is
reached (by a drag, a sketch or anything else), and before ``r`` or ``n`` start over, as a
separate file ``<record>-1.json``, ``-2``, ...
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from ..core.arm import joints_from_config, tip_from_config
from ..core.collision import segments_are_free
from ..core.cspace_map import compute_cspace
from ..core.errors import CspaceAssistError
from ..core.path_io import PathRecord
from ..core.torus import unwrap_path, wrap, wrapped_polyline
from ..operators.session import OperatorSession
from .plotting import COLOURS, obstacle_patch, plot_cspace, plot_path, plot_workspace

__all__ = ["AUTOSAVE_EVERY", "IDLE_GAP_S", "OperatorFigure", "TextEntry", "planner_keys",
           "playback_times"]

#: With autosave, the recording is written after this many new samples.
AUTOSAVE_EVERY = 25
#: Replay with skip-idle plays a pause longer than this (seconds) as this long.
IDLE_GAP_S = 1.0
#: Updates made for one pointer event while dragging: the arm keeps up with a moving pointer,
#: each update still at most one step.
_UPDATES_PER_EVENT = 8
_TOOLS = {"s": "sketch", "o": "polygon", "m": "edit"}
_MODES = {"c": "cspace", "j": "joint", "t": "tip"}


def planner_keys() -> dict[str, tuple[str, str]]:
    """Return the planner keys of the figure: key -> (planner, colour), from the registry."""
    from planners import PLANNERS

    return {p.key: (p.name, p.colour or "#9467bd") for p in PLANNERS.values() if p.key}


def playback_times(t: np.ndarray, skip_idle: bool = True) -> np.ndarray:
    """Return when each sample is shown in a replay, seconds from the first, shape (N,).

    With ``skip_idle`` a pause longer than `IDLE_GAP_S` between two samples is played as
    `IDLE_GAP_S`; the recording's own times are not changed.
    """
    gaps = np.diff(np.asarray(t, dtype=float), prepend=float(t[0]))
    if skip_idle:
        gaps = np.minimum(gaps, IDLE_GAP_S)
    return np.cumsum(gaps)


class TextEntry:
    """A one-line text box that takes the keyboard between a click on it and enter or escape.

    Drawn by blitting (its text and frame are animated artists of the figure), so a keystroke
    shows at once instead of redrawing the figure.

    Parameters
    ----------
    ax : Axes
        The box.
    label : str
        Written left of the box.
    on_submit : callable
        Called with the text when enter is pressed.
    """

    def __init__(self, ax: Any, label: str, on_submit: Any):
        from matplotlib.patches import Rectangle

        self.ax = ax
        self.on_submit = on_submit
        self.active = False
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_navigate(False)
        ax.text(-0.03, 0.5, label, transform=ax.transAxes, ha="right", va="center")
        self.frame = ax.add_patch(Rectangle((0, 0), 1, 1, transform=ax.transAxes, fill=False,
                                            lw=2, ec="none"))
        self.shown = ax.text(0.5, 0.5, "", transform=ax.transAxes, ha="center", va="center",
                             family="monospace")

    @property
    def artists(self) -> tuple[Any, ...]:
        """Return the artists blitted: the text and the frame while typing, else none."""
        return (self.frame, self.shown) if self.active else ()

    @property
    def text(self) -> str:
        """Return the text typed, without the cursor."""
        return self.shown.get_text().rstrip("|")

    def set_text(self, text: str) -> None:
        """Show ``text`` (with a cursor while typing)."""
        self.shown.set_text(text + ("|" if self.active else ""))

    def click(self, inside: bool) -> None:
        """Start typing on a click in the box; stop on a click elsewhere.

        While typing, the text and the frame are animated (blitted with each key); when typing
        stops they go back into the figure's static background, which is redrawn once.
        """
        text, was = self.text, self.active
        self.active = inside
        self.frame.set_edgecolor("#2b83ba" if inside else "none")
        self.set_text(text)
        for artist in (self.frame, self.shown):
            artist.set_animated(inside)
        if was != inside:
            self.ax.figure.canvas.draw_idle()

    def key(self, key: str | None) -> bool:
        """Take a key while typing; return whether it was taken."""
        if not self.active or key is None:
            return False
        text = self.text
        if key in ("enter", "escape"):
            self.click(False)
            if key == "enter":
                self.on_submit(text)
            return True
        if key == "backspace":
            text = text[:-1]
        elif len(key) == 1 and key.isprintable() and len(text) < 40:
            text += key
        self.set_text(text)
        return True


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
            figure.canvas.manager.set_window_title(f"cspace-assist: {session.scene.name}")
        self.session = session
        self.figure = figure
        self.record = Path(record) if record else Path(f"operator-{session.scene.name}.json")
        self.message = ""
        self.autosave = autosave
        self._saved_at = 0
        self._drag: str | None = None
        self._joint = 1
        self._background = None
        self.tool = "steer"  # or "sketch", "polygon", "edit"
        self._stroke: list[np.ndarray] = []
        self._waypoints: list[np.ndarray] = []  # clicked in sketch mode, checked on enter
        self._vertices: list[np.ndarray] = []
        self._offer: np.ndarray | None = None
        self._grab: tuple[int, np.ndarray] | None = None
        self._overlays: list[tuple[str, np.ndarray, str]] = []
        self._random_seed = 0
        self._editing: list[Any] = []  # artists blitted while an obstacle is dragged
        self.obstacle_names = [f"O{k + 1}" for k in range(len(session.scene.obstacles))]
        self._kept = 0  # attempts kept as separate files before r or n
        self._own_keys_only(figure)
        self.ax_w, self.ax_c = figure.subplots(1, 2)
        figure.subplots_adjust(left=0.06, right=0.84, bottom=0.2, top=0.92, wspace=0.3)
        self.ax_w.format_coord = lambda x, y: f"x={x:.3f}, y={y:.3f}"
        self.ax_c.format_coord = self._cspace_coord
        self.cmap = compute_cspace(session.scene, resolution)
        plot_workspace(session.scene, self.ax_w, labels=self.obstacle_names)
        plot_cspace(self.cmap, self.ax_c)
        colour = COLOURS["arm"]
        (self._arm,) = self.ax_w.plot([], [], "-o", color=colour, lw=3, ms=5, animated=True)
        (self._tip_trace,) = self.ax_w.plot([], [], ":", color=colour, lw=1, animated=True)
        (self._c_trace,) = self.ax_c.plot([], [], "-", color=colour, lw=1.5, animated=True)
        (self._c_point,) = self.ax_c.plot([], [], "o", color=colour, ms=8, mec="white",
                                          animated=True)
        self._status = figure.text(0.06, 0.04, "", fontsize=10, family="monospace",
                                   animated=True)
        self._buttons, self.target_entry = self._make_controls()
        canvas = figure.canvas
        self._connections = [
            canvas.mpl_connect("button_press_event", self.on_press),
            canvas.mpl_connect("motion_notify_event", self.on_motion),
            canvas.mpl_connect("button_release_event", self.on_release),
            canvas.mpl_connect("key_press_event", self.on_key),
            canvas.mpl_connect("draw_event", self._on_draw),
        ]
        self.update_artists()

    @staticmethod
    def _own_keys_only(figure: Any) -> None:
        """Disconnect matplotlib's key handler from this figure; name its window.

        Other figures of the process keep their keys: nothing process-wide changes.
        """
        manager = getattr(figure.canvas, "manager", None)
        if manager is None:
            return
        handler = getattr(manager, "key_press_handler_id", None)
        if handler is not None:
            figure.canvas.mpl_disconnect(handler)
            manager.key_press_handler_id = None

    def _cspace_coord(self, x: float, y: float) -> str:
        """Return the toolbar's text over C-space: the angles and where the tip would be."""
        tip = tip_from_config(self.session.scene.arm, np.array([x, y]))
        return f"θ1={x:.3f}, θ2={y:.3f} rad; tip at ({tip[0]:.3f}, {tip[1]:.3f})"

    def _make_controls(self) -> tuple[list[Any], TextEntry]:
        """Make the buttons under the panes and the box to type a target in."""
        from matplotlib.widgets import Button

        actions = [("C-space", lambda _: self.set_mode("cspace")),
                   ("Joint", lambda _: self.set_mode("joint")),
                   ("Tip", lambda _: self.set_mode("tip")),
                   ("Undo", lambda _: self._after(self.session.undo().message)),
                   ("Reset", lambda _: self._reset()),
                   ("Export", lambda _: self.export())]
        buttons = []
        for i, (label, action) in enumerate(actions):
            ax = self.figure.add_axes((0.06 + 0.1 * i, 0.09, 0.09, 0.05))
            button = Button(ax, label)
            button.on_clicked(action)
            buttons.append(button)
        entry = TextEntry(self.figure.add_axes((0.74, 0.09, 0.16, 0.05)), "target x, y",
                          self.type_target)
        return buttons, entry

    # -- events -------------------------------------------------------------------------------

    def on_press(self, event: Any) -> None:
        """Start a drag in C-space or W-space, or set the target with shift-click."""
        was_typing = self.target_entry.active
        self.target_entry.click(event.inaxes is self.target_entry.ax)
        if was_typing or self.target_entry.active:
            self._blit()
        toolbar = getattr(self.figure.canvas, "toolbar", None)
        if event.xdata is None or (toolbar is not None and toolbar.mode):
            return  # outside the panes, or the toolbar's pan or zoom has the mouse
        if event.inaxes not in (self.ax_w, self.ax_c):
            return
        point = np.array([event.xdata, event.ydata])
        if self.tool == "sketch" and event.inaxes is self.ax_c:
            self._stroke, self._offer = [point], None
            self._drag = "sketch"
            return
        if self.tool == "polygon" and event.inaxes is self.ax_w:
            self._vertices.append(point)
            self._after(f"polygon: {len(self._vertices)} vertices (enter adds it)")
            return
        if self.tool == "edit" and event.inaxes is self.ax_w:
            index = self._obstacle_at(point)
            if index is not None:
                self._grab = (index, point)
                self._drag = "edit"
                self._begin_edit(index)
            return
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
        """Move the arm toward the pointer while a drag is on (or extend a stroke, or move)."""
        if not self._drag or event.xdata is None:
            return
        point = np.array([event.xdata, event.ydata])
        expected = self.ax_c if self._drag in ("cspace", "sketch") else self.ax_w
        if event.inaxes is not expected:
            return
        if self._drag == "sketch":
            self._stroke.append(point)
        elif self._drag == "edit":
            index, grabbed = self._grab
            if self.move_obstacle(index, point - grabbed, live=True):
                self._grab = (index, point)
        else:
            self._follow(point)

    def on_release(self, event: Any) -> None:
        """End the drag; a finished stroke is checked at once."""
        if self._drag == "sketch":
            stroke = np.array(self._stroke)
            if np.abs(stroke - stroke[0]).max() > 2 * self.cmap.cell_size:  # a drawn stroke
                self._waypoints = []
                self.check_stroke(stroke)
            else:  # a click: one more waypoint
                self.add_waypoint(stroke[0])
        if self._drag == "edit":
            for artist in self._editing:
                artist.set_animated(False)
            self._editing = []
            if event.inaxes is not self.ax_w:  # dragged off the pane: deleted
                self.delete_obstacle(self._grab[0])
            else:
                self._redraw_static(self.message)
        self._drag = None
        self._grab = None

    def on_key(self, event: Any) -> None:
        """Handle the keyboard (see the module docstring); typed text goes to the target box."""
        key = event.key
        if self.target_entry.key(key):  # the keys are typing a target
            self._blit()
            return
        if key in _MODES:
            self.set_mode(_MODES[key])
        elif key == "escape":
            self.leave_tool("steer tool")
        elif key == "q":
            import matplotlib.pyplot as plt

            plt.close(self.figure)
        elif key == "a":
            self.session.assist = not self.session.assist
            self._after(f"assist {'on' if self.session.assist else 'off'}")
        elif key == "u":
            self._after(self.session.undo().message)
        elif key == "r":
            self._reset()
        elif key == "e":
            self.export()
        elif key in _TOOLS:
            if self.tool == _TOOLS[key]:
                self.leave_tool("steer tool")
            else:
                self.leave_tool(f"{_TOOLS[key]} tool", redraw=False)
                self.tool = _TOOLS[key]
                self._after(self.message)
        elif key == "enter":
            if self.tool == "polygon":
                self.add_polygon(np.array(self._vertices))
            elif self.tool == "sketch" and self._waypoints:
                self.check_waypoints()
            elif self._offer is not None:
                self.execute_offer()
        elif key == "x" and event.xdata is not None and event.inaxes is self.ax_w:
            index = self._obstacle_at(np.array([event.xdata, event.ydata]))
            if index is not None:
                self.delete_obstacle(index)
        elif key == "n":
            self.random_scene()
        elif key in planner_keys():
            self.run_planner(*planner_keys()[key])

    # -- actions ------------------------------------------------------------------------------

    def _reset(self) -> None:
        kept = self._keep_attempt()
        self.session.reset()
        self._saved_at = 0
        self._after("back at the start" + kept)

    def _keep_attempt(self) -> str:
        """Save the recording so far as ``<record>-K.json`` before it is started over.

        Only with autosave (``draw --record``); returns the note for the status line.
        """
        if self.session.sample_count < 2:
            return ""
        if not self.autosave:
            return " (the attempt was not recorded: use --record to keep attempts)"
        self._kept += 1
        kept = self.record.with_name(f"{self.record.stem}-{self._kept}.json")
        try:
            self.session.export(kept)
        except (CspaceAssistError, OSError) as exc:
            return f" (the attempt was NOT kept: {exc})"
        return f" (the attempt was kept as {kept.name})"

    def set_mode(self, mode: str) -> None:
        """Choose the control mode; a tool in use is left."""
        self.session.set_mode(mode)
        self.leave_tool(f"{mode} mode")

    def leave_tool(self, message: str, redraw: bool = True) -> None:
        """Go back to steering: forget the tool's clicks and clear its marks."""
        marked = any(o[0] in ("stroke", "offer") for o in self._overlays)
        self.tool = "steer"
        self._vertices, self._waypoints, self._stroke = [], [], []
        self._offer = None
        if marked:
            self._overlays = [o for o in self._overlays if o[0] not in ("stroke", "offer")]
            self._redraw_static(message)
        elif redraw:
            self._after(message)
        else:
            self.message = message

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

    def type_target(self, text: str) -> None:
        """Set the target from typed text ``"x, y"`` (scene units; a space also separates)."""
        try:
            point = np.array([float(v) for v in text.replace(",", " ").split()])
        except ValueError:
            point = np.empty(0)
        if point.shape != (2,) or not np.isfinite(point).all():
            self._after(f"target: type two numbers, x and y, not {text!r}")
            return
        self._set_target(point)

    def _set_target(self, point: np.ndarray) -> None:
        try:
            self.session.set_target_xy(point)
        except CspaceAssistError as exc:
            self._after(str(exc))
            return
        self.target_entry.set_text(f"{point[0]:.3g}, {point[1]:.3g}")
        self._redraw_static("target set")

    def export(self) -> list[Path]:
        """Write the recording as JSON at ``record`` and as CSV beside it; return the paths."""
        files = [self.record, self.record.with_suffix(".csv")]
        try:
            for file in files:
                self.session.export(file)
        except (CspaceAssistError, OSError) as exc:
            self._after(f"not exported: {exc}")
            return []
        self._saved_at = self.session.sample_count
        self._after(f"exported {files[0]} and {files[1].name}")
        return files

    def _autosave(self) -> None:
        if not self.autosave:
            return
        count = self.session.sample_count
        due = count - self._saved_at >= AUTOSAVE_EVERY or (self.session.reached
                                                            and count > self._saved_at)
        if due:
            try:
                self.session.export(self.record)
                self._saved_at = count
            except (CspaceAssistError, OSError) as exc:
                self.message = f"autosave failed: {exc}"

    # -- sketch, planners, environments -------------------------------------------------------

    def check_stroke(self, stroke: np.ndarray, width: int = 12) -> np.ndarray | None:
        """Check a stroke drawn on the C-space pane; mark its collisions; offer a free path.

        The offer is the shortest path from the current configuration to the stroke's end
        through the free cells within ``width`` cells of the stroke, certified and repaired as
        the optimum is (`planners.grid_optimum.certified_path_on_map`); None if there is none.
        Returns the offer.
        """
        from planners.grid_optimum import certified_path_on_map, corridor

        from ..core.collision import are_free

        qs = unwrap_path(np.asarray(stroke, dtype=float))
        blocked = ~are_free(self.session.scene, qs)
        self._overlays = [o for o in self._overlays if o[0] not in ("stroke", "offer")]
        self._overlays.append(("stroke", qs, "#fdae61"))
        if blocked.any():
            self._overlays.append(("stroke", qs[blocked], "collision"))
        offer, _, _ = certified_path_on_map(self.cmap, self.session.config, qs[-1],
                                            within=corridor(self.cmap, qs, width))
        self._offer = offer
        if offer is not None:
            self._overlays.append(("offer", offer, "#1a9641"))
        where = f"collides at {int(blocked.sum())} points; " if blocked.any() else ""
        note = "enter follows the offered path" if offer is not None else "no free path near it"
        self._redraw_static(f"sketch {where}{note}")
        return offer

    def add_waypoint(self, point: np.ndarray) -> None:
        """Add a clicked C-space point to the sketch's waypoints and draw the way through them."""
        self._waypoints.append(np.asarray(point, dtype=float))
        way = unwrap_path(np.array([wrap(self.session.config), *self._waypoints]))
        self._overlays = [o for o in self._overlays if o[0] not in ("stroke", "offer")]
        self._overlays.append(("stroke", way, "#fdae61"))
        self._offer = None
        self._redraw_static(f"sketch: {len(self._waypoints)} waypoints (enter checks the way)")

    def check_waypoints(self) -> np.ndarray | None:
        """Check the way from the current configuration through the waypoints, as a stroke."""
        way = np.array([wrap(self.session.config), *self._waypoints])
        self._waypoints = []
        return self.check_stroke(way)

    def execute_offer(self) -> None:
        """Execute the offered path under the session's rules (saved at once with autosave)."""
        moves = self.session.execute(self._offer)
        self._offer = None
        self._overlays = [o for o in self._overlays if o[0] not in ("stroke", "offer")]
        refused = [m for m in moves if not m.accepted]
        self._redraw_static(refused[0].message if refused else "followed the offered path")

    def run_planner(self, name: str, colour: str = "#9467bd") -> None:
        """Run a planner from the current configuration and draw its path in both panes.

        Each planner's path is drawn in its own colour and named with its length in the
        legend; running a planner again replaces its own path only.
        """
        from planners import PLANNERS, plan

        scene = self.session.scene.starting_at(self.session.config)
        options = PLANNERS[name].pick(seed=0, time_limit=2.0, resolution=self.cmap.resolution)
        result = plan(scene, name, **options)
        self._overlays = [o for o in self._overlays if not o[0].startswith(f"{name}:")]
        if result.succeeded:
            label = f"{name}: {result.path_length:.2f} rad"
            self._overlays.append((label, result.path, colour))
            text = (f"{name}: {result.path_length:.3f} rad (you so far: "
                    f"{self.session.path_length:.3f} rad)")
        else:
            text = f"{name}: {result.status}"
        self._redraw_static(text)

    def _obstacle_at(self, point: np.ndarray) -> int | None:
        import shapely

        here = shapely.Point(point)
        hits = [i for i, g in enumerate(self.session.scene.obstacles) if g.distance(here) < 0.05]
        return hits[0] if hits else None

    def _change_obstacles(self, obstacles: tuple, message: str, live: bool = False) -> bool:
        """Replace the obstacles unless that would put one on the arm; recompute the map.

        ``live`` (while an obstacle is dragged) updates only the blitted obstacle patches and
        the map image instead of redrawing the panes.
        """
        from ..core.collision import is_free

        scene = self.session.scene.replace(obstacles=tuple(obstacles))
        if not is_free(scene, self.session.config):
            self._after("refused: the obstacle would hit the arm")
            return False
        self.session.scene = scene
        self.cmap = compute_cspace(scene, self.cmap.resolution)
        if not live:
            self._redraw_static(message)
            return True
        image = self.ax_c.images[0]
        image.set_data(self.cmap.occupied.T)
        index = int(self._editing[0].get_gid().split("-")[1]) if self._editing else None
        for patch in self._editing:
            if patch is not image:
                patch.remove()
        patches = [self.ax_w.add_patch(obstacle_patch(poly, index, animated=True))
                   for poly in shapely.get_parts(scene.obstacles[index])]
        self._editing = [*patches, image]
        self._after(message)
        return True

    def _begin_edit(self, index: int) -> None:
        """Blit obstacle ``index`` and the map while they are dragged: draw the rest once."""
        patches = [p for p in self.ax_w.patches if p.get_gid() == f"obstacle-{index}"]
        self._editing = [*patches, self.ax_c.images[0]]
        for artist in self._editing:
            artist.set_animated(True)
        self.figure.canvas.draw()

    def add_polygon(self, vertices: np.ndarray) -> bool:
        """Add the polygon with these W-space vertices (K, 2) as an obstacle."""
        import shapely

        self.tool, self._vertices = "steer", []
        if len(vertices) < 3 or not shapely.Polygon(vertices).is_valid:
            self._after("refused: a polygon needs three or more vertices and no crossings")
            return False
        polygon = shapely.Polygon(vertices)
        numbers = [int(n[1:]) for n in self.obstacle_names]
        name = f"O{max(numbers, default=0) + 1}"
        self.obstacle_names.append(name)
        if self._change_obstacles((*self.session.scene.obstacles, polygon), f"{name} added"):
            return True
        self.obstacle_names.pop()
        return False

    def move_obstacle(self, index: int, offset: np.ndarray, live: bool = False) -> bool:
        """Move obstacle ``index`` by ``offset`` (scene units); see `_change_obstacles`."""
        from shapely import affinity

        obstacles = list(self.session.scene.obstacles)
        obstacles[index] = affinity.translate(obstacles[index], *offset)
        name = self.obstacle_names[index]
        return self._change_obstacles(tuple(obstacles), f"obstacle {name} moved", live)

    def delete_obstacle(self, index: int) -> bool:
        """Remove obstacle ``index``; the others keep their names."""
        obstacles = [g for i, g in enumerate(self.session.scene.obstacles) if i != index]
        names = self.obstacle_names
        self.obstacle_names = names[:index] + names[index + 1:]
        if self._change_obstacles(tuple(obstacles), f"obstacle {names[index]} deleted"):
            return True
        self.obstacle_names = names
        return False

    def random_scene(self) -> None:
        """Replace the scene by a new seeded random one and start over."""
        from ..core.random_scene import random_scene

        kept = self._keep_attempt()
        self._random_seed += 1
        scene = random_scene(self._random_seed, 8, arm=self.session.scene.arm)
        self.session.scene = scene
        self.session.reset()
        self._saved_at = 0
        self._overlays = []
        self.obstacle_names = [f"O{k + 1}" for k in range(len(scene.obstacles))]
        self.target_entry.set_text("")
        self.cmap = compute_cspace(scene, self.cmap.resolution)
        self._redraw_static(f"random scene, seed {self._random_seed}" + kept)

    def _redraw_static(self, message: str) -> None:
        """Redraw both panes (obstacles, map, poses, overlays) and the moving artists."""
        self.cmap = dataclasses.replace(self.cmap, scene=self.session.scene)
        for ax, moving in ((self.ax_w, (self._arm, self._tip_trace)),
                           (self.ax_c, (self._c_trace, self._c_point))):
            ax.cla()
            for line in moving:
                ax.add_line(line)
        plot_workspace(self.session.scene, self.ax_w, labels=self.obstacle_names)
        plot_cspace(self.cmap, self.ax_c)
        for kind, path, colour in self._overlays:
            if colour == "collision":
                marks = wrap(path)
                self.ax_c.plot(marks[:, 0], marks[:, 1], "x", color=COLOURS["target"], ms=6)
            else:
                plot_path(self.session.scene, path, self.ax_w, self.ax_c, colour=colour,
                          label=kind)
        if any(":" in kind for kind, _, _ in self._overlays):  # planners: name them
            self.ax_c.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                             borderaxespad=0)
        self.message = message
        self._autosave()
        self.update_artists()
        self.figure.canvas.draw_idle()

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

    def update_artists(self, theta: np.ndarray | None = None) -> None:
        """Set the moving artists from the session's recording (or from ``theta``, (N, 2))."""
        scene = self.session.scene
        theta = self.session.samples[1] if theta is None else theta
        joints = joints_from_config(scene.arm, theta[-1])
        self._arm.set_data(joints[:, 0], joints[:, 1])
        tips = tip_from_config(scene.arm, theta)
        self._tip_trace.set_data(tips[:, 0], tips[:, 1])
        trace = wrapped_polyline(theta)
        self._c_trace.set_data(trace[:, 0], trace[:, 1])
        last = wrap(theta[-1])
        self._c_point.set_data([last[0]], [last[1]])
        self._status.set_text(self.status())

    # -- replay -------------------------------------------------------------------------------

    def mark_uncertified(self, record: PathRecord) -> int:
        """Mark the segments of a recording that fail the certified check; return how many.

        Each such segment gets a red cross at its middle in C-space and at its endpoint's
        middle in W-space, drawn with the static panes.
        """
        theta = record.theta
        if len(theta) < 2:
            return 0
        bad = ~segments_are_free(self.session.scene, theta[:-1], theta[1:])
        if bad.any():
            middles = 0.5 * (theta[:-1][bad] + theta[1:][bad])
            self._overlays = [o for o in self._overlays if o[0] != "uncertified"]
            self._overlays.append(("uncertified", middles, "collision"))
            self._redraw_static("")
        return int(bad.sum())

    def replay_frame(self, record: PathRecord, t: float, *, skip_idle: bool = False,
                     uncertified: int = 0) -> int:
        """Show the recording as it was ``t`` seconds of playback in; return the samples shown.

        With ``skip_idle`` pauses longer than `IDLE_GAP_S` take `IDLE_GAP_S` of playback (see
        `playback_times`); the status line gives the recording's own time.
        """
        shown_at = playback_times(record.t, skip_idle)
        count = max(1, int(np.searchsorted(shown_at, t, side="right")))
        self.update_artists(record.theta[:count])
        warning = (f" | {uncertified} segment{'s' if uncertified != 1 else ''} NOT certified "
                   "(red crosses)" if uncertified else "")
        self._status.set_text(f"replay {record.source} | time "
                              f"{record.t[count - 1] - record.t[0]:6.1f} s | "
                              f"sample {count}/{len(record.t)}{warning}")
        self._blit()
        return count

    def start_replay(self, record: PathRecord, speed: float = 1.0, *,
                     skip_idle: bool = True) -> Any:
        """Play a recording back at ``speed`` times real time; return the running timer.

        Segments that fail the certified check are marked first (`mark_uncertified`) and
        counted in the status line.
        """
        uncertified = self.mark_uncertified(record)
        began = time.monotonic()
        timer = self.figure.canvas.new_timer(interval=30)

        def tick() -> None:
            shown = self.replay_frame(record, speed * (time.monotonic() - began),
                                      skip_idle=skip_idle, uncertified=uncertified)
            if shown >= len(record.t):
                timer.stop()

        timer.add_callback(tick)
        timer.start()
        return timer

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
        for artist in (*self._editing, self._arm, self._tip_trace, self._c_trace, self._c_point,
                       self._status, *self.target_entry.artists):
            self.figure.draw_artist(artist)

    def _blit(self) -> None:
        canvas = self.figure.canvas
        if self._background is None or not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()  # also after the window closed: the canvas is then a plain one
            return
        canvas.restore_region(self._background)
        self._draw_moving()
        canvas.blit(self.figure.bbox)
