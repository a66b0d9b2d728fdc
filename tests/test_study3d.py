"""Studies of 3-D tasks (a URDF arm among 3-D obstacles): protocols, locked trials, the report.

The conditions of a 3-D task are Cartesian jogging (``wspace``) and C-space control
(``cspace``; for three steered joints ``cspace-slice`` and ``cspace-overview``). Its trials run
under the protocol's step rule on `Console3D`, people's and simulated participants' alike; the
report reads their 3-D path files and recomputes every figure against the protocol's tasks.
"""

import json
import shutil

import matplotlib
import numpy as np
import pytest
from typer.testing import CliRunner

from cspace_assist.apps.cli import app
from cspace_assist.apps.study import simulated_trial, trial_lock, window_trial
from cspace_assist.apps.study_report import clock_problem, read_trials
from cspace_assist.apps.web_study import check_web_tasks
from cspace_assist.core.collision3d import Collider
from cspace_assist.core.cspace_map3d import is_reached3d
from cspace_assist.core.path_io3d import read_path3d
from cspace_assist.core.scene3d import read_scene3d
from cspace_assist.core.study_io import StudyError, protocol_key, read_protocol, trial_plan
from cspace_assist.operators.console3d import Console3D
from cspace_assist.operators.hand import SimulatedClock
from cspace_assist.operators.session3d import Session3D
from cspace_assist.operators.trial import TrialLock

ARM = ('<robot name="two"><link name="base"/>'
       '<link name="upper"><collision><origin xyz="0.25 0 0" rpy="0 1.5708 0"/><geometry>'
       '<capsule radius="0.04" length="0.5"/></geometry></collision></link>'
       '<link name="fore"><collision><origin xyz="0.2 0 0" rpy="0 1.5708 0"/><geometry>'
       '<capsule radius="0.03" length="0.4"/></geometry></collision></link>'
       '<joint name="pan" type="continuous"><parent link="base"/><child link="upper"/>'
       '<origin xyz="0 0 0.2"/><axis xyz="0 0 1"/></joint>'
       '<joint name="bend" type="revolute"><parent link="upper"/><child link="fore"/>'
       '<origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>'
       '<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint></robot>')
TASK = {"format": "cspace-assist/scene@3", "name": "unseen",
        "arm": {"urdf": "arm.urdf", "joints": ["pan", "bend"]},
        "obstacles": [{"name": "post", "box": {"size": [0.1, 0.1, 0.6]},
                       "pose": {"xyz": [0.0, 0.6, 0.2]}}],
        "start": {"theta": [0.0, 0.0]}, "target": {"theta": [2.2, 1.0]}}
PROTOCOL = {"format": "cspace-assist/study@1", "name": "3-D pilot",
            "tasks": ["ur5-shelf", "scenes/unseen.json"], "conditions": ["wspace", "cspace"],
            "time_limit_s": 30}


def _protocol(folder, **changes):
    (folder / "scenes").mkdir(exist_ok=True)
    (folder / "scenes" / "arm.urdf").write_text(ARM)
    (folder / "scenes" / "unseen.json").write_text(json.dumps(TASK))
    file = folder / "study.json"
    file.write_text(json.dumps({**PROTOCOL, **changes}))
    return file


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    """A 3-D protocol run by one simulated participant: (protocol file, study folder)."""
    folder = tmp_path_factory.mktemp("study3d")
    protocol, out = _protocol(folder), folder / "out"
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(out), "--simulated"])
    assert result.exit_code == 0, result.output
    return protocol, out


def test_simulated_participants_run_3d_trials_and_the_report_recomputes_each(ran):
    protocol_file, out = ran
    protocol = read_protocol(protocol_file)
    rows, problems = read_trials(out, protocol)
    assert problems == [] and len(rows) == 4
    for trial in trial_plan(protocol, 0):
        task = protocol.tasks[trial.task]
        record = read_path3d(out / "P1" / trial.file)
        assert record.is_of(task) and record.joints == task.steered
        # Computed here from the samples, beside the report's figures.
        row = next(r for r in rows if r["trial"] == trial.number)
        assert row["reached"] == is_reached3d(task, record.theta[-1])
        assert row["path_length"] == pytest.approx(np.abs(np.diff(record.theta, axis=0)).sum())
        assert Collider(task).path_is_free(record.theta)
        # The protocol's step rule: no motion faster than step * key_rate.
        steps = np.abs(np.diff(record.theta, axis=0)).sum(axis=1)
        assert (steps <= protocol.top_speed * np.diff(record.t) * (1 + 1e-9) + 1e-12).all()
        assert clock_problem(protocol, record.t, record.theta) is None
        assert record.metrics["modes_used"] == (["tool"] if trial.condition == "wspace"
                                                else ["cspace"])
    assert any(r["reached"] and r["condition"] == "cspace" for r in rows)
    printed = CliRunner().invoke(app, ["study", "report", str(out), "--protocol",
                                       str(protocol_file)])
    assert printed.exit_code == 0 and "wspace - cspace" in printed.output


def test_edited_3d_trial_files_are_left_out_one_line_each(ran, tmp_path):
    protocol_file, out = ran
    protocol = read_protocol(protocol_file)
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    plan = trial_plan(protocol, 0)
    files = [copy / "P1" / t.file for t in plan]
    edits = [json.loads(f.read_text()) for f in files]
    edits[0]["metrics"]["path_length"] *= 0.5  # a shorter path than its samples give
    edits[1]["scene"]["obstacles"][0]["pose"]["xyz"][0] += 0.1  # another scene
    for sample in edits[2]["samples"][1:]:
        sample["t"] /= 10  # ten times the top speed
    edits[3]["metrics"]["protocol"] = "0" * 16
    for file, data in zip(files, edits, strict=True):
        file.write_text(json.dumps(data))
    rows, problems = read_trials(copy, protocol)
    assert rows == [] and len(problems) == 4
    said = dict(zip((f.name for f in files), problems, strict=True))
    assert "metrics.path_length" in said[plan[0].file] and "edited" in said[plan[0].file]
    assert "scene: not the protocol's task" in said[plan[1].file]
    assert "faster than the protocol's top speed" in said[plan[2].file]
    assert "metrics.protocol" in said[plan[3].file]


def test_a_3d_trial_shows_only_its_conditions_panes_and_steers_only_its_control(tmp_path):
    protocol = read_protocol(_protocol(tmp_path, tasks=["elbow3-cage"],
                                       conditions=["wspace", "cspace-slice",
                                                   "cspace-overview"]))
    consoles = {}
    for trial in trial_plan(protocol, 0):
        clock = SimulatedClock()
        console = Console3D(Session3D(protocol.tasks[0], clock=clock),
                            trial=trial_lock(protocol, trial), clock=clock)
        console.start()
        consoles[trial.condition] = (console, clock)
    jog, _ = consoles["wspace"]
    view = jog.view()
    assert view.cells is None and view.point is None and view.overview is None
    jog.press("cspace", np.array([1.0, 1.0]))
    jog.scroll("cspace", 3)
    assert jog.session.sample_count == 1  # no C-space control where none is shown
    jog.key("pageup")
    assert jog.session.sample_count > 1
    for condition, overview in (("cspace-slice", False), ("cspace-overview", True)):
        console, clock = consoles[condition]
        view = console.view()
        assert view.cells is not None and (view.overview is not None) == overview
        console.key("pageup")
        assert console.session.sample_count == 1  # no jogging in a C-space condition
        console.press("cspace", view.point + 0.3)
        clock.now += 0.05
        console.tick()
        assert console.session.sample_count > 1


def test_a_3d_trial_ends_on_time_and_space_goes_on():
    clock = SimulatedClock()
    lock = TrialLock(("cspace",), "Trial 1 of 1: steer", 1.0, ("wspace", "cspace"))
    console = Console3D(Session3D(read_scene3d("ur5-shelf"), clock=clock), trial=lock,
                        clock=clock)
    console.start()
    clock.now = 0.5
    assert not console.tick() and "left" in " ".join(console.view().status)
    clock.now = 1.0
    assert console.tick() and console.message == "time is up"
    assert console.session.samples[0][-1] == pytest.approx(1.0)  # at rest to the end
    console.press("cspace", console.view().point + 0.3)
    clock.now = 1.1
    console.tick()
    assert console.session.sample_count == 2 and "TIME IS UP" in console.view().instruction
    console.key("space")
    assert console.closed


def test_a_persons_window_trial_and_a_simulated_one_share_one_step_rule(tmp_path, monkeypatch):
    protocol = read_protocol(_protocol(tmp_path, step=0.03, tip_step=0.015, key_rate=15))
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.setattr(plt, "show", lambda *a, **k: None)  # the person closes at once
    for trial in trial_plan(protocol, 0):
        lock = trial_lock(protocol, trial)
        person, simulated = window_trial(protocol, trial, 0), simulated_trial(protocol, trial, 0)
        for console in (person, simulated):
            session = console.session
            assert (session.step, session.tool_step, session.top_speed) == (
                0.03, 0.015, pytest.approx(0.45))
            assert console.panes == lock.panes and console.modes == lock.modes
        labels = {ax.get_label() for ax in plt.gcf().axes}
        assert ("cspace" in labels) == (trial.condition == "cspace")
        plt.close("all")


def test_a_protocol_refuses_what_a_3d_task_cannot_do_one_line_each(tmp_path):
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "arm.urdf").write_text(ARM)
    (tmp_path / "scenes" / "point.json").write_text(json.dumps(
        {**TASK, "target": {"xyz": [0.5, 0.5, 0.2]}}))
    protocol = _protocol(tmp_path, tasks=["ur5-shelf", "scenes/point.json"],
                         conditions=["wspace-tip", "cspace-slice"])
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(tmp_path / "out"), "--simulated"])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.startswith("error:")]
    assert len(lines) == 5, result.output
    assert sum("condition wspace-tip is a planar arm's" in line for line in lines) == 2
    assert sum("steers two joints; condition cspace-slice" in line for line in lines) == 2
    assert any("tasks[1]" in line and "tool point" in line for line in lines)
    assert not (tmp_path / "out").exists()  # nothing written


def test_a_served_study_refuses_3d_tasks_in_one_line(tmp_path):
    protocol = read_protocol(_protocol(tmp_path))
    with pytest.raises(StudyError) as caught:
        check_web_tasks(protocol)
    assert [field for field, _ in caught.value.problems] == ["tasks[0]", "tasks[1]"]


def test_a_3d_tasks_key_follows_its_urdf_not_only_its_document(tmp_path):
    before = protocol_key(read_protocol(_protocol(tmp_path)))
    (tmp_path / "scenes" / "arm.urdf").write_text(ARM.replace('radius="0.03"',
                                                              'radius="0.035"'))
    after = protocol_key(read_protocol(tmp_path / "study.json"))
    assert before != after  # a trial of the old arm is not a trial of this protocol
