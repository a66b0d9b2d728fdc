"""Pictures of W-space and C-space with matplotlib.

Like ``shapely.plotting``: matplotlib is imported inside the functions, every function takes an
``ax`` (the current axes when omitted), draws, and returns what it drew. Nothing else in the
core imports matplotlib.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import shapely
from shapely.plotting import patch_from_polygon

from ..core.arm import joints_from_config, tip_from_config
from ..core.cspace_map import CSpaceMap, slice_cells
from ..core.scene import Scene, target_configs
from ..core.sensing import KnownMap
from ..core.text import counted
from ..core.torus import TWO_PI, wrap, wrapped_polyline

World = Literal["shown", "faint", "hidden"]

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "COLOURS",
    "cspace_figure",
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
    "cspace_title",
    "OVERVIEW_SLICES",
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
                                       textcoords="offset points", fontsize=8, color="#303030"))
    if show_poses:
        artists += plot_arm(scene, scene.start.config, ax, colour=COLOURS["start"], label="S")
        artists += plot_arm(scene, scene.target.config, ax, colour=COLOURS["target"], label="T")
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


def sensed_patch(known: KnownMap) -> Any:
    """Return the patch of the obstacle parts the arm has sensed (`KnownMap.sensed`)."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    parts = [p for p in shapely.get_parts(known.sensed) if isinstance(p, shapely.Polygon)]
    if not parts:
        return PathPatch(Path(np.zeros((1, 2))), visible=False)
    return patch_from_polygon(shapely.MultiPolygon(parts), facecolor=COLOURS["obstacle"],
                              edgecolor="black", lw=0.6, gid="sensed")


def sensed_title(scene: Scene, known: KnownMap) -> str:
    """Return W-space's title with incomplete information: how many obstacles were sensed.

    An obstacle counts as sensed when some part of it of positive area is known
    (`KnownMap.sensed_obstacles`).
    """
    return (f"W-space: {len(known.sensed_obstacles())} of {len(scene.obstacles)} obstacles "
            "sensed")


def plot_sensed(known: KnownMap, ax: Axes | None = None) -> Any:
    """Draw what the arm has sensed of the obstacles in W-space; return the patch."""
    return _axes(ax).add_patch(sensed_patch(known))


def _circle(radius: float) -> Any:
    from matplotlib.patches import Circle

    return Circle((0, 0), radius, fill=False, ls=":", color=COLOURS["reach"], lw=0.8)


def cspace_slice(cmap: CSpaceMap, theta3: float | None = None) -> np.ndarray:
    """Return the (theta1, theta2) occupancy drawn for a map, shape (N, N) bool.

    The map itself for two joints; for three, its slice at the cell of ``theta3`` (radians).
    """
    return _slice(cmap.occupied, theta3)


def known_image(known: KnownMap | np.ndarray, theta3: float | None = None) -> np.ndarray:
    """Return the picture of what is known, shape (N, N, 4) uint8 RGBA, indexed [theta2, theta1].

    The (theta1, theta2) slice of ``known.state`` (or of a state array; at ``theta3`` for
    three joints) in the colours of `KNOWN_COLOURS`, ready for ``imshow(..., origin="lower")``:
    colouring it here spares matplotlib's colour mapping at every redraw.
    """
    from matplotlib.colors import to_rgba_array

    state = known.state if isinstance(known, KnownMap) else np.asarray(known)
    palette = (to_rgba_array(KNOWN_COLOURS) * 255).round().astype(np.uint8)
    return palette[_slice(state, theta3).T + 1]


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
        theta3 = float(scene.start.config[2]) if scene.arm.dof == 3 else None
        ax.imshow(known_image(run.known, theta3), origin="lower", extent=(0, TWO_PI, 0, TWO_PI),
                  interpolation="nearest")
        if run.known_path is not None and len(run.known_path) > 1:
            plot_path(scene, run.known_path, None, ax, colour=COLOURS["arm"])
        known = float((np.asarray(run.known) >= 0).mean())
        ax.set_title(f"{method}\nknown {100 * known:.1f}%", fontsize=9)
        ax.set_xticks(_PI_TICKS, _PI_LABELS, fontsize=7)
        ax.set_yticks(_PI_TICKS, _PI_LABELS, fontsize=7)
    for ax in axes[count:]:
        ax.set_visible(False)
    fig.suptitle(f"{title}: what each run knew at its end (fog: unknown, dark: known blocked)")
    return fig


def _slice(cells: np.ndarray, theta3: float | None) -> np.ndarray:
    if cells.ndim == 2:
        return cells
    return slice_cells(cells, [0.0, 0.0, theta3])


def plot_cspace(cmap: CSpaceMap, ax: Axes | None = None, *, show_poses: bool = True,
                theta3: float | None = None, known: KnownMap | None = None) -> list[Any]:
    """Draw C-space: virtual obstacles dark on the torus square, start, target, wrapped edges.

    ``theta1`` runs along the horizontal axis and ``theta2`` along the vertical one, in
    radians. Arrows on the edges mark which edges are glued (single arrows: left to right;
    double arrows: bottom to top). For a three-link arm the square is the slice at ``theta3``
    (the start's by default), and the start and target are drawn where they project onto it.
    With ``known`` (incomplete information), what the operator knows is drawn instead of the
    map: fog where nothing is known, known blocked dark, known free white. The image is the
    first artist returned (``ax.images[0]``).
    """
    ax = _axes(ax)
    if cmap.dof == 3 and theta3 is None:
        theta3 = float(cmap.scene.start.theta[2])
    if known is None:
        image = ax.imshow(cspace_slice(cmap, theta3).T, origin="lower",
                          extent=(0, TWO_PI, 0, TWO_PI), cmap="Greys", vmin=0, vmax=1.25,
                          interpolation="nearest")
    else:
        image = ax.imshow(known_image(known, theta3), origin="lower",
                          extent=(0, TWO_PI, 0, TWO_PI), interpolation="nearest")
    image.set_mouseover(False)  # the toolbar gives the angles; the cell's value says nothing
    artists: list[Any] = [image, *_wrap_marks(ax)]
    if show_poses:
        s = _on_square(cmap.scene.start.config[None, :2])
        artists += ax.plot(s[:, 0], s[:, 1], "o", color=COLOURS["start"], ms=8, mec="white",
                           label="S", clip_on=False, zorder=5)
        targets = target_configs(cmap.scene)
        t = _on_square(targets[:, :2])
        label = "T" if len(targets) == 1 else "T (both elbows)"
        if cmap.dof == 3:  # where T lies along theta3: the slice it needs
            needs = ", ".join(f"{q[2] % TWO_PI:.2f}" for q in targets)
            label += f", θ3 = {needs}"
        artists += ax.plot(t[:, 0], t[:, 1], "*", color=COLOURS["target"], ms=14, mec="white",
                           label=label, clip_on=False, zorder=5)
        handles = ax.get_legend_handles_labels()[0]
        if known is not None:  # what the colours of the known map mean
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
    ax.set_xlabel("θ1 (rad); arrows mark the glued edges")
    ax.set_ylabel("θ2 (rad)")
    ax.set_title(cspace_title(cmap, theta3, known))
    return artists


def cspace_title(cmap: CSpaceMap, theta3: float | None = None,
                 known: KnownMap | None = None) -> str:
    """Return the C-space pane's title: what it shows, the map's size and the slice's theta3.

    For three links the slice is named by the theta3 of its cell's centre, the angle whose
    cells are drawn (``theta3`` radians, any value).
    """
    size = "×".join([str(cmap.resolution)] * cmap.dof)
    where = ""
    if cmap.dof == 3:
        h = TWO_PI / cmap.resolution
        centre = (np.floor((theta3 % TWO_PI) / h) + 0.5) * h
        where = f"\nslice at θ3 = {centre:.2f} rad"
    if known is None:
        count = cmap.virtual_obstacle_count
        what = f"{count} virtual obstacle{'s' if count != 1 else ''}"
    else:
        what = f"as sensed, {known.information.label}; fog: unknown"
    return f"C-space: {what} ({size}){where}"


def _wrap_marks(ax: Axes) -> list[Any]:
    """Draw the torus identification arrows on the four edges of the square."""
    style = {"arrowstyle": "-|>", "color": "#f0a30a", "lw": 2, "mutation_scale": 14}
    artists = []
    m, d = np.pi, 0.25
    for x in (0.0, TWO_PI):  # left and right edges are glued: one arrow each
        artists.append(ax.annotate("", (x, m + d), (x, m - d), arrowprops=style,
                                   annotation_clip=False))
    for y in (0.0, TWO_PI):  # bottom and top edges are glued: two arrows each
        for off in (-0.18, 0.18):
            artists.append(ax.annotate("", (m + off + d, y), (m + off - d, y), arrowprops=style,
                                       annotation_clip=False))
    return artists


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

    For a three-link arm, C-space is shown as two (theta1, theta2) slices: at the start's and
    at the target's theta3. ``fig.axes[0]`` is W-space, the others C-space. Made with
    ``matplotlib.figure.Figure`` directly, so it needs no display and no pyplot. ``title``
    replaces the scene's name in the heading.
    """
    from matplotlib.figure import Figure

    panes = 1 + (cmap.dof - 1)
    # Three links: the slices' titles take two lines, and the suptitle needs room above them.
    fig = Figure(figsize=(5.5 * panes, 5.4 if cmap.dof == 2 else 6.2), layout="constrained")
    ax_w, *ax_cs = fig.subplots(1, panes)
    plot_workspace(cmap.scene, ax_w)
    if cmap.dof == 2:
        plot_cspace(cmap, ax_cs[0])
    else:
        for ax, pose in zip(ax_cs, (cmap.scene.start, cmap.scene.target), strict=True):
            plot_cspace(cmap, ax, theta3=float(pose.config[2]))
    exists = "a path exists" if cmap.path_exists else "no path exists"
    fig.suptitle(f"{title or cmap.scene.name}: {cmap.free_component_count} free components, "
                 f"{exists}")
    return fig


#: Slices in the overview of a three-link C-space, at evenly spaced theta3.
OVERVIEW_SLICES = 8


def overview_angles(cmap: CSpaceMap, count: int = OVERVIEW_SLICES) -> np.ndarray:
    """Return the theta3 of the overview's slices: ``count`` cells' centres, evenly spaced.

    Examples
    --------
    >>> from cspace_assist import compute_cspace, load_scene
    >>> overview_angles(compute_cspace(load_scene("three-link-demo"), 32), 4).round(2).tolist()
    [0.1, 1.67, 3.24, 4.81]
    """
    n = cmap.resolution
    cells = np.arange(count) * n // count
    return (cells + 0.5) * (TWO_PI / n)


def plot_overview(cmap: CSpaceMap, axes: list[Axes], strip: Axes) -> list[Any]:
    """Draw the whole 3-D C-obstacle of a three-link arm: small multiples and a strip.

    ``axes`` (one per slice of `overview_angles`) get the (theta1, theta2) slice at each
    theta3, with S and T where they project; ``strip`` the blocked fraction of every theta3
    cell's slice, with S's and T's theta3 marked. Returns the artists drawn.
    """
    artists: list[Any] = []
    targets = target_configs(cmap.scene)
    for ax, theta3 in zip(axes, overview_angles(cmap, len(axes)), strict=True):
        image = ax.imshow(cspace_slice(cmap, theta3).T, origin="lower",
                          extent=(0, TWO_PI, 0, TWO_PI), cmap="Greys", vmin=0, vmax=1.25,
                          interpolation="nearest")
        image.set_mouseover(False)
        s, t = _on_square(cmap.scene.start.config[None, :2]), _on_square(targets[:, :2])
        artists += [image, *ax.plot(s[:, 0], s[:, 1], "o", color=COLOURS["start"], ms=3),
                    *ax.plot(t[:, 0], t[:, 1], "*", color=COLOURS["target"], ms=6)]
        ax.set_xlim(0, TWO_PI)
        ax.set_ylim(0, TWO_PI)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"θ3 {theta3:.2f}", fontsize=7, pad=2)
    n = cmap.resolution
    centres = (np.arange(n) + 0.5) * (TWO_PI / n)
    blocked = cmap.occupied.reshape(n * n, n).mean(axis=0)
    artists.append(strip.fill_between(centres, blocked, color=COLOURS["obstacle"], lw=0))
    for pose, colour in ((cmap.scene.start, COLOURS["start"]), (cmap.scene.target,
                                                                 COLOURS["target"])):
        artists.append(strip.axvline(float(pose.config[2]) % TWO_PI, color=colour, lw=1))
    top = max(float(blocked.max()), 0.01)
    strip.set_xlim(0, TWO_PI)
    strip.set_ylim(0, 1.1 * top)
    strip.set_xticks(_PI_TICKS, _PI_LABELS, fontsize=7)
    strip.set_yticks([0, top], ["0", f"{top:.0%}"], fontsize=7)
    strip.set_title("each θ3's share of blocked cells (S green, T red)", fontsize=7, pad=2,
                    loc="left")
    return artists


def plot_path_on_figure(fig: Figure, scene: Scene, path: np.ndarray, **style: Any) -> list[Any]:
    """Draw a path on a `cspace_figure`: W-space once, every C-space slice; see `plot_path`."""
    ax_w, *ax_cs = fig.axes
    return [artist for k, ax_c in enumerate(ax_cs)
            for artist in plot_path(scene, path, ax_w if k == 0 else None, ax_c, **style)]


def plot_path(scene: Scene, path: np.ndarray, ax_workspace: Axes | None = None,
              ax_cspace: Axes | None = None, *, colour: str = "#7b3294",
              linestyle: str = "-", label: str | None = None,
              offset: float = 0.0) -> list[Any]:
    """Draw a path: the endpoint's trace in W-space, the C-point's trace in C-space.

    Parameters
    ----------
    scene : Scene
    path : array_like, shape (N, n)
        Unwrapped configurations, radians.
    ax_workspace, ax_cspace : Axes, optional
        Either may be omitted to draw in one pane only. The C-space trace, of (theta1,
        theta2), is broken where it crosses an edge of the square
        (`cspace_assist.core.torus.wrapped_polyline`).
    colour, linestyle, label : str
        The C-space trace's line style; the W-space trace is dotted, or dashed when
        ``linestyle`` is not solid.
    offset : float
        Points to shift both traces by, up and to the right on the page: paths that are the
        same (two planners' optimal ways) are then drawn side by side, not one over the other.

    Returns
    -------
    list
        The artists drawn.
    """
    from matplotlib.transforms import offset_copy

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
    if ax_cspace is not None:
        line = wrapped_polyline(qs[:, :2])
        artists += ax_cspace.plot(line[:, 0], line[:, 1], linestyle, color=colour, lw=1.8,
                                  label=label, **shifted(ax_cspace))
    return artists

