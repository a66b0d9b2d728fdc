"""Bug's boundary walk in a scene, compiled (numba): the same walk, the same moves.

`planners.bug_follow.follow_boundary` follows a boundary on the lattice of step ``h`` anchored at
the hit point, asking the scene's sensor (`planners.bug_sensors.SceneSensor`) at every step for the
first certified move among eight, and for Bug2 whether to leave on its M-line; in Python each
step costs tens of microseconds. Here the whole walk runs compiled with the sensor's rule and
Bug2's leave rule, also in the mirror (the obstacle on the left), in the same arithmetic:
each end's clearance (`cspace_assist.core.kernels.link_clearances_at`), the covering test of
the two ends' reaches, the midpoint's when they leave a gap, and the full certificate
(`cspace_assist.core.kernels.certify_motions`) for a move still unsure; so it takes the same
moves (the tests compare the two walks). Clearances are kept per point of the half-step
lattice (the lattice points and the midpoints of moves) in a hash table, read only when a
move is tested: ``queries`` counts those reads and the full checks.

The walk runs in chunks of at most `CHUNK_STEPS` steps so that the caller can keep its time
limit between them; what it has seen is kept in a `BoundaryWalk` between chunks, in hash
tables of plain arrays (open addressing, linear probing), which cost nothing to pass in and
out of compiled code (numba's typed dictionaries cost about 0.3 s a process to box).

Bounds: a table holds at most `_ENTRIES_PER_STEP` keys a step (about three in practice) at
a load of at most one half, and a walk takes at most the budget's steps (`planners.bug`:
2,000,000 by default, and its time limit); a chunk's arrays hold `CHUNK_STEPS` cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from cspace_assist.core.kernels import certify_motions, link_clearances_at

__all__ = ["CHUNK_STEPS", "CLOSED", "ENCLOSED", "GOING", "LEFT", "MOVES", "SCAN", "SPENT",
           "BoundaryWalk", "walk_chunk", "warm_up"]

#: Steps a chunk takes at most (a few milliseconds) before the caller checks its time limit.
CHUNK_STEPS = 4096
#: Entries a step adds to the tables at most: eight ends, eight midpoints, one walk state.
_ENTRIES_PER_STEP = 17
#: An empty slot of a hash table (every key is >= 0).
_EMPTY = -1
#: The eight lattice moves, counter-clockwise from +theta1 (both walks').
MOVES = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)],
                 dtype=np.int64)
#: Scan order relative to the last move: 90 degrees right first, then counter-clockwise.
SCAN = np.array([-2, -1, 0, 1, 2, 3, 4, 5], dtype=np.int64)
#: Outcomes of a chunk.
GOING, CLOSED, ENCLOSED, SPENT, LEFT = 0, 1, 2, 3, 4


@dataclass
class _Table:
    """A hash table of int64 keys >= 0 to rows of ``values``; ``count`` keys held."""

    keys: np.ndarray
    values: np.ndarray
    count: int = 0

    @classmethod
    def empty(cls, capacity: int, width: int, dtype: type) -> _Table:
        return cls(np.full(capacity, _EMPTY, dtype=np.int64), np.zeros((capacity, width), dtype))

    def reserve(self, more: int) -> None:
        """Grow (by powers of two) so that ``more`` keys more keep the load at most half."""
        capacity = len(self.keys)
        while 2 * (self.count + more) > capacity:
            capacity *= 2
        if capacity > len(self.keys):
            self.keys, self.values = _rehash(self.keys, self.values, capacity)


@dataclass
class BoundaryWalk:
    """One boundary walk from a hit point, kept between chunks.

    ``hit`` (2,) radians; ``first_move``: the index (into the eight moves) of the heading
    blocked at the hit, from which the walk turns left; ``step``: the lattice step, radians.
    ``flip``: -1 for a walk in the mirror ``(theta1, -theta2)`` (the obstacle on the left in
    the scene), where ``hit`` and the cells are given. ``line``: Bug2's M-line,
    `planners.bug_follow.m_line` in the walk's frame, or empty (Bug1: no leave rule). ``cells``:
    the lattice cells walked (the hit's first), as chunks of (K, 2) int arrays;
    ``a, b, k``: where the walk is and its last move (-1 before the first); ``seen``: walk
    state -> index in the cells; ``clearances``: half-lattice point -> the links' clearances.
    """

    hit: np.ndarray
    first_move: int
    step: float
    flip: float = 1.0
    line: np.ndarray = field(default_factory=lambda: np.empty(0))
    a: int = 0
    b: int = 0
    k: int = -1
    cells: list[np.ndarray] = field(default_factory=lambda: [np.zeros((1, 2), dtype=np.int64)])
    walked: int = 0
    seen: _Table = field(default_factory=lambda: _Table.empty(8192, 1, np.int64))
    clearances: _Table = field(default_factory=lambda: _Table.empty(16384, 2, np.float64))

    def points(self) -> np.ndarray:
        """Return the cells walked as configurations (K, 2), ``hit + step * cell``."""
        return self.hit + self.step * np.concatenate(self.cells).astype(float)


@numba.njit(cache=True, inline="always")
def _slot(keys: np.ndarray, key: int) -> int:
    """Return the slot of ``key`` in ``keys``, or of the empty slot where it would go."""
    mask = np.uint64(len(keys) - 1)
    i = (np.uint64(key) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(20) & mask
    while keys[i] != _EMPTY and keys[i] != key:
        i = (i + np.uint64(1)) & mask
    return i


@numba.njit(cache=True)
def _rehash(keys: np.ndarray, values: np.ndarray,
            capacity: int) -> tuple[np.ndarray, np.ndarray]:
    new_keys = np.full(capacity, _EMPTY, dtype=np.int64)
    new_values = np.zeros((capacity, values.shape[1]), dtype=values.dtype)
    for i in range(len(keys)):
        if keys[i] != _EMPTY:
            j = _slot(new_keys, keys[i])
            new_keys[j] = keys[i]
            new_values[j] = values[i]
    return new_keys, new_values


@numba.njit(cache=True, inline="always")
def _reach(c1: float, c2: float, m1: float, m2: float, half: float) -> float:
    """Scalar `cspace_assist.core.collision.motion_reach` (as `planners.bug_sensors._reach`)."""
    r1 = (c1 - half) / m1 if m1 > 0 else (math.inf if c1 >= half else -math.inf)
    r2 = (c2 - half) / m2 if m2 > 0 else (math.inf if c2 >= half else -math.inf)
    return r1 if r1 < r2 else r2


#: Half-lattice indices are kept unwrapped in a key: ``(u + _OFFSET) * _SPAN + v + _OFFSET``
#: (a walk moves at most ``max_steps`` < `_OFFSET` cells from the hit).
_OFFSET = 1 << 28
_SPAN = 1 << 30


@numba.njit(cache=True, inline="always")
def _arm_clearances(x: float, y: float, flip: float, lengths: np.ndarray, radius: float,
                    edges: np.ndarray, q: np.ndarray, out: np.ndarray,
                    counts: np.ndarray) -> tuple[float, float]:
    """Return the links' clearances at the walk's point (x, y), ``(x, flip * y)`` in the scene."""
    q[0], q[1] = x, flip * y
    link_clearances_at(q, lengths, radius, edges, out)
    counts[0] += 1  # a question asked
    return out[0], out[1]


@numba.njit(cache=True)
def _clearance(keys: np.ndarray, values: np.ndarray, u: int, v: int, hx: float, hy: float,
               step: float, flip: float, lengths: np.ndarray, radius: float,
               edges: np.ndarray, q: np.ndarray, out: np.ndarray,
               counts: np.ndarray) -> tuple[float, float]:
    """Return the clearances at the half-lattice point ``(u, v) / 2`` (cells from the hit).

    A lattice point is ``hit + step * cell`` and a midpoint ``(p + q) / 2``, computed as the
    Python sensor computes them, so that the clearances are the same to the last bit.
    """
    key = (u + _OFFSET) * _SPAN + v + _OFFSET
    slot = _slot(keys, key)
    if keys[slot] == key:
        return values[slot, 0], values[slot, 1]
    x = hx + step * (u // 2) if u % 2 == 0 else (
        (hx + step * ((u - 1) // 2)) + (hx + step * ((u + 1) // 2))) / 2
    y = hy + step * (v // 2) if v % 2 == 0 else (
        (hy + step * ((v - 1) // 2)) + (hy + step * ((v + 1) // 2))) / 2
    c1, c2 = _arm_clearances(x, y, flip, lengths, radius, edges, q, out, counts)
    counts[1] += 1  # a key more in the table
    keys[slot], values[slot, 0], values[slot, 1] = key, c1, c2
    return c1, c2


@numba.njit(cache=True, inline="always")
def _ends_rule(cp1: float, cp2: float, cq1: float, cq2: float, m1: float, m2: float,
               rule: np.ndarray) -> int:
    """Test a move by its ends as the sensor does: 0 refused, 1 certified, 2 ask the midpoint."""
    half = rule[5] / 2
    rb = _reach(cq1, cq2, m1, m2, half)
    if rb < rule[3]:
        return 0
    ra = _reach(cp1, cp2, m1, m2, half)
    if ra < rule[3]:
        return 0
    return 1 if ra + rb >= 1.0 + rule[4] else 2


@numba.njit(cache=True, inline="always")
def _midpoint_rule(cp1: float, cp2: float, cq1: float, cq2: float, cm1: float, cm2: float,
                   m1: float, m2: float, rule: np.ndarray) -> bool:
    """Whether the midpoint's clearance closes the gap the ends leave (else: the full check)."""
    half, slack = rule[5] / 2, rule[4]
    ra, rb = _reach(cp1, cp2, m1, m2, half), _reach(cq1, cq2, m1, m2, half)
    rm = _reach(cm1, cm2, m1, m2, half)
    return min(cm1, cm2) >= rule[5] and ra + rm >= 0.5 + slack and rm + rb >= 0.5 + slack


@numba.njit(cache=True)
def _certified(px: float, py: float, qx: float, qy: float, flip: float, lengths: np.ndarray,
               radius: float, coefficients: np.ndarray, edges: np.ndarray,
               certificate: np.ndarray, refinements: int, counts: np.ndarray) -> bool:
    """Certify the walk's move p -> q fully (in the scene: y times ``flip``); count it."""
    counts[0] += 1
    return certify_motions(np.array([[px, flip * py]]), np.array([[qx, flip * qy]]),
                           lengths, radius, coefficients, edges, certificate[0],
                           certificate[1], refinements)[0]


@numba.njit(cache=True)
def _first_free(a: int, b: int, dirs: np.ndarray, hx: float, hy: float, step: float,
                flip: float, keys: np.ndarray, values: np.ndarray, lengths: np.ndarray,
                radius: float, coefficients: np.ndarray, edges: np.ndarray, rule: np.ndarray,
                certificate: np.ndarray, refinements: int, q: np.ndarray, out: np.ndarray,
                counts: np.ndarray) -> int:
    """Return the first of the moves ``dirs`` from cell (a, b) the sensor certifies, or -1.

    ``rule``: (c11, c12, c22, min_reach, slack, contact_margin); ``certificate``: (margin,
    first_spacing) of the full check. Unsure moves get the full check in the order of the
    scan, which picks the move the Python sensor picks.
    """
    px, py = hx + step * a, hy + step * b
    cp1, cp2 = _clearance(keys, values, 2 * a, 2 * b, hx, hy, step, flip, lengths, radius,
                          edges, q, out, counts)
    for i in range(len(dirs)):
        da, db = MOVES[dirs[i], 0], MOVES[dirs[i], 1]
        qx, qy = hx + step * (a + da), hy + step * (b + db)
        d1, d2 = abs(qx - px), abs(qy - py)
        m1, m2 = rule[0] * d1, rule[1] * d1 + rule[2] * d2
        cq1, cq2 = _clearance(keys, values, 2 * (a + da), 2 * (b + db), hx, hy, step, flip,
                              lengths, radius, edges, q, out, counts)
        verdict = _ends_rule(cp1, cp2, cq1, cq2, m1, m2, rule)
        if verdict == 2:
            cm1, cm2 = _clearance(keys, values, 2 * a + da, 2 * b + db, hx, hy, step, flip,
                                  lengths, radius, edges, q, out, counts)
            if _midpoint_rule(cp1, cp2, cq1, cq2, cm1, cm2, m1, m2, rule) or _certified(
                    px, py, qx, qy, flip, lengths, radius, coefficients, edges, certificate,
                    refinements, counts):
                return i
        elif verdict == 1:
            return i
    return -1


@numba.njit(cache=True)
def _leaves(pa: int, pb: int, a: int, b: int, hx: float, hy: float, step: float,
            flip: float, line: np.ndarray, keys: np.ndarray, values: np.ndarray,
            lengths: np.ndarray, radius: float, coefficients: np.ndarray, edges: np.ndarray,
            rule: np.ndarray, certificate: np.ndarray, refinements: int, q: np.ndarray,
            out: np.ndarray, counts: np.ndarray, toward: np.ndarray) -> int:
    """Bug2's leave rule (as `planners.bug_follow.m_line_leave`) for the move from cell pa, pb.

    ``line``: (ox, oy, gx, gy, ux, uy, length, hit_gap) of `planners.bug_follow.m_line`. Returns 1
    to leave, 0 not to, and -1 when the move toward the goal was asked and refused (its end,
    in the walk's frame, is left in ``toward``: a contact felt).
    """
    ox, oy, gx, gy, ux, uy, length, hit_gap = (line[0], line[1], line[2], line[3], line[4],
                                               line[5], line[6], line[7])
    px, py = hx + step * pa, hy + step * pb
    qx, qy = hx + step * a, hy + step * b
    side_p = (py - oy) * ux - (px - ox) * uy  # the normal (-uy, ux)
    side_q = (qy - oy) * ux - (qx - ox) * uy
    if side_p * side_q > 0 and abs(side_q) > step / 2:
        return 0
    along = (qx - ox) * ux + (qy - oy) * uy
    dx, dy = gx - qx, gy - qy
    if not 0.0 <= along <= length or math.sqrt(dx * dx + dy * dy) > hit_gap - step:
        return 0
    span = max(abs(dx), abs(dy))
    if span == 0.0:
        return 1  # on the goal
    fx, fy = qx + dx * (step / span), qy + dy * (step / span)
    d1, d2 = abs(fx - qx), abs(fy - qy)
    m1, m2 = rule[0] * d1, rule[1] * d1 + rule[2] * d2
    cp1, cp2 = _clearance(keys, values, 2 * a, 2 * b, hx, hy, step, flip, lengths, radius,
                          edges, q, out, counts)
    cq1, cq2 = _arm_clearances(fx, fy, flip, lengths, radius, edges, q, out, counts)
    verdict = _ends_rule(cp1, cp2, cq1, cq2, m1, m2, rule)
    if verdict == 2:
        cm1, cm2 = _arm_clearances((qx + fx) / 2, (qy + fy) / 2, flip, lengths, radius, edges,
                                   q, out, counts)
        if _midpoint_rule(cp1, cp2, cq1, cq2, cm1, cm2, m1, m2, rule) or _certified(
                qx, qy, fx, fy, flip, lengths, radius, coefficients, edges, certificate,
                refinements, counts):
            return 1
    elif verdict == 1:
        return 1
    toward[0], toward[1] = fx, fy
    return -1


@numba.njit(cache=True)
def _walk(hx: float, hy: float, step: float, flip: float, m: int, k0: int, a: int, b: int,
          k: int, first_index: int, steps_left: int, chunk: int, line: np.ndarray,
          seen_keys: np.ndarray, seen_values: np.ndarray, clear_keys: np.ndarray,
          clear_values: np.ndarray, lengths: np.ndarray, radius: float,
          coefficients: np.ndarray, edges: np.ndarray, rule: np.ndarray,
          certificate: np.ndarray, refinements: int, last: np.ndarray, sensing_step: float,
          counts: np.ndarray):
    cells = np.empty((chunk + 1, 2), dtype=np.int64)
    felt = np.empty((2 * chunk + 2, 2))
    n_cells = n_felt = 0
    q, out, toward = np.empty(2), np.empty(2), np.empty(2)
    dirs = np.empty(8, dtype=np.int64)
    leaving = len(line) > 0

    taken = 0
    status, closing = GOING, -1
    if k < 0:  # at the hit: turn left from the blocked heading
        for i in range(8):
            dirs[i] = (k0 + i) % 8
    else:
        for i in range(8):
            dirs[i] = (k + SCAN[i]) % 8
    while True:
        choice = _first_free(a, b, dirs, hx, hy, step, flip, clear_keys, clear_values,
                             lengths, radius, coefficients, edges, rule, certificate,
                             refinements, q, out, counts)
        if choice != 0:  # the first move tried was refused: a contact felt there
            n_felt = _feel(hx + step * (a + MOVES[dirs[0], 0]),
                           hy + step * (b + MOVES[dirs[0], 1]), flip, felt, n_felt, last,
                           sensing_step)
        if choice < 0:
            status = ENCLOSED
            break
        k = dirs[choice]
        a, b = a + MOVES[k, 0], b + MOVES[k, 1]
        cells[n_cells, 0], cells[n_cells, 1] = a, b
        n_cells += 1
        if leaving:
            left = _leaves(a - MOVES[k, 0], b - MOVES[k, 1], a, b, hx, hy, step, flip, line,
                           clear_keys, clear_values, lengths, radius, coefficients, edges,
                           rule, certificate, refinements, q, out, counts, toward)
            if left == 1:
                status = LEFT
                break
            if left < 0:
                n_felt = _feel(toward[0], toward[1], flip, felt, n_felt, last, sensing_step)
        state = ((a % m) * m + (b % m)) * 8 + k
        slot = _slot(seen_keys, state)
        if seen_keys[slot] == state:
            status, closing = CLOSED, seen_values[slot, 0]
            break
        seen_keys[slot], seen_values[slot, 0] = state, first_index + n_cells
        counts[2] += 1
        taken += 1
        if taken > steps_left:
            status = SPENT
            break
        for i in range(8):
            dirs[i] = (k + SCAN[i]) % 8
        if taken >= chunk or 2 * (counts[1] + _ENTRIES_PER_STEP) > len(clear_keys) or \
                2 * (counts[2] + 1) > len(seen_keys):
            break  # the chunk is done, or a table must grow before the next step
    return cells[:n_cells], felt[:n_felt], a, b, k, status, closing, taken


@numba.njit(cache=True, inline="always")
def _feel(x: float, y: float, flip: float, felt: np.ndarray, n_felt: int, last: np.ndarray,
          sensing_step: float) -> int:
    """Keep the contact at the walk's (x, y) if it is far enough from the last kept one."""
    y = flip * y
    if math.isnan(last[0]) or max(abs(x - last[0]), abs(y - last[1])) >= sensing_step:
        felt[n_felt, 0], felt[n_felt, 1] = x, y
        last[0], last[1] = x, y
        return n_felt + 1
    return n_felt


def walk_chunk(walk: BoundaryWalk, steps_left: int, arguments: tuple, rule: np.ndarray,
               last_contact: np.ndarray, sensing_step: float) -> tuple[np.ndarray, int, int,
                                                                      int, int]:
    """Walk on for at most `CHUNK_STEPS` steps; return what was felt and how it ended.

    Parameters
    ----------
    walk : BoundaryWalk
        Advanced in place.
    steps_left : int
        Steps the budget allows; one more ends the walk as ``SPENT``.
    arguments : tuple
        `cspace_assist.core.collision.certificate_arguments` of the scene.
    rule : ndarray, shape (6,)
        The sensor's covering test: ``c11, c12, c22`` (the motion coefficients), the least
        reach of each end, the rounding slack, the contact margin.
    last_contact : ndarray, shape (2,)
        The last contact the sensor kept (NaN for none); contacts nearer than
        ``sensing_step`` to the last kept are not kept.

    Returns
    -------
    felt : ndarray, shape (F, 2)
        The contacts kept, in order.
    status : int
        `GOING`, `CLOSED` (the walk repeats a state), `ENCLOSED` (no free move), `SPENT`, or
        `LEFT` (Bug2's leave rule said so after the last move).
    closing : int
        For `CLOSED`, the index of the cell the walk closed at.
    taken, queries : int
        Steps taken and sensor questions asked.
    """
    lengths, radius, coefficients, edges, margin, spacing, refinements = arguments
    seen, clearances = walk.seen, walk.clearances
    seen.reserve(1)
    clearances.reserve(_ENTRIES_PER_STEP)
    # Questions asked, and the keys each table holds (the walk stops before either fills).
    counts = np.array([0, clearances.count, seen.count], dtype=np.int64)
    m = round(2 * np.pi / walk.step)
    cells, felt, walk.a, walk.b, walk.k, status, closing, taken = _walk(
        float(walk.hit[0]), float(walk.hit[1]), float(walk.step), float(walk.flip), m,
        walk.first_move, walk.a, walk.b, walk.k, walk.walked, steps_left, CHUNK_STEPS,
        np.asarray(walk.line, dtype=np.float64), seen.keys, seen.values,
        clearances.keys, clearances.values, lengths, radius, coefficients, edges, rule,
        np.array([margin, spacing]), refinements, np.array(last_contact, dtype=float),
        sensing_step, counts)
    clearances.count, seen.count = int(counts[1]), int(counts[2])
    walk.cells.append(cells)
    walk.walked += len(cells)
    return felt, status, closing, taken, int(counts[0])


def warm_up() -> None:
    """Compile the walk, or load it from numba's cache, now (see `planners.warm_up`)."""
    edges = np.array([[1.0, -1.0, 1.0, 1.0]])
    arguments = (np.ones(2), 0.0, np.array([[2.0, 1.0], [0.0, 1.0]]), edges, 1e-5, 0.1, 48)
    rule = np.array([2.0, 2.0, 1.0, 0.25, 1e-9, 1e-5])
    walk = BoundaryWalk(np.zeros(2), 0, 2 * np.pi / 8)
    walk_chunk(walk, 4, arguments, rule, np.full(2, np.nan), 0.05)
    line = BoundaryWalk(np.zeros(2), 0, 2 * np.pi / 8, -1.0, np.ones(8))
    walk_chunk(line, 4, arguments, rule, np.full(2, np.nan), 0.05)
    walk.seen.reserve(len(walk.seen.keys))  # the rehashes, too
    walk.clearances.reserve(len(walk.clearances.keys))
