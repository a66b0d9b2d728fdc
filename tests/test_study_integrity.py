"""A study's results are as trustworthy as the bench's: hostile trial files, folders, runs.

Every figure of `study report` is computed again from the recorded samples against the
protocol's own task; a trial that does not match, is copied or fails the check is one warning
line and left out. Runs of a participant are locked, positions assigned atomically, and the
file system's refusals are one line, exit 2.
"""

import json
import multiprocessing
import shutil

import numpy as np
import pytest
import shapely
from typer.testing import CliRunner

from cspace_assist import load_scene, read_path
from cspace_assist.apps.cli import app
from cspace_assist.apps.study import enrol, run_study
from cspace_assist.apps.study_report import read_trials
from cspace_assist.core.arm import joints_from_config
from cspace_assist.core.errors import InputError
from cspace_assist.core.fileio import file_lock
from cspace_assist.core.path_io import path_metrics
from cspace_assist.core.study_io import StudyError, read_protocol, trial_plan
from cspace_assist.core.torus import path_length

PROTOCOL = {"format": "cspace-assist/study@1", "name": "integrity",
            "tasks": ["paper-fig3", "open"], "conditions": ["cspace", "wspace-joint"],
            "practice": 0, "order": "fixed", "time_limit_s": 60}
runner = CliRunner()


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A protocol and a study folder in which P1 and P2 ran it (simulated), made once."""
    root = tmp_path_factory.mktemp("study")
    protocol = root / "study.json"
    protocol.write_text(json.dumps(PROTOCOL))
    checked = read_protocol(protocol)
    for participant in ("P1", "P2"):
        run_study(checked, root / "out", participant, simulated=True)
    return protocol, root / "out"


@pytest.fixture
def study(recorded, tmp_path):
    """A fresh copy of the recorded study to edit: (protocol file, study folder)."""
    protocol, out = recorded
    shutil.copytree(out, tmp_path / "out")
    return protocol, tmp_path / "out"


def report(protocol, out):
    result = runner.invoke(app, ["study", "report", str(out), "--protocol", str(protocol)])
    assert result.exit_code == 0, result.output
    return result


def edit(file, change):
    data = json.loads(file.read_text())
    change(data)
    file.write_text(json.dumps(data))


def cspace_fig3(out, participant="P1"):
    return out / participant / "001-trial-cspace-task1.json"


def test_the_untouched_study_reports_every_trial_with_figures_from_the_samples(study):
    protocol, out = study
    rows, problems = read_trials(out, read_protocol(protocol))
    assert problems == [] and len(rows) == 8
    for row in rows:
        data = json.loads((out / row["participant"] / next(
            t.file for t in trial_plan(read_protocol(protocol), 0 if row["participant"] == "P1"
                                       else 1) if t.number == row["trial"])).read_text())
        theta = np.array([s["theta"] for s in data["samples"]])
        assert row["path_length"] == pytest.approx(path_length(theta))


def straight_through(data):
    """Replace the samples by the straight segment from S to T (through paper-fig3's walls).

    At the protocol's top speed (0.4 rad/s), so that only the collision check can catch it.
    """
    start = np.array(data["samples"][0]["theta"])
    target = [float(v) for v in start + (np.mod(-start + np.pi, 2 * np.pi) - np.pi)]  # T = 0
    start = [float(v) for v in start]
    length = float(np.abs(np.subtract(target, start)).sum())
    data["samples"] = [{"t": 0.0, "theta": start}, {"t": length / 0.4, "theta": target}]
    data["metrics"].update(path_length=length, duration_s=length / 0.4, first_move_s=0.0)


@pytest.mark.parametrize(("change", "why"), [
    (straight_through, "fails the certified collision check"),
    (lambda d: d["metrics"].update(path_length=-5), "metrics.path_length: says -5"),
    (lambda d: d["metrics"].update(valid="no"), "metrics.valid"),
    (lambda d: d["metrics"].update(reached="no"), "metrics.reached"),
    (lambda d: d["metrics"].update(path_length="abc"), "metrics.path_length"),
    (lambda d: d["metrics"].update(path_length=[1]), "metrics.path_length"),
    (lambda d: d["metrics"].update(path_length=None), "metrics.path_length"),
    (lambda d: d["metrics"].pop("valid"), "metrics.valid"),
    (lambda d: d["metrics"].pop("duration_s"), "metrics.duration_s"),
    (lambda d: d["scene"].update(obstacles=[]), "scene: not the protocol's task 'paper-fig3'"),
    (lambda d: d["metrics"].update(task="open"), "metrics.task: not this trial's"),
    (lambda d: d["metrics"].update(trial=3), "metrics.trial: not this trial's"),
    (lambda d: d["metrics"].update(participant="P2"), "metrics.participant"),
    (lambda d: d.update(samples=d["samples"][-1:] * 2), "samples: starts"),
])
def test_an_edited_trial_is_one_warning_and_left_out(study, change, why):
    protocol, out = study
    edit(cspace_fig3(out), change)
    result = report(protocol, out)
    warnings = result.stderr.strip().splitlines()
    assert len(warnings) == 1 and why in warnings[0], warnings
    assert "001-trial-cspace-task1.json" in warnings[0]
    rows, _ = read_trials(out, read_protocol(protocol))
    assert len(rows) == 7 and not any(r["participant"] == "P1" and r["trial"] == 1 for r in rows)


def test_samples_through_an_obstacle_fail_the_certified_check(study):
    protocol, out = study
    file = cspace_fig3(out)
    data = json.loads(file.read_text())
    straight_through(data)
    scene = load_scene("paper-fig3")
    a, b = np.array(data["samples"][0]["theta"]), np.array(data["samples"][1]["theta"])
    # Oracle: shapely finds the arm inside an obstacle somewhere on the straight segment.
    hits = [any(shapely.LineString(joints_from_config(scene.arm, a + s * (b - a))).intersects(o)
                for o in scene.obstacles) for s in np.linspace(0, 1, 400)]
    assert any(hits)
    data["metrics"].update(euclidean_length=float(np.hypot(*(b - a))))
    file.write_text(json.dumps(data))
    warning = report(protocol, out).stderr
    assert "fails the certified collision check" in warning


def test_a_trial_trimmed_short_of_the_target_is_a_failure_not_a_success(study):
    protocol, out = study
    file = cspace_fig3(out)
    data = json.loads(file.read_text())
    data["samples"] = data["samples"][: len(data["samples"]) // 2]
    file.write_text(json.dumps(data))
    rows, problems = read_trials(out, read_protocol(protocol))
    assert len(problems) == 1 and "metrics." in problems[0]  # its metrics no longer agree
    theta = np.array([s["theta"] for s in data["samples"]])
    t = np.array([s["t"] for s in data["samples"]])
    data["metrics"].update(path_metrics(load_scene("paper-fig3"), t, theta), reached=False)
    file.write_text(json.dumps(data))  # consistent now: a trial that ran out of time
    rows, problems = read_trials(out, read_protocol(protocol))
    assert problems == []
    row = next(r for r in rows if r["participant"] == "P1" and r["trial"] == 1)
    assert row["reached"] is False


def test_a_copy_of_a_trial_under_another_number_counts_once(study):
    protocol, out = study
    source = cspace_fig3(out)
    shutil.copy(source, out / "P1" / "002-trial-cspace-task2.json")
    result = report(protocol, out)
    assert "002-trial-cspace-task2.json: metrics.trial: not this trial's" in result.stderr
    # A person's copy with its metrics edited to match is still caught by its samples.
    for p in ("P1", "P2"):
        for f in (out / p).glob("*.json"):
            if f.name != "participant.json":
                edit(f, lambda d: d["metrics"].update(simulated=False))
    copy = out / "P2" / "001-trial-cspace-task1.json"
    shutil.copy(cspace_fig3(out), copy)
    edit(copy,
         lambda d: d["metrics"].update(participant="P2", position=1))
    rows, problems = read_trials(out, read_protocol(protocol))
    assert any("a copy" in p for p in problems)


def test_a_file_not_in_the_plan_and_a_foreign_protocol_are_left_out(study, tmp_path):
    protocol, out = study
    shutil.copy(cspace_fig3(out), out / "P1" / "009-trial-cspace-task1.json")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**PROTOCOL, "name": "another"}))
    assert "not a trial of P1's plan" in report(protocol, out).stderr
    result = runner.invoke(app, ["study", "report", str(out), "--protocol", str(other)])
    assert result.exit_code == 2 and "enrolled in another protocol" in result.stderr


def test_terminal_escapes_from_files_are_printed_inert(study):
    protocol, out = study
    edit(cspace_fig3(out), lambda d: d["metrics"].update(task="\x1b[2Jpaper-fig3",
                                                         condition="\x1b]0;owned\x07"))
    shutil.copytree(out / "P2", out / "P\x1b[2J")
    result = report(protocol, out)
    assert "\x1b" not in result.output and "\x07" not in result.output
    assert "metrics.condition: not this trial's" in result.stderr
    assert "P\\x1b[2J: not a participant's folder" in result.stderr  # shown, escaped


def test_another_protocol_for_an_enrolled_participant_is_refused(study, tmp_path):
    protocol, out = study
    before = (out / "P1" / "participant.json").read_bytes()
    other = tmp_path / "other.json"
    other.write_text(json.dumps({**PROTOCOL, "time_limit_s": 30}))
    result = runner.invoke(app, ["study", "run", str(other), "--participant", "P1",
                                 "--out", str(out), "--simulated"])
    assert result.exit_code == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "enrolled in another protocol" in result.stderr
    assert (out / "P1" / "participant.json").read_bytes() == before


def _enrol_at_once(args):
    protocol, out, participant = args
    return enrol(read_protocol(protocol), out, participant)


def test_participants_started_at_the_same_moment_get_distinct_positions(recorded, tmp_path):
    protocol, _ = recorded
    out = tmp_path / "out"
    with multiprocessing.get_context("fork").Pool(4) as pool:
        positions = pool.map(_enrol_at_once, [(protocol, out, f"P{k}") for k in range(12)])
    assert sorted(positions) == list(range(12))


def test_a_participant_run_twice_at_once_is_refused(study):
    protocol, out = study
    with file_lock(out / "P1" / ".run.lock", wait=False):  # as the first run holds it
        with pytest.raises(InputError, match="being run by another process"):
            run_study(read_protocol(protocol), out, "P1", simulated=True)


def test_a_damaged_trial_file_is_reported_and_run_again_only_when_told(study):
    protocol, out = study
    checked = read_protocol(protocol)
    damaged = out / "P1" / "003-trial-wspace-joint-task1.json"
    damaged.write_text("{half a file")
    with pytest.raises(InputError, match="003-trial-wspace-joint-task1.json.*--redo-damaged"):
        run_study(checked, out, "P1", simulated=True)
    result = runner.invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                 "--out", str(out), "--simulated"])
    assert result.exit_code == 2 and "--redo-damaged" in result.stderr
    assert damaged.read_text() == "{half a file"
    assert run_study(checked, out, "P1", simulated=True, redo_damaged=True) == [damaged]
    assert json.loads(damaged.read_text())["metrics"]["trial"] == 3


@pytest.mark.parametrize("setup", ["out_is_file", "participant_is_file", "json_is_folder",
                                   "proc"])
def test_file_system_conditions_are_one_line_and_exit_2(recorded, tmp_path, setup):
    protocol, _ = recorded
    out = tmp_path / "out"
    if setup == "out_is_file":
        out.write_text("x")
    elif setup == "participant_is_file":
        out.mkdir()
        (out / "P1").write_text("x")
    elif setup == "json_is_folder":
        (out / "P1" / "participant.json").mkdir(parents=True)
    else:
        out = "/proc/self"
    result = runner.invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                 "--out", str(out), "--simulated"])
    assert result.exit_code == 2, result.output
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.output
    if setup != "proc":
        report_result = runner.invoke(app, ["study", "report", str(out), "--protocol",
                                            str(protocol)])
        assert report_result.exit_code == 2 and "Traceback" not in report_result.output
        assert report_result.stderr.strip().splitlines()[-1].startswith("error: ")


def test_a_task_that_is_a_symlink_loop_is_one_line(tmp_path):
    (tmp_path / "loop.json").symlink_to(tmp_path / "loop.json")
    protocol = tmp_path / "study.json"
    protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["loop.json"]}))
    with pytest.raises(StudyError) as caught:
        read_protocol(protocol)
    assert [field for field, _ in caught.value.problems] == ["tasks[0]"]


def test_three_link_tasks_run_under_the_two_link_conditions_too(tmp_path):
    """C-space and W-space control steer three links as well (the slice and the wheel; three
    joints): a protocol may mix two- and three-link tasks, and every trial is checked."""
    protocol = tmp_path / "study.json"
    protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["open", "three-link-demo"]}))
    result = runner.invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                 "--out", str(tmp_path / "out"), "--simulated"])
    assert result.exit_code == 0, result.output
    rows, problems = read_trials(tmp_path / "out", read_protocol(protocol))
    assert problems == [] and len(rows) == 4
    assert {r["task"] for r in rows} == {"open", "three-link-demo"}
    three = [read_path(f) for f in sorted((tmp_path / "out" / "P1").glob("*task2.json"))]
    assert len(three) == 2 and all(r.theta.shape[1] == 3 for r in three)


def _times(change):
    """An edit of a trial's sample times (the metrics left as they were)."""
    def edit_times(data):
        t = np.array([s["t"] for s in data["samples"]])
        for sample, new in zip(data["samples"], change(t), strict=True):
            sample["t"] = float(new)
    return edit_times


def _jump(data):
    last = data["samples"][-1]
    data["samples"].append({"t": last["t"] + 0.05,
                            "theta": [last["theta"][0] + 0.43, last["theta"][1]]})


@pytest.mark.parametrize(("change", "why"), [
    (_times(lambda t: 0 * t), "does not come after"),
    (_times(lambda t: t / 100), "faster than the protocol's top speed of 0.4 rad/s"),
    (_times(lambda t: t * 100 / t[-1]), "past the time limit of 60 s"),
    (_times(lambda t: t + 3.5), "starts at 3.5 s"),
    (_jump, "moves 0.43 rad in 0.05 s"),
    (lambda d: d["metrics"].update(protocol="0" * 16), "not recorded under this protocol"),
])
def test_a_trial_whose_clock_is_edited_is_one_warning_and_left_out(study, change, why):
    protocol, out = study
    edit(cspace_fig3(out), change)
    warnings = report(protocol, out).stderr.strip().splitlines()
    assert len(warnings) == 1 and why in warnings[0], warnings
    rows, _ = read_trials(out, read_protocol(protocol))
    assert len(rows) == 7


@pytest.mark.parametrize("disguise", [
    lambda d: d["metrics"].update(simulated=True),
    _times(lambda t: t + np.r_[np.zeros(len(t) - 1), 1e-9]),
])
def test_a_copy_of_a_persons_trial_is_caught_however_disguised(study, disguise):
    protocol, out = study
    edit(cspace_fig3(out), lambda d: d["metrics"].update(simulated=False))  # a person's
    copy = out / "P2" / "001-trial-cspace-task1.json"
    shutil.copy(cspace_fig3(out), copy)
    edit(copy, lambda d: d["metrics"].update(participant="P2", position=1))
    edit(copy, disguise)
    rows, problems = read_trials(out, read_protocol(protocol))
    assert len(problems) == 1 and "a copy" in problems[0] and "P2" in problems[0]
    assert len(rows) == 7


def test_the_learning_curve_keeps_each_trials_place_when_one_fails(study):
    """52.17, 23.41 were trials 2 and 3, shown as trials 1 and 2 once trial 1 failed."""
    from cspace_assist.apps.study_report import study_report
    from cspace_assist.apps.tables import study_tables

    protocol, out = study
    rows, _ = read_trials(out, read_protocol(protocol))
    first = min(r["trial"] for r in rows if r["condition"] == "cspace")
    for r in rows:
        if r["condition"] == "cspace" and r["trial"] == first:
            r["reached"] = False  # the first scored cspace trial of each participant failed
    report_ = study_report(rows)
    curve = report_["learning"]["cspace"]
    assert list(curve) == [1, 2] and curve[1] != curve[1] and curve[2] == curve[2]  # NaN, a value
    table = study_tables(report_)[-1]
    cells = [str(c) for col in table.columns for c in col._cells]
    assert any(c.startswith("-, ") for c in cells), cells
