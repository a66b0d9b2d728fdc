"""The image of cells against matplotlib's own image: the same pixels, drawn by indexing."""

import io

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cspace_assist.apps.cell_image import CellImage, show_cells

SQUARE = (0.0, 2 * np.pi, 0.0, 2 * np.pi)


def pixels(size, dpi, cells, draw, limits=(0.0, 2 * np.pi)):
    """Return the canvas of a figure whose left pane shows ``cells`` drawn by ``draw``."""
    figure = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(figure)
    ax = figure.add_subplot(121)
    image = draw(ax)
    ax.set_xlim(*limits)
    ax.set_ylim(*limits)
    ax.set_aspect("equal")
    figure.canvas.draw()
    return np.asarray(figure.canvas.buffer_rgba()).copy(), image, figure


@pytest.mark.parametrize(("size", "dpi", "n", "limits"), [
    ((12, 6.4), 100, 128, (0.0, 2 * np.pi)),
    ((5, 5), 100, 512, (0.0, 2 * np.pi)),
    ((7.3, 4.1), 80, 37, (0.0, 2 * np.pi)),
    ((12, 6.4), 137, 64, (1.0, 4.5)),  # zoomed in: the image clipped to the axes
])
def test_cells_are_drawn_as_matplotlib_draws_them(size, dpi, n, limits):
    rng = np.random.default_rng(n)
    blocked = rng.random((n, n)) < 0.3
    colours = rng.integers(0, 256, (n, n, 4), dtype=np.uint8)
    colours[..., 3] = 255
    for cells, style in ((blocked, {"cmap": "Greys", "vmin": 0, "vmax": 1.25}), (colours, {})):
        theirs, _, _ = pixels(size, dpi, cells, lambda ax, c=cells, s=style: ax.imshow(
            c, origin="lower", extent=SQUARE, interpolation="nearest", **s), limits)
        ours, image, _ = pixels(size, dpi, cells, lambda ax, c=cells, s=style: show_cells(
            ax, c, SQUARE, **s), limits)
        assert isinstance(image, CellImage)
        np.testing.assert_array_equal(ours, theirs)
    theirs, _, _ = pixels(size, dpi, blocked, lambda ax: ax.imshow(
        blocked, origin="upper", extent=SQUARE, interpolation="nearest"), limits)
    ours, _, _ = pixels(size, dpi, blocked, lambda ax: ax.add_image(_upper(ax, blocked)), limits)
    np.testing.assert_array_equal(ours, theirs)


def _upper(ax, cells):
    image = CellImage(ax, origin="upper", extent=SQUARE)
    image.set_data(cells)
    image.set_clip_path(ax.patch)
    return image


def test_new_cells_and_colour_limits_are_drawn_and_files_are_written():
    rng = np.random.default_rng(1)
    first, second = rng.random((32, 32)) < 0.5, rng.random((32, 32)) < 0.5
    _, image, figure = pixels((6, 4), 100, first, lambda ax: show_cells(
        ax, first, SQUARE, cmap="Greys", vmin=0, vmax=1.25))
    image.set_data(second)
    figure.canvas.draw()
    expected, _, _ = pixels((6, 4), 100, second, lambda ax: show_cells(
        ax, second, SQUARE, cmap="Greys", vmin=0, vmax=1.25))
    np.testing.assert_array_equal(np.asarray(figure.canvas.buffer_rgba()), expected)
    image.set_clim(0, 4)  # lighter greys: the colours are made again
    figure.canvas.draw()
    assert not np.array_equal(np.asarray(figure.canvas.buffer_rgba()), expected)
    for kind in ("pdf", "svg"):  # a magnifying renderer: drawn as matplotlib draws it
        out = io.BytesIO()
        figure.savefig(out, format=kind)
        assert out.getvalue()
