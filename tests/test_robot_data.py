"""The real UR5 and Panda descriptions of example-robot-data (the extra ``[robots]``).

Without the extra a scene naming them gets one line saying how to install it (always run);
with it (skipped otherwise: about 900 MB, never in the test extra) the real UR5 maps the shelf
scene, its blocked cells holding every cell where pinocchio and coal find a link on an
obstacle with the vendor's meshes themselves (our check takes their convex hulls, which
contain them), and the Panda, whose fingers slide on prismatic joints off the arm's chain,
loads with them held and checked.
"""

import json
from importlib import metadata

import numpy as np
import pytest

from cspace_assist.core.cspace_map3d import axis_centres, compute_cspace3d
from cspace_assist.core.errors import SceneError
from cspace_assist.core.scene3d import read_scene3d, scene3d_file, scene3d_from_dict

REAL_UR5_SHELF = {**json.loads(scene3d_file("ur5-shelf").read_text()), "name": "real shelf"}
REAL_UR5_SHELF["arm"] = {**REAL_UR5_SHELF["arm"], "urdf": "example-robot-data:ur5",
                         "tool": "tool0"}


def test_without_the_extra_a_real_arm_is_one_line_saying_how_to_install_it(monkeypatch):
    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(metadata, "distribution", missing)
    with pytest.raises(SceneError) as caught:
        scene3d_from_dict(REAL_UR5_SHELF, "real.json")
    assert caught.value.lines() == [
        "real.json: arm.urdf: example-robot-data:ur5: needs the example-robot-data package: "
        "pip install 'cspace-assist[robots]'"]


def _installed(name):
    try:
        metadata.distribution(name)
    except metadata.PackageNotFoundError:
        return False
    return True


robots = pytest.mark.skipif(not (_installed("example-robot-data") and _installed("pin")),
                            reason="needs the extra [robots] (example-robot-data, pinocchio)")


@robots
def test_the_real_ur5s_map_holds_every_cell_where_its_meshes_touch_an_obstacle():
    import coal
    import pinocchio as pin

    scene = scene3d_from_dict(REAL_UR5_SHELF, "real.json")
    n = 24
    occupied = compute_cspace3d(scene, n)
    share = metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share")
    model = pin.buildModelFromUrdf(scene.robot.source)
    meshes = pin.buildGeomFromUrdf(model, scene.robot.source, pin.GeometryType.COLLISION,
                                   package_dirs=[str(share)])
    links = list(range(len(meshes.geometryObjects)))
    geometry = {"box": lambda s: coal.Box(*s), "sphere": lambda s: coal.Sphere(s[0]),
                "capsule": lambda s: coal.Capsule(*s)}
    obstacles = [meshes.addGeometryObject(pin.GeometryObject(
        f"obstacle-{k}", 0, pin.SE3(o.frame[:3, :3], o.frame[:3, 3]), geometry[o.kind](o.size)))
        for k, o in enumerate(scene.obstacles)]
    for a in links:
        for b in obstacles:
            meshes.addCollisionPair(pin.CollisionPair(a, b))
    data, geometry_data = model.createData(), meshes.createData()
    q = pin.neutral(model)
    index = {model.names[j]: model.idx_qs[j] for j in range(1, model.njoints)}
    for name, angle in scene.fixed.items():
        q[index[name]] = angle
    touching = np.zeros((n, n), dtype=bool)
    first, second = axis_centres(scene, n)
    for i, a in enumerate(first):
        for k, b in enumerate(second):
            q[index[scene.steered[0]]], q[index[scene.steered[1]]] = a, b
            touching[i, k] = pin.computeCollisions(model, data, meshes, geometry_data, q, False)
    assert touching.any() and (occupied | ~touching).all()  # every touching cell is blocked
    assert (occupied & ~touching).mean() < 0.2  # and the hulls add a margin, not a wall


@robots
def test_the_panda_loads_with_its_fingers_held_and_checked():
    scene = scene3d_from_dict({
        "format": "cspace-assist/scene@3", "name": "panda",
        "arm": {"urdf": "example-robot-data:panda", "tool": "panda_hand_tcp",
                "joints": ["panda_joint1", "panda_joint2"],
                "fixed": {"panda_joint4": -2.0, "panda_joint6": 1.8}},
        "obstacles": [{"box": {"size": [0.3, 0.3, 0.05]}, "pose": {"xyz": [0.5, 0.0, 0.3]}}],
        "start": {"theta": [0.0, 0.0]}, "target": {"theta": [1.0, 0.3]}}, "panda.json")
    hand = scene.robot.collisions["panda_hand"]
    assert sum(shape.kind == "box" for shape in hand) == 8  # both fingers' boxes, folded
    occupied = compute_cspace3d(scene, 16)
    assert occupied.any() and not occupied.all()
    assert read_scene3d("ur5-shelf").robot.name == "ur5"  # the bundled arm is untouched
