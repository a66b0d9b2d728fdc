import os
import subprocess
import sys

import numpy as np
import pytest
import shapely
from scipy import ndimage
from scipy.sparse.csgraph import shortest_path
from shapely import affinity
from shapely.geometry import box

from cspace_assist import compute_cspace, load_scene, read_path, write_path
from cspace_assist.core.collision import are_free, clearance, path_is_free
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene import Pose
from cspace_assist.core.torus import TWO_PI, path_length, short_difference, torus_distance, wrap
from planners import PLANNERS, plan
from planners.bug import bug1_path
from planners.bug_sensors import PointSensor
from planners.grid_optimum import _graph, grow
from planners.grid_search import shortest_ways
from planners.result import finish

from common import arm_body, make_scene

STEP = TWO_PI / 256


def dense_shapely_free(scene, path, per_segment=200):
    """Independent oracle: shapely on every obstacle at dense samples of every segment."""
    s = np.linspace(0.0, 1.0, per_segment)[:, None]
    samples = np.concatenate([a + s * (b - a) for a, b in zip(path[:-1], path[1:], strict=True)])
    bodies = [arm_body(scene.arm, q) for q in samples]
    return not any(body.intersects(g) for body in bodies for g in scene.obstacles)


def ends_at(path, q):
    return np.allclose(short_difference(path[-1], q), 0.0, atol=1e-9)


@pytest.mark.parametrize("name", ["bug1", "rrt", "rrtconnect", "prm", "optimal"])
def test_each_planner_solves_paper_fig3_with_a_path_shapely_accepts(name):
    scene = load_scene("paper-fig3")
    result = plan(scene, name, **PLANNERS[name].pick(seed=1, time_limit=2.0))
    assert result.status == "solved" and result.valid, result.summary()
    path = result.path
    assert np.allclose(path[0], scene.start.config) and ends_at(path, scene.target.config)
    assert np.abs(np.diff(path, axis=0)).max() < np.pi  # unwrapped: no jumps
    assert result.path_length == pytest.approx(path_length(path))
    assert result.validity_checks > 0 and result.planning_time > 0
    assert dense_shapely_free(scene, path, per_segment=40 if name == "bug1" else 400)


def test_optimal_is_no_longer_than_any_planner():
    scene = load_scene("paper-fig3")
    best = plan(scene, "optimal").path_length
    for name in ("bug1", "rrtconnect", "prm"):
        assert plan(scene, name, **PLANNERS[name].pick(seed=0)).path_length >= best * (1 - 1e-6)
    # Breadth-first search is exact on the map: a finer map can only be shorter by the cells.
    assert plan(scene, "optimal", resolution=1024).path_length == pytest.approx(best, rel=0.05)


def test_optimal_starts_next_to_obstacles():
    # Near obstacles the map misses thin virtual obstacles and growing them cuts starts off:
    # the repairs must still give a certified path.
    scene = load_scene("cluttered")
    qs = np.random.default_rng(1).uniform(0, TWO_PI, (20000, 2))
    c = clearance(scene, qs)
    cmap = compute_cspace(scene, 256)
    starts = [q for q in qs[(c > 1e-3) & (c < 0.03)]
              if cmap.connects(q, scene.target.config)][:25]  # the map's components say
    assert len(starts) == 25
    tasks = [scene.replace(start=Pose((float(q[0]), float(q[1])))) for q in starts]
    for task in tasks:
        result = plan(task, "optimal", resolution=256)
        assert result.succeeded, (task.start, result.details)
        assert dense_shapely_free(scene, result.path, per_segment=20)


def test_no_path_scene():
    scene = load_scene("no-path")
    assert plan(scene, "bug1").status == "no_path"
    assert plan(scene, "optimal").status == "no_path"
    timed_out = plan(scene, "rrtconnect", time_limit=0.2)
    assert timed_out.status == "timeout" and not timed_out.valid and len(timed_out.path) == 0
    counts = timed_out.details  # what it tried is still reported
    assert counts["state_checks"] + counts["motion_checks"] == timed_out.validity_checks > 0


@pytest.mark.parametrize("name", ["rrtconnect", "rrt", "fmt"])
def test_seeds_make_ompl_runs_reproducible_in_any_order_in_one_process(name):
    scene = load_scene("cluttered")
    a = plan(scene, name, seed=7)
    c = plan(scene, name, seed=8)
    b = plan(scene, name, seed=7)  # after another seed's run, in the same process
    np.testing.assert_array_equal(a.path, b.path)
    assert a.validity_checks == b.validity_checks
    assert c.path.shape != a.path.shape or not np.array_equal(c.path, a.path)


@pytest.mark.skipif(not os.path.exists("/proc/self/task"), reason="reads Linux's /proc")
def test_ompl_plans_in_this_process_and_leaves_no_leak_report():
    before = _children()
    scene = load_scene("paper-fig3")
    for name in ("rrtconnect", "prm", "fmt"):
        assert plan(scene, name, seed=0).valid
    assert _children() == before  # no child process
    code = ("from cspace_assist import load_scene\nfrom planners import plan\n"
            "for name in ('rrtconnect', 'prm', 'rrt'):\n"
            "    plan(load_scene('paper-fig3'), name, seed=1, time_limit=0.2)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0 and "leaked" not in done.stderr, done.stderr


def _children() -> set[int]:
    """This process's child processes, zombies included (Linux's /proc)."""
    found = set()
    for task in os.listdir("/proc/self/task"):
        with open(f"/proc/self/task/{task}/children") as f:
            found.update(int(pid) for pid in f.read().split())
    return found


def test_ompl_paths_across_theta_pi_are_unwrapped(tmp_path):
    # OMPL wraps states to (-pi, pi]; the straight way from 2.9 to 3.4 crosses pi.
    scene = make_scene([box(2.5, 2.5, 3.0, 3.0)], start=(2.9, 0.3), target=(3.4, 0.5))
    result = plan(scene, "rrtconnect", seed=0)
    assert result.succeeded
    assert np.abs(np.diff(result.path, axis=0)).max() < 1.0
    assert result.path[:, 0].max() > np.pi
    write_path(tmp_path / "p.json", scene, result.path, source="rrtconnect")
    back = read_path(tmp_path / "p.json")  # the reader rejects jumps
    np.testing.assert_array_equal(back.theta, result.path)


def test_the_certified_recheck_catches_a_grazing_path():
    post = box(1.2, 0.3, 1.4, 0.5)
    scene = make_scene([post], start=(0.0, 0.0), target=(0.5, 0.0))
    touch = np.arctan2(0.3, 1.4)  # the stretched arm touches the post's corner here
    grazing = np.array([[0.0, 0.0], [touch, 0.0], [0.5, 0.0]])
    assert are_free(scene, grazing[[0, 2]]).all()
    result = finish(scene, "test", "solved", grazing, 0.0, 0)
    assert not result.valid and not result.succeeded


def sliver_scene():
    """A sliver 0.0005 wide that OMPL's sampled motion checks step over; S and T either side."""
    sliver = affinity.rotate(shapely.box(0.3, 0.0, 1.9, 0.0005), 0.6, origin=(0, 0),
                             use_radians=True)
    return make_scene([sliver], start=(0.3, 0.0), target=(0.9, 0.0))


def test_sampled_motion_checks_cross_a_sliver_and_the_recheck_says_so():
    scene = sliver_scene()
    results = [plan(scene, name, seed=seed, time_limit=0.5, motion_check="sampled")
               for name in ("rrtconnect", "rrt", "prm") for seed in range(3)]
    assert all(r.details["motion_checks"] == 0 for r in results)
    assert any(r.status == "solved" and not r.valid for r in results)  # crossed: caught
    for result in results:
        if result.valid:
            assert dense_shapely_free(scene, result.path, per_segment=5000)


def test_certified_motion_checks_keep_ompl_off_the_sliver():
    scene = sliver_scene()
    for name in ("rrtconnect", "rrt", "prm"):
        for seed in range(3):
            result = plan(scene, name, seed=seed, time_limit=0.5)
            assert result.details["motion_check"] == "certified"
            assert result.details["motion_checks"] > 0
            assert result.succeeded, (name, seed, result.status)
            assert dense_shapely_free(scene, result.path, per_segment=5000)


def test_unknown_planner_and_bad_settings():
    scene = load_scene("open")
    with pytest.raises(InputError, match="unknown planner 'astar'"):
        plan(scene, "astar")
    with pytest.raises(InputError, match="rrt: option seed must be in"):
        plan(scene, "rrt", seed=-1)
    with pytest.raises(InputError, match="option time_limit must be in"):
        plan(scene, "rrt", time_limit=0)
    with pytest.raises(InputError, match="option motion_check must be one of certified, sampled"):
        plan(scene, "rrt", motion_check="exact")
    with pytest.raises(InputError, match=r"optimal takes no option simplify \(it takes: "
                                         r"resolution, time_limit, seed\)"):
        plan(scene, "optimal", simplify=True)
    assert {"bug1", "rrt", "rrtconnect", "prm", "optimal"} <= set(PLANNERS)


# Bug1 on the torus, with obstacles given directly in C-space through a plain validity function.

def band(lo, hi):
    """theta1 in [lo, hi] blocked for every theta2: what link 1 does at a post."""
    return lambda q: (wrap(q[:, 0]) >= lo) & (wrap(q[:, 0]) <= hi)


def run(blocked, start, target, **kwargs):
    sensor = PointSensor(lambda qs: ~blocked(np.atleast_2d(qs)))
    out = bug1_path(sensor, np.array(start, float), np.array(target, float), step=STEP,
                    time_limit=10.0, **kwargs)
    return out, sensor


def test_bug1_goes_round_a_band_that_blocks_the_short_way():
    out, sensor = run(band(2.0, 3.0), (1.5, 1.0), (3.5, 1.2))
    assert out.status == "solved"
    assert ends_at(out.path, np.array([3.5, 1.2]))
    assert out.path[-1, 0] < 1.5  # it went the long way, down through theta1 = 0
    assert not band(2.0, 3.0)(out.path).any()
    assert out.boundaries[0].winding in ((0, 1), (0, -1))
    assert sensor.queries > 0


def test_bug1_reports_no_path_between_two_bands():
    blocked = lambda q: band(1.0, 1.5)(q) | band(4.0, 4.5)(q)  # noqa: E731
    out, _ = run(blocked, (2.5, 1.0), (5.5, 3.0))
    assert out.status == "no_path"
    assert len(out.boundaries) >= 2


def test_bug1_reports_no_path_to_a_target_inside_a_ring():
    centre = np.array([4.0, 4.0])

    def ring(q):
        r = np.abs(short_difference(centre, q)).max(axis=1)
        return (r > 0.4) & (r < 0.6)

    out, _ = run(ring, (1.0, 1.0), (4.1, 4.0))
    assert out.status == "no_path"
    assert all(b.closed for b in out.boundaries)


def test_bug1_crosses_a_diagonal_band_that_wraps_the_torus():
    def diagonal(q):
        return np.abs(short_difference(q[:, 0], q[:, 1] - 1.0)) < 0.3

    out, _ = run(diagonal, (3.0, 1.0), (1.0, 3.5))
    assert out.status == "solved"
    assert not diagonal(out.path).any()


def test_bug1_respects_its_bound_round_contractible_obstacles():
    centres = [np.array([2.0, 2.0]), np.array([3.2, 3.05])]

    def discs(q):
        return np.any([np.hypot(*short_difference(c, q).T) < 0.4 for c in centres], axis=0)

    out, _ = run(discs, (1.0, 1.0), (3.9, 3.7))
    assert out.status == "solved" and out.target_switches == 0
    bound = torus_distance(np.array([1.0, 1.0]), np.array([3.9, 3.7]))
    bound += 1.5 * sum(b.perimeter for b in out.boundaries)
    assert len(out.boundaries) == 2
    assert path_length(out.path) <= bound + 4 * STEP


@pytest.mark.parametrize("name", ["narrow-passage", "open"])
def test_bug1_respects_its_bound_in_scenes(name):
    result = plan(load_scene(name), "bug1")
    assert result.succeeded
    if result.details["target_switches"] == 0:
        assert result.path_length <= result.details["bound"] + 4 * result.details["step"]
    assert path_is_free(load_scene(name), result.path)


@pytest.mark.parametrize("name", ["optimal", "rrtconnect"])
def test_planners_aim_at_either_elbow_of_a_target_given_as_xy(name):
    """The same "reached" as the session: any of the target's configurations."""
    from cspace_assist.core.arm import config_from_tip
    from cspace_assist.core.cspace_map import compute_cspace
    from cspace_assist.core.scene import Pose, is_reached, target_configs

    scene = load_scene("no-path")  # link 1 cannot cross theta1 = pi/2 or 3 pi/2
    down = config_from_tip(scene.arm, np.array([0.0, 0.5]), "down")
    task = scene.replace(target=Pose(tuple(map(float, down)), (0.0, 0.5), "down"))
    cmap = compute_cspace(task, 256)
    assert not cmap.connects(task.start.config, down)  # the target's own elbow: cut off
    result = plan(task, name, **PLANNERS[name].pick(resolution=256, time_limit=2.0))
    assert result.succeeded, result.summary()
    assert is_reached(task, result.path[-1])
    up = target_configs(task)[1]
    assert np.allclose(short_difference(result.path[-1], up), 0.0, atol=1e-6)


@pytest.mark.parametrize("shape", [(64, 64), (12, 12, 12)])
def test_grow_is_a_binary_dilation_round_the_torus(shape):
    occupied = np.random.default_rng(0).random(shape) < 0.02
    for cells in (1, 2):
        padded = np.pad(occupied, cells, mode="wrap")
        dilated = ndimage.binary_dilation(padded, structure=np.ones((3,) * len(shape), bool),
                                          iterations=cells)
        assert (grow(occupied, cells) == dilated[(slice(cells, -cells),) * len(shape)]).all()


@pytest.mark.parametrize("shape", [(24, 24), (25, 17), (9, 10, 11)])
@pytest.mark.parametrize("sink_count", [1, 3, None])
def test_the_compiled_search_finds_shortest_ways_on_the_torus(shape, sink_count):
    """Against scipy's hop counts; None: every free cell a sink (the unguided search)."""
    rng = np.random.default_rng(sum(shape) + (sink_count or 0))
    free = rng.random(shape) > 0.3
    cells = np.flatnonzero(free.ravel())
    source = int(cells[0])
    sinks = cells if sink_count is None else rng.choice(cells, sink_count, replace=False)
    ways = shortest_ways(free, source, sinks)
    hops = shortest_path(_graph(free, "l1"), directed=False, unweighted=True, indices=source)
    for sink, way in zip(sinks, ways, strict=True):
        if np.isinf(hops[sink]):
            assert not len(way)
            continue
        assert way[0] == source and way[-1] == sink and len(way) - 1 == hops[sink]
        assert free.ravel()[way].all()
        steps = np.abs(np.diff(np.stack(np.unravel_index(way, shape), axis=1), axis=0))
        steps = np.minimum(steps, np.array(shape) - steps)  # across the glued faces
        assert (steps.sum(axis=1) == 1).all()  # face neighbours
