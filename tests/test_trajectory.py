"""Robot trajectories: limits respected, at rest at the ends, on the path, read back."""

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import InputError, UnsafePathError
from cspace_assist.core.trajectory import read_trajectory, time_parameterize, write_trajectory


def on_segments(path, q, atol=1e-9):
    """Whether configuration q lies on one of the path's straight segments."""
    for a, b in zip(path[:-1], path[1:], strict=True):
        d = b - a
        s = np.clip(np.dot(q - a, d) / max(np.dot(d, d), 1e-300), 0.0, 1.0)
        if np.abs(a + s * d - q).max() < atol:
            return True
    return False


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(2, 3), st.integers(2, 8))
def test_random_paths_and_limits_are_respected_at_rest_and_on_the_path(seed, dof, vertices):
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.uniform(-1.0, 1.0, (vertices, dof)), axis=0)
    vmax, amax = rng.uniform(0.2, 3.0, dof), rng.uniform(0.2, 5.0, dof)
    traj = time_parameterize(path, vmax, amax, sample_period=0.02)
    assert np.all(np.diff(traj.t) > 0)
    assert np.all(np.abs(traj.velocities) <= vmax * (1 + 1e-9))
    assert np.all(np.abs(traj.accelerations) <= amax * (1 + 1e-9))
    np.testing.assert_allclose(traj.positions[0], path[0])
    np.testing.assert_allclose(traj.positions[-1], path[-1])
    assert not traj.velocities[0].any() and not traj.velocities[-1].any()
    assert all(on_segments(path, q) for q in traj.positions)
    # Finite differences agree with the velocities reported (no jumps in position).
    speeds = np.abs(np.diff(traj.positions, axis=0)) / np.diff(traj.t)[:, None]
    assert np.all(speeds <= vmax * (1 + 1e-6))
    for vertex in path[1:-1]:  # at rest at every corner
        at = np.flatnonzero(np.abs(traj.positions - vertex).max(axis=1) < 1e-12)
        assert len(at) and not traj.velocities[at[0]].any()


def test_a_straight_run_is_one_trapezoid():
    path = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 1.0], [4.0, 2.0]])  # collinear
    traj = time_parameterize(path, 1.0, 2.0, sample_period=1.0)
    # 4 rad of joint 1 at 1 rad/s, ramps of 0.5 s: 0.25 rad each, 3.5 rad cruising
    assert traj.t[-1] == pytest.approx(0.5 + 3.5 + 0.5)
    assert np.abs(traj.velocities[:, 0]).max() == pytest.approx(1.0)


def test_the_command_writes_a_trajectory_that_reads_back(tmp_path):
    out = tmp_path / "p.traj.json"
    result = CliRunner().invoke(app, ["plan", "paper-fig3", "--planner", "optimal", "--out",
                                      str(out), "--max-velocity", "0.5",
                                      "--max-acceleration", "1.5"])
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["format"] == "cspace-assist/joint-trajectory@1"
    assert data["joint_names"] == ["joint1", "joint2"]
    assert set(data["points"][0]) == {"positions", "velocities", "accelerations",
                                      "time_from_start"}
    traj = read_trajectory(out)
    assert np.abs(traj.velocities).max() <= 0.5 + 1e-12
    assert np.abs(traj.accelerations).max() <= 1.5 + 1e-12
    assert not traj.velocities[-1].any()
    data["points"][3]["velocities"] = [1.0]
    (tmp_path / "bad.traj.json").write_text(json.dumps(data))
    with pytest.raises(Exception, match=r"points\[3\].velocities: must be 2 finite numbers"):
        read_trajectory(tmp_path / "bad.traj.json")


def test_an_uncertified_path_is_not_written_and_limits_are_checked(tmp_path):
    scene = load_scene("paper-fig3")
    through = np.array([scene.start.config, scene.start.config + [2.0, 0.0]])
    with pytest.raises(UnsafePathError):
        write_trajectory(tmp_path / "x.traj.json", scene, through, 1.0, 1.0)
    assert not (tmp_path / "x.traj.json").exists()
    with pytest.raises(InputError, match="max velocity must be positive"):
        time_parameterize(through, 0.0, 1.0)
    with pytest.raises(InputError, match="more than the 100000 allowed"):
        time_parameterize(np.array([[0.0, 0.0], [1000.0, 0.0]]), 1e-3, 1e-3, 1e-3)


def test_the_figures_export_writes_the_trajectory_too(tmp_path):
    from matplotlib.backend_bases import KeyEvent
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure
    from cspace_assist.operators.console import Console
    from cspace_assist.operators.recording import TRAJECTORY_LIMITS, RecordingPolicy
    from cspace_assist.operators.session import OperatorSession

    figure = Figure()
    FigureCanvasAgg(figure)
    session = OperatorSession(load_scene("open"), resolution=32)
    for _ in range(5):
        session.request_config(session.config + [0.02, 0.01])
    ui = OperatorFigure(Console(session, recording=RecordingPolicy(tmp_path / "rec.json")), figure)
    KeyEvent("key_press_event", figure.canvas, "e")._process()  # the figure's export key
    files = RecordingPolicy(tmp_path / "rec.json").export_set()
    assert all(f.exists() for f in files) and ui.console.message.startswith("exported")
    assert [f.name for f in files] == ["rec.json", "rec.csv", "rec.traj.json"]
    traj = read_trajectory(tmp_path / "rec.traj.json")
    vmax, amax = TRAJECTORY_LIMITS
    assert np.abs(traj.velocities).max() <= vmax and np.abs(traj.accelerations).max() <= amax
    np.testing.assert_allclose(traj.positions[-1], session.config)


def test_a_grid_staircase_is_shortened_inside_the_free_space_before_timing(tmp_path):
    import shapely

    from cspace_assist.core.arm import joints_from_config
    from cspace_assist.core.torus import path_length
    from cspace_assist.core.trajectory import shorten
    from planners import plan

    scene = load_scene("paper-fig3")
    staircase = plan(scene, "optimal").path
    short = shorten(scene, staircase)
    assert len(short) < len(staircase) // 10
    assert path_length(short) <= path_length(staircase) + 1e-9
    np.testing.assert_array_equal(short[[0, -1]], staircase[[0, -1]])
    # Oracle: shapely finds the arm clear of every obstacle all along the shortened path.
    obstacles = shapely.union_all(scene.obstacles)
    for a, b in zip(short[:-1], short[1:], strict=True):
        arms = joints_from_config(scene.arm, a + np.linspace(0, 1, 400)[:, None] * (b - a))
        assert not any(shapely.LineString(j).intersects(obstacles) for j in arms)
    traj = write_trajectory(tmp_path / "f.traj.json", scene, staircase, 1.0, 2.0)
    data = json.loads((tmp_path / "f.traj.json").read_text())
    assert data["duration_s"] == pytest.approx(traj.t[-1])
    assert data["duration_as_planned_s"] > 2 * data["duration_s"]  # stops at 123 corners
    assert data["corners"]["shortened"] < data["corners"]["as_planned"]


def test_a_trajectory_too_long_to_write_is_refused_with_its_estimate_before_computing(tmp_path):
    import time

    out = tmp_path / "f.traj.json"
    began = time.perf_counter()
    result = CliRunner().invoke(app, ["plan", "paper-fig3", "--planner", "optimal", "--out",
                                      str(out), "--max-acceleration", "1e-6"])
    assert result.exit_code == 2 and not out.exists()
    assert time.perf_counter() - began < 10.0
    assert "points (about" in result.stderr and "raise the velocity or acceleration" in (
        result.stderr)
    assert "sample period" not in result.stderr.replace("a point every", "")


@pytest.mark.parametrize("value", ["nan", "inf", "-1", "0"])
def test_limits_that_are_not_finite_positive_numbers_are_refused_as_such(tmp_path, value):
    result = CliRunner().invoke(app, ["plan", "open", "--planner", "optimal", "--out",
                                      str(tmp_path / "f.traj.json"), "--max-velocity", value])
    text = " ".join(result.output.replace("│", " ").split())
    assert result.exit_code == 2 and "must be a finite number from 1e-06 to 1000" in text


@pytest.mark.parametrize(("stamp", "later"), [
    ({"sec": True, "nanosec": 0}, None), ({"sec": -1, "nanosec": 0}, None),
    ({"sec": 10**299, "nanosec": 0}, None), ({"sec": 0, "nanosec": 10**9}, None),
    ({"sec": 5, "nanosec": 0}, {"sec": 4, "nanosec": 0}),
])
def test_bad_time_stamps_are_refused_naming_the_point(tmp_path, stamp, later):
    point = {"positions": [0.0, 0.0], "velocities": [0.0, 0.0], "accelerations": [0.0, 0.0]}
    points = [{**point, "time_from_start": stamp}]
    if later:
        points.append({**point, "time_from_start": later})
    file = tmp_path / "t.json"
    file.write_text(json.dumps({"format": "cspace-assist/joint-trajectory@1",
                                "joint_names": ["j1", "j2"], "points": points}))
    with pytest.raises(Exception, match=r"points\[\d\]\.time_from_start"):
        read_trajectory(file)
