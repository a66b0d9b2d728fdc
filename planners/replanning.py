"""Replanning on what is known: plan as if the unknown were free, move, sense, plan again.

The planner knows only what the scene's information model lets its arm sense
(`cspace_assist.core.sensing.KnownMap`). Each round it plans the shortest way on the map of
what is known blocked, the unknown taken as free (`planners.grid_optimum.shortest_path_on_map`
in the paper's metric), and follows it in motions of at most `MOTION_STEP` radians, each
certified by the computer's segment check before the arm makes it, sensing after each. It plans
again when what it sensed blocks the rest of its way, or when a motion stops at contact: the
contact is felt (tactile sensing), and the cell the motion would have entered is remembered
as blocked for planning (a thin obstacle between cell centres may block no cell of the known
map; when that cell is remembered already, the next cell of the way that is not, so that no
contact is wasted); and it keeps a cell away from what is known blocked when it can (a way
between free cell centres can cut a corner). It reports ``"no_path"`` when the known map
joins no path to the target at its resolution, without the remembered cells (those prove nothing).

It is repeated search, not D* Lite: each search is one compiled A* search over the grid
(`planners.grid_search`), at most a few milliseconds at 512 x 512, while D* Lite's saving, repairing
only the part of the search that a discovery changes, would run node by node in Python, at
about a microsecond per node and many thousands of nodes per repair; and discoveries that
block the way are few (a handful of rounds on the built-in scenes).
"""

from __future__ import annotations

import time

import numpy as np

from cspace_assist.core.collision import segment_is_free
from cspace_assist.core.cspace_map import CSpaceMap, check_resolution, default_resolution
from cspace_assist.core.scene import Scene, is_reached, target_configs
from cspace_assist.core.sensing import KnownMap, stop_at_contact
from cspace_assist.core.torus import path_length, subdivide

from .grid_optimum import grow, shortest_path_on_map
from .result import PlanResult, finish

__all__ = ["MOTION_STEP", "replan", "way_on_cells", "way_on_known"]

#: The longest motion between two sensing updates, radians (each joint).
MOTION_STEP = 0.1
#: The way ahead is tested against what was sensed at configurations this far apart, radians.
AHEAD_STEP = 0.02


def way_on_known(known: KnownMap, q: np.ndarray, targets: np.ndarray,
                 remembered: np.ndarray | None = None) -> np.ndarray | None:
    """Return the shortest way from ``q`` to the nearest target on what is known, or None.

    `way_on_cells` over the known map's state (``known.state``). None proves, at the map's
    resolution, that the known map joins no path to the target.
    """
    return way_on_cells(known.scene, known.state, q, targets, remembered)


def way_on_cells(scene: Scene, state: np.ndarray, q: np.ndarray, targets: np.ndarray,
                 remembered: np.ndarray | None = None) -> np.ndarray | None:
    """Return the shortest way from ``q`` to the nearest target over a map's cells, or None.

    The unknown is taken as free. The way keeps a cell away from what is blocked (a way
    between free cell centres can cut a corner of it) and off the ``remembered`` cells, unless
    that closes it; then it may pass next to what is blocked, and then forget the remembered
    cells (cleared in place). None proves, at the map's resolution, that the cells join no
    path to the target.

    Parameters
    ----------
    scene : Scene
        The task (its arm's joints are the map's axes).
    state : ndarray, shape (N,) * n
        ``1`` (or True) blocked, ``0`` free, ``-1`` unknown: a known map's state, an occupancy
        map, or what a person believes of one.
    q : ndarray, shape (n,)
    targets : ndarray, shape (K, n)
    remembered : ndarray of bool, shape of ``state``, optional

    Returns
    -------
    ndarray, shape (M, n) or None
        Unwrapped radians from ``q``, not certified.
    """
    belief = CSpaceMap(scene, np.asarray(state) == 1)
    blocked = belief.occupied
    extra = np.zeros_like(blocked) if remembered is None else remembered
    for cells in (grow(blocked, 1) | extra, blocked | extra):
        way = shortest_path_on_map(belief, q, targets, free=~cells)
        if way is not None:
            return way
    if extra.any():
        extra[...] = False
        return shortest_path_on_map(belief, q, targets, free=~blocked)
    return None


def replan(scene: Scene, *, resolution: int | None = None, time_limit: float = 10.0,
           max_rounds: int = 1000) -> PlanResult:
    """Plan, move, sense and plan again on the scene's task; see the module docstring.

    Parameters
    ----------
    scene : Scene
        The arm senses under ``scene.information``.
    resolution : int, optional
        Cells of the known map along each joint axis (512 for two links, 128 for three).
    time_limit : float
        Seconds before giving up with ``"timeout"``.
    max_rounds : int
        Plans made before giving up with ``"failed"``.

    Returns
    -------
    PlanResult
        The path the arm took (every motion certified); ``known`` is what it knew at the end;
        ``validity_checks`` counts the motions checked; ``details`` gives the rounds planned,
        the contacts felt and the walked length.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> from cspace_assist.core.scene import Information
    >>> result = replan(load_scene("paper-fig3").replace(information=Information("tactile")),
    ...                 resolution=64)
    >>> result.status, result.valid
    ('solved', True)
    """
    dof = scene.arm.dof
    n = check_resolution(default_resolution(dof) if resolution is None else resolution, dof)
    began = time.perf_counter()
    deadline = began + time_limit
    known = KnownMap(scene, n)
    q = scene.start.config.copy()
    walked = [q]
    known.visit(q)
    targets = target_configs(scene)
    remembered = np.zeros((n,) * dof, dtype=bool)  # cells where a motion stopped at contact
    rounds = contacts = checks = 0
    status, message = "failed", f"no way found in {max_rounds} plans"
    while rounds < max_rounds:
        if is_reached(scene, q):
            status, message = "solved", ""
            break
        if time.perf_counter() > deadline:
            status, message = "timeout", "time spent"
            break
        way = way_on_known(known, q, targets, remembered)
        if way is None:
            status, message = "no_path", "the known map joins no path to the target"
            break
        rounds += 1
        q, contact, checked = _follow(scene, known, subdivide(way, MOTION_STEP), walked,
                                      remembered)
        checks += checked
        if contact is not None:  # remember the cell just past the contact: the obstacle's
            contacts += 1
            remembered[tuple(known.cells_of(contact[None])[0])] = True
    elapsed = time.perf_counter() - began
    path = np.array(walked)
    details = {"resolution": n, "rounds": rounds, "contacts": contacts,
               "walked_length": path_length(path) if len(path) > 1 else 0.0}
    if message:
        details["message"] = message
    return finish(scene, "replan", status, path if status == "solved" else None, elapsed,
                  checks, known=known, **details)


def _follow(scene: Scene, known: KnownMap, way: np.ndarray, walked: list[np.ndarray],
            remembered: np.ndarray) -> tuple[np.ndarray, np.ndarray | None, int]:
    """Move along ``way`` (K, n) from ``way[0]``, sensing after every motion.

    Stops when the arm at a later point of the way would touch what was sensed (tested
    every `AHEAD_STEP`; the motions themselves are certified), or before a motion that
    would collide: the arm feels the contact (`KnownMap.touch`) and stays where it is, clear of
    the obstacle. Appends the configurations reached to ``walked``; returns the last, the
    point past the contact (`_past_contact`, given the ``remembered`` cells, read only) when
    it stopped before one, else None, and the motions checked.
    """
    # The way sampled every AHEAD_STEP, and where each of its points lies in the samples.
    counts = np.maximum(1, np.ceil(np.abs(np.diff(way, axis=0)).max(axis=1) / AHEAD_STEP))
    ahead, at = subdivide(way, AHEAD_STEP), np.concatenate([[0], np.cumsum(counts)]).astype(int)
    seen = len(known.pieces)
    q = way[0]
    for k in range(1, len(way)):
        if not segment_is_free(scene, q, way[k]):
            contact = stop_at_contact(scene, q, way[k])
            known.touch(contact)
            return q, _past_contact(known, q, contact, way[k:], remembered), k
        q = way[k]
        walked.append(q)
        known.visit(q)
        if len(known.pieces) > seen:  # something new: does it block the rest of the way?
            if known.collides(ahead[at[k] + 1:], since=seen):
                return q, None, k
            seen = len(known.pieces)
    return q, None, len(way) - 1


def _past_contact(known: KnownMap, q: np.ndarray, contact: np.ndarray, rest: np.ndarray,
                  remembered: np.ndarray) -> np.ndarray:
    """Return a point whose cell the next way should avoid after a contact.

    Half a cell past ``contact`` along the refused motion ``q -> rest[0]``; when that cell is
    already ``remembered`` (the way entered it again from another side), the first point of
    the rest of the way ``rest`` (K, n) in a cell not remembered yet, so that each contact
    teaches something new.
    """
    d = rest[0] - q
    past = contact + d * (0.5 * (2 * np.pi / known.resolution) / np.abs(d).max())
    cells = known.cells_of(np.concatenate([past[None], rest]))
    fresh = np.flatnonzero(~remembered[tuple(cells.T)])
    return np.concatenate([past[None], rest])[fresh[0]] if len(fresh) else past
