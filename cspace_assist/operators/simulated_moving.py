"""The simulated participant among moving obstacles, watching the maze change.

See `cspace_assist.operators.simulated` for the model; `moving_operator` runs it.
"""

from __future__ import annotations

import numpy as np

from ..core.cspace_map import cell_centres
from ..core.scene import Scene
from ..core.torus import short_difference
from .console import Console, TrialLock
from .hand import Hand, Pointer, cells_at, new_console, next_update, point_at, step_rule_params
from .simulated import CSPACE_DEFAULTS
from .view import CSpacePane

__all__ = ["MOVING_DEFAULTS", "moving_operator"]

#: Parameters of the C-space operator among moving obstacles: those of `CSPACE_DEFAULTS` at
#: the arm's top speed (0.02 rad an update at 20 updates a second: 0.4 rad/s), how many
#: updates pass between two looks at the maze, and the map's resolution.
MOVING_DEFAULTS = {**CSPACE_DEFAULTS, "speed": 0.4, "step": 0.02, "look_every": 2,
                   "resolution": 256}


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
    p = step_rule_params(MOVING_DEFAULTS, params, trial)
    rng = np.random.default_rng(seed)
    console = new_console(scene, trial, step=p["step"], mode="cspace",
                       resolution=int(p["resolution"]))
    console.shade = shade
    hand = Hand(console, scene, p)
    targets = hand.seen().targets
    dt = 1.0 / p["rate"]
    pointer: Pointer | None = None
    updates = 0
    while hand.going() and next_update(console, dt, p["max_time"]):
        if not hand.going():
            break
        if updates % int(p["look_every"]) == 0 or pointer is None or pointer.at_end:
            way = _way_in_sight(hand.seen().cspace, hand.q, targets)
            pointer = None if way is None else Pointer(way, rng, p)
        updates += 1
        if pointer is None:  # no way in sight: wait where the arm is
            hand.let_go()
            continue
        point_at(hand, pointer.advance(dt), p["step"])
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
    here = cells_at(q, n)
    source = int(np.ravel_multi_index(tuple(here), free.shape))
    sinks = np.ravel_multi_index(tuple(cells_at(targets, n).T), free.shape).astype(np.int64)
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
