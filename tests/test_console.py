"""The operator console, headless, through its public inputs: pane events, keys, ticks.

A trial's lock and clock, what is shown, the messages, the tools, the recording policy, the
key rate; no matplotlib (the figure's tests check that it draws the view).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cspace_assist import load_scene, path_is_free, read_path
from cspace_assist.core.arm import joints_from_config, tip_from_config
from cspace_assist.core.scene import Information
from cspace_assist.core.torus import short_difference, subdivide, torus_distance, wrap
from cspace_assist.operators import commands
from cspace_assist.operators.commands import MAX_SCROLL_NOTCHES
from cspace_assist.operators.console import (
    KEY_REPEAT_DELAY_S,
    Console,
    TrialLock,
)
from cspace_assist.operators.recording import AUTOSAVE_EVERY, RecordingPolicy
from cspace_assist.operators.session import OperatorSession
from cspace_assist.operators.tools import UPDATES_PER_EVENT
from cspace_assist.operators.view import MESSAGE_HOLD_S


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def console(modes=("joint", "tip"), panes=("wspace",), limit=30.0, scene="paper-fig3"):
    clock = Clock()
    session = OperatorSession(load_scene(scene), clock=clock)
    return Console(session, trial=TrialLock(modes, "Trial 1 of 2", limit, panes),
                   clock=clock), clock


def test_a_trial_allows_its_modes_only_and_starts_in_the_first():
    c, _ = console()
    assert c.session.mode == "joint"
    assert c.allows("tip") and c.allows("joint") and c.message == ""
    assert not c.allows("cspace")
    assert c.message == "this trial allows joint and tip modes only"
    single, _ = console(modes=("cspace",), panes=("wspace", "cspace"))
    assert not single.allows("joint") and single.message == "this trial allows cspace mode only"


def test_a_trial_shows_its_panes_only_and_no_trial_shows_both():
    c, _ = console()
    assert c.shows("wspace") and not c.shows("cspace")
    free = Console(OperatorSession(load_scene("open")))
    assert free.shows("wspace") and free.shows("cspace") and free.allows("cspace")


def test_a_message_stays_its_hold_and_another_replaces_it_at_once():
    c, clock = console()
    c.say("refused: the arm would touch O2")
    clock.now += MESSAGE_HOLD_S - 0.1
    c.say("")  # an accepted move
    assert c.message == "refused: the arm would touch O2"
    c.say("out of reach")
    assert c.message == "out of reach"
    clock.now += MESSAGE_HOLD_S
    c.say("")
    assert c.message == ""


def test_the_clock_ends_the_trial_on_time_with_the_countdown_beside_the_message():
    c, clock = console(limit=30.0)
    c.say("this trial allows joint and tip modes only")
    clock.now += 29.2
    assert not c.tick() and not c.run.over
    fields = c.status_fields()
    assert "1 s left" in fields and fields[-1] == "this trial allows joint and tip modes only"
    clock.now += 1.0
    assert c.tick() and c.run.over and c.message == "time is up"
    assert not c.tick()  # once


def test_the_clock_ends_the_trial_when_the_target_is_reached():
    c, clock = console(modes=("cspace",), panes=("wspace", "cspace"), scene="open")
    target = np.array(c.session.scene.target.config)
    for _ in range(400):
        clock.now += 0.05
        c.session.request_config(c.session.config + (target - c.session.config))
        if c.session.reached:
            break
    assert c.session.reached
    assert c.tick() and c.message == "target reached: trial done"
    assert "REACHED" in c.status_fields()


@pytest.mark.parametrize("information", [Information(), Information("proximity", 0.15)])
def test_the_status_fields_are_the_sessions_figures(information):
    scene = load_scene("paper-fig3").replace(information=information)
    c = Console(OperatorSession(scene, resolution=64))
    fields = c.status_fields()
    assert fields[0] == "mode cspace" and fields[2] == "length   0.000 rad"
    known = [f for f in fields if f.startswith("known ")]  # only what the arm sensed is known
    if information.model == "complete":
        assert known == []
    else:
        assert known == [f"known {100 * c.session.known.known_fraction:4.1f}%"]
        assert 0 < c.session.known.known_fraction < 1
    assert c.view().status == tuple(fields)  # every reader of the view sees the same line


# -- the console's inputs, headless: the tools, the keys, the clock, the recording -------------

@pytest.fixture
def free():
    """A console over paper-fig3 without a trial, on a clock the test moves."""
    clock = Clock()
    session = OperatorSession(load_scene("paper-fig3"), step=0.02, clock=clock, resolution=128)
    return Console(session, clock=clock)


def drag(c, pane, points, button=1):
    """Press at the first point, drag through the rest, release at the last."""
    c.press(pane, points[0], button=button)
    for p in points[1:]:
        c.drag(pane, p)
    c.release(pane)


def play(c):
    """Tick the console until its sketch tool has played the offer; return the ticks."""
    ticks = 0
    while c.tool.busy and ticks < 100_000:
        c.clock.now += 1.0 / c.key_rate
        c.tick()
        ticks += 1
    return ticks


def test_a_drag_in_cspace_follows_the_pointer_under_the_step_rule(free):
    start = free.session.config
    drag(free, "cspace", [wrap(start), wrap(start + [0.0, 0.3])])
    # One event makes at most UPDATES_PER_EVENT steps of at most 0.02 rad.
    assert free.session.config[1] == pytest.approx(start[1] + UPDATES_PER_EVENT * 0.02)
    assert free.session.mode == "cspace" and free.tool.dragging is None
    assert path_is_free(free.session.scene, free.session.samples[1])
    view = free.view()
    np.testing.assert_array_equal(view.theta, free.session.samples[1])
    assert "pose" in view.changed and "pose" not in free.view().changed


def test_the_view_says_what_to_draw_and_what_changed(free):
    view = free.view()
    assert view.panes == ("wspace", "cspace") and view.controls and view.tool == "steer"
    assert view.status[0] == "mode cspace" and not view.ticking and not view.closed
    free.key("4")  # the optimum from here: an overlay record
    view = free.view()
    assert "overlays" in view.changed and view.message.startswith("optimal: ")
    (overlay,) = view.overlays
    assert overlay.kind == "planner" and overlay.label.startswith("optimal: ")
    assert path_is_free(free.session.scene, overlay.path)
    assert view.message_left_s == pytest.approx(MESSAGE_HOLD_S)
    free.key("q")
    view = free.view()
    assert view.closed and "closed" in view.changed


def test_a_typed_target_that_is_not_two_numbers_is_refused(free):
    before = free.session.scene.target
    for text in ("0.2", "a, b", "nan, 1", "1, 2, 3"):
        commands.type_target(free, text)
        assert free.session.scene.target == before and "two numbers" in free.message
    commands.type_target(free, "0.2, 1.4")
    assert free.session.scene.target.xy == pytest.approx((0.2, 1.4))
    assert free.view().target_text == "0.2, 1.4" and free.message == "target set"


def test_clicked_waypoints_are_checked_on_enter_and_the_offer_followed_tick_by_tick(free):
    from planners import plan

    # Evenly along it, the last short of the target.
    reference = subdivide(plan(free.session.scene, "optimal").path, 0.02)
    picks = reference[np.linspace(0, len(reference) - 2, 11).astype(int)[1:]]
    start = free.session.config
    free.key("s")
    for point in wrap(picks):
        free.press("cspace", point)
        free.release("cspace")
    assert free.message == "sketch: 10 waypoints (enter checks the way)"
    assert [o.kind for o in free.overlays] == ["stroke"]
    np.testing.assert_array_equal(free.session.config, start)  # clicks do not move the arm
    free.key("enter")  # checks the way through them
    assert "offer" in [o.kind for o in free.overlays], free.message
    assert path_is_free(free.session.scene, free.tool.offer.path)
    free.key("enter")  # follows it, one update per tick
    assert free.view().ticking and free.session.sample_count == 1
    assert play(free) > 10 and free.message == "followed the offered path"
    assert torus_distance(free.session.config, picks[-1]) < 1e-6
    assert path_is_free(free.session.scene, free.session.samples[1])
    assert not free.overlays and not free.view().ticking


def test_a_sketch_offer_is_played_at_the_key_rate_and_a_key_stops_it(free):
    from planners import plan

    session = free.session
    free.key("s")
    drag(free, "cspace", list(wrap(plan(session.scene, "optimal").path)))
    free.key("enter")
    ticks = play(free)
    assert ticks >= session.path_length / (np.sqrt(2) * 0.02)  # a step of 0.02 rad a tick
    t, _ = session.samples
    assert t[-1] - t[0] == pytest.approx((ticks - 1) / free.key_rate, abs=2 / free.key_rate)
    assert t[-1] - t[0] > 5.0  # 6.7 rad
    session.reset()
    drag(free, "cspace", list(wrap(plan(session.scene, "optimal").path)))
    free.key("enter")
    for _ in range(5):
        free.tick()
    here = session.config
    free.key("left")  # any key stops it where the arm is, and does nothing else
    assert not free.tool.busy and "stopped following" in free.message
    free.tick()
    np.testing.assert_array_equal(session.config, here)
    free.press("cspace", wrap(here))
    np.testing.assert_array_equal(session.config, here)


def test_a_sketch_that_reaches_the_target_is_autosaved(tmp_path):
    from planners import plan

    clock = Clock()
    session = OperatorSession(load_scene("paper-fig3"), step=0.05, clock=clock, resolution=128)
    c = Console(session, clock=clock,
                recording=RecordingPolicy(tmp_path / "rec.json", autosave=True))
    c.key("s")
    drag(c, "cspace", list(wrap(plan(session.scene, "optimal", resolution=128).path)))
    c.key("enter")
    play(c)
    assert session.reached
    saved = read_path(tmp_path / "rec.json")
    assert saved.metrics["reached"] is True and len(saved.t) == session.sample_count


def test_autosave_writes_the_recording_as_it_grows(tmp_path):
    session = OperatorSession(load_scene("open"), step=0.01)
    c = Console(session, recording=RecordingPolicy(tmp_path / "auto.json", autosave=True))
    start = session.config
    drag(c, "cspace", [wrap(start)] + [wrap(start + [0.01 * k, 0.0]) for k in range(1, 40)])
    assert session.sample_count > AUTOSAVE_EVERY
    assert AUTOSAVE_EVERY <= len(read_path(tmp_path / "auto.json").theta) <= session.sample_count


def test_without_autosave_nothing_is_written_unasked(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    c = Console(OperatorSession(load_scene("open"), resolution=32))
    start = c.session.config
    drag(c, "cspace", [wrap(start), wrap(start + [0.0, 0.1])])
    c.key("r")
    assert "not recorded: use --record" in c.message and list(tmp_path.iterdir()) == []
    drag(c, "cspace", [wrap(start), wrap(start + [0.0, 0.1])])
    c.key("e")
    assert sorted(f.name for f in tmp_path.iterdir()) == [
        "operator-open.csv", "operator-open.json", "operator-open.traj.json"]


@pytest.mark.parametrize("autosave", [True, False])
def test_the_recording_policy_writes_the_export_set_when_the_interface_closes(tmp_path,
                                                                               monkeypatch,
                                                                               autosave):
    monkeypatch.chdir(tmp_path)
    record = tmp_path / "closed.json"
    c = Console(OperatorSession(load_scene("open"), step=0.02, resolution=32),
                recording=RecordingPolicy(record if autosave else None, autosave=autosave))
    assert c.interface_closed() == []  # nothing moved: nothing to write
    c = Console(OperatorSession(load_scene("open"), step=0.02, resolution=32),
                recording=RecordingPolicy(record if autosave else None, autosave=autosave))
    start = c.session.config
    drag(c, "cspace", [wrap(start)] + [wrap(start + [0.02 * k, 0.0]) for k in range(1, 6)])
    written = c.interface_closed()
    assert c.closed and c.interface_closed() == []  # once
    if autosave:
        assert [f.name for f in written] == ["closed.json", "closed.csv", "closed.traj.json"]
        assert len(read_path(record).t) == c.session.sample_count  # the whole recording
    else:  # without --record the policy writes nothing unasked
        assert written == [] and list(tmp_path.iterdir()) == []


def test_r_and_n_keep_the_attempt_as_a_separate_file(tmp_path):
    session = OperatorSession(load_scene("paper-fig3"), step=0.02, resolution=64)
    c = Console(session, recording=RecordingPolicy(tmp_path / "rec.json", autosave=True))
    start = session.config
    drag(c, "cspace", [wrap(start), wrap(start + [0.0, 0.3])])
    samples = session.sample_count
    c.key("r")
    assert "kept as rec-1.json" in c.message and session.sample_count == 1
    assert len(read_path(tmp_path / "rec-1.json").t) == samples
    drag(c, "cspace", [wrap(start), wrap(start + [0.0, 0.2])])
    c.key("n")
    assert "random scene, seed 1" in c.message and "kept as rec-2.json" in c.message
    assert (tmp_path / "rec-2.json").exists() and session.sample_count == 1
    c.key("n")
    assert "random scene, seed 2" in c.message and not (tmp_path / "rec-3.json").exists()


def test_undo_says_what_it_did(free):
    start = free.session.config
    drag(free, "cspace", [wrap(start), wrap(start + [0.0, 0.2])])
    free.key("u")
    assert free.message.startswith("undo: back 0.0") and "hold u" in free.message


def test_arrow_keys_steer_at_the_key_rate_while_held(free):
    session = free.session
    start = session.config
    free.key("right")  # a press moves at once
    assert session.config[0] == pytest.approx(start[0] + session.step)
    assert free.view().ticking  # a key is held: the interface ticks the console
    free.clock.now += 1.0 / free.key_rate
    free.tick()  # held, but not yet as long as a keyboard waits to repeat: nothing
    assert session.sample_count == 2
    free.clock.now += KEY_REPEAT_DELAY_S
    free.tick()  # it repeats now, at the key rate
    assert session.sample_count == 3
    free.tick()  # within 1 / rate of the last update: nothing
    assert session.sample_count == 3
    free.key("up")  # both held: the diagonal shares one step
    d = session.config - session.samples[1][-2]
    assert d[1] > 0 and np.hypot(*d) == pytest.approx(session.step)
    free.key_release("right")
    free.key_release("up")
    free.clock.now += 1.0
    free.tick()  # nothing held: no update
    assert session.sample_count == 4 and not free.steering.held and not free.view().ticking
    for _ in range(3):  # quick presses: one update each, whatever the rate
        free.key("up")
        free.key_release("up")
    assert session.sample_count == 7


def test_keys_steer_the_tip_in_tip_mode_and_are_refused_like_the_mouse(free):
    session = free.session
    free.key("t")
    tip = tip_from_config(session.scene.arm, session.config)
    free.key("left")
    moved = tip_from_config(session.scene.arm, session.config) - tip
    assert moved[0] < 0 and np.hypot(*moved) == pytest.approx(session.tip_step, rel=1e-6)
    free.key_release("left")
    free.key("c")
    for _ in range(120):  # into the obstacle right of the start, in C-space: refused
        free.key("right")
        free.key_release("right")
    assert session.moves_refused > 0 and "would collide" in free.message
    assert path_is_free(session.scene, session.samples[1])


def test_k_switches_wasd_steering_and_gives_a_and_s_back(free):
    assist = free.session.assist
    free.key("k")
    start = free.session.config
    free.key("w")
    assert free.session.config[1] > start[1] and free.session.assist == assist
    free.key_release("w")
    free.key("k")
    free.key("a")  # assist again
    assert free.session.assist != assist and free.tool.name == "steer"


def test_polygon_and_edit_tools_change_the_environment(free):
    session = free.session
    count = len(session.scene.obstacles)
    free.key("o")
    for vertex in [(1.2, 1.2), (1.5, 1.2), (1.4, 1.5)]:
        free.press("wspace", vertex)
        free.release("wspace")
    assert free.message == "polygon: 3 vertices (enter adds it)"
    free.key("enter")
    assert len(session.scene.obstacles) == count + 1 and free.message == f"O{count + 1} added"
    assert free.tool.name == "steer" and "scene" in free.view().changed
    free.key("m")
    centre = np.array(session.scene.obstacles[0].representative_point().coords[0])
    free.press("wspace", centre)
    assert free.view().dragged == 0
    free.drag("wspace", centre + [0.0, 0.1])
    view = free.view()
    assert view.dragged == 0 and "obstacle" in view.changed
    free.release(None)  # off every pane: deleted
    assert free.message == "obstacle O1 deleted" and free.view().dragged is None
    assert len(session.scene.obstacles) == count
    # One on the arm is refused, and the obstacles stay as they were.
    arm = joints_from_config(session.scene.arm, session.config)
    mid = (arm[1] + arm[2]) / 2
    free.key("o")
    for vertex in (mid + [-0.05, -0.05], mid + [0.05, -0.05], mid + [0.0, 0.05]):
        free.press("wspace", vertex)
    free.key("enter")
    assert "refused" in free.message and len(session.scene.obstacles) == count


def test_a_trial_refuses_what_it_is_not_and_says_why():
    c, clock = console(modes=("tip",), panes=("wspace",))
    c.press("cspace", np.zeros(2))
    assert c.message == "C-space is not shown in this trial: steer the arm in W-space"
    for k in ("n", "r", "e", "s", "4", "a"):
        c.key(k)
        assert c.message.startswith("not during a trial (tip; arrows steer"), k
    c.key("j")
    assert c.message == "this trial allows tip mode only" and c.session.mode == "tip"
    tip = tip_from_config(c.session.scene.arm, c.session.config)
    c.press("wspace", tip + [0.3, 0.3], shift=True)  # a target: not in a trial
    assert c.message == "not during a trial" and c.session.scene.target.xy is None
    elbow = joints_from_config(c.session.scene.arm, c.session.config)[1]
    c.press("wspace", elbow, button=1)  # the left button drags the tip in tip mode
    c.drag("wspace", tip + [0.0, 0.05])
    assert c.session.mode == "tip" and c.session.sample_count > 1
    clock.now += 31.0
    assert c.tick() and c.message == "time is up" and not c.view().closed
    assert c.view().instruction == "Trial 1 of 2: TIME IS UP. Space goes on (or wait 3 s)"
    clock.now += 2.9
    c.tick()
    assert not c.view().closed  # the end stays on screen
    clock.now += 0.1
    c.tick()
    assert c.view().closed
    before = c.session.sample_count
    c.press("wspace", tip)
    c.drag("wspace", tip + [0.1, 0.0])
    c.key("up")
    assert c.session.sample_count == before  # nothing moves after the trial


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 6.28), st.floats(0.0, 6.28)), min_size=2, max_size=12),
       st.booleans(), st.sampled_from(["cspace", "wspace"]), st.sampled_from([1, 2]))
def test_random_drags_record_only_certified_paths(points, assist, pane, button):
    session = OperatorSession(load_scene("cluttered"), step=0.05, assist=assist, resolution=64)
    c = Console(session)
    scale = 1.0 if pane == "cspace" else 0.3  # W-space points within the reach
    drag(c, pane, [np.array(p) * scale - (0.0 if pane == "cspace" else 0.9) for p in points],
         button=button)
    _, theta = session.samples
    assert path_is_free(session.scene, theta)
    assert np.abs(np.diff(theta, axis=0)).max(initial=0.0) < np.pi


# -- three links on the console -------------------------------------------------------------------

@pytest.fixture
def three():
    """A console over three-link-demo on a clock the test moves."""
    clock = Clock()
    session = OperatorSession(load_scene("three-link-demo"), step=0.02, clock=clock,
                              resolution=32)
    return Console(session, clock=clock)


def test_brackets_and_the_wheel_turn_theta3_under_the_step_rule(three):
    session = three.session
    start = session.config
    three.key("]")
    three.key_release("]")
    np.testing.assert_allclose(session.config - start, [0.0, 0.0, 0.02])
    assert f"θ3 {session.config[2] % (2 * np.pi):4.2f}" in three.status_fields()
    three.scroll("cspace", -3)  # three notches down
    np.testing.assert_allclose(session.config - start, [0.0, 0.0, -0.04], atol=1e-12)
    three.scroll("cspace", 10_000)  # a fast wheel: at most MAX_SCROLL_NOTCHES updates
    assert session.config[2] - start[2] == pytest.approx(-0.04 + MAX_SCROLL_NOTCHES * 0.02)
    three.scroll("wspace", 1)
    assert "turns a third joint over C-space" in three.message
    two = Console(OperatorSession(load_scene("open"), resolution=32))
    two.scroll("cspace", 1)
    assert "for three links" in two.message and two.session.sample_count == 1
    assert "]" not in two.steering.keys(False)
    assert path_is_free(session.scene, session.samples[1])


def test_three_link_tip_mode_holds_the_orientation_and_shift_turns_it(three):
    session = three.session
    arm = session.scene.arm
    three.key("t")
    q = session.config
    tip, phi = tip_from_config(arm, q), q.sum()
    three.press("wspace", tip, button=2)
    three.drag("wspace", tip + [0.05, 0.02])
    moved = session.config
    np.testing.assert_allclose(tip_from_config(arm, moved), tip + [0.05, 0.02], atol=1e-9)
    assert moved.sum() == pytest.approx(phi)  # the orientation held (forward kinematics)
    here = tip_from_config(arm, moved)
    three.drag("wspace", here + [0.3, 0.3], shift=True)  # link 3 from the pointer to the tip
    turned = session.config
    np.testing.assert_allclose(tip_from_config(arm, turned), here, atol=1e-9)  # the tip held
    assert abs(short_difference(moved.sum(), turned.sum())) > 0.05
    assert "φ" in " ".join(three.status_fields())
    three.release("wspace")
    before = session.config.sum()
    three.key("[")  # in tip mode the brackets turn the orientation too
    assert short_difference(before, session.config.sum()) == pytest.approx(-0.02)
    assert path_is_free(session.scene, session.samples[1])


def test_a_typed_three_link_target_takes_an_orientation_or_keeps_the_present_one(three):
    arm = three.session.scene.arm
    commands.type_target(three, "0.5, 1.2, 1.0")
    target = three.session.scene.target
    np.testing.assert_allclose(tip_from_config(arm, np.array(target.theta)), [0.5, 1.2],
                               atol=1e-9)
    assert short_difference(1.0, np.sum(target.theta)) == pytest.approx(0.0, abs=1e-9)
    assert three.view().target_text == "0.5, 1.2, 1"
    present = three.session.config.sum()
    commands.type_target(three, "0.5 1.2")
    assert short_difference(present, np.sum(three.session.scene.target.theta)) == (
        pytest.approx(0.0, abs=1e-9))
    commands.type_target(three, "0.5, 1.2, 1.0, 2.0")
    assert "x, y and optionally phi" in three.message


def test_a_planners_path_goes_with_a_reset_a_new_target_and_an_edit():
    """'optimal: 2.82 rad' stayed on the panes after r and after a new target."""
    c = Console(OperatorSession(load_scene("paper-fig3"), resolution=64))

    def planned():
        return [o for o in c.view().overlays if o.kind == "planner"]

    for undo in (lambda: c.key("r"), lambda: c.set_target(np.array([0.2, 1.5])),
                 lambda: c.edit(lambda s: s.delete_obstacle(0))):
        c.key("4")
        assert len(planned()) == 1
        undo()
        assert planned() == [], undo


def test_a_tap_is_one_step_and_a_hold_repeats_after_the_keyboards_delay(free):
    """A 0.1 s press of ] gave 3 steps and a 0.3 s press 7."""
    session = free.session

    def press_for(seconds):
        before = session.sample_count
        free.key("right")
        while free.clock.now + 1 / free.key_rate <= end + seconds + 1e-9:
            free.clock.now = round(free.clock.now + 1 / free.key_rate, 9)
            free.tick()
        free.key_release("right")
        return session.sample_count - before

    end = free.clock.now
    assert press_for(0.1) == 1
    free.clock.now += 1.0
    end = free.clock.now
    held = press_for(0.5)  # the press, then repeats from 0.25 s at 20 a second
    assert held == 1 + sum(1 for k in range(1, 11) if k / free.key_rate >= KEY_REPEAT_DELAY_S)


def test_shift_held_before_a_press_in_tip_mode_turns_the_orientation_not_the_target(three):
    """A shift-press in tip mode set the target instead of turning phi (three links)."""
    session = three.session
    arm = session.scene.arm
    three.key("t")
    target = session.scene.target
    q = session.config
    tip = tip_from_config(arm, q)
    three.press("wspace", tip + [0.3, 0.3], button=1, shift=True)
    turned = session.config
    assert session.scene.target == target  # not a new target
    np.testing.assert_allclose(tip_from_config(arm, turned), tip, atol=1e-9)  # the tip held
    assert abs(short_difference(q.sum(), turned.sum())) > 0.01  # phi turned
    three.release("wspace")
    three.key("c")
    here = tip_from_config(arm, session.config)
    three.press("wspace", here, shift=True)  # outside tip mode: still a target (where it is)
    assert session.scene.target != target and three.message == "target set"


# -- readers of one console -----------------------------------------------------------------------

def test_two_readers_of_one_console_each_see_every_change():
    """A window and a second interface read one console with their own tokens; neither takes
    the other's changes (a console's own reader, without a token, takes none of theirs)."""
    clock = Clock()
    session = OperatorSession(load_scene("paper-fig3"), clock=clock, resolution=32)
    c = Console(session, clock=clock)
    window, web = c.view(since=0), c.view(since=0)
    assert {"scene", "pose", "status", "overlays"} <= window.changed == web.changed
    c.key("right")  # a move: pose and status
    window = c.view(since=window.token)
    assert {"pose", "status"} <= window.changed
    c.key("4")  # a planner's path: overlays
    window = c.view(since=window.token)
    assert "overlays" in window.changed and "pose" not in window.changed
    web = c.view(since=web.token)  # the web reader, late: both changes at once
    assert {"pose", "status", "overlays"} <= web.changed
    assert c.view(since=web.token).changed == frozenset()
    assert c.view(since=window.token).changed == frozenset()
    own = c.view()  # the console's own reader saw nothing before: everything
    assert {"scene", "pose", "overlays"} <= own.changed and c.view().changed == frozenset()
    c.key("q")
    assert "closed" in c.view(since=web.token).changed
    assert "closed" in c.view(since=window.token).changed


def test_the_end_of_a_trial_stays_until_space_and_the_view_says_how_it_ended():
    c, clock = console(modes=("cspace",), panes=("wspace", "cspace"), scene="open")
    c.start()
    target = c.session.scene.target.config
    for _ in range(1000):  # steered there, a step an update at the trial's rate
        if c.session.reached:
            break
        clock.now += 0.05
        c.session.request_config(target)
    assert c.tick() and c.run.over and c.message == "target reached: trial done"
    view = c.view()
    assert "REACHED" in view.instruction and "scene" in view.changed and view.ticking
    c.key("right")  # steering is over
    assert c.session.reached and not c.view().closed
    c.key("space")
    assert c.view().closed
