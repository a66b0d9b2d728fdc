"""The operator's figure under incomplete information: fog, sensed obstacles, known fraction."""

import numpy as np
import pytest
from matplotlib.colors import to_rgba_array
from test_figure import drag, headless, key
from typer.testing import CliRunner

from cspace_assist import load_scene
from cspace_assist.apps.cli import app
from cspace_assist.apps.plotting import KNOWN_COLOURS, known_image
from cspace_assist.core.collision import are_free
from cspace_assist.core.cspace_map import cell_centres
from cspace_assist.core.scene import Information
from cspace_assist.core.torus import wrap
from cspace_assist.operators.session import OperatorSession

PROXIMITY = Information("proximity", 0.15)


def fog_ui(information=PROXIMITY, **options):
    session = OperatorSession(load_scene("paper-fig3").replace(information=information),
                              step=0.02, resolution=128)
    ui = headless(session, None, **options)
    ui.known_interval = 0.0  # draw what is known at every event
    return ui


def cells_of_colour(ui, colour):
    """Count the cells of the C-space image drawn in ``colour`` (one of KNOWN_COLOURS)."""
    rgba = (to_rgba_array([colour])[0] * 255).round()
    return int((ui.ax_c.images[0].get_array() == rgba).all(axis=-1).sum())


def obstacle_patches(ui):
    return [p for p in ui.ax_w.patches if (p.get_gid() or "").startswith("obstacle-")]


def test_the_fog_lifts_where_the_arm_goes_and_the_blitted_canvas_is_the_full_drawing():
    ui = fog_ui()
    fog_before = cells_of_colour(ui, KNOWN_COLOURS[0])
    assert obstacle_patches(ui) == []  # W-space shows only what was sensed
    start = wrap(ui.console.session.config)
    # Toward the obstacles below and right of the start: proximity senses them on the way.
    drag(ui, ui.ax_c, [start] + [wrap(start + [0.06 * k, 0.04 * k]) for k in range(1, 25)])
    known = ui.console.session.known
    assert cells_of_colour(ui, KNOWN_COLOURS[0]) < fog_before
    np.testing.assert_array_equal(ui.ax_c.images[0].get_array(), known_image(known))
    assert (known.state == 1).any() and not known.sensed.is_empty
    assert ui.sensed.get_path().vertices.size > 0
    assert f"known {100 * known.known_fraction:4.1f}%" in ui.status.get_text()
    # What the blits left on the canvas is what a full drawing of the figure gives.
    blitted = np.asarray(ui.figure.canvas.buffer_rgba()).copy()
    ui.figure.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(ui.figure.canvas.buffer_rgba()))


def test_what_the_figure_shows_as_known_holds_in_the_world():
    ui = fog_ui(Information("tactile"))
    start = wrap(ui.console.session.config)
    drag(ui, ui.ax_c, [start] + [wrap(start + [0.08 * k, 0.0]) for k in range(1, 20)])
    assert ui.console.session.moves_refused > 0  # it ran into the obstacle, and felt it
    state = ui.console.session.known.state
    scene = ui.console.session.scene
    centres = cell_centres(state.shape[0])
    for value, free in ((0, True), (1, False)):
        cells = np.argwhere(state == value)
        assert len(cells), value
        assert (are_free(scene, centres[cells]) == free).all()


def test_show_world_draws_the_obstacles_faintly_and_unnamed():
    ui = fog_ui(show_world=True)
    faint = obstacle_patches(ui)
    assert len(faint) == len(ui.console.session.scene.obstacles)
    assert all(p.get_alpha() < 0.5 for p in faint)
    assert not [t for t in ui.ax_w.texts if t.get_text().startswith("O")]


def test_complete_information_draws_the_map_as_before():
    ui = fog_ui(Information())
    assert ui.sensed is None and "known" not in ui.status.get_text()
    assert len(obstacle_patches(ui)) == len(ui.console.session.scene.obstacles)
    np.testing.assert_array_equal(ui.ax_c.images[0].get_array(), ui.console.session.cmap.occupied.T)


def test_a_new_random_scene_keeps_the_information_model():
    ui = fog_ui()
    key(ui, "n")
    assert ui.console.session.scene.information == PROXIMITY
    assert ui.console.session.known.known_fraction < 0.5


@pytest.mark.parametrize(("args", "says"), [
    (["--sensor", "sonar"], "--sensor must be one of complete, tactile, proximity"),
    (["--sensor", "tactile", "--range", "0.1"], "--range is the proximity sensors' range"),
    (["--sensor", "proximity", "--range", "-1"], "proximity needs a range in (0, 10000]"),
    (["--range", "0.2"], "--range is the proximity sensors' range"),
])
def test_draw_refuses_bad_sensing_options_in_one_line(args, says):
    result = CliRunner().invoke(app, ["draw", "paper-fig3", *args])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and says in lines[0], result.stderr
