"""The operator's interactive figure: W-space beside C-space, drawn from the console's view.

The figure turns matplotlib's events into the inputs of an operator console
(`cspace_assist.operators.console.Console`: press, drag and release on a named pane, keys,
ticks, and the commands of its buttons and target box) and draws the console's `View` with
`cspace_assist.apps.plotting` and a `BlitManager` for what moves (arm, traces, C-point, status
line). Every decision (the tools, the trial's lock and clock, the recording, the messages) is
the console's and every rule the session's; the figure holds drawing state only. Controls, as
in the paper (the keys are the key registry's, `cspace_assist.operators.keymap`):

- press and drag in the C-space pane: the C-point follows the pointer under the step limit and
  the collision rule, wrapping across the square's edges;
- in the W-space pane, the left button near a joint turns that joint toward the pointer
  (joint mode) and the middle button drags the endpoint (tip mode); in tip mode the left button
  drags the endpoint too;
- shift-click in W-space, or ``x, y`` typed in the target box, sets the target to that
  endpoint position (refused where the arm would collide with either elbow);
- the buttons under the panes choose the mode, undo, reset and export. No key of
  matplotlib's own acts in this figure (its key handler is disconnected for this figure only).

In a study's trial (the console's `TrialLock`) the figure draws the trial's panes only (a
W-space trial draws no C-space, nor its toolbar readout), no buttons and no target box, the
instruction above the panes and the time left in the status line, and closes when the trial
ends. A replay (a `ReplayConsole`) shows no controls either.
"""

from __future__ import annotations

import functools
import math
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import shapely
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.text import Text
from matplotlib.transforms import Bbox, IdentityTransform

from ..core.arm import joints_from_config, tip_from_config
from ..core.cspace_map import slice_cells
from ..core.scene import target_configs
from ..core.torus import short_difference, wrap, wrapped_polyline
from ..operators.console import Console
from ..operators.replay import ReplayConsole
from ..operators.view import Overlay, View
from .blitting import BlitManager
from .plotting import (
    COLOURS,
    OVERVIEW_SLICES,
    WRAP_MARKS_GID,
    WRAP_MARKS_REACH_PT,
    cspace_title,
    joint_label,
    obstacle_patch,
    overview_angles,
    plot_cspace,
    plot_overview,
    plot_path,
    plot_sensed,
    plot_workspace,
    polygon_path,
    sensed_title,
)
from .slotted_line import SlottedLine, text_extent
from .traces import GrowingTrace
from .widgets import TextEntry

__all__ = ["FIGURE_INCHES", "KNOWN_INTERVAL_S", "OVERLAY_COLOURS", "STATUS_INTERVAL_S",
           "WSPACE_ONLY_INCHES", "WSPACE_ONLY_PANE", "OperatorFigure", "status_text"]

#: With incomplete information, the known map is drawn at most this often while the arm moves,
#: seconds (see `OperatorFigure.known_interval`).
KNOWN_INTERVAL_S = 0.15
#: While the arm moves, the status line's figures (time, length) are drawn at most this often,
#: seconds; a new message at once, and the line as it stands at the end of every drag.
#: Rendering its text took about 40% of a drag step (bench_figure).
STATUS_INTERVAL_S = 0.1
#: The figure's size, inches: W-space beside C-space.
FIGURE_INCHES = (12.0, 6.4)
#: A W-space trial's window (inches) and its pane (figure fractions: left, bottom, width,
#: height): no C-space, so W-space takes the window.
WSPACE_ONLY_INCHES = (8.0, 6.4)
WSPACE_ONLY_PANE = (0.08, 0.12, 0.84, 0.78)
#: Colours of the overlays by kind (a planner's is the registry's); marks are crosses.
OVERLAY_COLOURS = {"stroke": "#fdae61", "offer": "#1a9641", "collision": COLOURS["target"],
                   "uncertified": COLOURS["target"]}
_MARKS = ("collision", "uncertified")
#: Key names a backend gives otherwise on release than on press (Tk: "]" pressed, released as
#: "bracketright"): the console gets the press's name both times, or a held key would stick.
_KEY_NAMES = {"bracketright": "]", "bracketleft": "[", " ": "space"}
#: Among moving obstacles: the colour of the free cells an obstacle may block within the
#: warning horizon (`OperatorSession.warning_cells`), drawn over the maze.
WARNING_RGBA = (255, 127, 14, 110)


@functools.cache
def _world_palette() -> np.ndarray:
    """Return the moving world's image colours as (4,) uint32 RGBA words: free, blocked, shaded.

    Index ``blocked | shaded << 1``: free white and blocked grey as `plot_cspace` draws a map
    (``Greys``, vmin 0, vmax 1.25), shaded free cells `WARNING_RGBA` over white. One uint32
    a colour, so that colouring a frame's image is one take of 4-byte words.
    """
    from matplotlib import colormaps

    greys = colormaps["Greys"]
    free, blocked = np.array(greys(0.0)) * 255, np.array(greys(1 / 1.25)) * 255
    warning = np.array(WARNING_RGBA, dtype=float)
    alpha = warning[3] / 255
    shaded = np.append(free[:3] * (1 - alpha) + warning[:3] * alpha, 255)
    rgba = np.array([free, blocked, shaded, blocked]).round().astype(np.uint8)
    return np.ascontiguousarray(rgba).view(np.uint32).ravel()


def status_text(fields: Sequence[str], columns: int) -> str:
    """Return the status line's fields joined, the last (the message) shortened to fit.

    ``columns``: characters the line may take. The fields before the message are kept
    whole; a message that does not fit ends in an ellipsis (the figure prints it whole on
    the terminal).

    Examples
    --------
    >>> status_text(["mode cspace", "would collide"], 40)
    'mode cspace | would collide'
    >>> status_text(["mode cspace", "a very long message indeed"], 24)
    'mode cspace | a very lo…'
    """
    text = " | ".join(fields)
    if len(text) <= columns or len(fields) < 2:
        return text
    head = " | ".join(fields[:-1]) + " | "
    return head + fields[-1][:max(columns - len(head) - 1, 0)] + "…"


#: The status line's characters: its font's size (points) and a monospace glyph's width (em).
STATUS_FONT_PT, GLYPH_EM = 10, 0.6


def _stamp(event: Any) -> int | None:
    """Return the window system's time of a key event (ms), or None for one made by hand."""
    return getattr(getattr(event, "guiEvent", None), "time", None)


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


def _tick_marks(lines: tuple[Line2D, ...]) -> Line2D:
    """Return one line of markers that draws what the visible tick lines of an axis side do.

    Each tick line is a marker at one point; one line of them all is one marker drawing
    instead of one a tick.
    """
    shown = [line for line in lines if line.get_visible()]
    first = shown[0]
    points = np.concatenate([line.get_xydata() for line in shown])
    marks = Line2D(points[:, 0], points[:, 1], transform=first.get_transform(), ls="none",
                   marker=first.get_marker(), ms=first.get_markersize(),
                   mew=first.get_markeredgewidth(), color=first.get_color(),
                   antialiased=first.get_antialiased())
    marks.set_figure(first.get_figure())
    return marks


class OperatorFigure:
    """The interactive figure of one operator console.

    Parameters
    ----------
    console : Console or ReplayConsole
        What the figure's events go to and whose view it draws.
    figure : matplotlib Figure, optional
        Drawn into; a new pyplot figure by default (a window, with an interactive backend).
    show_world : bool
        With incomplete information (the scene's ``information``), also draw the obstacles
        the arm has not sensed, faintly (for teaching); by default W-space shows only what
        the arm sensed, and C-space what the operator knows (`OperatorSession.known`): fog
        where nothing is known, known blocked dark, known free white.

    Attributes
    ----------
    arm, tip_trace, c_trace, c_point, status : matplotlib artists
        What moves: the arm, its endpoint's trace, the C-space trace, the C-point, the status
        line; with incomplete information also the C-space image and ``sensed``, the sensed
        obstacle parts in W-space.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators.session import OperatorSession
    >>> console = Console(OperatorSession(load_scene("paper-fig3"), resolution=64))
    >>> ui = OperatorFigure(console, Figure())
    >>> console.key("t"); ui.draw()
    >>> ui.status.get_text().split(" | ")[0]
    'mode tip'
    """

    def __init__(self, console: Console | ReplayConsole, figure: Any = None, *,
                 show_world: bool = False):
        if figure is None:  # a window: as wide as the panes shown need
            import matplotlib.pyplot as plt

            wide = "cspace" in console.view(since=0).panes
            figure = plt.figure(figsize=FIGURE_INCHES if wide else WSPACE_ONLY_INCHES)
        self.console = console
        self.figure = figure
        self.show_world = show_world
        self._window_title = ""
        self._target_text = ""  # the console's target text last shown in the box
        self._dragged: list[Any] = []  # an obstacle's patches while it is dragged
        self._dragged_index: int | None = None
        self._own_keys_only(figure)
        self.ax_w, self.ax_c = figure.subplots(1, 2)
        three = console.session.scene.arm.dof >= 3
        overview = console.shows("overview")
        figure.subplots_adjust(left=0.06, right=0.84, bottom=0.47 if overview else 0.2,
                               top=0.92, wspace=0.3)
        self.ax_w.format_coord = lambda x, y: f"x={x:.3f}, y={y:.3f}"
        self.ax_c.format_coord = self._cspace_coord
        colour = COLOURS["arm"]
        (self.arm,) = self.ax_w.plot([], [], "-o", color=colour, lw=3, ms=5)
        (self.tip_trace,) = self.ax_w.plot([], [], ":", color=colour, lw=1)
        (self.c_trace,) = self.ax_c.plot([], [], "-", color=colour, lw=1.5)
        # Over the start's and the target's marks (zorder 5), which a moving world's frames
        # draw among the moving artists.
        (self.c_point,) = self.ax_c.plot([], [], "o", color=colour, ms=8, mec="white", zorder=6)
        # The status line is part of the background: an opaque strip and the text over it,
        # drawn into the blitted background when it is due (`_status_layers`).
        self._status_strip = figure.add_artist(Rectangle(
            (0.0, 0.02), 1.0, 0.05, transform=figure.transFigure,
            facecolor=figure.get_facecolor(), edgecolor="none", zorder=2.9))
        # Its numbers change every tick: a `SlottedLine` redraws the digits that changed.
        anchor = Text(0.06, 0.04, "", fontsize=STATUS_FONT_PT, family="monospace", zorder=3,
                      transform=figure.transFigure)
        anchor.set_figure(figure)
        self.status = SlottedLine(figure, anchor)
        # Three joints or more: the C-space title's last line, where the slice is, lies over
        # the title's last line (left empty) as texts of its own, so that a new slice redraws
        # the digits that changed alone.
        self.slice_line = SlottedLine(figure, self.ax_c.title)
        #: The slotted lines' parts and texts as the canvas shows them (`_line_layers`).
        self._lines_drawn: dict[int, list[tuple[Text, str]]] = {}
        self._title_span = (np.inf, -np.inf)  # the columns the C-space titles have covered
        figure.canvas.mpl_connect("resize_event", lambda event: self._place_lines())
        self._started = False  # whether the first full draw started the console's clocks
        figure.canvas.mpl_connect("draw_event", lambda event: self._drew())
        self._tick_marks: dict[int, list[tuple[float, Line2D]]] = {}  # `_pane_layer`'s, by axes
        self.status_interval = STATUS_INTERVAL_S
        self._status_at = -np.inf
        self._status_drawn: tuple[str, str] | None = None  # (text, message) drawn
        self._printed = ""  # the last message shortened on screen, printed whole
        self.blit = BlitManager(figure, self.arm, self.tip_trace, self.c_trace, self.c_point)
        # The traces as the recording grows: the new samples' part drawn alone.
        self._tips = GrowingTrace(lambda th: tip_from_config(self.session.scene.arm, th),
                                  pointwise=True)
        self._c_points = GrowingTrace(wrapped_polyline, pointwise=False)
        self._paths_in_slice: list[tuple[Overlay, list[Any]]] = []  # overlays' C-space paths
        #: Among moving obstacles: the map of the frame drawn, and what each frame redraws
        #: (the C-space pane's artists, the moving obstacles' patches).
        self._frame_map: Any = None
        self._world_artists: list[Any] = []
        self._slice_drawn: tuple[Any, ...] | None = None  # `_slice_key` of the slice drawn
        self._overview_drawn: tuple[Any, ...] | None = None  # `_overview_key` of the overview
        self._make_overview(overview)
        self._make_dials()
        self.sensed: Any = None
        #: With incomplete information, the known map is drawn at most this often, seconds
        #: (and at the end of every drag): it changes with almost every update of a drag.
        self.known_interval = KNOWN_INTERVAL_S
        self._known_at = -np.inf
        self._known_drawn: tuple[Any, ...] | None = None  # (map, updates, theta3 cell) drawn
        # A replay has no commands: no buttons.
        self._buttons = self._make_buttons() if isinstance(console, Console) else []
        self.target_entry = TextEntry(figure.add_axes((0.74, 0.09, 0.16, 0.05)),
                                      "target x, y, φ" if three else "target x, y",
                                      self._type_target, self.blit)
        canvas = figure.canvas
        canvas.inaxes = self._axes_under  # every event asks it: see `_axes_under`
        self._timer = canvas.new_timer(interval=int(1000 / console.key_rate))
        self._timer.add_callback(self.tick)
        self._ticking = False
        self._released: tuple[str, int | None] | None = None  # the last key let go, and when
        view = console.view(self._known_fraction())
        self._instruction = view.instruction
        if view.instruction:
            figure.suptitle(view.instruction, fontsize=12)
        if "cspace" not in view.panes:  # W-space control: no C-space at all; W-space fills
            for artist in (self.ax_c, self.c_trace, self.c_point, *self._overview_artists()):
                artist.set_visible(False)
            figure.set_size_inches(*WSPACE_ONLY_INCHES, forward=True)
            self.ax_w.set_position(WSPACE_ONLY_PANE)
        if not view.controls:
            for widget in (*self._buttons, self.target_entry):
                widget.ax.set_visible(False)
        self._connections = [
            canvas.mpl_connect("button_press_event", self.on_press),
            canvas.mpl_connect("motion_notify_event", self.on_motion),
            canvas.mpl_connect("button_release_event", self.on_release),
            canvas.mpl_connect("key_press_event", self.on_key),
            canvas.mpl_connect("key_release_event", self.on_key_release),
            canvas.mpl_connect("scroll_event", self.on_scroll),
        ]
        self._redraw(view)
        self._show(view)
        self._keep_ticking(view)

    def _make_overview(self, shown: bool) -> None:
        """Make the overview of a three-link C-space under the panes (see `plot_overview`).

        Small multiples of slices at evenly spaced theta3 and the strip of their blocked
        fractions; what moves (the C-point in every slice, the frame round the slice nearest
        the arm's theta3, the arm's theta3 on the strip) is blitted.
        """
        self.ax_slices: list[Any] = []
        self.ax_strip: Any = None
        self.slice_marks: Any = None
        self.slice_frame: Any = None
        self.strip_mark: Any = None
        if not shown:
            return
        figure, width = self.figure, 0.78 / OVERVIEW_SLICES
        self.ax_slices = [figure.add_axes((0.06 + k * width, 0.25, 0.85 * width, 0.12))
                          for k in range(OVERVIEW_SLICES)]
        self.ax_strip = figure.add_axes((0.06, 0.18, 0.78 - 0.15 * width, 0.04))
        for ax in (*self.ax_slices, self.ax_strip):
            ax.set_navigate(False)
        colour = COLOURS["arm"]
        # The C-point in every small multiple: one line in figure coordinates, one draw.
        self.slice_marks = figure.add_artist(Line2D([], [], ls="", marker="o", ms=3,
                                                    color=colour, transform=figure.transFigure))
        self.slice_frame = figure.add_artist(Rectangle((0, 0), 0, 0, transform=figure.transFigure,
                                                       fill=False, ec=colour, lw=2))
        self.strip_mark = self.ax_strip.axvline(0.0, color=colour, lw=2)
        self.blit.add(*self._overview_artists())

    def _make_dials(self) -> None:
        """Make a dial per joint for arms of four links or more, right of the overview.

        Each shows its joint's angle (a needle, blitted) and the target's (a red tick); the
        dials of the joints in the slice are named in bold.
        """
        self.dials: list[tuple[int, Any, Any]] = []  # (joint, needle, axes)
        dof = self.session.scene.arm.dof
        if dof < 4 or self.ax_strip is None:
            return
        for k in range(dof):
            row, column = divmod(k, 2)
            ax = self.figure.add_axes((0.865 + 0.065 * column, 0.37 - 0.095 * row, 0.055,
                                       0.075))
            ax.set_navigate(False)
            (needle,) = ax.plot([], [], color=COLOURS["arm"], lw=2, solid_capstyle="round")
            self.dials.append((k, needle, ax))
        self.blit.add(*(needle for _, needle, _ in self.dials))

    def _draw_dials(self) -> None:
        """Draw the dials afresh (the target's ticks, the names), their needles kept."""
        from matplotlib.patches import Circle

        target = target_configs(self.session.scene)[0]
        for k, needle, ax in self.dials:
            ax.cla()
            ax.add_line(needle)
            ax.add_patch(Circle((0, 0), 1.0, fill=False, lw=0.8, ec=COLOURS["reach"]))
            ax.plot([0, np.cos(target[k])], [0, np.sin(target[k])], color=COLOURS["target"],
                    lw=1)
            ax.set_xlim(-1.25, 1.25)
            ax.set_ylim(-1.25, 1.25)
            ax.set_aspect("equal")
            ax.set_axis_off()
            ax.set_title(joint_label(k), fontsize=8, pad=1,
                         fontweight="bold" if k in self.console.shown else "normal")

    def _overview_artists(self) -> list[Any]:
        """Return the overview's axes' moving artists (none for two links)."""
        if self.ax_strip is None:
            return []
        return [self.slice_marks, self.slice_frame, self.strip_mark]

    def _draw_overview(self) -> None:
        """Draw the overview's slices and strip afresh, its moving artists kept.

        Along the joint the wheel turns, the slice's pair shown, through the arm's angles of
        the other joints (four links or more: `_overview_key` says when to draw it again).
        """
        for ax in self.ax_slices:
            ax.cla()
        self.ax_strip.cla()
        console = self.console
        plot_overview(self._cmap(), self.ax_slices, self.ax_strip, at=self.session.config,
                      shown=console.shown, turned=console.turned)
        self.ax_strip.add_line(self.strip_mark)
        self._overview_drawn = self._overview_key(self.session.config)

    def _overview_key(self, q: np.ndarray) -> tuple[Any, ...]:
        """Return what the overview's images depend on: the pair, and the other joints' cells."""
        console = self.console
        kept = (*console.shown, console.turned)
        rest = [k for k in range(len(q)) if k not in kept]
        return (kept, tuple(self._cmap().cells_of(q[None])[0, rest]))

    def _show_overview(self, q: np.ndarray) -> None:
        """Show the C-point in every slice, the nearest slice framed, its angle on the strip."""
        here = wrap(q)
        (a, b), turned = self.console.shown, self.console.turned
        to_figure = self.figure.transFigure.inverted()
        marks = np.array([to_figure.transform(ax.transData.transform((here[a], here[b])))
                          for ax in self.ax_slices])
        self.slice_marks.set_data(marks[:, 0], marks[:, 1])
        angles = overview_angles(self._cmap().resolution, len(self.ax_slices))
        nearest = int(np.argmin(np.abs(short_difference(here[turned], angles))))
        box = self.ax_slices[nearest].get_position()
        self.slice_frame.set_bounds(box.x0 - 0.003, box.y0 - 0.005, box.width + 0.006,
                                    box.height + 0.01)
        self.strip_mark.set_xdata([here[turned], here[turned]])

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
        q = self.console.in_slice(np.array([x, y]))
        tip = tip_from_config(self.session.scene.arm, q)
        a, b = (joint_label(k) for k in self.console.shown)
        return f"{a}={x:.3f}, {b}={y:.3f} rad; tip at ({tip[0]:.3f}, {tip[1]:.3f})"

    def _make_buttons(self) -> list[Any]:
        """Make the buttons under the panes: each calls a command of the console."""
        from matplotlib.widgets import Button

        console = self.console
        actions = [("C-space", lambda: console.set_mode("cspace")),
                   ("Joint", lambda: console.set_mode("joint")),
                   ("Tip", lambda: console.set_mode("tip")), ("Undo", console.undo),
                   ("Reset", console.reset), ("Export", console.export)]
        buttons = []
        for i, (label, action) in enumerate(actions):
            button = Button(self.figure.add_axes((0.06 + 0.1 * i, 0.09, 0.09, 0.05)), label)
            button.on_clicked(lambda _, act=action: (act(), self.draw()))
            buttons.append(button)
        return buttons

    @property
    def session(self) -> Any:
        """Return the console's session."""
        return self.console.session

    @property
    def incomplete(self) -> bool:
        """Return whether the operator sees only what the arm sensed (the scene's model)."""
        return self.session.scene.information.model != "complete"

    def _known_fraction(self) -> float | None:
        return self.session.known.known_fraction if self.incomplete else None

    # -- events -------------------------------------------------------------------------------

    def _pane_at(self, event: Any) -> tuple[str | None, np.ndarray | None]:
        """Return the pane under a mouse event and the point there, in the pane's coordinates.

        A hidden pane counts (the console says why a press there does nothing); the point is
        matplotlib's where it has one (finer than the event's whole pixels).
        """
        for pane, ax in (("wspace", self.ax_w), ("cspace", self.ax_c)):
            if event.inaxes is ax and event.xdata is not None:
                return pane, np.array([event.xdata, event.ydata])
            if event.x is not None and ax.bbox.contains(event.x, event.y):
                return pane, ax.transData.inverted().transform((event.x, event.y))
        return None, None

    def on_press(self, event: Any) -> None:
        """Give the keyboard to the target box on a click in it; else press on the pane."""
        in_box = event.inaxes is self.target_entry.ax and self.target_entry.ax.get_visible()
        self.target_entry.click(in_box)
        toolbar = getattr(self.figure.canvas, "toolbar", None)
        if in_box or (toolbar is not None and toolbar.mode):
            return  # typing, or the toolbar's pan or zoom has the mouse
        pane, point = self._pane_at(event)
        if pane is not None:
            self.console.press(pane, point, button=int(event.button or 1),
                               shift=event.key == "shift")
            self.draw()

    def on_motion(self, event: Any) -> None:
        """Pass a pointer motion with a button down over a pane on to the console."""
        if event.button is None:
            return
        pane, point = self._pane_at(event)
        if pane is not None:
            self.console.drag(pane, point, shift=event.key == "shift")
            self.draw()

    def on_scroll(self, event: Any) -> None:
        """Pass a turn of the scroll wheel over a pane on to the console (theta3)."""
        pane, _ = self._pane_at(event)
        if pane is not None and event.step:
            self.console.scroll(pane, int(round(event.step)))
            self.draw()

    def on_release(self, event: Any) -> None:
        """Pass a release on to the console (also off the panes: that ends a drag there).

        What became known during the drag, and the status line as it stands, are drawn now.
        """
        self.console.release(self._pane_at(event)[0])
        self.draw(now=True)

    def on_key(self, event: Any) -> None:
        """Give a key to the target box while it is typed in; else to the console."""
        if event.key is None or self.target_entry.key(event.key):
            return
        key = _KEY_NAMES.get(event.key, event.key)  # the console's names ("]", "space")
        pane, point = self._pane_at(event)
        if (key, _stamp(event)) == self._released and self._ticking:
            # X's autorepeat: a release and a press of the same instant, 25 times a second.
            # The key stays held and the clock steers and draws, at the console's rate.
            self.console.key(key, pane, point, repeat=True)
            return
        self.console.key(key, pane, point)
        self.draw()

    def on_key_release(self, event: Any) -> None:
        """Let the console know a key was let go.

        In a window, while the clock runs, the next tick draws (a release may be the first
        half of an autorepeat); events made by hand (no window's event) draw at once.
        """
        if event.key is not None:
            key = _KEY_NAMES.get(event.key, event.key)
            self.console.key_release(key)
            self._released = (key, _stamp(event))
            if _stamp(event) is None or not self._ticking:
                self.draw(now=True)  # the last step, its status line too

    def _axes_under(self, xy: tuple[float, float]) -> Any:
        """Return the topmost visible axes whose box holds the pixel ``xy``, or None.

        What matplotlib's ``FigureCanvasBase.inaxes`` answers for every mouse and key event,
        found by each axes' bounding box instead of its background patch through its full
        transform: the same answer for this figure's axes (rectangles all), and about a
        hundredth of the time; with the overview's nine axes and the buttons' it was about
        4 ms an event (ties go to the last, as matplotlib's).
        """
        x, y = xy
        hits = [a for a in self.figure.get_axes() if a.get_visible() and a.bbox.contains(x, y)]
        return max(reversed(hits), key=lambda a: a.get_zorder()) if hits else None

    def tick(self) -> None:
        """Give the console a tick of its clock and draw what it says.

        The timer waits its interval after each tick has run, so the interval is the period
        less the tick's own time: the ticks keep to the console's rate while a frame takes
        less than a period.
        """
        began = time.monotonic()
        self.console.tick()
        self.draw()
        spent_ms = 1000 * (time.monotonic() - began)
        self._timer.interval = max(1, int(1000 / self.console.key_rate - spent_ms))

    def _type_target(self, text: str) -> None:
        self.console.type_target(text)
        self.draw()

    # -- drawing the view ---------------------------------------------------------------------

    def draw(self, *, now: bool = False) -> None:
        """Draw the console's view: what changed since it was last drawn.

        ``now`` draws the status line and what became known without waiting for their
        intervals (the end of a drag); so does the tick after which the clock stops (a key
        let go), so that the last step is drawn whole.
        """
        view = self.console.view(self._known_fraction())
        now = now or (self._ticking and not view.ticking)
        if "closed" in view.changed:  # the last status line, then the window goes
            self._timer.stop()
            self._ticking = False
            self.status.set_text(self._status_text(view))
            self._close()
            return
        if not view.changed and not now:  # a key let go, a tick with nothing new
            self._keep_ticking(view)
            return
        if view.instruction != self._instruction:  # a trial's end says how it ended
            self._instruction = view.instruction
            self.figure.suptitle(view.instruction, fontsize=12)
        if self._dragged_index is not None and view.dragged != self._dragged_index:
            self._end_obstacle_drag()
        if {"scene", "overlays"} & view.changed:
            self._redraw(view)
        elif view.dragged is not None:
            self._draw_obstacle_drag(view.dragged)
        if view.target_text != self._target_text:  # set, or cleared by a new scene
            self._target_text = view.target_text
            self.target_entry.set_text(view.target_text)
        self._show(view, now=now)
        self._keep_ticking(view)

    def _keep_ticking(self, view: View) -> None:
        """Run the timer that ticks the console while the view asks for ticks."""
        if view.ticking and not self._ticking:
            self._timer.start()
        elif not view.ticking and self._ticking:
            self._timer.stop()
        self._ticking = view.ticking

    def _close(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.figure)

    def _draw_obstacle_drag(self, index: int) -> None:
        """Blit obstacle ``index`` and the map as it is dragged: the rest is drawn once."""
        image = self.ax_c.images[0]
        if self._dragged_index is None:  # the drag begins
            self._dragged_index = index
            self._dragged = [p for p in self.ax_w.patches if p.get_gid() == f"obstacle-{index}"]
            self.blit.add(*self._dragged, image)
            self.figure.canvas.draw()
            return
        image.set_data(self._drawn_map())
        self.blit.remove(*self._dragged)
        for patch in self._dragged:
            patch.remove()
        self._dragged = [self.ax_w.add_patch(obstacle_patch(poly, index))
                         for poly in shapely.get_parts(self.session.scene.obstacles[index])]
        self.blit.add(*self._dragged)

    def _end_obstacle_drag(self) -> None:
        """Put the dragged obstacle and the map back into the static background."""
        self.blit.remove(*self._dragged, *([] if self.incomplete else self.ax_c.images[:1]))
        self._dragged, self._dragged_index = [], None

    def _redraw(self, view: View) -> None:
        """Redraw both panes (obstacles, map, poses, overlays) under the moving artists."""
        for ax, moving in ((self.ax_w, (self.arm, self.tip_trace)),
                           (self.ax_c, (self.c_trace, self.c_point))):
            ax.cla()
            for line in moving:
                ax.add_line(line)
        scene = self.session.scene
        pair = list(view.shown)
        self._paths_in_slice = []
        for overlay in view.overlays:
            if overlay.kind in _MARKS:
                marks = wrap(overlay.path)
                self.ax_c.plot(marks[:, pair[0]], marks[:, pair[1]], "x",
                               color=OVERLAY_COLOURS[overlay.kind], ms=6, label=overlay.label)
            else:
                plot_path(scene, overlay.path, self.ax_w, None,
                          colour=overlay.colour or OVERLAY_COLOURS[overlay.kind])
                self._paths_in_slice.append((overlay, self._plot_in_slice(overlay)))
        self._frame_map = None
        self._draw_panes()
        if self.ax_strip is not None:
            self._draw_overview()
        self._draw_dials()
        self._animate_world()
        self._title_window()
        if any(o.kind == "planner" for o in view.overlays):  # planners: name them
            self.ax_c.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                             borderaxespad=0)
        self.figure.canvas.draw_idle()

    def _plot_in_slice(self, overlay: Overlay) -> list[Any]:
        """Draw an overlay's path in C-space through the arm's configuration (`plot_path`).

        Three links or more: solid where it lies in the slice, faint elsewhere.
        """
        at = self.session.config if self.session.scene.arm.dof >= 3 else None
        return plot_path(self.session.scene, overlay.path, None, self.ax_c, at=at,
                         shown=self.console.shown, resolution=self._cmap().resolution,
                         label=overlay.label,
                         colour=overlay.colour or OVERLAY_COLOURS[overlay.kind])

    def _draw_panes(self) -> None:
        """Draw W-space and C-space (the map, or what is known of it) into cleared axes.

        With incomplete information the known map and the sensed obstacle parts change as the
        arm moves, so they are blitted, with everything drawn over the map in C-space.
        """
        scene = self.session.scene
        q = self.session.config
        world = "shown" if not self.incomplete else "faint" if self.show_world else "hidden"
        plot_workspace(scene, self.ax_w, labels=self.session.obstacle_names, world=world)
        known = self.session.known if self.incomplete else None
        plot_cspace(self._cmap(), self.ax_c, at=q, known=known, shown=self.console.shown)
        self._split_cspace_title()
        self.sensed, self._known_drawn = None, None
        self._slice_drawn = self._slice_key(q)
        if known is not None:
            self.sensed = plot_sensed(known, self.ax_w)
            self.ax_w.set_title(sensed_title(scene, known))
            self._known_drawn = (known, known.updates, self._slice_key(q))

    def _cmap(self) -> Any:
        """Return the map drawn: the session's, or among moving obstacles this frame's."""
        if not self.session.scene.moving:
            return self.session.cmap
        if self._frame_map is None:
            self._frame_map = self.session.cmap  # the map of where they are now
        return self._frame_map

    def _animate_world(self) -> None:
        """Among moving obstacles: blit the C-space pane and the moving obstacles each frame."""
        self.blit.remove(*self._world_artists)
        self._world_artists = []
        if not self.session.scene.moving:
            return
        moving = {f"{what}-{m.obstacle}" for m in self.session.scene.motions
                  for what in ("obstacle", "label")}
        patches = [p for p in (*self.ax_w.patches, *self.ax_w.texts) if p.get_gid() in moving]
        self.ax_c.images[0].set_data(self._world_image())
        self._world_artists = [*_pane_artists(self.ax_c)[1:], *patches]
        self.blit.add(*self._world_artists)

    def _world_image(self) -> np.ndarray:
        """Return the maze of now with its warning shade: RGBA (N, N, 4) uint8, [row, column].

        One image colour-mapped here (a frame draws one image, no colour map): the maze's
        blocked cells as the static map draws them, the free cells a moving obstacle may block
        within the horizon in `WARNING_RGBA` over white.
        """
        q, shown = self.session.config, self.console.shown
        blocked = slice_cells(self._cmap().occupied, q, shown).T
        shade = slice_cells(self.session.warning_cells(), q, shown).T
        index = blocked.view(np.uint8) | (shade.view(np.uint8) << 1)
        words = np.take(_world_palette(), index)
        return words.view(np.uint8).reshape(*index.shape, 4)

    def _show_world(self) -> None:
        """Move the world on to now: the map of this frame, the moving obstacles where they are."""
        self._frame_map = None
        self.ax_c.images[0].set_data(self._world_image())
        world = self.session.world
        for index in (m.obstacle for m in self.session.scene.motions):
            for label in (a for a in self._world_artists if a.get_gid() == f"label-{index}"):
                label.xy = tuple(world.obstacles[index].bounds[2:])  # its name goes with it
            gid = f"obstacle-{index}"
            old = [p for p in self._world_artists if p.get_gid() == gid]
            parts = shapely.get_parts(world.obstacles[index])
            if len(old) == len(parts):  # a rigid motion: the same parts, moved in place
                for patch, part in zip(old, parts, strict=True):
                    patch.set_path(polygon_path(part))
                continue
            self.blit.remove(*old)
            for patch in old:
                patch.remove()
                self._world_artists.remove(patch)
            new = [self.ax_w.add_patch(obstacle_patch(poly, index)) for poly in parts]
            self._world_artists += new
            self.blit.add(*new)

    def _slice_key(self, q: np.ndarray) -> tuple[Any, ...]:
        """Return which slice is drawn at ``q``: the pair shown and the other joints' cells."""
        shown = self.console.shown
        rest = [k for k in range(len(q)) if k not in shown]
        return (shown, tuple(self._cmap().cells_of(q[None])[0, rest]))

    def _drawn_map(self, q: np.ndarray | None = None) -> np.ndarray:
        """Return the C-space image's data: the map's slice (transposed) or what is known."""
        from .plotting import cspace_slice, known_image

        here = self.session.config if q is None else q
        if self.incomplete:
            return known_image(self.session.known, here, self.console.shown)
        return cspace_slice(self._cmap(), here, self.console.shown).T

    def _status_text(self, view: View) -> str:
        """Return the status line for the figure's width; print a shortened message whole."""
        fig = self.figure
        columns = int(0.92 * fig.get_figwidth() * 72 / (STATUS_FONT_PT * GLYPH_EM))
        text = status_text(view.status, columns)
        if text.endswith("…") and view.message != self._printed:
            print(view.message, file=sys.stderr)
            self._printed = view.message
        return text

    def _status_layers(self, message: str, *, now: bool = False) -> list[tuple[Any, ...]]:
        """Return the status line as layers to draw into the background, when it is due.

        Due when its text differs from the one drawn and either a new message came, or
        ``now``, or `status_interval` seconds have passed since it was last drawn; none
        otherwise (the line holds the text all the same, for a full draw). The digits that
        changed (`_line_layers`), or the whole line over its strip when its shape changed.
        """
        text = self.status.get_text()
        if self._status_drawn is not None and text == self._status_drawn[0]:
            return []
        clock = time.monotonic()
        fresh = self._status_drawn is None or message != self._status_drawn[1]
        if not (now or fresh) and clock - self._status_at < self.status_interval:
            return []
        self._status_drawn, self._status_at = (text, message), clock
        digits = self._line_layers(self.status)
        if digits is not None:
            return digits
        return [(self._status_strip.get_window_extent(), [self._status_strip,
                                                          *self.status.parts])]

    def _update_known(self, theta: np.ndarray, *, now: bool = False,
                      also: Sequence[tuple[Any, ...]] = ()) -> bool:
        """Draw what became known since it was last drawn (incomplete information).

        At most every `known_interval` seconds unless ``now``: the image and what lies over it
        in C-space, and the sensed parts in W-space, are drawn into the blitted background
        (`BlitManager.draw_into_background`), with the layers ``also`` (the status line's).
        Returns whether it drew (and blitted).
        """
        known = self.session.known
        drawn = (known, known.updates, self._slice_key(theta[-1]))
        clock = time.monotonic()
        if drawn == self._known_drawn or (not now and clock - self._known_at < self.known_interval):
            return False
        self._known_drawn, self._known_at = drawn, clock
        image = self.ax_c.images[0]
        image.set_data(self._drawn_map(theta[-1]))
        self.sensed.remove()
        self.sensed = plot_sensed(known, self.ax_w)
        title = sensed_title(self.session.scene, known)
        retitled = title != self.ax_w.get_title()  # rarely: once per obstacle first sensed
        self.ax_w.title.set_text(title)
        self.blit.draw_into_background(self._pane_layer(self.ax_c),
                                       self._pane_layer(self.ax_w),
                                       *([self._title_layer(self.ax_w)] if retitled else []),
                                       *also)
        return True

    def _new_slice(self, q: np.ndarray, also: Sequence[tuple[Any, ...]]) -> bool:
        """Draw the slice through ``q`` if it is another than the one drawn; return if it was.

        The C-space pane alone (its image, the overlays' paths solid where they lie in the new
        slice, its title) is drawn into the blitted background, with the overview when its
        images change too (four links or more) and the layers ``also`` (the status line's).
        """
        key = self._slice_key(q)
        if key == self._slice_drawn:
            return False
        self._slice_drawn = key
        self.ax_c.images[0].set_data(self._drawn_map(q))
        retitled = self._split_cspace_title(cspace_title(self._cmap(), q,
                                                         shown=self.console.shown))
        for k, (overlay, artists) in enumerate(self._paths_in_slice):
            for artist in artists:
                artist.remove()
            self._paths_in_slice[k] = (overlay, self._plot_in_slice(overlay))
        digits = None if retitled else self._line_layers(self.slice_line,
                                                         self._pane_top(self.ax_c) + 1)
        layers = [self._pane_layer(self.ax_c),
                  *([self._title_layer(self.ax_c)] if digits is None else digits)]
        if self.ax_strip is not None and self._overview_key(q) != self._overview_drawn:
            self._draw_overview()
            layers += [self._pane_layer(ax) for ax in (*self.ax_slices, self.ax_strip)]
        self.blit.draw_into_background(*layers, *also)
        return True

    @property
    def cspace_title(self) -> str:
        """Return the C-space pane's title as shown: its lines and the slice's."""
        return self.ax_c.get_title() + self.slice_line.get_text()

    def _split_cspace_title(self, title: str | None = None) -> bool:
        """Show the C-space title (``title``, or the one plotted): the slice's line apart.

        The title keeps its first line and an empty last one; `slice_line` shows the last
        line there (nothing for two joints). Returns whether anything but the slice line's
        digits changed.
        """
        full = self.ax_c.get_title() if title is None else title
        head, newline, where = full.partition("\n")
        changed = head + newline != self.ax_c.get_title()
        self.ax_c.title.set_text(head + newline)
        return self.slice_line.set_text(where) or changed

    def _place_lines(self) -> None:
        """Lay the slotted lines out again (the figure's size changed)."""
        for line in (self.status, self.slice_line):
            line.place()

    def _drew(self) -> None:
        """After a full draw: note the slotted lines as drawn, forget the panes' ticks.

        The first full draw shows the task: the console's clocks start then.
        """
        if not self._started:
            self._started = True
            self.console.start()
        for line in (self.status, self.slice_line):
            self._note_drawn(line)
        self._tick_marks.clear()

    def _note_drawn(self, line: SlottedLine) -> None:
        """Note a slotted line's parts and texts as the canvas now shows them."""
        self._lines_drawn[id(line)] = [(part, part.get_text()) for part in line.parts]

    def _line_layers(self, line: SlottedLine,
                     floor: float = -math.inf) -> list[tuple[Any, ...]] | None:
        """Return the layers that bring a slotted line on the canvas up to date, keyed.

        Its digits that changed since drawn, each over an opaque strip on its slot (from
        ``floor`` up, display pixels), keyed by line, slot, place and digit, so that a digit
        drawn once in its slot is put back from its pixels; None when its parts are others
        (its shape changed: the caller draws it whole). Notes the line as drawn.
        """
        drawn = self._lines_drawn.get(id(line))
        self._note_drawn(line)
        if drawn is None or [part for part, _ in drawn] != line.parts:
            return None
        layers: list[tuple[Any, ...]] = []
        for k, slot in line.digit_slots():
            digit = line.parts[k].get_text()
            if drawn[k][1] != digit:
                box, strip = self._strip(Bbox.from_extents(
                    slot.x0, max(slot.y0 - 1, floor), slot.x1, slot.y1 + 1))
                layers.append((box, [strip, line.parts[k]],
                               ("digit", id(line), k, slot.x0, slot.y0, digit)))
        return layers

    def _pane_layer(self, ax: Any) -> tuple[Any, list[Any]]:
        """Return a pane as a layer: what a full draw draws on the pixels the pane touches.

        The layer keeps every pixel the pane touches, so the image's last columns are new
        too; an opaque strip of the figure's colour over them first (what a full draw has
        beneath the pane), then the pane's artists, then the ends of its ticks: the pixels its
        edge covers in part are drawn once, as in a full draw, not again over what the
        background had (which darkened the spines' antialiased columns at every new slice).
        """
        box = ax.bbox
        touched = Bbox.from_extents(math.floor(box.x0), math.floor(box.y0), math.ceil(box.x1),
                                    math.ceil(box.y1))
        if id(ax) not in self._tick_marks:  # the ticks stay as they are until a full draw
            self._tick_marks[id(ax)] = [
                (axis.get_zorder(), _tick_marks(lines)) for axis in (ax.xaxis, ax.yaxis)
                if axis.get_visible() for lines in zip(*(
                    (tick.tick1line, tick.tick2line) for tick in axis.get_major_ticks()
                    if tick.get_visible()), strict=True)
                if any(line.get_visible() for line in lines)]
        ticks = self._tick_marks[id(ax)]
        patch, *rest = _pane_artists(ax)
        drawn = sorted([(a.get_zorder(), a) for a in rest] + ticks, key=lambda za: za[0])
        return touched, [self._strip(touched)[1], patch, *(a for _, a in drawn)]

    def _title_layer(self, ax: Any) -> tuple[Any, list[Any], tuple[object, ...]]:
        """Return a pane's title as a layer: an opaque strip above the pane, and the title.

        The strip (not part of the figure, so a full draw never draws it) clears the old
        title's pixels, however long it was: from the lowest row a glyph on the title's last
        line reaches (clear of the pane's top spine and the wrap marks that stick out above
        it) to above the new title. Keyed by the pane, the strip and the text: a title drawn
        once is put back from its pixels (a glyph costs matplotlib about 0.15 ms).
        """
        box = ax.bbox  # display pixels
        texts = [ax.title, *(self.slice_line.parts if ax is self.ax_c else [])]
        extents = [text.get_window_extent() for text in texts if text.get_text()]
        left = min([box.x0, *(e.x0 - 1 for e in extents)])
        right = max([box.x1, *(e.x1 + 1 for e in extents)])
        if ax is self.ax_c:  # and as wide as every title it has shown
            left, right = min(left, self._title_span[0]), max(right, self._title_span[1])
            self._title_span = (left, right)
            self._note_drawn(self.slice_line)
        floor = max(self._pane_top(ax) + 1, text_extent(ax.title, "|").y0 - 1)
        top = max([box.y1 + 0.06 * self.figure.bbox.height, *(e.y1 + 1 for e in extents)])
        box, strip = self._strip(Bbox.from_extents(left, floor, right, top))
        return box, [strip, *texts], ("title", id(ax), tuple(box.extents), *(
            text.get_text() for text in texts))

    def _strip(self, box: Bbox) -> tuple[Bbox, Rectangle]:
        """Return a box of display pixels and an opaque rectangle of the figure's colour over it.

        Not part of the figure: a full draw never draws it.
        """
        strip = Rectangle((box.x0, box.y0), box.width, box.height,
                          transform=IdentityTransform(), facecolor=self.figure.get_facecolor(),
                          edgecolor="none")
        strip.set_figure(self.figure)
        return box, strip

    def _pane_top(self, ax: Any) -> float:
        """Return the top display row of a pane and of what sticks out above it.

        What sticks out: the wrap marks' heads (`WRAP_MARKS_REACH_PT`) and their
        antialiased row.
        """
        marks = any(line.get_gid() == WRAP_MARKS_GID for line in ax.lines)
        reach = WRAP_MARKS_REACH_PT * self.figure.dpi / 72 if marks else 0.0
        return math.ceil(ax.bbox.y1 + reach) + 1

    def _title_window(self) -> None:
        """Name the scene in the window's title (a new scene after ``n`` renames it).

        Only when the name changed: a window manager may redraw the window for a new title.
        """
        manager = getattr(self.figure.canvas, "manager", None)
        title = f"cspace-assist: {self.session.scene.name}"
        if manager is not None and title != self._window_title:
            manager.set_window_title(title)
            self._window_title = title

    def _show(self, view: View, *, now: bool = False) -> None:
        """Draw the moving artists at the view's configurations and the status line; blit."""
        scene = self.session.scene
        theta = view.theta
        joints = joints_from_config(scene.arm, theta[-1])
        self.arm.set_data(joints[:, 0], joints[:, 1])
        tips = self._tips.of(theta, key=scene)
        self.tip_trace.set_data(tips[:, 0], tips[:, 1])
        if scene.moving:
            self._show_world()
        pair = list(view.shown)
        trace = self._c_points.of(theta[:, pair], key=tuple(pair))
        self.c_trace.set_data(trace[:, 0], trace[:, 1])
        last = wrap(theta[-1])
        self.c_point.set_data([last[pair[0]]], [last[pair[1]]])
        if self.ax_strip is not None:
            self._show_overview(theta[-1])
        for k, needle, _ in self.dials:
            needle.set_data([0.0, np.cos(last[k])], [0.0, np.sin(last[k])])
        self.status.set_text(self._status_text(view))
        status = self._status_layers(view.message, now=now)
        if self.incomplete and self.sensed is not None:
            if self._update_known(theta, now=now, also=status):
                return
        elif scene.arm.dof >= 3 and self.ax_c.images:  # the slice through the arm's angles
            if self._new_slice(theta[-1], status):
                return
        if status:
            self.blit.draw_into_background(*status)  # and the moving artists over it
            return
        self.blit.update()
