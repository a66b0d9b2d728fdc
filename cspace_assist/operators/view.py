"""The view: what an interface draws, read-only, and what changed for each of its readers.

A console (`cspace_assist.operators.console.Console`, or a replay's
`cspace_assist.operators.replay.ReplayConsole`) makes a `View` on request; an interface draws
it and keeps its token. Several interfaces may read one console (a window and a recorder, a
web page and its server's log): each passes its own token, ``view(since=token)``, and sees
every change since its own last view (`ChangeLog`). The message line's hold (`MessageLine`) is
part of what is shown, and the same for both consoles.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from shapely.geometry.base import BaseGeometry

from ..core.cspace_map import CSpaceMap, slice_cells
from ..core.scene import Scene
from ..core.sensing import KnownMap
from ..core.text import counted
from ..core.torus import TWO_PI

__all__ = ["CHANGES", "MESSAGE_HOLD_S", "OVERVIEW_SLICES", "CSpacePane", "ChangeLog",
           "MessageLine", "Overlay", "OverviewPane", "View", "WorldPane", "cspace_pane",
           "cspace_what", "joint_label", "overview_angles", "overview_pane", "sensed_title",
           "slice_title"]

#: What `View.changed` may name: ``scene`` (the obstacles, the map or the target: the panes
#: are drawn afresh), ``overlays``, ``pose`` (the arm), ``status``, ``obstacle`` (the one
#: being dragged moved, or a drag began or ended), ``closed``.
CHANGES = frozenset({"scene", "overlays", "pose", "status", "obstacle", "closed"})
#: Seconds a message stays before an empty one may clear it.
MESSAGE_HOLD_S = 3.0
#: The overview's small multiples: slices along the joint after the slice's pair.
OVERVIEW_SLICES = 8


class ChangeLog:
    """What changed, and when, for any number of readers.

    Each change is stamped with a version; a reader's token is the version of its last view,
    so that it is told every kind of change stamped after it, whoever else read meanwhile.
    A new reader's token is 0: it is told every kind of change there has been.

    Examples
    --------
    >>> log = ChangeLog("scene")
    >>> first, a = log.since(0)
    >>> log.mark("pose")
    >>> sorted(first), sorted(log.since(a)[0]), sorted(log.since(0)[0])
    (['scene'], ['pose'], ['pose', 'scene'])
    """

    def __init__(self, *initial: str):
        self._version = 0
        self._stamped: dict[str, int] = {}
        self.mark(*initial)

    def mark(self, *what: str) -> None:
        """Stamp these kinds of change (of `CHANGES`) with a new version."""
        unknown = set(what) - CHANGES
        if unknown:
            raise ValueError(f"not a kind of change: {sorted(unknown)}")
        if what:
            self._version += 1
            for kind in what:
                self._stamped[kind] = self._version

    def since(self, token: int) -> tuple[frozenset[str], int]:
        """Return what changed after ``token``, and the reader's next token."""
        return (frozenset(k for k, v in self._stamped.items() if v > token), self._version)


class MessageLine:
    """The message of the status line, which stays at least `MESSAGE_HOLD_S` seconds.

    An empty message (an accepted move says nothing) clears the line only after the hold;
    another message replaces it at once.

    Examples
    --------
    >>> now = [0.0]
    >>> line = MessageLine(lambda: now[0])
    >>> line.say("would collide"); line.say(""); line.text
    'would collide'
    >>> now[0] = 5.0; line.say(""); line.text
    ''
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic):
        self._clock = clock
        self.text = ""
        self._said_at = -float("inf")

    def say(self, message: str) -> None:
        """Show ``message``, keeping the one shown if it is too young and ``message`` empty."""
        now = self._clock()
        if message or now - self._said_at >= MESSAGE_HOLD_S:
            if message != self.text:
                self._said_at = now
            self.text = message

    @property
    def left_s(self) -> float:
        """Return the seconds the message stays at least."""
        return max(0.0, MESSAGE_HOLD_S - (self._clock() - self._said_at))


@dataclass(frozen=True, eq=False)
class CSpacePane:
    """What the C-space pane shows: the slice of the map (or of what is known) through the arm.

    Parameters
    ----------
    cells : ndarray, shape (N, N), int8, read-only
        ``1`` blocked, ``0`` free, ``-1`` unknown (fog: incomplete information), indexed
        [cell of ``shown[0]``, cell of ``shown[1]``]; ``N`` cells a joint axis.
    shown : (int, int)
        The joints of the pane's axes (0-based).
    through : ndarray, shape (n,)
        The configuration the slice goes through (radians): the other joints' angles.
    shade : ndarray, shape (N, N), bool, or None
        Among moving obstacles: the free cells an obstacle may block within the warning
        horizon, when the condition shows the shade.
    what : str or callable
        What the pane shows, in words, or a function that says it (`cspace_what`: counting
        the virtual obstacles labels the whole map, so it is done when the title is read).
    """

    cells: np.ndarray
    shown: tuple[int, int]
    through: np.ndarray
    shade: np.ndarray | None = None
    what: str | Callable[[], str] = ""

    @functools.cached_property
    def title(self) -> str:
        """Return the pane's title: what it shows, the map's size, where the slice is."""
        what = self.what() if callable(self.what) else self.what
        return slice_title(what, self.resolution, self.through, self.shown)

    @property
    def resolution(self) -> int:
        """Return the cells a joint axis."""
        return int(self.cells.shape[0])


@dataclass(frozen=True, eq=False)
class OverviewPane:
    """The overview of a C-space of three joints or more: small multiples and a strip.

    Parameters
    ----------
    angles : ndarray, shape (S,)
        The turned joint's angles of the small multiples, radians (`overview_angles`).
    cells : ndarray, shape (S, N, N), bool, read-only
        Each small multiple: the slice of the shown pair at that angle of the turned joint,
        through the start (the other joints, four or more, at its angles), True blocked.
    strip : ndarray, shape (N,)
        The share of blocked cells of each cell of the turned joint, in [0, 1].
    turned : int
        The joint the small multiples step along (0-based).
    """

    angles: np.ndarray
    cells: np.ndarray
    strip: np.ndarray
    turned: int


@dataclass(frozen=True, eq=False)
class WorldPane:
    """What the W-space pane shows: the obstacles where they are now and the arm.

    Parameters
    ----------
    obstacles : tuple of shapely geometries
        Scene units; with incomplete information the parts the arm has sensed.
    names : tuple of str
        The obstacles' names (those of ``obstacles``; empty for the sensed parts).
    joints : ndarray, shape (n + 1, 2)
        The arm's base, joints and endpoint, scene units.
    title : str or None
        With incomplete information, how many obstacles were sensed; None otherwise (the
        pane's own title).
    """

    obstacles: tuple[BaseGeometry, ...]
    names: tuple[str, ...]
    joints: np.ndarray
    title: str | None = None


def joint_label(k: int) -> str:
    """Return how the panes name joint ``k`` (0-based): ``"θ1"``."""
    return f"θ{k + 1}"


def slice_title(what: str, resolution: int, through: np.ndarray,
                shown: tuple[int, int]) -> str:
    r"""Return a C-space pane's title: ``what`` it shows, the map's size, where the slice is.

    For three joints or more (``len(through)``) the slice is named by the angles, of the
    joints not shown, of its cells' centres: the angles whose cells are drawn.

    Examples
    --------
    >>> slice_title("1 virtual obstacle", 64, np.zeros(2), (0, 1))
    'C-space: 1 virtual obstacle (64×64)'
    >>> slice_title("2 virtual obstacles", 4, np.array([0.0, 0.0, 3.0]), (0, 1))
    'C-space: 2 virtual obstacles (4×4×4)\nslice at θ3 = 2.36 rad'
    """
    dof = len(through)
    size = "×".join([str(resolution)] * dof)
    hidden = [k for k in range(dof) if k not in shown]
    if not hidden:
        return f"C-space: {what} ({size})"
    h = TWO_PI / resolution
    centres = [(np.floor((through[k] % TWO_PI) / h) + 0.5) * h for k in hidden]
    return (f"C-space: {what} ({size})\nslice at " + ", ".join(
        f"{joint_label(k)} = {c:.2f}" for k, c in zip(hidden, centres, strict=True)) + " rad")


def _read_only(array: np.ndarray) -> np.ndarray:
    view = np.asarray(array).view()
    view.flags.writeable = False
    return view


def cspace_what(cmap: CSpaceMap, known: KnownMap | None = None, *, moving: bool = False) -> str:
    """Return what a C-space pane of ``cmap`` (or of what is ``known`` of it) shows, in words.

    ``moving``: the map is of the obstacles where they are now (not counted: a new map
    every instant).

    Examples
    --------
    >>> from cspace_assist import compute_cspace, load_scene
    >>> cspace_what(compute_cspace(load_scene("paper-fig3"), 64))
    '1 virtual obstacle'
    """
    if known is not None:
        return f"as sensed, {known.information.label}; fog: unknown"
    if moving:
        return "the obstacles where they are now"
    return counted(cmap.virtual_obstacle_count, "virtual obstacle")


def sensed_title(scene: Scene, known: KnownMap) -> str:
    """Return W-space's title with incomplete information: how many obstacles were sensed.

    An obstacle counts as sensed when some part of it of positive area is known
    (`KnownMap.sensed_obstacles`).
    """
    return (f"W-space: {len(known.sensed_obstacles())} of {len(scene.obstacles)} obstacles "
            "sensed")


def cspace_pane(cells: np.ndarray, through: np.ndarray, shown: tuple[int, int], *,
                shade: np.ndarray | None = None,
                what: str | Callable[[], str] = "") -> CSpacePane:
    """Return the C-space pane of a map of T^n, its slice through ``through``.

    Parameters
    ----------
    cells : ndarray, shape (N,) * n
        An occupancy map (bool) or a known map's state (int8: -1, 0, 1).
    through : ndarray, shape (n,)
        Radians.
    shown : (int, int)
    shade : ndarray, shape (N,) * n, bool, optional
        The warning cells, sliced the same way.
    what : str or callable
        What the pane shows, for its title (`CSpacePane.title`).

    Examples
    --------
    >>> occupied = np.zeros((4, 4, 4), dtype=bool); occupied[1, 2, 3] = True
    >>> pane = cspace_pane(occupied, np.array([0.0, 0.0, 3 * np.pi / 2 + 0.1]), (0, 1))
    >>> int(pane.cells[1, 2]), pane.cells.dtype.name, pane.cells.flags.writeable
    (1, 'int8', False)
    """
    part = slice_cells(cells, through, shown)
    sliced = part if part.dtype == np.int8 else part.astype(np.int8)
    through = np.array(through, dtype=float)
    return CSpacePane(_read_only(sliced), tuple(shown), through,
                      None if shade is None else _read_only(slice_cells(shade, through, shown)),
                      what)


def overview_angles(resolution: int, count: int = OVERVIEW_SLICES) -> np.ndarray:
    """Return the angles of the overview's slices: ``count`` cells' centres, evenly spaced.

    Examples
    --------
    >>> overview_angles(32, 4).round(2).tolist()
    [0.1, 1.67, 3.24, 4.81]
    """
    cells = np.arange(count) * resolution // count
    return (cells + 0.5) * (TWO_PI / resolution)


def overview_pane(occupied: np.ndarray, through: np.ndarray, shown: tuple[int, int],
                  turned: int, count: int = OVERVIEW_SLICES) -> OverviewPane:
    """Return the overview of a map of three joints or more (`OverviewPane`).

    ``occupied`` (N,) * n bool; the small multiples and the strip are of the 3-D part of the
    ``shown`` pair and the ``turned`` joint through ``through`` (radians, (n,)).
    """
    part = slice_cells(occupied, through, (*shown, turned))  # (N, N, N): the pair, turned
    n = part.shape[0]
    angles = overview_angles(n, count)
    layers = np.moveaxis(part[:, :, (angles / (TWO_PI / n)).astype(int)], 2, 0)
    strip = part.reshape(n * n, n).mean(axis=0)
    return OverviewPane(angles, _read_only(layers), _read_only(strip), int(turned))


@dataclass(frozen=True, eq=False)
class Overlay:
    """A path the view shows over the panes.

    Parameters
    ----------
    kind : str
        ``"stroke"`` (a sketch), ``"offer"`` (the sketch's offer), ``"collision"`` and
        ``"uncertified"`` (marks at points, not a line), ``"planner"`` (a planner's path).
    label : str
        The legend's text (a planner's: its name and length, "RRTConnect: 4.12 rad").
    path : ndarray, shape (K, n)
        Configurations, unwrapped radians.
    colour : str, optional
        A planner's colour (the registry's); the interface's own for the other kinds.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators import Console, OperatorSession
    >>> console = Console(OperatorSession(load_scene("paper-fig3"), resolution=64))
    >>> console.key("4")  # the optimum from here
    >>> overlay = console.view().overlays[0]
    >>> overlay.kind, overlay.label.split(":")[0], overlay.path.shape[1]
    ('planner', 'optimal', 2)
    """

    kind: str
    label: str
    path: np.ndarray
    colour: str | None = None


@dataclass(frozen=True, eq=False)
class View:
    """What an interface draws, read-only; `Console.view` makes one.

    Parameters
    ----------
    theta : ndarray, shape (N, n)
        The configurations to draw, unwrapped radians: the recording so far, or the part of
        a replayed recording shown; the arm stands at the last.
    status : tuple of str
        The status line, field by field (`Console.status_fields`).
    message : str
        The message (also the status line's last field).
    message_left_s : float
        Seconds the message stays at least.
    instruction : str
        The trial's instruction ("" outside a trial).
    panes : tuple of str
        The panes shown, of ``("wspace", "cspace", "overview")`` (the overview: three or
        more joints).
    controls : bool
        Whether the buttons and the target box are shown (not in a trial or a replay).
    overlays : tuple of Overlay
    tool : str
        The active tool's name.
    target_text : str
        The target box's text.
    dragged : int or None
        The obstacle being dragged (edit tool), drawn as it moves.
    ticking : bool
        Whether the console needs `Console.tick` at `Console.key_rate`.
    closed : bool
        Whether the interface should close (``q``, or the trial ended).
    changed : frozenset of str
        What changed since the reader's last view (of `CHANGES`; see `ChangeLog`).
    token : int
        The reader's token for its next view: ``view(since=token)``.
    cspace, overview, world : CSpacePane, OverviewPane, WorldPane, or None
        What the C-space pane, the overview and W-space show; None for a pane not shown.
    targets : ndarray, shape (K, n), or None
        The target's configurations as the panes mark them (both elbows of a target given as
        x, y).
    mode : str
        The control mode ("cspace", "joint", "tip"), as the status line's first field says.
    reached, struck, over : bool
        Whether the target is reached, the arm struck by a moving obstacle, a trial over (as
        the status line and the instruction say).
    shown : (int, int)
        The joints the C-space slice shows (0-based; `Console.shown`).
    turned : int or None
        The joint the wheel and ``[`` ``]`` turn (three links or more; `Console.turned`).
    scene : Scene or None
        The scene as it stands (edits made; among moving obstacles their motions, the
        obstacles where they are now in ``world``): the arm, the start and the target.
    waiting : bool
        Whether the last input's update waits for the arm, still on its way to its last
        sample (a step rule with a top speed): not refused, the arm following on (a person
        sees it still moving toward the pointer).

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.operators import Console, OperatorSession
    >>> console = Console(OperatorSession(load_scene("open"), resolution=32))
    >>> view = console.view()
    >>> view.panes, view.tool, view.status[0], sorted(view.changed)
    (('wspace', 'cspace'), 'steer', 'mode cspace', ['overlays', 'pose', 'scene', 'status'])
    >>> console.view().changed  # nothing since, for the console's own reader
    frozenset()
    >>> sorted(console.view(since=0).changed)  # a new reader sees everything
    ['overlays', 'pose', 'scene', 'status']
    """

    theta: np.ndarray
    status: tuple[str, ...]
    message: str
    message_left_s: float
    instruction: str
    panes: tuple[str, ...]
    controls: bool
    overlays: tuple[Overlay, ...]
    tool: str
    target_text: str
    dragged: int | None
    ticking: bool
    closed: bool
    changed: frozenset[str]
    token: int = 0
    shown: tuple[int, int] = (0, 1)
    turned: int | None = None
    cspace: CSpacePane | None = None
    overview: OverviewPane | None = None
    world: WorldPane | None = None
    targets: np.ndarray | None = None
    mode: str = "cspace"
    reached: bool = False
    struck: bool = False
    over: bool = False
    scene: Scene | None = None
    waiting: bool = False
