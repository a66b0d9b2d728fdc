"""The view's panes: what each pane shows, against the map computed afresh and the figure."""

import numpy as np
import pytest
import shapely

from cspace_assist import compute_cspace, load_scene
from cspace_assist.core.arm import joints_from_config
from cspace_assist.core.cspace_map import slice_cells
from cspace_assist.core.scene import Information
from cspace_assist.core.scene_io import parse_information
from cspace_assist.operators.console import Console, TrialLock
from cspace_assist.operators.hand import SimulatedClock
from cspace_assist.operators.session import OperatorSession
from cspace_assist.operators.view import OVERVIEW_SLICES, overview_angles
from cspace_assist.operators.world import WARNING_HORIZON_S, WarningShade


def cell(angle, n):
    return int(np.floor(np.mod(angle, 2 * np.pi) / (2 * np.pi / n))) % n


def test_a_two_link_pane_is_the_whole_map_and_read_only():
    scene = load_scene("paper-fig3")
    view = Console(OperatorSession(scene, resolution=128)).view()
    np.testing.assert_array_equal(view.cspace.cells, compute_cspace(scene, 128).occupied)
    assert view.cspace.cells.dtype == np.int8 and view.overview is None
    with pytest.raises(ValueError):
        view.cspace.cells[0, 0] = 0
    np.testing.assert_allclose(view.targets, [scene.target.config])
    np.testing.assert_allclose(view.world.joints, joints_from_config(scene.arm,
                                                                     scene.start.config))
    assert view.world.names == ("O1", "O2", "O3", "O4")


def test_a_three_link_pane_is_the_slice_through_the_arm_and_follows_the_wheel_and_p():
    scene = load_scene("three-link-demo")
    session = OperatorSession(scene, resolution=32)
    console = Console(session)
    occupied = compute_cspace(scene, 32).occupied
    for _ in range(12):  # the wheel: theta3 through a few cells
        console.scroll("cspace", 1)
        q = session.config
        view = console.view()
        np.testing.assert_array_equal(view.cspace.cells, occupied[:, :, cell(q[2], 32)])
    console.key("p")  # theta2 and theta3 shown, through theta1
    view = console.view()
    q = session.config
    assert view.cspace.shown == (1, 2)
    np.testing.assert_array_equal(view.cspace.cells, occupied[cell(q[0], 32), :, :])
    overview = view.overview
    assert overview.turned == 0 and overview.cells.shape == (OVERVIEW_SLICES, 32, 32)
    for k, angle in enumerate(overview.angles):
        np.testing.assert_array_equal(overview.cells[k], occupied[cell(angle, 32), :, :])
    np.testing.assert_allclose(overview.angles, overview_angles(32))
    np.testing.assert_allclose(overview.strip, occupied.mean(axis=(1, 2)))


def test_a_moving_worlds_pane_is_the_map_of_now_with_its_shade():
    scene = load_scene("moving-gate")
    clock = SimulatedClock()
    console = Console(OperatorSession(scene, clock=clock, resolution=64), clock=clock,
                      trial=TrialLock(("cspace",), "Trial 1", 60.0))
    console.start()
    for t in (0.5, 2.5, 4.0):
        clock.now = t
        console.tick()
        view = console.view()
        np.testing.assert_array_equal(view.cspace.cells, compute_cspace(scene.at(t),
                                                                        64).occupied)
        cmap = console.session.cmap  # the shade, made afresh: the cells of the next second
        np.testing.assert_array_equal(view.cspace.shade, WarningShade().cells(
            scene, t, WARNING_HORIZON_S, cmap.resolution, cmap.occupied))
        placed = scene.at(t).obstacles
        assert all(shapely.equals_exact(a, b, 1e-9)
                   for a, b in zip(view.world.obstacles, placed, strict=True))
    console.shade = False  # a condition without the shade: not in the view
    clock.now = 5.0
    console.tick()
    assert console.view().cspace.shade is None


def test_with_incomplete_information_the_pane_is_what_is_known():
    scene = load_scene("paper-fig3").replace(information=parse_information("tactile"))
    session = OperatorSession(scene, resolution=64)
    console = Console(session)
    for _ in range(20):
        console.key("right")
    view = console.view()
    known = session.known
    np.testing.assert_array_equal(view.cspace.cells, known.state)
    assert (view.cspace.cells == -1).any() and (view.cspace.cells == 0).any()
    assert view.world.obstacles == (known.sensed,) and view.world.names == ()


@pytest.mark.parametrize("panes, shown", [
    (("wspace",), {"world"}),
    (("wspace", "cspace"), {"world", "cspace"}),
    (("wspace", "cspace", "overview"), {"world", "cspace", "overview"})])
def test_a_condition_sends_only_the_panes_it_shows(panes, shown):
    scene = load_scene("three-link-demo")
    console = Console(OperatorSession(scene, resolution=32),
                      trial=TrialLock(("cspace", "joint", "tip"), "Trial 1", 60.0, panes))
    view = console.view()
    sent = {name for name in ("world", "cspace", "overview") if getattr(view, name) is not None}
    assert sent == shown and view.panes == tuple(
        {"world": "wspace"}.get(p, p) for p in ("world", "cspace", "overview") if p in shown)


def test_the_figure_draws_the_views_pane():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure

    scene = load_scene("three-link-demo")
    session = OperatorSession(scene, resolution=32)
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(session), figure)
    figure.canvas.draw()
    for _ in range(5):
        ui.console.scroll("cspace", 1)
    ui.draw()
    drawn = np.asarray(ui.ax_c.images[0].get_array())  # the occupancy, rows along theta2
    cells = ui.console.view(since=0).cspace.cells
    np.testing.assert_array_equal(drawn.astype(bool), cells.T.astype(bool))
    assert slice_cells(compute_cspace(scene, 32).occupied, session.config).shape == cells.shape


def test_a_console_shows_the_panes_it_is_given_and_refuses_an_unknown_one():
    session = OperatorSession(load_scene("three-link-demo"), resolution=16)
    view = Console(session, panes=("wspace", "cspace")).view()
    assert view.panes == ("wspace", "cspace") and view.overview is None
    assert view.cspace is not None and view.world is not None
    with pytest.raises(ValueError, match="not a pane: \\['map'\\]"):
        Console(session, panes=("cspace", "map"))


class _ViewOnly:
    """A console whose session cannot be reached: an interface gets its inputs and views only."""

    def __init__(self, console):
        self._console = console

    def __getattr__(self, name):
        if name == "session":
            raise AssertionError("the interface reached past the view into the session")
        return getattr(self._console, name)


@pytest.mark.parametrize("scene", ["paper-fig3", "three-link-demo", "four-link-demo",
                                   "moving-gate", "fog"])
def test_the_figure_draws_from_views_alone_and_its_blits_are_the_full_drawing(scene):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure

    if scene == "fog":
        loaded = load_scene("three-link-demo").replace(
            information=Information("proximity", 0.2))
    else:
        loaded = load_scene(scene)
    clock = SimulatedClock()
    session = OperatorSession(loaded, resolution=32, step=0.05, clock=clock)
    console = Console(session, clock=clock)
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(_ViewOnly(console), figure)
    figure.canvas.draw()
    ui.known_interval = 0.0
    if loaded.moving:
        console.key("space")  # a moving world waits for space
    start = session.config.copy()
    for k in range(1, 12):  # a drag in C-space, and theta3 turned on the way
        clock.now += 0.05
        console.tick()
        goal = start.copy()
        goal[:2] += 0.05 * k
        if k == 1:
            console.press("cspace", goal[:2])
        else:
            console.drag("cspace", goal[:2])
        if loaded.arm.dof >= 3 and k % 4 == 0:
            console.scroll("cspace", 1)
        ui.draw()
    console.release("cspace")
    ui.draw(now=True)
    assert session.sample_count > 1  # it moved
    blitted = np.asarray(figure.canvas.buffer_rgba()).copy()
    figure.canvas.draw()
    np.testing.assert_array_equal(blitted, np.asarray(figure.canvas.buffer_rgba()))


def test_with_incomplete_information_the_overview_shows_only_what_is_known():
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from cspace_assist.apps.figure import OperatorFigure

    scene = load_scene("three-link-demo").replace(
        information=Information("proximity", 0.2))
    session = OperatorSession(scene, resolution=32)
    figure = Figure(figsize=(12, 6.4))
    FigureCanvasAgg(figure)
    ui = OperatorFigure(Console(session), figure)
    known = session.known.state == 1
    whole = compute_cspace(scene, 32).occupied
    for ax, angle in zip(ui.overview.ax_slices, overview_angles(32), strict=True):
        drawn = np.asarray(ax.images[0].get_array()).T.astype(bool)
        np.testing.assert_array_equal(drawn, known[:, :, cell(angle, 32)])
    assert known.sum() < whole.sum()  # the whole map would show more than is known
