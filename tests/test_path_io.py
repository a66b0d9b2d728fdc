import json
import os

import numpy as np
import pytest
from shapely.geometry import box

from cspace_assist import load_scene, read_path, write_path
from cspace_assist.core.arm import tip_from_config
from cspace_assist.core.errors import InputError, PathFormatError, UnsafePathError
from cspace_assist.core.path_io import CSV_HEADER, PATH_FORMAT, read_path_csv
from cspace_assist.core.torus import TWO_PI, euclidean_length, path_length

from common import make_scene


@pytest.fixture
def scene():
    """One obstacle out of the arm's reach, so any motion is free."""
    return make_scene([box(2.5, 2.5, 3.0, 3.0)], start=(0.5, 0.2), target=(1.0, 1.0))


def wrapping_path(scene):
    """A free path from the start that turns theta1 once right round (crossing 2pi)."""
    a = scene.start.config
    theta = a + np.linspace(0, 1, 400)[:, None] * np.array([TWO_PI + 0.3, 0.0])
    t = np.linspace(0.0, 7.5, 400)
    return t, theta


def test_json_round_trip_is_lossless(scene, tmp_path):
    t, theta = wrapping_path(scene)
    theta = theta + 1e-13 * np.random.default_rng(0).standard_normal(theta.shape)
    record = write_path(tmp_path / "p.json", scene, theta, t, source="operator",
                        control_mode="cspace", extra_metrics={"refused_moves": 3})
    back = read_path(tmp_path / "p.json")
    np.testing.assert_array_equal(back.theta, theta)
    np.testing.assert_array_equal(back.t, t)
    assert back.scene == scene
    assert back.source == "operator" and back.control_mode == "cspace"
    assert back.metrics == record.metrics
    assert back.metrics["valid"] is True
    assert back.metrics["refused_moves"] == 3
    assert back.metrics["path_length"] == pytest.approx(path_length(theta))
    assert back.metrics["euclidean_length"] == pytest.approx(euclidean_length(theta))
    assert back.metrics["duration_s"] == pytest.approx(7.5)
    data = json.loads((tmp_path / "p.json").read_text())
    assert data["format"] == PATH_FORMAT
    assert set(data["samples"][0]) == {"t", "theta"}
    assert max(s["theta"][0] for s in data["samples"]) > TWO_PI  # unwrapped, no jumps


def test_csv_round_trip_is_lossless(scene, tmp_path):
    t, theta = wrapping_path(scene)
    write_path(tmp_path / "p.csv", scene, theta, t, source="bug1")
    assert (tmp_path / "p.csv").read_text().splitlines()[0] == ",".join(CSV_HEADER)
    t2, theta2, tip = read_path_csv(tmp_path / "p.csv")
    np.testing.assert_array_equal(t2, t)
    np.testing.assert_array_equal(theta2, theta)
    np.testing.assert_array_equal(tip, tip_from_config(scene.arm, theta))


def test_an_unsafe_path_is_not_written_unless_allowed(tmp_path):
    scene = load_scene("paper-fig3")
    straight = np.array([scene.start.config, scene.start.config + [2.28, -0.39]])
    target = tmp_path / "p.json"
    target.write_text("old")
    with pytest.raises(UnsafePathError, match="not certified collision-free"):
        write_path(target, scene, straight)
    assert target.read_text() == "old"
    record = write_path(target, scene, straight, allow_invalid=True)
    assert record.metrics["valid"] is False
    assert read_path(target).metrics["valid"] is False


def test_writing_is_atomic_and_leaves_no_temporary_files(scene, tmp_path):
    t, theta = wrapping_path(scene)
    write_path(tmp_path / "p.json", scene, theta, t)
    with pytest.raises(InputError):
        write_path(tmp_path / "p.json", scene, theta, t[:-1])  # fails before touching the file
    assert os.listdir(tmp_path) == ["p.json"]
    assert read_path(tmp_path / "p.json").theta.shape == (400, 2)


@pytest.mark.parametrize("bad_t, message", [(lambda t: t[::-1], "non-decreasing"),
                                            (lambda t: t[:3], "shape")])
def test_bad_times(scene, tmp_path, bad_t, message):
    t, theta = wrapping_path(scene)
    with pytest.raises(InputError, match=message):
        write_path(tmp_path / "p.json", scene, theta, bad_t(t))


def test_bad_suffix(scene, tmp_path):
    with pytest.raises(InputError, match=r"\.json or \.csv"):
        write_path(tmp_path / "p.txt", scene, np.zeros((2, 2)))


def broken(tmp_path, scene, change):
    t, theta = wrapping_path(scene)
    write_path(tmp_path / "p.json", scene, theta, t)
    data = json.loads((tmp_path / "p.json").read_text())
    change(data)
    (tmp_path / "p.json").write_text(json.dumps(data))
    return tmp_path / "p.json"


@pytest.mark.parametrize("change, field", [
    (lambda d: d.update(format="other"), "format"),
    (lambda d: d.pop("samples"), "samples"),
    (lambda d: d["samples"][5].update(t=-1.0), r"samples\[5\]\.t"),
    (lambda d: d["samples"][7].update(theta=[1.0]), r"samples\[7\]\.theta"),
    (lambda d: d["samples"][9]["theta"].__setitem__(0, d["samples"][9]["theta"][0] + TWO_PI),
     r"samples\[9\]\.theta: jumps"),
    (lambda d: d["scene"]["arm"].pop("l1"), r"scene\.arm\.l1: missing"),
    (lambda d: d.update(control_mode="telepathy"), "control_mode"),
])
def test_bad_path_files_name_the_field(scene, tmp_path, change, field):
    path = broken(tmp_path, scene, change)
    with pytest.raises(PathFormatError, match=f"^{path}: {field}"):
        read_path(path)


def test_unreadable_path_file(tmp_path):
    with pytest.raises(PathFormatError, match="cannot be read"):
        read_path(tmp_path / "nope.json")
    (tmp_path / "x.json").write_text("[")
    with pytest.raises(PathFormatError, match="json: not valid JSON"):
        read_path(tmp_path / "x.json")
