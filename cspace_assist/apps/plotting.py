"""Pictures of W-space and C-space with matplotlib.

Like ``shapely.plotting``: matplotlib is imported inside the functions, every function takes an
``ax`` (the current axes when omitted), draws, and returns what it drew. Nothing else in the
core imports matplotlib.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry
from shapely.plotting import patch_from_polygon

from ..core.arm import joints_from_config, tip_from_config
from ..core.cspace_map import CSpaceMap, slice_cells
from ..core.scene import Scene, target_configs
from ..core.sensing import KnownMap
from ..core.text import counted, plain
from ..core.torus import TWO_PI, wrap, wrapped_polyline
from ..operators.view import (
    OVERVIEW_SLICES,
    CSpacePane,
    OverviewPane,
    cspace_pane,
    cspace_what,
    joint_label,
    overview_angles,
    overview_pane,
    sensed_title,
    slice_title,
)
from .cell_image import show_cells

World = Literal["shown", "faint", "hidden"]

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "COLOURS",
    "cspace_figure",
    "cspace_png",
    "cspace3d_png",
    "png_bytes",
    "cspace_slice",
    "KNOWN_COLOURS",
    "known_figure",
    "known_image",
    "obstacle_patch",
    "plot_path",
    "plot_sensed",
    "sensed_title",
    "sensed_patch",
    "plot_path_on_figure",
    "plot_arm",
    "plot_cspace",
    "plot_cspace_pane",
    "plot_overview_pane",
    "cspace_title",
    "OFF_SLICE_ALPHA",
    "OVERVIEW_SLICES",
    "figure_slices",
    "fine_path",
    "in_slice",
    "joint_label",
    "overview_angles",
    "plot_overview",
    "plot_workspace",
]

COLOURS = {
    "obstacle": "#3b3b3b",
    "start": "#1a9641",
    "target": "#d7191c",
    "arm": "#2b83ba",
    "reach": "#9e9e9e",
}
#: Obstacles are labelled O1, O2, ... in W-space when there are at most this many.
_MAX_LABELLED = 30
#: The known map's colours: unknown (fog), known free, known blocked.
KNOWN_COLOURS = ("#b8c4d0", "#ffffff", COLOURS["obstacle"])
_PI_TICKS = (0.0, np.pi / 2, np.pi, 3 * np.pi / 2, TWO_PI)
_PI_LABELS = ("0", "π/2", "π", "3π/2", "2π")
#: The torus square's extent in its panes: (left, right, bottom, top), radians.
_SQUARE = (0.0, TWO_PI, 0.0, TWO_PI)


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        import matplotlib.pyplot as plt

        ax = plt.gca()
    return ax


def plot_arm(scene: Scene, q: np.ndarray, ax: Axes | None = None, *, colour: str = COLOURS["arm"],
             alpha: float = 1.0, label: str | None = None) -> list[Any]:
    """Draw the arm at configuration ``q`` (shape (n,), radians); return the artists.

    Links are drawn as lines, or as capsules when the arm has a link radius; joints as dots.
    """
    ax = _axes(ax)
    joints = joints_from_config(scene.arm, q)
    artists: list[Any] = []
    if scene.arm.link_radius > 0:
        body = shapely.LineString(joints).buffer(scene.arm.link_radius)
        artists.append(ax.add_patch(patch_from_polygon(body, facecolor=colour, alpha=0.35 * alpha,
                                                       edgecolor="none")))
    (line,) = ax.plot(joints[:, 0], joints[:, 1], "-", color=colour, lw=2.5, alpha=alpha,
                      solid_capstyle="round", label=label)
    (dots,) = ax.plot(joints[:-1, 0], joints[:-1, 1], "o", color=colour, ms=5, alpha=alpha)
    return [*artists, line, dots]


def plot_workspace(scene: Scene, ax: Axes | None = None, *, show_poses: bool = True,
                   labels: list[str] | None = None, world: World = "shown") -> list[Any]:
    """Draw W-space: the obstacles (named), the reach annulus, and the start and target poses.

    A target given as an endpoint position (x, y) is drawn in both its elbows' poses.

    ``labels`` names the obstacles (``O1``, ``O2``, ... by default); they are written when
    there are at most 30. ``world`` ``"faint"`` draws the obstacles as faint outlines, unnamed,
    and ``"hidden"`` leaves them out (an operator with incomplete information sees only what
    the arm sensed: `plot_sensed`). Returns the artists drawn.
    """
    ax = _axes(ax)
    artists: list[Any] = []
    inner, outer = scene.arm.reach
    for radius in (inner, outer):
        if radius > 0:
            artists.append(ax.add_patch(_circle(radius)))
    for k, geom in enumerate(scene.obstacles if world != "hidden" else ()):
        for poly in shapely.get_parts(geom):
            style = {} if world == "shown" else {"alpha": 0.18, "facecolor": "none"}
            artists.append(ax.add_patch(obstacle_patch(poly, k, **style)))
        if world == "shown" and len(scene.obstacles) <= _MAX_LABELLED:
            _, _, right, top = geom.bounds
            name = labels[k] if labels is not None else f"O{k + 1}"
            artists.append(ax.annotate(name, (right, top), xytext=(2, 2),
                                       textcoords="offset points", fontsize=8, color="#303030",
                                       gid=f"label-{k}"))
    if show_poses:
        artists += plot_arm(scene, scene.start.config, ax, colour=COLOURS["start"], label="S")
        # A target given as (x, y) is reached with either elbow: both poses, the second faint.
        targets = target_configs(scene)
        for k, q in enumerate(targets):
            label = ("T" if len(targets) == 1 else "T (both elbows)") if k == 0 else None
            artists += plot_arm(scene, q, ax, colour=COLOURS["target"], label=label,
                                alpha=1.0 if k == 0 else 0.45)
        ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    (base,) = ax.plot([0], [0], "ks", ms=7)
    artists.append(base)
    pad = 1.08 * outer
    ax.set_xlim(-pad, pad)
    ax.set_ylim(-pad, pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(f"W-space: {counted(len(scene.obstacles), 'obstacle')}")
    return artists


def obstacle_patch(polygon: shapely.Polygon, index: int, **kwargs: Any) -> Any:
    """Return the patch of one polygon of obstacle ``index``, with gid ``obstacle-<index>``."""
    style = {"facecolor": COLOURS["obstacle"], "edgecolor": "black", "lw": 0.8, **kwargs}
    return patch_from_polygon(polygon, gid=f"obstacle-{index}", **style)


def polygon_path(polygon: shapely.Polygon) -> Any:
    """Return the matplotlib Path of a polygon, as `obstacle_patch` draws it (to move a patch)."""
    return patch_from_polygon(polygon).get_path()


def sensed_patch(known: KnownMap | BaseGeometry) -> Any:
    """Return the patch of the obstacle parts the arm has sensed (`KnownMap.sensed`).

    ``known``: what is known, or its sensed parts (a view's `WorldPane.obstacles`).
    """
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    sensed = known.sensed if isinstance(known, KnownMap) else known
    parts = [p for p in shapely.get_parts(sensed) if isinstance(p, shapely.Polygon)]
    if not parts:
        return PathPatch(Path(np.zeros((1, 2))), visible=False)
    return patch_from_polygon(shapely.MultiPolygon(parts), facecolor=COLOURS["obstacle"],
                              edgecolor="black", lw=0.6, gid="sensed")


def plot_sensed(known: KnownMap | BaseGeometry, ax: Axes | None = None) -> Any:
    """Draw what the arm has sensed of the obstacles in W-space; return the patch.

    ``known``: what is known, or its sensed parts (`sensed_patch`).
    """
    return _axes(ax).add_patch(sensed_patch(known))


def _circle(radius: float) -> Any:
    from matplotlib.patches import Circle

    return Circle((0, 0), radius, fill=False, ls=":", color=COLOURS["reach"], lw=0.8)


def cspace_slice(cmap: CSpaceMap, at: np.ndarray | None = None,
                 shown: tuple[int, int] = (0, 1)) -> np.ndarray:
    """Return the occupancy drawn for a map, shape (N, N) bool, indexed [shown[0], shown[1]].

    The map itself for two joints; for three or more, its slice of the ``shown`` joints
    through configuration ``at`` (radians, shape (n,); the start by default).
    """
    return _slice(cmap.occupied, _through(cmap.scene, at), shown)


def known_image(known: KnownMap | np.ndarray, at: np.ndarray | None = None,
                shown: tuple[int, int] = (0, 1)) -> np.ndarray:
    """Return the picture of what is known, shape (N, N, 4) uint8 RGBA, indexed [rows, columns].

    The slice of ``known.state`` (or of a state array) of the ``shown`` joints through ``at``
    (three joints or more; columns along ``shown[0]``) in the colours of `KNOWN_COLOURS`,
    ready for `show_cells` (or ``imshow(..., origin="lower")``): colouring it here spares
    the colour mapping at every redraw.
    """
    from matplotlib.colors import to_rgba_array

    state = known.state if isinstance(known, KnownMap) else np.asarray(known)
    palette = (to_rgba_array(KNOWN_COLOURS) * 255).round().astype(np.uint8)
    return palette[_slice(state, at, shown).T + 1]


def known_figure(scene: Scene, runs: dict[str, Any], title: str) -> Figure:
    """Return a figure of what each run knew at its end: one C-space pane per run.

    ``runs`` maps a method's name to an object with ``known`` (a `KnownMap` state array) and
    ``known_path`` (the run's path, (K, n), or None); the fog is what stayed unknown.
    """
    from matplotlib.figure import Figure

    count = len(runs)
    columns = min(count, 4)
    rows = -(-count // columns)
    fig = Figure(figsize=(3.6 * columns, 3.8 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, columns)).ravel()
    for ax, (method, run) in zip(axes, runs.items(), strict=False):
        show_cells(ax, known_image(run.known, scene.start.config), _SQUARE)
        if run.known_path is not None and len(run.known_path) > 1:
            plot_path(scene, run.known_path, None, ax, colour=COLOURS["arm"])
        known = float((np.asarray(run.known) >= 0).mean())
        ax.set_title(f"{plain(method)}\nknown {100 * known:.1f}%", fontsize=9)
        ax.set_xticks(_PI_TICKS, _PI_LABELS, fontsize=7)
        ax.set_yticks(_PI_TICKS, _PI_LABELS, fontsize=7)
    for ax in axes[count:]:
        ax.set_visible(False)
    fig.suptitle(f"{plain(title)}: what each run knew at its end (fog: unknown, dark: known "
                 "blocked)")
    return fig


def _slice(cells: np.ndarray, at: np.ndarray | None, shown: tuple[int, int]) -> np.ndarray:
    if cells.ndim == 2:
        return cells
    return slice_cells(cells, at, shown)


def _through(scene: Scene, at: np.ndarray | None) -> np.ndarray:
    """Return the configuration a slice goes through: ``at``, or the scene's start."""
    return np.asarray(scene.start.config if at is None else at, dtype=float)


def _hidden(dof: int, shown: tuple[int, ...]) -> list[int]:
    """Return the joints a slice of ``shown`` does not show (0-based)."""
    return [k for k in range(dof) if k not in shown]


def plot_cspace(cmap: CSpaceMap, ax: Axes | None = None, *, show_poses: bool = True,
                at: np.ndarray | None = None, known: KnownMap | None = None,
                shown: tuple[int, int] = (0, 1)) -> list[Any]:
    """Draw C-space: virtual obstacles dark on the torus square, start, target, wrapped edges.

    ``theta1`` runs along the horizontal axis and ``theta2`` along the vertical one, in
    radians. Arrows on the edges mark which edges are glued (single arrows: left to right;
    double arrows: bottom to top). For an arm of three links or more the square is the slice
    of the ``shown`` joints through configuration ``at`` (the start by default), and the
    start and target are drawn where they project onto it (T's label gives the angles of the
    joints not shown that it needs). With ``known`` (incomplete information), what the
    operator knows is drawn instead of the map: fog where nothing is known, known blocked
    dark, known free white. The image is the first artist returned (``ax.images[0]``).
    """
    at = _through(cmap.scene, at)
    shown = (0, 1) if cmap.dof == 2 else tuple(shown)
    pane = cspace_pane(cmap.occupied if known is None else known.state, at, shown,
                       what=cspace_what(cmap, known))
    return plot_cspace_pane(cmap.scene, pane, ax, show_poses=show_poses, fog=known is not None)


def plot_cspace_pane(scene: Scene, pane: CSpacePane, ax: Axes | None = None, *,
                     show_poses: bool = True, fog: bool = False) -> list[Any]:
    """Draw a view's C-space pane (`plot_cspace`): its cells, the start, the target, its title.

    ``fog``: the cells are what is known (-1 unknown, 0 free, 1 blocked), drawn in
    `KNOWN_COLOURS`, and the legend says what the colours mean.
    """
    ax = _axes(ax)
    shown = pane.shown
    if fog:
        image = show_cells(ax, known_image(pane.cells), _SQUARE)
    else:
        image = show_cells(ax, pane.cells.T, _SQUARE, cmap="Greys", vmin=0, vmax=1.25)
    image.set_mouseover(False)  # the toolbar gives the angles; the cell's value says nothing
    artists: list[Any] = [image, *_wrap_marks(ax)]
    if show_poses:
        s = _on_square(scene.start.config[None, list(shown)])
        artists += ax.plot(s[:, 0], s[:, 1], "o", color=COLOURS["start"], ms=8, mec="white",
                           label="S", clip_on=False, zorder=5)
        targets = target_configs(scene)
        t = _on_square(targets[:, list(shown)])
        label = "T" if len(targets) == 1 else "T (both elbows)"
        hidden = _hidden(scene.arm.dof, shown)
        if len(hidden) == 1:  # where T lies along the other joint: the slice it needs
            needs = ", ".join(f"{q[hidden[0]] % TWO_PI:.2f}" for q in targets)
            label += f", {joint_label(hidden[0])} = {needs}"
        elif hidden:
            label += ", " + "; ".join(", ".join(f"{joint_label(k)} = {q[k] % TWO_PI:.2f}"
                                               for k in hidden) for q in targets)
        artists += ax.plot(t[:, 0], t[:, 1], "*", color=COLOURS["target"], ms=14, mec="white",
                           label=label, clip_on=False, zorder=5)
        handles = ax.get_legend_handles_labels()[0]
        if fog:  # what the colours of the known map mean
            from matplotlib.patches import Patch

            handles += [Patch(facecolor=colour, edgecolor="#808080", lw=0.5, label=label)
                        for colour, label in zip(KNOWN_COLOURS, ("fog: not known",
                                                                  "known free",
                                                                  "known blocked"), strict=True)]
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                  borderaxespad=0)
    ax.set_xticks(_PI_TICKS, _PI_LABELS)
    ax.set_yticks(_PI_TICKS, _PI_LABELS)
    ax.set_xlim(0, TWO_PI)
    ax.set_ylim(0, TWO_PI)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{joint_label(shown[0])} (rad); arrows mark the glued edges")
    ax.set_ylabel(f"{joint_label(shown[1])} (rad)")
    ax.set_title(pane.title)
    return artists


def cspace_title(cmap: CSpaceMap, at: np.ndarray | None = None,
                 known: KnownMap | None = None, shown: tuple[int, int] = (0, 1)) -> str:
    """Return the C-space pane's title: what it shows, the map's size and where the slice is.

    For three links or more the slice is named by the angles, of the joints not shown, of
    its cells' centres (`slice_title`; through ``at``, radians, any values; the start by
    default).
    """
    return slice_title(cspace_what(cmap, known), cmap.resolution, _through(cmap.scene, at),
                       shown)


#: The ``gid`` of the torus identification arrows' artists (`_wrap_marks`).
WRAP_MARKS_GID = "wrap marks"
#: The size of the arrows' heads, points; their half width is a quarter of it.
_WRAP_HEAD_PT = 12
#: How far the arrows stick out beyond the square's edges, points: a head's half width.
WRAP_MARKS_REACH_PT = _WRAP_HEAD_PT / 4


def _wrap_marks(ax: Axes) -> list[Any]:
    """Draw the torus identification arrows on the four edges of the square.

    Single arrows up the left and right edges (glued to each other), double arrows along the
    bottom and top: the shafts one line, the heads one line of markers a direction (three
    artists, cheap to draw again with each new slice or frame of a moving world).
    """
    from matplotlib.markers import MarkerStyle
    from matplotlib.path import Path
    from matplotlib.transforms import Affine2D

    m, d = np.pi, 0.25
    style = {"color": "#f0a30a", "clip_on": False, "zorder": 3, "gid": WRAP_MARKS_GID}
    ups = [(x, m - d, m + d) for x in (0.0, TWO_PI)]  # x, from y, to y
    rights = [(y, m + off - d, m + off + d) for y in (0.0, TWO_PI) for off in (-0.18, 0.18)]
    shafts = [[(x, a), (x, b), (np.nan, np.nan)] for x, a, b in ups]
    shafts += [[(a, y), (b, y), (np.nan, np.nan)] for y, a, b in rights]
    xy = np.concatenate(shafts)
    # A head's tip at its marker's point: a triangle pointing along +x from the origin back.
    head = Path([(0.0, 0.0), (-1.0, -0.5), (-1.0, 0.5), (0.0, 0.0)], closed=True)
    heads = {"ls": "none", "ms": _WRAP_HEAD_PT, **style}
    return [*ax.plot(xy[:, 0], xy[:, 1], "-", lw=2, solid_capstyle="butt", **style),
            *ax.plot([b for _, _, b in rights], [y for y, _, _ in rights],
                     marker=MarkerStyle(head), **heads),
            *ax.plot([x for x, _, _ in ups], [b for _, _, b in ups],
                     marker=MarkerStyle(head, transform=Affine2D().rotate_deg(90)), **heads)]


def _on_square(qs: np.ndarray) -> np.ndarray:
    """Return configurations (K, 2) wrapped into the square, repeated on every glued copy.

    A point on an edge (``theta = 0``) is also drawn on the opposite edge, and a corner point
    on all four corners, as the paper marks its target T.
    """
    out = []
    for q in wrap(qs):
        xs = [q[0], TWO_PI] if np.isclose(q[0], 0.0, atol=1e-9) else [q[0]]
        ys = [q[1], TWO_PI] if np.isclose(q[1], 0.0, atol=1e-9) else [q[1]]
        out += [(x, y) for x in xs for y in ys]
    return np.array(out)



def cspace_figure(cmap: CSpaceMap, title: str | None = None) -> Figure:
    """Return a new figure with W-space beside C-space (the paper's figures 3 and 4).

    For an arm of three links or more, C-space is shown as two (theta1, theta2) slices, at
    the start's and at the target's configuration, and under them the overview of the whole
    C-obstacle through the start (`plot_overview`: small multiples along theta3, and each
    theta3's blocked share). Axes are labelled ``"wspace"``, ``"cspace"`` (the slices) and
    ``"overview"`` (``ax.get_label()``); ``fig.axes[0]`` is W-space. Made with
    ``matplotlib.figure.Figure`` directly, so it needs no display and no pyplot. ``title``
    replaces the scene's name in the heading.
    """
    from matplotlib.figure import Figure

    scene = cmap.scene
    if cmap.dof == 2:
        fig = Figure(figsize=(11, 5.4), layout="constrained")
        ax_w, ax_c = fig.subplots(1, 2)
        plot_workspace(scene, ax_w)
        plot_cspace(cmap, ax_c)
        ax_cs = [ax_c]
    else:
        fig = Figure(figsize=(16.5, 9.0), layout="constrained")
        top, bottom = fig.subfigures(2, 1, height_ratios=(2.6, 1.0))
        ax_w, *ax_cs = top.subplots(1, 3)
        plot_workspace(scene, ax_w)
        for ax, pose in zip(ax_cs, (scene.start, scene.target), strict=True):
            plot_cspace(cmap, ax, at=pose.config)
        grid = bottom.add_gridspec(2, OVERVIEW_SLICES, height_ratios=(3.0, 1.0))
        slices = [bottom.add_subplot(grid[0, k]) for k in range(OVERVIEW_SLICES)]
        strip = bottom.add_subplot(grid[1, :])
        plot_overview(cmap, slices, strip)
        for ax in (*slices, strip):
            ax.set_label("overview")
        bottom.suptitle("the whole C-obstacle through S: slices along θ3, and each θ3's share "
                        "of blocked cells", fontsize=10)
    ax_w.set_label("wspace")
    for ax in ax_cs:
        ax.set_label("cspace")
    exists = "a path exists" if cmap.path_exists else "no path exists"
    fig.suptitle(f"{plain(title or scene.name)}: "
                 f"{counted(cmap.free_component_count, 'free component')}, {exists}")
    return fig




def plot_overview(cmap: CSpaceMap, axes: list[Axes], strip: Axes, *,
                  at: np.ndarray | None = None, shown: tuple[int, int] = (0, 1),
                  turned: int | None = None) -> list[Any]:
    """Draw the whole C-obstacle of three joints or more: small multiples and a strip.

    ``axes`` (one per slice of `overview_angles`) get the slice of the ``shown`` joints at
    each angle of the ``turned`` joint (the one after the pair by default), through ``at``
    (the start by default; four joints or more: the other joints at its angles), with S and T
    where they project; ``strip`` the blocked fraction of every cell of the turned joint,
    with S's and T's angles of it marked. Returns the artists drawn.
    """
    at = _through(cmap.scene, at)
    turned = (shown[1] + 1) % cmap.dof if turned is None else turned
    pane = overview_pane(cmap.occupied, at, shown, turned, len(axes))
    return plot_overview_pane(cmap.scene, pane, axes, strip, shown=shown)


def plot_overview_pane(scene: Scene, pane: OverviewPane, axes: list[Axes], strip: Axes, *,
                       shown: tuple[int, int] = (0, 1)) -> list[Any]:
    """Draw a view's overview (`plot_overview`): its small multiples into ``axes``, its strip.

    ``shown``: the joints of the small multiples' axes (the C-space pane's).
    """
    artists: list[Any] = []
    targets = target_configs(scene)
    turned = pane.turned
    name = joint_label(turned)
    resolution = len(pane.strip)
    h = TWO_PI / resolution
    for ax, angle, cells in zip(axes, pane.angles, pane.cells, strict=True):
        image = show_cells(ax, cells.T, _SQUARE, cmap="Greys", vmin=0, vmax=1.25)
        image.set_mouseover(False)
        s = _on_square(scene.start.config[None, list(shown)])
        t = _on_square(targets[:, list(shown)])
        artists += [image, *ax.plot(s[:, 0], s[:, 1], "o", color=COLOURS["start"], ms=3),
                    *ax.plot(t[:, 0], t[:, 1], "*", color=COLOURS["target"], ms=6)]
        ax.set_xlim(0, TWO_PI)
        ax.set_ylim(0, TWO_PI)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"{name} {angle:.2f}", fontsize=7, pad=2)
    centres = (np.arange(resolution) + 0.5) * h
    blocked = pane.strip
    artists.append(strip.fill_between(centres, blocked, color=COLOURS["obstacle"], lw=0))
    for pose, colour in ((scene.start, COLOURS["start"]), (scene.target, COLOURS["target"])):
        artists.append(strip.axvline(float(pose.config[turned]) % TWO_PI, color=colour, lw=1))
    top = max(float(blocked.max()), 0.01)
    strip.set_xlim(0, TWO_PI)
    strip.set_ylim(0, 1.1 * top)
    strip.set_xticks(_PI_TICKS, _PI_LABELS, fontsize=7)
    strip.set_yticks([0, top], ["0", f"{top:.0%}"], fontsize=7)
    strip.set_title(f"each {name}'s share of blocked cells (S green, T red)", fontsize=7, pad=2,
                    loc="left")
    return artists


#: The instants `moving_cspace_figure` maps the world at, at most, and how often (seconds).
MOVING_FIGURE_INSTANTS = 600
MOVING_FIGURE_EVERY_S = 0.1


def moving_cspace_figure(scene: Scene, until: float, resolution: int = 256,
                         title: str | None = None) -> Figure:
    """Return `cspace_figure` for a world whose obstacles move (two links), over ``[0, until]``.

    W-space shows the obstacles at time 0; C-space shows in grey the cells blocked at every
    instant of ``[0, until]`` seconds and in orange those blocked at some instants only (the
    maps every `MOVING_FIGURE_EVERY_S` seconds, at most `MOVING_FIGURE_INSTANTS` of them), so
    that a path certified in time crosses orange but never grey.
    """
    from ..core.cspace_map import CSpaceMap
    from ..core.moving_map import MovingMap

    maps = MovingMap(scene, resolution)
    count = int(min(MOVING_FIGURE_INSTANTS,
                    max(2, math.ceil(max(until, 0.0) / MOVING_FIGURE_EVERY_S) + 1)))
    always = np.ones((resolution,) * scene.arm.dof, dtype=bool)
    ever = np.zeros_like(always)
    for t in np.linspace(0.0, max(until, 0.0), count):
        occupied = maps.at(float(t)).occupied
        always &= occupied
        ever |= occupied
    fig = cspace_figure(CSpaceMap(scene.at(0.0), always), title=title)
    sometimes = (ever & ~always).T
    for ax in figure_slices(fig):
        overlay = np.zeros((*sometimes.shape, 4))
        overlay[sometimes] = (1.0, 0.5, 0.05, 0.45)
        show_cells(ax, overlay, _SQUARE, zorder=1.5)
    fig.suptitle(f"{plain(title or scene.name)}: obstacles at t = 0 s; C-space over the first "
                 f"{until:.0f} s: grey blocked throughout, orange at times (paths certified in "
                 "time cross orange, never grey)", fontsize=10)
    return fig


def figure_slices(fig: Figure) -> list[Axes]:
    """Return the C-space panes of a `cspace_figure` (one, or two slices), the legend's last."""
    return [ax for ax in fig.axes if ax.get_label() == "cspace"]


def png_bytes(fig: Figure, dpi: int = 110) -> bytes:
    """Return a figure drawn as PNG bytes at ``dpi`` dots an inch."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def cspace_png(cmap: CSpaceMap, paths: dict[str, np.ndarray] | None = None) -> bytes:
    """Return `cspace_figure` of ``cmap`` as PNG bytes, with ``paths`` drawn on it, by label.

    ``paths``: label to path (K, n) radians (`plot_path_on_figure`), named in a legend.
    """
    fig = cspace_figure(cmap)
    for label, path in (paths or {}).items():
        plot_path_on_figure(fig, cmap.scene, path, label=label)
    if paths:
        figure_slices(fig)[-1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                                      borderaxespad=0)
    return png_bytes(fig)


def cspace3d_png(scene: Any, occupied: np.ndarray,
                 paths: dict[str, np.ndarray] | None = None) -> bytes:
    """Return the map of a 3-D scene's two steered joints as PNG bytes (`Scene3D`).

    ``occupied`` (N, N) bool, [cell of the first joint, cell of the second]: blocked dark,
    over each axis's span (a circle's 0 to 2 pi, or a limited joint's limits), the start and
    the target marked; ``paths``: label to path (K, 2) radians, drawn over it (a circle's
    angles taken round, the line broken where it wraps), named in a legend.
    """
    from matplotlib.figure import Figure

    from ..core.cspace_map3d import axis_spans

    spans = axis_spans(scene)
    fig = Figure(figsize=(5.6, 5.0), layout="constrained")
    ax = fig.subplots()
    show_cells(ax, occupied.T, (*spans[0], *spans[1]), cmap="Greys", vmin=0, vmax=1.25)
    for pose, colour, mark in ((scene.start, COLOURS["start"], "o"),
                               (scene.target, COLOURS["target"], "*")):
        if pose is not None:  # a circle's angle on its 0 to 2 pi
            shown = [np.mod(v, TWO_PI) if limits is None else v
                     for v, limits in zip(pose, scene.limits, strict=True)]
            ax.plot(*shown, mark, color=colour, ms=10, mec="white", clip_on=False, zorder=5)
    for label, path in (paths or {}).items():
        shown = np.array(path, dtype=float)[:, :2].copy()
        for k, limits in enumerate(scene.limits[:2]):
            if limits is None:
                shown[:, k] = np.mod(shown[:, k], TWO_PI)
        jumps = np.flatnonzero(np.abs(np.diff(shown, axis=0)).max(axis=1) > np.pi) + 1
        pieces = np.split(shown, jumps)
        for j, piece in enumerate(pieces):
            ax.plot(*piece.T, "-", color=COLOURS["arm"], lw=2,
                    label=plain(label) if j == 0 else None)
    if paths:
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlim(*spans[0])
    ax.set_ylim(*spans[1])
    ax.set_xlabel(f"{plain(scene.steered[0])} (rad)")
    ax.set_ylabel(f"{plain(scene.steered[1])} (rad)")
    n = occupied.shape[0]
    ax.set_title(f"{plain(scene.name)}: C-space of the steered joints ({n}×{n})", fontsize=10)
    return png_bytes(fig)


def plot_path_on_figure(fig: Figure, scene: Scene, path: np.ndarray, **style: Any) -> list[Any]:
    """Draw a path on a `cspace_figure`: W-space once, every C-space slice; see `plot_path`.

    On the slices of three joints or more the path is solid where it lies in the slice and
    faint elsewhere (`in_slice`).
    """
    ax_w = next(ax for ax in fig.axes if ax.get_label() == "wspace")
    slices = figure_slices(fig)
    poses = (scene.start, scene.target)
    artists = []
    for k, ax_c in enumerate(slices):
        at = poses[k].config if scene.arm.dof >= 3 else None
        artists += plot_path(scene, path, ax_w if k == 0 else None, ax_c, at=at, **style)
    return artists


#: The opacity of a path's pieces that lie off the C-space slice drawn (three joints or more).
OFF_SLICE_ALPHA = 0.3


def in_slice(path: np.ndarray, at: np.ndarray, shown: tuple[int, int],
             resolution: int) -> np.ndarray:
    """Return which pieces of a path lie in the slice through ``at``, shape (K - 1,) bool.

    A piece (from sample k to k + 1) lies in the slice when its middle's cells of the joints
    not shown are ``at``'s, on a map of ``resolution`` cells per axis.

    Examples
    --------
    >>> path = np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 1.0], [0.5, 0.0, 3.0]])
    >>> in_slice(path, np.array([0.0, 0.0, 1.0]), (0, 1), 64).tolist()
    [True, False]
    """
    qs = np.asarray(path, dtype=float)
    hidden = _hidden(qs.shape[1], shown)
    h = TWO_PI / resolution
    middles = (qs[1:, hidden] + qs[:-1, hidden]) / 2
    cells = np.floor(np.mod(middles, TWO_PI) / h).astype(int) % resolution
    here = np.floor(np.mod(np.asarray(at, dtype=float)[hidden], TWO_PI) / h).astype(int)
    return (cells == here % resolution).all(axis=1)


def fine_path(path: np.ndarray, step: float) -> np.ndarray:
    """Return the path with samples added so that no joint turns more than ``step`` between two.

    ``path`` (K, n) unwrapped radians; the samples lie on its straight segments.
    """
    qs = np.asarray(path, dtype=float)
    if len(qs) < 2:
        return qs
    pieces = np.maximum(1, np.ceil(np.abs(np.diff(qs, axis=0)).max(axis=1) / step)).astype(int)
    out = [qs[k] + np.outer(np.arange(m) / m, qs[k + 1] - qs[k])
           for k, m in enumerate(pieces)]
    return np.concatenate([*out, qs[-1:]])


def plot_path(scene: Scene, path: np.ndarray, ax_workspace: Axes | None = None,
              ax_cspace: Axes | None = None, *, colour: str = "#7b3294",
              linestyle: str = "-", label: str | None = None, offset: float = 0.0,
              at: np.ndarray | None = None, shown: tuple[int, int] = (0, 1),
              resolution: int | None = None) -> list[Any]:
    """Draw a path: the endpoint's trace in W-space, the C-point's trace in C-space.

    Parameters
    ----------
    scene : Scene
    path : array_like, shape (N, n)
        Unwrapped configurations, radians.
    ax_workspace, ax_cspace : Axes, optional
        Either may be omitted to draw in one pane only. The C-space trace, of the ``shown``
        joints, is broken where it crosses an edge of the square
        (`cspace_assist.core.torus.wrapped_polyline`).
    colour, linestyle, label : str
        The C-space trace's line style; the W-space trace is dotted, or dashed when
        ``linestyle`` is not solid.
    offset : float
        Points to shift both traces by, up and to the right on the page: paths that are the
        same (two planners' optimal ways) are then drawn side by side, not one over the other.
    at : array_like, shape (n,), optional
        Three joints or more: the configuration the C-space slice goes through. The trace is
        then a line collection, solid where the path lies in the slice (`in_slice`, on a map
        of ``resolution`` cells, the default one of the arm) and faint elsewhere
        (`OFF_SLICE_ALPHA`): a path that turns the other joints may cross what one slice
        shows blocked without colliding.

    Returns
    -------
    list
        The artists drawn.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.transforms import offset_copy

    from ..core.cspace_map import default_resolution

    artists: list[Any] = []
    qs = np.asarray(path, dtype=float)

    def shifted(ax: Axes) -> dict[str, Any]:
        if not offset:
            return {}
        return {"transform": offset_copy(ax.transData, ax.figure, x=offset, y=offset,
                                         units="points")}

    if ax_workspace is not None:
        tips = tip_from_config(scene.arm, qs)
        artists += ax_workspace.plot(tips[:, 0], tips[:, 1], ":" if linestyle == "-" else "--",
                                     color=colour, lw=1.5, label=label, **shifted(ax_workspace))
    if ax_cspace is None:
        return artists
    pair = list(shown)
    if at is None or qs.shape[1] < 3:
        line = wrapped_polyline(qs[:, pair])
        artists += ax_cspace.plot(line[:, 0], line[:, 1], linestyle, color=colour, lw=1.8,
                                  label=label, **shifted(ax_cspace))
        return artists
    n = resolution or default_resolution(qs.shape[1])
    fine = fine_path(qs, np.pi / n)
    points = wrap(fine[:, pair])
    pieces = np.stack([points[:-1], points[1:]], axis=1)
    whole = (np.abs(np.diff(fine[:, pair], axis=0)) < np.pi).all(axis=1) & (
        np.abs(pieces[:, 1] - pieces[:, 0]) < np.pi).all(axis=1)  # not across a glued edge
    alphas = np.where(in_slice(fine, at, shown, n), 1.0, OFF_SLICE_ALPHA)[whole]
    lines = LineCollection(pieces[whole], colors=colour, linestyles=linestyle, lw=1.8,
                           alpha=alphas, label=label, **shifted(ax_cspace))
    artists.append(ax_cspace.add_collection(lines))
    return artists
