"""The replay: a player over a recording, with no way to change it."""

import inspect

import numpy as np
import pytest
import shapely

from cspace_assist import load_scene, read_path, write_path
from cspace_assist.core.collision import segment_is_free, segments_are_free
from cspace_assist.core.errors import UnsafePathError
from cspace_assist.operators import commands, keymap
from cspace_assist.operators.console import Console
from cspace_assist.operators.replay import ReplayConsole, playback_times
from cspace_assist.operators.session import OperatorSession
from planners import plan

from common import uncertified_recording


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def replay(record, **kwargs):
    clock = Clock()
    return ReplayConsole(OperatorSession(record.scene, resolution=32), record, clock=clock,
                         **kwargs), clock


def same_world(a, b):
    """Whether two placements of a scene's obstacles agree to 1e-9 scene units."""
    return len(a.obstacles) == len(b.obstacles) and all(
        shapely.equals_exact(p, q, 1e-9) for p, q in zip(a.obstacles, b.obstacles, strict=True))


@pytest.fixture(scope="module")
def gate_plan(tmp_path_factory):
    """optimal-in-time's way through moving-gate, read back from its file."""
    folder = tmp_path_factory.mktemp("gate")
    scene = load_scene("moving-gate")
    result = plan(scene, "optimal-in-time", resolution=128)
    write_path(folder / "plan.json", scene, result.path, result.times, source="optimal-in-time")
    return read_path(folder / "plan.json"), result


def test_the_replay_has_no_method_that_writes():
    public = {name for name, _ in inspect.getmembers(ReplayConsole, callable)
              if not name.startswith("_")}
    assert public == {"close", "drag", "end", "home", "in_slice", "key", "key_release", "pause",
                      "play", "press", "release", "say", "scroll", "seek", "seek_by", "shows",
                      "start", "status_fields", "step", "tick", "toggle_play", "view"}
    writers = {"export", "export_trial", "set_target", "edit", "set_mode", "use", "add_overlay",
               "clear_overlays", "interface_closed"}
    assert writers <= {n for n in dir(Console) if not n.startswith("_")}  # the console's own
    assert not public & writers
    # The commands (undo, reset, ...) write through these: none can act on a replay.
    assert not public & {name for name in commands.__all__ if name.islower()}


def test_every_input_leaves_the_recording_and_the_folder_as_they_were(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    record = uncertified_recording(tmp_path)
    before = (record.theta.copy(), record.t.copy(), dict(record.metrics))
    c, clock = replay(record)
    for key in [a.keys[0] for a in keymap.ACTIONS + keymap.planner_actions()
                if a.keys[0] != "q"] + ["shift", "F5"]:
        c.key(key, "wspace", np.zeros(2))
        clock.now += 0.3
        c.tick()
    c.press("cspace", np.ones(2))
    c.scroll("cspace", 3)
    c.drag("cspace", np.ones(2))
    c.release()
    np.testing.assert_array_equal(record.theta, before[0])
    np.testing.assert_array_equal(record.t, before[1])
    assert record.metrics == before[2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]
    assert c.session.sample_count == 1


def test_the_uncertified_segments_are_marked_and_said_with_the_first(tmp_path):
    record = uncertified_recording(tmp_path)
    theta = record.theta
    np.testing.assert_allclose(playback_times(record.t), [0, 1, 2, 3, 4, 5])
    np.testing.assert_allclose(playback_times(record.t, skip_idle=False), record.t)
    c, _ = replay(record)
    bad = ~segments_are_free(record.scene, theta[:-1], theta[1:])
    assert c.uncertified == bad.sum() > 0
    (marks,) = c.view().overlays
    assert marks.kind == "uncertified" and len(marks.path) == bad.sum()
    first = int(np.argmax(bad))
    status = " | ".join(c.view().status)
    assert f"the first at {record.t[first] - record.t[0]:.2f} s, sample {first + 1}" in status
    assert c.seek(3.5) == 4
    view = c.view()
    np.testing.assert_array_equal(view.theta, theta[:4])
    assert not view.controls and "time  300.0 s" in view.status


def test_space_plays_to_the_last_sample_and_pauses(tmp_path):
    record = uncertified_recording(tmp_path)
    c, clock = replay(record)
    assert not c.view().ticking
    c.key("space")
    assert c.view().ticking and "playing" in c.view().status
    clock.now += 2.5
    c.tick()
    assert len(c.view().theta) == 3
    c.key("space")  # pause
    clock.now += 10.0
    c.tick()
    assert len(c.view().theta) == 3 and not c.view().ticking
    c.play(2.0)
    clock.now += 100.0
    c.tick()
    assert len(c.view().theta) == len(record.t) and not c.view().ticking  # the last sample
    c.key("space")  # at the end: plays again from the start
    assert len(c.view().theta) == 1 and c.view().ticking


def test_left_right_seek_home_and_end(tmp_path):
    record = uncertified_recording(tmp_path)
    c, _ = replay(record)
    n = len(record.t)
    for _ in range(2):
        c.key("right")
    assert len(c.view().theta) == 3
    c.key("left")
    assert len(c.view().theta) == 2
    c.key("end")
    assert len(c.view().theta) == n and f"sample {n}/{n}" in c.view().status
    c.key("right")  # no further than the last
    assert len(c.view().theta) == n
    c.key("home")
    assert len(c.view().theta) == 1
    c.key("left")  # no further back than the first
    assert len(c.view().theta) == 1
    for _ in range(3):  # three tenths of 5 s of playback: 1.5 s
        c.key("]")
    assert len(c.view().theta) == 2
    c.key("[")
    assert len(c.view().theta) == 2  # 1.0 s: the second sample still
    c.key("[")
    assert len(c.view().theta) == 1


def test_a_key_that_does_nothing_in_a_replay_says_so_and_others_stay_quiet(tmp_path):
    c, _ = replay(uncertified_recording(tmp_path))
    c.key("shift")
    assert c.message == ""
    c.key("u")
    assert c.message.startswith("a replay: u does nothing here")
    c.press("cspace", np.zeros(2))
    assert c.message.startswith("a replay: nothing to steer")
    c.key("q")
    assert c.view().closed


def test_a_moving_replay_plays_its_world_in_the_recordings_time_to_the_last_sample(gate_plan):
    record, _ = gate_plan
    scene = record.scene
    c, clock = replay(record)
    assert c.uncertified == 0 and c.first_refused is None
    c.play()
    c.start()  # the first frame: playing from now
    shown = []
    for _ in range(int(record.t[-1] / 0.05) + 40):
        clock.now += 0.05
        c.tick()
        view = c.view()
        assert same_world(c.session.world, scene.at(float(record.t[0]) + c.playback.position))
        shown.append(len(view.theta))
        if not view.ticking:
            break
    assert shown[-1] == len(record.t) and np.all(np.diff(shown) >= 0)
    for t in (0.0, 3.0, 7.5):
        samples = c.seek(t)
        assert same_world(c.session.world, scene.at(t)) and record.t[samples - 1] <= t


def test_a_struck_recording_says_where(gate_plan, tmp_path):
    record, result = gate_plan
    scene = record.scene
    # The same way 2.5 s later meets the gate coming back.
    late = np.concatenate([[0.0], result.times[1:] + 2.5])
    with pytest.raises(UnsafePathError):  # the safety invariant: not written as it is
        write_path(tmp_path / "late.json", scene, result.path, late, source="late")
    write_path(tmp_path / "late.json", scene, result.path, late, source="late",
               allow_invalid=True)
    c, _ = replay(read_path(tmp_path / "late.json"))
    refused = [k for k in range(len(late) - 1)
               if not segment_is_free(scene, result.path[k], result.path[k + 1], late[k],
                                      late[k + 1])]
    assert c.uncertified == len(refused) > 0 and c.first_refused == refused[0]
    status = " | ".join(c.view().status)
    assert "STRUCK" in status and f"sample {refused[0] + 1}" in status
