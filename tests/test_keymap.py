"""The key registry: one list of keys for the console, the help texts and the README."""

import re
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.operators import keymap
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.session import OperatorSession

README = Path(__file__).resolve().parent.parent / "README.md"


def _help(*command):
    text = CliRunner().invoke(app, [*command, "--help"], env={"COLUMNS": "200"}).stdout
    return " ".join(text.replace("•", " ").split())


def test_draw_help_gives_every_key_of_the_registry_and_the_pointer():
    text = _help("draw")
    for line in keymap.help_lines("live"):
        assert " ".join(line.split()) in text, line
    for phrase in ("middle button", "shift-click", "target box", "scroll wheel", "--sensor",
                   "--show-world"):
        assert phrase in text, phrase


def test_replay_help_gives_the_players_keys():
    text = _help("replay")
    for line in keymap.help_lines("replay"):
        assert " ".join(line.split()) in text, line
    assert "space: play or pause" in text


def test_the_readme_table_of_keys_is_the_registrys():
    readme = README.read_text(encoding="utf-8")
    found = re.search(r"<!-- keys: the output of keymap.markdown_table\(\) -->\n(.*?)\n"
                      r"<!-- end of keys -->", readme, re.S)
    assert found, "the README's table of keys is missing its markers"
    assert found.group(1) == keymap.markdown_table(), keymap.markdown_table()


def test_no_key_has_two_actions_in_one_context():
    for where in keymap.CONTEXTS:
        for flags in ((), ("wasd",), ("three",), ("wasd", "three")):
            seen = {}
            for action in keymap.ACTIONS + keymap.planner_actions():
                if action.applies(where, flags):
                    for key in action.keys:
                        assert key not in seen, (where, flags, key, seen.get(key), action)
                        seen[key] = action


def test_every_handler_runs_on_the_consoles_it_is_registered_for(tmp_path, monkeypatch):
    from cspace_assist.core.path_io import read_path
    from cspace_assist.operators.replay import ReplayConsole

    monkeypatch.chdir(tmp_path)  # the export key writes here
    live = Console(OperatorSession(load_scene("open"), resolution=16))
    live.export()
    record = read_path(tmp_path / "operator-open.json")
    for action in keymap.ACTIONS + keymap.planner_actions():
        scene = "three-link-demo" if "three" in action.only else "open"
        consoles = [Console(OperatorSession(load_scene(scene), resolution=16))] * (
            "live" in action.where)
        if "replay" in action.where:
            consoles.append(ReplayConsole(OperatorSession(record.scene, resolution=16), record))
        for console in consoles:  # a name the console lacks would raise here
            action.handler(console, keymap.KeyPress(action.keys[0], "wspace", np.zeros(2)))


def test_a_trial_takes_the_keys_the_registry_lets_it_and_refuses_the_rest():
    scene = load_scene("three-link-demo")
    for action in keymap.ACTIONS + keymap.planner_actions():
        if "live" not in action.where or action.only - {"three"}:
            continue
        for key in action.keys:
            console = Console(OperatorSession(scene, resolution=16),
                              trial=TrialLock(("cspace", "joint", "tip"), "Trial 1", 60.0))
            console.key(key, "wspace", np.zeros(2))
            refused = ("not during a trial" in console.message
                       or bool(action.in_trial) and console.message == action.in_trial)
            assert refused == ("trial" not in action.where), (key, console.message)


def test_a_steering_key_of_the_registry_moves_the_arm_and_a_command_key_acts():
    session = OperatorSession(load_scene("open"), resolution=32)
    console = Console(session)
    console.key("right")
    assert session.sample_count == 2 and session.config[0] > load_scene("open").start.theta[0]
    console.key("a")
    assert session.assist
    console.key("k")
    console.key("a")  # with WASD on: steers left instead of the assist
    assert session.assist and session.sample_count == 3
