"""The C-space occupancy map of the torus T^n, computed exactly from the obstacles' edges.

Cell ``(i, j[, k])`` of an ``N x N [x N]`` map is the configuration at its centre,
``theta = ((i + 1/2) h, (j + 1/2) h[, (k + 1/2) h])`` with ``h = 2 pi / N``; it is occupied
exactly when the arm there touches an obstacle, so the map agrees with
`cspace_assist.core.collision.is_free` at every centre.

Method (the paper's section 3.2, after Lozano-Perez: one link at a time). Link 1 depends on
``theta1`` alone: the directions from the shoulder in which a segment of length ``l1`` meets an
obstacle are a union of angular intervals, one per obstacle edge. For each free ``theta1`` the
elbow ``J2`` lies outside every obstacle, so link 2 (length ``l2`` from ``J2``) meets an obstacle
exactly when it meets one of its edges; each edge blocks the absolute directions towards the
part of it within ``l2`` of ``J2``, an interval narrower than pi. A third link is the same again:
for each free ``(theta1, theta2)`` the wrist ``J3`` lies outside every obstacle, and each edge
blocks an interval of link 3's absolute direction, so of ``theta3``. Thick links (capsules of radius
``r``) meet a polygon exactly when their centre segment meets the polygon grown by ``r``, whose
boundary lies on the edges offset outwards by ``r`` and on discs of radius ``r`` round the
vertices; a disc blocks the directions within ``arcsin(r / d)`` of its centre (fewer when it is
only partly within reach). A compiled kernel (`cspace_assist.core.kernels.blocked_directions`)
computes each row's intervals from the pieces near its joint (a grid of the pieces, made once a
link) and counts the cells they hold by differences, so no array of (row, edge) pairs is ever
made; the last link's rows are written into the map itself.

Bounds: edges and discs out of the arm's reach are dropped first; the work is rows times pieces
and the memory the map itself, near ``N^n`` bytes for any number of edges;
`check_resolution` refuses a map that would not fit in memory.

Components: free cells join the cells that share a face with them (4 neighbours in 2-D, 6 in
3-D), occupied cells every cell that shares a face, an edge or a corner (8 in 2-D, 26 in 3-D),
the dual connectivity, so that a free path and an obstacle never cross; opposite faces of the
cube are glued.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .checks import check_config, check_configs
from .errors import InputError
from .kernels import blocked_directions, free_rows
from .scene import Scene
from .torus import TWO_PI, wrap

__all__ = ["DEFAULT_RESOLUTION", "MAX_MAP_JOINTS", "MAX_RESOLUTION", "MAX_RESOLUTIONS",
           "CSpaceMap", "Pieces", "blocked_cells", "cell_centres", "check_memory",
           "check_resolution", "compute_cspace", "default_resolution", "label_on_torus",
           "occupied_by", "occupied_by_pieces", "out_of_memory", "pieces_of", "slice_cells"]

#: The most joints a map is computed for: N^n cells (arms of five or six links are planned
#: by the sampling planners only).
MAX_MAP_JOINTS = 4
#: The finest map computed, cells per axis, per number of joints (`MAX_RESOLUTION`: two).
MAX_RESOLUTIONS = {2: 16384, 3: 256, 4: 64}
MAX_RESOLUTION = MAX_RESOLUTIONS[2]
#: The resolution used when none is given: per number of joints. Three joints at 128^3: a
#: sharp slice in the operator's figure (128 x 128), the map in about 10 ms and 2 MB, the
#: optimum with its lower bound in about 1.1 s (64^3: 3 ms, 0.26 MB, 0.7 s; 256^3: 67 ms,
#: 16 MB and 19 s, on three-link-demo). Four joints at 32^4: a million cells, as many as
#: 100^3 (the map, the optimum and its bound in about as long).
DEFAULT_RESOLUTION = {2: 512, 3: 128, 4: 32}
#: Bytes a map of N x N cells takes per cell with its components and distances (measured:
#: the bool map, two int64 label maps, the wrapped padding of the distance transform).
_BYTES_PER_CELL = 48



def _available_memory() -> int | None:
    """Return the bytes of memory this process may still take now, or None if unknown.

    The least of the machine's available memory (``MemAvailable``), what the process's limits
    leave (``RLIMIT_AS`` less its address space, ``RLIMIT_DATA`` less its data) and what its
    control group's limit leaves (cgroup v2 ``memory.max`` less ``memory.current``, or v1's
    ``limit_in_bytes`` less ``usage_in_bytes``).
    """
    room = [_meminfo_available(), *_rlimit_room(), _cgroup_room()]
    known = [r for r in room if r is not None]
    return max(0, min(known)) if known else None


def _read_number(path: str, field: str | None = None) -> int | None:
    """Return the integer in a /proc or /sys file (after ``field``, in kB if so), or None."""
    try:
        with open(path, encoding="ascii") as f:
            for line in f:
                if field is None:
                    return int(line.split()[0])
                if line.startswith(field):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _meminfo_available() -> int | None:
    return _read_number("/proc/meminfo", "MemAvailable:")


def _rlimit_room() -> list[int | None]:
    """Return what ``RLIMIT_AS`` and ``RLIMIT_DATA`` leave of the process, bytes (None: none)."""
    try:
        import resource

        with open("/proc/self/statm", encoding="ascii") as f:
            pages = [int(v) for v in f.read().split()]
        page = os.sysconf("SC_PAGE_SIZE")
    except (ImportError, OSError, ValueError):
        return []
    room: list[int | None] = []
    for limit, used in ((resource.RLIMIT_AS, pages[0]), (resource.RLIMIT_DATA, pages[5])):
        soft = resource.getrlimit(limit)[0]
        room.append(None if soft == resource.RLIM_INFINITY else soft - used * page)
    return room


def _cgroup_room() -> int | None:
    """Return what the process's control group's memory limit leaves, bytes, or None."""
    for limit, usage in (("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"),
                         ("/sys/fs/cgroup/memory/memory.limit_in_bytes",
                          "/sys/fs/cgroup/memory/memory.usage_in_bytes")):
        most, used = _read_number(limit), _read_number(usage)
        if most is not None and used is not None and most < 2**60:  # v1's "no limit"
            return most - used
    return None


def check_resolution(resolution: object, dof: int = 2) -> int:
    """Return ``resolution`` as an int if a map of that many cells per axis can be made.

    Raises
    ------
    InputError
        If the arm has more than `MAX_MAP_JOINTS` joints, if it is not an integer from 4 to
        `MAX_RESOLUTIONS` of its joints, or if the map would not fit in the memory available
        (the message gives the estimate).
    """
    _check_map_joints(dof)
    largest = MAX_RESOLUTIONS[dof]
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or not (
            4 <= resolution <= largest):
        estimate = (f" (a map of {resolution}^{dof} cells would need about "
                    f"{_bytes_text(_BYTES_PER_CELL * int(resolution) ** dof)})"
                    if isinstance(resolution, (int, np.integer)) and not isinstance(
                        resolution, bool) and resolution > largest else "")
        raise InputError(f"resolution must be an integer from 4 to {largest} for {dof} "
                         f"joints, got {resolution!r}{estimate}")
    n = int(resolution)
    check_memory(_BYTES_PER_CELL * n**dof, f"resolution {n}: the map")
    return n


def check_memory(need: int, what: str) -> None:
    """Refuse a computation that needs more than half the memory available now.

    Parameters
    ----------
    need : int
        The computation's estimated peak, bytes.
    what : str
        What needs it, for the message (``"resolution 8192: the optimum"``).

    Raises
    ------
    InputError
        Giving the estimate and what is available.
    """
    global _last_estimate
    _last_estimate = (need, what)
    available = _available_memory()
    if available is not None and need > available // 2:
        raise InputError(f"{what} needs about {_bytes_text(need)} and {_bytes_text(available)} "
                         "of memory is available; use a smaller resolution")


#: The last estimate `check_memory` passed (bytes, what needed it), for `out_of_memory`.
_last_estimate: tuple[int, str] | None = None


def out_of_memory() -> str:
    """Return the line for a `MemoryError` that came despite `check_memory`, with its estimate.

    Examples
    --------
    >>> check_memory(2**20, "resolution 64: the map")
    >>> out_of_memory().split(";")[0]
    'out of memory: resolution 64: the map needs about 1 MiB more than this process may take now'
    """
    if _last_estimate is None:
        return "out of memory; use a smaller resolution"
    need, what = _last_estimate
    return (f"out of memory: {what} needs about {_bytes_text(need)} more than this process may "
            "take now; use a smaller resolution")


def _bytes_text(size: int) -> str:
    """Return a size in GiB (one decimal), or in MiB below one GiB: ``"1.5 GiB"``, ``"80 MiB"``."""
    return f"{size / 2**30:.1f} GiB" if size >= 2**30 else f"{size / 2**20:.0f} MiB"


def _check_map_joints(dof: int) -> None:
    """Refuse a map of more than `MAX_MAP_JOINTS` joints, saying what plans for such an arm."""
    if dof > MAX_MAP_JOINTS:
        raise InputError(f"the C-space map is made for arms of up to {MAX_MAP_JOINTS} joints "
                         f"(this arm has {dof}): plan with a sampling planner (rrtconnect)")


def default_resolution(dof: int) -> int:
    """Return the map resolution used for an arm of ``dof`` joints when none is given.

    Raises
    ------
    InputError
        For more than `MAX_MAP_JOINTS` joints.
    """
    _check_map_joints(dof)
    return DEFAULT_RESOLUTION[dof]


def cell_centres(resolution: int) -> np.ndarray:
    """Return the angles of the cell centres ``(k + 1/2) 2pi / N``, shape (N,), radians."""
    return (np.arange(resolution) + 0.5) * (TWO_PI / resolution)


def slice_cells(cells: np.ndarray, q: np.ndarray, shown: tuple[int, ...] = (0, 1)) -> np.ndarray:
    """Return the slice of a map of T^n through configuration ``q``, shape (N,) * len(shown).

    Parameters
    ----------
    cells : ndarray, shape (N,) * n
        Any per-cell array of the torus (an occupancy map, a known-map state).
    q : array_like, shape (n,)
        Radians; the joints not shown are held at the cells of their angles here.
    shown : tuple of int
        The joints the slice keeps (0-based, distinct), in the order of its axes: ``(0, 1)``
        the (theta1, theta2) slice; three joints a 3-D part of a map of four joints or more.

    Examples
    --------
    >>> cells = np.arange(4**3).reshape(4, 4, 4)
    >>> slice_cells(cells, [0.0, 0.0, 2.0])[1, 2] == cells[1, 2, 1]
    np.True_
    >>> slice_cells(cells, [0.0, 2.0, 0.0], shown=(2, 0))[3, 1] == cells[1, 1, 3]
    np.True_
    """
    if tuple(shown) == tuple(range(cells.ndim)):
        return cells
    n = cells.shape[0]
    at = np.floor(wrap(check_config(q, cells.ndim)) / (TWO_PI / n)).astype(int) % n
    index: list[object] = [int(k) for k in at]
    for axis in shown:
        index[axis] = slice(None)
    kept = cells[tuple(index)]  # its axes in increasing joint order
    return np.transpose(kept, np.argsort(np.argsort(shown)))


@dataclass(frozen=True, eq=False)
class CSpaceMap:
    """An occupancy map of the C-space torus T^n.

    Parameters
    ----------
    scene : Scene
        The scene the map was computed for.
    occupied : ndarray of bool, shape (N,) * n
        ``occupied[i, j, ...]`` is True when the configuration at the centre of that cell
        collides; the first index is ``theta1``'s cell, the second ``theta2``'s, and so on.

    Examples
    --------
    >>> from cspace_assist import compute_cspace, load_scene
    >>> cmap = compute_cspace(load_scene("paper-fig3"), 64)
    >>> cmap.occupied.shape, cmap.path_exists, cmap.virtual_obstacle_count
    ((64, 64), True, 1)
    """

    scene: Scene
    occupied: np.ndarray

    @property
    def resolution(self) -> int:
        """Return the number ``N`` of cells along each axis."""
        return self.occupied.shape[0]

    @property
    def dof(self) -> int:
        """Return the number of joints ``n``, the map's number of axes."""
        return self.occupied.ndim

    @property
    def cell_size(self) -> float:
        """Return the side ``2pi / N`` of a cell, in radians."""
        return TWO_PI / self.resolution

    def cell_of(self, q: np.ndarray) -> tuple[int, ...]:
        """Return the indices ``(i, j, ...)`` of the cell that contains configuration ``q``."""
        return tuple(int(i) for i in self.cells_of(check_config(q, self.dof))[0])

    def cells_of(self, qs: np.ndarray) -> np.ndarray:
        """Return the cell indices, shape (K, n) int, of configurations ``qs`` (K, n), radians."""
        qs = check_configs(qs, self.dof)
        return np.floor(wrap(qs) / self.cell_size).astype(int) % self.resolution

    @cached_property
    def free_labels(self) -> np.ndarray:
        """Return the free components, shape (N,) * n int: 0 on obstacles, else ``1..K``.

        Free cells are connected to the cells that share a face (4 in 2-D, 6 in 3-D), across
        the glued faces too.
        """
        return label_on_torus(~self.occupied, connectivity=2 * self.dof)

    @cached_property
    def obstacle_labels(self) -> np.ndarray:
        """Return the virtual obstacles, shape (N,) * n int: 0 on free cells, else ``1..K``.

        Occupied cells are connected to every cell that shares a face, an edge or a corner
        (8 in 2-D, 26 in 3-D: the dual of the free cells' connectivity), across the glued
        faces too, so obstacles touching at a corner are one obstacle.
        """
        return label_on_torus(self.occupied, connectivity=3**self.dof - 1)

    @cached_property
    def free_component_count(self) -> int:
        """Return the number of connected components of free space on the torus."""
        return int(self.free_labels.max(initial=0))

    @cached_property
    def virtual_obstacle_count(self) -> int:
        """Return the number of virtual obstacles: connected occupied regions on the torus."""
        return int(self.obstacle_labels.max(initial=0))

    def free_distance(self) -> np.ndarray:
        """Return each cell's distance to the nearest occupied cell, shape (N,) * n, in cells.

        Euclidean distance between cell centres on the torus; 0 on occupied cells, ``inf``
        everywhere when nothing is occupied.
        """
        if not self.occupied.any():
            return np.full(self.occupied.shape, np.inf)
        # Pad by wrapping, far enough that no nearer obstacle can hide beyond the padding.
        pad = self.resolution // 2
        padded = np.pad(~self.occupied, pad, mode="wrap")
        inner = (slice(pad, -pad),) * self.dof
        return ndimage.distance_transform_edt(padded)[inner]

    def free_components_of(self, q: np.ndarray) -> set[int]:
        """Return the labels of the free components that configuration ``q`` lies in.

        Normally one label: that of ``q``'s cell. A free configuration whose cell centre is
        occupied (it lies within a cell of an obstacle) takes the labels of the free cells among
        its neighbours (8 in 2-D, 26 in 3-D); the set is empty if all of them are occupied.
        """
        cell = self.cell_of(q)
        label = self.free_labels[cell]
        if label:
            return {int(label)}
        n = self.resolution
        near = self.free_labels[np.ix_(*[(c + np.arange(-1, 2)) % n for c in cell])]
        return {int(x) for x in near[near > 0]}

    def connects(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Return whether configurations ``a`` and ``b`` lie in one free component."""
        return bool(self.free_components_of(a) & self.free_components_of(b))

    @property
    def path_exists(self) -> bool:
        """Return whether the scene's start and target share a free component."""
        return self.connects(self.scene.start.config, self.scene.target.config)


def label_on_torus(mask: np.ndarray, connectivity: int | None = None) -> np.ndarray:
    """Label the connected components of a boolean map with its opposite faces glued.

    Parameters
    ----------
    mask : ndarray of bool, shape (N, M) or (N, M, L)
    connectivity : int, optional
        ``2 d`` (4 in 2-D, 6 in 3-D): cells join the cells that share a face; ``3^d - 1`` (8,
        26): also those that share an edge or a corner. Face neighbours by default.

    Returns
    -------
    ndarray of int, same shape
        0 outside ``mask``; components numbered ``1..K`` in order of first appearance.
    """
    dims = mask.ndim
    faces, full = 2 * dims, 3**dims - 1
    connectivity = faces if connectivity is None else connectivity
    if connectivity not in (faces, full):
        raise InputError(f"connectivity in {dims}-D must be {faces} or {full}, got "
                         f"{connectivity!r}")
    rank = 1 if connectivity == faces else dims
    labels, count = ndimage.label(mask, structure=ndimage.generate_binary_structure(dims, rank))
    if count == 0:
        return labels
    # Glue each pair of opposite faces: a cell on the last slice of an axis touches the cell on
    # the first slice there (faces), or any of them shifted by one along the other axes (full).
    offsets = [(0,) * (dims - 1)] if connectivity == faces else list(
        np.ndindex(*(3,) * (dims - 1)))
    pairs = []
    for axis in range(dims):
        first, last = np.take(labels, 0, axis=axis), np.take(labels, -1, axis=axis)
        for offset in offsets:
            shift = tuple(o - 1 for o in offset) if connectivity == full else offset
            pairs.append((first, np.roll(last, shift, axis=tuple(range(dims - 1)))))
    a = np.concatenate([p[0].ravel() for p in pairs])
    b = np.concatenate([p[1].ravel() for p in pairs])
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
class Pieces:
    """Obstacle boundary pieces that a link's centre segment must not meet.

    ``starts``/``ends``: (E, 2) segment end points; ``centres``: (V, 2) disc centres with radius
    ``radius`` (none for thin links).
    """

    starts: np.ndarray
    ends: np.ndarray
    centres: np.ndarray
    radius: float

    def moved(self, turn: np.ndarray, shift: np.ndarray) -> Pieces:
        """Return the pieces of the obstacles moved rigidly: ``xy @ turn + shift`` (2 x 2, 2)."""
        return Pieces(self.starts @ turn + shift, self.ends @ turn + shift,
                      self.centres @ turn + shift, self.radius)

    @staticmethod
    def joined(pieces: list[Pieces]) -> Pieces:
        """Return the pieces of several obstacles together (of one arm's radius)."""
        return Pieces(*(np.concatenate([getattr(p, name) for p in pieces]).reshape(-1, 2)
                        for name in ("starts", "ends", "centres")), pieces[0].radius)


def pieces_of(scene: Scene, obstacles: tuple | None = None) -> Pieces:
    """Return the edges (offset outwards for thick links) and vertex discs of the obstacles.

    ``obstacles`` replaces the scene's (the eroded ones of `blocked_cells`). All of them, near
    the arm or not: `occupied_by_pieces` leaves out those beyond its reach.
    """
    radius = scene.arm.link_radius
    parts = shapely.get_parts(np.array(scene.obstacles if obstacles is None else obstacles,
                                       dtype=object))
    polygons = shapely.orient_polygons(parts[~shapely.is_empty(parts)], exterior_cw=False)
    # Consecutive coordinates of one closed ring are its edges.
    coords, ring = shapely.get_coordinates(shapely.get_rings(polygons), return_index=True)
    same = ring[:-1] == ring[1:]
    starts, ends = coords[:-1][same], coords[1:][same]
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
    return Pieces(starts, ends, centres, radius)


def _near(scene: Scene, pieces: Pieces) -> Pieces:
    """Return the pieces that the arm can reach: those farther from the base cannot meet it."""
    reach = scene.arm.reach[1]
    starts, ends, centres, radius = pieces.starts, pieces.ends, pieces.centres, pieces.radius
    edge = ends - starts
    u = np.clip(-(starts * edge).sum(axis=1) / np.maximum((edge * edge).sum(axis=1), 1e-300),
                0.0, 1.0)
    near = np.hypot(*(starts + u[:, None] * edge).T) <= reach
    centres = centres[np.hypot(*centres.T) - radius <= reach] if len(centres) else centres
    return Pieces(starts[near], ends[near], centres, radius)


def _primitives(scene: Scene, obstacles: tuple | None = None) -> Pieces:
    """Return `pieces_of` the obstacles that the arm can reach."""
    return _near(scene, pieces_of(scene, obstacles))


def compute_cspace(scene: Scene, resolution: int | None = None) -> CSpaceMap:
    """Compute the exact occupancy map of the scene's C-space.

    Parameters
    ----------
    scene : Scene
    resolution : int, optional
        ``N``, the number of cells along each joint axis (see `check_resolution`); 512 for
        two links and 128 for three when omitted (`default_resolution`).

    Returns
    -------
    CSpaceMap
        ``occupied`` of shape (N,) * n, indexed ``[theta1 cell, theta2 cell, ...]``.

    Examples
    --------
    >>> from cspace_assist import load_scene
    >>> compute_cspace(load_scene("paper-fig3"), 64).occupied.shape
    (64, 64)
    """
    scene.require_static("a C-space map (draw one of the obstacles at a time)")
    arm = scene.arm
    n = check_resolution(default_resolution(arm.dof) if resolution is None else resolution,
                         arm.dof)
    return CSpaceMap(scene, occupied_by(scene, scene.obstacles, n))


def occupied_by(scene: Scene, obstacles: tuple, resolution: int) -> np.ndarray:
    """Return which cell centres of the scene's arm touch these obstacles, shape (N,) * n bool.

    The exact method of `compute_cspace`, for any obstacles (some of the scene's, or parts of
    them: the sensed parts of `cspace_assist.core.sensing.KnownMap`).
    """
    arm = scene.arm
    if _touches_base(obstacles, arm.link_radius):
        return np.ones((resolution,) * arm.dof, dtype=bool)
    prims = _primitives(scene, tuple(obstacles))
    return _occupancy(scene, [prims] * arm.dof, resolution)


def occupied_by_pieces(scene: Scene, pieces: Pieces, resolution: int) -> np.ndarray:
    """Return `occupied_by` for obstacles given as their pieces (`pieces_of`, maybe moved).

    The caller has checked that no obstacle lies within the link radius of the base (then
    every cell is blocked).
    """
    return _occupancy(scene, [_near(scene, pieces)] * scene.arm.dof, resolution)


def _touches_base(obstacles: tuple, radius: float) -> bool:
    """Return whether an obstacle lies within ``radius`` of the base: then all is blocked."""
    return bool(shapely.dwithin(shapely.Point(0, 0), np.array(obstacles, dtype=object),
                                radius).any())


def _occupancy(scene: Scene, link_prims: list[Pieces], n: int) -> np.ndarray:
    """Return which cell centres collide, link by link, each link against its own primitives."""
    arm = scene.arm
    occupied = np.ones((n,) * arm.dof, dtype=bool)
    # Link by link: the rows of cells free so far (every other cell stays occupied), each with
    # the joint the next link starts from, the absolute angle of the last link placed and its
    # flat index among the cells of the joints so far; each link blocks intervals of its own
    # joint angle, and the last link's rows are written into the map.
    joint, absolute, index = np.zeros((1, 2)), np.zeros(1), np.zeros(1, dtype=np.int64)
    for link in range(arm.dof - 1):
        blocked = _blocked(link_prims[link], joint, absolute, arm.links[link], n)
        joint, absolute, index = free_rows(blocked, joint, absolute, index, arm.links[link])
    _blocked(link_prims[-1], joint, absolute, arm.links[-1], n,
             into=(occupied.reshape(-1, n), index))
    return occupied


#: Arcs of eroded polygons are drawn with this many segments a quarter circle.
_QUAD_SEGS = 16


def blocked_cells(scene: Scene, resolution: int | None = None) -> np.ndarray:
    """Return the cells in which every configuration collides, shape (N,) * n bool.

    Certified, not sampled: for a configuration ``q'`` anywhere in the closed cell of centre
    ``q`` (each joint within ``h / 2``), no point of link ``k`` is farther than
    ``M_k = motion_bounds(arm, (h/2, ...))[k]`` from where it is at ``q``
    (`cspace_assist.core.collision.motion_bounds`). So if link ``k`` at ``q`` touches the
    obstacles eroded by ``M_k`` (every point of which has a disc of radius ``M_k`` inside an
    obstacle), it touches the obstacles at every ``q'`` of the cell. The eroded obstacles'
    arcs are polygons of chords, so they are eroded by ``M_k / cos(pi / (4 * 16))`` to keep
    the chords inside the true erosion. The cells found are a subset of the truly blocked
    ones; everything else may hold a free configuration, which is what a lower bound on path
    lengths needs (`planners.grid_optimum.lower_bound`).
    """
    from .collision import motion_bounds

    arm = scene.arm
    n = check_resolution(default_resolution(arm.dof) if resolution is None else resolution,
                         arm.dof)
    h = TWO_PI / n
    reach = motion_bounds(arm, np.full(arm.dof, h / 2)) / np.cos(np.pi / (4 * _QUAD_SEGS))
    prims = []
    for depth in reach:
        eroded = tuple(g for g in shapely.buffer(np.array(scene.obstacles, dtype=object),
                                                 -depth, quad_segs=_QUAD_SEGS) if not g.is_empty)
        if _touches_base(eroded, arm.link_radius):
            return np.ones((n,) * arm.dof, dtype=bool)
        prims.append(_primitives(scene, eroded))
    return _occupancy(scene, prims, n)


def _blocked(prims: Pieces, joint: np.ndarray, absolute: np.ndarray, length: float,
             n: int, into: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Return which cells of the next joint's angle block a link, shape (R, n) bool.

    Row ``r``: the link of ``length`` starts at ``joint[r]`` (outside every obstacle), its
    predecessor at absolute angle ``absolute[r]``; the link's own joint angle runs over the
    cell centres (`cspace_assist.core.kernels.blocked_directions`). ``into``: the rows (M, n)
    to write row ``r`` into, at ``into[1][r]``, instead (returned).
    """
    out, out_rows = (None, None) if into is None else into
    return blocked_directions(prims.starts, prims.ends, prims.centres, prims.radius, joint,
                              absolute, length, n, out=out, out_rows=out_rows)
