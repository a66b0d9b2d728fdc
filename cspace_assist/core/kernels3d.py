"""Compiled distance kernels of spatial arms: capsules against boxes and capsules (numba).

Most arms' collision models are capsules (the bundled ones are; a sphere is a capsule of
length 0), and most scenes' obstacles boxes, spheres and capsules. For these shapes the
distances run compiled, over many configurations at once: the chain's forward kinematics
(`chain_frames`), each capsule's axis in the world, and the exact distance from each axis
segment to each box (`segment_box_distance`: the squared distance to a box is a quadratic of
the segment's parameter between the places where the segment crosses the box's face planes,
so its minimum is found exactly on each piece) and to each other capsule's axis
(`segment_segment_distance`). A capsule's distance is its axis's less the radii; contact (at
most 0) counts as collision. The other shapes (cylinders, meshes) are FCL's
(`cspace_assist.core.collision3d`), which is the tests' oracle for these kernels.

Compiled on first use and cached on disk beside this module (numba's ``cache=True``), as
`cspace_assist.core.kernels` is.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["arm_distances", "arm_touches", "axis_depths", "certify_motion", "chain_frames",
           "segment_box_distance", "segment_segment_distance"]


@numba.njit(cache=True, nogil=True)
def chain_frames(origins: np.ndarray, axes: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Return each joint's child link's frame in the root's, (M, J, 4, 4), for M configurations.

    ``origins`` (J, 4, 4): each joint's child frame in its parent's at angle 0; ``axes``
    (J, 3): its unit axis (zeros for a fixed joint); ``angles`` (M, J) radians, one per joint
    of the chain (fixed joints' ignored).
    """
    m_count, j_count = angles.shape
    frames = np.empty((m_count, j_count + 1, 4, 4))
    scratch = np.empty((3, 4, 4))
    for m in range(m_count):
        _frames_into(origins, axes, angles[m], frames[m], scratch)
    return frames[:, :j_count]


@numba.njit(cache=True, nogil=True)
def _frames_into(origins: np.ndarray, axes: np.ndarray, angles: np.ndarray,
                 frames: np.ndarray, scratch: np.ndarray, first: int = 0) -> None:
    """Write one configuration's link frames (`chain_frames`) into ``frames`` (J, 4, 4).

    ``angles`` (J,); ``scratch`` (3, 4, 4): room. Each frame is its parent's times the
    joint's origin, turned about the joint's axis (Rodrigues) where it has one. From joint
    ``first`` on: the frames before it are kept (their angles unchanged).
    """
    moved, turn = scratch[1], scratch[2]
    turn[:] = 0.0
    turn[3, 3] = 1.0
    for j in range(first, angles.shape[0]):
        here = frames[j]
        if j == 0:
            here[:] = origins[0]
        else:
            _times(frames[j - 1], origins[j], here)
        x, y, z = axes[j, 0], axes[j, 1], axes[j, 2]
        if x != 0.0 or y != 0.0 or z != 0.0:
            c, s = math.cos(angles[j]), math.sin(angles[j])
            t = 1.0 - c  # Rodrigues' rotation about (x, y, z)
            turn[0, 0], turn[0, 1], turn[0, 2] = c + x * x * t, x * y * t - z * s, \
                x * z * t + y * s
            turn[1, 0], turn[1, 1], turn[1, 2] = y * x * t + z * s, c + y * y * t, \
                y * z * t - x * s
            turn[2, 0], turn[2, 1], turn[2, 2] = z * x * t - y * s, z * y * t + x * s, \
                c + z * z * t
            _times(here, turn, moved)
            for a in range(3):
                for b in range(3):  # the turn leaves the position (column 3) as it was
                    here[a, b] = moved[a, b]


@numba.njit(cache=True, nogil=True)
def _times(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Write the product of two rigid transforms ``a @ b`` (4, 4) into ``out``."""
    for i in range(3):
        for j in range(4):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
        out[i, 3] += a[i, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@numba.njit(cache=True, nogil=True)
def segment_box_distance(p: np.ndarray, d: np.ndarray, half: np.ndarray,
                         cuts: np.ndarray) -> float:
    """Return the distance from the segment ``p + t d`` (t in [0, 1]) to a box, exactly.

    The box is centred at the origin, its faces at ``+-half`` (3,) along the axes. Between
    two places where the segment crosses a face plane each coordinate is inside its slab or
    beyond one face for the whole piece, so the squared distance there is a quadratic of t:
    its minimum on each piece is the segment's. ``cuts`` (8,): room for the pieces' ends.
    """
    cuts[0] = 0.0
    count = 1
    for i in range(3):
        if d[i] != 0.0:
            for face in (-half[i], half[i]):
                t = (face - p[i]) / d[i]
                if 0.0 < t < 1.0:
                    k = count  # kept in order as they come (at most six)
                    while k > 0 and cuts[k - 1] > t:
                        cuts[k] = cuts[k - 1]
                        k -= 1
                    cuts[k] = t
                    count += 1
    cuts[count] = 1.0
    count += 1
    best = math.inf
    for k in range(count - 1):
        t0, t1 = cuts[k], cuts[k + 1]
        middle = 0.5 * (t0 + t1)
        a = b = c = 0.0
        for i in range(3):
            x = p[i] + middle * d[i]
            if x > half[i]:
                e = p[i] - half[i]
            elif x < -half[i]:
                e = p[i] + half[i]
            else:
                continue
            a += d[i] * d[i]
            b += 2.0 * d[i] * e
            c += e * e
        t = t0
        if a > 0.0:
            t = min(max(-b / (2.0 * a), t0), t1)
        best = min(best, (a * t + b) * t + c)
    return math.sqrt(max(best, 0.0))


@numba.njit(cache=True, nogil=True)
def segment_segment_distance(p1: np.ndarray, q1: np.ndarray, p2: np.ndarray,
                             q2: np.ndarray) -> float:
    """Return the distance between the segments ``p1 q1`` and ``p2 q2`` (3,) (points allowed).

    The closest points by the classic clamped solution (Ericson, Real-Time Collision
    Detection, 5.1.9).
    """
    d1x, d1y, d1z = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d2x, d2y, d2z = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    eps = 1e-18
    if a <= eps and e <= eps:
        s = t = 0.0
    elif a <= eps:
        s, t = 0.0, min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= eps:
            s, t = min(max(-c / a, 0.0), 1.0), 0.0
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = min(max((b * f - c * e) / denom, 0.0), 1.0) if denom > eps * a * e else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = min(max(-c / a, 0.0), 1.0), 0.0
            elif t > 1.0:
                s, t = min(max((b - c) / a, 0.0), 1.0), 1.0
    gx = rx + d1x * s - d2x * t
    gy = ry + d1y * s - d2y * t
    gz = rz + d1z * s - d2z * t
    return math.sqrt(gx * gx + gy * gy + gz * gz)


@numba.njit(cache=True, nogil=True)
def _distances_at(frames: np.ndarray, capsule_link: np.ndarray, capsule_ends: np.ndarray,
                  capsule_radius: np.ndarray, box_inverse: np.ndarray, box_half: np.ndarray,
                  round_ends: np.ndarray, round_radius: np.ndarray, pairs: np.ndarray,
                  obstacles: np.ndarray, between: np.ndarray, ends: np.ndarray,
                  scratch: np.ndarray, enough: np.ndarray) -> None:
    """Write one configuration's distances into ``obstacles`` (K,) and ``between`` (P,).

    ``frames`` (L, 4, 4) the links'; ``ends`` (K, 2, 3) and ``scratch`` (3, 8): room. See
    `arm_distances`. A box whose enclosing ball is more than ``enough[k]`` metres from
    capsule ``k``'s axis is not measured: the balls' gap stands for its distance, a lower
    bound (``enough`` inf: every distance exact, as `arm_distances` gives them).
    """
    start, along, cuts = scratch[0, :3], scratch[1, :3], scratch[2]
    for k in range(capsule_link.shape[0]):
        frame = frames[capsule_link[k]]
        for e in range(2):
            for i in range(3):
                ends[k, e, i] = (frame[i, 0] * capsule_ends[k, e, 0] + frame[i, 1]
                                 * capsule_ends[k, e, 1] + frame[i, 2]
                                 * capsule_ends[k, e, 2] + frame[i, 3])
        best = math.inf
        half_length = 0.5 * math.sqrt((ends[k, 1, 0] - ends[k, 0, 0]) ** 2
                                      + (ends[k, 1, 1] - ends[k, 0, 1]) ** 2
                                      + (ends[k, 1, 2] - ends[k, 0, 2]) ** 2)
        for b in range(box_inverse.shape[0]):
            inverse = box_inverse[b]
            # A box whose enclosing ball is farther than the nearest so far is skipped.
            for i in range(3):  # the axis's middle in the box's frame
                start[i] = (inverse[i, 0] * (ends[k, 0, 0] + ends[k, 1, 0])
                            + inverse[i, 1] * (ends[k, 0, 1] + ends[k, 1, 1])
                            + inverse[i, 2] * (ends[k, 0, 2] + ends[k, 1, 2])) * 0.5 \
                    + inverse[i, 3]
            gap = math.sqrt(start[0] ** 2 + start[1] ** 2 + start[2] ** 2) - half_length - \
                math.sqrt(box_half[b, 0] ** 2 + box_half[b, 1] ** 2 + box_half[b, 2] ** 2)
            if gap >= best:
                continue
            if gap > enough[k]:  # far enough: the lower bound serves
                best = gap
                continue
            for i in range(3):  # the axis in the box's frame
                start[i] = (inverse[i, 0] * ends[k, 0, 0] + inverse[i, 1] * ends[k, 0, 1]
                            + inverse[i, 2] * ends[k, 0, 2] + inverse[i, 3])
                along[i] = (inverse[i, 0] * (ends[k, 1, 0] - ends[k, 0, 0])
                            + inverse[i, 1] * (ends[k, 1, 1] - ends[k, 0, 1])
                            + inverse[i, 2] * (ends[k, 1, 2] - ends[k, 0, 2]))
            best = min(best, segment_box_distance(start, along, box_half[b], cuts))
        for r in range(round_ends.shape[0]):
            best = min(best, segment_segment_distance(
                ends[k, 0], ends[k, 1], round_ends[r, 0], round_ends[r, 1]) - round_radius[r])
        obstacles[k] = best - capsule_radius[k]
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        between[p] = segment_segment_distance(ends[i, 0], ends[i, 1], ends[j, 0],
                                              ends[j, 1]) - capsule_radius[i] - capsule_radius[j]


@numba.njit(cache=True, nogil=True)
def arm_distances(frames: np.ndarray, capsule_link: np.ndarray, capsule_ends: np.ndarray,
                  capsule_radius: np.ndarray, box_inverse: np.ndarray, box_half: np.ndarray,
                  round_ends: np.ndarray, round_radius: np.ndarray,
                  pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return each capsule's distance to the obstacles and each pair's, for M configurations.

    Parameters
    ----------
    frames : ndarray, shape (M, L, 4, 4)
        Each link's frame in the world's (`chain_frames`, the root's identity appended).
    capsule_link : ndarray of int, shape (K,)
        The link each capsule is on.
    capsule_ends : ndarray, shape (K, 2, 3)
        Its axis's ends in its link's frame, metres.
    capsule_radius : ndarray, shape (K,)
    box_inverse : ndarray, shape (B, 4, 4)
        Each box obstacle's world-to-box transform.
    box_half : ndarray, shape (B, 3)
        Its half extents.
    round_ends : ndarray, shape (S, 2, 3)
        The sphere and capsule obstacles' axes in the world (a sphere's two ends one point).
    round_radius : ndarray, shape (S,)
    pairs : ndarray of int, shape (P, 2)
        The capsule pairs checked against each other.

    Returns
    -------
    obstacles : ndarray, shape (M, K)
        Each capsule's distance to the nearest of these obstacles, less its radius (inf
        without obstacles); at most 0 in contact.
    between : ndarray, shape (M, P)
        Each pair's distance less both radii.
    """
    m_count, k_count = frames.shape[0], capsule_link.shape[0]
    obstacles = np.empty((m_count, k_count))
    between = np.empty((m_count, pairs.shape[0]))
    ends, scratch = np.empty((k_count, 2, 3)), np.empty((3, 8))
    exact = np.full(k_count, math.inf)
    for m in range(m_count):
        _distances_at(frames[m], capsule_link, capsule_ends, capsule_radius, box_inverse,
                      box_half, round_ends, round_radius, pairs, obstacles[m], between[m],
                      ends, scratch, exact)
    return obstacles, between


@numba.njit(cache=True, nogil=True)
def _capsule_touches(k: int, frame: np.ndarray, capsule_ends: np.ndarray, reach: float,
                     box_inverse: np.ndarray, box_half: np.ndarray, centre: np.ndarray,
                     ball: np.ndarray, round_ends: np.ndarray, round_radius: np.ndarray,
                     ends: np.ndarray, middle: np.ndarray, half_length: np.ndarray,
                     start: np.ndarray, along: np.ndarray, cuts: np.ndarray) -> bool:
    """Place capsule ``k`` by its link's ``frame``; return whether it touches an obstacle.

    ``reach`` its radius and the padding; ``centre`` (B, 3) and ``ball`` (B,) each box's
    enclosing ball in the world; ``ends``, ``middle`` and ``half_length`` are written (the
    capsule's axis in the world, for the pairs); the rest is room (`arm_touches`).
    """
    for e in range(2):
        for i in range(3):
            ends[k, e, i] = (frame[i, 0] * capsule_ends[k, e, 0] + frame[i, 1]
                             * capsule_ends[k, e, 1] + frame[i, 2]
                             * capsule_ends[k, e, 2] + frame[i, 3])
    for i in range(3):
        middle[k, i] = 0.5 * (ends[k, 0, i] + ends[k, 1, i])
    half_length[k] = 0.5 * math.sqrt((ends[k, 1, 0] - ends[k, 0, 0]) ** 2
                                     + (ends[k, 1, 1] - ends[k, 0, 1]) ** 2
                                     + (ends[k, 1, 2] - ends[k, 0, 2]) ** 2)
    for b in range(box_inverse.shape[0]):
        if (math.sqrt((middle[k, 0] - centre[b, 0]) ** 2 + (middle[k, 1] - centre[b, 1]) ** 2
                      + (middle[k, 2] - centre[b, 2]) ** 2)
                - half_length[k] - ball[b] > reach):
            continue  # the balls round them are apart
        inverse = box_inverse[b]
        for i in range(3):
            start[i] = (inverse[i, 0] * ends[k, 0, 0] + inverse[i, 1] * ends[k, 0, 1]
                        + inverse[i, 2] * ends[k, 0, 2] + inverse[i, 3])
            along[i] = (inverse[i, 0] * (ends[k, 1, 0] - ends[k, 0, 0])
                        + inverse[i, 1] * (ends[k, 1, 1] - ends[k, 0, 1])
                        + inverse[i, 2] * (ends[k, 1, 2] - ends[k, 0, 2]))
        if segment_box_distance(start, along, box_half[b], cuts) <= reach:
            return True
    for r in range(round_ends.shape[0]):
        if segment_segment_distance(ends[k, 0], ends[k, 1], round_ends[r, 0],
                                    round_ends[r, 1]) <= round_radius[r] + reach:
            return True
    return False


@numba.njit(cache=True, nogil=True)
def arm_touches(angles: np.ndarray, origins: np.ndarray, axes: np.ndarray,
                capsule_link: np.ndarray, capsule_ends: np.ndarray, capsule_radius: np.ndarray,
                box_inverse: np.ndarray, box_half: np.ndarray, round_ends: np.ndarray,
                round_radius: np.ndarray, pairs: np.ndarray, padding: float) -> np.ndarray:
    """Return whether the arm touches anything at each of M configurations, (M,) bool.

    ``angles`` (M, J) every joint of the chain's, ``origins`` and ``axes`` as `chain_frames`
    takes them (each configuration's frames made here, the root's the identity), the shapes
    as `arm_distances` takes them, ``padding`` metres added to every capsule. The same exact
    distances, compared with the radii as they come: a configuration stops at its first
    contact, and a shape whose enclosing ball clears another's is not measured (the map's
    test, where most blocked cells touch at once and most pairs are far apart).
    """
    m_count, j_count, k_count = angles.shape[0], angles.shape[1], capsule_link.shape[0]
    touches = np.zeros(m_count, dtype=np.bool_)
    frame_set, room = np.empty((j_count + 1, 4, 4)), np.empty((3, 4, 4))
    frame_set[j_count] = np.eye(4)
    ends, scratch = np.empty((k_count, 2, 3)), np.empty((3, 8))
    middle, half_length = np.empty((k_count, 3)), np.empty(k_count)
    start, along, cuts = scratch[0, :3], scratch[1, :3], scratch[2]
    b_count = box_inverse.shape[0]
    centre, ball = np.empty((b_count, 3)), np.empty(b_count)  # each box's enclosing ball
    for b in range(b_count):
        inverse = box_inverse[b]
        for i in range(3):  # the box's centre in the world: -R^T t of its inverse
            centre[b, i] = -(inverse[0, i] * inverse[0, 3] + inverse[1, i] * inverse[1, 3]
                             + inverse[2, i] * inverse[2, 3])
        ball[b] = math.sqrt(box_half[b, 0] ** 2 + box_half[b, 1] ** 2 + box_half[b, 2] ** 2)
    # Across configurations that share their first joints' angles (a map's row), the links
    # before the first joint that changed stay where they were, and so does what their
    # capsules touch: each capsule is measured again only when its link moved (``known``).
    known, hit = np.zeros(k_count, dtype=np.bool_), np.zeros(k_count, dtype=np.bool_)
    last = np.full(j_count, np.nan)
    for m in range(m_count):
        first = j_count
        for j in range(j_count):
            if angles[m, j] != last[j]:
                first = j
                break
        if first < j_count:
            _frames_into(origins, axes, angles[m], frame_set, room, first)
            for j in range(first, j_count):
                last[j] = angles[m, j]
            for k in range(k_count):
                if first <= capsule_link[k] < j_count:
                    known[k] = False
        touching = False
        for k in range(k_count):
            if not known[k]:
                hit[k] = _capsule_touches(k, frame_set[capsule_link[k]], capsule_ends,
                                          capsule_radius[k] + padding, box_inverse, box_half,
                                          centre, ball, round_ends, round_radius, ends,
                                          middle, half_length, start, along, cuts)
                known[k] = True
            if hit[k]:
                touching = True
                break
        if not touching:
            for p in range(pairs.shape[0]):
                i, j = pairs[p, 0], pairs[p, 1]
                reach = capsule_radius[i] + capsule_radius[j] + 2.0 * padding
                gap = math.sqrt((middle[i, 0] - middle[j, 0]) ** 2
                                + (middle[i, 1] - middle[j, 1]) ** 2
                                + (middle[i, 2] - middle[j, 2]) ** 2)
                if gap - half_length[i] - half_length[j] > reach:
                    continue
                if segment_segment_distance(ends[i, 0], ends[i, 1], ends[j, 0],
                                            ends[j, 1]) <= reach:
                    touching = True
                    break
        touches[m] = touching
    return touches


@numba.njit(cache=True, nogil=True)
def axis_depths(frames: np.ndarray, capsule_link: np.ndarray, capsule_ends: np.ndarray,
                planes: np.ndarray, samples: int) -> np.ndarray:
    """Return how deep each capsule's axis reaches into a convex obstacle, (M, K) metres.

    ``frames``, ``capsule_link`` and ``capsule_ends`` as `arm_distances` takes them;
    ``planes`` (O, F, 4): each convex obstacle's faces in the world, ``n . x + d <= 0``
    inside with ``n`` a unit normal (a face ``(0, 0, 0, -inf)`` pads). Of ``samples`` points
    evenly along each axis (its ends among them), the largest distance from a point inside
    an obstacle to its nearest face (0: none inside). A point that deep moves that far
    before it leaves the obstacle.
    """
    m_count, k_count = frames.shape[0], capsule_link.shape[0]
    depths = np.zeros((m_count, k_count))
    point, world = np.empty(3), np.empty(3)
    for m in range(m_count):
        for k in range(k_count):
            frame = frames[m, capsule_link[k]]
            best = 0.0
            for j in range(samples):
                t = j / (samples - 1)
                for i in range(3):  # in the link's frame
                    point[i] = capsule_ends[k, 0, i] + t * (capsule_ends[k, 1, i]
                                                            - capsule_ends[k, 0, i])
                for i in range(3):
                    world[i] = (frame[i, 0] * point[0] + frame[i, 1] * point[1]
                                + frame[i, 2] * point[2] + frame[i, 3])
                for o in range(planes.shape[0]):
                    depth = math.inf
                    for f in range(planes.shape[1]):
                        depth = min(depth, -(planes[o, f, 0] * world[0]
                                             + planes[o, f, 1] * world[1]
                                             + planes[o, f, 2] * world[2] + planes[o, f, 3]))
                    best = max(best, depth)
            depths[m, k] = best
    return depths


@numba.njit(cache=True, nogil=True)
def certify_motion(a: np.ndarray, b: np.ndarray, origins: np.ndarray, axes: np.ndarray,
                   moving: np.ndarray, reach: np.ndarray, capsule_link: np.ndarray,
                   capsule_ends: np.ndarray, capsule_radius: np.ndarray,
                   box_inverse: np.ndarray, box_half: np.ndarray, round_ends: np.ndarray,
                   round_radius: np.ndarray, pairs: np.ndarray, pair_reach: np.ndarray,
                   padding: float, smallest: float) -> bool:
    """Return whether the motion from ``a`` to ``b`` (J,) is certified, all compiled.

    ``a``, ``b``: every joint of the chain's angles (held ones equal); ``moving`` (M,) the
    moving joints' places; ``reach`` (M, J) `reach_table`; ``pair_reach`` (P, M) the pairs'
    relative reach; the shapes as `arm_distances` takes them, the root link index J. The rule
    of `cspace_assist.core.collision3d.Collider.segment_is_free`: from the motion's start,
    advance by the share of the motion that every capsule's clearance (less ``padding``)
    and every pair's cover, at least ``smallest`` of it (refused otherwise), up to its end,
    which must be free. A box farther from a capsule than the rest of the motion can bring
    it is not measured exactly: the gap between their enclosing balls, a lower bound of the
    distance, serves (the step is the same: the rest of the motion).
    """
    j_count, k_count, p_count = a.shape[0], capsule_link.shape[0], pairs.shape[0]
    frames = np.empty((j_count + 1, 4, 4))
    frames[j_count] = np.eye(4)
    angles, room = np.empty(j_count), np.empty((3, 4, 4))
    obstacles, between = np.empty(k_count), np.empty(p_count)
    ends, scratch = np.empty((k_count, 2, 3)), np.empty((3, 8))
    change = np.empty(moving.shape[0])
    for m in range(moving.shape[0]):
        change[m] = abs(b[moving[m]] - a[moving[m]])
    capsule_bound, pair_bound = np.zeros(k_count), np.zeros(p_count)
    for k in range(k_count):  # how far each can move over the whole motion
        if capsule_link[k] < j_count:
            for m in range(moving.shape[0]):
                capsule_bound[k] += change[m] * reach[m, capsule_link[k]]
    for p in range(p_count):
        for m in range(moving.shape[0]):
            pair_bound[p] += change[m] * pair_reach[p, m]
    enough = np.empty(k_count)
    s = 0.0
    while True:
        for j in range(j_count):
            angles[j] = a[j] + s * (b[j] - a[j])
        _frames_into(origins, axes, angles, frames, room)
        for k in range(k_count):  # a box farther than the rest of the motion can bring it
            enough[k] = capsule_bound[k] * (1.0 - s) + capsule_radius[k] + padding
        _distances_at(frames, capsule_link, capsule_ends, capsule_radius, box_inverse,
                      box_half, round_ends, round_radius, pairs, obstacles, between, ends,
                      scratch, enough)
        share = math.inf
        for k in range(k_count):
            clearance = obstacles[k] - padding
            if clearance <= 0.0:
                return False
            if capsule_bound[k] > 0.0:
                share = min(share, clearance / capsule_bound[k])
        for p in range(p_count):
            clearance = between[p] - 2.0 * padding
            if clearance <= 0.0:
                return False
            if pair_bound[p] > 0.0:
                share = min(share, clearance / pair_bound[p])
        if s >= 1.0:
            return True
        if share < smallest:
            return False
        s = min(1.0, s + share)
