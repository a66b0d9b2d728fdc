"""The compiled kernels against their oracles: shapely for clearances, numpy for the certificate."""

import numba
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from cspace_assist import Arm, compute_cspace, load_scene
from cspace_assist.core import collision, kernels
from cspace_assist.core.collision import (
    are_free,
    link_clearances,
    segments_are_free,
    shapely_link_clearances,
)
from cspace_assist.core.kernels import MAX_KERNEL_EDGES
from cspace_assist.core.scene import Information
from cspace_assist.operators.session import OperatorSession
from planners import bug_walk, grid_search, plan

from common import make_scene, oracle_free, random_polygons, ring_with_hole


def scenes():
    rng = np.random.default_rng(7)
    yield make_scene(random_polygons(rng, 12))
    yield make_scene([ring_with_hole()])  # the arm inside a hole: parity of the rings
    yield make_scene(random_polygons(rng, 6), arm=Arm(1.0, 0.8, 0.06))  # thick links
    overlapping = [shapely.box(0.5, 0.5, 1.2, 1.2), shapely.box(0.9, 0.9, 1.6, 1.4)]
    yield make_scene(overlapping)  # the union's rings, not the overlapping polygons'
    yield load_scene("three-link-demo")


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_clearances_are_shapelys(seed):
    rng = np.random.default_rng(seed)
    for scene in scenes():
        qs = rng.uniform(-7, 7, (300, scene.arm.dof))
        compiled = link_clearances(scene, qs)
        np.testing.assert_allclose(compiled, shapely_link_clearances(scene, qs), atol=1e-12)
        free = are_free(scene, qs)
        assert ((compiled.min(axis=1) > 0) == free).all()
        if scene.arm.dof == 2 and scene.arm.link_radius == 0:
            assert [oracle_free(scene, q) for q in qs[:50]] == list(free[:50])


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_the_compiled_certificate_answers_as_the_numpy_one(seed):
    rng = np.random.default_rng(seed)
    for scene in scenes():
        a = rng.uniform(-4, 4, (150, scene.arm.dof))
        d = rng.normal(0, 0.5, a.shape)
        compiled = segments_are_free(scene, a, a + d)
        numpy = collision._segments_are_free(scene, a, a + d, shapely_link_clearances)
        assert (compiled == numpy).all()


def test_a_thin_obstacle_between_samples_is_caught():
    sliver = shapely.box(1.3, -0.001, 1.5, 0.001)  # crossed by link 2 at theta ~ 0
    scene = make_scene([sliver], start=(0.3, 0.0), target=(-0.3, 0.0))
    assert not segments_are_free(scene, [[0.3, 0.0]], [[-0.3, 0.0]])[0]
    assert are_free(scene, [[0.3, 0.0], [-0.3, 0.0]]).all()


def test_scenes_with_very_many_edges_use_shapely():
    circle = shapely.Point(1.2, 0.3).buffer(0.2, quad_segs=2 * MAX_KERNEL_EDGES)
    scene = make_scene([circle])
    assert len(scene.obstacle_edges) > MAX_KERNEL_EDGES
    qs = np.random.default_rng(0).uniform(-3, 3, (50, 2))
    np.testing.assert_allclose(link_clearances(scene, qs), shapely_link_clearances(scene, qs))


def test_each_kernel_is_compiled_once_whatever_arrays_it_is_given():
    """A second specialisation would compile at first use, inside some planner's time limit."""
    scene = load_scene("paper-fig3")
    frozen = np.array([[0.1, 0.2], [0.3, 0.4]])
    frozen.flags.writeable = False
    are_free(scene, frozen)
    segments_are_free(scene, frozen, frozen[::-1])
    link_clearances(scene, frozen[:, ::-1])  # strided
    compute_cspace(load_scene("three-link-demo"), 16)
    plan(scene.replace(information=Information("proximity", 0.1)), "replan", resolution=64)
    session = OperatorSession(scene.replace(information=Information("tactile")), step=0.05)
    session.request_config([3.0, 0.3])
    assert session.known.known_fraction > 0
    plan(scene, "bug1", resolution=128)
    for module in (kernels, grid_search, bug_walk):
        for name, value in vars(module).items():
            if isinstance(value, numba.core.registry.CPUDispatcher):
                # The walk's hash tables map to int64 (walk states) and to float64 rows.
                allowed = 2 if (module, name) == (bug_walk, "_rehash") else 1
                assert len(value.signatures) <= allowed, (name, value.signatures)


def test_the_map_kernel_split_between_two_threads_gives_the_rows_it_gives_alone(monkeypatch):
    """Rows of a link's blocked directions, split in two threads and in one, are the same;
    so is a three-link map, and one made in a forked child (its own thread)."""
    import os

    rng = np.random.default_rng(4)
    starts = rng.uniform(-1.5, 1.5, (40, 2))
    ends = starts + rng.normal(0, 0.3, (40, 2))
    centres = rng.uniform(-1.5, 1.5, (10, 2))
    origins = rng.uniform(-1.0, 1.0, (5000, 2))
    offsets = rng.uniform(-np.pi, np.pi, 5000)
    args = (starts, ends, centres, 0.05, origins, offsets, 0.7, 128)
    monkeypatch.setattr(kernels, "SPLIT_ROWS", 10**9)
    alone = kernels.blocked_directions(*args)
    scene = load_scene("three-link-maze")
    whole = compute_cspace(scene, 64).occupied
    monkeypatch.setattr(kernels, "SPLIT_ROWS", 16)
    np.testing.assert_array_equal(kernels.blocked_directions(*args), alone)
    np.testing.assert_array_equal(compute_cspace(scene, 64).occupied, whole)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: its own pool, the same rows
        same = np.array_equal(kernels.blocked_directions(*args), alone)
        os.write(write, b"1" if same else b"0")
        os._exit(0)
    os.close(write)
    assert os.read(read, 1) == b"1"
    os.waitpid(pid, 0)


def exact_blocked_directions(starts, ends, centres, radius, origins, offsets, length, n):
    """The map kernel's rule, row by row and piece by piece with numpy's arctangent: a cell
    is blocked when its centre (k + 1/2) h lies in a piece's interval of directions."""
    h = 2 * np.pi / n
    out = np.zeros((len(origins), n), dtype=bool)

    def mark(row, lo, hi):
        for k in range(int(np.ceil(lo / h - 0.5)), int(np.floor(hi / h - 0.5)) + 1):
            out[row, k % n] = True

    for r, (origin, offset) in enumerate(zip(origins, offsets, strict=True)):
        for a, b in zip(starts, ends, strict=True):
            w, e = a - origin, b - a
            we, ee = w @ e, e @ e
            disc = we * we - ee * (w @ w - length * length)
            if disc < 0:
                continue
            u_lo = max((-we - np.sqrt(disc)) / ee, 0.0)
            u_hi = min((-we + np.sqrt(disc)) / ee, 1.0)
            if u_lo > u_hi:
                continue
            lo, hi = w + u_lo * e, w + u_hi * e
            cross = lo[0] * hi[1] - lo[1] * hi[0]
            half = 0.5 * np.arctan2(abs(cross), lo @ hi)
            mid = np.arctan2(lo[1], lo[0]) + np.copysign(half, cross) - offset
            mark(r, mid - half, mid + half)
        for c in centres:
            w = c - origin
            d = np.hypot(*w)
            if d - radius > length:
                continue
            s = np.sqrt(d * d - radius * radius)
            reach = min(length, s)
            half = np.arccos(min((reach * reach + s * s) / (2 * reach * d), 1.0))
            mid = np.arctan2(w[1], w[0]) - offset
            mark(r, mid - half, mid + half)
    return out


@pytest.mark.parametrize("n", [8, 128, 2048])
def test_the_map_kernel_blocks_the_exact_intervals(n):
    """Rows of random pieces, and rows where a piece's end points exactly at a cell centre (the
    near arctangent cannot tell: the exact one decides), are the plain rule's; so are rows
    among many long edges (the grid of pieces coarsened)."""
    rng = np.random.default_rng(n)
    h = 2 * np.pi / n
    starts = rng.uniform(-1.5, 1.5, (60, 2))
    ends = starts + rng.normal(0, 0.3, (60, 2))
    centres = rng.uniform(-1.5, 1.5, (15, 2))
    # Pieces seen from the origin at a cell centre's direction (offset 0): edge ends, edges
    # along a centre's ray, and discs whose tangents are not at centres but whose middles are.
    k = rng.integers(n, size=40)
    ray = np.stack([np.cos((k + 0.5) * h), np.sin((k + 0.5) * h)], axis=1)
    side = np.stack([-ray[:, 1], ray[:, 0]], axis=1)
    origins = rng.uniform(-1.0, 1.0, (400, 2))  # outside every disc, as a map's rows are
    discs = np.concatenate([centres, 0.8 * ray])
    origins = origins[np.hypot(*(origins[:, None] - discs).T).min(axis=0) > 0.05][:300]
    offsets = rng.uniform(-7, 7, len(origins))
    on_ray = [(0.4 * ray, 0.4 * ray + 0.3 * side), (0.5 * ray, 0.9 * ray)]
    exact_starts = np.concatenate([starts] + [a for a, _ in on_ray])
    exact_ends = np.concatenate([ends] + [b for _, b in on_ray])
    exact_origins = np.concatenate([origins, np.zeros((5, 2))])
    exact_offsets = np.concatenate([offsets, np.zeros(5)])
    for pieces in ((starts, ends, centres, 0.05), (exact_starts, exact_ends, 0.8 * ray, 0.02)):
        for rows in ((origins, offsets), (exact_origins, exact_offsets)):
            args = (*pieces, *rows, 0.7, n)
            np.testing.assert_array_equal(kernels.blocked_directions(*args),
                                          exact_blocked_directions(*args))
    long_starts = rng.uniform(-3, 3, (400, 2))
    long_ends = -long_starts + rng.normal(0, 0.1, (400, 2))
    args = (long_starts, long_ends, np.empty((0, 2)), 0.0, origins[:40], offsets[:40], 0.3, n)
    np.testing.assert_array_equal(kernels.blocked_directions(*args),
                                  exact_blocked_directions(*args))


def test_the_near_arctangent_is_within_its_bound():
    """The map kernel's arctangent against numpy's: within `_ATAN_ERROR` on random vectors of
    every octant and scale, on the axes, the diagonals and the octants' edges; NaN at zero."""
    rng = np.random.default_rng(5)
    angles = np.concatenate([rng.uniform(-np.pi, np.pi, 4000), np.arange(-8, 9) * np.pi / 8,
                             np.arctan(np.sqrt(2) - 1) + np.array([-1e-12, 0, 1e-12])])
    scales = 10.0 ** rng.uniform(-8, 4, len(angles))
    xs, ys = scales * np.cos(angles), scales * np.sin(angles)
    xs = np.concatenate([xs, [0.0, -0.0, 1.0, -1.0, 1.0, -1.0]])
    ys = np.concatenate([ys, [1.0, -1.0, 0.0, 0.0, -0.0, -0.0]])
    near = np.array([kernels._atan2_near(y, x) for x, y in zip(xs, ys, strict=True)])
    assert np.abs(near - np.arctan2(ys, xs)).max() < kernels._ATAN_ERROR
    assert np.isnan(kernels._atan2_near(0.0, 0.0)) and np.isnan(kernels._atan2_near(np.nan, 1.0))
