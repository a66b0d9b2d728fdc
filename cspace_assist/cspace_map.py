"""The C-space occupancy map of the torus, computed exactly from the obstacles' edges.

Cell ``(i, j)`` of an ``N x N`` map is the configuration at its centre,
``theta = ((i + 1/2) h, (j + 1/2) h)`` with ``h = 2 pi / N``; it is occupied exactly when the arm
there touches an obstacle, so the map agrees with `cspace_assist.collision.is_free` at every
centre.

Method (the paper's section 3.2, after Lozano-Perez: one link at a time). Link 1 depends on
``theta1`` alone: the directions from the shoulder in which a segment of length ``l1`` meets an
obstacle are a union of angular intervals, one per obstacle edge. For each free ``theta1`` the
elbow ``J2`` lies outside every obstacle, so link 2 (length ``l2`` from ``J2``) meets an obstacle
exactly when it meets one of its edges; each edge blocks the absolute directions towards the
part of it within ``l2`` of ``J2``, an interval narrower than pi. Thick links (capsules of radius
``r``) meet a polygon exactly when their centre segment meets the polygon grown by ``r``, whose
boundary lies on the edges offset outwards by ``r`` and on discs of radius ``r`` round the
vertices; a disc blocks the directions within ``arcsin(r / d)`` of its centre (fewer when it is
only partly within reach). The intervals of all edges for all rows are computed as arrays,
turned into runs of cells, merged where they overlap, and written by run lengths.

Bounds: edges and discs out of the arm's reach are dropped first, and link 2's intervals are
computed in blocks of rows of at most `_BLOCK_ENTRIES` (row, edge) pairs, so memory stays near
``N * N`` bytes for any number of edges; `check_resolution` refuses a map that would not fit
in memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .checks import check_config, check_configs
from .errors import InputError
from .scene import Scene
from .torus import TWO_PI, wrap

__all__ = ["MAX_RESOLUTION", "CSpaceMap", "cell_centres", "check_resolution", "compute_cspace",
           "label_on_torus"]

#: The finest map computed, cells per axis.
MAX_RESOLUTION = 16384
#: Bytes a map of N x N cells takes per cell with its components and distances (measured:
#: the bool map, two int64 label maps, the wrapped padding of the distance transform).
_BYTES_PER_CELL = 48
#: Most (row, edge) pairs whose intervals are computed at once (about 16 arrays of float64).
_BLOCK_ENTRIES = 2**20

_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = ndimage.generate_binary_structure(2, 2)


def _available_memory() -> int | None:
    """Return the bytes of memory available now, or None where it cannot be read."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def check_resolution(resolution: object) -> int:
    """Return ``resolution`` as an int if a map of that many cells per axis can be made.

    Raises
    ------
    InputError
        If it is not an integer in ``[4, MAX_RESOLUTION]``, or the map would not fit in the
        memory available (the message gives the estimate).
    """
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or not (
            4 <= resolution <= MAX_RESOLUTION):
        raise InputError(f"resolution must be an integer from 4 to {MAX_RESOLUTION}, got "
                         f"{resolution!r}")
    n = int(resolution)
    need = _BYTES_PER_CELL * n * n
    available = _available_memory()
    if available is not None and need > available // 2:
        raise InputError(f"resolution {n}: the map needs about {need / 2**30:.1f} GiB and "
                         f"{available / 2**30:.1f} GiB of memory is available; use a smaller "
                         "resolution")
    return n


def cell_centres(resolution: int) -> np.ndarray:
    """Return the angles of the cell centres ``(k + 1/2) 2pi / N``, shape (N,), radians."""
    return (np.arange(resolution) + 0.5) * (TWO_PI / resolution)


@dataclass(frozen=True, eq=False)
class CSpaceMap:
    """An occupancy map of the C-space torus.

    Parameters
    ----------
    scene : Scene
        The scene the map was computed for.
    occupied : ndarray of bool, shape (N, N)
        ``occupied[i, j]`` is True when the configuration at the centre of cell ``(i, j)``
        collides; ``i`` indexes ``theta1`` and ``j`` indexes ``theta2``.
    """

    scene: Scene
    occupied: np.ndarray

    @property
    def resolution(self) -> int:
        """Return the number ``N`` of cells along each axis."""
        return self.occupied.shape[0]

    @property
    def cell_size(self) -> float:
        """Return the side ``2pi / N`` of a cell, in radians."""
        return TWO_PI / self.resolution

    def cell_of(self, q: np.ndarray) -> tuple[int, int]:
        """Return the indices ``(i, j)`` of the cell that contains configuration ``q``."""
        i, j = self.cells_of(check_config(q))[0]
        return int(i), int(j)

    def cells_of(self, qs: np.ndarray) -> np.ndarray:
        """Return the cell indices, shape (K, 2) int, of configurations ``qs`` (K, 2), radians."""
        qs = check_configs(qs)
        return np.floor(wrap(qs) / self.cell_size).astype(int) % self.resolution

    @cached_property
    def free_labels(self) -> np.ndarray:
        """Return the free components, shape (N, N) int: 0 on obstacles, else ``1..K``.

        Free cells are connected to their four side neighbours, across the wrapped edges too.
        """
        return label_on_torus(~self.occupied, connectivity=4)

    @cached_property
    def obstacle_labels(self) -> np.ndarray:
        """Return the virtual obstacles, shape (N, N) int: 0 on free cells, else ``1..K``.

        Occupied cells are connected to all eight neighbours (the dual of the free cells' four),
        across the wrapped edges too, so obstacles touching at a corner are one obstacle.
        """
        return label_on_torus(self.occupied, connectivity=8)

    @property
    def free_component_count(self) -> int:
        """Return the number of connected components of free space on the torus."""
        return int(self.free_labels.max(initial=0))

    @property
    def virtual_obstacle_count(self) -> int:
        """Return the number of virtual obstacles: connected occupied regions on the torus."""
        return int(self.obstacle_labels.max(initial=0))

    def free_distance(self) -> np.ndarray:
        """Return each cell's distance to the nearest occupied cell, shape (N, N), in cells.

        Euclidean distance between cell centres on the torus; 0 on occupied cells, ``inf``
        everywhere when nothing is occupied.
        """
        if not self.occupied.any():
            return np.full(self.occupied.shape, np.inf)
        # Pad by wrapping, far enough that no nearer obstacle can hide beyond the padding.
        pad = self.resolution // 2
        padded = np.pad(~self.occupied, pad, mode="wrap")
        return ndimage.distance_transform_edt(padded)[pad:-pad, pad:-pad]

    def free_components_of(self, q: np.ndarray) -> set[int]:
        """Return the labels of the free components that configuration ``q`` lies in.

        Normally one label: that of ``q``'s cell. A free configuration whose cell centre is
        occupied (it lies within a cell of an obstacle) takes the labels of the free cells among
        its eight neighbours; the set is empty if all of them are occupied.
        """
        i, j = self.cell_of(q)
        n = self.resolution
        label = self.free_labels[i, j]
        if label:
            return {int(label)}
        rows = (i + np.arange(-1, 2)) % n
        cols = (j + np.arange(-1, 2)) % n
        near = self.free_labels[np.ix_(rows, cols)]
        return {int(x) for x in near[near > 0]}

    def connects(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Return whether configurations ``a`` and ``b`` lie in one free component."""
        return bool(self.free_components_of(a) & self.free_components_of(b))

    @property
    def path_exists(self) -> bool:
        """Return whether the scene's start and target share a free component."""
        return self.connects(self.scene.start.config, self.scene.target.config)


def label_on_torus(mask: np.ndarray, connectivity: int = 4) -> np.ndarray:
    """Label the connected components of a boolean map with its opposite edges glued.

    Parameters
    ----------
    mask : ndarray of bool, shape (N, M)
    connectivity : {4, 8}
        Cells join their side neighbours (4) or their side and corner neighbours (8).

    Returns
    -------
    ndarray of int, shape (N, M)
        0 outside ``mask``; components numbered ``1..K`` in order of first appearance.
    """
    if connectivity not in (4, 8):
        raise InputError(f"connectivity must be 4 or 8, got {connectivity!r}")
    structure = _FOUR if connectivity == 4 else _EIGHT
    labels, count = ndimage.label(mask, structure=structure)
    if count == 0:
        return labels
    shifts = (0,) if connectivity == 4 else (-1, 0, 1)
    pairs = []
    for shift in shifts:
        pairs.append((labels[0], np.roll(labels[-1], shift)))
        pairs.append((labels[:, 0], np.roll(labels[:, -1], shift)))
    a = np.concatenate([p[0] for p in pairs])
    b = np.concatenate([p[1] for p in pairs])
    keep = (a > 0) & (b > 0)
    graph = coo_matrix((np.ones(keep.sum()), (a[keep], b[keep])), shape=(count + 1, count + 1))
    _, merged = connected_components(graph, directed=False)
    # Renumber so labels run 1..K in order of first appearance, with 0 kept for the background.
    roots = merged[1:]
    _, first, inverse = np.unique(roots, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=int)
    rank[np.argsort(first)] = np.arange(1, len(first) + 1)
    lookup = np.concatenate([[0], rank[inverse]])
    return lookup[labels]


@dataclass(frozen=True)
class _Primitives:
    """Obstacle boundary pieces that a link's centre segment must not meet.

    ``starts``/``ends``: (E, 2) segment end points; ``centres``: (V, 2) disc centres with radius
    ``radius`` (none for thin links).
    """

    starts: np.ndarray
    ends: np.ndarray
    centres: np.ndarray
    radius: float


def _primitives(scene: Scene) -> _Primitives:
    """Return the edges (offset outwards for thick links) and vertex discs of all obstacles."""
    radius = scene.arm.link_radius
    polygons = [
        shapely.orient_polygons(p, exterior_cw=False)
        for g in scene.obstacles
        for p in shapely.get_parts(g)
    ]
    rings = [r for p in polygons for r in (p.exterior, *p.interiors)]
    if not rings:
        empty = np.empty((0, 2))
        return _Primitives(empty, empty, empty, radius)
    coords = [np.asarray(r.coords) for r in rings]
    starts = np.concatenate([c[:-1] for c in coords])
    ends = np.concatenate([c[1:] for c in coords])
    edge = ends - starts
    length = np.hypot(edge[:, 0], edge[:, 1])
    keep = length > 1e-12
    starts, ends, edge, length = starts[keep], ends[keep], edge[keep], length[keep]
    if radius > 0:
        # Material lies left of each oriented edge, so the outward normal points right.
        normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / length[:, None]
        centres = starts
        starts, ends = starts + radius * normal, ends + radius * normal
    else:
        centres = np.empty((0, 2))
    # Pieces farther from the base than the arm reaches cannot meet it: drop them.
    reach = scene.arm.l1 + scene.arm.l2
    edge = ends - starts
    u = np.clip(-(starts * edge).sum(axis=1) / np.maximum((edge * edge).sum(axis=1), 1e-300),
                0.0, 1.0)
    near = np.hypot(*(starts + u[:, None] * edge).T) <= reach
    centres = centres[np.hypot(*centres.T) - radius <= reach] if len(centres) else centres
    return _Primitives(starts[near], ends[near], centres, radius)


def _edge_intervals(
    origin: np.ndarray, length: float, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directions in which a segment from ``origin`` meets each edge within its reach.

    Parameters
    ----------
    origin : ndarray, shape (R, 2)
        Where the segment starts (one per row), outside every edge.
    length : float
        The segment's length.
    starts, ends : ndarray, shape (E, 2)

    Returns
    -------
    rows, mid, half : ndarray, shape (K,)
        One entry per (row, edge) pair that can touch: the row, and the blocked interval as its
        middle direction and half width (radians).
    """
    e = ends - starts
    ee = e[:, 0] ** 2 + e[:, 1] ** 2
    wx = starts[None, :, 0] - origin[:, None, 0]
    wy = starts[None, :, 1] - origin[:, None, 1]
    we = wx * e[:, 0] + wy * e[:, 1]
    disc = we**2 - ee * (wx**2 + wy**2 - length**2)
    # The edge's points within reach are A + u (B - A) for u in [u_lo, u_hi] of [0, 1].
    root = np.sqrt(np.maximum(disc, 0.0))
    u_lo = np.maximum((-we - root) / ee, 0.0)
    u_hi = np.minimum((-we + root) / ee, 1.0)
    rows, cols = np.nonzero((disc >= 0) & (u_lo <= u_hi))
    ex, ey = e[cols, 0], e[cols, 1]
    wx, wy, u_lo, u_hi = wx[rows, cols], wy[rows, cols], u_lo[rows, cols], u_hi[rows, cols]
    lo_x, lo_y = wx + u_lo * ex, wy + u_lo * ey
    hi_x, hi_y = wx + u_hi * ex, wy + u_hi * ey
    cross = lo_x * hi_y - lo_y * hi_x
    half = 0.5 * np.arctan2(np.abs(cross), lo_x * hi_x + lo_y * hi_y)
    mid = np.arctan2(lo_y, lo_x) + np.copysign(half, cross)
    return rows, mid, half


def _disc_intervals(
    origin: np.ndarray, length: float, centres: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directions in which a segment from ``origin`` meets each disc; as `_edge_intervals`.

    With ``d`` the distance to a centre and ``s = sqrt(d^2 - r^2)`` the tangent length, the
    segment meets the disc when its direction is within ``a`` of the centre's, where
    ``cos a = (L'^2 + s^2) / (2 L' d)`` and ``L' = min(length, s)``; none when ``length < d - r``.
    """
    wx = centres[None, :, 0] - origin[:, None, 0]
    wy = centres[None, :, 1] - origin[:, None, 1]
    d2 = wx**2 + wy**2
    rows, cols = np.nonzero(np.sqrt(d2) - radius <= length)
    wx, wy, d2 = wx[rows, cols], wy[rows, cols], d2[rows, cols]
    s2 = d2 - radius**2
    reach = np.minimum(length, np.sqrt(s2))
    cos_a = (reach**2 + s2) / (2 * reach * np.sqrt(d2))
    return rows, np.arctan2(wy, wx), np.arccos(np.minimum(cos_a, 1.0))


def _intervals(
    prims: _Primitives, origin: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(rows, mid, half)`` for all primitives seen from each ``origin`` row."""
    parts = [_edge_intervals(origin, length, prims.starts, prims.ends)]
    if len(prims.centres):
        parts.append(_disc_intervals(origin, length, prims.centres, prims.radius))
    return tuple(np.concatenate(x) for x in zip(*parts, strict=True))


def _rasterise(
    rows: np.ndarray, lo: np.ndarray, hi: np.ndarray, n_rows: int, n: int
) -> np.ndarray:
    """Mark, in an (n_rows, n) grid, the cells whose centre lies in ``[lo, hi]`` of its row.

    ``rows``, ``lo`` and ``hi`` have one entry per interval; angles in radians, any winding;
    each interval is narrower than 2pi. The intervals become runs of cells in the flattened
    grid, are merged where they overlap, and the grid is filled by run lengths.
    """
    h = TWO_PI / n
    k_lo = np.ceil(lo / h - 0.5).astype(np.int64)
    count = np.floor(hi / h - 0.5).astype(np.int64) - k_lo + 1
    keep = count > 0
    if not keep.any():
        return np.zeros((n_rows, n), dtype=bool)
    rows, k_lo, count = rows[keep], k_lo[keep] % n, count[keep]
    k_end = k_lo + count
    wraps = k_end > n  # split [k_lo, k_end) into [k_lo, n) and [0, k_end - n)
    base = rows * n
    starts = np.concatenate([base + k_lo, base[wraps]])
    ends = np.concatenate([base + np.minimum(k_end, n), base[wraps] + k_end[wraps] - n])
    order = np.argsort(starts, kind="stable")
    starts, ends = starts[order], ends[order]
    first = np.ones(len(starts), dtype=bool)
    first[1:] = starts[1:] > np.maximum.accumulate(ends)[:-1]
    run_starts = starts[first]
    run_ends = np.maximum.reduceat(ends, np.flatnonzero(first))
    edges = np.empty(2 * len(run_starts) + 2, dtype=np.int64)
    edges[0], edges[-1] = 0, n_rows * n
    edges[1:-1:2], edges[2:-1:2] = run_starts, run_ends
    values = np.zeros(len(edges) - 1, dtype=bool)
    values[1::2] = True
    return np.repeat(values, np.diff(edges)).reshape(n_rows, n)


def compute_cspace(scene: Scene, resolution: int = 512) -> CSpaceMap:
    """Compute the exact occupancy map of the scene's C-space.

    Parameters
    ----------
    scene : Scene
    resolution : int
        ``N``, the number of cells along each joint axis (see `check_resolution`).

    Returns
    -------
    CSpaceMap
        ``occupied`` of shape (N, N), indexed ``[theta1 cell, theta2 cell]``.
    """
    n = check_resolution(resolution)
    arm = scene.arm
    occupied = np.ones((n, n), dtype=bool)
    base = np.zeros((1, 2))
    if scene.obstacles and shapely.dwithin(shapely.Point(0, 0), scene.obstacle_union,
                                           arm.link_radius):
        return CSpaceMap(scene, occupied)  # an obstacle at the shoulder blocks everything
    prims = _primitives(scene)
    rows, mid, half = _intervals(prims, base, arm.l1)
    link1 = _rasterise(rows, mid - half, mid + half, 1, n)[0]
    free_rows = np.flatnonzero(~link1)
    theta1 = cell_centres(n)[free_rows]
    elbows = arm.l1 * np.stack([np.cos(theta1), np.sin(theta1)], axis=1)
    pieces = len(prims.starts) + len(prims.centres)
    block = max(1, _BLOCK_ENTRIES // max(1, pieces))
    for first in range(0, len(free_rows), block):
        part = slice(first, first + block)
        rows, mid, half = _intervals(prims, elbows[part], arm.l2)
        rel = mid - theta1[part][rows]
        occupied[free_rows[part]] = _rasterise(rows, rel - half, rel + half,
                                               len(free_rows[part]), n)
    return CSpaceMap(scene, occupied)
