"""Planning a 3-D scene's task: the optimum on the map and OMPL's planners over the steered
joints, every path certified; the path files that name the joints; the command line."""

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from cspace_assist.apps.cli import app
from cspace_assist.core.collision3d import Collider
from cspace_assist.core.cspace_map3d import short_change
from cspace_assist.core.errors import InputError, UnsafePathError
from cspace_assist.core.path_io3d import write_path3d
from cspace_assist.core.scene3d import builtin_scene3d_names, read_scene3d
from planners.plan3d import lower_bound3d, plan3d


@pytest.fixture(scope="module")
def shelf():
    return read_scene3d("ur5-shelf")


@pytest.mark.parametrize("planner", ["optimal", "rrtconnect"])
def test_the_shelf_is_planned_and_every_instant_of_the_path_is_free(shelf, planner):
    collider = Collider(shelf)
    result = plan3d(shelf, planner, time_limit=5.0, collider=collider)
    assert result.succeeded, result.summary()
    path = result.path
    np.testing.assert_allclose(path[0], shelf.start)
    np.testing.assert_allclose(path[-1], shelf.target, atol=1e-9)
    for (low, high), axis in zip(shelf.limits, path.T, strict=True):  # limited: within
        assert low <= axis.min() and axis.max() <= high
    instants = np.concatenate([a + np.linspace(0, 1, 200)[:, None] * (b - a)
                               for a, b in zip(path[:-1], path[1:], strict=True)])
    assert collider.free_many(instants).all()
    # No path is shorter than the straight one, which the shelf's front blocks.
    assert result.path_length > np.abs(shelf.target - shelf.start).sum() + 1e-3


def test_the_optimum_is_deterministic_and_no_longer_than_ompls(shelf):
    optimum = plan3d(shelf, "optimal")
    again = plan3d(shelf, "optimal")
    sampled = plan3d(shelf, "rrt", seed=3, time_limit=5.0)
    np.testing.assert_array_equal(optimum.path, again.path)
    assert optimum.succeeded and sampled.succeeded
    assert optimum.path_length <= sampled.path_length


def test_other_planners_and_a_tool_point_target_are_refused_in_one_line(shelf):
    from cspace_assist.core.scene3d import scene3d_from_dict

    with pytest.raises(InputError, match="does not plan 3-D scenes"):
        plan3d(shelf, "bug1")
    pointed = scene3d_from_dict({**shelf.document, "target": {"xyz": [0.7, 0.1, 0.42]}},
                                "pointed", shelf.source.rsplit("/", 1)[0])
    with pytest.raises(InputError, match="target.theta"):
        plan3d(pointed, "optimal")


def test_an_uncertified_path_is_not_written(shelf, tmp_path):
    through = np.array([shelf.start, shelf.target])  # the straight way: into the shelf
    with pytest.raises(UnsafePathError):
        write_path3d(tmp_path / "p.json", shelf, through, source="test")
    assert not (tmp_path / "p.json").exists()


def test_plan_writes_a_path_file_naming_the_steered_joints(tmp_path):
    runner = CliRunner()
    out = tmp_path / "shelf.json"
    done = runner.invoke(app, ["plan", "ur5-shelf", "--planner", "rrtconnect", "--out",
                               str(out)])
    assert done.exit_code == 0, done.output
    record = json.loads(out.read_text())
    assert record["joints"] == ["shoulder_lift_joint", "elbow_joint"]
    assert record["metrics"]["valid"] and record["scene"]["name"] == "ur5-shelf"
    assert len(record["samples"]) >= 3
    table = tmp_path / "shelf.csv"
    coarse = runner.invoke(app, ["plan", "ur5-shelf", "--planner", "optimal", "--resolution",
                                 "64", "--out", str(table)])
    assert coarse.exit_code == 1 and "no path on the 64 x 64 map" in coarse.output
    assert not table.exists()
    done = runner.invoke(app, ["plan", "ur5-shelf", "--planner", "optimal", "--out",
                               str(table)])
    assert done.exit_code == 0, done.output
    rows = list(csv.reader(table.open()))
    assert rows[0] == ["t", "shoulder_lift_joint", "elbow_joint", "x", "y", "z"]
    assert len(rows) > 3 and float(rows[-1][3]) > 0.5  # the tool point inside the shelf
    refused = runner.invoke(app, ["plan", "ur5-shelf", "--planner", "bug1", "--out",
                                  str(tmp_path / "b.json")])
    assert refused.exit_code == 2 and "does not plan 3-D scenes" in refused.output
    assert not (tmp_path / "b.json").exists()


@pytest.mark.parametrize("name", ["elbow3-cage", "paper-fig3-3d", "ur5-around-post",
                                  "ur5-shelf"])
def test_each_built_in_3d_scene_is_a_task_the_planners_solve_certified(name):
    from cspace_assist.core.scene3d import builtin_scene3d_names

    assert name in builtin_scene3d_names()
    scene = read_scene3d(name)
    collider = Collider(scene)
    assert collider.is_free(scene.start) and collider.is_free(scene.target)
    assert not collider.segment_is_free(scene.start, scene.target)  # not the straight way
    for planner in ("optimal", "rrtconnect"):
        result = plan3d(scene, planner, time_limit=5.0, collider=collider)
        assert result.succeeded, (name, result.summary())


def test_a_trajectory_gives_every_joint_of_the_urdf_the_held_ones_at_rest(shelf, tmp_path):
    from cspace_assist.core.path_io3d import write_trajectory3d
    from cspace_assist.core.trajectory import read_trajectory

    collider = Collider(shelf)
    path = plan3d(shelf, "optimal", collider=collider).path
    out = tmp_path / "shelf.traj.json"
    timed = write_trajectory3d(out, shelf, path, 1.0, 2.0, collider=collider)
    document = json.loads(out.read_text())
    names = [j.name for j in shelf.chain if j.moves]
    assert document["joint_names"] == names and len(names) == 6
    back = read_trajectory(out)
    lift, elbow = names.index("shoulder_lift_joint"), names.index("elbow_joint")
    held = [k for k in range(6) if k not in (lift, elbow)]
    np.testing.assert_allclose(back.positions[:, held], np.array(
        [[shelf.fixed.get(names[k], 0.0) for k in held]] * len(back.t)))
    assert not back.velocities[:, held].any()
    np.testing.assert_allclose(back.positions[0, [lift, elbow]], shelf.start)
    np.testing.assert_allclose(back.positions[-1, [lift, elbow]], shelf.target, atol=1e-9)
    assert collider.free_many(back.positions[:, [lift, elbow]]).all()
    assert np.abs(back.velocities).max() <= 1.0 + 1e-9 and timed.t[-1] > 0


def test_an_unseen_urdf_with_primitives_and_a_mesh_validates_maps_and_plans(tmp_path):
    """A URDF and a scene the project has never seen, from files, through the commands."""
    cube = "".join(f"v {x} {y} {z}\n" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1))
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "block.obj").write_text(cube)
    (tmp_path / "arm.urdf").write_text(
        '<robot name="two"><link name="base"><collision><geometry><box size="0.2 0.2 0.1"/>'
        '</geometry></collision></link>'
        '<link name="upper"><collision><origin xyz="0.25 0 0" rpy="0 1.5708 0"/><geometry>'
        '<cylinder radius="0.04" length="0.5"/></geometry></collision></link>'
        '<link name="fore"><collision><origin xyz="0.2 0 0"/><geometry>'
        '<mesh filename="parts/block.obj" scale="0.2 0.03 0.03"/></geometry></collision></link>'
        '<joint name="pan" type="continuous"><parent link="base"/><child link="upper"/>'
        '<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/></joint>'
        '<joint name="bend" type="revolute"><parent link="upper"/><child link="fore"/>'
        '<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint></robot>')
    (tmp_path / "task.json").write_text(json.dumps({
        "format": "cspace-assist/scene@3", "name": "unseen",
        "arm": {"urdf": "arm.urdf", "joints": ["pan", "bend"]},
        "obstacles": [{"name": "post", "box": {"size": [0.1, 0.1, 0.6]},
                       "pose": {"xyz": [0.0, 0.6, 0.2]}},
                      {"name": "rock", "mesh": {"file": "parts/block.obj",
                                                "scale": [0.1, 0.1, 0.1]},
                       "pose": {"xyz": [-0.6, 0.0, 0.2]}}],
        "start": {"theta": [0.0, 0.0]}, "target": {"theta": [2.2, 1.0]}}))
    runner, task = CliRunner(), str(tmp_path / "task.json")
    checked = runner.invoke(app, ["scene", "validate", task])
    assert checked.exit_code == 0 and "valid 3-D scene 'unseen'" in checked.output
    mapped = runner.invoke(app, ["cspace", task, "--out", str(tmp_path / "map.npy")])
    assert mapped.exit_code == 0, mapped.output
    occupied = np.load(tmp_path / "map.npy")
    assert occupied.shape == (64, 64) and occupied.any() and not occupied.all()
    for planner in ("optimal", "rrtconnect"):
        out = tmp_path / f"{planner}.json"
        done = runner.invoke(app, ["plan", task, "--planner", planner, "--out", str(out)])
        assert done.exit_code == 0, done.output
        record = json.loads(out.read_text())
        assert record["metrics"]["valid"] and record["joints"] == ["pan", "bend"]


def test_plan_draws_the_path_over_the_map_of_two_steered_joints(tmp_path):
    runner = CliRunner()
    picture = tmp_path / "shelf.png"
    done = runner.invoke(app, ["plan", "ur5-shelf", "--planner", "rrtconnect", "--out",
                               str(tmp_path / "p.json"), "--plot", str(picture)])
    assert done.exit_code == 0, done.output
    assert picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and f"wrote {picture}" in done.output
    three = runner.invoke(app, ["plan", "elbow3-cage", "--planner", "rrtconnect", "--out",
                                str(tmp_path / "q.json"), "--plot", str(tmp_path / "q.png")])
    assert three.exit_code == 2 and "steers 3" in three.output
    assert not (tmp_path / "q.json").exists() and not (tmp_path / "q.png").exists()


def test_a_cell_certified_blocked_collides_everywhere_in_it():
    """`blocked_many` against the exact contact test at many configurations in each cell."""
    from cspace_assist.core.cspace_map3d import axis_spans

    scene = read_scene3d("ur5-around-post")
    collider = Collider(scene)
    n = 96
    spans = axis_spans(scene)
    widths = np.array([(high - low) / n for low, high in spans])
    rng = np.random.default_rng(3)
    centres = np.array([low for low, _ in spans]) + (rng.integers(0, n, (3000, 2)) + 0.5) * widths
    blocked = collider.blocked_many(centres, widths / 2)
    assert 50 < blocked.sum() < len(centres)  # some, not all
    inside = centres[blocked][:, None] + rng.uniform(-0.5, 0.5, (blocked.sum(), 40, 2)) * widths
    corners = centres[blocked][:, None] + np.array([[-1, -1], [-1, 1], [1, -1], [1, 1]]) * (
        widths / 2)
    for points in (inside, corners):
        assert not collider.free_many(points.reshape(-1, 2)).any()


@pytest.mark.parametrize("name", builtin_scene3d_names())
def test_the_lower_bound_is_below_every_certified_path_and_above_free_space(name):
    scene = read_scene3d(name)
    resolution = 256 if scene.dof == 2 else 32
    bound = lower_bound3d(scene, resolution)
    free_space = float(np.abs(short_change(scene.start, scene.target, scene.limits)).sum())
    assert free_space * (1 - 1e-6) <= bound < np.inf
    lengths = [plan3d(scene, "optimal").path_length] + [
        plan3d(scene, "rrtconnect", seed=seed, time_limit=0.5).path_length for seed in (0, 1)]
    assert all(bound <= length for length in lengths if np.isfinite(length))
    assert lower_bound3d(scene, resolution, within=0.05) == pytest.approx(bound - 0.05)


def test_the_lower_bound_sees_the_obstacles_where_cells_are_fine():
    scene = read_scene3d("ur5-around-post")  # the straight way blocked by the post
    free_space = float(np.abs(short_change(scene.start, scene.target, scene.limits)).sum())
    coarse, fine = lower_bound3d(scene, 128), lower_bound3d(scene, 256)
    assert free_space < coarse <= fine < plan3d(scene, "optimal").path_length


def test_paper_fig3_3d_has_paper_fig3s_lower_bound():
    """The extruded scene's certified bound, from its capsules and prisms (mesh hulls), is the
    planar scene's, from its polygons (`planners.grid_optimum.lower_bound`), at 128 cells."""
    from cspace_assist import load_scene
    from planners.grid_optimum import lower_bound

    scene = read_scene3d("paper-fig3-3d")
    planar = lower_bound(load_scene("paper-fig3"), 128)
    assert lower_bound3d(scene, 128) == pytest.approx(planar, rel=1e-6)
    free_space = float(np.abs(short_change(scene.start, scene.target, scene.limits)).sum())
    assert planar > 1.5 * free_space  # a bound that sees the obstacles


def test_a_cylinder_certifies_the_cells_deep_inside_it():
    """Cells whose arm's axis lies deep in a cylinder (by its inscribed prism) are blocked;
    each collides at every configuration sampled in it."""
    from cspace_assist.core.cspace_map3d import axis_spans
    from cspace_assist.core.scene3d import SCENE3D_FORMAT, scene3d_from_dict

    scene = scene3d_from_dict({
        "format": SCENE3D_FORMAT, "name": "a drum",
        "arm": {"urdf": "planar2", "joints": ["joint1", "joint2"]},
        "obstacles": [{"cylinder": {"radius": 0.35, "length": 2.0},
                       "pose": {"xyz": [1.2, 0.0, 0.0]}}],
        "start": {"theta": [2.5, 0.0]}, "target": {"theta": [-2.5, 0.0]}})
    collider = Collider(scene)
    n = 64
    spans = axis_spans(scene)
    widths = np.array([(high - low) / n for low, high in spans])
    grid = np.stack(np.meshgrid(*[low + (np.arange(n) + 0.5) * w for (low, _), w in
                                  zip(spans, widths, strict=True)], indexing="ij"), -1)
    centres = grid.reshape(-1, 2)
    blocked = collider.blocked_many(centres, widths / 2)
    assert blocked.sum() > 20
    rng = np.random.default_rng(5)
    inside = centres[blocked][:, None] + rng.uniform(-0.5, 0.5, (blocked.sum(), 20, 2)) * widths
    assert not collider.free_many(inside.reshape(-1, 2)).any()
