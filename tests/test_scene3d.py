"""3-D scenes (``cspace-assist/scene@3``): a URDF arm among 3-D obstacles, checked field by
field, and refused by the commands that take planar scenes only, in one line."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import SceneError
from cspace_assist.core.scene3d import SCENE3D_FORMAT, read_scene3d, scene3d_from_dict

LIMITED = ('<robot name="limited"><link name="a"/><link name="b"/><link name="c"/>'
           '<joint name="pan" type="continuous"><parent link="a"/><child link="b"/>'
           '<axis xyz="0 0 1"/></joint><joint name="lift" type="revolute"><parent link="b"/>'
           '<child link="c"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>'
           '<limit lower="-1.5" upper="1.5"/></joint></robot>')


CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for x in (0, 1) for y in (0, 1) for z in (0, 1))


def scene(**changes):
    data = {"format": SCENE3D_FORMAT, "name": "shelf",
            "arm": {"urdf": "planar2", "joints": ["joint1", "joint2"]},
            "obstacles": [{"name": "table", "box": {"size": [1.2, 0.8, 0.05]},
                           "pose": {"xyz": [0.5, 0.0, -0.03], "rpy": [0, 0, 0.3]}},
                          {"sphere": {"radius": 0.1}, "pose": {"xyz": [0.4, 0.2, 0.5]}},
                          {"cylinder": {"radius": 0.05, "length": 0.6}},
                          {"capsule": {"radius": 0.05, "length": 0.6}}],
            "allowed_pairs": [["base_link", "link2"]],
            "start": {"theta": [0.0, -1.0]}, "target": {"theta": [1.2, -0.6]}}
    data.update(changes)
    return data


def test_a_3d_scene_is_read_whole():
    s = scene3d_from_dict(scene())
    assert s.name == "shelf" and s.dof == 2 and s.steered == ("joint1", "joint2")
    assert s.obstacle_names == ("table", "O2", "O3", "O4")
    assert [o.kind for o in s.obstacles] == ["box", "sphere", "cylinder", "capsule"]
    np.testing.assert_allclose(s.obstacles[0].size, [1.2, 0.8, 0.05])
    np.testing.assert_allclose(s.obstacles[0].frame[:3, 3], [0.5, 0.0, -0.03])
    np.testing.assert_allclose(s.obstacles[0].frame[:2, 0], [np.cos(0.3), np.sin(0.3)])
    assert s.allowed_pairs == {frozenset({"base_link", "link2"})}
    np.testing.assert_allclose(s.start, [0.0, -1.0])
    assert s.limits == (None, None)  # continuous joints: circles
    tool = scene3d_from_dict(scene(target={"xyz": [0.5, 0.5, 0.2]}))
    assert tool.target is None and tool.target_xyz.tolist() == [0.5, 0.5, 0.2]


def test_a_urdf_beside_the_scene_with_a_limited_joint(tmp_path):
    (tmp_path / "arm.urdf").write_text(LIMITED)
    file = tmp_path / "scene.json"
    file.write_text(json.dumps(scene(arm={"urdf": "arm.urdf", "joints": ["pan", "lift"]},
                                     allowed_pairs=[])))
    s = read_scene3d(file)
    assert s.limits == (None, (-1.5, 1.5)) and s.robot.name == "limited"
    file.write_text(json.dumps(scene(arm={"urdf": "arm.urdf", "joints": ["pan", "lift"]},
                                     allowed_pairs=[], target={"theta": [0.0, 2.0]})))
    with pytest.raises(SceneError, match=r"target.theta\[1\]: lift is limited to \[-1.5, 1.5\]"):
        read_scene3d(file)


@pytest.mark.parametrize("changes, field", [
    ({"format": "cspace-assist/scene@9"}, "format"),
    ({"name": ""}, "name"),
    ({"colour": "red"}, "colour"),
    ({"arm": {"urdf": "ur99", "joints": ["joint1", "joint2"]}}, "arm.urdf"),
    ({"arm": {"urdf": "../arm.urdf", "joints": ["joint1", "joint2"]}}, "arm.urdf"),
    ({"arm": {"urdf": "/etc/arm.urdf", "joints": ["joint1", "joint2"]}}, "arm.urdf"),
    ({"arm": {"urdf": "planar2", "joints": ["joint1"]}}, "arm.joints"),
    ({"arm": {"urdf": "planar2", "joints": ["joint1", "joint1"]}}, "arm.joints"),
    ({"arm": {"urdf": "planar2", "joints": ["joint1", "tool_joint"]}}, "arm.joints"),
    ({"arm": {"urdf": "planar3", "joints": ["joint1", "joint2"], "fixed": {"joint1": 0}}},
     "arm.fixed.joint1"),
    ({"arm": {"urdf": "planar3", "joints": ["joint1", "joint2"],
              "fixed": {"joint3": "up"}}}, "arm.fixed.joint3"),
    ({"arm": {"urdf": "planar2", "joints": ["joint1", "joint2"], "padding": -1}},
     "arm.padding"),
    ({"obstacles": [{"box": {"size": [1, 1]}}]}, "obstacles[0].box.size"),
    ({"obstacles": [{"sphere": {"radius": -0.1}}]}, "obstacles[0].sphere.radius"),
    ({"obstacles": [{"sphere": {"radius": 0.1}, "box": {"size": [1, 1, 1]}}]}, "obstacles[0]"),
    ({"obstacles": [{"sphere": {"radius": 0.1}, "pose": {"xyz": [0, "x", 0]}}]},
     "obstacles[0].pose.xyz"),
    ({"obstacles": [{"mesh": {"file": "part.stl"}}]}, "obstacles[0].mesh.file"),
    ({"obstacles": [{"mesh": {"file": "../part.stl"}}]}, "obstacles[0].mesh.file"),
    ({"obstacles": [{"mesh": {"file": "flat.obj"}}]}, "obstacles[0].mesh.file"),
    ({"obstacles": [{"mesh": {"file": "cube.obj", "scale": [1, 0, 1]}}]},
     "obstacles[0].mesh.scale"),
    ({"allowed_pairs": [["link1", "nowhere"]]}, "allowed_pairs[0]"),
    ({"start": {"theta": [0.0]}}, "start.theta"),
    ({"target": {"theta": [0.0, float("nan")]}}, "target.theta"),
])
def test_each_problem_names_its_field(changes, field, tmp_path):
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n")
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    with pytest.raises(SceneError) as caught:
        scene3d_from_dict(scene(**changes), "scene.json", tmp_path)
    assert field in [f for f, _ in caught.value.problems], caught.value.problems
    assert all(line.startswith("scene.json: ") for line in caught.value.lines())


def test_the_commands_check_a_3d_scene_or_say_in_one_line_that_they_take_planar_ones(
        tmp_path):
    file = tmp_path / "shelf.json"
    file.write_text(json.dumps(scene()))
    checked = CliRunner().invoke(app, ["scene", "validate", str(file)])
    assert checked.exit_code == 0 and "valid 3-D scene 'shelf'" in checked.stdout
    assert "2 steered joints (joint1, joint2)" in checked.stdout
    shown = CliRunner().invoke(app, ["scene", "show", str(file)])
    assert shown.exit_code == 2 and "scene@3" in shown.stderr
    assert len(shown.stderr.strip().splitlines()) == 1
    with pytest.raises(SceneError, match="scene validate"):
        load_scene(str(file))
    file.write_text(json.dumps(scene(name="")))
    bad = CliRunner().invoke(app, ["scene", "validate", str(file)])
    assert bad.exit_code == 2 and "shelf.json: name:" in bad.stderr


def test_a_mesh_obstacle_is_taken_by_its_convex_hull(tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "cube.obj").write_text(CUBE_OBJ + "v 0.5 0.5 0.5\n")
    s = scene3d_from_dict(scene(obstacles=[{"mesh": {"file": "parts/cube.obj",
                                                      "scale": [0.1, 0.2, 0.3]},
                                             "pose": {"xyz": [1, 0, 0]}}]), "s.json", tmp_path)
    (mesh,) = s.obstacles
    assert mesh.kind == "mesh" and mesh.file == (tmp_path / "parts" / "cube.obj").resolve()
    assert len(mesh.hull) == 8  # the inner vertex is not on the hull
    np.testing.assert_allclose(mesh.hull.max(axis=0), [0.1, 0.2, 0.3])
