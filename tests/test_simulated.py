import numpy as np
import pytest

from cspace_assist import load_scene, path_is_free, read_path
from cspace_assist.core.scene import Information
from cspace_assist.operators import hand, simulated
from cspace_assist.operators.session import OperatorSession
from cspace_assist.operators.simulated import cspace_operator, sensing_operator
from cspace_assist.operators.simulated_moving import moving_operator
from cspace_assist.operators.simulated_wspace import wspace_operator
from planners import plan

from common import Restricted


@pytest.fixture(scope="module")
def fig3():
    scene = load_scene("paper-fig3")
    return scene, plan(scene, "optimal").path_length


def test_the_cspace_operator_reaches_the_target_close_to_the_optimum(fig3):
    scene, optimum = fig3
    for seed in range(2):
        session = cspace_operator(scene, seed).session
        _, theta = session.samples
        assert session.reached and path_is_free(scene, theta)
        assert session.path_length < 1.5 * optimum  # the paper: C-space is nearly optimal


def test_the_wspace_operator_moves_only_along_certified_motions(fig3):
    scene, _ = fig3
    session = wspace_operator(scene, 0, max_time=20.0).session
    t, theta = session.samples
    assert len(theta) > 10 and path_is_free(scene, theta)
    assert t[-1] <= 20.0 + 1e-9


def test_simulated_operators_repeat_with_a_seed(fig3):
    scene, _ = fig3
    for operator in (cspace_operator, wspace_operator):
        a = operator(scene, 3, max_time=10.0).session.samples[1]
        b = operator(scene, 3, max_time=10.0).session.samples[1]
        np.testing.assert_array_equal(a, b)


def test_without_a_way_the_cspace_operator_gives_up_at_once():
    session = cspace_operator(load_scene("no-path"), 0).session
    # At once: within its first update (the clock runs from when the task is shown).
    assert not session.reached and session.sample_count == 1
    assert session.elapsed <= 1.0 / simulated.CSPACE_DEFAULTS["rate"]


def test_seeing_no_way_the_cspace_operator_backs_off_and_looks_again(fig3, monkeypatch):
    scene, _ = fig3
    real = simulated._look_at_map
    looks = []

    def look_at_map(scene, remembered=None):
        see = real(scene, remembered)

        def look(hand):
            q = hand.q
            looks.append(q)
            if len(looks) == 1:  # first the straight way to the target, which is blocked
                return np.array([q, q + (scene.target.config - q) % (2 * np.pi)])
            if len(looks) == 2:  # then, stuck against the obstacle, no way at all
                return None
            return see(hand)

        return look

    monkeypatch.setattr(simulated, "_look_at_map", look_at_map)
    session = cspace_operator(scene, 0).session
    assert len(looks) >= 3 and session.reached
    assert not np.allclose(looks[2], looks[1])  # it looked again from further back
    assert path_is_free(scene, session.samples[1])


@pytest.mark.parametrize("information", [Information("tactile"), Information("proximity", 0.15)],
                         ids=lambda i: i.label)
@pytest.mark.parametrize("name", ["paper-fig3", "narrow-passage"])
def test_the_sensing_operator_reaches_the_target_seeing_only_what_was_sensed(name, information):
    scene = load_scene(name).replace(information=information)
    session = sensing_operator(scene, seed=0).session
    assert session.reached and path_is_free(scene, session.samples[1])
    known = session.known
    assert 0 < known.known_fraction < 0.5  # it never saw the whole maze
    # It went further than the operator who sees the whole maze, never less far than the bound.
    seeing = cspace_operator(load_scene(name), seed=0).session
    bound = plan(load_scene(name), "optimal").details["lower_bound"]
    assert bound <= seeing.path_length <= session.path_length * 1.05


def test_the_sensing_operator_stops_where_the_known_map_proves_no_way():
    session = sensing_operator(load_scene("no-path").replace(information=Information("tactile")),
                               seed=0).session
    assert not session.reached and session.elapsed < 60
    assert session.known.known_fraction > 0


def test_the_wspace_operator_turns_the_elbow_over_when_tip_mode_cannot(tmp_path):
    # On `open` tip mode brings the endpoint onto T's with the elbow bent the other way; the
    # operator must turn the elbow over in joint mode instead of sitting there (0 of 16 before).
    from cspace_assist.core.arm import config_from_tip, elbow_of_config, tip_from_config
    from cspace_assist.core.collision import clearance
    from cspace_assist.core.scene import Pose, is_reached

    scene = load_scene("open")
    assert all(wspace_operator(scene, seed).session.reached for seed in range(4))
    target = np.array(scene.target.config)
    other = "down" if elbow_of_config(target) == "up" else "up"
    mirrored = config_from_tip(scene.arm, tip_from_config(scene.arm, target), other)
    assert clearance(scene, mirrored) > 0.05 and not is_reached(scene, mirrored)
    there = scene.replace(start=Pose(tuple(float(v) for v in mirrored)))
    session = wspace_operator(there, 0).session
    assert session.reached
    assert "joint" in session.export(tmp_path / "r.json").metrics["modes_used"]


def test_simulated_operators_drive_the_console_through_its_inputs_only(monkeypatch, tmp_path):
    """Every move a simulated operator makes comes from a press, a drag or a key of the console,
    under the trial's lock: in wspace-tip, the middle button on W-space only, tip mode only."""
    from cspace_assist.core.study_io import CONDITION_MODES
    from cspace_assist.operators import console as console_module
    from cspace_assist.operators.console import TrialLock

    inputs = []
    for name in ("press", "drag", "key"):
        real = getattr(console_module.Console, name)

        def spy(self, *args, _real=real, _name=name, **kwargs):
            inputs.append((_name, args[0] if args else None, kwargs.get("button")))
            return _real(self, *args, **kwargs)

        monkeypatch.setattr(console_module.Console, name, spy)
    moved_outside = []
    real_attempt = OperatorSession._attempt

    def attempt(self, new):
        import sys

        frame, callers = sys._getframe(1), set()
        while frame is not None:  # the functions this move was made for
            callers.add(frame.f_code.co_name)
            frame = frame.f_back
        if not callers & {"press", "drag", "key", "tick"}:
            moved_outside.append(new)
        return real_attempt(self, new)

    monkeypatch.setattr(OperatorSession, "_attempt", attempt)
    scene = load_scene("cluttered")
    lock = TrialLock(CONDITION_MODES["wspace-tip"], "Trial 1", 60.0, ("wspace",))
    console = wspace_operator(scene, 0, trial=lock)
    assert console.session.reached and console.trial is lock
    assert {pane for kind, pane, _ in inputs if kind != "key"} == {"wspace"}
    assert {button for kind, _, button in inputs if kind == "press"} == {2}
    console.export_trial(tmp_path / "trial.json", {"condition": "wspace-tip"})
    assert read_path(tmp_path / "trial.json").metrics["modes_used"] == ["tip"]
    assert moved_outside == []
    inputs.clear()
    console = cspace_operator(load_scene("paper-fig3"), 0)
    assert console.session.reached and moved_outside == []
    assert {pane for kind, pane, _ in inputs if kind != "key"} == {"cspace"}


# -- three links: the whole map, the slice only, W-space ------------------------------------


@pytest.fixture(scope="module")
def maze():
    scene = load_scene("three-link-maze")
    return scene, plan(scene, "optimal")


def _inputs(monkeypatch):
    """Spy on the console's inputs: a list of (input, pane) that grows as they come."""
    from cspace_assist.operators import console as console_module

    seen = []
    for name in ("press", "drag", "scroll", "key"):
        real = getattr(console_module.Console, name)

        def spy(self, *args, _real=real, _name=name, **kwargs):
            seen.append((_name, args[0] if args else None))
            return _real(self, *args, **kwargs)

        monkeypatch.setattr(console_module.Console, name, spy)
    return seen


def test_the_three_link_cspace_operator_follows_the_3d_way_with_drag_and_wheel(maze, monkeypatch):
    scene, optimum = maze
    inputs = _inputs(monkeypatch)
    session = cspace_operator(scene, 0).session
    _, theta = session.samples
    assert session.reached and path_is_free(scene, theta)
    # The maze makes every way turn theta3 by more than 1 rad: the wheel turned it.
    assert np.ptp(theta[:, 2]) > 1.0
    assert {kind for kind, _ in inputs} >= {"drag", "scroll"}
    assert {pane for kind, pane in inputs if kind != "key"} == {"cspace"}
    assert session.path_length < 2.0 * optimum.path_length


@pytest.mark.parametrize("name", ["three-link-demo", "three-link-maze"])
def test_the_slice_operator_drags_where_the_slice_shows_a_way_and_else_turns_theta3(
        name, monkeypatch):
    """The slice operator sees the slice at the arm's theta3 only: where it joins S to T's
    (theta1, theta2) (three-link-demo) its first input is a press in C-space to drag along
    it; where it does not (three-link-maze) it turns the wheel first."""
    from cspace_assist.core.cspace_map import CSpaceMap, compute_cspace, slice_cells
    from cspace_assist.core.scene import target_configs

    scene = load_scene(name)
    cmap = compute_cspace(scene)
    goal = target_configs(scene)[0]
    in_slice = CSpaceMap(scene, slice_cells(cmap.occupied, scene.start.config))
    joined = in_slice.connects(scene.start.config[:2], goal[:2])
    assert joined == (name == "three-link-demo")  # the two cases of the strategy
    inputs = _inputs(monkeypatch)
    session = simulated.slice_operator(scene, 0).session
    _, theta = session.samples
    assert session.reached and path_is_free(scene, theta)
    assert all(pane == "cspace" for kind, pane in inputs if kind != "key")
    assert inputs[0][0] == ("press" if joined else "scroll")


def test_the_slice_operator_turns_the_wheel_until_the_slice_shows_a_way():
    """A slice that shows no way: the operator turns theta3 (the wheel only) until one does;
    on a task with no path it keeps looking until it gives up, never claiming success."""
    scene = load_scene("three-link-no-path")
    session = simulated.slice_operator(scene, 0, max_time=5.0).session
    _, theta = session.samples
    assert not session.reached and path_is_free(scene, theta)
    assert np.ptp(theta[:, 2]) > 1.0 and session.elapsed <= 5.0 + 1e-9


def test_the_three_link_wspace_operator_steers_in_wspace_only(monkeypatch):
    scene = load_scene("three-link-demo")
    inputs = _inputs(monkeypatch)
    session = wspace_operator(scene, 0, max_time=15.0).session
    _, theta = session.samples
    assert theta.shape[1] == 3 and len(theta) > 10 and path_is_free(scene, theta)
    assert {pane for kind, pane in inputs if kind != "key"} == {"wspace"}


# -- what a participant sees: the view, and only what the condition shows --------------------


class _Eyes(Restricted):
    """A console a participant may use through its inputs and its view, and nothing else."""

    reachable = frozenset({"clock", "tick", "view", "press", "drag", "release", "key",
                           "scroll", "shade"})


@pytest.mark.parametrize("run", [
    lambda: cspace_operator(load_scene("paper-fig3"), 0),
    lambda: cspace_operator(load_scene("three-link-demo"), 0),
    lambda: simulated.slice_operator(load_scene("three-link-demo"), 0),
    lambda: sensing_operator(load_scene("paper-fig3").replace(
        information=Information("tactile")), 0),
    lambda: moving_operator(load_scene("moving-gate"), 0, max_time=10.0),
    lambda: wspace_operator(load_scene("cluttered"), 0),
], ids=["cspace", "cspace-overview", "cspace-slice", "sensing", "moving", "wspace"])
def test_simulated_participants_read_only_the_console_s_view_and_inputs(run, monkeypatch):
    real = hand.Console
    monkeypatch.setattr(hand, "Console", lambda *a, **k: _Eyes(real(*a, **k)))
    eyes = run()
    session = eyes.console.session
    assert session.sample_count > 10  # it moved, through the inputs alone
    assert session.reached or session.elapsed > 9.0


def test_the_overview_participant_believes_what_the_slice_and_the_small_multiples_show():
    """Between two slices seen, a cell is believed blocked where either shows it blocked; at a
    slice seen, as it shows it: checked against the map cell by cell, walking round theta3."""
    from cspace_assist.core.cspace_map import compute_cspace
    from cspace_assist.operators import Console

    scene = load_scene("three-link-maze")
    view = Console(OperatorSession(scene)).view()
    belief = simulated.believed_map(view)
    occupied = compute_cspace(scene).occupied
    n = occupied.shape[2]
    seen = {int(np.floor(a / (2 * np.pi / n))) for a in view.overview.angles}
    seen.add(int(np.floor(np.mod(scene.start.config[2], 2 * np.pi) / (2 * np.pi / n))))
    for k in range(n):
        if k in seen:
            expected = occupied[:, :, k]
        else:
            before = next((k - d) % n for d in range(1, n) if (k - d) % n in seen)
            after = next((k + d) % n for d in range(1, n) if (k + d) % n in seen)
            expected = occupied[:, :, before] | occupied[:, :, after]
        np.testing.assert_array_equal(belief[:, :, k] == 1, expected, err_msg=f"θ3 cell {k}")
    assert (belief.astype(bool) != occupied).any()  # a belief, not the map


@pytest.mark.parametrize("panes", [("wspace", "cspace"), ("wspace", "cspace", "overview")])
def test_a_three_link_participant_sees_the_overview_only_where_the_condition_shows_it(
        panes, monkeypatch):
    from cspace_assist.operators.console import TrialLock

    beliefs, views = [], []
    real_belief, real_view = simulated.believed_map, simulated.Console.view
    monkeypatch.setattr(simulated, "believed_map",
                        lambda view: beliefs.append(1) or real_belief(view))

    def view(self, *args, **kwargs):
        views.append(real_view(self, *args, **kwargs))
        return views[-1]

    monkeypatch.setattr(simulated.Console, "view", view)
    lock = TrialLock(("cspace",), "Trial 1", 60.0, panes)
    session = cspace_operator(load_scene("three-link-demo"), 0, trial=lock).session
    assert session.reached and path_is_free(session.scene, session.samples[1])
    shown = "overview" in panes
    assert all((v.overview is not None) == shown for v in views)
    assert bool(beliefs) == shown


def test_each_study_condition_s_participant_acts_on_its_view_alone(tmp_path, monkeypatch):
    """Every condition of a three-link protocol, each trial run by its simulated participant
    on a console that offers only its inputs and its view: the overview is in the views of
    the conditions that show it and in no other."""
    import json

    from cspace_assist.apps.study import simulated_trial
    from cspace_assist.core.study_io import CONDITIONS, read_protocol, trial_plan

    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "eyes",
                                "tasks": ["three-link-demo"], "conditions": list(CONDITIONS),
                                "time_limit_s": 20}))
    protocol = read_protocol(file)
    real_console, real_view = hand.Console, simulated.Console.view
    monkeypatch.setattr(hand, "Console", lambda *a, **k: _Eyes(real_console(*a, **k)))
    overviews = []
    monkeypatch.setattr(simulated.Console, "view", lambda self, *a, **k: overviews.append(
        (self.trial.instruction, real_view(self, *a, **k).overview is not None))
        or real_view(self, *a, **k))
    for trial in trial_plan(protocol, 0):
        overviews.clear()
        eyes = simulated_trial(protocol, trial, seed=0)
        assert eyes.console.session.sample_count > 10, trial.condition
        shown = "overview" in protocol.panes[trial.condition]
        assert overviews and all(seen == shown for _, seen in overviews), trial.condition
