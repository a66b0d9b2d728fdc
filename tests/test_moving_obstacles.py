"""Moving obstacles: the scene format's motions, where obstacles are, and the checks in time.

Oracles: the keyframes' formula written out for positions; vertices sampled densely for the
speed bounds; shapely at the obstacles' positions every 1e-4 s and the arm's every 1e-4 rad
for the certified motions (0 false accepts), and obstacles built to strike the arm.
"""

import copy
import json

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import box
from typer.testing import CliRunner

from cspace_assist import Arm, Pose, Scene, compute_cspace, is_free, load_scene, segment_is_free
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import InputError, SceneError
from cspace_assist.core.motion import MAX_KEYFRAMES, Keyframe, Motion
from cspace_assist.core.scene_io import (
    builtin_scene_names,
    scene_from_dict,
    scene_to_dict,
    scene_to_json,
)
from cspace_assist.operators import commands
from cspace_assist.operators.console import Console
from cspace_assist.operators.panes import PaneCache
from cspace_assist.operators.session import OperatorSession
from planners import plan

from common import collides_densely, random_moving_scene

runner = CliRunner()


def gate_data(**motion):
    """A two-link scene whose obstacle 0 rises and turns, bouncing (it may be changed)."""
    return {"format": "cspace-assist/scene@2", "name": "gate",
            "arm": {"links": [1.0, 0.8], "link_radius": 0.0},
            "obstacles": [{"type": "Polygon", "coordinates": [[[1.2, 0.1], [1.4, 0.1],
                                                               [1.4, 0.4], [1.2, 0.4],
                                                               [1.2, 0.1]]]},
                          {"type": "Polygon", "coordinates": [[[-1.5, -0.2], [-1.3, -0.2],
                                                               [-1.3, 0.2], [-1.5, 0.2],
                                                               [-1.5, -0.2]]]}],
            "start": {"theta": [0.0, 0.0]}, "target": {"theta": [1.5, 0.0]},
            "motions": [{"obstacle": 0, "keyframes": [
                {"t": 0, "offset": [0, 0], "angle": 0},
                {"t": 2, "offset": [0, 1.0], "angle": 0.5}], "repeat": "bounce", **motion}]}


# -- the format ------------------------------------------------------------------------------

def test_a_moving_scene_round_trips_and_static_scenes_are_unchanged_byte_for_byte(tmp_path):
    scene = scene_from_dict(gate_data(), "g.json")
    assert scene.moving and scene.motions[0].pivot == (1.3, 0.25)  # the centroid
    assert scene_from_dict(json.loads(scene_to_json(scene))) == scene
    assert scene_to_dict(scene)["format"] == "cspace-assist/scene@2"
    from importlib.resources import files

    for name in builtin_scene_names():
        text = (files("cspace_assist") / "scenes" / f"{name}.json").read_text()
        assert scene_to_json(load_scene(name)) == text, name
        assert ("motions" in text) == (name in ("moving-gate", "sweeper"))


@pytest.mark.parametrize(("change", "field", "message"), [
    ({"obstacle": 5}, "motions[0].obstacle", "must be an index into obstacles (0 to 1)"),
    ({"repeat": "spin"}, "motions[0].repeat", "must be one of loop, bounce, hold"),
    ({"keyframes": []}, "motions[0].keyframes", f"1 to {MAX_KEYFRAMES} keyframes"),
    ({"keyframes": [{"t": 0}] * (MAX_KEYFRAMES + 1)}, "motions[0].keyframes",
     f"1 to {MAX_KEYFRAMES} keyframes"),
    ({"keyframes": [{"t": 1}]}, "motions[0].keyframes[0].t", "the first keyframe is at t = 0"),
    ({"keyframes": [{"t": 0}, {"t": 2}, {"t": 2}]}, "motions[0].keyframes[2].t",
     "start at 0 and increase"),
    ({"keyframes": [{"t": 0}, {"t": 2e6}]}, "motions[0].keyframes[1].t", "1e+06"),
    ({"keyframes": [{"t": 0}, {"t": 0.01, "offset": [2, 0]}]}, "motions[0].keyframes",
     "moves faster than 100 units/s"),
    ({"keyframes": [{"t": 0}, {"t": 0.01, "angle": 3.0}]}, "motions[0].keyframes",
     "100 rad/s"),
    ({"keyframes": [{"t": 0, "offset": [0, "up"]}]}, "motions[0].keyframes[0].offset[1]",
     "number"),
    ({"pivot": [0, 1, 2]}, "motions[0].pivot", "a list of two numbers"),
    ({"repeat": "loop"}, "motions[0].keyframes", "a loop's last keyframe must be its first"),
])
def test_each_bound_of_a_motion_has_its_own_line(change, field, message):
    with pytest.raises(SceneError) as caught:
        scene_from_dict(gate_data(**change), "g.json")
    assert [f for f, _ in caught.value.problems] == [field]
    assert message in caught.value.problems[0][1], caught.value.problems


def test_two_motions_of_one_obstacle_and_a_start_struck_at_time_zero_are_refused():
    data = gate_data()
    data["motions"].append(copy.deepcopy(data["motions"][0]))
    with pytest.raises(SceneError) as caught:
        scene_from_dict(data, "g.json")
    assert caught.value.problems == [("motions[1].obstacle", "obstacle 0 already has a motion")]
    # The first keyframe puts obstacle 1 across the stretched arm: the start is not free then.
    data = gate_data()
    data["motions"].append({"obstacle": 1, "keyframes": [{"t": 0, "offset": [2.4, 0.0]}]})
    with pytest.raises(SceneError) as caught:
        scene_from_dict(data, "g.json")
    assert caught.value.problems[0][0] == "start"


# -- where obstacles are, how fast they move -------------------------------------------------

def test_obstacles_are_where_loop_bounce_and_hold_put_them():
    post = box(1.0, 0.0, 1.2, 0.2)
    frames = [Keyframe(0.0, (0.0, 0.0), 0.0), Keyframe(2.0, (1.0, 0.0), np.pi / 2),
              Keyframe(3.0, (1.0, 1.0), np.pi / 2)]
    expected_local = {"loop": {4.0: 1.0, 7.5: 1.5}, "bounce": {4.0: 2.0, 7.5: 1.5},
                      "hold": {4.0: 3.0, 7.5: 3.0}}
    for repeat, cases in expected_local.items():
        motion = Motion.of(post, 0, frames, repeat)
        for t, local in cases.items():
            # The oracle: the keyframes' formula at the local time, applied by hand.
            dx = np.interp(local, [0, 2, 3], [0, 1, 1])
            dy = np.interp(local, [0, 2, 3], [0, 0, 1])
            angle = np.interp(local, [0, 2, 3], [0, np.pi / 2, np.pi / 2])
            hand = affinity.translate(affinity.rotate(post, angle, origin=(1.1, 0.1),
                                                      use_radians=True), dx, dy)
            assert motion.moved(post, t).equals_exact(hand, 1e-12), (repeat, t)


@pytest.mark.parametrize("repeat", ["loop", "bounce", "hold"])
def test_the_speed_bound_holds_for_every_vertex_over_any_window(repeat):
    rng = np.random.default_rng(7)
    post = box(0.5, 0.5, 0.9, 0.6)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.2, 1.0, 5))])
    frames = [Keyframe(float(t), (float(x), float(y)), float(a)) for t, x, y, a in
              zip(times, rng.normal(0, 0.5, 6), rng.normal(0, 0.5, 6), rng.normal(0, 1, 6),
                  strict=True)]
    if repeat == "loop":  # a loop ends where it began
        frames[-1] = Keyframe(frames[-1].t, frames[0].offset, frames[0].angle)
    motion = Motion.of(post, 0, frames, repeat, pivot=(0.2, 0.1))
    for _ in range(25):
        t0 = rng.uniform(0, 3 * times[-1])
        t1 = t0 + rng.uniform(0, times[-1])
        bound = motion.speed_bound(t0, t1)
        ts = np.linspace(t0, t1, 300)
        points = np.array([shapely.get_coordinates(motion.moved(post, t)) for t in ts])
        fastest = (np.linalg.norm(np.diff(points, axis=0), axis=2).max(axis=1)
                   / np.diff(ts)).max()
        assert fastest <= bound * (1 + 1e-9) + 1e-9, (t0, t1, fastest, bound)


# -- the checks in time ----------------------------------------------------------------------

@pytest.mark.parametrize("thin", [False, True])
def test_certified_motions_in_time_are_free_under_the_dense_oracle(thin):
    rng = np.random.default_rng(11 + thin)
    accepted = 0
    for _ in range(80):
        scene = random_moving_scene(rng, thin)
        a = rng.uniform(0, 2 * np.pi, 2)
        b = a + rng.normal(0, 0.1, 2) * rng.integers(0, 2)  # half of them: the arm at rest
        t0 = rng.uniform(0, 3)
        t1 = t0 + rng.uniform(0.01, 0.04)
        if not is_free(scene, a, t0):
            continue
        if segment_is_free(scene, a, b, t0, t1):
            accepted += 1
            assert not collides_densely(scene, a, b, t0, t1), (a, b, t0, t1)
    assert accepted >= 30  # the oracle checked that many certified motions


def test_a_loop_that_jumps_is_never_certified_across_its_restart():
    post = box(1.0, 1.0, 1.1, 1.1)
    jump = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0), Keyframe(1.0, (0.5, 0.0), 0.0)],
                     "loop")
    scene = Scene("jump", Arm(1.0, 0.8), (post,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
                  motions=(jump,))
    still = np.array([-1.0, 0.0])  # far from the post
    assert segment_is_free(scene, still, still, 0.2, 0.9)
    assert not segment_is_free(scene, still, still, 0.9, 1.1)  # across the jump


def test_a_still_arm_is_struck_by_a_thin_fast_rod_and_a_thin_bar_between_samples():
    rod = box(0.5, -0.001, 2.0, 0.001)  # a thin rod turning about the base at 20 rad/s
    spin = Motion.of(rod, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                              Keyframe(0.3, (0.0, 0.0), 6.0)], "hold", pivot=(0.0, 0.0))
    still = np.array([1.0, 0.3])  # the arm stands at theta1 = 1 rad: the rod reaches it
    scene = Scene("rod", Arm(1.0, 0.8), (rod,), Pose((1.0, 0.3)), Pose((2.0, 0.3)),
                  motions=(spin,))
    for t0 in (0.0, 0.05, 0.11):
        assert is_free(scene, still, t0) == (not collides_densely(scene, still, still, t0,
                                                                     t0))
    # At t = 0.05 s the rod points at 1 rad, through link 1; samples at 0.03 and 0.08 s miss.
    assert is_free(scene, still, 0.03) and is_free(scene, still, 0.08)
    assert not segment_is_free(scene, still, still, 0.03, 0.08)
    assert collides_densely(scene, still, still, 0.03, 0.08)  # the oracle agrees it strikes
    assert segment_is_free(scene, still, still, 0.1, 0.2)  # the rod past the arm
    # A bar 0.002 wide crosses the stretched arm at 50 units/s between two samples.
    bar = box(1.0, 1.0, 1.002, 1.3)
    fall = Motion.of(bar, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                              Keyframe(0.05, (0.0, -2.5), 0.0)], "hold")
    scene = Scene("bar", Arm(1.0, 0.8), (bar,), Pose((0.0, 0.0)), Pose((1.0, 0.0)),
                  motions=(fall,))
    here = np.array([0.0, 0.0])
    assert is_free(scene, here, 0.0) and is_free(scene, here, 0.05)
    assert not segment_is_free(scene, here, here, 0.0, 0.05)
    assert not segment_is_free(scene, here, here + [0.01, 0.0], 0.0, 0.05)


def test_a_static_scene_ignores_the_times_and_time_blind_uses_of_a_moving_one_are_refused():
    fig3 = load_scene("paper-fig3")
    q = fig3.start.config
    assert segment_is_free(fig3, q, q + [0.1, 0.0], 0.0, 1.0) == segment_is_free(
        fig3, q, q + [0.1, 0.0])
    scene = scene_from_dict(gate_data(), "g.json")
    for use in (lambda: is_free(scene, [0.0, 0.0]),
                lambda: segment_is_free(scene, [0.0, 0.0], [0.1, 0.0]),
                lambda: compute_cspace(scene), lambda: plan(scene, "rrtconnect")):
        with pytest.raises(InputError, match="has moving obstacles \\(O1\\)"):
            use()
    with pytest.raises(InputError, match="ends before it starts"):
        segment_is_free(scene, [0.0, 0.0], [0.0, 0.0], 1.0, 0.5)
    with pytest.raises(InputError, match="finite time"):
        segment_is_free(scene, [0.0, 0.0], [0.0, 0.0], 0.0, float("inf"))


def test_the_command_line_says_which_obstacles_move_and_refuses_to_plan_them(tmp_path):
    file = tmp_path / "gate.json"
    file.write_text(json.dumps(gate_data()))
    shown = runner.invoke(app, ["scene", "show", str(file)])
    assert shown.exit_code == 0
    assert ("moving    O1: bounce, 2 keyframes over 2 s, top speed 0.5 units/s and 0.25 rad/s"
            in shown.stdout)
    valid = runner.invoke(app, ["scene", "validate", str(file)])
    assert valid.exit_code == 0 and "with 2 obstacles, 1 moving" in valid.stdout
    planned = runner.invoke(app, ["plan", str(file), "--planner", "rrtconnect", "--out",
                                  str(tmp_path / "p.json")])
    assert planned.exit_code == 2 and not (tmp_path / "p.json").exists()
    assert len(planned.stderr.strip().splitlines()) == 1


# -- the session and the console over time ---------------------------------------------------

def rising_post():
    """A post that rises through the stretched arm: its top reaches y = 0 at t = 0.8 s."""
    post = box(1.5, -1.0, 1.7, -0.8)
    rise = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                               Keyframe(2.0, (0.0, 2.0), 0.0)], "hold")
    return Scene("rising", Arm(1.0, 0.8), (post,), Pose((0.0, 0.0)), Pose((1.2, 0.0)),
                 motions=(rise,))


def world_console(scene, trial=None):
    from cspace_assist.operators.hand import SimulatedClock

    clock = SimulatedClock()
    return Console(OperatorSession(scene, clock=clock, step=0.02), trial=trial, clock=clock)


def test_a_still_arm_is_warned_then_struck_and_the_strike_is_recorded(tmp_path):
    from cspace_assist import read_path

    console = world_console(rising_post())
    session, clock = console.session, console.clock
    warned = []
    while clock.now < 1.5 and session.struck is None:
        clock.now = round(clock.now + 0.05, 10)
        console.tick()
        warned.append(" ".join(console.status_fields()))
    first = warned[0].split("WARNING O1 strikes in ")[1]  # within the 1 s horizon at once
    assert float(first.split(" s")[0]) == pytest.approx(0.75, abs=0.051)
    strike = session.struck
    assert strike is not None and strike.obstacle == 0 and strike.t == pytest.approx(0.8, abs=1e-3)
    assert "struck by O1 at 0.80 s" in console.message
    assert "STRUCK by O1 (r starts over)" in " ".join(console.status_fields())  # how to go on
    console.key("u")
    assert console.message.startswith("undo: nothing moves after a strike (struck by O1")
    assert not session.request_direction(np.array([1.0, 0.0])).accepted  # it is over
    t, theta = session.samples
    assert t[-1] == pytest.approx(0.8, abs=1e-3) and np.ptp(theta, axis=0).max() == 0
    assert np.all(np.diff(t) > 0)  # the rest recorded, in the world's time
    assert t[-1] < strike.t  # the recording stops at the last instant certified before it
    record = session.export(tmp_path / "struck.json")
    assert record.metrics["struck"] == {"obstacle": 0, "t": strike.t}
    again = read_path(tmp_path / "struck.json")
    assert again.metrics["valid"] is True and again.metrics["reached"] is False
    assert again.scene == session.scene and again.t[-1] == pytest.approx(0.8, abs=1e-2)
    assert not collides_densely(again.scene, theta[0], theta[-1], t[0], t[-1])


def test_an_arm_that_moves_out_of_the_way_in_time_is_not_struck_and_its_path_is_certified():
    console = world_console(rising_post())
    session, clock = console.session, console.clock
    console.key("right")  # held: theta1 turns up at the key rate, the arm out of the post's way
    for _ in range(40):
        clock.now = round(clock.now + 0.05, 10)
        console.tick()
    console.key_release("right")
    assert session.struck is None and session.config[0] > 0.5
    t, theta = session.samples
    from cspace_assist.core.path_io import path_metrics

    assert path_metrics(session.scene, t, theta)["valid"]
    for k in range(len(t) - 1):  # the oracle, on every recorded segment
        assert not collides_densely(session.scene, theta[k], theta[k + 1], t[k], t[k + 1])


def test_a_strike_ends_a_trial_as_struck_and_time_blind_requests_are_refused():
    from cspace_assist.operators.console import TrialLock

    lock = TrialLock(("cspace",), "Trial 1 of 1", 30.0, ("wspace", "cspace"))
    console = world_console(rising_post(), trial=lock)
    clock = console.clock
    ended = False
    while not ended and clock.now < 2.0:
        clock.now = round(clock.now + 0.05, 10)
        ended = console.tick()
    assert ended and console.run.over and not console.closed  # the end stays on screen
    assert "STRUCK" in console.view().instruction
    assert console.message == "struck by O1 at 0.80 s: trial over"
    session = world_console(rising_post()).session
    edit = session.add_obstacle(box(-1.0, 1.0, -0.8, 1.2))
    assert not edit.accepted and "the obstacles move" in edit.message
    with pytest.raises(InputError, match="has moving obstacles"):
        session.plan_from_here("rrtconnect")


def test_moving_gate_opens_a_way_only_while_the_gate_is_out():
    gate = load_scene("moving-gate")
    assert gate.moving and gate.motions[0].repeat == "loop"
    for t, way in ((1.0, False), (4.0, True), (7.0, False), (10.0, True)):
        assert compute_cspace(gate.at(t), 128).path_exists == way, t
    result = runner.invoke(app, ["scene", "list"], env={"COLUMNS": "200"})
    assert result.exit_code == 0 and "moving-gate (moving; at t = 0)" in result.stdout


def test_the_figure_draws_the_moving_world_each_frame():
    """moving-gate on the Agg figure: each tick the maze is the map of where the obstacles
    are at the world's time (the oracle: the map of the scene at that time), and the gate's
    patch in W-space is where the motion puts it."""
    from matplotlib.backend_bases import KeyEvent
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure
    from cspace_assist.apps.plotting import cspace_slice
    from cspace_assist.operators.hand import SimulatedClock

    scene = load_scene("moving-gate")
    clock = SimulatedClock()
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(scene, clock=clock, resolution=128),
                                clock=clock), figure)
    figure.canvas.draw()  # the first frame: the world waits, paused, for space
    clock.now = 0.5
    ui.inputs.tick()
    assert ui.console.session.paused and ui.console.session.elapsed == 0.0
    assert "space starts it" in ui.status.get_text()
    KeyEvent("key_press_event", figure.canvas, " ")._process()  # the world's time 0 is now
    drawn = {}
    for t in (1.0, 4.0):
        clock.now = 0.5 + t
        ui.inputs.tick()
        drawn[t] = np.asarray(ui.ax_c.images[0].get_array())[..., 0] < 128  # dark: blocked
        np.testing.assert_array_equal(drawn[t], cspace_slice(compute_cspace(scene.at(t),
                                                                             128)).T)
        gate = [p for p in ui.ax_w.patches if p.get_gid() == "obstacle-0"]
        top = max(p.get_path().vertices[:, 1].max() for p in gate)
        assert top == pytest.approx(scene.at(t).obstacles[0].bounds[3])
        (label,) = [a for a in ui.ax_w.texts if a.get_gid() == "label-0"]
        assert label.get_text() == "O1"  # its name goes with it
        assert label.xy == pytest.approx(scene.at(t).obstacles[0].bounds[2:])
    assert not np.array_equal(drawn[1.0], drawn[4.0])  # the gate closed, then open
    assert "world   4.0 s" in ui.status.get_text()


def test_the_warning_cells_hold_every_cell_an_obstacle_blocks_within_the_horizon():
    console = world_console(load_scene("moving-gate"))
    session, clock = console.session, console.clock
    for now in (1.5, 5.2):
        clock.now = now
        warning = PaneCache().warning_cells(session)
        blocked_now = session.cmap.occupied
        for t in np.linspace(now, now + 1.0, 41):  # the oracle: the maps at 41 instants
            later = compute_cspace(session.scene.at(t), session.cmap.resolution).occupied
            assert not (later & ~blocked_now & ~warning).any(), t
        assert warning.any() and not (warning & blocked_now).any()


def test_space_pauses_the_world_for_teaching_but_not_in_a_trial():
    from cspace_assist.operators.console import TrialLock

    console = world_console(load_scene("moving-gate"))
    session, clock = console.session, console.clock
    clock.now = 1.0
    console.key("space")
    assert session.paused and "PAUSED" in " ".join(console.status_fields())
    clock.now = 3.0
    console.tick()
    assert session.elapsed == pytest.approx(1.0)  # the world stood still
    console.key("space")
    clock.now = 3.5
    assert session.elapsed == pytest.approx(1.5)  # and runs on from where it was
    lock = TrialLock(("cspace",), "Trial 1 of 1", 30.0, ("wspace", "cspace"))
    trial = world_console(load_scene("moving-gate"), trial=lock)
    trial.key("space")
    assert not trial.session.paused
    assert trial.message == "the world cannot be paused during a trial"


def falling_post():
    """A post that comes down on the stretched arm's tip: it strikes it at 1.2 s."""
    post = box(1.7, 0.3, 1.9, 0.5)
    fall = Motion.of(post, 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                               Keyframe(4.0, (0.0, -1.0), 0.0)], "hold")
    return Scene("falling", Arm(1.0, 0.8), (post,), Pose((0.0, 0.0)), Pose((1.2, 0.0)),
                 motions=(fall,))


def test_evade_moves_the_still_arm_out_of_the_way_recorded_as_assisted(tmp_path):
    from cspace_assist import read_path

    left = world_console(falling_post())
    right = world_console(falling_post())
    right.key("v")  # evade on
    assert right.session.evade and right.message.startswith("evade on")
    for console in (left, right):
        while console.clock.now < 4.0 and console.session.struck is None:
            console.clock.now = round(console.clock.now + 0.05, 10)
            console.tick()
    assert left.session.struck is not None and left.session.struck.t == pytest.approx(1.2, abs=1e-3)
    session = right.session
    assert session.struck is None and session.moves_evaded > 0
    assert session.moves_requested == 0  # nobody steered: the computer moved it
    t, theta = session.samples
    for k in range(len(t) - 1):  # every evasion certified, under the dense oracle too
        assert not collides_densely(session.scene, theta[k], theta[k + 1], t[k], t[k + 1]), k
    session.export(tmp_path / "evaded.json")
    record = read_path(tmp_path / "evaded.json")
    assert record.metrics["moves_evaded"] == session.moves_evaded
    assert "evade" in record.metrics["modes_used"] and record.control_mode == "cspace"
    assert "+evade" in right.status_fields()[0]


def test_evade_is_off_by_default_refused_in_a_trial_and_has_nothing_to_do_in_a_still_world():
    from cspace_assist.operators.console import Console, TrialLock

    assert not OperatorSession(falling_post()).evade
    lock = TrialLock(("cspace",), "Trial 1 of 1", 30.0, ("wspace", "cspace"))
    trial = world_console(falling_post(), trial=lock)
    trial.key("v")
    assert not trial.session.evade
    still = Console(OperatorSession(load_scene("open"), resolution=32))
    still.key("v")
    assert not still.session.evade and "nothing to evade" in still.message


def test_a_spinning_obstacle_is_a_loop_without_a_jump_and_is_certified_across_its_restart(
        tmp_path):
    """A loop whose last keyframe is its first turned by whole turns was refused ('a loop's
    last keyframe must be its first'), so a spinning obstacle could not be written at all."""
    data = gate_data(repeat="loop")
    data["motions"][0]["keyframes"] = [{"t": 0, "offset": [0, 0], "angle": 0},
                                       {"t": 2, "offset": [0, 0], "angle": 2 * np.pi}]
    data["motions"][0]["pivot"] = [1.3, 0.0]  # the rod's far end sweeps the arm's reach
    scene = scene_from_dict(data, "spin.json")
    motion = scene.motions[0]
    assert motion.closed and np.isfinite(motion.speed_bound(1.9, 2.1))
    (tmp_path / "spin.json").write_text(json.dumps(data))
    assert runner.invoke(app, ["scene", "validate", str(tmp_path / "spin.json")]).exit_code == 0
    data["motions"][0]["keyframes"][1]["angle"] = 2 * np.pi + 1e-3  # not whole turns: refused
    with pytest.raises(SceneError, match="whole turns"):
        scene_from_dict(data, "spin.json")
    rng = np.random.default_rng(5)
    accepted = 0
    for _ in range(60):  # motions across the restart at t = 2 s, against the dense oracle
        a = rng.uniform(0, 2 * np.pi, 2)
        b = a + rng.normal(0, 0.05, 2)
        t0 = rng.uniform(1.9, 2.0)
        if segment_is_free(scene, a, b, t0, t0 + 0.1):
            accepted += 1
            assert not collides_densely(scene, a, b, t0, t0 + 0.1)
    assert accepted >= 10


def test_cspace_of_a_moving_scene_draws_it_at_a_time_and_no_message_names_a_function(tmp_path):
    result = runner.invoke(app, ["cspace", "moving-gate", "--at", "4", "--out",
                                 str(tmp_path / "m.npy")])
    assert result.exit_code == 0 and "as they are at 4 s" in result.output
    at_four = np.load(tmp_path / "m.npy")
    np.testing.assert_array_equal(at_four,
                                  compute_cspace(load_scene("moving-gate").at(4.0)).occupied)
    with pytest.raises(InputError, match="check it at a time") as caught:
        is_free(load_scene("moving-gate"), [0.0, 0.0])
    assert "(" not in str(caught.value).split("):")[1]  # no function's call in the words
    with pytest.raises(InputError, match="finite number of seconds"):
        load_scene("moving-gate").at(float("nan"))


def test_the_session_asks_its_console_s_world_clock_for_the_time():
    from cspace_assist.operators.world import WorldClock

    now = [100.0]
    world = WorldClock(lambda: now[0])
    scene = load_scene("moving-gate")
    session = OperatorSession(scene, clock=lambda: now[0], world_clock=world)
    console = Console(session, clock=lambda: now[0])
    assert console.session.world_clock is world and session.elapsed == 0.0
    world.show_at(2.5)  # a replay holds the world there
    now[0] = 130.0
    assert session.elapsed == 2.5 and session.paused
    placed = session.world.obstacles[0]
    assert placed.equals(scene.at(2.5).obstacles[0]) and not placed.equals(scene.obstacles[0])
    commands.toggle_pause(console)  # the console lets it run on
    now[0] = 131.0
    assert session.elapsed == 3.5 and not world.paused
