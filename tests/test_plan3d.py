"""Planning a 3-D scene's task: the optimum on the map and OMPL's planners over the steered
joints, every path certified; the path files that name the joints; the command line."""

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from cspace_assist.apps.cli import app
from cspace_assist.core.collision3d import Collider
from cspace_assist.core.errors import InputError, UnsafePathError
from cspace_assist.core.path_io3d import write_path3d
from cspace_assist.core.scene3d import read_scene3d
from planners.plan3d import plan3d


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
