"""The study runner: protocols, simulated participants, resuming (through the CLI and the API)."""

import json

import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy.stats import wilcoxon
from typer.testing import CliRunner

from cspace_assist import load_scene, read_path
from cspace_assist.apps.cli import app
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.apps.study import run_study, simulated_trial
from cspace_assist.apps.study_report import paired_test, read_trials, study_report
from cspace_assist.core.scene_io import write_scene
from cspace_assist.core.study_io import StudyError, read_protocol, trial_plan
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.session import OperatorSession

PROTOCOL = {"format": "cspace-assist/study@1", "name": "two by two",
            "tasks": ["paper-fig3", "scenes/open.json"], "conditions": ["wspace", "cspace"],
            "practice": 1, "order": "latin-square", "time_limit_s": 60}


@pytest.fixture
def protocol(tmp_path):
    (tmp_path / "scenes").mkdir()
    write_scene(load_scene("open"), tmp_path / "scenes" / "open.json")
    file = tmp_path / "study.json"
    file.write_text(json.dumps(PROTOCOL))
    return file


def test_four_simulated_participants_run_the_protocol_end_to_end(protocol, tmp_path):
    out = tmp_path / "out"
    for participant in ("P1", "P2", "P3", "P4"):
        result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant",
                                          participant, "--out", str(out), "--simulated"])
        assert result.exit_code == 0, result.stderr
    orders = []
    for position, participant in enumerate(("P1", "P2", "P3", "P4")):
        files = sorted(p for p in (out / participant).iterdir() if p.name[0].isdigit())
        assert len(files) == 6  # per condition: one practice trial and two scored
        records = [read_path(f) for f in files]
        assert [r.metrics["trial"] for r in records] == list(range(1, 7))
        assert [r.metrics["practice"] for r in records] == [True, False, False] * 2
        assert all(r.metrics["simulated"] and r.metrics["participant"] == participant
                   and r.metrics["position"] == position and r.metrics["valid"]
                   for r in records)
        assert {r.metrics["task"] for r in records} == {"paper-fig3", "scenes/open.json"}
        orders.append(records[0].metrics["condition"])
        cspace = [r for r in records if r.metrics["condition"] == "cspace"]
        assert all(r.control_mode == "cspace" and r.metrics["reached"] for r in cspace)
    assert orders == ["wspace", "cspace", "wspace", "cspace"]  # the latin square


def test_an_interrupted_run_resumes_at_the_first_unfinished_trial(protocol, tmp_path):
    checked = read_protocol(protocol)
    out = tmp_path / "out"
    ran = []

    def crashing(trial, seed):
        if len(ran) == 3:
            raise KeyboardInterrupt  # the window closed, the machine went down
        ran.append(trial.number)
        return simulated_trial(checked, trial, seed)

    with pytest.raises(KeyboardInterrupt):
        run_study(checked, out, "P1", run_trial=crashing)
    kept = {p.name: p.read_bytes() for p in (out / "P1").iterdir()}
    assert len([n for n in kept if n[0].isdigit()]) == 3
    again = run_study(checked, out, "P1", simulated=True)
    assert [p.name for p in again] == [t.file for t in trial_plan(checked, 0)][3:]
    assert all((out / "P1" / n).read_bytes() == b for n, b in kept.items()
               if n[0].isdigit())  # what was recorded stays as it was
    assert run_study(checked, out, "P1", simulated=True) == []  # finished: nothing added


@pytest.mark.parametrize(("change", "fields"), [
    ({"format": "study"}, ["format"]),
    ({"conditions": ["cspace", "cspace"], "practice": -1}, ["conditions", "practice"]),
    ({"tasks": ["../outside.json", "nowhere"], "time_limit_s": 0},
     ["tasks[0]", "tasks[1]", "time_limit_s"]),
    ({"order": "random", "extra": 1}, ["extra", "order"]),
])
def test_bad_protocols_get_one_line_per_problem(protocol, change, fields):
    protocol.write_text(json.dumps({**PROTOCOL, **change}))
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(protocol.parent / "o"), "--simulated"])
    assert result.exit_code == 2
    lines = [line.removeprefix("error: ") for line in result.stderr.strip().splitlines()]
    assert all(line.startswith(f"{protocol}: ") for line in lines), lines
    assert sorted(line.split(": ")[1] for line in lines) == sorted(fields), lines
    assert not (protocol.parent / "o").exists()


def test_a_task_file_outside_the_protocols_folder_is_refused(tmp_path):
    write_scene(load_scene("open"), tmp_path / "open.json")
    inner = tmp_path / "study"
    inner.mkdir()
    (inner / "study.json").write_text(json.dumps({**PROTOCOL, "tasks": [str(tmp_path /
                                                                            "open.json")]}))
    with pytest.raises(StudyError, match="must lie in the protocol's folder"):
        read_protocol(inner / "study.json")


def test_without_a_display_study_run_points_to_the_dry_run(protocol, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and "--simulated" in result.stderr


def test_a_trial_in_the_figure_is_locked_to_its_mode_and_ends_on_time():
    session = OperatorSession(load_scene("paper-fig3"), mode="cspace")
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(session, trial=TrialLock(("cspace",), "Trial 1 of 1", 30.0)),
                        figure)
    figure.canvas.draw()
    now = [0.0]
    ui.console.clock = ui.console.run.clock = lambda: now[0]
    ui.console.run.began = 0.0
    assert figure._suptitle.get_text() == "Trial 1 of 1"
    KeyEvent("key_press_event", figure.canvas, "j")._process()  # another mode: refused
    assert session.mode == "cspace" and "this trial allows cspace mode only" in ui.status.get_text()
    KeyEvent("key_press_event", figure.canvas, "n")._process()  # a new scene: refused
    assert session.scene.name == "paper-fig3" and "not during a trial" in ui.status.get_text()
    start = session.config
    KeyEvent("key_press_event", figure.canvas, "left")._process()  # steering is the trial
    assert session.config[0] < start[0]
    elbow = session.scene.arm.l1 * np.array([np.cos(start[0]), np.sin(start[0])])
    x, y = ui.ax_w.transData.transform(elbow)
    MouseEvent("button_press_event", figure.canvas, x, y, button=1)._process()
    assert session.mode == "cspace"  # W-space is refused in a C-space trial
    now[0] = 29.0
    ui.inputs.tick()
    assert not ui.console.run.over and "1 s left" in ui.status.get_text()
    now[0] = 30.5
    ui.inputs.tick()
    assert ui.console.run.over and "time is up" in ui.status.get_text()
    moved = session.sample_count
    KeyEvent("key_press_event", figure.canvas, "left")._process()
    assert session.sample_count == moved  # over: nothing moves


def test_the_report_prints_both_tables_and_the_paired_test(protocol, tmp_path):
    out = tmp_path / "out"
    checked = read_protocol(protocol)
    for participant in ("P1", "P2", "P3"):
        run_study(checked, out, participant, simulated=True)
    result = CliRunner().invoke(app, ["study", "report", str(out), "--protocol", str(protocol),
                                      "--out", str(tmp_path / "report")])
    assert result.exit_code == 0, result.stderr
    text = " ".join(result.stdout.split())
    for title in ("The paper's Table 1", "Trials (the paper's Table 2)", "Paired differences",
                  "Learning curve", "wspace - cspace"):
        assert title in text, title
    assert {p.name for p in (tmp_path / "report").iterdir()} >= {"table1.csv", "trials.csv",
                                                                  "report.png"}
    # The figures, against their definitions recomputed from the trial files.
    rows, problems = read_trials(out, checked)
    assert not problems and len(rows) == 18
    report = study_report(rows)
    good = [r for r in rows if not r["practice"] and r["condition"] == "cspace"
            and r["reached"] and r["valid"]]
    lengths = np.array([r["path_length"] for r in good])
    table = report["table1"]["cspace"]["path_length"]
    assert table["mean"] == pytest.approx(lengths.mean())
    assert table["std"] == pytest.approx(lengths.std(ddof=1))
    assert all(r["ratio_to_lower_bound"] >= 1 for r in report["trials"]
               if r["ratio_to_lower_bound"] == r["ratio_to_lower_bound"])


def test_the_paired_test_is_scipys_wilcoxon_with_the_rank_biserial_effect():
    differences = [3.0, -1.0, 2.0, 5.0, 4.0, -0.5]
    test = paired_test(differences)
    assert test["p"] == pytest.approx(wilcoxon(differences).pvalue)
    # Ranks of |d|: 0.5 -> 1, 1 -> 2, 2 -> 3, 3 -> 4, 4 -> 5, 5 -> 6; negatives 1 + 2 = 3.
    assert test["effect"] == pytest.approx((18 - 3) / 21)
    assert paired_test([1.0])["p"] != paired_test([1.0])["p"]  # too few pairs: NaN


def test_a_trial_file_that_is_not_one_is_a_warning_and_the_rest_reports(protocol, tmp_path):
    out = tmp_path / "out"
    run_study(read_protocol(protocol), out, "P1", simulated=True)
    broken = out / "P1" / "002-trial-wspace-task1.json"
    data = json.loads(broken.read_text())
    data["metrics"]["trial"] = "two"
    broken.write_text(json.dumps(data))
    (out / "P1" / "003-trial-wspace-task2.json").write_text("{not json")
    result = CliRunner().invoke(app, ["study", "report", str(out), "--protocol", str(protocol)])
    assert result.exit_code == 0, result.stderr
    warnings = result.stderr.strip().splitlines()
    assert len(warnings) == 2 and all(w.startswith("warning: ") for w in warnings)
    assert "002-trial-wspace-task1.json: metrics.trial: not this trial's" in result.stderr
    assert "The paper's Table 1" in result.stdout


def test_a_study_of_dynamic_tasks_runs_simulated_participants_certified_in_time(tmp_path):
    protocol = tmp_path / "dynamic.json"
    protocol.write_text(json.dumps({**PROTOCOL, "name": "dynamic",
                                    "tasks": ["moving-gate", "sweeper"], "practice": 0,
                                    "time_limit_s": 40}))
    out = tmp_path / "out"
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(out), "--simulated"])
    assert result.exit_code == 0, result.stderr
    records = [read_path(f) for f in sorted((out / "P1").iterdir()) if f.name[0].isdigit()]
    assert {r.metrics["task"] for r in records} == {"moving-gate", "sweeper"}
    for record in records:
        assert record.scene.moving and record.metrics["valid"]  # certified in space and time
        assert "struck" in record.metrics
        if record.metrics["struck"] is not None:
            assert not record.metrics["reached"]
    rows, problems = read_trials(out, read_protocol(protocol))
    assert problems == [] and len(rows) == len(records)
    report = study_report(rows)
    assert set(report["conditions"]) == {"wspace", "cspace"}


def test_a_dynamic_task_with_no_arrival_within_the_trial_is_refused_before_any_trial(tmp_path):
    from cspace_assist.core.motion import Keyframe, Motion

    gate = load_scene("moving-gate")
    shut = Motion.of(gate.obstacles[0], 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                                            Keyframe(1.0, (0.0, 0.0), 0.0)], "hold")
    write_scene(gate.replace(name="shut", motions=(shut,)), tmp_path / "shut.json")
    protocol = tmp_path / "shut-study.json"
    protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["shut.json"], "practice": 0}))
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(tmp_path / "out"), "--simulated"])
    assert result.exit_code == 2
    assert "'shut.json' cannot be completed: no certified arrival within the trial's 60 s" in (
        result.stderr)
    assert not (tmp_path / "out" / "P1").exists()


def test_a_dynamic_tasks_arrival_is_checked_at_the_protocols_top_speed(tmp_path):
    """The trials move at step * key_rate; the check had taken the default 0.4 rad/s."""
    from cspace_assist.apps.study import completion_problems
    from cspace_assist.core.study_io import read_protocol

    protocol = tmp_path / "slow.json"
    protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["moving-gate"], "practice": 0,
                                    "conditions": ["cspace"], "key_rate": 1}))
    problems = completion_problems(read_protocol(protocol))
    assert len(problems) == 1 and "at the arm's top speed of 0.02 rad/s" in problems[0][1]
    protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["moving-gate"], "practice": 0,
                                    "conditions": ["cspace"]}))
    assert completion_problems(read_protocol(protocol)) == []


def test_a_three_link_moving_task_of_a_long_trial_is_checked_on_a_coarser_map(tmp_path):
    """At 200 s the check's layers at 128^3 cells would exceed their budget: it had ended in the
    planner's error, naming no protocol field; a coarser map checks it, or the line says why."""
    from cspace_assist.apps.study import completion_problems
    from cspace_assist.core.motion import Keyframe, Motion
    from planners.time_optimum import MAX_LAYER_BYTES, layer_bytes

    scene = load_scene("three-link-demo")
    drift = Motion.of(scene.obstacles[0], 0, [Keyframe(0.0, (0.0, 0.0), 0.0),
                                              Keyframe(10.0, (0.05, 0.0), 0.0)], "bounce")
    write_scene(scene.replace(name="three-moving", motions=(drift,)), tmp_path / "three.json")
    assert layer_bytes(3, 128, 200.0, 0.4) > MAX_LAYER_BYTES
    protocol = tmp_path / "study.json"
    for limit, problems in ((200, 0), (3600, 0)):
        protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["three.json"], "practice": 0,
                                        "conditions": ["cspace-slice"], "time_limit_s": limit}))
        assert len(completion_problems(read_protocol(protocol))) == problems, limit
    four = load_scene("four-link-demo")
    drift = Motion.of(four.obstacles[0], 0, drift.keyframes, "bounce")
    write_scene(four.replace(name="four-moving", motions=(drift,)), tmp_path / "four.json")
    protocol.write_text(json.dumps({**PROTOCOL, "tasks": ["four.json"], "practice": 0,
                                    "conditions": ["cspace-slice"], "time_limit_s": 3600,
                                    "step": 0.2, "key_rate": 60}))  # 12 rad/s for an hour
    (problem,) = completion_problems(read_protocol(protocol))
    assert problem[0] == "tasks[0]" and "time_limit_s of 3600 s is too long to check" in problem[1]


def test_a_six_link_task_is_refused_naming_the_file_and_the_field(tmp_path):
    """Its error had been the map's, naming neither the protocol nor the task."""
    six = {"format": "cspace-assist/scene@2", "name": "six",
           "arm": {"links": [0.4, 0.3, 0.3, 0.2, 0.2, 0.2], "link_radius": 0.0},
           "obstacles": [], "start": {"theta": [0.0] * 6},
           "target": {"theta": [1.0, 0.2, 0.0, 0.0, 0.0, 0.0]}}
    (tmp_path / "six.json").write_text(json.dumps(six))
    protocol = tmp_path / "study.json"
    protocol.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "six",
                                    "tasks": ["six.json"], "conditions": ["cspace"]}))
    result = CliRunner().invoke(app, ["study", "run", str(protocol), "--participant", "P1",
                                      "--out", str(tmp_path / "out"), "--simulated"])
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2 and len(lines) == 1, lines
    assert f"{protocol}: tasks[0]: 'six.json' has a 6-link arm" in lines[0]
    assert not (tmp_path / "out").exists()
