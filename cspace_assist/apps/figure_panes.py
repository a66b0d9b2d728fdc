"""The operator figure's panes beside the two main ones, and the moving world in both.

Each draws a part of a console's `View` into axes of its own: `Overview` the small multiples
and the strip of a C-space of three joints or more, `Dials` a dial per joint of an arm of
four links or more, `MovingWorld` the obstacles that move and the C-space maze of now with
its warning shade, `ObstacleDrag` an obstacle dragged with the edit tool. What moves each
frame is the `BlitManager`'s; `maze_image` is the C-space pane's image of a view.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import shapely
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from ..core.scene import Scene
from ..core.torus import TWO_PI, short_difference, wrap
from ..operators.view import OVERVIEW_SLICES, CSpacePane, OverviewPane, View, joint_label
from .blitting import BlitManager
from .figure_layers import pane_artists
from .plotting import COLOURS, known_image, obstacle_patch, plot_overview_pane, polygon_path

__all__ = ["WARNING_RGBA", "Dials", "MovingWorld", "ObstacleDrag", "Overview", "maze_image",
           "slice_key", "world_image"]

#: Among moving obstacles: the colour of the free cells an obstacle may block within the
#: warning horizon (`CSpacePane.shade`), drawn over the maze.
WARNING_RGBA = (255, 127, 14, 110)


class Overview:
    """The overview of a C-space of three joints or more, under the panes (`plot_overview`).

    Small multiples of slices at evenly spaced angles of the turned joint and the strip of
    their blocked fractions; what moves (the C-point in every slice, the frame round the
    slice nearest the arm's angle, that angle on the strip) is blitted.
    """

    def __init__(self, figure: Any, blit: BlitManager):
        self.figure = figure
        width = 0.78 / OVERVIEW_SLICES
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
        self.drawn: OverviewPane | None = None
        blit.add(*self.artists)

    @property
    def artists(self) -> list[Any]:
        """Return the moving artists."""
        return [self.slice_marks, self.slice_frame, self.strip_mark]

    @property
    def axes(self) -> list[Any]:
        """Return the small multiples' axes and the strip's."""
        return [*self.ax_slices, self.ax_strip]

    def draw(self, scene: Scene, pane: OverviewPane, shown: tuple[int, int]) -> None:
        """Draw the small multiples and the strip of ``pane`` afresh, the moving artists kept."""
        for ax in self.axes:
            ax.cla()
        plot_overview_pane(scene, pane, self.ax_slices, self.ax_strip, shown=shown)
        self.ax_strip.add_line(self.strip_mark)
        self.drawn = pane

    def show(self, q: np.ndarray, shown: tuple[int, int], turned: int) -> None:
        """Show the C-point ``q`` (radians, (n,)) in every slice, the nearest framed."""
        here = wrap(q)
        a, b = shown
        to_figure = self.figure.transFigure.inverted()
        marks = np.array([to_figure.transform(ax.transData.transform((here[a], here[b])))
                          for ax in self.ax_slices])
        self.slice_marks.set_data(marks[:, 0], marks[:, 1])
        angles = self.drawn.angles
        nearest = int(np.argmin(np.abs(short_difference(here[turned], angles))))
        box = self.ax_slices[nearest].get_position()
        self.slice_frame.set_bounds(box.x0 - 0.003, box.y0 - 0.005, box.width + 0.006,
                                    box.height + 0.01)
        self.strip_mark.set_xdata([here[turned], here[turned]])


class Dials:
    """A dial per joint, right of the overview: its angle (a blitted needle), the target's."""

    def __init__(self, figure: Any, dof: int, blit: BlitManager):
        self.dials: list[tuple[int, Any, Any]] = []  # (joint, needle, axes)
        for k in range(dof):
            row, column = divmod(k, 2)
            ax = figure.add_axes((0.865 + 0.065 * column, 0.37 - 0.095 * row, 0.055, 0.075))
            ax.set_navigate(False)
            (needle,) = ax.plot([], [], color=COLOURS["arm"], lw=2, solid_capstyle="round")
            self.dials.append((k, needle, ax))
        blit.add(*(needle for _, needle, _ in self.dials))

    def draw(self, target: np.ndarray, shown: tuple[int, int]) -> None:
        """Draw the dials afresh, the needles kept.

        The ``target``'s ticks (radians, (n,)); the joints ``shown`` named in bold.
        """
        from matplotlib.patches import Circle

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
                         fontweight="bold" if k in shown else "normal")

    def show(self, q: np.ndarray) -> None:
        """Turn the needles to ``q`` (radians, (n,))."""
        for k, needle, _ in self.dials:
            needle.set_data([0.0, np.cos(q[k])], [0.0, np.sin(q[k])])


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


def world_image(pane: CSpacePane) -> np.ndarray:
    """Return the maze of now with its warning shade: RGBA (N, N, 4) uint8, [row, column].

    One image colour-mapped here (a frame draws one image, no colour map): the pane's blocked
    cells as the static map draws them, its shaded free cells in `WARNING_RGBA` over white.
    """
    blocked = (pane.cells == 1).T
    index = blocked.view(np.uint8).copy()
    if pane.shade is not None:
        index |= pane.shade.T.view(np.uint8) << 1
    words = np.take(_world_palette(), index)
    return words.view(np.uint8).reshape(*index.shape, 4)


class MovingWorld:
    """Among moving obstacles: the C-space pane and the moving obstacles, blitted each frame."""

    def __init__(self, blit: BlitManager):
        self.blit = blit
        self.artists: list[Any] = []

    def animate(self, ax_w: Any, ax_c: Any, view: View) -> None:
        """Make the moving obstacles and the C-space pane move, after the panes were drawn.

        Nothing moves in a static scene.
        """
        self.blit.remove(*self.artists)
        self.artists = []
        scene = view.scene
        if not scene.moving:
            return
        moving = {f"{what}-{m.obstacle}" for m in scene.motions for what in ("obstacle", "label")}
        self.artists = [p for p in (*ax_w.patches, *ax_w.texts) if p.get_gid() in moving]
        if view.cspace is not None:  # a W-space trial's page has no maze
            ax_c.images[0].set_data(world_image(view.cspace))
            self.artists += pane_artists(ax_c)[1:]
        self.blit.add(*self.artists)

    def show(self, ax_w: Any, ax_c: Any, view: View) -> None:
        """Move the world on to the view's: the maze of now, the moving obstacles where they are."""
        if not self.artists or view.world is None:
            return
        if view.cspace is not None:
            ax_c.images[0].set_data(world_image(view.cspace))
        obstacles = view.world.obstacles
        for index in (m.obstacle for m in view.scene.motions):
            for label in (a for a in self.artists if a.get_gid() == f"label-{index}"):
                label.xy = tuple(obstacles[index].bounds[2:])  # its name goes with it
            gid = f"obstacle-{index}"
            old = [p for p in self.artists if p.get_gid() == gid]
            parts = shapely.get_parts(obstacles[index])
            if len(old) == len(parts):  # a rigid motion: the same parts, moved in place
                for patch, part in zip(old, parts, strict=True):
                    patch.set_path(polygon_path(part))
                continue
            self.blit.remove(*old)
            for patch in old:
                patch.remove()
                self.artists.remove(patch)
            new = [ax_w.add_patch(obstacle_patch(poly, index)) for poly in parts]
            self.artists += new
            self.blit.add(*new)


def maze_image(view: View) -> np.ndarray:
    """Return the C-space image's data for a view's pane: its cells, known or of now.

    (N, N) cells [row, column] for the map (``Greys``), or (N, N, 4) uint8 colours: what is
    known (`known_image`), or among moving obstacles the maze of now (`world_image`).
    """
    pane = view.cspace
    if view.scene.information.model != "complete":
        return known_image(pane.cells)
    return world_image(pane) if view.scene.moving else pane.cells.T


def slice_key(view: View) -> tuple[Any, ...] | None:
    """Return which slice the view's C-space pane is: its pair, the other joints' cells."""
    pane = view.cspace
    if pane is None:
        return None
    h = TWO_PI / pane.resolution
    return (pane.shown, tuple(int(np.mod(a, TWO_PI) // h) for k, a in enumerate(pane.through)
                              if k not in pane.shown))


class ObstacleDrag:
    """An obstacle dragged with the edit tool: it and the map blitted, the rest drawn once.

    Attributes
    ----------
    index : int or None
        The obstacle dragged.
    """

    def __init__(self, blit: BlitManager):
        self.blit = blit
        self.index: int | None = None
        self._patches: list[Any] = []

    def follow(self, ax_w: Any, ax_c: Any, view: View) -> None:
        """Begin the drag of the view's dragged obstacle, or draw it and the map where it is."""
        image = ax_c.images[0]
        if self.index is None:  # the drag begins
            self.index = view.dragged
            self._patches = [p for p in ax_w.patches if p.get_gid() == f"obstacle-{self.index}"]
            self.blit.add(*self._patches, image)
            ax_w.figure.canvas.draw()
            return
        image.set_data(maze_image(view))
        self.blit.remove(*self._patches)
        for patch in self._patches:
            patch.remove()
        self._patches = [ax_w.add_patch(obstacle_patch(poly, self.index))
                         for poly in shapely.get_parts(view.scene.obstacles[self.index])]
        self.blit.add(*self._patches)

    def end(self, ax_c: Any, *, keep_image: bool = False) -> None:
        """Put the obstacle and the map back into the static background.

        ``keep_image``: the map stays blitted (what is known is, with incomplete information).
        """
        self.blit.remove(*self._patches, *([] if keep_image else ax_c.images[:1]))
        self._patches, self.index = [], None
