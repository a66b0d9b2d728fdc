"""The sensors of Bug1 and Bug2: what they may ask of the world, and nothing else.

A sensor answers whether short moves from where the bug is are free, and counts the questions
asked. `SceneSensor` is a scene's: a move is free only when the certified segment check would
accept it, so every move the bugs make is certified; `PointSensor` wraps any validity function
of configurations (a move is free when its end is).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np

from cspace_assist.core.collision import (
    CONTACT_MARGIN,
    certificate_arguments,
    clearance_reader,
    motion_coefficients,
    motion_reach,
    segments_are_free,
)
from cspace_assist.core.scene import Scene
from cspace_assist.core.sensing import SENSING_STEP

from .bug_walk import CLOSED, ENCLOSED, GOING, LEFT, BoundaryWalk, walk_chunk

if TYPE_CHECKING:
    from .bug_follow import Budget

__all__ = ['PointSensor', 'SceneSensor', 'Sensor']


#: A move is checked only if each end's clearance covers at least this share of it.
_MIN_REACH = 0.25


#: Rounding slack on the covering test, in units of the move.
_SLACK = 1e-9


class Sensor(Protocol):
    """What Bug1 may ask: whether short moves from where it is are free.

    ``queries`` counts the collision questions asked so far.
    """

    queries: int

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Return the first of ``candidates`` (K, 2) reachable from ``p`` freely, or -1."""
        ...

    def first_blocked(self, points: np.ndarray) -> int:
        """Return the first ``k`` whose move ``points[k] -> points[k + 1]`` is blocked, or -1."""
        ...


class PointSensor:
    """A sensor from a plain validity function of configurations (K, 2) -> bool (K,).

    A move counts as free when its end is free: the lattice step is the resolution.
    """

    def __init__(self, is_free: Callable[[np.ndarray], np.ndarray]):
        self._is_free = is_free
        self.queries = 0

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Return the first candidate that is free, or -1."""
        self.queries += len(candidates)
        free = np.flatnonzero(np.asarray(self._is_free(candidates), dtype=bool))
        return int(free[0]) if len(free) else -1

    def first_blocked(self, points: np.ndarray) -> int:
        """Return the first ``k`` with ``points[k + 1]`` not free, or -1."""
        self.queries += len(points) - 1
        blocked = np.flatnonzero(~np.asarray(self._is_free(points[1:]), dtype=bool))
        return int(blocked[0]) if len(blocked) else -1


class SceneSensor:
    """The sensor of a scene: a move is free only when the certified check would accept it.

    It reads the clearance of each configuration it is asked about (one query each, cached).
    A move ``a -> b`` is certified at once when the two end clearances cover it, by the bound of
    `cspace_assist.core.collision.segments_are_free`; when they do not but both ends are clear, the
    move gets the full certified check (one more query).
    """

    def __init__(self, scene: Scene):
        self.scene = scene
        self.queries = 0
        #: Where moves were refused (what a tactile arm feels): the first refused end of a
        #: question, kept when `SENSING_STEP` or more from the last kept (bounded by the walk).
        self.contacts: list[tuple[float, float]] = []
        self._clearance: dict[tuple[float, float], np.ndarray] = {}
        self._clearances_of = clearance_reader(scene)
        # motion_bounds of a two-link move (d1, d2): (c11 |d1|, c12 |d1| + c22 |d2|)
        (self._c11, self._c12), (_, self._c22) = motion_coefficients(scene.arm).tolist()
        self._walk_arguments = certificate_arguments(scene)
        self._walk_rule = np.array([self._c11, self._c12, self._c22, _MIN_REACH, _SLACK,
                                    CONTACT_MARGIN])

    def _read(self, keys: list[tuple[float, float]]) -> None:
        """Read and cache the clearances of the configurations not read yet."""
        missing = [k for k in dict.fromkeys(keys) if k not in self._clearance]
        if missing:
            self.queries += len(missing)
            found = self._clearances_of(np.array(missing)).tolist()
            self._clearance.update(zip(missing, found, strict=True))

    def _clearances(self, qs: np.ndarray) -> np.ndarray:
        keys = list(map(tuple, qs.tolist()))
        self._read(keys)
        return np.array([self._clearance[k] for k in keys])

    def _moves(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the masks (certified, unsure) of moves a -> b, each of shape (K,).

        A move is certified when its end clearances cover it
        (`cspace_assist.core.collision.motion_reach`). It is "unsure", and worth the full check,
        when each end's clearance covers at least a quarter of the move; a move with an end
        closer to contact than that is refused unchecked, which keeps Bug1 a fraction of a step
        off the boundary instead of grazing it.
        """
        arm = self.scene.arm
        ca, cb = self._clearances(a), self._clearances(b)
        d = b - a
        ra, rb = motion_reach(arm, ca, d), motion_reach(arm, cb, d)
        clear = (ra >= _MIN_REACH) & (rb >= _MIN_REACH)
        certified = clear & (ra + rb >= 1.0 + _SLACK)
        return certified, clear & ~certified

    def _felt(self, q: tuple[float, float]) -> None:
        if not self.contacts or max(abs(q[0] - self.contacts[-1][0]),
                                    abs(q[1] - self.contacts[-1][1])) >= SENSING_STEP:
            self.contacts.append(q)

    def first_free(self, p: np.ndarray, candidates: np.ndarray) -> int:
        """Return the first candidate reachable from ``p`` by a certified move, or -1.

        The test of `_moves` in scalar arithmetic (it runs once per boundary step), with the
        midpoint read when the ends leave a gap; the unsure moves before the first certified
        one get the full check in one batch.
        """
        c11, c12, c22 = self._c11, self._c12, self._c22
        here, points = tuple(p.tolist()), list(map(tuple, candidates.tolist()))
        self._read([here, *points])
        (px, py), cp = here, self._clearance[here]
        certified, unsure = len(points), []
        for i, (qx, qy) in enumerate(points):
            d1, d2 = abs(qx - px), abs(qy - py)
            bounds = (c11 * d1, c12 * d1 + c22 * d2)  # motion_bounds, in scalar arithmetic
            rb = _reach(self._clearance[(qx, qy)], bounds)
            if rb < _MIN_REACH:
                continue
            ra = _reach(cp, bounds)
            if ra < _MIN_REACH:
                continue
            if ra + rb < 1.0 + _SLACK:
                # The ends leave a gap: the midpoint's clearance may close it (the certified
                # check's second round), else the move gets the full check below.
                mid = ((px + qx) / 2, (py + qy) / 2)
                self._read([mid])
                cm = self._clearance[mid]
                rm = _reach(cm, bounds)
                if not (min(cm) >= CONTACT_MARGIN and ra + rm >= 0.5 + _SLACK
                        and rm + rb >= 0.5 + _SLACK):
                    unsure.append(i)
                    continue
            certified = i
            break
        if unsure:
            self.queries += len(unsure)
            ok = segments_are_free(self.scene, np.broadcast_to(p, (len(unsure), 2)),
                                   candidates[unsure])
            if ok.any():
                certified = min(certified, unsure[int(np.argmax(ok))])
        if certified > 0:
            self._felt(points[0])
        return certified if certified < len(points) else -1

    def follow_boundary(self, hit: np.ndarray, first_move: int, step: float, budget: Budget,
                        line: np.ndarray | None = None,
                        flip: float = 1.0) -> tuple[np.ndarray, int, str | None] | None:
        """Follow a boundary as `follow_boundary` does, compiled (`planners.bug_walk`).

        The same moves and the same result; None where the kernels do not check the scene
        (then `follow_boundary` walks in Python). ``first_move``: the index of the blocked
        heading among the eight moves; ``line``: Bug2's leave rule (`m_line`), None for
        none; ``flip``: -1 to walk in the mirror (``hit``, ``line`` and the result in it).
        """
        if self._walk_arguments is None:
            return None
        walk = BoundaryWalk(np.asarray(hit, dtype=float), first_move, step, flip,
                            np.empty(0) if line is None else line)
        while True:
            last = self.contacts[-1] if self.contacts else (math.nan, math.nan)
            felt, status, closing, taken, queries = walk_chunk(
                walk, budget.max_steps - budget.steps, self._walk_arguments, self._walk_rule,
                np.array(last), SENSING_STEP)
            self.queries += queries
            self.contacts.extend(map(tuple, felt.tolist()))
            stop = budget.spend(taken) if taken else None
            if status == CLOSED:
                return walk.points(), closing, None
            if status == ENCLOSED and walk.walked == 0:
                return hit[None, :], 0, "enclosed"
            if status != GOING or stop:
                ended = {ENCLOSED: "enclosed", LEFT: "left"}.get(status, stop)
                return walk.points(), walk.walked, ended

    def first_blocked(self, points: np.ndarray) -> int:
        """Return the first ``k`` whose move is not certified free, or -1."""
        certified, unsure = self._moves(points[:-1], points[1:])
        ask = np.flatnonzero(unsure)
        if len(ask):
            self.queries += len(ask)
            certified[ask] = segments_are_free(self.scene, points[:-1][ask], points[1:][ask])
        blocked = np.flatnonzero(~certified)
        if len(blocked):
            self._felt(tuple(points[blocked[0] + 1].tolist()))
            return int(blocked[0])
        return -1


def _reach(clearances: list[float], bounds: tuple[float, float]) -> float:
    """Scalar `cspace_assist.core.collision.motion_reach` of one configuration for one move."""
    half = CONTACT_MARGIN / 2
    (c1, c2), (m1, m2) = clearances, bounds
    r1 = (c1 - half) / m1 if m1 > 0 else (math.inf if c1 >= half else -math.inf)
    r2 = (c2 - half) / m2 if m2 > 0 else (math.inf if c2 >= half else -math.inf)
    return r1 if r1 < r2 else r2
