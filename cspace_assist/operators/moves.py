"""What one update of the arm did (`Move`), when a move takes place in time, and its check.

With a top speed (a study's step rule, or among moving obstacles) a move takes its length
over the speed: `move_times` says when it starts and ends, and a request while the
recording runs more than `MAX_LEAD_S` ahead of the clock waits for the arm (`waits`). A move
is accepted only if `certified` (among moving obstacles over its times, the arm at rest
before it); the assist's `slide` looks for the certified part of a refused one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.collision import segment_is_free, segments_are_free
from ..core.scene import Scene
from ..core.spacetime import first_contact

__all__ = ["MAX_LEAD_S", "Move", "certified", "move_times", "slide", "waits"]

#: How far (seconds) the recording of a session with a top speed may run ahead of its clock:
#: the arm still on its way to the last sample. A request beyond it waits for the arm.
MAX_LEAD_S = 0.25


@dataclass(frozen=True)
class Move:
    """What one update did.

    Parameters
    ----------
    accepted : bool
        Whether the arm moved.
    config : ndarray, shape (n,)
        The configuration after the update (unwrapped, radians).
    message : str
        Why a request was refused ("would collide", "out of reach: ..."), or "".
    slid : bool
        Whether the assist replaced a refused step by a slide along the obstacle.
    waited : bool
        Whether the request waits for the arm, still on its way to its last sample (a
        session with a top speed): not refused, to be asked again.
    """

    accepted: bool
    config: np.ndarray
    message: str = ""
    slid: bool = False
    waited: bool = False


def move_times(a: np.ndarray, b: np.ndarray, now: float, last: float,
               speed: float | None) -> tuple[float, float]:
    """Return when the motion from ``a`` to ``b`` (n,), requested at ``now``, starts and ends.

    Seconds. ``last`` is the recording's last time. Without a top speed (``speed`` None):
    from the last sample to now (the arm moved since). With one (rad/s in the paper's
    metric): it starts now, or when the arm arrives from the last move, and takes its length
    over the speed, and some time however short.

    Examples
    --------
    >>> move_times(np.zeros(2), np.array([0.2, 0.2]), now=1.0, last=1.5, speed=0.4)
    (1.5, 2.5)
    """
    if speed is None:
        return last, max(now, last)
    start = max(now, last)
    end = start + float(np.abs(b - a).sum()) / speed
    return start, max(end, math.nextafter(start, math.inf))


def waits(paused: bool, speed: float | None, last: float, now: float) -> str | None:
    """Return why a move requested at ``now`` cannot start, or None if it can.

    "" while the arm is still on its way (the recording's ``last`` time more than
    `MAX_LEAD_S` ahead of the clock, with a top ``speed``: the request waits, said nowhere);
    a message while the world is ``paused``.

    Examples
    --------
    >>> waits(False, 0.4, last=2.0, now=1.0), waits(False, None, last=2.0, now=1.0)
    ('', None)
    """
    if paused:
        return "the world is paused: space lets it run on (a move takes time)"
    if speed is not None and last > now + MAX_LEAD_S:
        return ""
    return None


def certified(scene: Scene, a: np.ndarray, b: np.ndarray, now: float, last: float,
              speed: float | None) -> bool:
    """Return whether the motion from ``a`` to ``b`` (n,), requested at ``now``, is certified.

    Static scenes: along the whole segment (`segment_is_free`). Among moving obstacles over
    its times (`move_times`; ``last`` the recording's last time, ``speed`` the top speed),
    the arm at rest before it starts.
    """
    if not scene.moving:
        return segment_is_free(scene, a, b)
    start, end = move_times(a, b, now, last, speed)
    if start > last and first_contact(scene, a, a, last, start) is not None:
        return False
    return segment_is_free(scene, a, b, start, end)


def slide(scene: Scene, q: np.ndarray, d: np.ndarray,
          is_certified: Callable[[np.ndarray, np.ndarray], bool]) -> np.ndarray | None:
    """Return the certified move from ``q`` that goes furthest along ``d``, or None.

    The candidates: half, a quarter and an eighth of ``d``, and its component along each
    joint, whole or in those parts; static scenes check them in one batch, moving ones by
    ``is_certified(q, q + move)``.
    """
    fractions = (0.5, 0.25, 0.125)
    options = [d * f for f in fractions]
    for axis in range(len(d)):
        along = np.zeros(len(d))
        along[axis] = d[axis]
        options += [along * f for f in (1.0, *fractions)]
    options = np.array([o for o in options if np.dot(o, d) > 0])
    if not len(options):
        return None
    if scene.moving:
        free = np.array([is_certified(q, q + o) for o in options], dtype=bool)
    else:
        free = segments_are_free(scene, np.broadcast_to(q, options.shape), q + options)
    if not free.any():
        return None
    progress = np.where(free, options @ d, -np.inf)
    return options[int(np.argmax(progress))]
