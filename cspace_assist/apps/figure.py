"""The operator's interactive figure: W-space beside C-space, drawn from the console's view.

The figure turns matplotlib's events into the inputs of an operator console
(`cspace_assist.operators.console.Console`: press, drag and release on a named pane, keys,
ticks, and the commands of its buttons and target box) and draws the console's `View` with
`cspace_assist.apps.plotting`, a `BlitManager` for what moves (arm, traces, C-point), the
layers of `figure_layers` for what changed in the background (the status line, a new slice,
what became known) and the panes of `figure_panes` (overview, dials, the moving world). Every
decision (the tools, the trial's lock and clock, the recording, the messages) is the
console's; the figure holds drawing state only. Controls, as in the paper (the keys are the
key registry's, `cspace_assist.operators.keymap`):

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

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..core.arm import joints_from_config, tip_from_config
from ..core.torus import wrap, wrapped_polyline
from ..operators.console import Console
from ..operators.replay import ReplayConsole
from ..operators.view import Overlay, View, joint_label
from .blitting import BlitManager
from .figure_inputs import FigureInputs
from .figure_layers import STATUS_INTERVAL_S, Layers, StatusLine
from .figure_panes import Dials, MovingWorld, ObstacleDrag, Overview, maze_image, slice_key
from .plotting import (
    COLOURS,
    plot_cspace_pane,
    plot_path,
    plot_sensed,
    plot_workspace,
)
from .slotted_line import SlottedLine
from .traces import GrowingTrace
from .widgets import TextEntry

__all__ = ["FIGURE_INCHES", "KNOWN_INTERVAL_S", "OVERLAY_COLOURS", "WSPACE_ONLY_INCHES",
           "WSPACE_ONLY_PANE", "OperatorFigure"]

#: With incomplete information, the known map is drawn at most this often while the arm moves,
#: seconds (see `OperatorFigure.known_interval`).
KNOWN_INTERVAL_S = 0.15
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
        the arm sensed, and C-space what the operator knows: fog where nothing is known,
        known blocked dark, known free white.

    Attributes
    ----------
    arm, tip_trace, c_trace, c_point : matplotlib artists
        What moves: the arm, its endpoint's trace, the C-space trace, the C-point.
    status : SlottedLine
        The status line (`StatusLine`); with incomplete information ``sensed`` is the
        sensed obstacle parts in W-space.
    overview, dials : Overview or None, Dials or None
        Three joints or more: the overview under the panes; four or more: the dials.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators import OperatorSession
    >>> console = Console(OperatorSession(load_scene("paper-fig3"), resolution=64))
    >>> ui = OperatorFigure(console, Figure())
    >>> console.key("t"); ui.draw()
    >>> ui.status.get_text().split(" | ")[0]
    'mode tip'
    """

    def __init__(self, console: Console | ReplayConsole, figure: Any = None, *,
                 show_world: bool = False):
        view = console.view(since=0)
        if figure is None:  # a window: as wide as the panes shown need
            import matplotlib.pyplot as plt

            wide = "cspace" in view.panes
            figure = plt.figure(figsize=FIGURE_INCHES if wide else WSPACE_ONLY_INCHES)
        self.console = console
        self.figure = figure
        self.show_world = show_world
        self._view = view
        self._window_title = ""
        self._target_text = ""  # the console's target text last shown in the box
        self.ax_w, self.ax_c = figure.subplots(1, 2)
        dof = view.scene.arm.dof
        shows_overview = "overview" in view.panes
        figure.subplots_adjust(left=0.06, right=0.84, bottom=0.47 if shows_overview else 0.2,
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
        self.status_line = StatusLine(figure)
        # Three joints or more: the C-space title's last line, where the slice is, lies over
        # the title's last line (left empty) as texts of its own, so that a new slice redraws
        # the digits that changed alone.
        self.slice_line = SlottedLine(figure, self.ax_c.title)
        self.layers = Layers(figure, self.status_line.line, self.slice_line)
        figure.canvas.mpl_connect("resize_event", lambda event: self._place_lines())
        self._started = False  # whether the first full draw started the console's clocks
        figure.canvas.mpl_connect("draw_event", lambda event: self._drew())
        self.blit = BlitManager(figure, self.arm, self.tip_trace, self.c_trace, self.c_point)
        # The traces as the recording grows: the new samples' part drawn alone.
        self._tips = GrowingTrace(lambda th: tip_from_config(self._view.scene.arm, th),
                                  pointwise=True)
        self._c_points = GrowingTrace(wrapped_polyline, pointwise=False)
        self._paths_in_slice: list[tuple[Overlay, list[Any]]] = []  # overlays' C-space paths
        self._slice_drawn: tuple[Any, ...] | None = None  # `slice_key` of the slice drawn
        self.overview = Overview(figure, self.blit) if shows_overview else None
        self.dials = Dials(figure, dof, self.blit) if dof >= 4 and shows_overview else None
        self.world = MovingWorld(self.blit)
        self.obstacle_drag = ObstacleDrag(self.blit)
        self.sensed: Any = None
        #: With incomplete information, the known map is drawn at most this often, seconds
        #: (and at the end of every drag): it changes with almost every update of a drag.
        self.known_interval = KNOWN_INTERVAL_S
        self._known_at = -np.inf
        self._known_drawn: tuple[Any, ...] | None = None  # the panes' parts drawn
        self.target_entry = TextEntry(figure.add_axes((0.74, 0.09, 0.16, 0.05)),
                                      "target x, y, φ" if dof >= 3 else "target x, y",
                                      lambda text: self.inputs.type_target(text), self.blit)
        self.inputs = FigureInputs(console, figure, {"wspace": self.ax_w, "cspace": self.ax_c},
                                   self.target_entry, self.draw)
        # A key let go: the status line as it stands, once its interval is over (`draw`).
        self._settle = figure.canvas.new_timer(interval=int(1000 * STATUS_INTERVAL_S))
        self._settle.single_shot = True
        self._settle.add_callback(lambda: self.draw(now=True))
        view = self._view = console.view()
        self._instruction = view.instruction
        if view.instruction:
            figure.suptitle(view.instruction, fontsize=12)
        if "cspace" not in view.panes:  # W-space control: no C-space at all; W-space fills
            for artist in (self.ax_c, self.c_trace, self.c_point, *(
                    self.overview.artists if self.overview else ())):
                artist.set_visible(False)
            figure.set_size_inches(*WSPACE_ONLY_INCHES, forward=True)
            self.ax_w.set_position(WSPACE_ONLY_PANE)
        if not view.controls:
            for widget in (*self.inputs.buttons, self.target_entry):
                widget.ax.set_visible(False)
        self._redraw(view)
        self._show(view)
        self.inputs.keep_ticking(view)

    @property
    def status(self) -> SlottedLine:
        """Return the status line's text."""
        return self.status_line.line

    @property
    def incomplete(self) -> bool:
        """Return whether the operator sees only what the arm sensed (the scene's model)."""
        return self._view.scene.information.model != "complete"

    def _cspace_coord(self, x: float, y: float) -> str:
        """Return the toolbar's text over C-space: the angles and where the tip would be."""
        q = self.console.in_slice(np.array([x, y]))
        tip = tip_from_config(self._view.scene.arm, q)
        a, b = (joint_label(k) for k in self._view.shown)
        return f"{a}={x:.3f}, {b}={y:.3f} rad; tip at ({tip[0]:.3f}, {tip[1]:.3f})"

    # -- drawing the view ---------------------------------------------------------------------

    def draw(self, *, now: bool = False, settle: bool = False) -> None:
        """Draw the console's view: what changed since it was last drawn.

        ``now`` draws the status line and what became known without waiting for their
        intervals (the end of a drag); so does the tick after which the clock stops, so that
        the last step is drawn whole. ``settle`` (a key let go): a status line not due yet is
        drawn when its interval is over (a one-shot timer), not at once: a quick tap of a key
        costs one status line, not two.
        """
        view = self._view = self.console.view()
        now = now or (self.inputs.ticking and not view.ticking and not settle)
        if "closed" in view.changed:  # the last status line, then the window goes
            self.inputs.stop()
            self.status_line.show(view.status, view.message)
            import matplotlib.pyplot as plt

            plt.close(self.figure)
            return
        if not view.changed and not now:  # a key let go, a tick with nothing new
            self.inputs.keep_ticking(view)
            return
        if view.instruction != self._instruction:  # a trial's end says how it ended
            self._instruction = view.instruction
            self.figure.suptitle(view.instruction, fontsize=12)
        drag = self.obstacle_drag
        if drag.index is not None and view.dragged != drag.index:
            drag.end(self.ax_c, keep_image=self.incomplete)
        if {"scene", "overlays"} & view.changed:
            self._redraw(view)
        elif view.dragged is not None:
            drag.follow(self.ax_w, self.ax_c, view)
        if view.target_text != self._target_text:  # set, or cleared by a new scene
            self._target_text = view.target_text
            self.target_entry.set_text(view.target_text)
        self._show(view, now=now)
        self.inputs.keep_ticking(view)
        if settle and self.status_line.drawn != (self.status.get_text(), view.message):
            self._settle.start()

    def _redraw(self, view: View) -> None:
        """Redraw both panes (obstacles, map, poses, overlays) under the moving artists."""
        for ax, moving in ((self.ax_w, (self.arm, self.tip_trace)),
                           (self.ax_c, (self.c_trace, self.c_point))):
            ax.cla()
            for line in moving:
                ax.add_line(line)
        pair = list(view.shown)
        self._paths_in_slice = []
        for overlay in view.overlays:
            if overlay.kind in _MARKS:
                marks = wrap(overlay.path)
                self.ax_c.plot(marks[:, pair[0]], marks[:, pair[1]], "x",
                               color=OVERLAY_COLOURS[overlay.kind], ms=6, label=overlay.label)
            else:
                plot_path(view.scene, overlay.path, self.ax_w, None,
                          colour=overlay.colour or OVERLAY_COLOURS[overlay.kind])
                self._paths_in_slice.append((overlay, self._plot_in_slice(overlay, view)))
        self._draw_panes(view)
        if self.overview is not None and view.overview is not None:
            self.overview.draw(view.scene, view.overview, view.shown)
        if self.dials is not None:
            self.dials.draw(view.targets[0], view.shown)
        self.world.animate(self.ax_w, self.ax_c, view)
        self._title_window(view.scene.name)
        if any(o.kind == "planner" for o in view.overlays):  # planners: name them
            self.ax_c.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                             borderaxespad=0)
        self.figure.canvas.draw_idle()

    def _plot_in_slice(self, overlay: Overlay, view: View) -> list[Any]:
        """Draw an overlay's path in C-space through the arm's configuration (`plot_path`).

        Three links or more: solid where it lies in the slice, faint elsewhere.
        """
        if view.cspace is None:
            return []
        at = view.theta[-1] if view.scene.arm.dof >= 3 else None
        return plot_path(view.scene, overlay.path, None, self.ax_c, at=at, shown=view.shown,
                         resolution=view.cspace.resolution, label=overlay.label,
                         colour=overlay.colour or OVERLAY_COLOURS[overlay.kind])

    def _draw_panes(self, view: View) -> None:
        """Draw W-space and C-space (the map, or what is known of it) into cleared axes.

        With incomplete information the known map and the sensed obstacle parts change as the
        arm moves, so they are blitted, with everything drawn over the map in C-space.
        """
        world = "shown" if not self.incomplete else "faint" if self.show_world else "hidden"
        names = list(view.world.names) if view.world is not None and view.world.names else None
        plot_workspace(view.scene, self.ax_w, labels=names, world=world)
        if view.cspace is not None:
            plot_cspace_pane(view.scene, view.cspace, self.ax_c, fog=self.incomplete)
            self._split_cspace_title()
        self.sensed, self._known_drawn = None, None
        self._slice_drawn = slice_key(view)
        if self.incomplete and view.world is not None:
            self.sensed = plot_sensed(view.world.obstacles[0], self.ax_w)
            self.ax_w.set_title(view.world.title)
            self._known_drawn = (view.cspace, view.world.obstacles)

    def _update_known(self, view: View, *, now: bool = False,
                      also: Sequence[tuple[Any, ...]] = ()) -> bool:
        """Draw what became known since it was last drawn (incomplete information).

        At most every `known_interval` seconds unless ``now``: the image and what lies over it
        in C-space, the overview, and the sensed parts in W-space, are drawn into the blitted
        background (`BlitManager.draw_into_background`), with the layers ``also`` (the status
        line's). Returns whether it drew (and blitted).
        """
        clock = time.monotonic()
        drawn = (view.cspace, view.world.obstacles)
        if (all(a is b for a, b in zip(drawn, self._known_drawn, strict=True))
                or (not now and clock - self._known_at < self.known_interval)):
            return False
        self._known_drawn, self._known_at = drawn, clock
        self.sensed.remove()
        self.sensed = plot_sensed(view.world.obstacles[0], self.ax_w)
        retitled = view.world.title != self.ax_w.get_title()  # once per obstacle first sensed
        self.ax_w.title.set_text(view.world.title)
        layers = [self.layers.pane(self.ax_w), *([self.layers.title(self.ax_w)] if retitled
                                                 else [])]
        if view.cspace is not None:
            self.ax_c.images[0].set_data(maze_image(view))
            layers.append(self.layers.pane(self.ax_c))
        if self.overview is not None and view.overview is not self.overview.drawn:
            self.overview.draw(view.scene, view.overview, view.shown)
            layers += [self.layers.pane(ax) for ax in self.overview.axes]
        self.blit.draw_into_background(*layers, *also)
        return True

    def _new_slice(self, view: View, also: Sequence[tuple[Any, ...]]) -> bool:
        """Draw the view's slice if it is another than the one drawn; return if it was.

        The C-space pane alone (its image, the overlays' paths solid where they lie in the new
        slice, its title) is drawn into the blitted background, with the overview when its
        images change too (four links or more) and the layers ``also`` (the status line's).
        """
        key = slice_key(view)
        if key == self._slice_drawn:
            return False
        self._slice_drawn = key
        self.ax_c.images[0].set_data(maze_image(view))
        retitled = self._split_cspace_title(view.cspace.title)
        for k, (overlay, artists) in enumerate(self._paths_in_slice):
            for artist in artists:
                artist.remove()
            self._paths_in_slice[k] = (overlay, self._plot_in_slice(overlay, view))
        digits = None if retitled else self.layers.digits(
            self.slice_line, self.layers.pane_top(self.ax_c) + 1)
        layers = [self.layers.pane(self.ax_c),
                  *([self.layers.title(self.ax_c, self.slice_line)] if digits is None
                    else digits)]
        if self.overview is not None and view.overview is not self.overview.drawn:
            self.overview.draw(view.scene, view.overview, view.shown)
            layers += [self.layers.pane(ax) for ax in self.overview.axes]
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
        """After a full draw: note the layers' lines as drawn (`Layers.drawn`).

        The first full draw shows the task: the console's clocks start then.
        """
        if not self._started:
            self._started = True
            self.console.start()
        self.layers.drawn()

    def _title_window(self, name: str) -> None:
        """Name the scene in the window's title (a new scene after ``n`` renames it).

        Only when the name changed: a window manager may redraw the window for a new title.
        """
        manager = getattr(self.figure.canvas, "manager", None)
        title = f"cspace-assist: {name}"
        if manager is not None and title != self._window_title:
            manager.set_window_title(title)
            self._window_title = title

    def _show(self, view: View, *, now: bool = False) -> None:
        """Draw the moving artists at the view's configurations and the status line; blit."""
        scene = view.scene
        theta = view.theta
        joints = joints_from_config(scene.arm, theta[-1])
        self.arm.set_data(joints[:, 0], joints[:, 1])
        tips = self._tips.of(theta, key=scene)
        self.tip_trace.set_data(tips[:, 0], tips[:, 1])
        self.world.show(self.ax_w, self.ax_c, view)
        pair = list(view.shown)
        trace = self._c_points.of(theta[:, pair], key=tuple(pair))
        self.c_trace.set_data(trace[:, 0], trace[:, 1])
        last = wrap(theta[-1])
        self.c_point.set_data([last[pair[0]]], [last[pair[1]]])
        if self.overview is not None and self.overview.drawn is not None:
            self.overview.show(theta[-1], view.shown, view.turned)
        if self.dials is not None:
            self.dials.show(last)
        self.status_line.show(view.status, view.message)
        status = self.status_line.layers(self.layers, view.message, now=now)
        if self.incomplete and self.sensed is not None:
            if self._update_known(view, now=now, also=status):
                return
        elif scene.arm.dof >= 3 and view.cspace is not None:  # the slice through the arm
            if self._new_slice(view, status):
                return
        if status:
            self.blit.draw_into_background(*status)  # and the moving artists over it
            return
        self.blit.update()
