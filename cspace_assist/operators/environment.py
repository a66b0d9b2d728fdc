"""Edits of the environment and the sketch's offer: what the session answers, and why.

`Edit` is what an edit did; `edited_obstacles` computes the obstacles and their names after
an addition, a move or a deletion (the session refuses one that would touch the arm).
`sketch_offer` checks a sketched path and offers a certified one near it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity

from ..core.checks import check_config, check_configs
from ..core.collision import are_free
from ..core.cspace_map import CSpaceMap
from ..core.scene import Scene
from ..core.text import counted
from ..core.torus import unwrap_path

__all__ = ["PICK_RADIUS", "Edit", "Offer", "added", "deleted", "moved", "obstacle_at",
           "sketch_offer"]

#: A press within this distance of an obstacle (scene units) picks it.
PICK_RADIUS = 0.05


@dataclass(frozen=True)
class Edit:
    """What an edit of the environment did: ``accepted``, and a message for the operator."""

    accepted: bool
    message: str


@dataclass(frozen=True, eq=False)
class Offer:
    """The session's answer to a sketched path.

    Parameters
    ----------
    stroke : ndarray, shape (K, n)
        The sketch, unwrapped, from the arm's configuration.
    collisions : ndarray, shape (M, n)
        The points of the sketch where the arm would collide.
    path : ndarray, shape (P, n), or None
        A certified path from the arm to the sketch's end within the sketch's corridor, or
        None if there is none.
    message : str
    """

    stroke: np.ndarray
    collisions: np.ndarray
    path: np.ndarray | None
    message: str


#: An edit's outcome before the session checks it: the obstacles, their names, the message.
Edited = tuple[tuple, list[str], str]


def obstacle_at(scene: Scene, point: np.ndarray) -> int | None:
    """Return the index of the obstacle within `PICK_RADIUS` of a W-space point, or None.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> scene = load_scene("paper-fig3")
    >>> inside = np.array(scene.obstacles[1].representative_point().coords[0])
    >>> obstacle_at(scene, inside), obstacle_at(scene, np.array([0.0, 0.0]))
    (1, None)
    """
    here = shapely.Point(np.asarray(point, dtype=float))
    hits = [i for i, g in enumerate(scene.obstacles) if g.distance(here) < PICK_RADIUS]
    return hits[0] if hits else None


def added(obstacles: tuple, names: list[str], polygon: object) -> Edited | Edit:
    """Return the obstacles with ``polygon`` added, named ``O<next number>``, or a refusal."""
    if not isinstance(polygon, shapely.Polygon) or not polygon.is_valid or polygon.area <= 0:
        return Edit(False, "refused: a polygon needs three or more vertices and no crossings")
    number = max((int(n[1:]) for n in names if n[1:].isdigit()), default=0) + 1
    name = f"O{number}"
    return (*obstacles, polygon), [*names, name], f"{name} added"


def moved(obstacles: tuple, names: list[str], index: int, offset: np.ndarray) -> Edited:
    """Return the obstacles with obstacle ``index`` moved by ``offset`` (scene units)."""
    placed = list(obstacles)
    placed[index] = affinity.translate(placed[index], *check_config(offset, 2))
    return tuple(placed), names, f"obstacle {names[index]} moved"


def deleted(obstacles: tuple, names: list[str], index: int) -> Edited:
    """Return the obstacles without obstacle ``index``; the others keep their names."""
    kept = tuple(g for i, g in enumerate(obstacles) if i != index)
    return kept, names[:index] + names[index + 1:], f"obstacle {names[index]} deleted"


def sketch_offer(scene: Scene, cmap: CSpaceMap, q: np.ndarray, stroke: np.ndarray,
                 width: int = 12) -> Offer:
    """Check a sketched path and offer a certified one that keeps its way round obstacles.

    Parameters
    ----------
    scene : Scene
    cmap : CSpaceMap
        The scene's map.
    q : ndarray, shape (n,)
        The arm's configuration, radians.
    stroke : array_like, shape (K, n)
        Configurations drawn by the operator, radians (wrapped or not).
    width : int
        The corridor round the stroke, in cells of ``cmap``, within which the offer is the
        shortest path from ``q`` to the stroke's end, certified and repaired as the optimum
        is (`planners.grid_optimum.certified_path_on_map`).
    """
    from planners.grid_optimum import certified_path_on_map, corridor

    qs = unwrap_path(check_configs(stroke, scene.arm.dof))
    if scene.moving:  # a sketch is a path in space; the world moves in time
        return Offer(qs, qs[:0], None, "sketch: not among moving obstacles")
    blocked = ~are_free(scene, qs)
    offer, _, _ = certified_path_on_map(cmap, q, qs[-1], within=corridor(cmap, qs, width))
    where = f"collides at {counted(int(blocked.sum()), 'point')}; " if blocked.any() else ""
    note = "enter follows the offered path" if offer is not None else "no free path near it"
    return Offer(qs, qs[blocked], offer, f"sketch: {where}{note}")
