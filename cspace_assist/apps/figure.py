"""The operator's interactive figure: W-space beside C-space, driven by the mouse and keys.

A thin figure that wires parts with one job each: the session (every rule of teleoperation,
`cspace_assist.operators.session`), a `BlitManager` for the moving artists (arm, traces,
C-point, status line), one tool object per tool (`cspace_assist.apps.tools`: steer, sketch,
polygon, edit), the target box (`TextEntry`) and the replay player (`ReplayPlayer`). It turns
events into calls on those parts and draws; it holds no rules. Controls, as in the paper:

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
- keyboard steering: the arrow keys move the C-point (theta1 right and left, theta2 up and
  down), or the tip in tip mode, at `KEY_RATE_HZ` updates a second while held, under the same
  step rule and refusals; ``k`` switches WASD steering on and off (it takes ``a`` and ``s``
  from the assist and the sketch tool while on);
- sketch (``s``): drag a whole path on the C-space pane, or click waypoints and press
  ``enter``; the session marks where it would collide, offers the shortest collision-free path
  within a corridor round the stroke (so it keeps the stroke's way round the obstacles), and
  ``enter`` executes it under the same rules;
- planners: the keys of the planner registry (``1`` Bug1, ``2`` RRTConnect, ``3`` PRM, ``4``
  the optimum, ``5`` Bug2, ``6`` replanning), each from the current configuration, drawn in
  both panes in its own colour, with its length in the legend;
- environments: ``n`` a new random scene (its seed in the status line); ``o`` then clicks in
  W-space add a polygon's vertices and ``enter`` adds it; in edit mode (``m``) dragging an
  obstacle moves it and ``x`` deletes the one under the pointer. The map is recomputed at once;
  a change that would put an obstacle on the arm is refused by the session. Obstacles keep
  their names (``O3`` stays ``O3`` when ``O2`` is deleted).

In a study's trial (``trial``, a `cspace_assist.operators.console.TrialLock`, whose lock,
clock and messages the figure's `Console` decides) the figure is locked to the trial's control
modes and panes (a W-space trial draws no C-space; the other modes, the tools, the planners,
the target and the environment refuse, saying why), shows the instruction and the time left,
and ends the trial, closing the window, when the target is reached or the time is up.

With autosave, the recording is saved every `AUTOSAVE_EVERY` moves, whenever the target is
reached (by a drag, a sketch or anything else), and before ``r`` or ``n`` start over, as a
separate file ``<record>-1.json``, ``-2``, ...
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from matplotlib.patches import Rectangle

from ..core.arm import joints_from_config, tip_from_config
from ..core.errors import CspaceAssistError
from ..core.path_io import PathRecord
from ..core.torus import wrap, wrapped_polyline
from ..operators.console import Console, TrialLock
from ..operators.session import Edit, OperatorSession
from .blitting import BlitManager
from .plotting import (
    COLOURS,
    obstacle_patch,
    plot_cspace,
    plot_path,
    plot_sensed,
    plot_workspace,
    sensed_title,
)
from .replay import ReplayPlayer
from .tools import EditTool, PolygonTool, SketchTool, SteerTool, Tool
from .widgets import TextEntry

__all__ = ["AUTOSAVE_EVERY", "KEY_RATE_HZ", "KNOWN_INTERVAL_S", "STATUS_INTERVAL_S",
           "TRAJECTORY_LIMITS", "OperatorFigure", "planner_keys"]

#: With autosave, the recording is written after this many new samples.
AUTOSAVE_EVERY = 25
#: With incomplete information, the known map is drawn at most this often while the arm moves,
#: seconds (see `OperatorFigure.known_interval`).
KNOWN_INTERVAL_S = 0.15
#: While the arm moves, the status line's figures (time, length) are drawn at most this often,
#: seconds; a new message at once, and the line as it stands at the end of every drag.
#: Rendering its text took about 40% of a drag step (bench_figure).
STATUS_INTERVAL_S = 0.1
#: The joint limits of the exported trajectory: rad/s and rad/s^2, every joint.
TRAJECTORY_LIMITS = (1.0, 2.0)
_TOOL_KEYS = {"s": "sketch", "o": "polygon", "m": "edit"}
#: Updates a second while a steering key is held.
KEY_RATE_HZ = 20.0
_ARROWS = {"right": (1, 0), "left": (-1, 0), "up": (0, 1), "down": (0, -1)}
_WASD = {"d": (1, 0), "a": (-1, 0), "w": (0, 1), "s": (0, -1)}
_MODES = {"c": "cspace", "j": "joint", "t": "tip"}


#: Keys a trial answers besides steering: undo, WASD steering, close, leave a tool.
_TRIAL_KEYS = {"u", "k", "q", "escape"}


def planner_keys() -> dict[str, tuple[str, str]]:
    """Return the planner keys of the figure: key -> (planner, colour), from the registry."""
    from planners import PLANNERS

    return {p.key: (p.name, p.colour or "#9467bd") for p in PLANNERS.values() if p.key}


def _pane_artists(ax: Any) -> list[Any]:
    """Return what a full draw draws inside the axes ``ax`` but the animated, in its order.

    The axes' background first (a full draw draws it first whatever its z-order), then the
    rest in z-order. A legend placed beside the axes (C-space's) is left out: a layer keeps
    the pixels inside the axes only, so drawing it there would be wasted.
    """
    legend = ax.get_legend()
    beside = legend is not None and legend.get_bbox_to_anchor().x0 >= ax.bbox.x1
    inside = (*ax.images, *ax.lines, *ax.texts, *ax.patches, *ax.collections,
              *ax.spines.values(), *([legend] if legend and not beside else []))
    return [ax.patch, *sorted((a for a in inside if a.get_visible() and not a.get_animated()),
                              key=lambda a: a.get_zorder())]


class OperatorFigure:
    """The interactive figure of one operator session.

    Parameters
    ----------
    session : OperatorSession
    figure : matplotlib Figure, optional
        Drawn into; a new pyplot figure by default (a window, with an interactive backend).
    resolution : int, optional
        Cells of the session's C-space map along each axis.
    record : path-like, optional
        Where `export` writes (JSON, and CSV beside it); ``operator-<scene>.json`` by default.
    autosave : bool
        Save the recording to ``record`` as it grows (every `AUTOSAVE_EVERY` moves and when
        the target is reached), so that a crash or a closed window loses nothing.
    show_world : bool
        With incomplete information (the scene's ``information``), also draw the obstacles
        the arm has not sensed, faintly (for teaching); by default W-space shows only what
        the arm sensed, and C-space what the operator knows (`OperatorSession.known`): fog
        where nothing is known, known blocked dark, known free white.

    Attributes
    ----------
    tool : Tool
        The active tool; ``tool.name`` is ``"steer"``, ``"sketch"``, ``"polygon"`` or
        ``"edit"``.
    message : str
        The last message of the status line.
    arm, tip_trace, c_trace, c_point, status : matplotlib artists
        What moves: the arm, its endpoint's trace, the C-space trace, the C-point, the status
        line; with incomplete information also the C-space image and ``sensed``, the sensed
        obstacle parts in W-space.
    """

    def __init__(self, session: OperatorSession, figure: Any = None, *,
                 resolution: int | None = None, record: str | os.PathLike[str] | None = None,
                 autosave: bool = False, show_world: bool = False,
                 trial: TrialLock | None = None):
        if figure is None:
            import matplotlib.pyplot as plt

            figure = plt.figure(figsize=(12, 6.4))
        self.session = session
        if resolution is not None:
            session.resolution = resolution
        self.figure = figure
        self.record = Path(record) if record else Path(f"operator-{session.scene.name}.json")
        #: The interface's decisions: the trial's lock and clock, the messages.
        self.console = Console(session, trial=trial)
        self._window_title = ""
        self.autosave = autosave
        self.show_world = show_world
        self._saved_at = 0
        self._kept = 0  # attempts kept as separate files before r or n
        self._random_seed = 0
        self._overlays: list[tuple[str, np.ndarray, str]] = []
        self._dragged: list[Any] = []  # an obstacle's patches while it is dragged
        self._own_keys_only(figure)
        self.ax_w, self.ax_c = figure.subplots(1, 2)
        figure.subplots_adjust(left=0.06, right=0.84, bottom=0.2, top=0.92, wspace=0.3)
        self.ax_w.format_coord = lambda x, y: f"x={x:.3f}, y={y:.3f}"
        self.ax_c.format_coord = self._cspace_coord
        colour = COLOURS["arm"]
        (self.arm,) = self.ax_w.plot([], [], "-o", color=colour, lw=3, ms=5)
        (self.tip_trace,) = self.ax_w.plot([], [], ":", color=colour, lw=1)
        (self.c_trace,) = self.ax_c.plot([], [], "-", color=colour, lw=1.5)
        (self.c_point,) = self.ax_c.plot([], [], "o", color=colour, ms=8, mec="white")
        # The status line is part of the background: an opaque strip and the text over it,
        # drawn into the blitted background when it is due (`_status_layer`).
        self._status_strip = figure.add_artist(Rectangle(
            (0.0, 0.02), 1.0, 0.05, transform=figure.transFigure,
            facecolor=figure.get_facecolor(), edgecolor="none", zorder=2.9))
        self.status = figure.text(0.06, 0.04, "", fontsize=10, family="monospace", zorder=3)
        self.status_interval = STATUS_INTERVAL_S
        self._status_at = -np.inf
        self._status_drawn: tuple[str, str] | None = None  # (text, message) drawn
        self.blit = BlitManager(figure, self.arm, self.tip_trace, self.c_trace, self.c_point)
        self.sensed: Any = None
        #: With incomplete information, the known map is drawn at most this often, seconds
        #: (and at the end of every drag): it changes with almost every update of a drag.
        self.known_interval = KNOWN_INTERVAL_S
        self._known_at = -np.inf
        self._known_drawn: tuple[Any, ...] | None = None  # (map, updates, theta3 cell) drawn
        self._draw_panes()
        self._buttons = self._make_buttons()
        self.target_entry = TextEntry(figure.add_axes((0.74, 0.09, 0.16, 0.05)),
                                      "target x, y", self.type_target, self.blit)
        self.key_rate = KEY_RATE_HZ
        self.tools: dict[str, Tool] = {tool.name: tool for tool in (
            SteerTool(self), SketchTool(self), PolygonTool(self), EditTool(self))}
        self.tool: Tool = self.tools["steer"]
        canvas = figure.canvas
        #: Steering keys held down, the WASD switch, and the updates a second while held.
        self.held: set[str] = set()
        self.wasd = False
        self._key_moved_at = -np.inf
        self._key_timer = canvas.new_timer(interval=int(1000 / KEY_RATE_HZ))
        self._key_timer.add_callback(self.key_tick)
        if trial is not None:
            figure.suptitle(trial.instruction, fontsize=12)
            if not self.console.shows("cspace"):  # W-space control: no C-space at all
                for artist in (self.ax_c, self.c_trace, self.c_point):
                    artist.set_visible(False)
            for widget in (*self._buttons, self.target_entry):
                widget.ax.set_visible(False)
            self._trial_timer = canvas.new_timer(interval=250)
            self._trial_timer.add_callback(self.trial_tick)
            self._trial_timer.start()
        self._title_window()
        self._connections = [
            canvas.mpl_connect("button_press_event", self.on_press),
            canvas.mpl_connect("motion_notify_event", self.on_motion),
            canvas.mpl_connect("button_release_event", self.on_release),
            canvas.mpl_connect("key_press_event", self.on_key),
            canvas.mpl_connect("key_release_event", self.on_key_release),
        ]
        self.show()

    @staticmethod
    def _own_keys_only(figure: Any) -> None:
        """Disconnect matplotlib's key handler from this figure (nothing process-wide changes)."""
        manager = getattr(figure.canvas, "manager", None)
        handler = getattr(manager, "key_press_handler_id", None)
        if handler is not None:
            figure.canvas.mpl_disconnect(handler)
            manager.key_press_handler_id = None

    def _cspace_coord(self, x: float, y: float) -> str:
        """Return the toolbar's text over C-space: the angles and where the tip would be."""
        q = np.array([x, y, *self.session.config[2:]])
        tip = tip_from_config(self.session.scene.arm, q)
        return f"θ1={x:.3f}, θ2={y:.3f} rad; tip at ({tip[0]:.3f}, {tip[1]:.3f})"

    def _make_buttons(self) -> list[Any]:
        """Make the buttons under the panes."""
        from matplotlib.widgets import Button

        actions: list[tuple[str, Callable[[], None]]] = [
            ("C-space", lambda: self.set_mode("cspace")), ("Joint", lambda: self.set_mode("joint")),
            ("Tip", lambda: self.set_mode("tip")), ("Undo", self.undo), ("Reset", self.reset),
            ("Export", self.export)]
        buttons = []
        for i, (label, action) in enumerate(actions):
            button = Button(self.figure.add_axes((0.06 + 0.1 * i, 0.09, 0.09, 0.05)), label)
            button.on_clicked(lambda _, act=action: act())
            buttons.append(button)
        return buttons

    @property
    def cmap(self) -> Any:
        """Return the session's C-space map, the one drawn."""
        return self.session.cmap

    # -- events -------------------------------------------------------------------------------

    def on_press(self, event: Any) -> None:
        """Give the keyboard to the target box on a click in it; else pass the press on."""
        if self.console.over or self.tool.interrupt():
            return
        self.target_entry.click(self.trial is None and event.inaxes is self.target_entry.ax)
        toolbar = getattr(self.figure.canvas, "toolbar", None)
        if toolbar is not None and toolbar.mode:
            return  # the toolbar's pan or zoom has the mouse
        if event.inaxes is None and not self.ax_c.get_visible() and self.ax_c.bbox.contains(
                event.x, event.y):
            self.say("C-space is not shown in this trial: steer the arm in W-space")
            return
        if event.xdata is None or event.inaxes not in (self.ax_w, self.ax_c):
            return
        self.tool.press(event, np.array([event.xdata, event.ydata]))

    def on_motion(self, event: Any) -> None:
        """Pass a pointer motion over the panes on to the tool."""
        if event.xdata is not None and event.inaxes in (self.ax_w, self.ax_c):
            self.tool.motion(event, np.array([event.xdata, event.ydata]))

    def on_release(self, event: Any) -> None:
        """Pass a release on to the tool (also off the panes: that ends a drag there).

        What became known during the drag, and the status line as it stands, are drawn now.
        """
        self.tool.release(event)
        layer = self._status_layer(now=True)
        if self.incomplete and self.sensed is not None:
            if self._update_known(self.session.samples[1], now=True, also=layer):
                return
        if layer:
            self.blit.draw_into_background(layer)

    def on_key(self, event: Any) -> None:
        """Answer the figure's keys (see the module docstring); typed text goes to the box."""
        key = event.key
        if key is None or self.console.over or self.tool.interrupt() or self.target_entry.key(key):
            return
        if self.trial is not None and key not in (*self._steering_keys(), *_TRIAL_KEYS):
            if key not in _MODES:
                self.say(f"not during a trial ({' and '.join(self.trial.modes)}; arrows "
                         "steer, u undoes)")
                return
            if not self.allows(_MODES[key]):
                return
        if key in self._steering_keys():
            self.held.add(key)
            self.key_tick(pressed=True)
            self._key_timer.start()
            return
        actions: dict[str, Callable[[], None]] = {
            "escape": lambda: self.use("steer"), "q": self.close, "a": self.toggle_assist,
            "u": self.undo, "r": self.reset, "e": self.export, "n": self.random_scene,
            "k": self.toggle_wasd}
        if key in _MODES:
            self.set_mode(_MODES[key])
        elif key in actions:
            actions[key]()
        elif key in _TOOL_KEYS:
            self.use("steer" if self.tool.name == _TOOL_KEYS[key] else _TOOL_KEYS[key])
        elif key == "x" and event.inaxes is self.ax_w and event.xdata is not None:
            index = self.obstacle_at(np.array([event.xdata, event.ydata]))
            if index is not None:
                self.edit(lambda s: s.delete_obstacle(index))
        elif key in planner_keys():
            self.run_planner(*planner_keys()[key])
        else:
            self.tool.key(key)

    def on_key_release(self, event: Any) -> None:
        """Stop steering with a key when it is let go."""
        self.held.discard(event.key)
        if not self.held:
            self._key_timer.stop()

    def _steering_keys(self) -> dict[str, tuple[int, int]]:
        return {**_ARROWS, **(_WASD if self.wasd else {})}

    def key_tick(self, *, pressed: bool = False) -> None:
        """Make one update in the direction of the keys held, at most `key_rate` a second.

        A key just ``pressed`` always moves once: three quick presses are three updates, even
        when the window handles them in one burst; the timer's ticks while a key is held keep
        to the rate.
        """
        keys = self._steering_keys()
        held = [keys[k] for k in self.held if k in keys]
        now = time.monotonic()
        if not held or (not pressed and now - self._key_moved_at < 0.8 / self.key_rate):
            return  # the timer's jitter
        self._key_moved_at = now
        move = self.session.request_direction(np.sum(held, axis=0))
        self.say(move.message)

    def toggle_wasd(self) -> None:
        """Switch WASD steering on or off (on, ``a`` and ``s`` steer instead)."""
        self.wasd = not self.wasd
        self.held.clear()
        self.say("WASD steering on (k: off, a and s back to assist and sketch)" if self.wasd
                 else "WASD steering off")

    # -- actions ------------------------------------------------------------------------------

    def use(self, name: str, *, announce: bool = True) -> None:
        """Switch to the tool ``name``, leaving the one in use (its clicks and marks go).

        ``announce`` says so in the status line (and redraws the marks taken away).
        """
        self.tool.leave()
        self.tool = self.tools[name]
        if announce:
            self._after_leaving(f"{name} tool")

    @property
    def trial(self) -> TrialLock | None:
        """Return the study trial the figure runs, or None (`Console.trial`)."""
        return self.console.trial

    def allows(self, mode: str) -> bool:
        """Return whether the control ``mode`` may be used now (the console says why not)."""
        if self.console.allows(mode):
            return True
        self.show()
        return False

    def trial_tick(self) -> None:
        """Advance the trial's clock; when it ends, stop and close the window."""
        if self.console.tick():
            self._trial_timer.stop()
            self._key_timer.stop()
            self.show()
            self.close()
        elif self.trial is not None and not self.console.over:
            self.show()  # the countdown is its own field: a message beside it stays

    def set_mode(self, mode: str) -> None:
        """Choose the control mode; a tool in use is left."""
        if not self.allows(mode):
            return
        self.session.set_mode(mode)
        self.tool.leave()
        self.tool = self.tools["steer"]
        self._after_leaving(f"{mode} mode")

    def toggle_assist(self) -> None:
        """Switch the assist (sliding along obstacles) on or off."""
        self.session.assist = not self.session.assist
        self.say(f"assist {'on' if self.session.assist else 'off'}")

    def undo(self) -> None:
        """Move back one move (the session says how far)."""
        self.say(self.session.undo().message)

    def reset(self) -> None:
        """Start over at the scene's start, keeping the attempt so far (with autosave)."""
        if self.trial is not None:
            self.say("not during a trial")
            return
        kept = self._keep_attempt()
        self.session.reset()
        self._saved_at = 0
        self.say("back at the start" + kept)

    def close(self) -> None:
        """Close the window (with ``--record``, the command saves on close)."""
        import matplotlib.pyplot as plt

        plt.close(self.figure)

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

    def type_target(self, text: str) -> None:
        """Set the target from typed text ``"x, y"`` (scene units; a space also separates)."""
        try:
            point = np.array([float(v) for v in text.replace(",", " ").split()])
        except ValueError:
            point = np.empty(0)
        if point.shape != (2,) or not np.isfinite(point).all():
            self.say(f"target: type two numbers, x and y, not {text!r}")
            return
        self.set_target(point)

    def set_target(self, point: np.ndarray) -> None:
        """Make the endpoint position ``point`` the target (the session refuses a collision)."""
        try:
            self.session.set_target_xy(point)
        except CspaceAssistError as exc:
            self.say(str(exc))
            return
        self.target_entry.set_text(f"{point[0]:.3g}, {point[1]:.3g}")
        self.redraw("target set")

    def export(self) -> list[Path]:
        """Write the recording as JSON at ``record``, CSV and a joint trajectory beside it.

        The trajectory (``<record>.traj.json``) is the recorded path timed under
        `TRAJECTORY_LIMITS` (`cspace_assist.core.trajectory`). Returns the paths written.
        """
        from ..core.trajectory import write_trajectory

        files = [self.record, self.record.with_suffix(".csv")]
        try:
            for file in files:
                self.session.export(file)
        except (CspaceAssistError, OSError) as exc:
            self.say(f"not exported: {exc}")
            return []
        self._saved_at = self.session.sample_count
        trajectory = self.record.with_suffix(".traj.json")
        try:
            write_trajectory(trajectory, self.session.scene, self.session.samples[1],
                             *TRAJECTORY_LIMITS)
            files.append(trajectory)
        except (CspaceAssistError, OSError) as exc:
            self.say(f"exported {files[0]} and {files[1].name}; no trajectory: {exc}")
            return files
        self.say(f"exported {files[0]}, {files[1].name} and {trajectory.name}")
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
                self.console.say(f"autosave failed: {exc}")

    def run_planner(self, name: str, colour: str = "#9467bd") -> None:
        """Plan from here with ``name`` and draw the path in its colour, its length in the legend.

        Running a planner again replaces its own path only.
        """
        from planners import PLANNERS

        result = self.session.plan_from_here(name, **PLANNERS[name].pick(seed=0, time_limit=2.0))
        self._overlays = [o for o in self._overlays if not o[0].startswith(f"{name}:")]
        if not result.succeeded:
            self.redraw(f"{name}: {result.status}")
            return
        self.set_overlay(f"{name}: {result.path_length:.2f} rad", result.path, colour)
        self.redraw(f"{name}: {result.path_length:.3f} rad (you so far: "
                    f"{self.session.path_length:.3f} rad)")

    def random_scene(self) -> None:
        """Replace the scene by a new seeded random one and start over."""
        from ..core.random_scene import random_scene

        kept = self._keep_attempt()
        self._random_seed += 1
        self.tool.leave()
        self.tool = self.tools["steer"]
        scene = random_scene(self._random_seed, 8, arm=self.session.scene.arm)
        self.session.replace_scene(scene.replace(information=self.session.scene.information))
        self._saved_at = 0
        self._overlays = []
        self.target_entry.set_text("")
        self.redraw(f"random scene, seed {self._random_seed}" + kept)

    # -- the environment ----------------------------------------------------------------------

    def obstacle_at(self, point: np.ndarray) -> int | None:
        """Return the index of the obstacle within 0.05 of a W-space point, or None."""
        here = shapely.Point(point)
        hits = [i for i, g in enumerate(self.session.scene.obstacles) if g.distance(here) < 0.05]
        return hits[0] if hits else None

    def edit(self, change: Callable[[OperatorSession], Edit]) -> bool:
        """Make an edit of the environment through the session; redraw if it was accepted."""
        done = change(self.session)
        if done.accepted:
            self.redraw(done.message)
        else:
            self.say(done.message)
        return done.accepted

    def begin_drag(self, index: int) -> None:
        """Blit obstacle ``index`` and the map while they are dragged: draw the rest once."""
        patches = [p for p in self.ax_w.patches if p.get_gid() == f"obstacle-{index}"]
        self._dragged = patches
        self.blit.add(*patches, self.ax_c.images[0])
        self.figure.canvas.draw()

    def drag_obstacle(self, index: int, offset: np.ndarray) -> bool:
        """Move a dragged obstacle by ``offset`` through the session; blit it and the new map."""
        done = self.session.move_obstacle(index, offset)
        if not done.accepted:
            self.say(done.message)
            return False
        self.ax_c.images[0].set_data(self._drawn_map())
        self.blit.remove(*self._dragged)
        for patch in self._dragged:
            patch.remove()
        self._dragged = [self.ax_w.add_patch(obstacle_patch(poly, index))
                         for poly in shapely.get_parts(self.session.scene.obstacles[index])]
        self.blit.add(*self._dragged)
        self.say(done.message)
        return True

    def end_drag(self) -> None:
        """Put the dragged obstacle and the map back into the static background."""
        self.blit.remove(*self._dragged, *([] if self.incomplete else self.ax_c.images[:1]))
        self._dragged = []

    # -- drawing ------------------------------------------------------------------------------

    def set_overlay(self, kind: str, path: np.ndarray, colour: str) -> None:
        """Draw ``path`` (K, n) over both panes from the next redraw; "collision" draws crosses."""
        self._overlays.append((kind, np.asarray(path, dtype=float), colour))

    def clear_overlays(self, *kinds: str) -> None:
        """Stop drawing the overlays of these kinds (from the next redraw)."""
        self._overlays = [o for o in self._overlays if o[0] not in kinds]

    def _after_leaving(self, message: str) -> None:
        """Redraw the panes if leaving a tool took marks away, else only the status line."""
        drawn = {line.get_label() for line in self.ax_c.lines}
        kept = {o[0] for o in self._overlays}
        if {"stroke", "offer"} & drawn - kept:
            self.redraw(message)
        else:
            self.say(message)

    @property
    def incomplete(self) -> bool:
        """Return whether the operator sees only what the arm sensed (the scene's model)."""
        return self.session.scene.information.model != "complete"

    def _draw_panes(self) -> None:
        """Draw W-space and C-space (the map, or what is known of it) into cleared axes.

        With incomplete information the known map and the sensed obstacle parts change as the
        arm moves, so they are blitted, with everything drawn over the map in C-space.
        """
        scene = self.session.scene
        theta3 = float(self.session.config[2]) if scene.arm.dof == 3 else None
        world = "shown" if not self.incomplete else "faint" if self.show_world else "hidden"
        plot_workspace(scene, self.ax_w, labels=self.session.obstacle_names, world=world)
        known = self.session.known if self.incomplete else None
        plot_cspace(self.session.cmap, self.ax_c, theta3=theta3, known=known)
        self.sensed, self._known_drawn = None, None
        if known is not None:
            self.sensed = plot_sensed(known, self.ax_w)
            self.ax_w.set_title(sensed_title(scene, known))
            self._known_drawn = (known, known.updates, self._theta3_cell(theta3))

    def _theta3_cell(self, theta3: float | None) -> int:
        """Return the map's cell of ``theta3`` (0 for two links): which slice is drawn."""
        if theta3 is None:
            return 0
        return self.session.cmap.cells_of(np.array([[0.0, 0.0, theta3]]))[0, 2]

    def _drawn_map(self, theta3: float | None = None) -> np.ndarray:
        """Return the C-space image's data: the map's slice (transposed) or what is known."""
        from .plotting import cspace_slice, known_image

        here = float(self.session.config[-1]) if theta3 is None else theta3
        if self.incomplete:
            return known_image(self.session.known, here)
        return cspace_slice(self.session.cmap, here).T

    def _status_layer(self, *, now: bool = False) -> tuple[Any, list[Any]] | None:
        """Return the status line as a layer to draw into the background, when it is due.

        Due when its text differs from the one drawn and either a new message came, or
        ``now``, or `status_interval` seconds have passed since it was last drawn; None
        otherwise (the artist holds the text all the same, for a full draw).
        """
        text = self.status.get_text()
        if self._status_drawn is not None and text == self._status_drawn[0]:
            return None
        clock = time.monotonic()
        fresh = self._status_drawn is None or self.message != self._status_drawn[1]
        if not (now or fresh) and clock - self._status_at < self.status_interval:
            return None
        self._status_drawn, self._status_at = (text, self.message), clock
        return (self._status_strip.get_window_extent(), [self._status_strip, self.status])

    def _update_known(self, theta: np.ndarray, *, now: bool = False,
                      also: tuple[Any, list[Any]] | None = None) -> bool:
        """Draw what became known since it was last drawn (incomplete information).

        At most every `known_interval` seconds unless ``now``: the image and what lies over it
        in C-space, and the sensed parts in W-space, are drawn into the blitted background
        (`BlitManager.draw_into_background`), with the layer ``also`` if given (the status
        line). Returns whether it drew (and blitted).
        """
        known = self.session.known
        theta3 = float(theta[-1][2]) if len(theta[-1]) == 3 else None
        drawn = (known, known.updates, self._theta3_cell(theta3))
        clock = time.monotonic()
        if drawn == self._known_drawn or (not now and clock - self._known_at < self.known_interval):
            return False
        self._known_drawn, self._known_at = drawn, clock
        image = self.ax_c.images[0]
        image.set_data(self._drawn_map(theta3))
        self.sensed.remove()
        self.sensed = plot_sensed(known, self.ax_w)
        title = sensed_title(self.session.scene, known)
        retitled = title != self.ax_w.get_title()  # rarely: once per obstacle first sensed
        self.ax_w.title.set_text(title)
        self.blit.draw_into_background((self.ax_c.bbox, _pane_artists(self.ax_c)),
                                       (self.ax_w.bbox, _pane_artists(self.ax_w)),
                                       *([self._title_layer(self.ax_w)] if retitled else []),
                                       *([also] if also else []))
        return True

    def _title_layer(self, ax: Any) -> tuple[Any, list[Any]]:
        """Return a pane's title as a layer: an opaque strip above the pane, and the title.

        The strip (not part of the figure, so a full draw never draws it) clears the old
        title's pixels, however long it was; it starts 2 pixels above the pane, clear of the
        top spine's antialiased row (drawn twice, it would darken).
        """
        from matplotlib.transforms import IdentityTransform

        box = ax.bbox  # display pixels
        strip = Rectangle((box.x0, box.y1 + 2), box.width, 0.06 * self.figure.bbox.height,
                          transform=IdentityTransform(), facecolor=self.figure.get_facecolor(),
                          edgecolor="none")
        strip.set_figure(self.figure)
        return strip.get_window_extent(), [strip, ax.title]

    def redraw(self, message: str) -> None:
        """Redraw both panes (obstacles, map, poses, overlays) and the moving artists."""
        for ax, moving in ((self.ax_w, (self.arm, self.tip_trace)),
                           (self.ax_c, (self.c_trace, self.c_point))):
            ax.cla()
            for line in moving:
                ax.add_line(line)
        scene = self.session.scene
        for kind, path, colour in self._overlays:
            if colour == "collision":
                marks = wrap(path)
                self.ax_c.plot(marks[:, 0], marks[:, 1], "x", color=COLOURS["target"], ms=6,
                               label=kind)
            else:
                plot_path(scene, path, self.ax_w, self.ax_c, colour=colour, label=kind)
        self._draw_panes()
        self._title_window()
        if any(":" in kind for kind, _, _ in self._overlays):  # planners: name them
            self.ax_c.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                             borderaxespad=0)
        self.console.say(message)
        self._autosave()
        self.show()
        self.figure.canvas.draw_idle()

    def _title_window(self) -> None:
        """Name the scene in the window's title (a new scene after ``n`` renames it).

        Only when the name changed: a window manager may redraw the window for a new title.
        """
        manager = getattr(self.figure.canvas, "manager", None)
        title = f"cspace-assist: {self.session.scene.name}"
        if manager is not None and title != self._window_title:
            manager.set_window_title(title)
            self._window_title = title

    @property
    def message(self) -> str:
        """Return the status line's message (`Console.message`)."""
        return self.console.message

    def say(self, message: str) -> None:
        """Put ``message`` in the status line (`Console.say`) and redraw what moves."""
        self.console.say(message)
        self._autosave()
        self.show()

    def status_text(self) -> str:
        """Return the status line (`Console.status_fields`), fields joined by bars."""
        known = self.session.known.known_fraction if self.incomplete else None
        return " | ".join(self.console.status_fields(known))

    def show(self, theta: np.ndarray | None = None, status: str | None = None) -> None:
        """Draw the moving artists for a recording (N, n), the session's by default; blit."""
        scene = self.session.scene
        theta = self.session.samples[1] if theta is None else theta
        joints = joints_from_config(scene.arm, theta[-1])
        self.arm.set_data(joints[:, 0], joints[:, 1])
        tips = tip_from_config(scene.arm, theta)
        self.tip_trace.set_data(tips[:, 0], tips[:, 1])
        trace = wrapped_polyline(theta[:, :2])
        self.c_trace.set_data(trace[:, 0], trace[:, 1])
        last = wrap(theta[-1])
        self.c_point.set_data([last[0]], [last[1]])
        self.status.set_text(self.status_text() if status is None else status)
        layer = self._status_layer()
        if self.incomplete and self.sensed is not None:
            if self._update_known(theta, also=layer):
                return
        elif scene.arm.dof == 3 and self.ax_c.images:  # the slice at the arm's theta3
            drawn = self._drawn_map(float(theta[-1][2]))
            image = self.ax_c.images[0]
            if not np.array_equal(image.get_array(), drawn):
                image.set_data(drawn)
                self.figure.canvas.draw_idle()
                return
        if layer:
            self.blit.draw_into_background(layer)  # and the moving artists over it
            return
        self.blit.update()

    # -- replay -------------------------------------------------------------------------------

    def start_replay(self, record: PathRecord, speed: float = 1.0, *,
                     skip_idle: bool = True) -> Any:
        """Play a recording back at ``speed`` times real time; return the running timer.

        Segments that fail the certified check are marked and counted in the status line.
        """
        player = ReplayPlayer(self, record, skip_idle=skip_idle)
        if player.uncertified:
            self.redraw("")
        return player.start(speed)
