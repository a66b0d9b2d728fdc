import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from typer.testing import CliRunner

from cspace_assist import compute_cspace, load_scene, path_is_free, read_path
from cspace_assist.apps.cli import app
from cspace_assist.apps.figure import OperatorFigure
from cspace_assist.core.arm import joints_from_config, tip_from_config
from cspace_assist.core.torus import short_difference, torus_distance, wrap
from cspace_assist.operators import commands
from cspace_assist.operators.console import KEY_REPEAT_DELAY_S, Console
from cspace_assist.operators.recording import RecordingPolicy
from cspace_assist.operators.replay import ReplayConsole
from cspace_assist.operators.session import OperatorSession

from common import uncertified_recording


def headless(session, resolution=64, *, record=None, autosave=False, show_world=False,
             **console):
    """The operator's figure of a console over ``session`` on the Agg canvas, drawn once."""
    if resolution is not None:
        session.resolution = resolution
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(session, recording=RecordingPolicy(record, autosave=autosave),
                                **console), figure, show_world=show_world)
    figure.canvas.draw()
    return ui


def headless_replay(record):
    """The operator's figure of a replay of ``record`` on the Agg canvas, drawn once."""
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(ReplayConsole(OperatorSession(record.scene, resolution=64), record),
                        figure)
    figure.canvas.draw()
    return ui


@pytest.fixture
def ui(tmp_path):
    session = OperatorSession(load_scene("paper-fig3"), step=0.02)
    return headless(session, 128, record=tmp_path / "rec.json")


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
    start = ui.console.session.config
    goal = wrap(start + [0.0, 0.6])
    drag(ui, ui.ax_c, [wrap(start), *np.linspace(wrap(start), goal, 10)])
    _, theta = ui.console.session.samples
    assert len(theta) > 10 and ui.console.session.mode == "cspace"
    assert ui.console.session.config[1] > start[1] + 0.3
    np.testing.assert_allclose(ui.c_point.get_data(), wrap(ui.console.session.config)[:, None])
    joints = joints_from_config(ui.console.session.scene.arm, ui.console.session.config)
    np.testing.assert_allclose(np.array(ui.arm.get_data()).T, joints)
    assert path_is_free(ui.console.session.scene, theta)
    assert "length" in ui.status.get_text()


def test_a_drag_into_an_obstacle_is_refused(ui):
    start = ui.console.session.config
    # The straight way from the start to the target runs into the virtual obstacle.
    drag(ui, ui.ax_c, [wrap(start)] * 2 + [wrap(start + [0.4 * k, 0.0]) for k in range(1, 6)])
    assert ui.console.session.moves_refused > 0
    assert "would collide" in ui.status.get_text()
    assert path_is_free(ui.console.session.scene, ui.console.session.samples[1])


def test_joint_and_tip_modes_from_the_mouse(ui):
    scene = ui.console.session.scene
    elbow = joints_from_config(scene.arm, ui.console.session.config)[1]
    mouse(ui, "button_press_event", ui.ax_w, elbow * 1.02)  # left button near the elbow
    mouse(ui, "motion_notify_event", ui.ax_w, elbow + [0.3, 0.3])
    mouse(ui, "button_release_event", ui.ax_w, elbow + [0.3, 0.3])
    assert ui.console.session.mode == "joint" and len(ui.console.session.samples[0]) > 1
    tip = tip_from_config(scene.arm, ui.console.session.config)
    drag(ui, ui.ax_w, [tip, tip + [0.05, 0.05]], button=2)  # middle button drags the tip
    assert ui.console.session.mode == "tip"
    np.testing.assert_allclose(tip_from_config(scene.arm, ui.console.session.config), tip + 0.05,
                               atol=1e-6)


def test_keys_switch_modes_undo_and_export(ui, tmp_path):
    key(ui, "t")
    assert ui.console.session.mode == "tip"
    key(ui, "c")
    start = ui.console.session.config
    drag(ui, ui.ax_c, [wrap(start), wrap(start + [0.0, 0.1])])
    moved = ui.console.session.config
    before = ui.console.session.sample_count
    key(ui, "u")
    # Back to where the last move started: the configuration two samples before the last.
    _, theta = ui.console.session.samples
    np.testing.assert_array_equal(ui.console.session.config, theta[before - 2])
    assert not np.allclose(ui.console.session.config, moved)
    key(ui, "e")
    record = read_path(tmp_path / "rec.json")
    assert record.source == "operator" and record.metrics["valid"] is True
    assert (tmp_path / "rec.csv").exists()
    np.testing.assert_array_equal(record.theta, ui.console.session.samples[1])


def test_shift_click_sets_the_target_in_work_space(ui):
    mouse(ui, "button_press_event", ui.ax_w, (0.2, 1.4), key="shift")
    assert ui.console.session.scene.target.xy == pytest.approx((0.2, 1.4))
    labels = [line.get_label() for line in ui.ax_c.lines]
    assert "T (both elbows)" in labels


def test_a_typed_target_is_set_and_its_keys_do_nothing_else(ui):
    box = ui.target_entry.ax
    mouse(ui, "button_press_event", box, (0.5, 0.5))  # click in the box: typing begins
    mode = ui.console.session.mode
    for k in "0.2, 1.4":
        key(ui, k)  # "1" and "4" would run planners, "," nothing: here they are text
    key(ui, "enter")
    assert ui.console.session.scene.target.xy == pytest.approx((0.2, 1.4))
    assert ui.console.session.mode == mode
    assert not any(":" in line.get_label() for line in ui.ax_c.lines)
    key(ui, "t")  # enter gave the keyboard back
    assert ui.console.session.mode == "tip"
    mouse(ui, "button_press_event", box, (0.5, 0.5))
    key(ui, "c")
    mouse(ui, "button_press_event", ui.ax_c, (1.0, 1.0))  # a click elsewhere ends typing too
    assert ui.target_entry.text.endswith("c") and not ui.target_entry.active
    key(ui, "j")
    assert ui.console.session.mode == "joint"


def test_draw_without_a_display_says_so_and_exits_2(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    result = CliRunner().invoke(app, ["draw", "paper-fig3"])
    assert result.exit_code == 2
    assert "no display" in result.stderr and "cspace-assist cspace" in result.stderr


def test_a_sketch_is_checked_and_the_offer_executed(ui):
    from planners import plan

    reference = plan(ui.console.session.scene, "optimal").path
    stroke = wrap(reference + np.array([0.04, -0.03]))  # drawn a little off the optimum
    key(ui, "s")
    assert ui.console.tool.name == "sketch"
    drag(ui, ui.ax_c, list(stroke))
    assert any(line.get_label() == "offer" for line in ui.ax_c.lines), ui.console.message
    assert path_is_free(ui.console.session.scene, ui.console.tool.offer.path)
    assert "enter follows" in ui.console.message
    key(ui, "enter")
    assert ui.console.session.sample_count <= 2  # played, not jumped to
    assert not any(line.get_label() in ("stroke", "offer") for line in ui.ax_c.lines)
    for _ in range(3):  # the figure's timer ticks the console and draws the arm
        ui.inputs.tick()
        np.testing.assert_allclose(ui.c_point.get_data(), wrap(ui.console.session.config)[:, None])
    while ui.console.tool.busy:
        ui.console.tick()
    ui.draw()
    assert ui.console.message == "followed the offered path"
    assert torus_distance(ui.console.session.config, stroke[-1]) < 1e-6  # at the stroke's end
    assert path_is_free(ui.console.session.scene, ui.console.session.samples[1])
    np.testing.assert_allclose(ui.c_point.get_data(), wrap(ui.console.session.config)[:, None])


def test_a_sketch_through_an_obstacle_is_marked(ui):
    start = ui.console.session.config
    key(ui, "s")
    drag(ui, ui.ax_c, [wrap(start + [0.1 * k, -0.02 * k]) for k in range(12)])
    assert "collides at" in ui.console.message
    assert any(line.get_marker() == "x" for line in ui.ax_c.lines)


def test_planner_keys_draw_each_path_in_its_colour_with_its_length(ui):
    key(ui, "4")
    assert ui.console.message.startswith("optimal: ") and "you so far" in ui.console.message
    key(ui, "2")
    lines = {line.get_label(): line for line in ui.ax_c.lines if ":" in line.get_label()}
    assert sorted(label.split(":")[0] for label in lines) == ["optimal", "rrtconnect"]
    assert len({line.get_color() for line in lines.values()}) == 2
    legend = [t.get_text() for t in ui.ax_c.get_legend().get_texts()]
    assert any(t.startswith("optimal: ") and t.endswith(" rad") for t in legend)
    key(ui, "4")  # again: replaces its own path only
    assert sum(":" in line.get_label() for line in ui.ax_c.lines) == 2


def test_environments_change_the_map(ui):
    before = ui.console.session.cmap.occupied.copy()
    key(ui, "n")
    assert "random scene, seed 1" in ui.console.message
    assert not np.array_equal(ui.console.session.cmap.occupied, before)
    assert len(ui.console.session.samples[0]) == 1  # a new scene starts over
    count = len(ui.console.session.scene.obstacles)
    key(ui, "o")
    for vertex in [(1.2, 1.2), (1.5, 1.2), (1.4, 1.5)]:
        mouse(ui, "button_press_event", ui.ax_w, vertex)
    occupied = ui.console.session.cmap.occupied.copy()
    key(ui, "enter")
    assert len(ui.console.session.scene.obstacles) == count + 1
    assert ui.console.session.cmap.occupied.sum() > occupied.sum()
    assert ui.console.message == f"O{count + 1} added"
    labels = {t.get_text() for t in ui.ax_w.texts}
    assert {f"O{k}" for k in range(1, count + 2)} <= labels  # the labels stay after o


def test_dragging_and_deleting_obstacles(ui):
    key(ui, "m")
    obstacle = ui.console.session.scene.obstacles[0]
    centre = np.array(obstacle.representative_point().coords[0])
    drag(ui, ui.ax_w, [centre, centre + [0.0, 0.05], centre + [0.0, 0.1]])
    moved = ui.console.session.scene.obstacles[0]
    assert moved.centroid.y == pytest.approx(obstacle.centroid.y + 0.1, abs=1e-9)
    x, y = ui.ax_w.transData.transform(centre + [0.0, 0.1])
    KeyEvent("key_press_event", ui.figure.canvas, "x", x, y)._process()
    assert len(ui.console.session.scene.obstacles) == 3
    np.testing.assert_array_equal(ui.console.session.cmap.occupied,
                                  compute_cspace(ui.console.session.scene, 128).occupied)


def test_a_replay_draws_the_recording_as_it_was_and_no_controls(ui, tmp_path):
    start = ui.console.session.config
    drag(ui, ui.ax_c, [wrap(start), wrap(start + [0.0, 0.3])])
    ui.console.export()
    record = read_path(tmp_path / "rec.json")
    shown = headless_replay(record)
    np.testing.assert_allclose(shown.c_point.get_data(), wrap(record.theta[0])[:, None])
    assert not any(b.ax.get_visible() for b in shown.inputs.buttons)
    assert not shown.target_entry.ax.get_visible()
    key(shown, "end")
    shown.draw()
    np.testing.assert_allclose(shown.c_point.get_data(), wrap(record.theta[-1])[:, None])
    assert f"sample {len(record.t)}/{len(record.t)}" in shown.status.get_text()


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
    centre = np.array(ui.console.session.scene.obstacles[1].representative_point().coords[0])
    mouse(ui, "button_press_event", ui.ax_w, centre)
    mouse(ui, "motion_notify_event", ui.ax_w, centre + [0.0, 0.02])
    x, y = ui.figure.transFigure.transform((0.5, 0.97))  # above the panes
    MouseEvent("button_release_event", ui.figure.canvas, x, y, button=1)._process()
    assert len(ui.console.session.scene.obstacles) == 3
    assert ui.console.message == "obstacle O2 deleted"


# -- what a new user found in the figure --------------------------------------------------------

def test_no_matplotlib_key_acts_and_other_figures_keep_theirs():
    """Item 1: matplotlib's actions for l, k, L, g, G, p... do not fire; rcParams untouched.

    (``k`` and ``left`` are the figure's own keys now: WASD steering, steering left.)
    """
    import matplotlib
    import matplotlib.pyplot as plt

    keymaps = {k: list(v) for k, v in matplotlib.rcParams.items() if k.startswith("keymap.")}
    ui = OperatorFigure(Console(OperatorSession(load_scene("paper-fig3"), resolution=64)))
    assert ui.figure.canvas.manager.get_window_title() == "cspace-assist: paper-fig3"
    limits = (ui.ax_c.get_xlim(), ui.ax_c.get_ylim())
    for k in ("l", "k", "L", "g", "G", "p", "f", "h", "left", "ctrl+s"):
        KeyEvent("key_press_event", ui.figure.canvas, k)._process()
    assert ui.ax_c.get_yscale() == "linear" and ui.ax_c.get_xscale() == "linear"
    assert (ui.ax_c.get_xlim(), ui.ax_c.get_ylim()) == limits
    assert not any(line.get_visible() for line in ui.ax_c.get_xgridlines())
    assert {k: list(v) for k, v in matplotlib.rcParams.items()
            if k.startswith("keymap.")} == keymaps
    other = plt.figure()
    ax = other.subplots()
    KeyEvent("key_press_event", other.canvas, "l", *ax.transAxes.transform((0.5, 0.5)))._process()
    assert ax.get_yscale() == "log"  # another figure of the process keeps matplotlib's keys
    KeyEvent("key_press_event", ui.figure.canvas, "q")._process()  # q still closes
    assert not plt.fignum_exists(ui.figure.number)
    plt.close("all")


def test_a_mode_key_or_escape_leaves_the_sketch_tool_and_clears_its_marks(ui):
    """Item 3."""
    start = ui.console.session.config
    for leave in ("c", "escape"):
        key(ui, "s")
        drag(ui, ui.ax_c, [wrap(start + [0.0, d]) for d in np.linspace(0, 0.8, 12)])
        assert any(line.get_label() == "stroke" for line in ui.ax_c.lines)
        key(ui, leave)
        assert ui.console.tool.name == "steer"
        assert not any(line.get_label() in ("stroke", "offer") for line in ui.ax_c.lines)
    before = ui.console.session.sample_count
    drag(ui, ui.ax_c, [wrap(start), wrap(start + [0.0, 0.3])])  # steers again
    assert ui.console.session.sample_count > before


def test_typing_in_the_target_box_blits_and_enter_or_escape_gives_the_keys_back(ui):
    """Item 4: no full redraw per keystroke."""
    draws = []
    canvas = ui.figure.canvas
    real_draw = canvas.draw
    canvas.draw = lambda *a, **k: (draws.append(1), real_draw(*a, **k))
    canvas.draw_idle = lambda *a, **k: draws.append(1)
    mouse(ui, "button_press_event", ui.target_entry.ax, (0.5, 0.5))
    assert len(draws) <= 1  # the box's text leaves the static background once
    draws.clear()
    for k in "0.9, 1.1":
        key(ui, k)
    assert ui.target_entry.text == "0.9, 1.1" and draws == []
    key(ui, "escape")
    assert not ui.target_entry.active and ui.console.session.scene.target.xy is None
    key(ui, "t")
    assert ui.console.session.mode == "tip"


def test_a_replay_marks_uncertified_segments_with_crosses(tmp_path):
    record = uncertified_recording(tmp_path)
    shown = headless_replay(record)
    marks = [line for line in shown.ax_c.lines if line.get_marker() == "x"]
    assert len(marks) == 1 and len(marks[0].get_xdata()) == shown.console.uncertified > 0
    shown.console.seek(3.5)
    shown.draw()
    status = shown.status.get_text()
    assert "time  300.0 s" in status and "NOT certified" in status
    assert "--skip-idle" in CliRunner().invoke(app, ["replay", "--help"]).stdout


def test_names_titles_legends_and_coordinates(ui):
    """Item 7: stable obstacle names, the target box after n, unclipped legends, toolbar text."""
    key(ui, "m")
    ui.console.edit(lambda session: session.delete_obstacle(1))
    ui.draw()
    assert ui.console.message == "obstacle O2 deleted"
    assert {t.get_text() for t in ui.ax_w.texts} & {"O1", "O2", "O3", "O4"} == {"O1", "O3", "O4"}
    ui.console.edit(lambda session: session.move_obstacle(1, np.array([0.0, 0.01])))
    assert ui.console.message == "obstacle O3 moved"
    commands.type_target(ui.console, "0.2, 1.4")
    ui.draw()
    assert ui.target_entry.text == "0.2, 1.4"
    key(ui, "n")
    assert ui.target_entry.text == ""
    ui.figure.canvas.draw()
    inside = ui.figure.bbox
    for ax in (ui.ax_w, ui.ax_c):
        box = ax.get_legend().get_window_extent()
        assert box.x0 >= inside.x0 and box.x1 <= inside.x1, (ax, box, inside)
    text = ui.ax_c.format_coord(1.0, 2.0)
    assert text.startswith("θ1=1.000, θ2=2.000 rad; tip at (")


def test_a_three_link_arm_is_steered_in_the_slice_at_its_theta3():
    scene = load_scene("three-link-demo")
    session = OperatorSession(scene, step=0.02)
    ui = headless(session, 32)
    start = session.config
    drag(ui, ui.ax_c, [wrap(start[:2]), wrap(start[:2] + [0.0, 0.2])])
    assert session.config[1] > start[1] + 0.1 and session.config[2] == start[2]
    elbow_to_wrist = joints_from_config(scene.arm, session.config)[2]
    mouse(ui, "button_press_event", ui.ax_w, elbow_to_wrist)  # the wrist: joint 3
    mouse(ui, "motion_notify_event", ui.ax_w, elbow_to_wrist + [0.3, -0.4])
    mouse(ui, "button_release_event", ui.ax_w, elbow_to_wrist + [0.3, -0.4])
    assert session.config[2] != start[2]
    from cspace_assist.apps.plotting import cspace_slice

    shown = ui.ax_c.images[0].get_array()
    np.testing.assert_array_equal(shown, cspace_slice(session.cmap, session.config).T)
    # The T star says which theta3 the target needs; the wheel turns theta3, the title follows.
    target = [line.get_label() for line in ui.ax_c.lines if line.get_label().startswith("T")]
    assert target == [f"T, θ3 = {scene.target.config[2] % (2 * np.pi):.2f}"]
    title = ui.cspace_title
    x, y = ui.ax_c.transData.transform((1.0, 1.0))
    for _ in range(4):
        MouseEvent("scroll_event", ui.figure.canvas, x, y, step=1)._process()
    assert ui.console.session.mode == "cspace" and ui.cspace_title != title
    h = 2 * np.pi / session.cmap.resolution
    centre = (np.floor(session.config[2] % (2 * np.pi) / h) + 0.5) * h
    assert ui.cspace_title.endswith(f"slice at θ3 = {centre:.2f} rad")
    assert f"θ3 {session.config[2] % (2 * np.pi):4.2f}" in ui.status.get_text()
    assert path_is_free(scene, session.samples[1])


@pytest.mark.parametrize(("name", "resolution", "keys"), [
    ("three-link-demo", 64, "]]]]]][[[[[[[[]]]"), ("four-link-demo", 32, "]]p]][[p[")])
def test_slices_blitted_as_theta3_turns_are_what_a_full_drawing_gives(name, resolution, keys):
    """Brackets turn theta3 over new slices and back over slices drawn before (their title
    lines put back from the pixels kept), and for four links p shows another pair (a title of
    another shape): the canvas, never drawn in full, is at every step what a full drawing of
    a second figure in the same state gives, pixel for pixel."""
    figures = [headless(OperatorSession(load_scene(name), step=0.05), resolution)
               for _ in range(2)]
    ui, full = figures
    ui.status_line.interval = 1e9  # the status line as it was drawn: only the slices change
    titles = []
    for key in keys:
        for figure in figures:
            KeyEvent("key_press_event", figure.figure.canvas, key)._process()
            release(figure, key)
        titles.append(ui.cspace_title)
        full.status.set_text(ui.status_line.drawn[0])  # the text the canvas shows
        full.figure.canvas.draw()
        np.testing.assert_array_equal(np.asarray(ui.figure.canvas.buffer_rgba()),
                                      np.asarray(full.figure.canvas.buffer_rgba()))
    assert len(set(titles)) >= 4 and titles[-1] in titles[:-1]  # new slices, then old ones


def release(ui, k):
    KeyEvent("key_release_event", ui.figure.canvas, k)._process()


def test_the_status_line_is_drawn_at_most_every_interval_and_as_it_stands_at_a_drag_end(ui):
    ui.status_line.interval = 1e9  # within the drag, nothing is due but a new message
    strip = ui.status_line.strip.get_window_extent()
    rows = slice(int(ui.figure.bbox.height - strip.y1), int(ui.figure.bbox.height - strip.y0))

    def status_pixels():
        return np.asarray(ui.figure.canvas.buffer_rgba())[rows].copy()

    start = wrap(ui.console.session.config)
    mouse(ui, "button_press_event", ui.ax_c, start)
    mouse(ui, "motion_notify_event", ui.ax_c, start + [0.05, 0.0])
    before = status_pixels()
    for k in range(2, 8):
        mouse(ui, "motion_notify_event", ui.ax_c, start + [0.05 * k, 0.0])
    text = ui.status.get_text()
    assert f"length {ui.console.session.path_length:7.3f} rad" in text  # the artist says it now
    np.testing.assert_array_equal(status_pixels(), before)  # the canvas at the next interval
    mouse(ui, "button_release_event", ui.ax_c, start + [0.35, 0.0])
    assert not np.array_equal(status_pixels(), before)
    # What the blits left on the canvas is what a full drawing of the figure gives.
    blitted = np.asarray(ui.figure.canvas.buffer_rgba()).copy()
    ui.figure.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(ui.figure.canvas.buffer_rgba()))


def test_the_window_title_follows_a_new_random_scene():
    import matplotlib.pyplot as plt

    ui = OperatorFigure(Console(OperatorSession(load_scene("open"), resolution=64)))
    try:
        manager = ui.figure.canvas.manager
        assert manager.get_window_title() == "cspace-assist: open"
        key(ui, "n")
        assert ui.console.session.scene.name != "open"
        assert manager.get_window_title() == f"cspace-assist: {ui.console.session.scene.name}"
    finally:
        plt.close(ui.figure)


def test_the_cspace_image_gives_the_toolbar_no_value_readout(ui):
    assert not any(a.get_mouseover() for a in ui.ax_c.get_children())


def test_the_sensing_view_has_a_legend_and_counts_the_sensed_obstacles():
    from cspace_assist.core.scene import Information

    scene = load_scene("paper-fig3").replace(information=Information("proximity", 0.15))
    ui = headless(OperatorSession(scene, step=0.02), 64)
    labels = [t.get_text() for t in ui.ax_c.get_legend().get_texts()]
    assert {"fog: not known", "known free", "known blocked"} <= set(labels)
    known = ui.console.session.known
    sensed = sum(1 for o in scene.obstacles if known.sensed.intersection(o).area > 0)
    assert ui.ax_w.get_title() == f"W-space: {sensed} of 4 obstacles sensed"
    start = ui.console.session.config
    drag(ui, ui.ax_c, [wrap(start), *np.linspace(wrap(start), wrap(start + [1.2, 0.0]), 40)])
    known = ui.console.session.known
    after = sum(1 for o in scene.obstacles if known.sensed.intersection(o).area > 0)
    assert ui.ax_w.get_title() == f"W-space: {after} of 4 obstacles sensed"


def test_quick_presses_of_an_arrow_key_are_one_update_each():
    # A window may hand over several presses at once; each is one update (the rate limit is
    # for the timer's ticks while a key is held).
    session = OperatorSession(load_scene("open"), step=0.02)
    ui = headless(session, 64)
    start = session.config
    for _ in range(3):
        KeyEvent("key_press_event", ui.figure.canvas, "up")._process()
        KeyEvent("key_release_event", ui.figure.canvas, "up")._process()
    assert session.sample_count == 4
    assert session.config[1] == pytest.approx(start[1] + 0.06)


def test_the_three_link_overview_shows_every_slice_and_follows_theta3():
    from cspace_assist.apps.plotting import OVERVIEW_SLICES, overview_angles

    session = OperatorSession(load_scene("three-link-demo"), step=0.05)
    ui = headless(session, 32)
    cmap = session.cmap
    assert len(ui.overview.ax_slices) == OVERVIEW_SLICES and ui.overview.ax_strip is not None
    for ax, theta3 in zip(ui.overview.ax_slices, overview_angles(cmap.resolution), strict=True):
        cell = int(theta3 / (2 * np.pi / 32))
        np.testing.assert_array_equal(ax.images[0].get_array(), cmap.occupied[:, :, cell].T)
    # The strip: each theta3 cell's share of blocked cells, counted here from the map.
    (strip,) = ui.overview.ax_strip.collections
    heights = strip.get_paths()[0].vertices[:, 1]
    assert heights.max() == pytest.approx(cmap.occupied.mean(axis=(0, 1)).max())
    for _ in range(20):  # theta3 up by 1 rad: the frame moves to the nearest slice
        key(ui, "]")
        KeyEvent("key_release_event", ui.figure.canvas, "]")._process()
    here = wrap(session.config)
    nearest = int(np.argmin(np.abs(short_difference(here[2], overview_angles(cmap.resolution)))))
    frame = ui.overview.slice_frame.get_bbox()
    assert ui.overview.ax_slices[nearest].get_position().x0 == pytest.approx(frame.x0 + 0.003)
    marks = ui.figure.transFigure.transform(ui.overview.slice_marks.get_xydata())  # display pixels
    for ax, mark in zip(ui.overview.ax_slices, marks, strict=True):  # the C-point in every slice
        np.testing.assert_allclose(ax.transData.inverted().transform(mark), here[:2])
    assert ui.overview.strip_mark.get_xdata()[0] == pytest.approx(here[2])
    two = headless(OperatorSession(load_scene("open")), 32)
    assert two.overview is None


def test_a_bracket_released_under_its_tk_name_is_let_go():
    # Tk's backend names the key "]" when it is pressed and "bracketright" when let go: the
    # figure gives the console one name, or the held key would turn theta3 on every tick.
    session = OperatorSession(load_scene("three-link-demo"), step=0.02)
    ui = headless(session, 32)
    key(ui, "]")
    assert ui.console.steering.held == {"]"}
    KeyEvent("key_release_event", ui.figure.canvas, "bracketright")._process()
    assert ui.console.steering.held == set() and not ui.console.view().ticking


def test_a_held_keys_autorepeat_steers_at_the_consoles_rate_not_the_keyboards():
    """X's autorepeat sends a release and a press of the same instant 25 times a second: the
    key stays held and steers at the console's ticks, with no move or draw of its own; the
    ticks keep to the console's rate (the timer waits the period less the tick's time)."""
    from types import SimpleNamespace

    from cspace_assist.operators.hand import SimulatedClock

    clock = SimulatedClock()
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(load_scene("open"), step=0.02,
                                                resolution=64, clock=clock), clock=clock),
                        figure)
    canvas = figure.canvas
    canvas.draw()

    def event(kind, time_ms):
        KeyEvent(kind, canvas, "right", guiEvent=SimpleNamespace(time=time_ms))._process()

    event("key_press_event", 1000)  # a fresh press: one move at once, and the clock runs
    start = ui.console.session.config.copy()
    assert ui.console.session.sample_count == 2 and ui.inputs.ticking
    for k in range(1, 26):  # a second of autorepeat, and the console's ticks at 20 a second
        event("key_release_event", 1000 + 40 * k)
        event("key_press_event", 1000 + 40 * k)
        if k % 2 == 0:
            clock.now += 0.08
            ui.inputs.tick()
    moves = ui.console.session.sample_count - 2
    # One a tick from the keyboard's repeat delay on (ticks at 0.08 k s, k >= 4), none from
    # the 25 repeated presses.
    assert moves == sum(0.08 * k >= KEY_REPEAT_DELAY_S for k in range(1, 13)) == 9
    assert ui.console.session.config[0] == pytest.approx(start[0] + 0.02 * moves)
    assert "right" in ui.console.steering.held
    assert 1 <= ui.inputs.timer.interval <= 50
    event("key_release_event", 3000)  # let go for good: the next tick stops the clock
    ui.inputs.tick()
    assert not ui.inputs.ticking and "right" not in ui.console.steering.held


@pytest.mark.parametrize("name", ["paper-fig3", "three-link-maze", "four-link-demo"])
def test_the_axes_under_the_pointer_are_matplotlibs_answer(name):
    """The figure finds the axes under an event by their boxes: the same as matplotlib's own
    ``FigureCanvasBase.inaxes`` (the axes' patches through their transforms) everywhere."""
    from matplotlib.backend_bases import FigureCanvasBase

    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(OperatorSession(load_scene(name), resolution=16)), figure)
    canvas = figure.canvas
    canvas.draw()
    width, height = canvas.get_width_height()
    found = 0
    for x in np.linspace(0.5, width - 0.5, 41):
        for y in np.linspace(0.5, height - 0.5, 29):
            ours = canvas.inaxes((x, y))
            assert ours is FigureCanvasBase.inaxes(canvas, (x, y)), (x, y)
            found += ours is not None
    assert found > 300 and canvas.inaxes == ui.inputs.axes_under


def test_a_long_message_is_shortened_to_the_window_and_printed_whole(ui, capsys):
    long = "sketch: " + "a message that goes on and on " * 10 + "to its end"
    ui.console.say(long)
    ui.draw(now=True)
    shown = ui.status.get_text()
    assert shown.endswith("…") and long[:30] in shown
    width = ui.figure.get_figwidth() * 72  # points; the line's glyphs at its font's width
    assert len(shown) * 10 * 0.6 <= 0.92 * width + 10 * 0.6
    assert long in capsys.readouterr().err


def test_without_a_display_the_suggested_command_works_for_moving_and_five_link_scenes(
        monkeypatch, tmp_path):
    """draw and replay suggested commands that refuse moving and five- or six-link scenes."""
    import json
    import re

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    five = tmp_path / "five.json"
    five.write_text(json.dumps({"format": "cspace-assist/scene@2", "name": "five", "arm": {
        "links": [0.5, 0.4, 0.3, 0.3, 0.2], "link_radius": 0.0}, "obstacles": [],
        "start": {"theta": [0.0] * 5}, "target": {"theta": [1.0, 0.2, 0.0, 0.0, 0.0]}}))
    for scene in ("moving-gate", str(five)):
        said = CliRunner().invoke(app, ["draw", scene]).stderr
        command = re.search(r"`cspace-assist (.*?)`", said).group(1).split()
        command = [str(tmp_path / "out.json") if a == "FILE.json" else
                   str(tmp_path / "out.png") if a == "FILE.png" else "1.5" if a == "SECONDS"
                   else a for a in command]
        assert CliRunner().invoke(app, command).exit_code == 0, (scene, command)


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_the_last_step_of_a_held_key_is_drawn_with_its_status_line():
    """The status line is drawn at most every `status_interval` while the arm moves; the
    step after which the clock stops (the key let go) is drawn whole."""
    clock = _Clock()
    session = OperatorSession(load_scene("three-link-demo"), clock=clock)
    ui = headless(session, 32, clock=clock)
    ui.status_line.interval = 1e9  # never due while moving: only the last step may draw it
    key(ui, "]")
    for _ in range(6):  # held past the repeat delay: the ticks step on
        clock.now += 0.1
        ui.inputs.tick()
    assert session.sample_count > 2
    KeyEvent("key_release_event", ui.figure.canvas, "]")._process()
    ui._settle._on_timer()  # the released key's one-shot timer, as a window runs it
    theta3 = f"θ3 {session.config[2] % (2 * np.pi):4.2f}"
    assert theta3 in ui.status.get_text() and ui.status_line.drawn[0] == ui.status.get_text()


def test_a_tapped_key_draws_its_status_line_once_its_interval_is_over():
    clock = _Clock()
    session = OperatorSession(load_scene("three-link-demo"), clock=clock)
    ui = headless(session, 32, clock=clock)
    for _ in range(2):  # two taps: the first's status line was due, the second's waits
        key(ui, "]")
        KeyEvent("key_release_event", ui.figure.canvas, "]")._process()
        clock.now += 0.01
    theta3 = f"θ3 {session.config[2] % (2 * np.pi):4.2f}"
    assert theta3 in ui.status.get_text() and theta3 not in ui.status_line.drawn[0]
    ui._settle._on_timer()  # the one-shot timer of the released key, as a window runs it
    assert ui.status_line.drawn[0] == ui.status.get_text()
    blitted = np.asarray(ui.figure.canvas.buffer_rgba()).copy()
    ui.figure.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(ui.figure.canvas.buffer_rgba()))


def test_in_a_moving_world_the_c_point_is_drawn_over_the_start_mark():
    ui = headless(OperatorSession(load_scene("moving-gate")), 64)
    (start_mark,) = [line for line in ui.ax_c.lines if line.get_label() == "S"]
    order = sorted(ui.blit._artists, key=lambda a: a.get_zorder())
    assert start_mark in order and ui.c_point in order  # both drawn each frame
    assert order.index(ui.c_point) > order.index(start_mark)


def test_a_closed_window_is_the_interface_closing(tmp_path):
    from matplotlib.backend_bases import CloseEvent

    c = Console(OperatorSession(load_scene("open"), step=0.02, resolution=32),
                recording=RecordingPolicy(tmp_path / "win.json", autosave=True))
    figure = Figure()
    FigureCanvasAgg(figure)
    OperatorFigure(c, figure)
    start = c.session.config
    c.press("cspace", wrap(start))
    c.drag("cspace", wrap(start + [0.0, 0.04]))
    c.release("cspace")
    CloseEvent("close_event", figure.canvas)._process()
    assert c.closed and (tmp_path / "win.traj.json").exists()
