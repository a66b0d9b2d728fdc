"""The map of a 3-D scene: paper-fig3 extruded into tall prisms for the planar arm as a URDF
gives paper-fig3's planar map at every cell centre, which checks the 3-D path end to end."""

from importlib import resources

import numpy as np
import pytest

from cspace_assist import compute_cspace, load_scene
from cspace_assist.core.cspace_map3d import axis_centres, compute_cspace3d
from cspace_assist.core.errors import InputError
from cspace_assist.core.scene3d import read_scene3d

BUILT_IN = resources.files("cspace_assist") / "scenes3d"


def test_paper_fig3_3d_is_paper_fig3_cell_for_cell():
    scene = read_scene3d(BUILT_IN / "paper-fig3-3d.json")
    planar = compute_cspace(load_scene("paper-fig3"), 48).occupied
    extruded = compute_cspace3d(scene, 48)
    assert planar.any() and (~planar).any()
    np.testing.assert_array_equal(extruded, planar)


def test_a_limited_axis_spans_its_limits_and_the_map_is_bounded(tmp_path):
    import json

    (tmp_path / "arm.urdf").write_text(
        '<robot name="r"><link name="a"/><link name="b"/><link name="c"/>'
        '<joint name="pan" type="continuous"><parent link="a"/><child link="b"/>'
        '<axis xyz="0 0 1"/></joint><joint name="lift" type="revolute"><parent link="b"/>'
        '<child link="c"/><axis xyz="0 1 0"/><limit lower="-1" upper="1"/></joint></robot>')
    file = tmp_path / "s.json"
    file.write_text(json.dumps({
        "format": "cspace-assist/scene@3", "name": "limited",
        "arm": {"urdf": "arm.urdf", "joints": ["pan", "lift"]}, "obstacles": [],
        "start": {"theta": [0, 0]}, "target": {"theta": [1, 0.5]}}))
    scene = read_scene3d(file)
    pan, lift = axis_centres(scene, 4)
    np.testing.assert_allclose(lift, [-0.75, -0.25, 0.25, 0.75])
    np.testing.assert_allclose(pan, (np.arange(4) + 0.5) * np.pi / 2)
    assert not compute_cspace3d(scene, 8).any()  # nothing to touch
    with pytest.raises(InputError, match="cells in all"):
        compute_cspace3d(scene, 10_000)


def test_the_cspace_command_maps_a_3d_scene(tmp_path):
    import shutil

    from typer.testing import CliRunner

    from cspace_assist.apps.cli import app

    shutil.copy(BUILT_IN / "paper-fig3-3d.json", tmp_path / "s.json")
    shutil.copytree(BUILT_IN / "paper-fig3-3d", tmp_path / "paper-fig3-3d")
    saved = CliRunner().invoke(app, ["cspace", str(tmp_path / "s.json"), "--out",
                                     str(tmp_path / "m.npy"), "-n", "24"])
    assert saved.exit_code == 0 and "24 x 24 map of joint1, joint2" in saved.stdout
    np.testing.assert_array_equal(np.load(tmp_path / "m.npy"),
                                  compute_cspace(load_scene("paper-fig3"), 24).occupied)
    drawn = CliRunner().invoke(app, ["cspace", str(tmp_path / "s.json"), "--out",
                                     str(tmp_path / "m.png"), "-n", "16"])
    assert drawn.exit_code == 0 and (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"


def test_ur5_shelf_maps_as_fcl_sees_each_cell_centre_and_its_straight_way_is_blocked():
    """The compiled kernels' map against FCL's contact test at every cell centre, the shapes
    placed by the URDF's own kinematics (`link_frames`); the task as the scene says."""
    import fcl

    from cspace_assist.core.collision3d import Collider
    from cspace_assist.core.urdf import link_frames

    scene = read_scene3d("ur5-shelf")
    collider = Collider(scene)
    assert collider.compiled_only
    occupied = compute_cspace3d(scene, 24)
    geometry = {"box": lambda s: fcl.Box(*s), "sphere": lambda s: fcl.Sphere(s[0]),
                "capsule": lambda s: fcl.Capsule(*s)}

    def placed(shape, frame):
        return fcl.CollisionObject(geometry[shape.kind](shape.size),
                                   fcl.Transform(frame[:3, :3], frame[:3, 3]))

    obstacles = [placed(o, o.frame) for o in scene.obstacles]
    owners = [j.child for j in scene.chain] + [scene.robot.root]
    pairs = {(a, b) for a, b in collider._pairs.tolist()}
    lift, elbow = axis_centres(scene, 24)
    for i, a in enumerate(lift):
        for k, b in enumerate(elbow):
            frames = np.concatenate([link_frames(scene.chain, np.array([a, b]), scene.fixed,
                                                 scene.steered), np.eye(4)[None]])
            shapes = [placed(s, frames[n] @ s.frame) for n, link in enumerate(owners)
                      for s in scene.robot.collisions.get(link, ())]
            hit = any(fcl.collide(s, o, fcl.CollisionRequest(), fcl.CollisionResult())
                      for s in shapes for o in obstacles) or any(
                fcl.collide(shapes[p], shapes[q], fcl.CollisionRequest(), fcl.CollisionResult())
                for p, q in pairs)
            assert occupied[i, k] == hit, (a, b)
    assert 0.3 < occupied.mean() < 0.9
    assert collider.is_free(scene.start) and collider.is_free(scene.target)
    assert not collider.segment_is_free(scene.start, scene.target)  # the shelf's front
