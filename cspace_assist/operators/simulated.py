"""Simulated operators: models of a person at the controls, for the bench. Always "simulated".

Each drives an operator console (`cspace_assist.operators.console.Console`) through the inputs
a person's interface gives it: presses, drags and releases on its panes, and keys; under a
study trial's lock (``trial``) the same locks, panes and time limit hold for them as for a
person. A clock advances ``1 / rate`` seconds per update (the console ticks with it); each
returns the console it drove (its ``session`` holds the recording).

Each reads only what its console's view shows (`cspace_assist.operators.view.View`), as the
person at the interface sees it: the panes its condition shows and nothing else, never the
session behind them.

- `cspace_operator`: a person in C-space with the maze in view (the paper's section 3). They
  see a way round the virtual obstacles (the shortest over the cells the C-space pane shows,
  a cell away from what is blocked: `planners.replanning.way_on_cells`), and move the pointer
  along it at ``speed`` rad/s with some imprecision: the pointer wanders off the way by a
  smooth random error of about ``wobble`` rad. When the arm has been refused for ``patience``
  updates in a row, they remember the cell it was refused entering, look again and pick a
  new way from where the arm is; if they see none from there, they back off the way they
  came (undo), one update at a time, ``patience`` times at most, looking again after each.
  With no way from the start they give up at once. For three links they see the slice and
  the overview's eight small multiples (not the 3-D map): they believe a cell between two
  slices seen is blocked where either shows it blocked (`believed_map`), and head along the
  shortest way on that belief; the hand drags the slice's (theta1, theta2) along it and turns
  the scroll wheel a notch (one step of theta3) whenever the way's theta3 is half a step away
  or more. Where a trial shows no overview, they are the slice operator.
- `slice_operator`: the same person for three links seeing the slice alone (the slice at the
  arm's theta3): the way in the slice to the target's (theta1, theta2), then the wheel toward
  its theta3; where the slice shows no way, the wheel turns until one does (its docstring
  gives the strategy).
- `sensing_operator`: the same person in C-space with incomplete information (the scene's
  ``information`` model): the pane shows only what the arm sensed, and they head along the
  shortest way that takes the unknown as free, with the same pointer model. They look at the
  known map every ``look_every`` updates and pick a new way when what was sensed blocks the
  rest of theirs, as well as after ``patience`` refusals. When the known map shows no way at
  all, it proves that there is none and they stop.
- `moving_operator`: a person in C-space among moving obstacles, watching the maze change.
  Every ``look_every`` updates (a person's reaction, 0.1 s) they look at the maze of now and,
  where the pane shows the warning shade (``shade``), take the shaded cells as blocked too:
  they head along the shortest way on what they see to the target, with the pointer model
  above at the arm's top speed. Seeing no way, they wait where they are; with the arm in the
  shade, they move out to the nearest free cell it leaves clear. Without the shade they see
  only where the obstacles are now, and may be struck.
- `wspace_operator`: a person in W-space (the paper's section 2, and its Table 1). They drag
  the endpoint toward the target's endpoint in tip mode, one ``tip_step`` per update, then turn
  the joints toward the target's angles, the short way round. In joint mode they turn one
  joint at a time, as a person dragging one link does: the one farther from the target's
  angle, the other when that is refused, and a quarter step when both are (a nudge in a
  narrow place). Tip mode keeps the elbow as it bends, so when it bends the other way from
  the target's they first turn the elbow over in joint mode. After ``patience`` refused
  updates in a row (a dead end) they back-track: they swing the joints toward a random
  configuration for ``backtrack`` updates, then turn the joints toward the target for as
  many before dragging the endpoint again. Given a study condition's modes they use those
  only (`wspace_operator`'s ``modes``): with tip mode alone they back-track by dragging the
  endpoint toward a random point for ``tip_backtrack`` updates. They give up after
  ``max_time`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.arm import joints_from_config, tip_from_config
from ..core.cspace_map import CSpaceMap, cell_centres
from ..core.scene import Scene
from ..core.sensing import sensing_samples
from ..core.study_io import PANES
from ..core.torus import TWO_PI, short_difference, torus_distance, wrap
from .console import Console, TrialLock
from .session import OperatorSession
from .view import CSpacePane, View

__all__ = ["CSPACE_DEFAULTS", "MOVING_DEFAULTS", "SENSING_DEFAULTS", "SIMULATED_JOINTS",
           "SLICE_DEFAULTS", "WSPACE_DEFAULTS", "SimulatedClock", "cspace_operator",
           "believed_map", "moving_operator", "sensing_operator", "slice_operator",
           "wspace_operator"]

#: The most joints the simulated operators steer: the C-space ones drag two joints and turn
#: the third with the wheel.
SIMULATED_JOINTS = 3
#: Parameters of the C-space operator: updates per second, pointer speed (rad/s), pointer
#: imprecision (rad), refused updates before looking again, give-up time (s), arm step (rad).
CSPACE_DEFAULTS = {"rate": 20.0, "speed": 0.6, "wobble": 0.03, "patience": 10,
                   "max_time": 120.0, "step": 0.03}
#: Parameters of the slice-only C-space operator (three links): those of `CSPACE_DEFAULTS`,
#: and the drags to a random place of the slice before the wheel turns the other way.
SLICE_DEFAULTS = {**CSPACE_DEFAULTS, "wanders": 3}
#: Parameters of the C-space operator with incomplete information: those of `CSPACE_DEFAULTS`,
#: and how many updates pass between two looks at the known map.
SENSING_DEFAULTS = {**CSPACE_DEFAULTS, "look_every": 5}
#: Parameters of the C-space operator among moving obstacles: those of `CSPACE_DEFAULTS` at
#: the arm's top speed (0.02 rad an update at 20 updates a second: 0.4 rad/s), how many
#: updates pass between two looks at the maze, and the map's resolution.
MOVING_DEFAULTS = {**CSPACE_DEFAULTS, "speed": 0.4, "step": 0.02, "look_every": 2,
                   "resolution": 256}
#: Parameters of the W-space operator: updates per second, endpoint step (scene units), joint
#: step (rad), refused updates before back-tracking, back-tracking updates (swinging the
#: joints; dragging the endpoint with tip mode alone), give-up time (s).
WSPACE_DEFAULTS = {"rate": 20.0, "tip_step": 0.03, "step": 0.03, "patience": 8,
                   "backtrack": 100, "tip_backtrack": 25, "max_time": 120.0}


class SimulatedClock:
    """A clock that the simulation advances by hand: ``now`` seconds.

    Examples
    --------
    >>> clock = SimulatedClock()
    >>> clock.now += 0.05
    >>> clock()
    0.05
    """

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        """Return ``now``."""
        return self.now


class _Hand:
    """The simulated person at the console: their hand on its inputs, their eyes on its view.

    A grip is (pane, button, joint): what the hand holds. Taking another grip lets the one
    held go and presses again where the new one begins, as a person does. What they see is
    the console's `View` (`seen`), read afresh after each input and each tick: a simulated
    participant reads nothing else of the console, only what its condition shows.
    """

    def __init__(self, console: Console, scene: Scene, p: dict[str, float]):
        self.console = console
        #: The arm they steer, and their steps: radians an update, and scene units in tip mode.
        self.arm = scene.arm
        self.step, self.tip_step = p["step"], p.get("tip_step", p["step"])
        self.grip: tuple[str, int, int] | None = None
        self._seen: tuple[float, View] | None = None  # (clock, view) since the last input

    def seen(self) -> View:
        """Return the console's view now, as this participant's interface reads it."""
        now = self.console.clock()
        if self._seen is None or self._seen[0] != now:
            self._seen = (now, self.console.view(since=0))
        return self._seen[1]

    @property
    def q(self) -> np.ndarray:
        """Return the arm's configuration as the view shows it, (n,) radians."""
        return self.seen().theta[-1]

    def going(self) -> bool:
        """Return whether the run goes on: not reached, not over, not struck (as shown)."""
        view = self.seen()
        return not (view.reached or view.over or view.struck)

    def drag(self, grip: tuple[str, int, int], press_at: np.ndarray,
             point: np.ndarray) -> bool:
        """Hold ``grip`` (pressed at ``press_at``), drag to ``point``; return if the arm moved.

        An arm that waits for itself (a top speed) follows on: that counts as moving, not as a
        refusal.
        """
        console = self.console
        if self.grip != grip:
            self.let_go()
            console.press(grip[0], press_at, button=grip[1])
            self.grip = grip
        before = len(self.seen().theta)
        move = console.drag(grip[0], point)
        self._seen = None
        return len(self.seen().theta) != before or (move is not None and move.waited)

    def scroll(self, notches: int) -> bool:
        """Turn the wheel over C-space by ``notches``; return whether the arm turned or waited."""
        move = self.console.scroll("cspace", notches)
        self._seen = None
        return move is not None and (move.accepted or move.waited)

    def key(self, key: str) -> None:
        """Let go, and press ``key``."""
        self.let_go()
        self.console.key(key)
        self._seen = None

    def let_go(self) -> None:
        """Release the button held, if any."""
        if self.grip is not None:
            self.console.release(self.grip[0])
            self.grip = None
            self._seen = None


def _params(defaults: dict[str, float], params: dict[str, float],
            trial: TrialLock | None) -> dict[str, float]:
    """Return an operator's parameters: the defaults, the caller's, and a trial's step rule.

    Under a study trial's lock the simulated participant moves as a person does: at the
    lock's step, tip step and key rate (`TrialLock`), whatever else was asked.
    """
    p = {**defaults, **params}
    if trial is not None:
        p.update(step=trial.step, rate=trial.key_rate)
        if "tip_step" in p:
            p["tip_step"] = trial.tip_step
    return p


def _next_update(console: Console, dt: float, max_time: float) -> bool:
    """Advance the simulated clock ``dt`` s and tick the console; False once past ``max_time``.

    The clock counts updates (``k * dt``), so that a sum of ``dt`` never overshoots it.
    """
    clock = console.clock
    updates = round(clock.now / dt) + 1
    if updates * dt > max_time + 1e-9:
        return False
    clock.now = updates * dt
    console.tick()
    return True


def _console(scene: Scene, trial: TrialLock | None, panes: tuple[str, ...] = PANES,
             **session: object) -> Console:
    """Return a console over a new session of ``scene`` on a `SimulatedClock`.

    ``panes``: those shown outside a trial (a trial shows its lock's).
    """
    clock = SimulatedClock()
    return Console(OperatorSession(scene, clock=clock, **session), trial=trial, clock=clock,
                   panes=panes)


def _cell(angles: np.ndarray | float, resolution: int) -> np.ndarray:
    """Return the cells (int, the shape of ``angles``) that hold these angles (radians)."""
    return np.floor(wrap(np.asarray(angles, dtype=float)) / (TWO_PI / resolution)).astype(
        int) % resolution


def _refused_cell(q: np.ndarray, toward: np.ndarray, resolution: int) -> tuple[int, ...]:
    """Return the cell the arm at ``q`` was refused entering, heading for ``toward`` (n,).

    The cell one cell's width on from ``q`` along the way to ``toward`` (its largest joint
    change a cell): a step of the arm may be shorter than a cell.
    """
    d = short_difference(q, toward)
    size = float(np.abs(d).max())
    ahead = q if size == 0.0 else q + d / size * (TWO_PI / resolution)
    return tuple(int(c) for c in _cell(ahead, resolution))


def believed_map(view: View) -> np.ndarray:
    """Return what a participant who sees the slice and the overview believes of the map.

    The panes show a few slices of a map of three joints: the C-space pane the slice through
    the arm, the overview's small multiples the slices at `View.overview`'s angles of the
    turned joint (three links: theta3). Between two slices seen next to each other (in the
    turned joint's order, round the circle), a cell is believed blocked where either shows it
    blocked: a person assumes that what is free in both is free in between. That may be wrong
    (an obstacle may lie between two slices, or a passage open only between them): the
    console's refusals tell them where.

    Parameters
    ----------
    view : View
        With the C-space pane and the overview, of an arm of three joints.

    Returns
    -------
    ndarray, shape (N, N, N), int8
        ``1`` believed blocked, ``0`` free (``-1`` unknown where the slice shows fog),
        indexed in joint order.
    """
    pane, overview = view.cspace, view.overview
    n = pane.resolution
    seen = dict(zip(_cell(overview.angles, n).tolist(), overview.cells.astype(np.int8),
                    strict=True))
    seen[int(_cell(pane.through[overview.turned], n))] = pane.cells  # the slice, up to date
    belief = np.empty((n, n, n), dtype=np.int8)  # axes: the pair shown, the turned joint
    cells = sorted(seen)
    for a, b in zip(cells, cells[1:] + [cells[0] + n], strict=True):
        belief[:, :, a] = seen[a]
        between = np.arange(a + 1, b) % n
        if len(between):
            belief[:, :, between] = np.maximum(seen[a], seen[b % n])[:, :, None]
    axes = (*pane.shown, overview.turned)
    return np.transpose(belief, np.argsort(axes))


def _seen_cells(view: View) -> np.ndarray:
    """Return the map a C-space participant sees, (N,) * n int8: 1 blocked, 0 free, -1 fog.

    The C-space pane (two joints: the whole map), or with the overview `believed_map`.
    """
    return view.cspace.cells if view.overview is None else believed_map(view)


def _look_at_map(scene: Scene, remembered: np.ndarray | None = None
                 ) -> Callable[[_Hand], np.ndarray | None]:
    """Return how a participant looks for a way in C-space, reading only their view.

    Two joints: the C-space pane is the whole map (or, with incomplete information, what is
    known, the unknown taken as free). Three with the overview: `believed_map`. The way is
    the shortest over the cells seen (`planners.replanning.way_on_cells`), kept off the
    ``remembered`` cells where the arm was refused.
    """
    from planners.replanning import way_on_cells

    def look(hand: _Hand) -> np.ndarray | None:
        view = hand.seen()
        return way_on_cells(scene, _seen_cells(view), hand.q, view.targets, remembered)

    return look


def cspace_operator(scene: Scene, seed: int, *, trial: TrialLock | None = None,
                    **params: float) -> Console:
    """Simulate a person steering the C-point through the maze; see the module docstring.

    What they see is what the console's view shows them: two joints, the whole map; three,
    the slice and the overview (`believed_map`), or with no overview in view (a trial's
    condition) the slice alone (`slice_operator`'s strategy).

    Parameters
    ----------
    scene : Scene
    seed : int
        Seed of the operator's imprecision.
    trial : TrialLock, optional
        A study trial's lock, under which the console runs.
    **params
        Any of `CSPACE_DEFAULTS`.
    """
    p = _params(CSPACE_DEFAULTS, params, trial)
    console = _console(scene, trial, step=p["step"], mode="cspace")
    hand = _Hand(console, scene, p)
    if scene.arm.dof >= 3 and hand.seen().overview is None:
        return _steer_in_slice(hand, scene, seed, _params(SLICE_DEFAULTS, params, trial))
    return _steer(hand, scene, seed, p)


def sensing_operator(scene: Scene, seed: int, *, trial: TrialLock | None = None,
                     **params: float) -> Console:
    """Simulate a person in C-space who sees only what the arm sensed; see the module docstring.

    Parameters
    ----------
    scene : Scene
        Its ``information`` is what the arm senses (two links: the pane shows the known map).
    seed : int
        Seed of the operator's imprecision.
    trial : TrialLock, optional
        A study trial's lock, under which the console runs.
    **params
        Any of `SENSING_DEFAULTS`.
    """
    p = _params(SENSING_DEFAULTS, params, trial)
    console = _console(scene, trial, step=p["step"], mode="cspace")
    return _steer(_Hand(console, scene, p), scene, seed, p, sensing=True)


class _Pointer:
    """Where the simulated person's pointer is along a way: ``speed`` rad/s, with a wobble.

    The pointer runs along the way (K, n) by arc length, plus a smooth random error of about
    ``wobble`` rad in the (theta1, theta2) the hand drags (none once it has reached the way's
    end); theta3 (three links) is the wheel's, turned a notch at a time, without wobble.
    """

    def __init__(self, way: np.ndarray, rng: np.random.Generator, p: dict[str, float]):
        self.way, self.rng, self.p = way, rng, p
        self.arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(way, axis=0),
                                                                   axis=1))])
        self.progress, self.error = 0.0, np.zeros(way.shape[1])
        self._wobbles = np.arange(way.shape[1]) < 2
        self.point = way[0]

    @property
    def at(self) -> float:
        """Return how far along the way the pointer is, radians of arc."""
        return min(self.progress, float(self.arc[-1]))

    @property
    def at_end(self) -> bool:
        """Return whether the pointer has reached the way's end."""
        return self.progress >= self.arc[-1]

    def advance(self, dt: float) -> np.ndarray:
        """Move on by ``dt`` seconds; return the pointer, shape (n,), radians (unwrapped)."""
        self.progress += self.p["speed"] * dt
        at = self.at
        here = np.array([np.interp(at, self.arc, self.way[:, k])
                         for k in range(self.way.shape[1])])
        self.error = 0.9 * self.error + self._wobbles * self.rng.normal(
            0.0, self.p["wobble"] * np.sqrt(1 - 0.9**2), len(here))
        self.point = here + self.error * (not self.at_end)
        return self.point

    def ahead(self) -> np.ndarray:
        """Return the way from the pointer's place on it to its end, shape (K', n)."""
        here = [np.array([np.interp(self.at, self.arc, self.way[:, k])
                          for k in range(self.way.shape[1])])]
        return np.array(here + list(self.way[self.arc > self.at]))


_CSPACE_GRIP = ("cspace", 1, 0)


def _point_at(hand: _Hand, pointer: np.ndarray, step: float) -> bool:
    """Drag the C-point toward ``pointer`` (n,); return whether it moved.

    The slice's angles by the drag; theta3 (three links) by the wheel, a notch (``step``
    rad) when it is half a step away or more.
    """
    moved = hand.drag(_CSPACE_GRIP, wrap(hand.q[:2]), wrap(pointer[:2]))
    if len(pointer) > 2:
        moved |= _wheel_toward(hand, float(pointer[2]), step)
    return moved


def _wheel_toward(hand: _Hand, theta3: float, step: float) -> bool:
    """Turn the wheel a notch toward ``theta3`` (the short way) if it is half a step away."""
    gap = float(short_difference(hand.q[2], theta3))
    if abs(gap) < step / 2:
        return False
    return hand.scroll(int(np.sign(gap)))


def _steer(hand: _Hand, scene: Scene, seed: int, p: dict[str, float], *,
           sensing: bool = False) -> Console:
    """Drag the C-point along the ways seen (`_look_at_map`), with the module's pointer model.

    When the arm is refused ``patience`` updates in a row, the cell it was refused entering
    is remembered (the view had not shown it blocked, or the way cut its corner) and they
    look again.
    """
    rng = np.random.default_rng(seed)
    console = hand.console
    view = hand.seen()
    if view.cspace is None:
        raise ValueError("the simulated C-space operator needs a C-space pane in view")
    n = view.cspace.resolution
    remembered = np.zeros((n,) * scene.arm.dof, dtype=bool)
    look = _look_at_map(scene, remembered)
    dt = 1.0 / p["rate"]

    def pointer_on(way: np.ndarray | None) -> _Pointer | None:
        return None if way is None else _Pointer(way, rng, p)

    pointer = pointer_on(look(hand))
    stuck, lost, updates = 0, 0, 0
    while hand.going() and _next_update(console, dt, p["max_time"]):
        if pointer is None:  # no way seen from here: back off the way it came, and look again
            lost += 1
            if sensing or lost > p["patience"]:
                break  # with incomplete information, no way on the known map proves none
            before = len(hand.seen().theta)
            hand.key("u")
            if len(hand.seen().theta) == before:
                break
            pointer, stuck = pointer_on(look(hand)), 0
            continue
        lost = 0
        moved = _point_at(hand, pointer.advance(dt), p["step"])
        stuck = 0 if moved else stuck + 1
        updates += 1
        blocked = (sensing and updates % int(p["look_every"]) == 0
                   and _blocked_ahead(hand.seen(), pointer.ahead()))
        if stuck >= p["patience"]:
            remembered[_refused_cell(hand.q, pointer.point, n)] = True
        if stuck >= p["patience"] or blocked:
            pointer, stuck = pointer_on(look(hand)), 0
    hand.let_go()
    return console


def moving_operator(scene: Scene, seed: int, *, shade: bool = True,
                    trial: TrialLock | None = None, **params: float) -> Console:
    """Simulate a person steering among moving obstacles; see the module docstring.

    Parameters
    ----------
    scene : Scene
        Its obstacles move (two links: the figure's maze is the whole map).
    seed : int
        Seed of the operator's imprecision.
    shade : bool
        Whether the C-space pane shows the warning shade (the cells an obstacle may block
        within the warning horizon), which they keep out of.
    trial : TrialLock, optional
        A study trial's lock, under which the console runs.
    **params
        Any of `MOVING_DEFAULTS`.
    """
    p = _params(MOVING_DEFAULTS, params, trial)
    rng = np.random.default_rng(seed)
    console = _console(scene, trial, step=p["step"], mode="cspace",
                       resolution=int(p["resolution"]))
    console.shade = shade
    hand = _Hand(console, scene, p)
    targets = hand.seen().targets
    dt = 1.0 / p["rate"]
    pointer: _Pointer | None = None
    updates = 0
    while hand.going() and _next_update(console, dt, p["max_time"]):
        if not hand.going():
            break
        if updates % int(p["look_every"]) == 0 or pointer is None or pointer.at_end:
            way = _way_in_sight(hand.seen().cspace, hand.q, targets)
            pointer = None if way is None else _Pointer(way, rng, p)
        updates += 1
        if pointer is None:  # no way in sight: wait where the arm is
            hand.let_go()
            continue
        _point_at(hand, pointer.advance(dt), p["step"])
    hand.let_go()
    return console


def _way_in_sight(pane: CSpacePane, q: np.ndarray, targets: np.ndarray) -> np.ndarray | None:
    """Return the way a person sees now among moving obstacles, (K, n) unwrapped, or None.

    The shortest way over the free cells of the maze the pane shows now (less the warning
    shade's cells, where it shows the shade) from the arm's cell to the target's; with the
    arm in the shade and no such way, the way out of it to the nearest unshaded free cell.
    """
    from planners.grid_search import shortest_ways

    free = pane.cells == 0
    shaded = pane.shade
    seen = free & ~shaded if shaded is not None else free
    n = pane.resolution
    here = _cell(q, n)
    source = int(np.ravel_multi_index(tuple(here), free.shape))
    sinks = np.ravel_multi_index(tuple(_cell(targets, n).T), free.shape).astype(np.int64)
    ways = [w for w in shortest_ways(seen, source, sinks) if len(w)]
    if not ways and shaded is not None and shaded.ravel()[source]:
        cells = np.argwhere(seen)  # in the shade with no way on: out of it, to the nearest
        if not len(cells):
            return None
        gaps = np.abs(cells - here)
        near = cells[int(np.argmin(np.minimum(gaps, n - gaps).sum(axis=1)))]
        ways = [w for w in shortest_ways(free, source, np.array(
            [np.ravel_multi_index(tuple(near), free.shape)], dtype=np.int64)) if len(w)]
    if not ways:
        return None
    way = min(ways, key=len)
    centres = cell_centres(n)[np.stack(np.unravel_index(way, free.shape), axis=1)]
    return q + np.concatenate([[np.zeros(len(q))],
                               np.cumsum(short_difference(centres[:-1], centres[1:]), axis=0)
                               + short_difference(q, centres[0])])


def _blocked_ahead(view: View, ahead: np.ndarray) -> bool:
    """Return whether the known map in view blocks the rest of the way, ``ahead`` (K, n)."""
    if len(ahead) < 2:
        return False
    cells = _seen_cells(view)
    return bool((cells[tuple(_cell(sensing_samples(ahead), cells.shape[0]).T)] == 1).any())


def slice_operator(scene: Scene, seed: int, *, trial: TrialLock | None = None,
                   **params: float) -> Console:
    """Simulate a person in C-space who sees only the slice at the arm's theta3 (three links).

    The console shows no overview (outside a trial too). The strategy, in the slice the
    C-space pane shows (the map at the arm's theta3):

    1. Look: the shortest way in the slice from the C-point to the target's (theta1, theta2)
       (of the target configuration nearest the start). If there is one, drag along it with
       the pointer model of `cspace_operator`, then turn the wheel toward the target's theta3.
    2. When the slice shows no way, or the wheel is refused ``patience`` times in a row at the
       way's end, turn the wheel one notch an update, first the short way toward the target's
       theta3, and look again whenever the slice changes (a new theta3 cell).
    3. When the wheel is refused ``patience`` times in a row while turning, drag toward a
       random free place of the slice's region around the C-point (the way there in the
       slice), then turn again; after ``wanders`` such drags without a new slice, turn the
       other way.

    They give up after ``max_time`` seconds.

    Parameters
    ----------
    scene : Scene
        A three-link task.
    seed : int
        Seed of the operator's imprecision and wandering.
    trial : TrialLock, optional
        A study trial's lock, under which the console runs.
    **params
        Any of `SLICE_DEFAULTS`.
    """
    p = _params(SLICE_DEFAULTS, params, trial)
    console = _console(scene, trial, tuple(pane for pane in PANES if pane != "overview"),
                       step=p["step"], mode="cspace")
    return _steer_in_slice(_Hand(console, scene, p), scene, seed, p)


def _steer_in_slice(hand: _Hand, scene: Scene, seed: int, p: dict[str, float]) -> Console:
    """Steer by the slice alone, with `slice_operator`'s strategy."""
    rng = np.random.default_rng(seed)
    console = hand.console
    dt = 1.0 / p["rate"]
    targets = hand.seen().targets
    start = hand.seen().theta[0]  # S, as the panes mark it
    goal = targets[int(np.argmin(torus_distance(targets, start)))]
    turn = int(np.sign(short_difference(start[2], goal[2]))) or 1
    pointer: _Pointer | None = None
    to_goal, stuck, wandered = False, 0, 0

    def slice_map() -> CSpaceMap:
        return CSpaceMap(scene, hand.seen().cspace.cells == 1)

    def slice_cell() -> int:
        pane = hand.seen().cspace
        return int(_cell(pane.through[2], pane.resolution))

    def look() -> _Pointer | None:
        way = _way_on(slice_map(), hand.q[:2], goal[:2])
        return None if way is None else _Pointer(way, rng, p)

    pointer, to_goal = look(), True
    seen = slice_cell()
    while hand.going() and _next_update(console, dt, p["max_time"]):
        if pointer is not None:  # along a way in the slice; at its end, the wheel
            here = pointer.advance(dt)
            if to_goal and pointer.at_end and np.abs(short_difference(
                    hand.q[:2], goal[:2])).max() < p["step"]:
                moved = _wheel_toward(hand, float(goal[2]), p["step"])
            else:
                moved = hand.drag(_CSPACE_GRIP, wrap(hand.q[:2]), wrap(here))
            stuck = 0 if moved else stuck + 1
            if stuck >= p["patience"] or (not to_goal and pointer.at_end):
                pointer, stuck = None, 0  # turn the wheel again
            continue
        if hand.scroll(turn):
            stuck = 0
            cell = slice_cell()
            if cell != seen:  # a new slice: look at it
                seen, wandered = cell, 0
                pointer, to_goal = look(), True
            continue
        stuck += 1
        if stuck < p["patience"]:
            continue
        stuck, wandered = 0, wandered + 1
        if wandered > p["wanders"]:
            turn, wandered = -turn, 0
        pointer, to_goal = _wander(slice_map(), hand.q[:2], rng, p), False
    hand.let_go()
    return console


def _wander(cmap: CSpaceMap, at: np.ndarray, rng: np.random.Generator,
            p: dict[str, float]) -> _Pointer | None:
    """Return a pointer along the way to a random free cell of ``at``'s region of a 2-D map."""
    labels = cmap.free_labels
    region = cmap.free_components_of(at)
    cells = np.argwhere(np.isin(labels, list(region))) if region else np.empty((0, 2))
    if not len(cells):
        return None
    place = cell_centres(cmap.resolution)[cells[rng.integers(len(cells))]]
    way = _way_on(cmap, at, place)
    return None if way is None else _Pointer(way, rng, p)


def _way_on(cmap: CSpaceMap, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Return the shortest way from ``a`` to ``b`` over the free cells of a map, or None."""
    from planners.grid_optimum import shortest_path_on_map

    return shortest_path_on_map(cmap, a, b)


def _turn_joint(hand: _Hand, k: int, angle: float) -> bool:
    """Drag link ``k`` (0-based) so that joint ``k`` turns toward ``angle``; return if it moved.

    The hand presses on the link as W-space shows it, a third of the way from its joint, and
    drags the pointer to where the link's end would be at ``angle``.
    """
    if hand.seen().mode == "tip":
        hand.key("j")  # the left button would drag the endpoint in tip mode
    joints = hand.seen().world.joints
    on_link = joints[k] + (joints[k + 1] - joints[k]) / 3.0
    turned = hand.q.copy()
    turned[k] = angle
    return hand.drag(("wspace", 1, k + 1), on_link,
                     joints_from_config(hand.arm, turned)[k + 1])


def _turn_joints(hand: _Hand, goal: np.ndarray) -> bool:
    """Turn one joint toward ``goal`` in joint mode: the farther first, the other if refused.

    A step that is refused is tried again a quarter as long (a person nudges the link in a
    narrow place) before the other joint is tried. Returns whether the arm moved.
    """
    q = hand.q
    for scale in (1.0, 0.25):
        for k in np.argsort(-np.abs(goal - q)):
            d = goal[k] - q[k]
            if abs(d) >= 1e-12 and _turn_joint(
                    hand, int(k), q[k] + np.sign(d) * min(abs(d), scale * hand.step)):
                return True
    return False


def _drag_tip(hand: _Hand, toward: np.ndarray) -> bool:
    """Drag the endpoint one ``tip_step`` toward ``toward`` (middle button); return if it moved."""
    tip = hand.seen().world.joints[-1]
    d = np.asarray(toward, dtype=float) - tip
    dist = float(np.linalg.norm(d))
    pointer = tip + d * min(1.0, hand.tip_step / dist) if dist > 0 else tip
    return hand.drag(("wspace", 2, 0), tip, pointer)


def _other_elbow(q: np.ndarray, target: np.ndarray) -> bool:
    """Return whether the elbow bends the other way from the target's (by the sign of sin).

    A straight elbow (``|sin theta2| < 0.05``) at either end bends neither way.
    """
    here, there = np.sin(q[1]), np.sin(target[1])
    return min(abs(here), abs(there)) > 0.05 and (here > 0) != (there > 0)


def wspace_operator(scene: Scene, seed: int, modes: tuple[str, ...] = ("joint", "tip"), *,
                    trial: TrialLock | None = None, **params: float) -> Console:
    """Simulate a person moving the arm in W-space; see the module docstring.

    Parameters
    ----------
    scene : Scene
    seed : int
        Seed of the operator's back-tracking choices.
    modes : tuple of str
        The control modes they may use (a study condition's): ``("joint", "tip")``, the
        paper's W-space control, or one of them. With tip mode alone they drag the endpoint
        only, back-tracking toward a random point within reach; with joint mode alone they
        turn one joint at a time.
    trial : TrialLock, optional
        A study trial's lock, under which the console runs (its modes are the ones used).
    **params
        Any of `WSPACE_DEFAULTS`.
    """
    p = _params(WSPACE_DEFAULTS, params, trial)
    rng = np.random.default_rng(seed)
    modes = trial.modes if trial is not None else modes
    tip, joint = "tip" in modes, "joint" in modes
    console = _console(scene, trial, ("wspace",), step=p["step"], tip_step=p["tip_step"],
                       mode="tip" if tip else "joint")  # W-space only, as in the paper
    hand = _Hand(console, scene, p)
    dt = 1.0 / p["rate"]
    target = hand.seen().targets[0]  # as W-space shows it
    target_tip = tip_from_config(hand.arm, target)
    reach = hand.arm.reach[1]
    stuck, backtrack, detour, by_joints = 0, 0, target, 0
    while hand.going() and _next_update(console, dt, p["max_time"]):
        q = hand.q
        toward = q + short_difference(q, target)  # the target's angles, the short way round
        if backtrack > 0:
            moved = _turn_joints(hand, detour) if joint else _drag_tip(hand, detour)
            backtrack -= 1
        elif joint and tip and _other_elbow(q, target):  # tip mode keeps the elbow: turn it
            step = np.sign(toward[1] - q[1]) * min(abs(toward[1] - q[1]), hand.step)
            moved = _turn_joint(hand, 1, q[1] + step)
        elif joint and by_joints > 0:  # after a dead end: the joints toward T's angles
            moved = _turn_joints(hand, toward)
            by_joints -= 1
        elif tip and np.linalg.norm(hand.seen().world.joints[-1] - target_tip) > 0.05:
            moved = _drag_tip(hand, target_tip)
        elif joint:
            moved = _turn_joints(hand, toward)
        else:  # tip mode only, the endpoint on T's: the last small steps of the endpoint
            moved = _drag_tip(hand, target_tip)
        stuck = 0 if moved else stuck + 1
        if stuck >= p["patience"]:
            # A dead end: swing the joints (or the endpoint) somewhere else, then try again.
            detour = (hand.q + rng.uniform(-np.pi, np.pi, hand.arm.dof) if joint
                      else rng.uniform(-reach, reach, 2))
            backtrack = int(p["backtrack"] if joint else p["tip_backtrack"])
            stuck, by_joints = 0, backtrack
    hand.let_go()
    return console
