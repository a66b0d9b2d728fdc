"""The N-joint core with three links: kinematics, scene format 2, collision, the map of T^3.

Independent oracles: the paper's equations written out for FK, FK for IK, shapely on each
obstacle for collisions, a breadth-first flood fill for the components on the torus.
"""

import json
from collections import deque

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import box

from cspace_assist import Arm, Pose, Scene, compute_cspace, read_path, write_path
from cspace_assist.core.arm import (
    config_from_tip,
    configs_from_tip,
    joints_from_config,
    tip_from_config,
)
from cspace_assist.core.collision import (
    are_free,
    clearance,
    is_free,
    link_clearances,
    motion_bounds,
    segment_is_free,
)
from cspace_assist.core.cspace_map import cell_centres, label_on_torus
from cspace_assist.core.errors import InputError, SceneError
from cspace_assist.core.path_io import read_path_csv
from cspace_assist.core.scene_io import scene_from_dict, scene_to_dict, scene_to_json
from cspace_assist.core.torus import TWO_PI, straight_displacements

from common import random_polygons

ARM3 = Arm(links=(1.0, 0.7, 0.5))


def scene3(obstacles, arm=ARM3, start=(0.3, 0.2, 0.1), target=(2.0, 0.5, -0.4)):
    return Scene("three", arm, tuple(obstacles), Pose(start), Pose(target))


def oracle_blocked(scene, qs):
    """Shapely, obstacle by obstacle, on the arm's polyline from the paper's equations."""
    t = np.cumsum(qs, axis=1)
    x = np.cumsum(np.asarray(scene.arm.links) * np.cos(t), axis=1)
    y = np.cumsum(np.asarray(scene.arm.links) * np.sin(t), axis=1)
    points = np.concatenate([np.zeros((len(qs), 1, 2)), np.stack([x, y], axis=-1)], axis=1)
    lines = shapely.linestrings(points)
    blocked = np.zeros(len(qs), dtype=bool)
    for g in scene.obstacles:
        if scene.arm.link_radius > 0:
            blocked |= shapely.dwithin(lines, g, scene.arm.link_radius)
        else:
            blocked |= shapely.intersects(lines, g)
    return blocked


# -- the arm ---------------------------------------------------------------------------------

def test_the_two_link_forms_still_work():
    assert Arm(1.0, 0.8) == Arm(l1=1.0, l2=0.8) == Arm(links=(1.0, 0.8))
    assert Arm(1.0, 0.8, 0.05).link_radius == 0.05 and Arm().dof == 2
    assert ARM3.dof == 3 and ARM3.reach == pytest.approx((0.0, 2.2))
    with pytest.raises(InputError, match="an arm has 2 to 6 links, got 7"):
        Arm(links=(1,) * 7)
    with pytest.raises(InputError, match="an arm has 2 to 6 links, got 1"):
        Arm(links=(1,))
    with pytest.raises(InputError, match="either as l1, l2 or as links="):
        Arm(1.0, links=(1.0, 2.0))


def test_forward_kinematics_of_three_links():
    rng = np.random.default_rng(0)
    qs = rng.uniform(-7, 7, (40, 3))
    joints = joints_from_config(ARM3, qs)
    assert joints.shape == (40, 4, 2)
    t1, t12, t123 = qs[:, 0], qs[:, 0] + qs[:, 1], qs.sum(axis=1)
    x = np.cos(t1) + 0.7 * np.cos(t12) + 0.5 * np.cos(t123)
    y = np.sin(t1) + 0.7 * np.sin(t12) + 0.5 * np.sin(t123)
    np.testing.assert_allclose(tip_from_config(ARM3, qs), np.stack([x, y], 1), atol=1e-12)
    np.testing.assert_allclose(joints[:, 2], np.stack([np.cos(t1) + 0.7 * np.cos(t12),
                                                       np.sin(t1) + 0.7 * np.sin(t12)], 1))


@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-10, 10))
def test_inverse_of_three_links_returns_the_tip_and_its_orientation(t1, t2, t3):
    q = np.array([t1, t2, t3])
    tip, phi = tip_from_config(ARM3, q), float(q.sum())
    both = configs_from_tip(ARM3, tip, phi)
    assert both.shape == (2, 3)
    for solution in both:
        np.testing.assert_allclose(tip_from_config(ARM3, solution), tip, atol=1e-9)
        np.testing.assert_allclose(np.cos(solution.sum()), np.cos(phi), atol=1e-9)
        np.testing.assert_allclose(np.sin(solution.sum()), np.sin(phi), atol=1e-9)


def test_inverse_needs_phi_for_three_links_only_and_checks_dof():
    with pytest.raises(InputError, match="needs the tip's orientation phi"):
        configs_from_tip(ARM3, [1.0, 0.5])
    with pytest.raises(InputError, match="a two-link arm takes none"):
        configs_from_tip(Arm(), [1.0, 0.5], 0.3)
    with pytest.raises(Exception, match="wrist point .* out of reach"):
        config_from_tip(ARM3, [2.1, 0.0], "up", np.pi)
    scene = scene3([])
    with pytest.raises(InputError, match=r"shape \(3,\), one angle per joint, got shape \(2,\)"):
        is_free(scene, [0.1, 0.2])


# -- scene format 2 --------------------------------------------------------------------------

def data3(**changes):
    data = {"format": "cspace-assist/scene@2", "name": "t",
            "arm": {"links": [1.0, 0.7, 0.5], "link_radius": 0.0},
            "obstacles": [{"type": "Polygon",
                           "coordinates": [[[1.5, 1.0], [1.8, 1.0], [1.8, 1.3], [1.5, 1.0]]]}],
            "start": {"theta": [0.3, 0.2, 0.1]},
            "target": {"xy": [-1.2, 0.8], "phi": 2.0, "elbow": "up"}}
    data.update(changes)
    return data


def test_a_three_link_scene_round_trips_in_version_2():
    scene = scene_from_dict(data3(information={"model": "proximity", "range": 0.2}))
    assert scene.arm == ARM3 and scene.start.config.shape == (3,)
    assert scene.target.phi == 2.0 and scene.information.range == 0.2
    np.testing.assert_allclose(tip_from_config(ARM3, scene.target.config), [-1.2, 0.8])
    again = scene_from_dict(json.loads(scene_to_json(scene)))
    assert again == scene and scene_to_dict(scene)["format"] == "cspace-assist/scene@2"


def test_a_two_link_scene_with_sensing_is_written_as_version_2():
    from cspace_assist import load_scene
    from cspace_assist.core.scene import Information

    plain = load_scene("paper-fig3")
    assert scene_to_dict(plain)["format"] == "cspace-assist/scene@1"
    sensing = plain.replace(information=Information("tactile"))
    data = scene_to_dict(sensing)
    assert data["format"] == "cspace-assist/scene@2" and data["arm"]["links"] == [1.0, 0.8]
    assert scene_from_dict(data) == sensing


@pytest.mark.parametrize("changes, field, message", [
    ({"arm": {"links": [1.0] * 7}}, "arm.links", "a list of 2 to 6 link lengths"),
    ({"arm": {"links": [1.0, 0.7, 0.5, 0.2]}}, "start.theta", "a list of 4 numbers"),
    ({"arm": {"links": [1.0, 0.7, 0.5, 0.2]}, "start": {"theta": [0.3, 0.2, 0.1, 0.0]}},
     "target", "an arm of four or more links is given by its angles"),
    ({"arm": {"l1": 1.0, "l2": 0.8}}, "arm.links", "missing"),
    ({"start": {"theta": [0.1, 0.2]}}, "start.theta", "a list of 3 numbers"),
    ({"target": {"xy": [-1.2, 0.8], "elbow": "up"}}, "target.phi", "missing"),
    ({"target": {"xy": [-1.2, 0.8], "phi": "up", "elbow": "up"}}, "target.phi",
     "finite number"),
    ({"information": {"model": "sonar"}}, "information.model", "must be one of complete"),
    ({"information": {"model": "proximity"}}, "information.range", "missing"),
    ({"information": {"model": "proximity", "range": -1}}, "information.range", "(0, 10000]"),
])
def test_each_new_field_has_its_own_problem_line(changes, field, message):
    with pytest.raises(SceneError) as info:
        scene_from_dict(data3(**changes), "s.json")
    assert any(line.startswith(f"s.json: {field}: ") and message in line
               for line in info.value.lines()), info.value.lines()


def test_phi_is_refused_for_two_links():
    from cspace_assist import load_scene

    data = scene_to_dict(load_scene("open"))
    data["target"] = {"xy": [1.0, 0.5], "phi": 1.0, "elbow": "up"}
    with pytest.raises(SceneError, match="target.phi: only a three-link arm's pose has phi"):
        scene_from_dict(data, "s.json")


# -- collision -------------------------------------------------------------------------------

SCENE3 = scene3(random_polygons(np.random.default_rng(11), 10, 0.1))
THICK3 = scene3(random_polygons(np.random.default_rng(12), 6, 0.1),
                arm=Arm(links=(1.0, 0.7, 0.5), link_radius=0.04))


@pytest.mark.parametrize("scene", [SCENE3, THICK3], ids=["thin", "thick"])
def test_the_exact_check_matches_shapely_per_obstacle(scene):
    qs = np.random.default_rng(1).uniform(0, TWO_PI, (3000, 3))
    free = are_free(scene, qs)
    np.testing.assert_array_equal(free, ~oracle_blocked(scene, qs))
    assert 0.1 < free.mean() < 0.95
    assert [is_free(scene, q) for q in qs[:50]] == free[:50].tolist()
    clear = link_clearances(scene, qs[:200])
    assert clear.shape == (200, 3) and np.all((clear.min(axis=1) > 0) == free[:200])


def test_the_three_link_bound_covers_every_point_of_each_link():
    rng = np.random.default_rng(2)
    for _ in range(200):
        a = rng.uniform(-3, 3, 3)
        d = rng.uniform(-0.3, 0.3, 3)
        bound = motion_bounds(ARM3, d)
        s = np.linspace(0, 1, 60)[:, None]
        ja, jb = joints_from_config(ARM3, a), joints_from_config(ARM3, a + d)
        for k in range(3):  # points along link k at both ends of the motion
            pa = ja[k] + s * (ja[k + 1] - ja[k])
            pb = jb[k] + s * (jb[k + 1] - jb[k])
            assert np.linalg.norm(pb - pa, axis=1).max() <= bound[k] + 1e-12


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_certified_three_link_motions_are_free_under_a_dense_check(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, TWO_PI, 3)
    b = a + rng.uniform(-0.5, 0.5, 3)
    dense = a + np.linspace(0, 1, 4001)[:, None] * (b - a)
    certified = segment_is_free(SCENE3, a, b)
    if certified:
        assert not oracle_blocked(SCENE3, dense).any()
        assert clearance(SCENE3, dense).min() > 0
    if oracle_blocked(SCENE3, dense).any():
        assert not certified


def test_a_thin_obstacle_between_samples_stops_link_3():
    sliver = shapely.Polygon([(1.95, -0.0005), (2.19, -0.0005), (2.19, 0.0005), (1.95, 0.0005)])
    scene = scene3([sliver])
    a, b = np.array([-0.2, 0.0, 0.0]), np.array([0.2, 0.0, 0.0])
    samples = a + np.linspace(0, 1, 41)[:, None] * (b - a)
    dense = a + np.linspace(0, 1, 100_001)[:, None] * (b - a)
    assert not oracle_blocked(scene, samples[[0, 1, 39, 40]]).any()
    assert oracle_blocked(scene, dense).any()
    assert not segment_is_free(scene, a, b)


# -- the map of T^3 --------------------------------------------------------------------------

@pytest.mark.parametrize("scene", [SCENE3, THICK3], ids=["thin", "thick"])
def test_the_map_of_t3_is_exact_at_every_cell_centre(scene):
    n = 32
    cmap = compute_cspace(scene, n)
    assert cmap.occupied.shape == (n, n, n) and cmap.dof == 3
    c = cell_centres(n)
    grid = np.stack(np.meshgrid(c, c, c, indexing="ij"), -1).reshape(-1, 3)
    np.testing.assert_array_equal(cmap.occupied, oracle_blocked(scene, grid).reshape(n, n, n))


def flood_labels(mask, full):
    """Components by breadth-first search on the torus: the oracle for label_on_torus."""
    shape = mask.shape
    steps = [s for s in np.ndindex(*(3,) * mask.ndim) if any(v != 1 for v in s)]
    steps = [np.array(s) - 1 for s in steps]
    if not full:
        steps = [s for s in steps if np.abs(s).sum() == 1]
    labels = np.zeros(shape, dtype=int)
    count = 0
    for cell in zip(*np.nonzero(mask), strict=True):
        if labels[cell]:
            continue
        count += 1
        labels[cell] = count
        queue = deque([np.array(cell)])
        while queue:
            here = queue.popleft()
            for s in steps:
                there = tuple((here + s) % shape)
                if mask[there] and not labels[there]:
                    labels[there] = count
                    queue.append(np.array(there))
    return labels


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from([(7, 7), (5, 6, 4)]), st.booleans())
def test_components_on_the_torus_match_a_flood_fill(seed, shape, full):
    mask = np.random.default_rng(seed).random(shape) < 0.45
    connectivity = 3 ** len(shape) - 1 if full else 2 * len(shape)
    ours, oracle = label_on_torus(mask, connectivity), flood_labels(mask, full)
    assert ours.max() == oracle.max()
    # The same partition: each of our labels is one of the oracle's, one to one.
    pairs = {(a, b) for a, b in zip(ours[mask], oracle[mask], strict=True)}
    assert len(pairs) == ours.max()


def test_a_wall_of_link_1_cuts_t3_and_path_exists_says_so():
    posts = [box(0.5, 0.45, 0.6, 0.55), box(-0.6, -0.55, -0.5, -0.45)]  # within link 1's reach
    scene = scene3(posts, start=(0.0, 0.0, 0.0), target=(np.pi, 0.0, 0.0))
    cmap = compute_cspace(scene, 24)
    assert cmap.free_component_count == 2 and not cmap.path_exists
    assert compute_cspace(scene.replace(obstacles=posts[:1]), 24).path_exists


# -- paths with three angles -----------------------------------------------------------------

def test_a_three_link_path_is_written_and_read_with_theta3(tmp_path):
    scene = scene3([box(1.9, 1.9, 2.0, 2.0)])
    theta = np.array([[0.3, 0.2, 0.1], [0.35, 0.25, 0.2], [0.4, 0.3, 0.4]])
    write_path(tmp_path / "p.json", scene, theta, [0.0, 0.5, 1.0])
    write_path(tmp_path / "p.csv", scene, theta, [0.0, 0.5, 1.0])
    record = read_path(tmp_path / "p.json")
    np.testing.assert_array_equal(record.theta, theta)
    assert (tmp_path / "p.csv").read_text().splitlines()[0] == "t,theta1,theta2,theta3,x,y"
    t, back, tips = read_path_csv(tmp_path / "p.csv")
    np.testing.assert_array_equal(back, theta)
    np.testing.assert_allclose(tips, tip_from_config(scene.arm, theta))
    data = json.loads((tmp_path / "p.json").read_text())
    data["samples"][1]["theta"] = [0.35, 0.25]
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(Exception, match=r"samples\[1\].theta: must be a list of 3 numbers"):
        read_path(tmp_path / "bad.json")


# -- the built-in three-link scene, end to end -----------------------------------------------

def test_three_link_demo_validates_maps_and_plans_to_certified_paths(tmp_path):
    from typer.testing import CliRunner

    from cspace_assist import load_scene, path_is_free
    from cspace_assist.apps.cli import app
    from cspace_assist.core.scene_io import write_scene

    scene = load_scene("three-link-demo")
    assert scene.arm.dof == 3 and len(scene.obstacles) == 6
    write_scene(scene, tmp_path / "demo.json")
    assert json.loads((tmp_path / "demo.json").read_text())["format"] == "cspace-assist/scene@2"
    runner = CliRunner()
    assert runner.invoke(app, ["scene", "validate", str(tmp_path / "demo.json")]).exit_code == 0
    n = 64
    cmap = compute_cspace(scene, n)
    c = cell_centres(n)
    grid = np.stack(np.meshgrid(c, c, c, indexing="ij"), -1).reshape(-1, 3)
    np.testing.assert_array_equal(cmap.occupied, oracle_blocked(scene, grid).reshape(n, n, n))
    a, b = scene.start.config, scene.target.config
    assert not any(segment_is_free(scene, a, a + d) for d in straight_displacements(a, b))
    for planner in ("rrtconnect", "optimal"):
        for suffix in ("json", "csv"):
            out = tmp_path / f"{planner}.{suffix}"
            result = runner.invoke(app, ["plan", str(tmp_path / "demo.json"), "--planner",
                                         planner, "--out", str(out)])
            assert result.exit_code == 0, result.output
        record = read_path(tmp_path / f"{planner}.json")
        assert record.theta.shape[1] == 3 and record.metrics["valid"]
        assert path_is_free(scene, record.theta)
        dense = np.concatenate([p + np.linspace(0, 1, 400)[:, None] * (q - p)
                                for p, q in zip(record.theta[:-1], record.theta[1:],
                                                strict=True)])
        assert not oracle_blocked(scene, dense).any()
        header = (tmp_path / f"{planner}.csv").read_text().splitlines()[0]
        assert header == "t,theta1,theta2,theta3,x,y"


def test_the_picture_of_a_three_link_scene_shows_two_slices_and_the_overview(tmp_path):
    from cspace_assist import load_scene
    from cspace_assist.apps.plotting import OVERVIEW_SLICES, cspace_figure, overview_angles

    cmap = compute_cspace(load_scene("three-link-demo"), 32)
    fig = cspace_figure(cmap)
    titles = [ax.get_title() for ax in fig.axes if ax.get_label() != "overview"]
    assert len(titles) == 3 and titles[0].startswith("W-space")
    overview = [ax for ax in fig.axes if ax.get_label() == "overview"]
    assert len(overview) == OVERVIEW_SLICES + 1  # the small multiples and the strip
    for ax, theta3 in zip(overview, overview_angles(cmap.resolution), strict=False):
        # Each small multiple is the map's slice at its theta3 (the oracle: the map itself).
        k = int(theta3 / (TWO_PI / 32))
        np.testing.assert_array_equal(ax.images[0].get_array(), cmap.occupied[:, :, k].T)
    strip = overview[-1]
    blocked = strip.collections[0].get_paths()[0].vertices[:, 1].max()
    assert blocked == pytest.approx(cmap.occupied.mean(axis=(0, 1)).max())
    start, target = load_scene("three-link-demo").start.theta[2], \
        load_scene("three-link-demo").target.theta[2]
    h = TWO_PI / 32  # a slice is named by the theta3 of its cells' centre
    for theta3, title in ((start, titles[1]), (target, titles[2])):
        centre = (np.floor(theta3 % TWO_PI / h) + 0.5) * h
        assert abs(centre - theta3 % TWO_PI) <= h / 2
        assert f"slice at θ3 = {centre:.2f} rad" in title


def test_a_bench_with_a_three_link_task_answers_the_papers_question(tmp_path):
    """Bug1 says it cannot run; the three simulated operators run (the whole map, the slice
    only, W-space), and the comparison is printed, in results.json and in pictures/, its
    figures those of the records."""
    from typer.testing import CliRunner

    from cspace_assist import load_scene
    from cspace_assist.apps.cli import app
    from cspace_assist.core.scene_io import write_scene

    suite = tmp_path / "suite"
    suite.mkdir()
    write_scene(load_scene("three-link-demo"), suite / "demo.json")
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["bench", "--suite", str(suite), "--planners",
                                      "rrtconnect", "--runs", "2", "--out", str(out)],
                                env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    document = json.loads((out / "results.json").read_text())
    by_method = {}
    for r in document["records"]:
        by_method.setdefault(r["method"], []).append(r)
    assert by_method["bug1"][0]["status"] == "not_applicable"
    assert by_method["bug1"][0]["outcome"] == "not applicable: two-link arms only"
    for method in ("simulated-cspace", "simulated-cspace-slice", "simulated-wspace"):
        assert len(by_method[method]) == 3
        assert all(r["status"] != "not_applicable" for r in by_method[method])
    assert all(r["success"] for r in by_method["simulated-cspace"])
    assert by_method["optimal"][0]["success"] and len(by_method["rrtconnect"]) == 2
    row = next(line for line in result.stdout.splitlines() if "bug1" in line)
    assert "n/a: two-link" in " ".join(row.split())
    assert "bug1" not in document["summary"]
    compared = document["higher_dimensional"]
    assert list(compared) == ["simulated-wspace", "simulated-cspace-slice", "simulated-cspace",
                              "rrtconnect", "optimal"]
    for method, row in compared.items():
        mine = by_method[method]
        assert row["successes"] == sum(r["success"] for r in mine) and row["runs"] == len(mine)
        lengths = [r["path_length"] / by_method["optimal"][0]["path_length"]
                   for r in mine if r["success"]]
        if lengths:
            assert row["median_ratio_to_optimum"] == pytest.approx(np.median(lengths))
    assert "Does a 3-D C-space still help?" in result.stdout
    line = next(line for line in result.stdout.splitlines() if "the slice only" in line)
    slice_row = compared["simulated-cspace-slice"]
    assert f"{slice_row['successes']}/{slice_row['runs']}" in line
    assert (out / "pictures" / "higher-dimensional.png").stat().st_size > 10_000
