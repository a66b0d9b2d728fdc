"""Simulated operators: models of a person at the controls, for the bench. Always "simulated".

The C-space participants are here; the one among moving obstacles is in
`cspace_assist.operators.simulated_moving`, the W-space one in
`cspace_assist.operators.simulated_wspace`, and what they are made of (a clock, a hand on the
console's inputs, eyes on its view, a pointer) in `cspace_assist.operators.hand`.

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
- `moving_operator` (`simulated_moving`): a person in C-space among moving obstacles, watching the
  maze change. Every ``look_every`` updates (a person's reaction, 0.1 s) they look at the maze of
  now and, where the pane shows the warning shade (``shade``), take the shaded cells as blocked too:
  they head along the shortest way on what they see to the target, with the pointer model above at
  the arm's top speed. Seeing no way, they wait where they are; with the arm in the shade, they move
  out to the nearest free cell it leaves clear. Without the shade they see only where the obstacles
  are now, and may be struck.
- `wspace_operator` (`simulated_wspace`): a person in W-space (the paper's section 2, and its Table
  1). They drag the endpoint toward the target's endpoint in tip mode, one ``tip_step`` per update,
  then turn the joints toward the target's angles, the short way round. In joint mode they turn one
  joint at a time, as a person dragging one link does: the one farther from the target's angle, the
  other when that is refused, and a quarter step when both are (a nudge in a narrow place). Tip mode
  keeps the elbow as it bends, so when it bends the other way from the target's they first turn the
  elbow over in joint mode. After ``patience`` refused updates in a row (a dead end) they
  back-track: they swing the joints toward a random configuration for ``backtrack`` updates, then
  turn the joints toward the target for as many before dragging the endpoint again. Given a study
  condition's modes they use those only (`wspace_operator`'s ``modes``): with tip mode alone they
  back-track by dragging the endpoint toward a random point for ``tip_backtrack`` updates. They give
  up after ``max_time`` seconds.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..core.cspace_map import CSpaceMap, cell_centres
from ..core.scene import Scene
from ..core.sensing import sensing_samples
from ..core.study_io import PANES
from ..core.torus import short_difference, torus_distance, wrap
from .console import Console, TrialLock
from .hand import (
    CSPACE_GRIP,
    Hand,
    Pointer,
    cells_at,
    new_console,
    next_update,
    point_at,
    refused_cell,
    step_rule_params,
    wheel_toward,
)
from .view import View

__all__ = ["CSPACE_DEFAULTS", "SENSING_DEFAULTS", "SIMULATED_JOINTS", "SLICE_DEFAULTS",
           "believed_map", "cspace_operator", "sensing_operator", "slice_operator"]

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
    seen = dict(zip(cells_at(overview.angles, n).tolist(), overview.cells.astype(np.int8),
                    strict=True))
    seen[int(cells_at(pane.through[overview.turned], n))] = pane.cells  # the slice, up to date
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
                 ) -> Callable[[Hand], np.ndarray | None]:
    """Return how a participant looks for a way in C-space, reading only their view.

    Two joints: the C-space pane is the whole map (or, with incomplete information, what is
    known, the unknown taken as free). Three with the overview: `believed_map`. The way is
    the shortest over the cells seen (`planners.replanning.way_on_cells`), kept off the
    ``remembered`` cells where the arm was refused.
    """
    from planners.replanning import way_on_cells

    def look(hand: Hand) -> np.ndarray | None:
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
    p = step_rule_params(CSPACE_DEFAULTS, params, trial)
    console = new_console(scene, trial, step=p["step"], mode="cspace")
    hand = Hand(console, scene, p)
    if scene.arm.dof >= 3 and hand.seen().overview is None:
        return _steer_in_slice(hand, scene, seed, step_rule_params(SLICE_DEFAULTS, params, trial))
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
    p = step_rule_params(SENSING_DEFAULTS, params, trial)
    console = new_console(scene, trial, step=p["step"], mode="cspace")
    return _steer(Hand(console, scene, p), scene, seed, p, sensing=True)


def _steer(hand: Hand, scene: Scene, seed: int, p: dict[str, float], *,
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

    def pointer_on(way: np.ndarray | None) -> Pointer | None:
        return None if way is None else Pointer(way, rng, p)

    pointer = pointer_on(look(hand))
    stuck, lost, updates = 0, 0, 0
    while hand.going() and next_update(console, dt, p["max_time"]):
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
        moved = point_at(hand, pointer.advance(dt), p["step"])
        stuck = 0 if moved else stuck + 1
        updates += 1
        blocked = (sensing and updates % int(p["look_every"]) == 0
                   and _blocked_ahead(hand.seen(), pointer.ahead()))
        if stuck >= p["patience"]:
            remembered[refused_cell(hand.q, pointer.point, n)] = True
        if stuck >= p["patience"] or blocked:
            pointer, stuck = pointer_on(look(hand)), 0
    hand.let_go()
    return console


def _blocked_ahead(view: View, ahead: np.ndarray) -> bool:
    """Return whether the known map in view blocks the rest of the way, ``ahead`` (K, n)."""
    if len(ahead) < 2:
        return False
    cells = _seen_cells(view)
    return bool((cells[tuple(cells_at(sensing_samples(ahead), cells.shape[0]).T)] == 1).any())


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
    p = step_rule_params(SLICE_DEFAULTS, params, trial)
    console = new_console(scene, trial, tuple(pane for pane in PANES if pane != "overview"),
                       step=p["step"], mode="cspace")
    return _steer_in_slice(Hand(console, scene, p), scene, seed, p)


def _steer_in_slice(hand: Hand, scene: Scene, seed: int, p: dict[str, float]) -> Console:
    """Steer by the slice alone, with `slice_operator`'s strategy."""
    rng = np.random.default_rng(seed)
    console = hand.console
    dt = 1.0 / p["rate"]
    targets = hand.seen().targets
    start = hand.seen().theta[0]  # S, as the panes mark it
    goal = targets[int(np.argmin(torus_distance(targets, start)))]
    turn = int(np.sign(short_difference(start[2], goal[2]))) or 1
    pointer: Pointer | None = None
    to_goal, stuck, wandered = False, 0, 0

    def slice_map() -> CSpaceMap:
        return CSpaceMap(scene, hand.seen().cspace.cells == 1)

    def slice_cell() -> int:
        pane = hand.seen().cspace
        return int(cells_at(pane.through[2], pane.resolution))

    def look() -> Pointer | None:
        way = _way_on(slice_map(), hand.q[:2], goal[:2])
        return None if way is None else Pointer(way, rng, p)

    pointer, to_goal = look(), True
    seen = slice_cell()
    while hand.going() and next_update(console, dt, p["max_time"]):
        if pointer is not None:  # along a way in the slice; at its end, the wheel
            here = pointer.advance(dt)
            if to_goal and pointer.at_end and np.abs(short_difference(
                    hand.q[:2], goal[:2])).max() < p["step"]:
                moved = wheel_toward(hand, float(goal[2]), p["step"])
            else:
                moved = hand.drag(CSPACE_GRIP, wrap(hand.q[:2]), wrap(here))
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
            p: dict[str, float]) -> Pointer | None:
    """Return a pointer along the way to a random free cell of ``at``'s region of a 2-D map."""
    labels = cmap.free_labels
    region = cmap.free_components_of(at)
    cells = np.argwhere(np.isin(labels, list(region))) if region else np.empty((0, 2))
    if not len(cells):
        return None
    place = cell_centres(cmap.resolution)[cells[rng.integers(len(cells))]]
    way = _way_on(cmap, at, place)
    return None if way is None else Pointer(way, rng, p)


def _way_on(cmap: CSpaceMap, a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """Return the shortest way from ``a`` to ``b`` over the free cells of a map, or None."""
    from planners.grid_optimum import shortest_path_on_map

    return shortest_path_on_map(cmap, a, b)


