"""The operator's figure of a 3-D scene: W-space in 3-D beside C-space, drawn from `View3D`.

W-space is matplotlib's 3-D axes: the obstacles as their shapes (boxes, spheres, capsules,
cylinders, mesh hulls), the arm's links as thick segments along their capsules' axes with its
joints, the tool point and the target's. The right button turns the view and the middle one
zooms, so the left button stays the controls'. C-space is the map of the first two steered
joints (for three, the slice at the third's angle, which the wheel turns, and below it the
overview: small multiples along the third joint, the nearest to the slice framed), the
C-point, its trace and the target. Inputs go to the console (`Console3D`); the figure draws
what its view says, and redraws only the arm and the C-point between frames (blitting over a
background drawn when the view turns or the figure resizes). In a study's trial it shows the
panes the condition shows (W-space alone for jogging), the instruction above them and the
time left, starts the trial's clock at its first frame and closes when the console says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..core.text import plain
from ..core.urdf import UrdfShape
from ..operators.console3d import Console3D, View3D
from .cell_image import show_cells
from .plotting import COLOURS

__all__ = ["TICK_MS", "OperatorFigure3D", "shape_faces"]

#: Milliseconds between the console's ticks while the pointer holds the C-point.
TICK_MS = 33


def shape_faces(shape: UrdfShape, frame: np.ndarray, sides: int = 12) -> list[np.ndarray]:
    """Return a shape's surface as polygons (each (V, 3), metres) in the world, for drawing.

    Boxes by their six faces, meshes by their hull's triangles, spheres, capsules and
    cylinders by bands of ``sides`` quadrilaterals (a capsule with its hemispheres).
    """
    if shape.kind == "box":
        h = shape.size / 2
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
        faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4],
                 [1, 3, 7, 5]]
        local = [corners[f] for f in faces]
    elif shape.kind == "mesh":
        from scipy.spatial import ConvexHull

        hull = ConvexHull(shape.hull)
        local = [shape.hull[simplex] for simplex in hull.simplices]
    else:
        radius = float(shape.size[0])
        half = 0.0 if shape.kind == "sphere" else float(shape.size[1]) / 2
        angle = np.linspace(0, 2 * np.pi, sides + 1)
        if shape.kind == "cylinder":
            heights, radii = np.array([-half, half]), np.array([radius, radius])
        else:  # a sphere, or a capsule's hemispheres about its axis's ends
            polar = np.linspace(0, np.pi, sides // 2 + 1)
            heights = np.concatenate([-half - radius * np.cos(polar[: sides // 4 + 1]),
                                      half - radius * np.cos(polar[sides // 4:])])
            radii = np.concatenate([radius * np.sin(polar[: sides // 4 + 1]),
                                    radius * np.sin(polar[sides // 4:])])
        ring = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        local = []
        for k in range(len(heights) - 1):
            for j in range(sides):
                local.append(np.array([[*(radii[k] * ring[j]), heights[k]],
                                       [*(radii[k] * ring[j + 1]), heights[k]],
                                       [*(radii[k + 1] * ring[j + 1]), heights[k + 1]],
                                       [*(radii[k + 1] * ring[j]), heights[k + 1]]]))
    return [face @ frame[:3, :3].T + frame[:3, 3] for face in local]


class OperatorFigure3D:
    """The operator's figure of a `Console3D` (see the module).

    Parameters
    ----------
    console : Console3D
    figure : matplotlib Figure, optional
        Drawn into (a new pyplot figure by default).
    """

    def __init__(self, console: Console3D, figure: Any = None):
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        if figure is None:
            import matplotlib.pyplot as plt

            figure = plt.figure(figsize=(12, 6))
        self.console, self.fig = console, figure
        view = console.view()
        scene = view.scene
        manager = getattr(figure.canvas, "manager", None)
        if manager is not None:  # a window: named for the scene
            manager.set_window_title(f"cspace-assist: {scene.name}")
        grid = figure.add_gridspec(4, 16, left=0.03, right=0.98, bottom=0.08, top=0.9,
                                   wspace=0.6, hspace=0.5)
        overview = view.overview
        pane = view.cells is not None  # the C-space pane is shown
        self.ax_w = figure.add_subplot(grid[:, :8] if pane else grid[:, :], projection="3d",
                                       label="wspace")
        self.ax_c = None if not pane else figure.add_subplot(
            grid[:3, 9:] if overview is not None else grid[:, 9:], label="cspace")
        right = figure.add_gridspec(4, len(overview.angles) if overview else 1, left=0.53,
                                    right=0.98, bottom=0.06, top=0.9, wspace=0.15)
        #: Three steered joints: the overview's small multiples along the third joint.
        self.ax_overview = [] if overview is None else [
            figure.add_subplot(right[3, k], label=f"overview-{k}")
            for k in range(len(overview.angles))]
        for ax, cells, angle in zip(self.ax_overview, (overview.cells if overview else ()),
                                    (overview.angles if overview else ()), strict=True):
            show_cells(ax, cells.T, view.extent, cmap="Greys", vmin=0, vmax=1.25)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{angle:.2f}", fontsize=7)
        self.ax_w.mouse_init(rotate_btn=3, pan_btn=[], zoom_btn=2)
        for shape in scene.obstacles:
            self.ax_w.add_collection3d(Poly3DCollection(
                shape_faces(shape, shape.frame), facecolor=COLOURS["obstacle"], alpha=0.35,
                edgecolor="none"))
        # The arm's reach: the chain's lengths from the root, and a margin.
        reach = float(sum(np.linalg.norm(j.origin[:3, 3]) for j in scene.chain)) + 0.15
        for setter in (self.ax_w.set_xlim, self.ax_w.set_ylim):
            setter(-reach, reach)
        self.ax_w.set_zlim(-0.1, reach)
        self.ax_w.set_box_aspect((2 * reach, 2 * reach, reach + 0.1))
        self.ax_w.set_xlabel("x (m)")
        self.ax_w.set_ylabel("y (m)")
        self.ax_w.set_zlabel("z (m)")
        self.ax_w.set_title(f"{plain(scene.name)}: W-space (right button turns the view)",
                            fontsize=10)
        if view.target_tool is not None:
            self.ax_w.plot(*view.target_tool[:, None], "*", color=COLOURS["target"], ms=12)
        self._links = [self.ax_w.plot([], [], [], "-", lw=3, color=COLOURS["arm"],
                                      solid_capstyle="round", animated=True)[0]
                       for _ in view.links]
        self._skeleton = self.ax_w.plot([], [], [], "o-", color="#1b4f72", lw=1, ms=4,
                                        animated=True)[0]
        self._tool = self.ax_w.plot([], [], [], "o", color=COLOURS["arm"], ms=7,
                                    mec="white", animated=True)[0]
        self._instruction = figure.text(0.5, 0.97, plain(view.instruction), ha="center",
                                        va="top", fontsize=11)
        self._status = figure.text(0.01, 0.01, "", fontsize=9, family="monospace",
                                   animated=True)
        self._background = None
        self._cells = view.cells
        self._trace = self._point = self._image = None
        if pane:
            self._draw_cspace_pane(view)
        canvas = figure.canvas
        canvas.mpl_connect("draw_event", self._on_draw)
        canvas.mpl_connect("button_press_event", self._on_press)
        canvas.mpl_connect("motion_notify_event", self._on_motion)
        canvas.mpl_connect("button_release_event", self._on_release)
        canvas.mpl_connect("scroll_event", self._on_scroll)
        canvas.mpl_connect("key_press_event", self._on_key)
        self._timer = canvas.new_timer(interval=TICK_MS)
        self._timer.add_callback(self._on_tick)
        self._ticking = False
        self._started = False
        self.show(view)

    def _draw_cspace_pane(self, view: View3D) -> None:
        """Draw the C-space pane's map, axes, target, and the C-point's artists."""
        scene = view.scene
        self._image = show_cells(self.ax_c, view.cells.T, view.extent, cmap="Greys", vmin=0,
                                 vmax=1.25)
        self.ax_c.set_xlim(*view.extent[:2])
        self.ax_c.set_ylim(*view.extent[2:])
        self.ax_c.set_xlabel(f"{plain(scene.steered[0])} (rad)")
        self.ax_c.set_ylabel(f"{plain(scene.steered[1])} (rad)")
        steer = ("drag the C-point" + ("; the wheel turns " + plain(scene.steered[2])
                                       if scene.dof >= 3 else "")
                 if view.controls else "the recording (space plays)")
        self.ax_c.set_title(f"C-space: {steer}", fontsize=10)
        if view.target is not None:
            self.ax_c.plot(*view.target, "*", color=COLOURS["target"], ms=12, mec="white")
        self._trace = self.ax_c.plot([], [], "-", color=COLOURS["arm"], lw=1,
                                     animated=True)[0]
        self._point = self.ax_c.plot([], [], "o", color=COLOURS["arm"], ms=8, mec="white",
                                     animated=True)[0]
        self._mark_overview(view)

    # -- drawing ----------------------------------------------------------------------------

    def _artists(self) -> list[Any]:
        pane = [] if self._point is None else [self._trace, self._point]
        return [*self._links, self._skeleton, self._tool, *pane, self._status]

    def _on_draw(self, event: Any) -> None:
        """Keep the background the figure drew (everything but the moving artists).

        The first frame is when the task is shown: the console's clocks start then, and its
        ticks (a trial's time goes on without inputs).
        """
        if not self._started:
            self._started = True
            self.console.start()
            self._keep_ticking()
        self._background = self.fig.canvas.copy_from_bbox(self.fig.bbox)
        for artist in self._artists():
            self.fig.draw_artist(artist)

    def show(self, view: View3D) -> None:
        """Set the artists to ``view`` and put them on the canvas (blitted when it can)."""
        for line, (shape, frame) in zip(self._links, view.links, strict=True):
            half = 0.0 if shape.kind in ("sphere", "box", "mesh") else float(shape.size[1]) / 2
            ends = np.array([[0, 0, -half], [0, 0, half]]) @ frame[:3, :3].T + frame[:3, 3]
            line.set_data_3d(*ends.T)
            line.set_linewidth(max(2.0, 90.0 * float(shape.size[0])))
        self._skeleton.set_data_3d(*view.joints.T)
        self._tool.set_data_3d(*view.tool[:, None])
        if self._point is not None:
            self._trace.set_data(*view.trace.T)
            self._point.set_data(*view.point[:, None])
        self._status.set_text(" | ".join(plain(field) for field in view.status))
        if plain(view.instruction) != self._instruction.get_text():  # the trial ended
            self._instruction.set_text(plain(view.instruction))
            self._background = None
        if view.cells is not self._cells:  # another slice: the background changes
            self._cells = view.cells
            self._image.set_data(view.cells.T)
            self._mark_overview(view)
            self._background = None
        canvas = self.fig.canvas
        if self._background is None:
            canvas.draw()
            return
        canvas.restore_region(self._background)
        for artist in self._artists():
            self.fig.draw_artist(artist)
        canvas.blit(self.fig.bbox)

    def _mark_overview(self, view: View3D) -> None:
        """Frame the small multiple nearest the slice shown in the arm's colour."""
        if view.overview is None:
            return
        nearest = int(np.argmin(np.abs(view.overview.angles - view.third)))
        for k, ax in enumerate(self.ax_overview):
            for spine in ax.spines.values():
                spine.set_color(COLOURS["arm"] if k == nearest else "black")
                spine.set_linewidth(2.0 if k == nearest else 0.8)

    # -- inputs -----------------------------------------------------------------------------

    def _on_press(self, event: Any) -> None:
        if self.ax_c is not None and event.inaxes is self.ax_c and event.xdata is not None:
            self.console.press("cspace", np.array([event.xdata, event.ydata]),
                               button=int(event.button))
            self._keep_ticking()

    def _on_motion(self, event: Any) -> None:
        if self.ax_c is not None and event.inaxes is self.ax_c and event.xdata is not None:
            self.console.drag("cspace", np.array([event.xdata, event.ydata]))
            self.console.tick()
            self.show(self.console.view())
        elif event.inaxes is self.ax_w and event.button == 3:
            self._background = None  # the view turns: the background with it

    def _on_release(self, event: Any) -> None:
        self.console.release()
        self.show(self.console.view())

    def _on_scroll(self, event: Any) -> None:
        if self.ax_c is not None and event.inaxes is self.ax_c:
            self.console.scroll("cspace", int(np.sign(event.step)))
            self.show(self.console.view())

    def _on_key(self, event: Any) -> None:
        if event.key is not None:
            self.console.key(event.key)
            self._close_if_asked()
            self.show(self.console.view())

    def _keep_ticking(self) -> None:
        if self.console.ticking and not self._ticking:
            self._ticking = True
            self._timer.start()

    def _on_tick(self) -> None:
        if not self.console.ticking:
            self._timer.stop()
            self._ticking = False
            return
        self.console.tick()
        if not self._close_if_asked():
            self.show(self.console.view())

    def _close_if_asked(self) -> bool:
        """Close the figure when the console asks (a trial over); return whether it did."""
        if not self.console.closed:
            return False
        import matplotlib.pyplot as plt

        self._timer.stop()
        plt.close(self.fig)
        return True
