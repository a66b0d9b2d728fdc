"""The replay of a 3-D recording: a player over it, with no way to change it, in the 3-D figure."""

import inspect
import json

import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from typer.testing import CliRunner

from cspace_assist.apps import cli
from cspace_assist.apps.figure3d import OperatorFigure3D
from cspace_assist.core.collision3d import Collider
from cspace_assist.core.path_io3d import read_path3d, write_path3d
from cspace_assist.core.scene3d import read_scene3d
from cspace_assist.operators.console3d import Console3D
from cspace_assist.operators.replay3d import ReplayConsole3D
from planners.plan3d import plan3d


class Clock:
    def __init__(self):
        self.now = 50.0

    def __call__(self):
        return self.now


@pytest.fixture(scope="module")
def shelf_path(tmp_path_factory):
    """rrtconnect's way on ur5-shelf, densified and timed at 20 samples a second."""
    scene = read_scene3d("ur5-shelf")
    path = plan3d(scene, "rrtconnect", seed=0).path
    dense = np.concatenate([np.linspace(a, b, 10, endpoint=False) for a, b in
                            zip(path[:-1], path[1:], strict=True)] + [path[-1:]])
    file = tmp_path_factory.mktemp("replay3d") / "shelf.json"
    write_path3d(file, scene, dense, np.arange(len(dense)) / 20, source="rrtconnect")
    return scene, file


def test_the_3d_replay_has_no_method_that_writes():
    public = {name for name, _ in inspect.getmembers(ReplayConsole3D, callable)
              if not name.startswith("_")}
    assert public == {"close", "drag", "end", "home", "key", "pause", "play", "press",
                      "release", "scroll", "seek", "seek_by", "start", "status_fields", "step",
                      "tick", "toggle_play", "view"}
    writers = {"export_trial", "interface_closed"}
    assert writers <= {n for n in dir(Console3D) if not n.startswith("_")}
    assert not public & writers


def test_space_plays_to_the_last_sample_and_the_keys_step_and_seek(shelf_path):
    scene, file = shelf_path
    record = read_path3d(file)
    clock = Clock()
    replay = ReplayConsole3D(scene, record, clock=clock, resolution=32)
    assert replay.uncertified == 0 and len(replay.view().trace) == 1
    replay.key("space")
    shown = []
    while replay.ticking:
        clock.now += 0.1
        replay.tick()
        shown.append(len(replay.view().trace))
    assert shown[-1] == len(record.t) and np.all(np.diff(shown) >= 0)
    view = replay.view()
    assert view.reached and "REACHED" in view.status
    np.testing.assert_allclose(view.point, replay.panes3d.on_pane(record.theta[-1:])[0])
    replay.key("left")
    assert len(replay.view().trace) == len(record.t) - 1
    replay.key("home")
    assert len(replay.view().trace) == 1
    replay.key("]")
    assert f"sample {replay.playback.samples}/{len(record.t)}" in replay.view().status
    replay.key("pageup")  # a jog key jogs nothing here, and says so
    assert "does nothing here" in replay.view().message
    replay.key("q")
    assert replay.closed


def test_an_uncertified_3d_recording_says_where(shelf_path, tmp_path):
    scene, file = shelf_path
    data = json.loads(file.read_text())
    # The straight way from the start to the target: through the shelf's front.
    data["samples"] = [{"t": 0.0, "theta": scene.start.tolist()},
                       {"t": 1.0, "theta": scene.target.tolist()}]
    assert not Collider(scene).segment_is_free(scene.start, scene.target)
    edited = tmp_path / "straight.json"
    edited.write_text(json.dumps(data))
    replay = ReplayConsole3D(scene, read_path3d(edited), clock=Clock(), resolution=32)
    assert replay.uncertified == 1 and replay.first_refused == 0
    assert any("1 segment NOT certified, the first at 0.00 s" in f for f in replay.view().status)


def test_the_3d_figure_replays_and_a_press_steers_nothing(shelf_path):
    scene, file = shelf_path
    record = read_path3d(file)
    figure = Figure(figsize=(12, 6))
    FigureCanvasAgg(figure)
    replay = ReplayConsole3D(scene, record, clock=Clock(), resolution=32)
    ui = OperatorFigure3D(replay, figure)
    KeyEvent("key_press_event", figure.canvas, "end")._process()
    np.testing.assert_allclose(np.array(ui._point.get_data()).ravel(), replay.view().point)
    x, y = ui.ax_c.transData.transform(replay.view().point + 0.3)
    MouseEvent("button_press_event", figure.canvas, x, y, button=1)._process()
    assert "nothing to steer" in replay.view().message
    assert ui.ax_c.get_title() == "C-space: the recording (space plays)"
    assert len(replay.view().trace) == len(record.t)  # still the whole recording


def test_replay_takes_a_3d_recording_and_its_scene_in_one_line_each(shelf_path, tmp_path,
                                                                    monkeypatch):
    scene, file = shelf_path
    runner = CliRunner()
    headless = runner.invoke(cli.app, ["replay", str(file)])
    assert headless.exit_code == 2 and "no display to replay in" in headless.output
    other = runner.invoke(cli.app, ["replay", str(file), "--scene", "ur5-around-post"])
    assert other.exit_code == 2 and "scene: not a recording of 'ur5-around-post'" in (
        other.output)
    data = json.loads(file.read_text())
    data["scene"]["arm"]["urdf"] = "../../etc/robot.urdf"  # a name that reaches elsewhere
    hostile = tmp_path / "hostile.json"
    hostile.write_text(json.dumps(data))
    refused = runner.invoke(cli.app, ["replay", str(hostile)])
    assert refused.exit_code == 2 and "scene.arm.urdf: must lie inside" in refused.output
    assert len([line for line in refused.output.splitlines() if line.strip()]) == 1
    import matplotlib.pyplot as plt

    shown = []
    monkeypatch.setattr(cli, "_headless", lambda: False)
    monkeypatch.setattr(plt, "show", lambda *a, **k: shown.append(plt.gcf()))
    played = runner.invoke(cli.app, ["replay", str(file), "--scene", "ur5-shelf",
                                     "--resolution", "32"])
    assert played.exit_code == 0, played.output
    assert {ax.get_label() for ax in shown[0].axes} >= {"wspace", "cspace"}
    plt.close("all")
