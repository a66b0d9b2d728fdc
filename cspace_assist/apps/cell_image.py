"""An image of cells drawn at the screen's pixels by indexing, for maps redrawn often.

matplotlib draws an image by resampling it through Agg at every draw: 3 to 4 ms for a
128 x 128 C-space slice in a 420-pixel pane, most of a new slice's redraw when theta3 turns.
A map of cells needs no filter: each screen pixel takes the colour of the cell under its
centre. `CellImage` colours the cells once per `set_data` and picks each pixel row's and
column's cell by index (about a tenth of the time); where a renderer magnifies images (vector
files), it draws as matplotlib does.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.image import AxesImage
from matplotlib.transforms import Bbox, IdentityTransform, TransformedBbox

__all__ = ["CellImage", "show_cells"]


class CellImage(AxesImage):
    """An `AxesImage` of cells, nearest-neighbour, drawn by indexing its colours.

    Parameters as `AxesImage`; the interpolation is ``"nearest"``.
    """

    def __init__(self, ax: Any, **kwargs: Any):
        super().__init__(ax, interpolation="nearest", **kwargs)
        self._cell_colours: np.ndarray | None = None

    def set_data(self, A: Any) -> None:  # noqa: N803 (matplotlib's name)
        """Set the cells: (N, M) values for the colour map, or (N, M, 3 or 4) colours."""
        super().set_data(A)
        self._cell_colours = None

    def changed(self) -> None:
        """Forget the cells' colours when the colour map or its limits change."""
        super().changed()
        self._cell_colours = None

    def make_image(self, renderer: Any, magnification: float = 1.0,
                   unsampled: bool = False) -> tuple[Any, float, float, Any]:
        """Return the pixels of the image within its clip box, (H, W, 4) uint8, and their place.

        Each pixel takes the colour of the cell under its centre; the pixel box is rounded
        as matplotlib rounds it, so the image meets the axes' edges as an `AxesImage` does.
        """
        if unsampled or magnification != 1.0:
            return super().make_image(renderer, magnification, unsampled)
        x0, x1, y0, y1 = self.get_extent()
        box = TransformedBbox(Bbox([[x0, y0], [x1, y1]]), self.get_transform())
        clip = ((self.get_clip_box() or self.axes.bbox) if self.get_clip_on()
                else self.get_figure(root=True).bbox)
        shown = Bbox.intersection(box, clip)
        if shown is None:
            return None, 0, 0, None
        left, right = np.floor(shown.x0 + 0.5), np.floor(shown.x1 + 0.5 + 1e-8)
        bottom, top = np.ceil(shown.y0 - 0.5 - 1e-8), np.ceil(shown.y1 - 0.5)
        if right <= left or top <= bottom:
            return None, 0, 0, None
        colours = self._colours()
        rows, columns = colours.shape[:2]
        # The cell under each pixel centre; the box's x0 is the extent's left, its y0 the
        # bottom (rows counted from the bottom for origin "lower", from the top otherwise).
        across = (left + np.arange(int(right - left)) + 0.5 - box.x0) / box.width
        up = (bottom + np.arange(int(top - bottom)) + 0.5 - box.y0) / box.height
        column = np.clip(np.floor(across * columns), 0, columns - 1).astype(np.intp)
        row = np.clip(np.floor(up * rows), 0, rows - 1).astype(np.intp)
        if self.origin == "upper":
            row = rows - 1 - row
        pixels = np.take(np.take(colours, row, axis=0), column, axis=1)
        return pixels.view(np.uint8).reshape(*pixels.shape, 4), left, bottom, IdentityTransform()

    def _colours(self) -> np.ndarray:
        """Return the cells' colours as RGBA words, (N, M) uint32, made once per data or map."""
        if self._cell_colours is None:
            rgba = self.to_rgba(self.get_array(), bytes=True, norm=self.get_array().ndim == 2)
            self._cell_colours = np.ascontiguousarray(rgba).view(np.uint32)[..., 0]
        return self._cell_colours


def show_cells(ax: Any, cells: np.ndarray, extent: tuple[float, float, float, float],
               **kwargs: Any) -> CellImage:
    """Draw an array of cells into ``ax`` as `CellImage`, as ``imshow(origin="lower")`` would.

    Parameters
    ----------
    ax : matplotlib Axes
    cells : ndarray, shape (N, M) or (N, M, 4)
        Row ``i`` is drawn at the ``i``-th band from the bottom of ``extent``.
    extent : (left, right, bottom, top)
        Data coordinates.
    **kwargs
        ``cmap``, ``vmin``, ``vmax`` and other `AxesImage` properties.
    """
    vmin, vmax = kwargs.pop("vmin", None), kwargs.pop("vmax", None)
    image = CellImage(ax, origin="lower", extent=extent, **kwargs)
    image.set_data(cells)
    image.set_clip_path(ax.patch)
    if vmin is not None or vmax is not None:
        image.set_clim(vmin, vmax)
    image.set_extent(extent)
    ax.add_image(image)
    return image
