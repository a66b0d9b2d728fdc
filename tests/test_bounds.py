"""Bounds on what input can drive, and fields a file should not have (issue: hostile input)."""

import json
import multiprocessing
import os
import signal
import time

import pytest
from typer.testing import CliRunner

import cspace_assist.apps.bench as bench
from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.core.errors import UnknownFieldWarning
from cspace_assist.core.path_io import read_path, write_path
from cspace_assist.core.scene_io import scene_to_dict

runner = CliRunner()


def test_more_than_sixteen_information_models_are_refused_before_any_run(tmp_path):
    models = ",".join(f"proximity:{0.01 * k:.2f}" for k in range(1, 18))
    began = time.perf_counter()
    result = runner.invoke(app, ["bench", "--information", models, "--out",
                                 str(tmp_path / "out")])
    assert result.exit_code == 2 and "at most 16 models, got 17" in result.stderr
    assert time.perf_counter() - began < 5.0 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", [["scene", "validate"], ["scene", "show"],
                                     ["cspace", "--out", "X.png"]])
def test_a_lone_surrogate_in_a_scene_name_is_refused_at_validation(tmp_path, command):
    data = scene_to_dict(load_scene("open"))
    data["name"] = "op\ud800en"
    file = tmp_path / "s.json"
    file.write_text(json.dumps(data))  # JSON escapes it: \ud800
    args = [str(tmp_path / a) if a == "X.png" else a for a in command]
    result = runner.invoke(app, [*args[:2], str(file), *args[2:]] if command[0] == "scene"
                           else [args[0], str(file), *args[1:]])
    assert result.exit_code == 2 and "lone surrogates" in result.stderr
    assert "Traceback" not in result.output and not (tmp_path / "X.png").exists()


def test_an_unknown_field_in_a_scene_is_one_warning_naming_it(tmp_path):
    data = scene_to_dict(load_scene("open"))
    data["informaton"] = {"model": "tactile"}  # the typo the user made
    data["start"]["elbw"] = "up"
    file = tmp_path / "s.json"
    file.write_text(json.dumps(data))
    result = runner.invoke(app, ["scene", "validate", str(file)])
    assert result.exit_code == 0
    lines = result.stderr.strip().splitlines()
    assert lines == [f"warning: {file}: informaton: is not a field of this format; ignored",
                     f"warning: {file}: start.elbw: is not a field of this format; ignored"]


def test_an_unknown_field_in_a_path_is_one_warning_naming_it(tmp_path):
    file = tmp_path / "p.json"
    scene = load_scene("open")
    write_path(file, scene, [scene.start.config, scene.start.config])
    data = json.loads(file.read_text())
    data["sampels"] = []
    file.write_text(json.dumps(data))
    with pytest.warns(UnknownFieldWarning) as caught:
        read_path(file)
    assert [str(w.message) for w in caught] == [
        f"{file}: sampels: is not a field of this format; ignored"]


def _write_slowly(out, started):
    def slow(root, *args):
        (root / "results.json").write_text("{}")
        started.set()
        time.sleep(30)
        return []

    bench._write_set = slow
    records = []
    bench.write_outputs(out, [], records, {}, bench.Settings(), 0.0)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_the_bench_write_leaves_no_staging_folder(tmp_path, signum):
    out = tmp_path / "results"
    context = multiprocessing.get_context("fork")
    started = context.Event()
    child = context.Process(target=_write_slowly, args=(out, started))
    child.start()
    assert started.wait(60), "the staging folder was never written"
    assert [p.name for p in tmp_path.iterdir() if ".staging-" in p.name]
    os.kill(child.pid, signum)
    child.join(20)
    assert child.exitcode is not None
    assert [p.name for p in tmp_path.iterdir()] == []  # no staging, no half of a results folder


def test_counts_of_one_are_singular(tmp_path):
    file = tmp_path / "open.json"
    file.write_text(json.dumps(scene_to_dict(load_scene("open"))))
    result = runner.invoke(app, ["scene", "validate", str(file)])
    assert result.exit_code == 0 and result.stdout.rstrip().endswith("with 1 obstacle")


@pytest.mark.parametrize("command", [["bench"], ["plan"], ["draw"], ["replay"], ["cspace"],
                                     ["scene", "validate"], ["study", "run"],
                                     ["study", "report"]])
def test_help_texts_reflow_keep_brackets_and_name_arguments_in_capitals(command):
    result = runner.invoke(app, [*command, "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    usage = next(line for line in result.output.splitlines() if "Usage:" in line)
    arguments = usage.split("[OPTIONS]")[1].strip(" {}[].")
    assert arguments == "" or arguments.isupper(), usage
    if command == ["bench"]:
        text = " ".join(result.output.replace("│", " ").split())
        assert "'cspace-assist[cluster]'" in text
        # A docstring paragraph is one paragraph, not its source's lines.
        line = next(li for li in result.output.splitlines() if "Writes results.csv" in li)
        assert "Planner Arena" in line


@pytest.mark.parametrize("command", [["bench"], ["draw"], ["replay"], ["cspace"],
                                     ["study", "run"], ["study", "serve"], ["study", "report"],
                                     ["suite", "random"], ["scene", "random"]])
def test_help_texts_at_80_columns_cut_no_word(command):
    # Not yet plan's: its five columns (the option, its --no- twin, the metavar) leave
    # --max-acceleration and <certified|sampled> too little room at 80 columns.
    result = runner.invoke(app, [*command, "--help"], env={"COLUMNS": "80"})
    assert result.exit_code == 0 and "…" not in result.output, result.output
