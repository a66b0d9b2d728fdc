import copy
import json

import numpy as np
import pytest

from cspace_assist import compute_cspace, is_free, load_scene
from cspace_assist.core.arm import tip_from_config
from cspace_assist.core.errors import SceneError
from cspace_assist.core.random_scene import random_scene
from cspace_assist.core.scene_io import (
    SCENE_FORMAT,
    builtin_scene_names,
    read_scene,
    scene_from_dict,
    scene_to_dict,
    write_scene,
)

from common import SCENES

BASE = {
    "format": SCENE_FORMAT,
    "name": "t",
    "arm": {"l1": 1.0, "l2": 0.8, "link_radius": 0.0},
    "obstacles": [{"type": "Polygon",
                   "coordinates": [[[1.2, 0.5], [1.5, 0.5], [1.5, 0.8], [1.2, 0.8], [1.2, 0.5]]]}],
    "start": {"theta": [3.0, 0.5]},
    "target": {"xy": [1.0, -0.5], "elbow": "up"},
}


def edited(**changes):
    data = copy.deepcopy(BASE)
    for path, value in changes.items():
        *parents, last = path.split("__")
        node = data
        for key in parents:
            node = node[int(key) if isinstance(node, list) else key]
        last = int(last) if isinstance(node, list) else last
        if value is KeyError:
            del node[last]
        else:
            node[last] = value
    return data


def test_builtin_names():
    assert builtin_scene_names() == ["cluttered", "four-link-demo", "moving-gate",
                                     "narrow-passage", "no-path", "open", "paper-fig3",
                                     "sweeper", "three-link-demo", "three-link-maze",
                                     "three-link-no-path"]


@pytest.mark.parametrize("name", ["cluttered", "narrow-passage", "no-path", "open", "paper-fig3",
                                  "three-link-demo", "three-link-maze", "three-link-no-path",
                                  "four-link-demo", "moving-gate", "sweeper"])
def test_builtin_scenes_round_trip_through_json(name, tmp_path):
    scene = load_scene(name)
    assert scene.name == name
    path = write_scene(scene, tmp_path / f"{name}.json")
    again = read_scene(path)
    assert again == scene
    assert scene_to_dict(again) == scene_to_dict(scene)


def test_scenes_with_holes_and_multipolygons_round_trip():
    for name in ("hole", "multi", "thick"):
        scene = SCENES[name]()
        assert scene_from_dict(json.loads(json.dumps(scene_to_dict(scene)))) == scene


def test_target_given_in_work_space_is_solved_with_its_elbow():
    scene = scene_from_dict(BASE)
    np.testing.assert_allclose(tip_from_config(scene.arm, scene.target.config), [1.0, -0.5],
                               atol=1e-12)
    assert np.sin(scene.target.theta[1]) < 0  # elbow "up"
    assert scene.target.xy == (1.0, -0.5) and scene.target.elbow == "up"
    assert scene_to_dict(scene)["target"] == {"xy": [1.0, -0.5], "elbow": "up"}


BAD = [
    (edited(format="cspace-assist/scene@9"), "format", 'unknown format "cspace-assist/scene@9"'),
    (edited(format=KeyError), "format", "missing"),
    (edited(arm__l1=KeyError), "arm.l1", "missing"),
    (edited(start=KeyError), "start", "missing"),
    (edited(arm__l2=-1), "arm.l2", "must be in [0.01, 100], got -1"),
    (edited(arm__link_radius="thick"), "arm.link_radius", "finite number"),
    (edited(obstacles__0={"type": "Polygon",
                          "coordinates": [[[1, 1], [1.5, 1.5], [1.5, 1], [1, 1.5], [1, 1]]]}),
     "obstacles[0]", "not a valid polygon: Self-intersection"),
    (edited(obstacles__0={"type": "Point", "coordinates": [1, 1]}), "obstacles[0]",
     'GeoJSON Polygon or MultiPolygon, got "Point"'),
    (edited(obstacles__0={"type": "Polygon", "coordinates": [[[1, 1], [2]]]}),
     "obstacles[0].coordinates", "a position must be [x, y], got [2]"),
    (edited(target__xy=[3.0, 0.0]), "target.xy", "out of reach"),
    (edited(target__elbow="left"), "target.elbow", "must be 'up' or 'down'"),
    (edited(start={"theta": [1.0]}), "start.theta", "a list of 2 numbers"),
    (edited(start={"theta": [1, 2], "xy": [1, 0]}), "start", "must be"),
    (edited(start__theta=[0.4, 0.0]), "start", "in collision with obstacles[0]"),
    (edited(obstacles__0={"type": "Polygon",
                          "coordinates": [[[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, -0.1]]]}),
     "obstacles[0]", "covers the arm's base"),
]


@pytest.mark.parametrize("data, field, message", BAD, ids=[b[1] + ":" + b[2][:20] for b in BAD])
def test_each_problem_names_its_field(data, field, message, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(SceneError) as info:
        read_scene(path)
    lines = info.value.lines()
    assert any(line.startswith(f"{path}: {field}: ") and message in line for line in lines), lines


def test_several_problems_are_all_reported():
    with pytest.raises(SceneError) as info:
        scene_from_dict(edited(arm__l1=KeyError, target__elbow="left"), "x.json")
    assert info.value.lines() == ["x.json: arm.l1: missing",
                                  "x.json: target.elbow: must be 'up' or 'down', got \"left\""]


def test_unreadable_and_invalid_json(tmp_path):
    with pytest.raises(SceneError, match="file: cannot be read: No such file"):
        read_scene(tmp_path / "missing.json")
    (tmp_path / "broken.json").write_text("{ not json")
    with pytest.raises(SceneError, match=r"broken.json: json: not valid JSON"):
        read_scene(tmp_path / "broken.json")


def test_unknown_scene_name_lists_the_builtins():
    with pytest.raises(SceneError, match="no such file or built-in scene .*paper-fig3"):
        load_scene("no-such-scene")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_scenes_are_reproducible_free_and_connected(seed):
    a = random_scene(seed, 10)
    assert a == random_scene(seed, 10)
    assert a != random_scene(seed + 100, 10)
    assert len(a.obstacles) == 10
    assert is_free(a, a.start.config) and is_free(a, a.target.config)
    assert compute_cspace(a, 256).path_exists
    assert scene_from_dict(scene_to_dict(a)) == a


@pytest.mark.parametrize("shape", ["convex", "box", "star"])
def test_random_scene_shapes(shape):
    scene = random_scene(3, 5, shape=shape, size=(0.2, 0.3))
    assert all(g.is_valid and g.area > 0 for g in scene.obstacles)
    convex = [abs(g.convex_hull.area - g.area) < 1e-9 for g in scene.obstacles]
    assert all(convex) if shape != "star" else not all(convex)
