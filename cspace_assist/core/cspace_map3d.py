"""The C-space map of a 3-D scene's steered joints, by the cell-centre rule.

A cell is occupied exactly when the arm at its centre touches an obstacle or itself
(`Collider.is_free`), the held joints at the scene's angles. A continuous joint's axis is a
circle cut into N cells from 0 (centres ``(k + 1/2) 2 pi / N``, as the planar maps'); a
limited joint's axis spans its limits and does not wrap. Two or three steered joints, at most
`MAX_CELLS_3D` cells in all.

Examples
--------
>>> from importlib import resources
>>> scene = read_scene3d(resources.files("cspace_assist") / "scenes3d" / "paper-fig3-3d.json")
>>> occupied = compute_cspace3d(scene, 16)
>>> occupied.shape, bool(occupied.any()), bool(occupied.all())
((16, 16), True, False)
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .collision3d import Collider
from .errors import InputError
from .scene import REACH_TOLERANCE
from .scene3d import Scene3D, read_scene3d

__all__ = ["MAX_CELLS_3D", "axis_centres", "axis_spans", "cell_of", "compute_cspace3d",
           "is_reached3d",
           "read_scene3d", "short_change"]

#: The most cells of a 3-D scene's map (128^3 for three steered joints).
MAX_CELLS_3D = 128 ** 3
#: Cell centres checked in one call of the compiled kernels.
MAP_CHUNK = 2048


def axis_spans(scene: Scene3D) -> list[tuple[float, float]]:
    """Return each steered joint's axis, radians: 0 to 2 pi for a circle, or its limits."""
    return [(0.0, 2 * np.pi) if limits is None else limits for limits in scene.limits]


def axis_centres(scene: Scene3D, resolution: int) -> list[np.ndarray]:
    """Return each steered joint's cell centres, (N,) radians, over its axis (`axis_spans`)."""
    return [low + (np.arange(resolution) + 0.5) * (high - low) / resolution
            for low, high in axis_spans(scene)]


def short_change(a: np.ndarray, b: np.ndarray, limits: tuple) -> np.ndarray:
    """Return the change from ``a`` to ``b`` (m,): the short way round a circle, straight else.

    ``limits``: each joint's (`Scene3D.limits`: None for a continuous joint).

    Examples
    --------
    >>> short_change(np.array([3.0, 3.0]), np.array([-3.0, -3.0]), (None, (-4.0, 4.0)))
    array([ 0.28318531, -6.        ])
    """
    d = np.asarray(b, dtype=float) - a
    wraps = np.array([span is None for span in limits])
    d[wraps] = (d[wraps] + np.pi) % (2 * np.pi) - np.pi
    return d


def is_reached3d(scene: Scene3D, q: np.ndarray) -> bool:
    """Return whether ``q`` (m,) reaches the scene's target: within `REACH_TOLERANCE`.

    Radians in the paper's metric, the short way round a continuous joint; never without
    the target's angles.
    """
    return scene.target is not None and float(
        np.abs(short_change(q, scene.target, scene.limits)).sum()) <= REACH_TOLERANCE



def cell_of(scene: Scene3D, q: np.ndarray, resolution: int) -> tuple[int, ...]:
    """Return the cell holding the steered joints' angles ``q`` (m,): a circle's taken round.

    Examples
    --------
    >>> scene = read_scene3d("ur5-shelf")  # two joints limited to +-2 pi
    >>> cell_of(scene, np.array([0.0, -7.0]), 8)
    (4, 0)
    """
    cell = []
    for (low, high), angle, span in zip(axis_spans(scene), q, scene.limits, strict=True):
        x = (angle - low) % (2 * np.pi) if span is None else angle - low
        cell.append(int(min(max(np.floor(x / (high - low) * resolution), 0), resolution - 1)))
    return tuple(cell)


def compute_cspace3d(scene: Scene3D, resolution: int,
                     collider: Collider | None = None) -> np.ndarray:
    """Return the occupancy of the steered joints' cells, (N,) * m bool, [cell of joint 1, ...].

    Raises
    ------
    InputError
        If the scene steers other than two or three joints, or the map would have more than
        `MAX_CELLS_3D` cells.
    """
    if scene.dof not in (2, 3):
        raise InputError(f"{scene.name}: the map is made for two or three steered joints, "
                         f"not {scene.dof}")
    if not (isinstance(resolution, int) and resolution >= 2
            and resolution ** scene.dof <= MAX_CELLS_3D):
        raise InputError(f"resolution must be a whole number from 2 with at most "
                         f"{MAX_CELLS_3D} cells in all, got {resolution!r}")
    collider = collider or Collider(scene)
    grids = np.meshgrid(*axis_centres(scene, resolution), indexing="ij")
    centres = np.stack([g.ravel() for g in grids], axis=1)
    chunks = [centres[k:k + MAP_CHUNK] for k in range(0, len(centres), MAP_CHUNK)]
    if collider.compiled_only:  # the kernels release the GIL: a thread per core
        with ThreadPoolExecutor(min(len(chunks), os.cpu_count() or 1)) as pool:
            free = list(pool.map(collider.free_many, chunks))
    else:  # FCL's objects are moved for each configuration: one thread
        free = [collider.free_many(chunk) for chunk in chunks]
    return ~np.concatenate(free).reshape((resolution,) * scene.dof)
