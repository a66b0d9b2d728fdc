"""The operator's environment: the scene as edited, its maps, its target, and the sketch's offer.

`SessionEnvironment` is the part of an `OperatorSession` that keeps the world the arm moves
in: the scene with the obstacles as edited so far (named ``O1``, ``O2``, ... as they came),
the C-space map of it and what the operator knows of it (`maps.SessionMaps`), the target and
"reached", edits (refused when the obstacle would touch the arm), the sketch's offer and
"plan from here". The session, its subclass, keeps the arm's motion and its rules.

`Edit` is what an edit did; `added`, `moved` and `deleted` compute the obstacles and their
names after an edit, and `sketch_offer` checks a sketched path and offers a certified one
near it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely import affinity

from ..core.checks import check_config, check_configs
from ..core.collision import are_free, is_free
from ..core.cspace_map import CSpaceMap
from ..core.scene import Pose, Scene, is_reached
from ..core.sensing import KnownMap
from ..core.text import counted
from ..core.torus import unwrap_path
from .maps import SessionMaps
from .tip_control import target_pose

__all__ = ["PICK_RADIUS", "Edit", "Offer", "SessionEnvironment", "added", "deleted", "moved",
           "obstacle_at", "sketch_offer"]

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


class SessionEnvironment:
    """The world of an operator's session: the scene as edited, its maps and its target.

    The base of `cspace_assist.operators.session.OperatorSession`, which supplies the arm's
    configuration (``config``, radians) and the world's time (``elapsed``, seconds).

    Parameters
    ----------
    scene : Scene
    resolution : int, optional
        Cells per axis of the C-space map (`cmap`); the arm's default when omitted.
    """

    config: np.ndarray
    elapsed: float

    def __init__(self, scene: Scene, resolution: int | None = None):
        self._scene = scene
        self._maps = SessionMaps(resolution)
        self.obstacle_names = [f"O{k + 1}" for k in range(len(scene.obstacles))]

    @property
    def scene(self) -> Scene:
        """Return the scene: the arm, the obstacles as edited so far, the start and target."""
        return self._scene

    @scene.setter
    def scene(self, scene: Scene) -> None:
        if (scene.obstacles, scene.arm, scene.motions) != (
                self._scene.obstacles, self._scene.arm, self._scene.motions):
            self._maps.obstacles_changed()
        self._scene = scene

    @property
    def resolution(self) -> int | None:
        """Return the cells per axis of `cmap` (None: the arm's default)."""
        return self._maps.resolution

    @resolution.setter
    def resolution(self, resolution: int | None) -> None:
        if resolution != self._maps.resolution:
            self._maps.resolution = resolution
            self._maps.obstacles_changed()

    @property
    def cmap(self) -> CSpaceMap:
        """Return the C-space map of the scene (computed once per change of the obstacles).

        Among moving obstacles: the map of where they are now (`world`): the fixed obstacles'
        cells kept, the moving ones' computed afresh
        (`cspace_assist.core.moving_map.MovingMap`).
        """
        return self._maps.cmap(self._scene, self.elapsed)

    def _sense_afresh(self) -> None:
        """Forget what was sensed; sense at the arm's configuration from the next `known`."""
        self._maps.forget(self.config)

    @property
    def known(self) -> KnownMap:
        """Return what the operator knows of C-space under the scene's information model.

        A `cspace_assist.core.sensing.KnownMap`, brought up to date when read
        (`SessionMaps.known`).
        """
        return self._maps.known(self.scene, self.elapsed)

    @property
    def world(self) -> Scene:
        """Return the scene as it is now: the obstacles where they are at the world's time."""
        return self._scene.at(self.elapsed) if self._scene.moving else self._scene

    @property
    def reached(self) -> bool:
        """Return whether the arm reaches the task (`cspace_assist.core.scene.is_reached`).

        Within `cspace_assist.core.scene.REACH_TOLERANCE` of any target configuration: a
        target given as (x, y) counts as reached with either elbow.
        """
        return is_reached(self.scene, self.config)

    def set_target(self, q: np.ndarray) -> None:
        """Make configuration ``q`` (shape (n,)) the target."""
        self.scene = self.scene.replace(target=Pose.at(check_config(q, self.scene.arm.dof)))

    def set_target_xy(self, xy: np.ndarray, elbow: str | None = None,
                      phi: float | None = None) -> None:
        """Make the endpoint position ``xy`` the target (`tip_control.target_pose`).

        With the preferred ``elbow`` (the arm's present one by default) unless only the other
        is free; ``phi`` the tip's orientation for three links or more. Either elbow counts as
        reaching it. Raises `OutOfReachError` out of reach and `InputError` where the arm
        collides with either elbow (the target left as it was).
        """
        pose = target_pose(self.world, self.config, check_config(xy, 2), elbow, phi)
        self.scene = self.scene.replace(target=pose)

    # -- edits ------------------------------------------------------------------------------

    def _edit(self, obstacles: tuple, names: list[str], message: str) -> Edit:
        """Replace the obstacles unless one would touch the arm where it is now."""
        if self.scene.moving:
            return Edit(False, "refused: the obstacles move; change them in the scene file")
        scene = self.scene.replace(obstacles=tuple(obstacles))
        if not is_free(scene, self.config):
            return Edit(False, "refused: the obstacle would hit the arm")
        self.scene = scene
        self.obstacle_names = names
        self._sense_afresh()  # the world changed: what was sensed may no longer hold
        return Edit(True, message)

    def add_obstacle(self, polygon: object) -> Edit:
        """Add a polygon as an obstacle named ``O<next number>``; refused on the arm."""
        edited = added(self.scene.obstacles, self.obstacle_names, polygon)
        return edited if isinstance(edited, Edit) else self._edit(*edited)

    def move_obstacle(self, index: int, offset: np.ndarray) -> Edit:
        """Move obstacle ``index`` by ``offset`` (scene units); refused onto the arm."""
        return self._edit(*moved(self.scene.obstacles, self.obstacle_names, index, offset))

    def delete_obstacle(self, index: int) -> Edit:
        """Remove obstacle ``index``; the others keep their names."""
        return self._edit(*deleted(self.scene.obstacles, self.obstacle_names, index))

    # -- assistance -------------------------------------------------------------------------

    def sketch_offer(self, stroke: np.ndarray, width: int = 12) -> Offer:
        """Check a sketched path and offer a certified one near it (`environment.sketch_offer`).

        ``stroke`` (K, n) radians; ``width`` the corridor round it, in cells of `cmap`.
        """
        return sketch_offer(self.scene, self.cmap, self.config, stroke, width)

    def plan_from_here(self, name: str, **options: object) -> object:
        """Run planner ``name`` from the arm's configuration to the target; see `planners.plan`.

        The session's map resolution is used by the planners that take one, unless given.
        """
        from planners import PLANNERS, plan

        record = PLANNERS.get(name)
        if record is not None and "resolution" in record.options:
            options.setdefault("resolution", self.cmap.resolution)
        return plan(self.scene.starting_at(self.config), name, **options)
