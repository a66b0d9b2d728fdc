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
- keys: ``c``, ``j``, ``t`` choose the mode, ``a`` toggles the assist, ``u`` undoes, ``r``
  starts over, ``e`` exports; the buttons under the panes do the same;
- sketch (``s``): drag a whole path on the C-space pane, or click waypoints and press
  ``enter``; the computer marks where it would collide, offers the shortest collision-free path
  within a corridor round the stroke (so it keeps the stroke's way round the obstacles), and
  ``enter`` executes it under the same rules;
- planners: ``1`` Bug1, ``2`` RRTConnect, ``3`` PRM, ``4`` the optimum, each from the current
  configuration, drawn in both panes with its length beside the operator's;
- environments: ``n`` a new random scene (its seed in the status line); ``o`` then clicks in
  W-space add a polygon's vertices and ``enter`` adds it; in edit mode (``m``) dragging an
  obstacle moves it and ``x`` deletes the one under the pointer. The map is recomputed at once;
  a change that would put an obstacle on the arm is refused.
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from .arm import joints_from_config, tip_from_config
from .cspace_map import compute_cspace
from .errors import CspaceAssistError
from .path_io import PathRecord
from .plotting import COLOURS, obstacle_patch, plot_cspace, plot_path, plot_workspace
from .session import OperatorSession
from .torus import unwrap_path, wrap, wrapped_polyline

__all__ = ["AUTOSAVE_EVERY", "KEYS", "OperatorFigure"]

#: With autosave, the recording is written after this many new samples.
AUTOSAVE_EVERY = 25
#: The keys the figure answers; matplotlib's own bindings of them (save, zoom, back, home...)
#: are switched off, so that ``s`` does not open a file dialog.
KEYS = ("c", "j", "t", "a", "u", "r", "e", "s", "o", "m", "x", "n", "enter", "1", "2", "3", "4")
#: Updates made for one pointer event while dragging: the arm keeps up with a moving pointer,
#: each update still at most one step.
_UPDATES_PER_EVENT = 8


def _release_keys() -> None:
    """Remove the figure's keys from matplotlib's default key bindings."""
    import matplotlib

    for name, keys in matplotlib.rcParams.items():
        if name.startswith("keymap.") and any(k in KEYS for k in keys):
            matplotlib.rcParams[name] = [k for k in keys if k not in KEYS]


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
        self.tool = "steer"  # or "sketch", "polygon", "edit"
        self._stroke: list[np.ndarray] = []
        self._waypoints: list[np.ndarray] = []  # clicked in sketch mode, checked on enter
        self._vertices: list[np.ndarray] = []
        self._offer: np.ndarray | None = None
        self._grab: tuple[int, np.ndarray] | None = None
        self._overlays: list[tuple[str, np.ndarray, str]] = []
        self._random_seed = 0
        self._editing: list[Any] = []  # artists blitted while an obstacle is dragged
        _release_keys()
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
        self._buttons, self._target_box = self._make_controls()
        canvas = figure.canvas
        self._connections = [
            canvas.mpl_connect("button_press_event", self.on_press),
            canvas.mpl_connect("motion_notify_event", self.on_motion),
            canvas.mpl_connect("button_release_event", self.on_release),
            canvas.mpl_connect("key_press_event", self.on_key),
            canvas.mpl_connect("draw_event", self._on_draw),
        ]
        self.update_artists()

    def _make_controls(self) -> tuple[list[Any], Any]:
        """Make the buttons under the panes and the box to type a target in."""
        from matplotlib.widgets import Button, TextBox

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
        box = TextBox(self.figure.add_axes((0.74, 0.09, 0.16, 0.05)), "target x, y ",
                      textalignment="center")
        box.on_submit(self.type_target)
        return buttons, box

    # -- events -------------------------------------------------------------------------------

    def on_press(self, event: Any) -> None:
        """Start a drag in C-space or W-space, or set the target with shift-click."""
        if event.xdata is None:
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
        """Handle the keyboard: c, j, t (modes), a (assist), u (undo), r (reset), e (export)."""
        key = event.key
        if self._target_box.capturekeystrokes:  # the keys are typing a target
            return
        if key in ("c", "j", "t"):
            self.set_mode({"c": "cspace", "j": "joint", "t": "tip"}[key])
        elif key == "a":
            self.session.assist = not self.session.assist
            self._after(f"assist {'on' if self.session.assist else 'off'}")
        elif key == "u":
            self._after(self.session.undo().message)
        elif key == "r":
            self._reset()
        elif key == "e":
            self.export()
        elif key in ("s", "o", "m"):
            tool = {"s": "sketch", "o": "polygon", "m": "edit"}[key]
            self.tool = "steer" if self.tool == tool else tool
            self._vertices, self._waypoints = [], []
            self._after(f"{self.tool} tool")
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
        elif key in ("1", "2", "3", "4"):
            self.run_planner({"1": "bug1", "2": "rrtconnect", "3": "prm", "4": "optimal"}[key])

    # -- actions ------------------------------------------------------------------------------

    def _reset(self) -> None:
        self.session.reset()
        self._saved_at = 0
        self._after("back at the start")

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

        from .collision import are_free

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
        """Execute the offered path under the session's rules."""
        moves = self.session.execute(self._offer)
        self._offer = None
        self._overlays = [o for o in self._overlays if o[0] not in ("stroke", "offer")]
        refused = [m for m in moves if not m.accepted]
        self._redraw_static(refused[0].message if refused else "followed the offered path")

    def run_planner(self, name: str) -> None:
        """Run a planner from the current configuration and draw its path in both panes."""
        from planners import plan

        scene = self.session.scene.starting_at(self.session.config)
        result = plan(scene, name, seed=0, time_limit=2.0, resolution=self.cmap.resolution)
        self._overlays = [o for o in self._overlays if o[0] != "planner"]
        if result.succeeded:
            self._overlays.append(("planner", result.path, "#7b3294"))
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
        from .collision import is_free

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
        return self._change_obstacles((*self.session.scene.obstacles, polygon), "polygon added")

    def move_obstacle(self, index: int, offset: np.ndarray, live: bool = False) -> bool:
        """Move obstacle ``index`` by ``offset`` (scene units); see `_change_obstacles`."""
        from shapely import affinity

        obstacles = list(self.session.scene.obstacles)
        obstacles[index] = affinity.translate(obstacles[index], *offset)
        return self._change_obstacles(tuple(obstacles), f"obstacle O{index + 1} moved", live)

    def delete_obstacle(self, index: int) -> bool:
        """Remove obstacle ``index``."""
        obstacles = [g for i, g in enumerate(self.session.scene.obstacles) if i != index]
        return self._change_obstacles(tuple(obstacles), f"obstacle O{index + 1} deleted")

    def random_scene(self) -> None:
        """Replace the scene by a new seeded random one and start over."""
        from .random_scene import random_scene

        self._random_seed += 1
        scene = random_scene(self._random_seed, 8, arm=self.session.scene.arm)
        self.session.scene = scene
        self.session.reset()
        self._overlays = []
        self.cmap = compute_cspace(scene, self.cmap.resolution)
        self._redraw_static(f"random scene, seed {self._random_seed}")

    def _redraw_static(self, message: str) -> None:
        """Redraw both panes (obstacles, map, poses, overlays) and the moving artists."""
        self.cmap = dataclasses.replace(self.cmap, scene=self.session.scene)
        for ax, moving in ((self.ax_w, (self._arm, self._tip_trace)),
                           (self.ax_c, (self._c_trace, self._c_point))):
            ax.cla()
            for line in moving:
                ax.add_line(line)
        plot_workspace(self.session.scene, self.ax_w)
        plot_cspace(self.cmap, self.ax_c)
        for kind, path, colour in self._overlays:
            if colour == "collision":
                marks = wrap(path)
                self.ax_c.plot(marks[:, 0], marks[:, 1], "x", color=COLOURS["target"], ms=6)
            else:
                plot_path(self.session.scene, path, self.ax_w, self.ax_c, colour=colour,
                          label=kind)
        self.message = message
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

    def replay_frame(self, record: PathRecord, t: float) -> int:
        """Show the recording as it was ``t`` seconds in; return the samples shown."""
        count = max(1, int(np.searchsorted(record.t - record.t[0], t, side="right")))
        self.update_artists(record.theta[:count])
        self._status.set_text(f"replay {record.source} | time {t:6.1f} s | "
                              f"sample {count}/{len(record.t)}")
        self._blit()
        return count

    def start_replay(self, record: PathRecord, speed: float = 1.0) -> Any:
        """Play a recording back in real time times ``speed``; return the running timer."""
        began = time.monotonic()
        timer = self.figure.canvas.new_timer(interval=30)

        def tick() -> None:
            shown = self.replay_frame(record, speed * (time.monotonic() - began))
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
                       self._status):
            self.figure.draw_artist(artist)

    def _blit(self) -> None:
        canvas = self.figure.canvas
        if self._background is None or not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()  # also after the window closed: the canvas is then a plain one
            return
        canvas.restore_region(self._background)
        self._draw_moving()
        canvas.blit(self.figure.bbox)
