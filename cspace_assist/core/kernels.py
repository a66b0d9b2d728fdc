"""Compiled collision kernels: the arm's links against the obstacles' edges (numba).

The hot loop of every check is the distance from a link (a segment) to the obstacles. Here it
runs compiled, over the edges of the union of the obstacles (`edges_of`): the distance from a
segment to a polygon set is the smallest distance to any edge, or zero when the segment
crosses an edge or lies inside (a point of it inside, by the even-odd rule over all rings of
the union, whose polygons do not overlap). That is what shapely computes; the tests compare
the two on random configurations (shapely is the oracle).

For obstacles with more than `MAX_KERNEL_EDGES` edges the brute-force loop would be slower
than shapely's indexed geometry, and `cspace_assist.core.collision` keeps using shapely.

The kernels are compiled on first use and cached on disk beside this module (numba's
``cache=True``): a fresh install pays the compilation once (about 5 s), every later process
loads it (see README, Performance).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np
import shapely

__all__ = ["MAX_KERNEL_EDGES", "blocked_directions", "certify_motions", "clearances_of",
           "configuration_clearances", "edges_of", "free_rows", "link_clearances_at",
           "mark_free_ball", "motions_are_free", "motions_of", "segment_clearances", "warm_up"]

#: Beyond this many obstacle edges the checks use shapely's indexed geometry instead.
MAX_KERNEL_EDGES = 4096


def _f64(values: object) -> np.ndarray:
    """Return ``values`` as a C-ordered, writable float64 array (copied only if need be).

    One array type for every call, so that numba compiles each kernel once: a read-only or
    strided argument would make it compile another specialisation at first use.
    """
    return np.require(values, dtype=np.float64, requirements=["C", "W"])


def edges_of(union: shapely.Geometry) -> np.ndarray:
    """Return the edges of every ring of a polygonal geometry, shape (E, 4): x0, y0, x1, y1."""
    rings = shapely.get_rings(shapely.get_parts(union))
    pieces = []
    for ring in rings:
        xy = shapely.get_coordinates(ring)
        if len(xy) >= 2:
            pieces.append(np.concatenate([xy[:-1], xy[1:]], axis=1))
    return _f64(np.concatenate(pieces) if pieces else np.empty((0, 4)))


@numba.njit(cache=True, inline="always")
def _point_segment2(px: float, py: float, ax: float, ay: float, bx: float,
                    by: float) -> float:
    """Squared distance from point P to segment AB."""
    dx, dy = bx - ax, by - ay
    length2 = dx * dx + dy * dy
    t = 0.0
    if length2 > 0.0:
        t = ((px - ax) * dx + (py - ay) * dy) / length2
        t = min(1.0, max(0.0, t))
    ex, ey = ax + t * dx - px, ay + t * dy - py
    return ex * ex + ey * ey


@numba.njit(cache=True, inline="always")
def _orientation(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@numba.njit(cache=True)
def _segment_to_edges(ax: float, ay: float, bx: float, by: float, edges: np.ndarray) -> float:
    """Distance from segment AB to the polygon set bounded by ``edges`` (0 inside or across).

    An edge whose bounding box is no nearer to AB's than the nearest edge so far is passed
    over (it can neither cross AB nor be nearer); the distances are compared squared and the
    root taken once, which gives the same result (the root is monotonic and correctly rounded).
    """
    best2 = math.inf
    crossings = 0
    lo_x, hi_x, lo_y, hi_y = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
    for e in range(edges.shape[0]):
        cx, cy, dx, dy = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        # Even-odd rule for A: a ray from A toward +x crosses this edge.
        if (cy > ay) != (dy > ay):
            x = cx + (ay - cy) * (dx - cx) / (dy - cy)
            if x > ax:
                crossings += 1
        gap_x = max(0.0, min(cx, dx) - hi_x, lo_x - max(cx, dx))
        gap_y = max(0.0, min(cy, dy) - hi_y, lo_y - max(cy, dy))
        if gap_x * gap_x + gap_y * gap_y >= best2:
            continue
        o1 = _orientation(ax, ay, bx, by, cx, cy)
        o2 = _orientation(ax, ay, bx, by, dx, dy)
        o3 = _orientation(cx, cy, dx, dy, ax, ay)
        o4 = _orientation(cx, cy, dx, dy, bx, by)
        if ((o1 > 0.0 and o2 < 0.0) or (o1 < 0.0 and o2 > 0.0)) and (
                (o3 > 0.0 and o4 < 0.0) or (o3 < 0.0 and o4 > 0.0)):
            return 0.0  # a proper crossing
        d2 = min(_point_segment2(ax, ay, cx, cy, dx, dy),
                 _point_segment2(bx, by, cx, cy, dx, dy),
                 _point_segment2(cx, cy, ax, ay, bx, by),
                 _point_segment2(dx, dy, ax, ay, bx, by))
        if d2 < best2:
            best2 = d2
    if crossings % 2 == 1:
        return 0.0  # A, hence the link, is inside an obstacle
    return math.sqrt(best2)


@numba.njit(cache=True)
def _clearances(joints: np.ndarray, edges: np.ndarray) -> np.ndarray:
    count, points = joints.shape[0], joints.shape[1]
    out = np.empty((count, points - 1))
    for q in range(count):
        for k in range(points - 1):
            out[q, k] = _segment_to_edges(joints[q, k, 0], joints[q, k, 1],
                                          joints[q, k + 1, 0], joints[q, k + 1, 1], edges)
    return out


def segment_clearances(joints: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Return the distance from each link to the obstacles, shape (N, n).

    Parameters
    ----------
    joints : ndarray, shape (N, n + 1, 2)
        The joints and tip of N arms (`cspace_assist.core.arm.joints_from_config`).
    edges : ndarray, shape (E, 4)
        `edges_of` the union of the obstacles (E > 0).

    Returns
    -------
    ndarray, shape (N, n)
        Scene units; zero where a link touches, crosses or lies inside an obstacle.
    """
    return _clearances(_f64(joints), _f64(edges))


@numba.njit(cache=True)
def link_clearances_at(q: np.ndarray, lengths: np.ndarray, radius: float,
                        edges: np.ndarray, out: np.ndarray) -> None:
    """Write the clearance of each link of the arm at ``q`` into ``out`` (n,).

    Compiled, for other compiled code (the Bug walk of `planners.bug_walk`).
    """
    x = y = angle = 0.0
    for k in range(len(q)):
        angle += q[k]
        nx, ny = x + lengths[k] * math.cos(angle), y + lengths[k] * math.sin(angle)
        out[k] = _segment_to_edges(x, y, nx, ny, edges) - radius
        x, y = nx, ny


@numba.njit(cache=True)
def _reach(clear: np.ndarray, bound: np.ndarray, margin: float) -> float:
    """`cspace_assist.core.collision.motion_reach` of one configuration."""
    best = math.inf
    for k in range(len(clear)):
        top = clear[k] - margin / 2
        if bound[k] > 0.0:
            r = top / bound[k]
        elif top > 0.0:
            r = math.inf
        elif top < 0.0:
            r = -math.inf
        else:
            r = math.nan
        if r < best or math.isnan(r):
            best = r
    return best


@numba.njit(cache=True)
def _reach_along(a: np.ndarray, b: np.ndarray, s: float, lengths: np.ndarray, radius: float,
                 edges: np.ndarray, bound: np.ndarray, margin: float, q: np.ndarray,
                 clear: np.ndarray) -> float:
    """Return the reach at ``a + s (b - a)``, or NaN where the arm is in contact there.

    ``q`` and ``clear`` (n,) are scratch space.
    """
    for k in range(len(q)):
        q[k] = a[k] + s * (b[k] - a[k])
    link_clearances_at(q, lengths, radius, edges, clear)
    if clear.min() < margin:
        return math.nan
    return _reach(clear, bound, margin)


@numba.njit(cache=True)
def certify_motions(starts: np.ndarray, ends: np.ndarray, lengths: np.ndarray, radius: float,
                    coefficients: np.ndarray, edges: np.ndarray, margin: float,
                    first_spacing: float, max_refinements: int) -> np.ndarray:
    """`motions_are_free` for compiled callers: float64 arrays, C-ordered; bool (K,)."""
    count, dof = starts.shape
    free = np.ones(count, dtype=np.bool_)
    clear = np.empty(dof)
    bound = np.empty(dof)
    q = np.empty(dof)
    for m in range(count):
        a, b = starts[m], ends[m]
        span = 0.0
        for k in range(dof):
            span = max(span, abs(b[k] - a[k]))
        for k in range(dof):
            bound[k] = 0.0
            for i in range(dof):
                bound[k] += abs(b[i] - a[i]) * coefficients[i, k]
        pieces = max(1, int(math.ceil(span / first_spacing)))
        # An explicit stack of intervals (s0, r0, s1, r1, depth): depth-first, bounded by
        # the first samples and max_refinements halvings.
        size = pieces + 2 * max_refinements + 4
        s0s, r0s, s1s, r1s = np.empty(size), np.empty(size), np.empty(size), np.empty(size)
        depths = np.empty(size, dtype=np.int64)
        top = 0
        previous_s, previous_r = 0.0, 0.0
        ok = True
        for j in range(pieces + 1):
            s = j / pieces
            r = _reach_along(a, b, s, lengths, radius, edges, bound, margin, q, clear)
            if math.isnan(r):  # contact
                ok = False
                break
            if j > 0:
                s0s[top], r0s[top], s1s[top], r1s[top], depths[top] = (
                    previous_s, previous_r, s, r, 0)
                top += 1
            previous_s, previous_r = s, r
        while ok and top > 0:
            top -= 1
            s0, r0, s1, r1, depth = s0s[top], r0s[top], s1s[top], r1s[top], depths[top]
            if r0 + r1 >= s1 - s0:
                continue  # covered
            if depth == max_refinements:
                ok = False  # within about 2**-48 of the motion of an obstacle: refused
                break
            s = 0.5 * (s0 + s1)
            r = _reach_along(a, b, s, lengths, radius, edges, bound, margin, q, clear)
            if math.isnan(r):  # contact
                ok = False
                break
            s0s[top], r0s[top], s1s[top], r1s[top], depths[top] = s, r, s1, r1, depth + 1
            s0s[top + 1], r0s[top + 1], s1s[top + 1], r1s[top + 1], depths[top + 1] = (
                s0, r0, s, r, depth + 1)
            top += 2
        free[m] = ok
    return free


@numba.njit(cache=True)
def _configuration_clearances(qs: np.ndarray, lengths: np.ndarray, radius: float,
                              edges: np.ndarray) -> np.ndarray:
    out = np.empty(qs.shape)
    for m in range(qs.shape[0]):
        link_clearances_at(qs[m], lengths, radius, edges, out[m])
    return out


def configuration_clearances(qs: np.ndarray, lengths: np.ndarray, radius: float,
                             edges: np.ndarray) -> np.ndarray:
    """Return each link's clearance at configurations ``qs`` (K, n), less ``radius``: (K, n).

    As `segment_clearances` of the arm's joints, with the forward kinematics compiled too
    (for the many small batches of a sensor-based planner).
    """
    return _configuration_clearances(_f64(qs), _f64(lengths), float(radius), _f64(edges))


def clearances_of(lengths: np.ndarray, radius: float,
                  edges: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Return `configuration_clearances` of one arm and scene as a function of ``qs`` alone.

    The arm's and the obstacles' arrays are prepared once; ``qs`` (K, n) must already be a
    C-ordered, writable float64 array (``np.array`` of a list of configurations is): the
    sensor of a sensor-based planner asks thousands of small batches.
    """
    lengths, radius, edges = _f64(lengths), float(radius), _f64(edges)
    return lambda qs: _configuration_clearances(qs, lengths, radius, edges)


def motions_of(lengths: np.ndarray, radius: float, coefficients: np.ndarray, edges: np.ndarray,
               margin: float, first_spacing: float,
               max_refinements: int) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """Return `motions_are_free` of one arm and scene as a function of ``(starts, ends)``.

    As `clearances_of`: the arrays are prepared once; ``starts`` and ``ends`` (K, n) must
    already be C-ordered, writable float64 arrays (a planner's callback asks one at a time).
    """
    lengths, coefficients, edges = _f64(lengths), _f64(coefficients), _f64(edges)
    radius, margin, first_spacing = float(radius), float(margin), float(first_spacing)
    max_refinements = int(max_refinements)
    return lambda starts, ends: certify_motions(starts, ends, lengths, radius, coefficients,
                                                edges, margin, first_spacing, max_refinements)


def motions_are_free(starts: np.ndarray, ends: np.ndarray, lengths: np.ndarray, radius: float,
                     coefficients: np.ndarray, edges: np.ndarray, margin: float,
                     first_spacing: float, max_refinements: int) -> np.ndarray:
    """Certify straight motions ``starts[k] -> ends[k]`` (K, n); return bool (K,).

    The certificate of `cspace_assist.core.collision.segments_are_free`, compiled: the same
    first samples (``first_spacing`` apart), the same halving of every interval that the two
    ends' reaches leave uncovered, at most ``max_refinements`` times, and the same margin; so
    the same samples are taken and the answers are the same (the tests compare them).
    """
    return certify_motions(_f64(starts), _f64(ends), _f64(lengths), float(radius),
                           _f64(coefficients), _f64(edges), float(margin),
                           float(first_spacing), int(max_refinements))


@numba.njit(cache=True)
def _free_ball(state: np.ndarray, resolution: int, first: np.ndarray, counts: np.ndarray,
               here: np.ndarray, coefficients: np.ndarray, clear: np.ndarray) -> int:
    dims = len(first)
    h = 2.0 * math.pi / resolution
    index = np.zeros(dims, dtype=np.int64)  # an odometer over the window's cells
    total = 1
    for k in range(dims):
        total *= counts[k]
    marked = 0
    for _ in range(total):
        flat = 0
        for k in range(dims):
            flat = flat * resolution + (first[k] + index[k]) % resolution
        if state[flat] < 0:
            inside = True
            for link in range(dims):
                bound = 0.0
                for joint in range(link + 1):
                    offset = (first[joint] + index[joint] + 0.5) * h - here[joint]
                    bound += abs(offset) * coefficients[joint, link]
                if not bound < clear[link]:
                    inside = False
                    break
            if inside:
                state[flat] = 0
                marked += 1
        for k in range(dims - 1, -1, -1):
            index[k] += 1
            if index[k] < counts[k]:
                break
            index[k] = 0
    return marked


def mark_free_ball(state: np.ndarray, first: np.ndarray, counts: np.ndarray, here: np.ndarray,
                   coefficients: np.ndarray, clear: np.ndarray) -> int:
    """Mark known free (0) the unknown cells of a window whose centres a free ball holds.

    The cells ``first[i] + j``, ``0 <= j < counts[i]`` along each axis (wrapped round the
    torus) of ``state`` (N,) * n int8, changed in place; a centre at displacement ``d`` from
    ``here`` (wrapped radians) is inside when ``|d| @ coefficients < clear`` for every link.
    Returns how many cells were marked.
    """
    return _free_ball(state.reshape(-1), state.shape[0],
                      np.require(first, dtype=np.int64, requirements=["C", "W"]),
                      np.require(counts, dtype=np.int64, requirements=["C", "W"]), _f64(here),
                      _f64(coefficients), _f64(clear))


#: Coefficients of atan(z) / z as a polynomial in z^2 for |z| <= tan(pi / 8) (a minimax fit:
#: its error there is below 1.2e-10).
_ATAN_COEFFICIENTS = (0.9999999962705711, -0.3333327110592549, 0.19997023132693226,
                      -0.1422416064726228, 0.10480595261182252, -0.05837789281901379)
#: A bound on the error of `_atan2_near`, radians (80 times the fit's).
_ATAN_ERROR = 1e-8


@numba.njit(cache=True, inline="always")
def _atan2_near(y: float, x: float) -> float:
    """Return ``atan2(y, x)`` within `_ATAN_ERROR`, or NaN for a zero or NaN vector.

    A third of the cost of ``math.atan2``: the octant's ratio, reduced to at most
    tan(pi / 8) by atan(z) = pi/4 + atan((z - 1) / (z + 1)), and a polynomial there.
    """
    ax, ay = abs(x), abs(y)
    if not ax + ay > 0.0:  # zero, or NaN
        return math.nan
    z = min(ax, ay) / max(ax, ay)
    shift = 0.0
    if z > 0.41421356237309503:
        z = (z - 1.0) / (z + 1.0)
        shift = 0.7853981633974483
    c0, c1, c2, c3, c4, c5 = _ATAN_COEFFICIENTS
    z2 = z * z
    a = shift + z * (c0 + z2 * (c1 + z2 * (c2 + z2 * (c3 + z2 * (c4 + z2 * c5)))))
    if ay > ax:
        a = 1.5707963267948966 - a
    if x < 0.0:
        a = 3.141592653589793 - a
    return math.copysign(a, y)


@numba.njit(cache=True, inline="always")
def _decided(lo: float, hi: float, h: float, tolerance: float) -> bool:
    """Return whether no cell centre lies within ``tolerance`` cells of ``lo`` or ``hi``.

    Then an interval whose ends are known within ``tolerance * h`` holds the same cells as
    the exact one (`_mark_interval` counts the centres ``(k + 1/2) h`` within it); NaN ends
    are not decided.
    """
    t_lo, t_hi = lo / h - 0.5, hi / h - 0.5
    return (abs(t_lo - math.floor(t_lo + 0.5)) > tolerance
            and abs(t_hi - math.floor(t_hi + 0.5)) > tolerance)


@numba.njit(cache=True, inline="always")
def _mark_interval(runs: np.ndarray, lo: float, hi: float, h: float, n: int) -> None:
    """Add the cells whose centre ``(k + 1/2) h`` lies in ``[lo, hi]`` to a row's run counts.

    ``runs`` (n + 1,) counts, by differences, how many intervals hold each cell; ``lo`` and
    ``hi`` any winding, ``hi - lo`` below 2pi.
    """
    k_lo = math.ceil(lo / h - 0.5)
    count = min(math.floor(hi / h - 0.5) - k_lo + 1, n)
    if count <= 0:
        return
    first = k_lo % n
    end = first + count
    runs[first] += 1
    if end <= n:
        runs[end] -= 1
    else:  # the run wraps: [first, n) and [0, end - n)
        runs[n] -= 1
        runs[0] += 1
        runs[end - n] -= 1


#: A grid of the pieces has at most this many cells along each axis.
_GRID_CELLS = 32


@numba.njit(cache=True)
def _grid_ranges(boxes: np.ndarray, x0: float, y0: float, size: float, cells: int,
                 ranges: np.ndarray) -> int:
    """Write each box's cell ranges ``i0, i1, j0, j1`` into ``ranges`` (K, 4); return the sum.

    Boxes beyond the grid are clipped to its border cells, as are the queries, so a box and a
    query that overlap always share a cell.
    """
    total = 0
    for b in range(boxes.shape[0]):
        for axis in range(2):
            origin = x0 if axis == 0 else y0
            lo = int(math.floor((boxes[b, axis] - origin) / size))
            hi = int(math.floor((boxes[b, axis + 2] - origin) / size))
            ranges[b, 2 * axis] = max(0, min(cells - 1, lo))
            ranges[b, 2 * axis + 1] = max(0, min(cells - 1, hi))
        total += ((ranges[b, 1] - ranges[b, 0] + 1) * (ranges[b, 3] - ranges[b, 2] + 1))
    return total


@numba.njit(cache=True)
def _grid_of(boxes: np.ndarray, x0: float, y0: float, size: float,
             cells: int) -> tuple[float, int, np.ndarray, np.ndarray]:
    """Return a grid of boxes (K, 4: x_min, y_min, x_max, y_max): size, cells, first, items.

    Cell ``c = i * cells + j`` (column ``i`` from ``x0``, row ``j`` from ``y0``, of side
    ``size``) holds the boxes ``items[first[c]:first[c + 1]]`` that overlap it. The grid is
    coarsened (``cells`` halved, ``size`` doubled) while the boxes would take more than four
    cells each on average, so its memory is bounded by the boxes': at most ``4 K + cells^2``
    items.
    """
    ranges = np.empty((boxes.shape[0], 4), dtype=np.int64)
    while True:
        total = _grid_ranges(boxes, x0, y0, size, cells, ranges)
        if cells == 1 or total <= 4 * boxes.shape[0] + cells * cells:
            break
        cells = (cells + 1) // 2
        size *= 2.0
    first = np.zeros(cells * cells + 1, dtype=np.int64)
    for b in range(boxes.shape[0]):
        for i in range(ranges[b, 0], ranges[b, 1] + 1):
            for j in range(ranges[b, 2], ranges[b, 3] + 1):
                first[i * cells + j + 1] += 1
    for c in range(cells * cells):
        first[c + 1] += first[c]
    fill = first[:-1].copy()
    items = np.empty(first[-1], dtype=np.int64)
    for b in range(boxes.shape[0]):
        for i in range(ranges[b, 0], ranges[b, 1] + 1):
            for j in range(ranges[b, 2], ranges[b, 3] + 1):
                items[fill[i * cells + j]] = b
                fill[i * cells + j] += 1
    return size, cells, first, items


@numba.njit(cache=True)
def _frame_of(origins: np.ndarray, length: float) -> tuple[float, float, float, int]:
    """Return the grid ``x0, y0, size, cells`` over the squares round the rows' origins (R, 2).

    The squares have half side ``length``; a cell is as wide as a square (so that a row looks
    in at most four cells) unless that makes more than `_GRID_CELLS` along an axis.
    """
    x_lo, y_lo, x_hi, y_hi = math.inf, math.inf, -math.inf, -math.inf
    for r in range(origins.shape[0]):
        x_lo, x_hi = min(x_lo, origins[r, 0]), max(x_hi, origins[r, 0])
        y_lo, y_hi = min(y_lo, origins[r, 1]), max(y_hi, origins[r, 1])
    extent = max(x_hi - x_lo, y_hi - y_lo) + 2.0 * length
    size = max(2.0 * length, extent / _GRID_CELLS)
    cells = max(1, min(_GRID_CELLS, int(math.ceil(extent / size))))
    return x_lo - length, y_lo - length, size, cells


@numba.njit(cache=True, inline="always")
def _query_cells(x: float, y: float, reach: float, x0: float, y0: float, size: float,
                 cells: int) -> tuple[int, int, int, int]:
    """Return the cell ranges ``i0, i1, j0, j1`` of the square of half side ``reach`` at (x, y)."""
    i0 = max(0, min(cells - 1, int(math.floor((x - reach - x0) / size))))
    i1 = max(0, min(cells - 1, int(math.floor((x + reach - x0) / size))))
    j0 = max(0, min(cells - 1, int(math.floor((y - reach - y0) / size))))
    j1 = max(0, min(cells - 1, int(math.floor((y + reach - y0) / size))))
    return i0, i1, j0, j1


#: Rows are shared between threads in blocks of this many.
_BLOCK_ROWS = 64


@numba.njit(cache=True, inline="always")
def _rows_of_part(rows: int, part: int, parts: int) -> np.ndarray:
    """Return the rows of blocks ``part, part + parts, ...`` of `_BLOCK_ROWS` rows, in order."""
    mine = np.empty(rows, dtype=np.int64)
    count = 0
    for first in range(part * _BLOCK_ROWS, rows, parts * _BLOCK_ROWS):
        for r in range(first, min(first + _BLOCK_ROWS, rows)):
            mine[count] = r
            count += 1
    return mine[:count]


@numba.njit(cache=True, nogil=True)
def _blocked_directions(starts: np.ndarray, ends: np.ndarray, centres: np.ndarray,
                        radius: float, origins: np.ndarray, offsets: np.ndarray, length: float,
                        n: int, x0: float, y0: float, edge_size: float, edge_cells: int,
                        edge_first: np.ndarray,
                        edge_items: np.ndarray, disc_size: float, disc_cells: int,
                        disc_first: np.ndarray,
                        disc_items: np.ndarray, out: np.ndarray, out_rows: np.ndarray,
                        part: int, parts: int) -> None:
    # Writes row r of the result into out[out_rows[r]] (out: shape (M, n)), for the rows of
    # the blocks of `_BLOCK_ROWS` numbered part, part + parts, ... (so that two threads share
    # the work of every part of the C-space, dense or not). The pieces near
    # a row's origin are those of the grid cells (`_grid_of`, from x0, y0)
    # under the square of half side `length` round it; a piece in several of those cells is
    # taken once (`seen` holds the last row that took it).
    h = 2.0 * math.pi / n
    # An end from the near arctangent is within twice its error of the exact one (plus the
    # rounding of angles of a few turns).
    tolerance = (2.0 * _ATAN_ERROR + 1e-12) / h
    runs = np.empty(n + 1, dtype=np.int64)
    edge_seen = np.full(starts.shape[0], -1, dtype=np.int64)
    disc_seen = np.full(centres.shape[0], -1, dtype=np.int64)
    length2 = length * length
    # Each grid item's edge, in the items' order: start x, y, the edge's x, y, its squared
    # length (read in turn as a row's cells are walked).
    edge_data = np.empty((len(edge_items), 5))
    for t in range(len(edge_items)):
        e = edge_items[t]
        ex, ey = ends[e, 0] - starts[e, 0], ends[e, 1] - starts[e, 1]
        edge_data[t, 0], edge_data[t, 1] = starts[e, 0], starts[e, 1]
        edge_data[t, 2], edge_data[t, 3], edge_data[t, 4] = ex, ey, ex * ex + ey * ey
    for r in _rows_of_part(origins.shape[0], part, parts):
        ox, oy, offset = origins[r, 0], origins[r, 1], offsets[r]
        marked = False
        i0, i1, j0, j1 = _query_cells(ox, oy, length, x0, y0, edge_size, edge_cells)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                cell = i * edge_cells + j
                for t in range(edge_first[cell], edge_first[cell + 1]):
                    e = edge_items[t]
                    if edge_seen[e] == r:
                        continue
                    edge_seen[e] = r
                    ex, ey, ee = edge_data[t, 2], edge_data[t, 3], edge_data[t, 4]
                    wx, wy = edge_data[t, 0] - ox, edge_data[t, 1] - oy
                    we = wx * ex + wy * ey
                    disc = we * we - ee * (wx * wx + wy * wy - length2)
                    if disc < 0.0:
                        continue
                    # The edge's points within reach: A + u (B - A), u in [u_lo, u_hi] of [0, 1].
                    root = math.sqrt(disc)
                    u_lo = max((-we - root) / ee, 0.0)
                    u_hi = min((-we + root) / ee, 1.0)
                    if u_lo > u_hi:
                        continue
                    if not marked:
                        runs[:] = 0
                        marked = True
                    lo_x, lo_y = wx + u_lo * ex, wy + u_lo * ey
                    hi_x, hi_y = wx + u_hi * ex, wy + u_hi * ey
                    cross = lo_x * hi_y - lo_y * hi_x
                    dot = lo_x * hi_x + lo_y * hi_y
                    # The ends from the near arctangent, unless a cell centre lies so near
                    # one that its error might move it across: then from the exact one.
                    half = 0.5 * _atan2_near(abs(cross), dot)
                    mid = _atan2_near(lo_y, lo_x) + math.copysign(half, cross) - offset
                    if not _decided(mid - half, mid + half, h, tolerance):
                        half = 0.5 * math.atan2(abs(cross), dot)
                        mid = math.atan2(lo_y, lo_x) + math.copysign(half, cross) - offset
                    _mark_interval(runs, mid - half, mid + half, h, n)
        # The discs near the row as the edges above (written out: a shared helper that
        # gathered a row's items first made the kernel a quarter slower).
        i0, i1, j0, j1 = _query_cells(ox, oy, length, x0, y0, disc_size, disc_cells)
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                cell = i * disc_cells + j
                for t in range(disc_first[cell], disc_first[cell + 1]):
                    c = disc_items[t]
                    if disc_seen[c] == r:
                        continue
                    disc_seen[c] = r
                    wx, wy = centres[c, 0] - ox, centres[c, 1] - oy
                    d2 = wx * wx + wy * wy
                    if math.sqrt(d2) - radius > length:
                        continue
                    # With d the distance to the centre and s = sqrt(d^2 - r^2) the tangent
                    # length, the segment meets the disc within a of the centre's direction,
                    # where cos a = (L'^2 + s^2) / (2 L' d) and L' = min(length, s).
                    s2 = d2 - radius * radius
                    reach = min(length, math.sqrt(s2))
                    cos_a = (reach * reach + s2) / (2.0 * reach * math.sqrt(d2))
                    half = math.acos(min(cos_a, 1.0))
                    mid = _atan2_near(wy, wx) - offset
                    if not _decided(mid - half, mid + half, h, tolerance):
                        mid = math.atan2(wy, wx) - offset
                    if not marked:
                        runs[:] = 0
                        marked = True
                    _mark_interval(runs, mid - half, mid + half, h, n)
        row = out_rows[r]
        if not marked:
            out[row, :] = False
            continue
        held = 0
        for k in range(n):
            held += runs[k]
            out[row, k] = held > 0


def blocked_directions(starts: np.ndarray, ends: np.ndarray, centres: np.ndarray,
                       radius: float, origins: np.ndarray, offsets: np.ndarray, length: float,
                       resolution: int, out: np.ndarray | None = None,
                       out_rows: np.ndarray | None = None) -> np.ndarray:
    """Return which cells of a link's joint angle make it meet the obstacles, (R, N) bool.

    Row ``r``: a segment of ``length`` from ``origins[r]`` (outside every obstacle) at the
    absolute direction ``offsets[r] + theta``, ``theta`` the centre ``(k + 1/2) 2pi / N`` of
    cell ``k``. Each edge blocks the directions toward its part within reach (an interval
    narrower than pi), each disc of ``radius`` the directions within ``arcsin(r / d)`` of its
    centre (fewer when it is only partly within reach); a cell is blocked when its centre lies
    in any interval, ends included. A row meets only the pieces of a grid's cells within
    ``length`` of its origin (`_grid_of`: built once a call, at most 32 x 32 cells, its memory
    bounded by the pieces').

    Parameters
    ----------
    starts, ends : ndarray, shape (E, 2)
        Edges of nonzero length.
    centres : ndarray, shape (V, 2)
        Disc centres (V may be 0).
    radius : float
        The discs' radius.
    origins : ndarray, shape (R, 2)
    offsets : ndarray, shape (R,)
        Radians added to each row's joint angle to give the absolute direction.
    length : float
    resolution : int
        ``N``, cells per turn.
    out : ndarray of bool, shape (M, N), optional
        Written in place and returned instead: row ``r`` into ``out[out_rows[r]]`` (the rows
        of an occupancy map, whose other rows are left as they are).
    out_rows : ndarray of int, shape (R,), optional
        Distinct rows of ``out``; required with it.
    """
    starts, ends, centres = _f64(starts), _f64(ends), _f64(centres)
    origins, offsets = _f64(origins), _f64(offsets)
    rows, n, length, radius = origins.shape[0], int(resolution), float(length), float(radius)
    if out is None:
        out = np.empty((rows, n), dtype=np.bool_)
        out_rows = np.arange(rows)
    out_rows = np.require(out_rows, dtype=np.int64, requirements=["C"])
    if rows == 0:
        return out
    frame = _frame_of(origins, length)
    edge_boxes = np.concatenate([np.minimum(starts, ends), np.maximum(starts, ends)], axis=1)
    disc_boxes = np.concatenate([centres - radius, centres + radius], axis=1)
    grids = (*_grid_of(edge_boxes, *frame), *_grid_of(disc_boxes, *frame))
    args = (starts, ends, centres, radius, origins, offsets, length, n, *frame[:2], *grids,
            out, out_rows)
    if rows < SPLIT_ROWS:
        _blocked_directions(*args, 0, 1)
        return out
    # Alternate blocks of rows on two cores: the kernel releases the GIL.
    other = _pool().submit(_blocked_directions, *args, 1, 2)
    _blocked_directions(*args, 0, 2)
    other.result()
    return out


@numba.njit(cache=True)
def _free_rows(blocked: np.ndarray, joints: np.ndarray, absolute: np.ndarray,
               index: np.ndarray, length: float,
               n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    count = 0
    for r in range(blocked.shape[0]):
        for k in range(n):
            count += not blocked[r, k]
    out_joints = np.empty((count, 2))
    out_absolute = np.empty(count)
    out_index = np.empty(count, dtype=np.int64)
    h = 2.0 * math.pi / n
    cos_c = np.empty(n)
    sin_c = np.empty(n)
    for k in range(n):
        cos_c[k], sin_c[k] = math.cos((k + 0.5) * h), math.sin((k + 0.5) * h)
    m = 0
    for r in range(blocked.shape[0]):
        cos_a, sin_a = math.cos(absolute[r]), math.sin(absolute[r])
        for k in range(n):
            if blocked[r, k]:
                continue
            out_absolute[m] = absolute[r] + (k + 0.5) * h
            # cos and sin of the sum from those of its terms
            out_joints[m, 0] = joints[r, 0] + length * (cos_a * cos_c[k] - sin_a * sin_c[k])
            out_joints[m, 1] = joints[r, 1] + length * (sin_a * cos_c[k] + cos_a * sin_c[k])
            out_index[m] = index[r] * n + k
            m += 1
    return out_joints, out_absolute, out_index


def free_rows(blocked: np.ndarray, joints: np.ndarray, absolute: np.ndarray, index: np.ndarray,
              length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the rows of the next link from a link's free cells (`blocked_directions`).

    Parameters
    ----------
    blocked : ndarray of bool, shape (R, N)
        A link's blocked cells, row ``r`` starting at ``joints[r]`` with its predecessor at
        the absolute angle ``absolute[r]`` (radians), the row's flat cell ``index[r]``.
    joints : ndarray, shape (R, 2)
    absolute : ndarray, shape (R,)
    index : ndarray of int, shape (R,)
    length : float
        The link's length.

    Returns
    -------
    joints, absolute, index : ndarray, shapes (F, 2), (F,), (F,)
        For each of the F free cells ``(r, k)`` in order: the link's far end, its absolute
        angle ``absolute[r] + (k + 1/2) 2pi / N``, and the flat cell ``index[r] * N + k``.
    """
    return _free_rows(np.require(blocked, dtype=np.bool_, requirements=["C"]), _f64(joints),
                      _f64(absolute), np.require(index, dtype=np.int64, requirements=["C"]),
                      float(length), blocked.shape[1])


#: `blocked_directions` splits its rows between two threads from this many rows on (the
#: last link of a three-link map at 128^3 has about 10,000); below it a thread's hand-over
#: costs about what it saves (tried on the 512 rows of a two-link map: no gain).
SPLIT_ROWS = 4096
_POOLS: dict[int, ThreadPoolExecutor] = {}


def _pool() -> ThreadPoolExecutor:
    """Return this process's pool of one thread (a forked child makes its own)."""
    pid = os.getpid()
    if pid not in _POOLS:
        _POOLS.clear()  # a parent's thread does not live on in a forked child
        _POOLS[pid] = ThreadPoolExecutor(max_workers=1, thread_name_prefix="cspace-map")
    return _POOLS[pid]


def warm_up() -> None:
    """Compile the kernels, or load them from numba's cache, now rather than at first use.

    Call it before timing anything and before forking workers: a child process then inherits
    the compiled code instead of compiling it within its own time limit.
    """
    edges = np.array([[1.0, -1.0, 1.0, 1.0]])
    lengths, coefficients = np.ones(2), np.array([[2.0, 1.0], [0.0, 1.0]])
    segment_clearances(np.zeros((1, 3, 2)), edges)
    configuration_clearances(np.zeros((1, 2)), lengths, 0.0, edges)
    motions_are_free(np.zeros((1, 2)), np.full((1, 2), 0.1), lengths, 0.0, coefficients, edges,
                     1e-5, 0.1, 48)
    mark_free_ball(np.full((4, 4), -1, dtype=np.int8), np.zeros(2, dtype=int),
                   np.ones(2, dtype=int), np.zeros(2), coefficients, np.zeros(2))
    blocked = blocked_directions(edges[:, :2], edges[:, 2:], edges[:, :2], 0.1,
                                 np.zeros((1, 2)), np.zeros(1), 1.0, 8)
    free_rows(blocked, np.zeros((1, 2)), np.zeros(1), np.zeros(1, dtype=np.int64), 1.0)
