"""The slotted line: a title line of changing numbers as texts of its parts."""

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cspace_assist.apps.slotted_line import SlottedLine


def test_a_line_keeps_its_parts_while_only_digits_change_and_is_laid_out_anew_else():
    figure = Figure(figsize=(8, 5))
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    ax.set_title("C-space\n")
    figure.canvas.draw()
    line = SlottedLine(figure, ax.title)
    assert line.set_text("slice at θ3 = 5.15 rad")
    parts = list(line.parts)
    assert line.get_text() == "slice at θ3 = 5.15 rad"
    assert [p.get_text() for p in parts] == ["slice at θ", "3", " = ", "5", ".", "1", "5", " rad"]
    assert not line.set_text("slice at θ3 = 6.28 rad") and line.parts == parts
    assert line.get_text() == "slice at θ3 = 6.28 rad"
    renderer = figure.canvas.get_renderer()
    extents = [p.get_window_extent(renderer) for p in parts]
    # Centred on the title, each part from a whole pixel where the one before it ends.
    title = ax.title.get_window_extent(renderer)
    centre = (title.x0 + title.x1) / 2
    assert abs((extents[0].x0 + extents[-1].x1) / 2 - centre) <= 1.0
    starts = [e.x0 for e in extents]
    assert starts == [round(x) for x in starts] and starts == sorted(starts)
    slots = line.digit_slots()
    assert [k for k, _ in slots] == [1, 3, 5, 6]
    for k, slot in slots:
        assert slot.x0 == starts[k] and slot.x1 == (starts[k + 1] if k + 1 < len(starts)
                                                    else round(extents[k].x1))
        assert slot.y0 <= extents[k].y0 and slot.y1 >= extents[k].y1
    widths = {slot.x1 - slot.x0 for _, slot in slots}
    assert max(widths) - min(widths) <= 1  # the font's digits are as wide
    assert line.set_text("slice at θ1 = 1.00, θ4 = 2.00 rad")  # another shape: new parts
    assert line.get_text() == "slice at θ1 = 1.00, θ4 = 2.00 rad"
    assert not any(p in figure.texts for p in parts) and all(p in figure.texts for p in line.parts)
