"""A study trial measures what the paper measures: its clock, its count and one step rule.

The time of a trial runs from when the task is shown (thinking included); a trial without a
move is a scored failure; people and simulated participants move under the protocol's one
step rule, and no recorded motion is faster than it allows.
"""

import json

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cspace_assist import load_scene, read_path
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.apps.study import run_study, simulated_trial, trial_lock
from cspace_assist.apps.study_report import read_trials, study_report
from cspace_assist.core.study_io import PANES, read_protocol, trial_plan
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.hand import SimulatedClock
from cspace_assist.operators.session import OperatorSession


def trial_console(scene, lock):
    clock = SimulatedClock()
    return Console(OperatorSession(scene, clock=clock), trial=lock, clock=clock)


def run_out(console, until):
    """Tick a console at its key rate until its trial ends (or ``until`` seconds pass)."""
    clock = console.clock
    while not console.run.over and clock.now < until:
        clock.now = round(clock.now + 1 / console.key_rate, 9)
        console.tick()


def test_a_trials_time_runs_from_when_the_task_is_shown_and_counts_the_thinking(tmp_path):
    console = trial_console(load_scene("open"), TrialLock(("cspace",), "T", 10.0, PANES))
    clock = console.clock
    clock.now = 1.5
    console.start()  # the task shown at 1.5 s of the clock
    clock.now = 4.5  # three seconds of thought
    console.key("right")
    console.key_release("right")
    run_out(console, 30.0)
    assert console.run.over and console.message == "time is up"
    console.export_trial(tmp_path / "t.json", {})
    record = read_path(tmp_path / "t.json")
    assert record.t[0] == 0.0 and record.t[1] == pytest.approx(3.0)  # the rest, then the move
    assert record.metrics["first_move_s"] == pytest.approx(3.0)
    assert record.metrics["duration_s"] == pytest.approx(10.0, abs=0.06)  # the time limit


def test_the_figure_starts_the_clocks_at_its_first_frame():
    clock = SimulatedClock()
    console = Console(OperatorSession(load_scene("open"), clock=clock, resolution=32),
                      trial=TrialLock(("cspace",), "T", 10.0, PANES), clock=clock)
    clock.now = 2.0  # the figure takes its time to come up
    figure = Figure()
    FigureCanvasAgg(figure)
    OperatorFigure(console, figure)
    figure.canvas.draw()
    clock.now = 2.5
    assert console.run.began == 2.0 and console.session.elapsed == pytest.approx(0.5)
    figure.canvas.draw()  # a later frame (a resize, say) does not start them again
    assert console.run.began == 2.0


def protocol_file(tmp_path, **fields):
    data = {"format": "cspace-assist/study@1", "name": "clock", "tasks": ["open"],
            "conditions": ["cspace", "wspace-joint"], "time_limit_s": 2, **fields}
    file = tmp_path / "study.json"
    file.write_text(json.dumps(data))
    return read_protocol(file)


def test_a_trial_without_a_move_is_a_scored_failure(tmp_path):
    protocol = protocol_file(tmp_path)

    def still(trial, seed):  # a participant who never moves: the time runs out
        console = trial_console(protocol.tasks[trial.task], trial_lock(protocol, trial))
        run_out(console, 10.0)
        return console

    run_study(protocol, tmp_path / "out", "P1", run_trial=still)
    rows, problems = read_trials(tmp_path / "out", protocol)
    assert problems == [] and len(rows) == len(trial_plan(protocol, 0)) == 2
    assert all(not r["reached"] and r["first_move_s"] is None for r in rows)
    assert all(r["duration_s"] == pytest.approx(2.0, abs=0.06) for r in rows)
    table = study_report(rows)["table1"]
    assert table["wspace-joint"]["trials"] == 1 and table["wspace-joint"]["success_rate"] == 0


def test_people_and_simulated_participants_move_under_the_protocols_one_step_rule(tmp_path):
    protocol = protocol_file(tmp_path, step=0.03, tip_step=0.025, key_rate=10,
                             time_limit_s=120)
    top = 0.03 * 10
    for trial in trial_plan(protocol, 0):
        lock = trial_lock(protocol, trial)
        person = Console(OperatorSession(protocol.tasks[trial.task]), trial=lock)  # a window's
        model = simulated_trial(protocol, trial, seed=1)
        for console in (person, model):
            session = console.session
            assert (session.step, session.tip_step, session.top_speed, console.key_rate) == (
                0.03, 0.025, pytest.approx(top), 10)
        t, theta = model.session.samples
        assert model.session.reached and len(t) > 10
        assert not np.array_equal(theta[-1], theta[-2])  # the arrival ends it, not a rest
        speeds = np.abs(np.diff(theta, axis=0)).sum(axis=1) / np.diff(t)
        assert speeds.max() <= top * (1 + 1e-9)
        assert speeds.max() > 0.9 * top  # and it does move at the top speed


def test_a_move_in_a_paused_world_is_refused_with_a_message_every_time():
    clock = SimulatedClock()
    console = Console(OperatorSession(load_scene("moving-gate"), clock=clock), clock=clock)
    clock.now = 0.5
    console.key("space")
    count = console.session.sample_count
    for _ in range(2):
        console.key("up")
        console.key_release("up")
        assert "paused" in console.message and console.session.sample_count == count
    console.key("space")
    clock.now = 0.6
    console.key("up")
    t, theta = console.session.samples
    assert len(t) > count and t[-1] > t[-2]  # the world running, the move takes time
