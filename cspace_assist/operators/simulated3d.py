"""Simulated operators of a 3-D scene: the C-space operator and the Cartesian jogger.

Each drives a `Console3D` on a simulated clock through its inputs (drags, the wheel, keys)
and reads only its `View3D`, as the planar simulated participants do
(`cspace_assist.operators.simulated`):

- `cspace_operator3d` sees the C-space pane (the map of two steered joints; of three, the
  slice at the third's angle): it takes a shortest way over the pane's free cells to the
  target's cell and drags the C-point along it; where the way through the slice is shut, or
  once over the target, it turns the wheel toward the target's third angle; a refused step
  marks the cell ahead blocked in what it believes, and it plans again. With three steered
  joints and the overview in view, it believes of the whole map what the slice and the
  overview's small multiples show (`believed_map3d`: between two slices seen, a cell is
  blocked where either shows it blocked), takes the shortest way on that belief through all
  three joints, and follows it, dragging within a slice and turning the wheel between
  slices; a refusal marks the cell ahead, and it looks again;
- `jogging_operator3d` sees W-space: it presses the key of the axis along which the tool is
  farthest from the target's tool point (one tool step a key), as a person jogging a real
  arm does; after a refused jog the next best key, and after ``patience`` refused jogs in a
  row, or three times as many without coming nearer, a detour: back off from the best way,
  then along a side of it chosen at random (coming nearer is counted afresh from the
  detour's end); a key the status line says moves nothing (the steered joints cannot move
  the tool that way, `INERT_JOG`) it leaves alone from then on; it stops within ``near``
  metres of the target's tool point (jogging may bring the tool there with another
  configuration than the target's: not reached, by the one definition of reaching).

Both stop when the view says the target is reached, or at ``max_time`` seconds. They read
nothing of the console but its view: a refused input is the arm not moving (the trace not
growing, the tool point where it was) while the view does not say the arm is still on its
way (`View3D.waiting`). Given a study's trial (`TrialLock`), each drives a console locked to
it (its control, panes, step rule and time), one input per tick at the trial's key rate, as a
person's held key; the C-space operator cannot act where the C-space pane is not shown.
"""

from __future__ import annotations

import numpy as np

from ..core.cspace_map3d import axis_spans, cell_of
from ..core.scene3d import Scene3D
from .console3d import JOG_KEYS, Console3D, View3D
from .hand import SimulatedClock
from .session3d import INERT_JOG, Session3D
from .trial import TrialLock

__all__ = ["OPERATORS_3D", "RATE_HZ", "believed_map3d", "cspace_operator3d",
           "jogging_operator3d"]

#: Updates a second of the simulated operators (the console's ticks, the keys' repeat).
RATE_HZ = 30.0


class _Ticks:
    """A simulated console's clock and its tick: the console's at the rate it is driven."""

    def __init__(self, console: Console3D, clock: SimulatedClock, rate: float):
        self.console, self.clock, self.period = console, clock, 1.0 / rate

    def tick(self) -> View3D:
        """Let one tick's time pass, tick the console, and return its view."""
        self.clock.now += self.period
        self.console.tick()
        return self.console.view()


def _console(scene: Scene3D, resolution: int | None, trial: TrialLock | None
             ) -> tuple[Console3D, _Ticks]:
    clock = SimulatedClock()
    console = Console3D(Session3D(scene, clock=clock), resolution, trial=trial, clock=clock)
    console.start()
    return console, _Ticks(console, clock, RATE_HZ if trial is None else trial.key_rate)


def cspace_operator3d(scene: Scene3D, seed: int = 0, *, max_time: float = 120.0,
                      resolution: int | None = None, trial: TrialLock | None = None
                      ) -> Console3D:
    """Simulate a person steering the C-point through the map; see the module."""
    from planners.plan3d import shortest_cells

    console, ticks = _console(scene, resolution, trial)
    clock = ticks.clock
    rng = np.random.default_rng(seed)
    view = console.view()
    if view.cells is None:
        return console  # no C-space pane to steer in
    n = view.cells.shape[0]
    x0, x1, y0, y1 = view.extent
    widths = [(x1 - x0) / n, (y1 - y0) / n]
    believed: dict[int, np.ndarray] = {}  # slice -> what it believes blocked there

    def cell_of(p: np.ndarray) -> tuple[int, int]:
        return (int(min(max((p[0] - x0) // widths[0], 0), n - 1)),
                int(min(max((p[1] - y0) // widths[1], 0), n - 1)))

    def centre(c: tuple[int, int]) -> np.ndarray:
        return np.array([x0 + (c[0] + 0.5) * widths[0], y0 + (c[1] + 0.5) * widths[1]])

    third = scene.dof >= 3
    if third and view.overview is not None:
        return _steer_with_overview(console, ticks, scene, rng, max_time)
    turn = 1
    while clock.now < max_time and not view.reached:
        blocked = believed.setdefault(_slice_key(view), view.cells.copy())
        here, goal = cell_of(view.point), cell_of(view.target)
        cells = None if blocked[goal] else shortest_cells(~blocked, widths,
                                                          scene.limits[:2], here, goal)
        over = cells is not None and len(cells) <= 1  # on the target's cell
        if over and not (third and abs(np.sin(0.5 * (scene.target[2] - view.third))) > 0.02):
            view, _ = _follow(console, ticks, view.target, max_time)  # the last stretch
            break
        if cells is None or over:
            if not third:
                break  # no way on the map it sees
            if over:  # over the target: the wheel toward its third angle
                turn = int(np.sign(np.sin(scene.target[2] - view.third)) or turn)
            # else the way through this slice is shut: the wheel on, the way it turns
            before = view.third
            console.scroll("cspace", turn)
            view = ticks.tick()
            if view.third == before and not view.waiting:  # refused there: the other way
                turn = -turn
                console.scroll("cspace", turn)
                view = console.view()
            continue
        console.press("cspace", view.point)
        for c in cells[1:]:
            view, stuck = _follow(console, ticks, centre(c) + rng.normal(
                0.0, 0.1 * min(widths), 2), max_time, 0.6 * min(widths), press=False)
            if stuck:
                blocked[c] = True
                break
            if view.reached:
                break
        console.release()
        view = console.view()
    return console


def believed_map3d(view: View3D) -> np.ndarray:
    """Return what a participant who sees the slice and the overview believes of the map.

    Between two slices seen next to each other along the third joint (the overview's small
    multiples and the slice through the arm; round the circle for a continuous joint), a cell
    is believed blocked where either shows it blocked; beyond the first and the last of a
    limited joint, as the nearest shows. Shape (N, N, N) bool, [first joint's cell, second's,
    third's], from `View3D`'s cells and overview alone (and the pane's axes, its scene's).
    """
    scene, n = view.scene, view.cells.shape[0]
    k_of = [cell_of(scene, np.array([0.0, 0.0, a]), n)[2] for a in view.overview.angles]
    seen = dict(zip(k_of, view.overview.cells, strict=True))
    seen[cell_of(scene, np.array([0.0, 0.0, view.third]), n)[2]] = view.cells
    ks = sorted(seen)
    belief = np.empty((n, n, n), dtype=bool)
    wraps = scene.limits[2] is None
    for a, b in zip(ks, ks[1:] + ([ks[0] + n] if wraps else [n]), strict=True):
        belief[:, :, a] = seen[a]
        both = np.maximum(seen[a], seen[b % n]) if (b < n or wraps) else seen[a]
        belief[:, :, np.arange(a + 1, b) % n] = both[:, :, None]
    if not wraps:
        belief[:, :, :ks[0]] = seen[ks[0]][:, :, None]
    return belief


def _steer_with_overview(console: Console3D, ticks: _Ticks, scene: Scene3D,
                         rng: np.random.Generator, max_time: float) -> Console3D:
    """Steer along the shortest way on `believed_map3d`, through all three joints."""
    from planners.plan3d import shortest_cells

    view = console.view()
    n = view.cells.shape[0]
    spans = axis_spans(scene)
    widths = [(high - low) / n for low, high in spans]
    refused = np.zeros((n, n, n), dtype=bool)  # cells the arm was refused entering

    def here(v: View3D) -> tuple[int, ...]:
        return _cell_shown(scene, v, n)

    def centre(c: tuple[int, ...]) -> np.ndarray:
        return np.array([spans[k][0] + (c[k] + 0.5) * widths[k] for k in range(2)])

    goal = cell_of(scene, scene.target, n)
    while ticks.clock.now < max_time and not view.reached:
        free = ~(believed_map3d(view) | refused)
        free[here(view)] = True
        cells = None if not free[goal] else shortest_cells(free, widths, scene.limits,
                                                           here(view), goal)
        if cells is None:
            break  # no way on what it believes
        if len(cells) <= 1:  # on the target's cell: the last stretch, the wheel then
            view, _ = _follow(console, ticks, view.target, max_time)
            view = _turn_to(console, ticks, scene.target[2], max_time)
            view, _ = _follow(console, ticks, view.target, max_time)
            break
        for c in cells[1:]:
            if c[2] != here(view)[2]:  # the next cell is in another slice: the wheel
                view, stuck = _wheel_to(console, ticks, scene, c[2], n, max_time)
            else:
                view, stuck = _follow(console, ticks, centre(c) + rng.normal(
                    0.0, 0.1 * min(widths[:2]), 2), max_time, 0.6 * min(widths[:2]))
            if stuck:
                refused[c] = True
                break
            if view.reached or ticks.clock.now >= max_time:
                break
    return console


def _wheel_to(console: Console3D, ticks: _Ticks, scene: Scene3D, k: int, n: int,
              max_time: float) -> tuple[View3D, bool]:
    """Turn the wheel until the slice shown is the third joint's cell ``k`` (3 refusals: stuck)."""
    view, stuck = console.view(), 0
    while ticks.clock.now < max_time:
        now = _cell_shown(scene, view, n)[2]
        if now == k:
            return view, False
        d = k - now
        if scene.limits[2] is None:  # round the circle, the short way
            d = (d + n // 2) % n - n // 2
        before = view.third
        console.scroll("cspace", int(np.sign(d)))
        view = ticks.tick()
        if view.third == before and not view.waiting:
            stuck += 1
            if stuck >= 3:
                return view, True
    return view, False


def _turn_to(console: Console3D, ticks: _Ticks, angle: float, max_time: float) -> View3D:
    """Turn the wheel toward the third joint's ``angle`` until the next notch would pass it.

    The notch's size is read off the view (how far the last one turned), as a person sees it.
    """
    view, notch = console.view(), 0.0
    while ticks.clock.now < max_time and abs(view.third - angle) > notch / 2:
        before = view.third
        console.scroll("cspace", int(np.sign(angle - view.third)))
        view = ticks.tick()
        if view.third == before:
            if not view.waiting:
                break  # refused there
            continue
        notch = abs(view.third - before)
    return view


def _cell_shown(scene: Scene3D, view: View3D, n: int) -> tuple[int, ...]:
    """Return the cell of the map's ``n`` a joint where the view shows the C-point."""
    return cell_of(scene, np.array([*view.point, view.third]), n)


def _slice_key(view: View3D) -> int:
    """Return which slice of the map the pane shows (0 for a map of two joints)."""
    return 0 if view.third is None else hash(view.cells.tobytes()) % (1 << 61)


def _follow(console: Console3D, ticks: _Ticks, aim: np.ndarray, max_time: float,
            near: float = 1e-3, *, press: bool = True) -> tuple[View3D, bool]:
    """Drag the C-point toward ``aim`` until within ``near``, stuck (3 refusals) or time up.

    Returns the view and whether it was stuck.
    """
    if press:
        console.press("cspace", console.view().point)
    console.drag("cspace", aim)
    stuck, view = 0, console.view()
    while ticks.clock.now < max_time and not view.reached:
        before = len(view.trace)
        view = ticks.tick()
        if len(view.trace) == before and not view.waiting:  # refused: the arm stays
            stuck += 1
            if stuck >= 3:
                return view, True
        if np.abs(view.point - aim).max() < near:
            break
    if press:
        console.release()
    return view, False


def jogging_operator3d(scene: Scene3D, seed: int = 0, *, max_time: float = 120.0,
                       patience: int = 10, detour: int = 30, near: float = 0.005,
                       resolution: int | None = None, trial: TrialLock | None = None
                       ) -> Console3D:
    """Simulate a person jogging the tool toward the target's tool point; see the module."""
    console, ticks = _console(scene, resolution, trial)
    clock = ticks.clock
    rng = np.random.default_rng(seed)
    keys = list(JOG_KEYS)
    directions = np.array([JOG_KEYS[k] for k in keys], dtype=float)
    live = np.ones(len(keys), dtype=bool)  # the keys not seen to move nothing
    view = console.view()
    refused, detours, stalled = 0, [], 0
    nearest = np.inf if view.target_tool is None else float(
        np.linalg.norm(view.target_tool - view.tool))
    while clock.now < max_time and not view.reached and view.target_tool is not None:
        view = ticks.tick()
        if view.waiting:
            continue  # the arm still on its way: the key waits
        order = np.argsort(-(directions @ (view.target_tool - view.tool)), kind="stable")
        ranked = order[live[order]]
        detouring = bool(detours)
        if detouring:
            key = detours.pop()
        else:  # the best way; after a refusal the next best, and so on
            key = keys[int(ranked[refused % len(ranked)])]
        before = view.tool
        console.key(key)
        view = console.view()
        if view.message == INERT_JOG and live.sum() > 1:
            live[keys.index(key)] = False  # the arm cannot move the tool that way
            detours = [k for k in detours if k != key]
            continue
        refused = refused + 1 if np.array_equal(view.tool, before) else 0
        distance = float(np.linalg.norm(view.target_tool - view.tool))
        if detouring:  # a detour goes away on purpose: from its end, nearer is counted anew
            stalled, nearest = 0, distance
        else:
            stalled = 0 if distance < nearest - 1e-4 else stalled + 1
            nearest = min(nearest, distance)
        if (refused >= patience or stalled >= 3 * patience) and not detours:
            # Back off from the best way, then go round a side of it.
            stalled = 0
            best = directions[ranked[0]]
            away = keys[int(np.argmin(np.where(live, directions @ best, np.inf)))]
            sides = [k for k, d, on in zip(keys, directions, live, strict=True)
                     if on and d @ best == 0]
            side = sides[int(rng.integers(len(sides)))] if sides else away
            detours, refused = [side] * (detour - detour // 3) + [away] * (detour // 3), 0
        if np.linalg.norm(view.target_tool - view.tool) < near:
            break  # on the target's tool point: as near as jogging comes
    return console


#: The simulated operators of a 3-D scene, by the name the bench gives them.
OPERATORS_3D = {"cspace-operator": cspace_operator3d, "jogging-operator": jogging_operator3d}
