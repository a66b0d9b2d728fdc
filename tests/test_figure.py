import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from typer.testing import CliRunner

from cspace_assist import load_scene, path_is_free, read_path
from cspace_assist.arm import joints_from_config, tip_from_config
from cspace_assist.cli import app
from cspace_assist.figure import AUTOSAVE_EVERY, OperatorFigure
from cspace_assist.session import OperatorSession
from cspace_assist.torus import torus_distance, wrap


@pytest.fixture
def ui(tmp_path):
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    session = OperatorSession(load_scene("paper-fig3"), step=0.02)
    controller = OperatorFigure(session, figure, resolution=128, record=tmp_path / "rec.json")
    figure.canvas.draw()
    return controller


def mouse(ui, name, ax, xy, button=1, key=None):
    x, y = ax.transData.transform(xy)
    MouseEvent(name, ui.figure.canvas, x, y, button=button, key=key)._process()


def key(ui, k):
    KeyEvent("key_press_event", ui.figure.canvas, k)._process()


def drag(ui, ax, points, button=1):
    mouse(ui, "button_press_event", ax, points[0], button)
    for p in points[1:]:
        mouse(ui, "motion_notify_event", ax, p, button)
    mouse(ui, "button_release_event", ax, points[-1], button)


def test_a_drag_in_cspace_moves_the_arm_and_records_it(ui):
    start = ui.session.config
    goal = wrap(start + [0.0, 0.6])
    drag(ui, ui.ax_c, [wrap(start), *np.linspace(wrap(start), goal, 10)])
    _, theta = ui.session.samples
    assert len(theta) > 10 and ui.session.mode == "cspace"
    assert ui.session.config[1] > start[1] + 0.3
    np.testing.assert_allclose(ui._c_point.get_data(), wrap(ui.session.config)[:, None])
    joints = joints_from_config(ui.session.scene.arm, ui.session.config)
    np.testing.assert_allclose(np.array(ui._arm.get_data()).T, joints)
    assert path_is_free(ui.session.scene, theta)
    assert "length" in ui._status.get_text()


def test_a_drag_into_an_obstacle_is_refused(ui):
    start = ui.session.config
    # The straight way from the start to the target runs into the virtual obstacle.
    drag(ui, ui.ax_c, [wrap(start)] * 2 + [wrap(start + [0.4 * k, 0.0]) for k in range(1, 6)])
    assert ui.session.moves_refused > 0
    assert "would collide" in ui._status.get_text()
    assert path_is_free(ui.session.scene, ui.session.samples[1])


def test_joint_and_tip_modes_from_the_mouse(ui):
    scene = ui.session.scene
    elbow = joints_from_config(scene.arm, ui.session.config)[1]
    mouse(ui, "button_press_event", ui.ax_w, elbow * 1.02)  # left button near the elbow
    mouse(ui, "motion_notify_event", ui.ax_w, elbow + [0.3, 0.3])
    mouse(ui, "button_release_event", ui.ax_w, elbow + [0.3, 0.3])
    assert ui.session.mode == "joint" and len(ui.session.samples[0]) > 1
    tip = tip_from_config(scene.arm, ui.session.config)
    drag(ui, ui.ax_w, [tip, tip + [0.05, 0.05]], button=2)  # middle button drags the tip
    assert ui.session.mode == "tip"
    np.testing.assert_allclose(tip_from_config(scene.arm, ui.session.config), tip + 0.05,
                               atol=1e-6)


def test_keys_switch_modes_undo_and_export(ui, tmp_path):
    key(ui, "t")
    assert ui.session.mode == "tip"
    key(ui, "c")
    start = ui.session.config
    drag(ui, ui.ax_c, [wrap(start), wrap(start + [0.0, 0.1])])
    moved = ui.session.config
    key(ui, "u")
    assert not np.allclose(ui.session.config, moved)
    key(ui, "e")
    record = read_path(tmp_path / "rec.json")
    assert record.source == "operator" and record.metrics["valid"] is True
    assert (tmp_path / "rec.csv").exists()
    np.testing.assert_array_equal(record.theta, ui.session.samples[1])


def test_shift_click_sets_the_target_in_work_space(ui):
    mouse(ui, "button_press_event", ui.ax_w, (0.2, 1.4), key="shift")
    assert ui.session.scene.target.xy == pytest.approx((0.2, 1.4))
    labels = [line.get_label() for line in ui.ax_c.lines]
    assert "T (both elbows)" in labels


def test_a_typed_target_is_set_and_its_keys_do_nothing_else(ui):
    box = ui._target_box.ax
    mouse(ui, "button_press_event", box, (0.5, 0.5))  # click in the box: typing begins
    mode = ui.session.mode
    for k in "0.2, 1.4":
        key(ui, k)  # "1" and "4" would run planners, "," nothing: here they are text
    key(ui, "enter")
    assert ui.session.scene.target.xy == pytest.approx((0.2, 1.4))
    assert ui.session.mode == mode and not any(o[0] == "planner" for o in ui._overlays)
    mouse(ui, "button_press_event", ui.ax_c, (1.0, 1.0))  # click elsewhere: typing ends
    key(ui, "t")
    assert ui.session.mode == "tip"


def test_a_typed_target_that_is_not_two_numbers_is_refused(ui):
    before = ui.session.scene.target
    ui.type_target("0.2")
    assert ui.session.scene.target == before and "two numbers" in ui.message


def test_autosave_writes_the_recording_as_it_grows(tmp_path):
    figure = Figure()
    FigureCanvasAgg(figure)
    session = OperatorSession(load_scene("open"), step=0.01)
    ui = OperatorFigure(session, figure, resolution=64, record=tmp_path / "auto.json",
                        autosave=True)
    start = session.config
    drag(ui, ui.ax_c, [wrap(start)] + [wrap(start + [0.01 * k, 0.0]) for k in range(1, 40)])
    assert len(session.samples[0]) > AUTOSAVE_EVERY
    saved = read_path(tmp_path / "auto.json")
    assert len(saved.theta) >= AUTOSAVE_EVERY


def test_draw_without_a_display_says_so_and_exits_2(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = CliRunner().invoke(app, ["draw", "paper-fig3"])
    assert result.exit_code == 2
    assert "no display" in result.stderr and "cspace-assist cspace" in result.stderr


def test_a_sketch_is_checked_and_the_offer_executed(ui):
    from planners import plan

    reference = plan(ui.session.scene, "optimal").path
    stroke = wrap(reference + np.array([0.04, -0.03]))  # drawn a little off the optimum
    key(ui, "s")
    assert ui.tool == "sketch"
    drag(ui, ui.ax_c, list(stroke))
    assert ui._offer is not None, ui.message
    assert path_is_free(ui.session.scene, ui._offer)
    assert "enter follows" in ui.message
    key(ui, "enter")
    assert ui.message == "followed the offered path"
    assert torus_distance(ui.session.config, stroke[-1]) < 1e-6  # at the stroke's end
    assert path_is_free(ui.session.scene, ui.session.samples[1])


def test_clicked_waypoints_are_checked_on_enter_and_the_offer_executed(ui):
    from planners import plan

    reference = plan(ui.session.scene, "optimal").path
    picks = reference[np.linspace(0, len(reference) - 1, 11).astype(int)[1:]]
    start = ui.session.config
    key(ui, "s")
    for point in wrap(picks):
        mouse(ui, "button_press_event", ui.ax_c, point)
        mouse(ui, "button_release_event", ui.ax_c, point)
    assert "10 waypoints" in ui.message and ui._offer is None
    np.testing.assert_array_equal(ui.session.config, start)  # clicks do not move the arm
    key(ui, "enter")  # checks the way through them
    assert ui._offer is not None, ui.message
    assert path_is_free(ui.session.scene, ui._offer)
    key(ui, "enter")  # follows it
    assert torus_distance(ui.session.config, picks[-1]) < 1e-6
    assert path_is_free(ui.session.scene, ui.session.samples[1])


def test_a_sketch_through_an_obstacle_is_marked(ui):
    start = ui.session.config
    key(ui, "s")
    drag(ui, ui.ax_c, [wrap(start + [0.1 * k, -0.02 * k]) for k in range(12)])
    assert "collides at" in ui.message
    assert any(line.get_marker() == "x" for line in ui.ax_c.lines)


def test_a_planner_key_draws_its_path_with_its_length(ui):
    key(ui, "4")
    assert ui.message.startswith("optimal: ") and "you so far" in ui.message
    assert any(line.get_label() == "planner" for line in ui.ax_c.lines)


def test_environments_change_the_map(ui):
    before = ui.cmap.occupied.copy()
    key(ui, "n")
    assert "random scene, seed 1" in ui.message
    assert not np.array_equal(ui.cmap.occupied, before)
    assert len(ui.session.samples[0]) == 1  # a new scene starts over
    count = len(ui.session.scene.obstacles)
    key(ui, "o")
    for vertex in [(1.2, 1.2), (1.5, 1.2), (1.4, 1.5)]:
        mouse(ui, "button_press_event", ui.ax_w, vertex)
    occupied = ui.cmap.occupied.copy()
    key(ui, "enter")
    assert len(ui.session.scene.obstacles) == count + 1
    assert ui.cmap.occupied.sum() > occupied.sum()
    assert ui.message == "polygon added"


def test_dragging_and_deleting_obstacles(ui):
    key(ui, "m")
    obstacle = ui.session.scene.obstacles[0]
    centre = np.array(obstacle.representative_point().coords[0])
    drag(ui, ui.ax_w, [centre, centre + [0.0, 0.05], centre + [0.0, 0.1]])
    moved = ui.session.scene.obstacles[0]
    assert moved.centroid.y == pytest.approx(obstacle.centroid.y + 0.1, abs=1e-9)
    x, y = ui.ax_w.transData.transform(centre + [0.0, 0.1])
    KeyEvent("key_press_event", ui.figure.canvas, "x", x, y)._process()
    assert len(ui.session.scene.obstacles) == 3
    np.testing.assert_array_equal(
        ui.cmap.occupied, __import__("cspace_assist").compute_cspace(ui.session.scene,
                                                                     128).occupied)


def test_an_obstacle_onto_the_arm_is_refused(ui):
    arm = joints_from_config(ui.session.scene.arm, ui.session.config)
    mid = (arm[1] + arm[2]) / 2
    key(ui, "o")
    for vertex in (mid + [-0.05, -0.05], mid + [0.05, -0.05], mid + [0.0, 0.05]):
        mouse(ui, "button_press_event", ui.ax_w, vertex)
    key(ui, "enter")
    assert "refused" in ui.message and len(ui.session.scene.obstacles) == 4


def test_replay_shows_the_recording_as_it_was(ui, tmp_path):
    start = ui.session.config
    drag(ui, ui.ax_c, [wrap(start), wrap(start + [0.0, 0.3])])
    ui.export()
    record = read_path(tmp_path / "rec.json")
    figure = Figure()
    FigureCanvasAgg(figure)
    player = OperatorFigure(OperatorSession(record.scene), figure, resolution=64)
    assert player.replay_frame(record, 0.0) == 1
    assert player.replay_frame(record, 1e9) == len(record.t)
    np.testing.assert_allclose(player._c_point.get_data(), wrap(record.theta[-1])[:, None])
    assert player.start_replay(record) is not None


def test_replay_without_a_display_exits_2(monkeypatch, tmp_path):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    session = OperatorSession(load_scene("open"))
    session.request_config(session.config + [0.1, 0.0])
    session.export(tmp_path / "r.json")
    result = CliRunner().invoke(app, ["replay", str(tmp_path / "r.json")])
    assert result.exit_code == 2 and "no display" in result.stderr
    broken = tmp_path / "broken.json"
    broken.write_text("{}")
    result = CliRunner().invoke(app, ["replay", str(broken)])
    assert result.exit_code == 2 and "broken.json: format" in result.stderr


def test_dragging_an_obstacle_off_the_pane_deletes_it(ui):
    key(ui, "m")
    centre = np.array(ui.session.scene.obstacles[1].representative_point().coords[0])
    mouse(ui, "button_press_event", ui.ax_w, centre)
    mouse(ui, "motion_notify_event", ui.ax_w, centre + [0.0, 0.02])
    x, y = ui.figure.transFigure.transform((0.5, 0.97))  # above the panes
    MouseEvent("button_release_event", ui.figure.canvas, x, y, button=1)._process()
    assert len(ui.session.scene.obstacles) == 3
    assert ui.message == "obstacle O2 deleted"


@settings(max_examples=15, deadline=None)
@given(st.lists(st.tuples(st.floats(0.0, 6.28), st.floats(0.0, 6.28)), min_size=2, max_size=12),
       st.booleans())
def test_random_drags_record_only_certified_paths(points, assist):
    figure = Figure()
    FigureCanvasAgg(figure)
    session = OperatorSession(load_scene("cluttered"), step=0.05, assist=assist)
    ui = OperatorFigure(session, figure, resolution=64)
    drag(ui, ui.ax_c, [np.array(p) for p in points])
    _, theta = session.samples
    assert path_is_free(session.scene, theta)
    assert np.abs(np.diff(theta, axis=0)).max(initial=0.0) < np.pi


def test_the_figure_keys_are_not_matplotlib_shortcuts(ui):
    import matplotlib

    from cspace_assist.figure import KEYS

    bound = {k for name, keys in matplotlib.rcParams.items() if name.startswith("keymap.")
             for k in keys}
    assert not bound & set(KEYS)
    assert "q" in bound  # closing the window still works
