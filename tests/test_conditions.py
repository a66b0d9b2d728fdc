"""Study conditions that match the paper: what each shows, what each allows, what can be done."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from typer.testing import CliRunner

from cspace_assist import load_scene, read_path
from cspace_assist.apps.cli import app
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.apps.study import completion_problems, run_study
from cspace_assist.core.scene import Pose
from cspace_assist.core.scene_io import builtin_scene_names, write_scene
from cspace_assist.core.study_io import CONDITION_MODES, StudyError, read_protocol
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.reachability import completion_problem, tip_band
from cspace_assist.operators.session import OperatorSession
from cspace_assist.operators.simulated_wspace import wspace_operator
from cspace_assist.operators.view import MESSAGE_HOLD_S

README = Path(__file__).resolve().parents[1] / "README.md"
runner = CliRunner()


def trial_figure(scene, modes, panes):
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(scene, mode=modes[0], resolution=64),
                                trial=TrialLock(modes, "Trial 1 of 1", 30.0, panes)), figure)
    figure.canvas.draw()
    return ui


def drawn_in(ui, ax):
    """The artists a full draw of the figure draws inside ``ax`` (none if it is hidden)."""
    return [a for a in (ax, *ax.get_children()) if a.get_visible()] if ax.get_visible() else []


def test_a_wspace_trial_draws_no_cspace_and_a_cspace_trial_draws_both():
    scene = load_scene("paper-fig3")
    wspace = trial_figure(scene, CONDITION_MODES["wspace"], ("wspace",))
    assert drawn_in(wspace, wspace.ax_c) == []
    assert not wspace.c_point.get_visible() and not wspace.c_trace.get_visible()
    assert drawn_in(wspace, wspace.ax_w)
    # W-space takes the window (it had used its left 40 percent), and the hidden pane is never
    # the axes under the pointer (no toolbar readout either).
    assert wspace.ax_w.get_window_extent().width > 0.6 * wspace.figure.bbox.width
    h, w = wspace.figure.bbox.height, wspace.figure.bbox.width
    assert all(wspace.figure.canvas.inaxes((x, y)) is not wspace.ax_c
               for x in np.linspace(0, w, 25) for y in np.linspace(0, h, 25))
    cspace = trial_figure(scene, CONDITION_MODES["cspace"], ("wspace", "cspace"))
    assert drawn_in(cspace, cspace.ax_c) and drawn_in(cspace, cspace.ax_w)


def test_the_wspace_condition_allows_joint_and_tip_modes_and_no_other():
    ui = trial_figure(load_scene("paper-fig3"), ("joint", "tip"), ("wspace",))
    KeyEvent("key_press_event", ui.figure.canvas, "t")._process()
    assert ui.console.session.mode == "tip"
    KeyEvent("key_press_event", ui.figure.canvas, "c")._process()
    assert (ui.console.session.mode == "tip"
            and "allows joint and tip modes only" in ui.console.message)


def test_a_refusal_stays_beside_the_countdown():
    ui = trial_figure(load_scene("paper-fig3"), ("cspace",), ("wspace", "cspace"))
    now = [0.0]
    ui.console.clock = ui.console.run.clock = lambda: now[0]
    ui.console.run.began = 0.0
    KeyEvent("key_press_event", ui.figure.canvas, "j")._process()
    refusal = ui.console.message
    assert "allows cspace mode only" in refusal
    now[0] = 1.0
    ui.inputs.tick()  # the countdown: its own field, the refusal stays
    ui.console.say("")  # an accepted move within the hold time does not wipe it
    ui.draw()
    text = ui.status.get_text()
    assert refusal in text and "29 s left" in text
    ui.console.line._said_at -= MESSAGE_HOLD_S  # the hold is over: the next move clears it
    ui.console.say("")
    ui.draw()
    assert refusal not in ui.status.get_text()


def readme_protocol():
    text = README.read_text(encoding="utf-8")
    block = re.search(r"```json\n(\{\"format\": \"cspace-assist/study@1\".*?)```", text, re.S)
    return json.loads(block.group(1))


def test_the_readme_protocol_and_every_built_in_task_pass_the_completability_check(tmp_path):
    file = tmp_path / "study.json"
    file.write_text(json.dumps(readme_protocol()))
    assert completion_problems(read_protocol(file)) == []
    for name in builtin_scene_names():
        scene = load_scene(name)
        if scene.arm.dof != 2 or name == "no-path" or scene.moving:
            continue
        for condition in ("wspace", "wspace-joint", "cspace"):
            assert completion_problem(scene, CONDITION_MODES[condition]) is None, (name,
                                                                                  condition)


def test_an_unreachable_condition_is_refused_before_any_trial_one_line_each(tmp_path):
    file = tmp_path / "study.json"
    file.write_text(json.dumps({**readme_protocol(), "conditions": ["wspace-tip", "cspace"]}))
    result = runner.invoke(app, ["study", "run", str(file), "--participant", "P1", "--out",
                                 str(tmp_path / "out"), "--simulated"])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    # paper-fig3 needs a straight arm, narrow-passage the other elbow; cluttered can be done.
    assert len(lines) == 2 and all("condition wspace-tip" in line for line in lines)
    assert "straighter" in lines[0] and "other elbow" in lines[1]
    assert not (tmp_path / "out").exists()
    with pytest.raises(StudyError):
        run_study(read_protocol(file), tmp_path / "out", "P1", simulated=True)


def test_tip_control_completes_what_the_check_says_and_keeps_its_elbow_band():
    # Oracle: the simulated operator with tip mode only, which never leaves the elbow band.
    cluttered = load_scene("cluttered")
    assert completion_problem(cluttered, ("tip",)) is None
    session = wspace_operator(cluttered, 0, modes=("tip",)).session
    assert session.reached
    low, high = tip_band(cluttered, "up")
    theta2 = np.mod(session.samples[1][:, 1], 2 * np.pi)
    assert np.all((theta2 >= low - 1e-9) & (theta2 <= high + 1e-9))
    # The same target given with the other elbow's angles cannot be reached in tip mode.
    t = np.array(cluttered.target.config)
    other = cluttered.replace(target=Pose((float(t[0] + t[1]), float(-t[1]))))
    assert "other elbow" in completion_problem(other, ("tip",))


def test_simulated_participants_use_their_conditions_modes_only(tmp_path):
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    write_scene(load_scene("cluttered"), scenes / "c.json")
    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "modes",
                                "tasks": ["scenes/c.json"],
                                "conditions": ["wspace-tip", "wspace-joint", "wspace"],
                                "time_limit_s": 60}))
    written = run_study(read_protocol(file), tmp_path / "out", "P1", simulated=True)
    for path in written:
        record = read_path(path)
        condition = record.metrics["condition"]
        assert set(record.metrics["modes_used"]) <= set(CONDITION_MODES[condition]), path
    tip = read_path(next(p for p in written if "wspace-tip" in p.name))
    assert tip.metrics["modes_used"] == ["tip"] and tip.control_mode == "tip"


def test_a_protocol_names_a_conditions_panes_otherwise_and_is_checked(tmp_path):
    file = tmp_path / "study.json"
    base = readme_protocol()
    file.write_text(json.dumps({**base, "show": {"wspace": ["wspace", "cspace"]}}))
    assert read_protocol(file).panes["wspace"] == ("wspace", "cspace")
    for show, field in (({"cspace": ["wspace"]}, "show.cspace"),
                        ({"wspace-tip": ["wspace"]}, "show.wspace-tip"),
                        ({"wspace": ["maze"]}, "show.wspace"), ([], "show")):
        file.write_text(json.dumps({**base, "show": show}))
        with pytest.raises(StudyError) as caught:
            read_protocol(file)
        assert [f for f, _ in caught.value.problems] == [field]


# -- three links: the slice alone, the slice and the overview -------------------------------


def three_link_protocol(tmp_path, **changes):
    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "slices",
                                "tasks": ["three-link-demo", "three-link-maze"],
                                "conditions": ["cspace-slice", "cspace-overview"],
                                "time_limit_s": 120, **changes}))
    return file


def test_the_slice_conditions_need_an_arm_of_three_links_one_line_each(tmp_path):
    file = three_link_protocol(tmp_path, tasks=["paper-fig3", "three-link-demo"])
    problems = completion_problems(read_protocol(file))
    assert problems[:2] == [
        ("tasks[0]", f"'paper-fig3' has a two-link arm; condition {c} needs three or more "
                     "links (its C-space is shown as a slice)")
        for c in ("cspace-slice", "cspace-overview")]
    result = runner.invoke(app, ["study", "run", str(file), "--participant", "P1", "--out",
                                 str(tmp_path / "out"), "--simulated"])
    assert result.exit_code == 2 and not (tmp_path / "out").exists()
    assert len(result.stderr.strip().splitlines()) == len(problems)


def test_a_protocols_problems_are_said_all_at_once(tmp_path):
    """The slice conditions' lines came first, and the wspace-tip ones only once they were
    mended."""
    file = tmp_path / "study.json"
    file.write_text(json.dumps({"format": "cspace-assist/study@1", "name": "at once",
                                "tasks": ["paper-fig3", "open"],
                                "conditions": ["cspace-slice", "wspace-tip"]}))
    result = runner.invoke(app, ["study", "run", str(file), "--participant", "P1", "--out",
                                 str(tmp_path / "out"), "--simulated"])
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2 and not (tmp_path / "out").exists()
    assert sum("condition cspace-slice needs three or more links" in li for li in lines) == 2
    assert sum("cannot be completed under condition wspace-tip" in li for li in lines) == 2


def test_the_slice_conditions_show_what_they_say_and_keep_it(tmp_path):
    protocol = read_protocol(three_link_protocol(tmp_path))
    assert protocol.panes == {"cspace-slice": ("wspace", "cspace"),
                              "cspace-overview": ("wspace", "cspace", "overview")}
    assert completion_problems(protocol) == []
    scene = load_scene("three-link-demo")
    alone = trial_figure(scene, ("cspace",), protocol.panes["cspace-slice"])
    both = trial_figure(scene, ("cspace",), protocol.panes["cspace-overview"])
    assert alone.overview is None and alone.console.view().panes == ("wspace", "cspace")
    assert len(both.overview.ax_slices) > 0 and "overview" in both.console.view().panes
    assert all(drawn_in(both, ax) for ax in both.overview.ax_slices)
    for show in ({"cspace-slice": ["wspace", "cspace", "overview"]},
                 {"cspace-overview": ["wspace", "cspace"]},
                 {"cspace-slice": ["wspace", "overview"]}):
        with pytest.raises(StudyError) as caught:
            read_protocol(three_link_protocol(tmp_path, show=show))
        assert [f for f, _ in caught.value.problems] == [f"show.{next(iter(show))}"]


def test_a_simulated_three_link_study_runs_each_condition_with_its_operator(tmp_path):
    protocol = read_protocol(three_link_protocol(tmp_path))
    written = run_study(protocol, tmp_path / "out", "P1", simulated=True)
    trials = [read_path(p) for p in written]
    assert {t.metrics["condition"] for t in trials} == {"cspace-slice", "cspace-overview"}
    for trial in trials:
        assert trial.scene.arm.dof == 3 and trial.metrics["modes_used"] == ["cspace"]
        assert trial.metrics["valid"]
    from cspace_assist.apps.study_report import read_trials, study_report

    rows, problems = read_trials(tmp_path / "out", protocol)  # recomputed from the samples
    assert problems == [] and len(rows) == len(trials)
    report = study_report(rows)
    assert set(report["table1"]) == {"cspace-slice", "cspace-overview"}
    assert all(report["table1"][c]["trials"] == 2 for c in report["table1"])
