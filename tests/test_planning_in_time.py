"""Planners among moving obstacles: the earliest arrival over cells x time, OMPL in space-time.

Oracles: the dense check of tests/test_moving_obstacles.py (shapely at the obstacles'
positions every 1e-4 s and the arm's every 1e-4 rad) on every segment of every returned path;
the speed limit and the forward run of time measured on the path itself; the fixed-obstacle
lower bounds; the compiled check against its shapely twin.
"""

import dataclasses

import numpy as np
import pytest
from shapely.geometry import box

from cspace_assist import load_scene
from cspace_assist.core import spacetime
from cspace_assist.core.errors import InputError
from cspace_assist.core.motion import Keyframe, Motion
from cspace_assist.core.moving_map import MovingMap
from cspace_assist.core.spacetime import TOP_JOINT_SPEED, first_contact
from cspace_assist.core.torus import path_length
from planners import PLANNERS, plan
from planners.time_optimum import MAX_LAYER_BYTES

from common import collides_densely, random_moving_scene


def _assert_timed_path_is_sound(scene, result, speed):
    t, qs = result.times, result.path
    assert len(t) == len(qs) >= 2 and t[0] == 0.0
    assert np.allclose(qs[0], scene.start.config)
    assert (np.diff(t) >= 0).all()
    moves = np.abs(np.diff(qs, axis=0)).sum(axis=1)
    assert (moves <= speed * np.diff(t) * (1 + 1e-6) + 1e-12).all()  # within the speed limit
    for k in range(len(qs) - 1):
        assert not collides_densely(scene, qs[k], qs[k + 1], t[k], t[k + 1]), k


def test_the_earliest_arrival_through_the_gate_is_certified_and_within_the_speed_limit():
    scene = load_scene("moving-gate")
    result = plan(scene, "optimal-in-time", resolution=128)
    assert result.status == "solved" and result.valid
    _assert_timed_path_is_sound(scene, result, TOP_JOINT_SPEED)
    d = result.details
    assert d["arrival_time"] == result.times[-1]
    assert d["arrival_time"] >= d["arrival_lower_bound"]
    assert result.path_length >= d["lower_bound"]
    assert 0 < d["min_clearance"] < 1


def test_a_fast_arm_waits_for_the_gate_to_open():
    scene = load_scene("moving-gate")
    fast = plan(scene, "optimal-in-time", resolution=128, speed=2.0)
    assert fast.status == "solved" and fast.valid
    _assert_timed_path_is_sound(scene, fast, 2.0)
    # The straight way would take 1.9 s; the gate only starts to open at 2 s.
    assert fast.details["arrival_lower_bound"] < 1.9 < 2.2 < fast.details["arrival_time"]
    # Where it crosses the gate's angle (theta1 = pi / 2) the gate is out of the way.
    crossing = np.flatnonzero(np.diff(np.sign(fast.path[:, 0] - np.pi / 2)))
    assert len(crossing) and (fast.times[crossing] > 2.0).all()


def test_a_gate_that_stays_closed_has_no_way_and_a_fixed_wall_is_proved_at_once():
    scene = load_scene("moving-gate")
    shut = Motion.of(scene.obstacles[0], 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                                             Keyframe(1.0, (0.0, 0.0), 0.0)], "hold")
    closed = plan(scene.replace(motions=(shut,)), "optimal-in-time", resolution=64)
    assert closed.status == "no_path" and "still" in closed.details["stopped"]
    # The three posts of no-path stand still; a far box moves: they alone bar every way.
    far = box(-2.5, -2.5, -2.3, -2.3)
    drift = Motion.of(far, 3, [Keyframe(0.0, (0.0, 0.0), 0.0), Keyframe(1.0, (0.1, 0.0), 0.0)],
                      "bounce")
    wall = load_scene("no-path")
    wall = wall.replace(obstacles=(*wall.obstacles, far), motions=(drift,))
    walled = plan(wall, "optimal-in-time", resolution=64)
    assert walled.status == "no_path"
    assert walled.details["lower_bound"] == np.inf


def test_the_layers_are_bounded_and_the_refusal_gives_the_estimate():
    with pytest.raises(InputError, match=r"MiB of layers \(at most 256 MiB\)"):
        plan(load_scene("moving-gate"), "optimal-in-time", resolution=4096, horizon=3600.0)
    assert MAX_LAYER_BYTES == 1 << 28


def test_a_static_scene_is_a_still_world_for_the_planners_in_time():
    scene = load_scene("paper-fig3")
    still = plan(scene, "optimal-in-time", resolution=128)
    static = plan(scene, "optimal", resolution=128)
    assert still.status == "solved" and still.valid
    # In a still world the earliest arrival is a shortest way: as long as the optimum's, up to
    # the joins to the start and the target (a few cells), and at least the lower bound.
    assert still.path_length == pytest.approx(static.path_length, abs=3 * 2 * np.pi / 128)
    assert still.path_length >= static.details["lower_bound"]
    assert still.details["arrival_time"] == pytest.approx(still.path_length / TOP_JOINT_SPEED,
                                                          rel=0.05)


def test_time_blind_planners_refuse_a_moving_scene_and_name_the_planners_in_time():
    in_time = [n for n, p in PLANNERS.items() if p.in_time]
    assert in_time == ["optimal-in-time", "replan-in-time", "rrt-in-time"]
    with pytest.raises(InputError, match="optimal-in-time, replan-in-time, rrt-in-time"):
        plan(load_scene("moving-gate"), "rrtconnect")


def test_rrt_in_space_time_runs_forward_within_the_speed_limit_and_is_certified():
    scene = load_scene("moving-gate")
    results = [plan(scene, "rrt-in-time", seed=seed, time_limit=3.0) for seed in range(3)]
    solved = [r for r in results if r.status == "solved"]
    assert solved, [r.summary() for r in results]
    for result in solved:
        assert result.valid
        _assert_timed_path_is_sound(scene, result, TOP_JOINT_SPEED)
        assert path_length(result.path) == pytest.approx(result.path_length)
    again = plan(scene, "rrt-in-time", seed=solved[0].seed, time_limit=3.0)
    if again.status == "solved":  # the same seed, the same run
        assert np.array_equal(again.path, solved[0].path)


@pytest.mark.parametrize("thin", [False, True])
def test_the_compiled_check_in_time_and_its_shapely_twin_agree(thin, monkeypatch):
    rng = np.random.default_rng(5 + thin)
    scene = random_moving_scene(rng, thin)
    twin = dataclasses.replace(scene)  # a new scene object: its own cached arrays
    monkeypatch.setattr(spacetime, "MAX_KERNEL_EDGES", 0)
    assert twin.timed_arrays is None  # measured by shapely
    monkeypatch.undo()
    assert scene.timed_arrays is not None
    agree = 0
    for _ in range(60):
        a = rng.uniform(-np.pi, np.pi, 2)
        b = a + rng.normal(0, 0.2, 2)
        t0 = rng.uniform(0, 3)
        t1 = t0 + rng.uniform(0.01, 0.5)
        compiled, measured = first_contact(scene, a, b, t0, t1), first_contact(twin, a, b, t0, t1)
        assert (compiled is None) == (measured is None), (a, b, t0, t1)
        if compiled is not None:
            assert compiled[0] == pytest.approx(measured[0], abs=1e-6)
        agree += 1
    assert agree == 60


def test_a_motion_is_linear_within_each_keyframe_segment():
    rng = np.random.default_rng(3)
    scene = random_moving_scene(rng, thin=False)
    for m in scene.motions:
        for t in rng.uniform(0, 7, 50):
            end = m.segment_end(t)
            assert end > t
            if not np.isfinite(end):
                assert m.pose_at(t) == m.pose_at(t + 10.0)  # held still
                continue
            (x0, y0), a0 = m.pose_at(t)
            (x1, y1), a1 = m.pose_at(end)
            (xm, ym), am = m.pose_at((t + end) / 2)
            assert np.allclose([xm, ym, am], [(x0 + x1) / 2, (y0 + y1) / 2, (a0 + a1) / 2],
                               atol=1e-9)


def test_the_moving_map_is_the_map_of_each_instant_and_its_sweep_holds_them_all():
    from cspace_assist import compute_cspace

    scene = load_scene("moving-gate")
    maps = MovingMap(scene, 64)
    for t in np.linspace(0.0, 6.0, 13):
        assert np.array_equal(maps.at(t).occupied, compute_cspace(scene.at(t), 64).occupied)
    swept = maps.swept(1.8, 2.4)
    for t in np.linspace(1.8, 2.4, 25):
        assert (swept >= compute_cspace(scene.at(t), 64).occupied).all()


def test_replanning_at_every_tick_is_certified_and_no_earlier_than_the_optimum():
    scene = load_scene("moving-gate")
    replanned = plan(scene, "replan-in-time", resolution=128)
    best = plan(scene, "optimal-in-time", resolution=128)
    assert replanned.status == "solved" and replanned.valid
    _assert_timed_path_is_sound(scene, replanned, TOP_JOINT_SPEED)
    assert replanned.details["arrival_time"] >= best.details["arrival_lower_bound"]
    assert replanned.details["waits"] > 0  # it waited at the shut gate


def test_replanning_blind_to_a_fast_obstacle_is_struck_and_says_when():
    scene = load_scene("moving-gate")
    # The gate sweeps across the start's link 1 within the first second, and back.
    post = box(-1.08, -0.08, -0.92, 0.08)  # at the start's elbow (theta1 = pi)
    sweep = Motion.of(post, 3, [Keyframe(0.0, (0.0, 0.6), 0.0), Keyframe(1.0, (0.0, -0.6), 0.0)],
                      "bounce")
    struck_scene = scene.replace(obstacles=(*scene.obstacles, post), motions=(
        *scene.motions, sweep))
    result = plan(struck_scene, "replan-in-time", resolution=64)
    assert result.status == "failed" and 0 < result.details["struck"] < 2.0
    assert result.valid  # what it did before the strike is certified


def test_plan_in_time_names_an_arrival_bound_only_when_the_planner_has_one(tmp_path):
    """rrt-in-time said 'no path arrives before 0.00 s' (it has no such bound)."""
    from typer.testing import CliRunner

    from cspace_assist.apps.cli import app

    result = CliRunner().invoke(app, ["plan", "moving-gate", "--planner", "rrt-in-time",
                                      "--time-limit", "2", "--out", str(tmp_path / "p.json")])
    assert result.exit_code == 0 and "arrives at" in result.stdout
    assert "no path arrives before" not in result.stdout
