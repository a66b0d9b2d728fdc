"""URDF arms: the chain read from a file, its poses against independent oracles, and refusals.

Oracles: the planar arms' own kinematics (`joints_from_config`) for the bundled planar URDFs,
and scipy's rotations for a random spatial chain.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cspace_assist.core.arm import Arm, joints_from_config
from cspace_assist.core.urdf import BUNDLED_ARMS, MAX_URDF_BYTES, UrdfError, link_frames, read_urdf


@pytest.mark.parametrize("name, links", [("planar2", (1.0, 0.8)), ("planar3", (1.0, 0.7, 0.5))])
def test_a_bundled_planar_urdf_is_the_planar_arm(name, links):
    chain = read_urdf(BUNDLED_ARMS[name]).chain()
    rng = np.random.default_rng(3)
    for q in rng.uniform(-np.pi, np.pi, (50, len(links))):
        frames = link_frames(chain, q)
        expected = joints_from_config(Arm(links=links), q)  # base, joints, endpoint
        np.testing.assert_allclose(frames[:, :2, 3], expected, atol=1e-12)
        np.testing.assert_allclose(frames[:, 2, 3], 0.0, atol=1e-12)  # in the z = 0 plane


def _text(values):
    return " ".join(repr(float(v)) for v in values)


def _random_urdf(rng, joints=5):
    """A chain of revolute and continuous joints with random origins (xyz, rpy) and axes."""
    parts, frames = ['<robot name="random">', '<link name="l0"/>'], []
    for k in range(1, joints + 1):
        xyz, rpy, axis = rng.normal(0, 0.5, 3), rng.uniform(-np.pi, np.pi, 3), rng.normal(0, 1, 3)
        kind = "revolute" if k % 2 else "continuous"
        limit = '<limit lower="-3" upper="3"/>' if kind == "revolute" else ""
        parts += [f'<link name="l{k}"/>',
                  f'<joint name="j{k}" type="{kind}"><parent link="l{k - 1}"/>'
                  f'<child link="l{k}"/><origin xyz="{_text(xyz)}" rpy="{_text(rpy)}"/>'
                  f'<axis xyz="{_text(axis)}"/>'
                  f'{limit}</joint>']
        frames.append((xyz, rpy, axis / np.linalg.norm(axis)))
    return "".join(parts + ["</robot>"]), frames


def test_a_spatial_chain_s_frames_are_those_scipy_composes(tmp_path):
    rng = np.random.default_rng(7)
    text, origins = _random_urdf(rng)
    (tmp_path / "r.urdf").write_text(text)
    chain = read_urdf(tmp_path / "r.urdf").chain()
    assert [j.limits for j in chain[:2]] == [(-3.0, 3.0), None]
    for q in rng.uniform(-3, 3, (20, len(origins))):
        rotation, position = Rotation.identity(), np.zeros(3)
        frames = link_frames(chain, q)
        for k, ((xyz, rpy, axis), angle) in enumerate(zip(origins, q, strict=True)):
            position = position + rotation.apply(xyz)
            rotation = rotation * Rotation.from_euler("xyz", rpy) * Rotation.from_rotvec(
                axis * angle)
            np.testing.assert_allclose(frames[k, :3, 3], position, atol=1e-9)
            np.testing.assert_allclose(frames[k, :3, :3], rotation.as_matrix(), atol=1e-9)


def test_the_held_joints_take_their_angles_and_the_steered_ones_q():
    chain = read_urdf(BUNDLED_ARMS["planar3"]).chain()
    frames = link_frames(chain, np.array([0.5]), fixed={"joint1": 1.0, "joint3": -0.4},
                         steered=("joint2",))
    np.testing.assert_allclose(frames[-1, :2, 3],
                               joints_from_config(Arm(links=(1.0, 0.7, 0.5)),
                                                  np.array([1.0, 0.5, -0.4]))[-1], atol=1e-12)


JOINT = ('<joint name="j1" type="{kind}"><parent link="a"/><child link="b"/>{more}</joint>')


@pytest.mark.parametrize("body, words", [
    (JOINT.format(kind="prismatic", more=""),
     "joint 'j1': prismatic joints are not taken on the arm's chain"),
    (JOINT.format(kind="planar", more=""), "joint 'j1': planar joints are not taken"),
    (JOINT.format(kind="revolute", more=""), "joint 'j1': a revolute joint needs <limit"),
    (JOINT.format(kind="revolute", more='<limit lower="1" upper="0"/>'), "lower 1 is above"),
    (JOINT.format(kind="continuous", more='<axis xyz="0 0 0"/>'), "axis must not be zero"),
    (JOINT.format(kind="continuous", more='<origin xyz="0 nan 0"/>'), "origin xyz: must be 3"),
    (JOINT.format(kind="continuous", more='<origin xyz="1e400 0 0"/>'), "must be 3 finite"),
    ('<joint name="j1" type="fixed"><parent link="a"/><child link="c"/></joint>',
     "child must name a link of the file"),
    (JOINT.format(kind="fixed", more="") + '<joint name="j2" type="fixed"><parent link="a"/>'
     '<child link="b"/></joint>', "link 'b' has two parent joints"),
    ('<link name="c"/><joint name="j1" type="fixed"><parent link="b"/><child link="c"/>'
     '</joint><joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint>',
     "not reached from the root link (a loop)"),
])
def test_a_urdf_that_cannot_be_taken_is_refused_in_one_line_naming_the_file(tmp_path, body,
                                                                           words):
    file = tmp_path / "arm.urdf"
    file.write_text(f'<robot name="x"><link name="a"/><link name="b"/>{body}</robot>')
    with pytest.raises(UrdfError) as caught:
        read_urdf(file).chain()  # the reading, or the arm's chain (a prismatic joint on it)
    message = str(caught.value)
    assert message.startswith(str(file)) and words in message and "\n" not in message


@pytest.mark.parametrize("text, words", [
    ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]><robot name="x">&a;</robot>',
     "a document type or entities"),
    ("<robot", "not XML"), ("<arm/>", "not <robot>"),
    ("<robot>" + "<link/>" + "</robot>", "without a name"),
    ("<robot>" + " " * MAX_URDF_BYTES + "</robot>", f"more than {MAX_URDF_BYTES} bytes"),
])
def test_a_file_that_is_not_a_plain_urdf_is_refused(tmp_path, text, words):
    file = tmp_path / "bad.urdf"
    file.write_text(text)
    with pytest.raises(UrdfError, match=words):
        read_urdf(file)


CUBE = "".join(f"v {x} {y} {z}\n" for x in (0, 1) for y in (0, 1) for z in (0, 1))


def _arm_with(collision, folder):
    file = folder / "arm.urdf"
    file.write_text('<robot name="x"><link name="a"/><link name="b">'
                    f'<collision>{collision}</collision></link>'
                    '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
                    '</joint></robot>')
    return file


def test_collision_shapes_are_read_with_their_frames(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "part.obj").write_text(CUBE)
    file = tmp_path / "arm.urdf"
    file.write_text(
        '<robot name="x"><link name="a"><collision><origin xyz="0 0 0.5" rpy="0 1.5707963 0"/>'
        '<geometry><cylinder radius="0.05" length="1.0"/></geometry></collision>'
        '<collision><geometry><box size="0.1 0.2 0.3"/></geometry></collision></link>'
        '<link name="b"><collision><geometry><sphere radius="0.07"/></geometry></collision>'
        '<collision><geometry><mesh filename="meshes/part.obj" scale="2 2 2"/></geometry>'
        '</collision></link><joint name="j" type="continuous"><parent link="a"/>'
        '<child link="b"/></joint></robot>')
    robot = read_urdf(file)
    cylinder, box = robot.collisions["a"]
    sphere, mesh = robot.collisions["b"]
    assert (cylinder.kind, box.kind, sphere.kind, mesh.kind) == ("cylinder", "box", "sphere",
                                                                 "mesh")
    np.testing.assert_allclose(cylinder.size, [0.05, 1.0])
    np.testing.assert_allclose(cylinder.frame[:3, 3], [0, 0, 0.5])
    np.testing.assert_allclose(cylinder.frame[:3, :3] @ [0, 0, 1], [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(box.size, [0.1, 0.2, 0.3])
    assert mesh.file == (tmp_path / "meshes" / "part.obj").resolve()
    assert len(mesh.hull) == 8 and mesh.hull.max() == 2.0  # the cube's hull, scaled
    np.testing.assert_allclose(mesh.size, [2, 2, 2])  # a mesh's scale


def test_a_package_mesh_is_found_at_or_above_the_urdf_s_folder(tmp_path):
    (tmp_path / "myarm" / "urdf").mkdir(parents=True)
    (tmp_path / "myarm" / "meshes").mkdir()
    (tmp_path / "myarm" / "meshes" / "l.obj").write_text(CUBE)
    file = _arm_with('<geometry><mesh filename="package://myarm/meshes/l.obj"/></geometry>',
                     tmp_path / "myarm" / "urdf")
    (shape,) = read_urdf(file, allowed_root=tmp_path).collisions["b"]
    assert shape.file == (tmp_path / "myarm" / "meshes" / "l.obj").resolve()


@pytest.mark.parametrize("collision, words", [
    ('<geometry><mesh filename="../outside.stl"/></geometry>', "lies outside"),
    ('<geometry><mesh filename="/etc/passwd"/></geometry>', "no absolute path"),
    ('<geometry><mesh filename="http://example.org/a.stl"/></geometry>', "no other location"),
    ('<geometry><mesh filename="file:///etc/passwd"/></geometry>', "no other location"),
    ('<geometry><mesh filename="package://elsewhere/a.stl"/></geometry>', "no folder"),
    ('<geometry><mesh filename="missing.stl"/></geometry>', "no such file"),
    ('<geometry><mesh filename="flat.obj"/></geometry>', "no volume"),
    ('<geometry><sphere radius="-1"/></geometry>', "radius must be a positive number"),
    ('<geometry><box size="0.1 0 0.1"/></geometry>', "three positive numbers"),
    ('<geometry><cylinder radius="0.1"/></geometry>', "length must be a positive number"),
    ("<geometry/>", "a <geometry> with one of"),
])
def test_a_collision_shape_that_cannot_be_taken_is_refused_naming_the_link(tmp_path,
                                                                         collision, words):
    (tmp_path / "outside.stl").write_text("solid\n")
    inner = tmp_path / "arm"
    inner.mkdir()
    (inner / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n")
    with pytest.raises(UrdfError) as caught:
        read_urdf(_arm_with(collision, inner))
    message = str(caught.value)
    assert "link 'b': collision" in message and words in message and "\n" not in message


def test_the_bundled_elbow3_is_the_arm_its_formula_gives():
    """Its tool point by hand: the base turns about z, shoulder and elbow pitch about y."""
    robot = read_urdf(BUNDLED_ARMS["elbow3"])
    chain = robot.chain()
    assert [j.limits for j in chain if j.moves] == [None, (-2.6, 2.6), (-2.6, 2.6)]
    assert {link: [s.kind for s in shapes] for link, shapes in robot.collisions.items()} == {
        "base_link": ["capsule"], "upper_arm": ["capsule"], "forearm": ["capsule"]}
    rng = np.random.default_rng(11)
    for q1, q2, q3 in rng.uniform(-2.5, 2.5, (50, 3)):
        reach = 0.4 * np.cos(q2) + 0.3 * np.cos(q2 + q3)
        height = 0.3 - 0.4 * np.sin(q2) - 0.3 * np.sin(q2 + q3)
        tool = link_frames(chain, np.array([q1, q2, q3]))[-1, :3, 3]
        np.testing.assert_allclose(tool, [reach * np.cos(q1), reach * np.sin(q1), height],
                                   atol=1e-12)
    # Each capsule lies along its link: its axis (z) along the link's x.
    frames = link_frames(chain, np.zeros(3))
    (upper,) = robot.collisions["upper_arm"]
    np.testing.assert_allclose((frames[1] @ upper.frame)[:3, 2], [1, 0, 0], atol=1e-12)


def _ur5_dh(q):
    """The UR5's tool frame by its published Denavit-Hartenberg parameters (metres)."""
    d = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
    a = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
    alpha = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
    frame = np.eye(4)
    for k in range(6):
        ct, st, ca, sa = np.cos(q[k]), np.sin(q[k]), np.cos(alpha[k]), np.sin(alpha[k])
        frame = frame @ np.array([[ct, -st * ca, st * sa, a[k] * ct],
                                  [st, ct * ca, -ct * sa, a[k] * st],
                                  [0.0, sa, ca, d[k]], [0.0, 0.0, 0.0, 1.0]])
    return frame


def test_the_bundled_ur5_s_tool_point_is_the_published_kinematics():
    """Its base_link is the DH base turned half a turn about z (the classic description)."""
    robot = read_urdf(BUNDLED_ARMS["ur5"])
    chain = robot.chain()
    assert [j.name for j in chain if j.moves] == [
        "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
        "wrist_2_joint", "wrist_3_joint"]
    assert all(s.kind in ("capsule", "sphere") for shapes in robot.collisions.values()
               for s in shapes) and len(robot.collisions) == 7
    half_turn = np.diag([-1.0, -1.0, 1.0])
    rng = np.random.default_rng(5)
    for q in rng.uniform(-np.pi, np.pi, (50, 6)):
        np.testing.assert_allclose(link_frames(chain, q)[-1, :3, 3],
                                   half_turn @ _ur5_dh(q)[:3, 3], atol=1e-6)
