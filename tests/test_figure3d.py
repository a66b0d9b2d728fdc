"""The operator's figure of a 3-D scene, headless (Agg, synthetic events), and its console:
a drag in C-space steers the arm there under the collision rule, keys jog the tool, the right
button turns the view without moving the arm, the wheel turns the third joint's slice, and
what is drawn is the view (the links' axes where the forward kinematics puts them)."""

import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cspace_assist.apps.figure3d import OperatorFigure3D, shape_faces
from cspace_assist.core.collision3d import Collider
from cspace_assist.core.scene3d import read_scene3d
from cspace_assist.core.urdf import UrdfShape
from cspace_assist.operators.console3d import Console3D
from cspace_assist.operators.session3d import Session3D


def headless(name, resolution=32):
    session = Session3D(read_scene3d(name), clock=lambda: 0.0)
    figure = Figure(figsize=(12, 6))
    FigureCanvasAgg(figure)
    return OperatorFigure3D(Console3D(session, resolution), figure)  # drawn as it is made


def mouse(ui, name, ax, xy, button=1, step=None):
    x, y = ax.transData.transform(xy)
    extra = {} if step is None else {"step": step}
    MouseEvent(name, ui.fig.canvas, x, y, button=button, **extra)._process()


def test_a_drag_in_cspace_steers_the_arm_and_the_links_are_drawn_where_they_are():
    ui = headless("ur5-shelf")
    session = ui.console.session
    start = session.config
    goal = start + np.array([0.3, -0.2])
    mouse(ui, "button_press_event", ui.ax_c, goal)
    for _ in range(40):
        mouse(ui, "motion_notify_event", ui.ax_c, goal, button=1)
    mouse(ui, "button_release_event", ui.ax_c, goal)
    assert np.linalg.norm(session.config - goal) < 0.03  # there, one step an update
    assert Collider(session.scene).path_is_free(session.samples[1])
    view = ui.console.view()
    for line, (shape, frame) in zip(ui._links, view.links, strict=True):
        xs, ys, zs = line.get_data_3d()
        half = float(shape.size[1]) / 2 if shape.kind == "capsule" else 0.0
        np.testing.assert_allclose(np.array([xs, ys, zs]).T,
                                   np.array([[0, 0, -half], [0, 0, half]]) @ frame[:3, :3].T
                                   + frame[:3, 3])
    np.testing.assert_allclose(ui._point.get_data(), view.point[:, None])


def test_the_right_button_turns_the_view_and_leaves_the_arm_where_it_is():
    ui = headless("ur5-around-post")
    session = ui.console.session
    before, azimuth = session.config, ui.ax_w.azim
    x, y = ui.ax_w.transAxes.transform((0.5, 0.5))
    MouseEvent("button_press_event", ui.fig.canvas, x, y, button=3)._process()
    for dx in (10, 30, 60):
        MouseEvent("motion_notify_event", ui.fig.canvas, x + dx, y, button=3)._process()
    MouseEvent("button_release_event", ui.fig.canvas, x + 60, y, button=3)._process()
    assert ui.ax_w.azim != azimuth
    np.testing.assert_array_equal(session.config, before)
    assert session.moves_requested == 0


def test_keys_jog_the_tool_and_the_wheel_turns_the_third_joints_slice():
    ui = headless("elbow3-cage", resolution=24)
    session = ui.console.session
    tool = session.tool
    KeyEvent("key_press_event", ui.fig.canvas, "pageup")._process()
    assert session.tool[2] > tool[2] + 0.005  # jogged up
    cells = ui.console.view().cells
    for _ in range(8):
        mouse(ui, "scroll_event", ui.ax_c, (1.0, 0.0), step=1)
    assert session.config[2] > 0.1
    assert ui.console.view().cells is not cells  # another slice of the map
    assert "elbow" in ui._status.get_text()


@pytest.mark.parametrize("kind, size", [("box", [0.2, 0.4, 0.6]), ("sphere", [0.3]),
                                        ("capsule", [0.1, 0.5]), ("cylinder", [0.1, 0.5])])
def test_a_shapes_drawn_surface_lies_on_it(kind, size):
    frame = np.eye(4)
    frame[:3, 3] = (1.0, 2.0, 3.0)
    shape = UrdfShape(kind, np.eye(4), np.array(size, dtype=float))
    points = np.concatenate(shape_faces(shape, frame)) - frame[:3, 3]
    if kind == "box":
        assert np.allclose(np.abs(points), np.array(size) / 2)
    elif kind == "sphere":
        np.testing.assert_allclose(np.linalg.norm(points, axis=1), size[0])
    elif kind == "cylinder":
        np.testing.assert_allclose(np.hypot(points[:, 0], points[:, 1]), size[0])
    else:  # a capsule: at its radius from its axis segment
        along = np.clip(points[:, 2], -size[1] / 2, size[1] / 2)
        np.testing.assert_allclose(np.linalg.norm(points - np.column_stack(
            [0 * along, 0 * along, along]), axis=1), size[0], atol=1e-12)


def test_draw_opens_a_3d_scene_and_refuses_the_planar_options_in_one_line(monkeypatch):
    from typer.testing import CliRunner

    from cspace_assist.apps.cli import app

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    runner = CliRunner()
    planar = runner.invoke(app, ["draw", "ur5-shelf", "--sensor", "tactile"])
    assert planar.exit_code == 2 and "--sensor: a 3-D scene's figure takes" in planar.output
    headless_run = runner.invoke(app, ["draw", "ur5-shelf"])
    assert headless_run.exit_code == 2
    assert "no display" in headless_run.output and "cspace ur5-shelf" in headless_run.output


def test_three_steered_joints_have_the_overview_of_the_whole_map():
    from cspace_assist.core.cspace_map3d import compute_cspace3d

    ui = headless("elbow3-cage", resolution=24)
    overview = ui.console.view().overview
    occupied = compute_cspace3d(read_scene3d("elbow3-cage"), 24)
    picks = np.arange(8) * 24 // 8
    np.testing.assert_array_equal(overview.cells, np.moveaxis(occupied[:, :, picks], 2, 0))
    np.testing.assert_allclose(overview.strip, occupied.mean(axis=(0, 1)))
    assert len(ui.ax_overview) == 8

    def framed():
        return [k for k, ax in enumerate(ui.ax_overview)
                if ax.spines["left"].get_linewidth() == 2.0]

    first = framed()
    ui.console.scroll("cspace", 20)  # the wheel turned far (0.6 rad), then a notch more
    ui.console.scroll("cspace", 10)
    mouse(ui, "scroll_event", ui.ax_c, (1.0, 0.0), step=1)
    assert len(first) == 1 and framed() != first  # the frame followed the slice
    two = Console3D(Session3D(read_scene3d("ur5-shelf"), clock=lambda: 0.0), 16)
    assert two.view().overview is None


def test_a_3d_recording_is_saved_as_it_grows_and_exported_whole_on_close(tmp_path):
    import json

    from cspace_assist.operators.recording import AUTOSAVE_EVERY, RecordingPolicy

    record = tmp_path / "rec.json"
    session = Session3D(read_scene3d("ur5-shelf"), clock=lambda: 0.0)
    console = Console3D(session, 16, RecordingPolicy(record, autosave=True))
    console.press("cspace", session.config + np.array([0.6, 0.0]))
    for _ in range(AUTOSAVE_EVERY - 2):  # the start and the moves: one sample short
        console.tick()
    assert not record.exists()  # not yet due
    console.tick()
    saved = json.loads(record.read_text())  # a crash from here on keeps this much
    assert len(saved["samples"]) == AUTOSAVE_EVERY and saved["metrics"]["valid"]
    console.release()
    files = console.interface_closed()
    assert [f.name for f in files] == ["rec.json", "rec.csv", "rec.traj.json"]
    trajectory = json.loads((tmp_path / "rec.traj.json").read_text())
    assert len(trajectory["joint_names"]) == 6  # every joint of the UR5, the held ones too
    assert console.interface_closed() == []  # once


def test_a_jogging_trial_shows_w_space_alone_and_ends_on_time():
    from cspace_assist.operators.hand import SimulatedClock
    from cspace_assist.operators.trial import TrialLock

    clock = SimulatedClock()
    lock = TrialLock(("tool",), "Trial 1 of 2: jog the tool to the red star", 2.0, ("wspace",))
    console = Console3D(Session3D(read_scene3d("ur5-shelf"), clock=clock), 32, trial=lock,
                        clock=clock)
    figure = Figure(figsize=(12, 6))
    FigureCanvasAgg(figure)
    ui = OperatorFigure3D(console, figure)
    assert [ax.get_label() for ax in figure.axes] == ["wspace"] and ui.ax_c is None
    assert "jog the tool" in ui._instruction.get_text()

    def timer_fires():  # the window's timer: its callbacks, as the GUI calls them
        for callback, args, kwargs in ui._timer.callbacks:
            callback(*args, **kwargs)

    KeyEvent("key_press_event", figure.canvas, "pageup")._process()
    assert console.session.sample_count > 1  # the jog moved the tool
    clock.now = 2.5
    timer_fires()
    assert console.run.over and "TIME IS UP" in ui._instruction.get_text()
    KeyEvent("key_press_event", figure.canvas, "space")._process()
    assert console.closed
