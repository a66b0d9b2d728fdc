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
           "configuration_clearances", "edges_of", "link_clearances_at", "mark_free_ball",
           "motions_are_free", "motions_of", "segment_clearances", "warm_up"]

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


@numba.njit(cache=True, nogil=True)
def _blocked_directions(starts: np.ndarray, ends: np.ndarray, centres: np.ndarray,
                        radius: float, origins: np.ndarray, offsets: np.ndarray, length: float,
                        n: int, out: np.ndarray) -> None:
    # Writes row r of the result into out[r] (shape (R, n)).
    h = 2.0 * math.pi / n
    runs = np.empty(n + 1, dtype=np.int64)
    for r in range(origins.shape[0]):
        runs[:] = 0
        ox, oy, offset = origins[r, 0], origins[r, 1], offsets[r]
        for e in range(starts.shape[0]):
            ex, ey = ends[e, 0] - starts[e, 0], ends[e, 1] - starts[e, 1]
            ee = ex * ex + ey * ey
            wx, wy = starts[e, 0] - ox, starts[e, 1] - oy
            we = wx * ex + wy * ey
            disc = we * we - ee * (wx * wx + wy * wy - length * length)
            if disc < 0.0:
                continue
            # The edge's points within reach are A + u (B - A) for u in [u_lo, u_hi] of [0, 1].
            root = math.sqrt(disc)
            u_lo = max((-we - root) / ee, 0.0)
            u_hi = min((-we + root) / ee, 1.0)
            if u_lo > u_hi:
                continue
            lo_x, lo_y = wx + u_lo * ex, wy + u_lo * ey
            hi_x, hi_y = wx + u_hi * ex, wy + u_hi * ey
            cross = lo_x * hi_y - lo_y * hi_x
            half = 0.5 * math.atan2(abs(cross), lo_x * hi_x + lo_y * hi_y)
            mid = math.atan2(lo_y, lo_x) + math.copysign(half, cross) - offset
            _mark_interval(runs, mid - half, mid + half, h, n)
        for c in range(centres.shape[0]):
            wx, wy = centres[c, 0] - ox, centres[c, 1] - oy
            d2 = wx * wx + wy * wy
            if math.sqrt(d2) - radius > length:
                continue
            # With d the distance to the centre and s = sqrt(d^2 - r^2) the tangent length, the
            # segment meets the disc within a of the centre's direction, where
            # cos a = (L'^2 + s^2) / (2 L' d) and L' = min(length, s).
            s2 = d2 - radius * radius
            reach = min(length, math.sqrt(s2))
            cos_a = (reach * reach + s2) / (2.0 * reach * math.sqrt(d2))
            half = math.acos(min(cos_a, 1.0))
            mid = math.atan2(wy, wx) - offset
            _mark_interval(runs, mid - half, mid + half, h, n)
        held = 0
        for k in range(n):
            held += runs[k]
            out[r, k] = held > 0


def blocked_directions(starts: np.ndarray, ends: np.ndarray, centres: np.ndarray,
                       radius: float, origins: np.ndarray, offsets: np.ndarray, length: float,
                       resolution: int) -> np.ndarray:
    """Return which cells of a link's joint angle make it meet the obstacles, (R, N) bool.

    Row ``r``: a segment of ``length`` from ``origins[r]`` (outside every obstacle) at the
    absolute direction ``offsets[r] + theta``, ``theta`` the centre ``(k + 1/2) 2pi / N`` of
    cell ``k``. Each edge blocks the directions toward its part within reach (an interval
    narrower than pi), each disc of ``radius`` the directions within ``arcsin(r / d)`` of its
    centre (fewer when it is only partly within reach); a cell is blocked when its centre lies
    in any interval, ends included.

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
    """
    args = (_f64(starts), _f64(ends), _f64(centres), float(radius))
    origins, offsets = _f64(origins), _f64(offsets)
    rows, n = origins.shape[0], int(resolution)
    out = np.empty((rows, n), dtype=np.bool_)
    if rows < SPLIT_ROWS:
        _blocked_directions(*args, origins, offsets, float(length), n, out)
        return out
    half = rows // 2  # the two halves on two cores: the kernel releases the GIL
    other = _pool().submit(_blocked_directions, *args, origins[half:], offsets[half:],
                           float(length), n, out[half:])
    _blocked_directions(*args, origins[:half], offsets[:half], float(length), n, out[:half])
    other.result()
    return out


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
    blocked_directions(edges[:, :2], edges[:, 2:], edges[:, :2], 0.1, np.zeros((1, 2)),
                       np.zeros(1), 1.0, 8)
