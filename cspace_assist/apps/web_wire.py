"""What goes over the wire between a console and a web page: frames out, inputs in.

The page draws frames and sends inputs; the console decides everything (DESIGN.md, Web
studies). A frame (`Frames.frame`) is the console's `View` as JSON: the status line, the
instruction, the panes shown and what each shows (the C-space pane's cells as a PNG image,
sent only when they change; W-space's obstacles as polygons, only when they change; the arm,
the trace's new samples, the targets and the overlays as numbers). What a view does not hold,
a condition's hidden panes, is never in a frame. An input (`parse_input`) is one JSON object
of at most `MAX_INPUT_BYTES`, checked field by field before it reaches the console
(`apply_input`); anything else is refused with one line (`WireError`).
"""

from __future__ import annotations

import base64
import io
import json
import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from ..core.errors import CspaceAssistError
from ..operators import commands
from ..operators.commands import MAX_SCROLL_NOTCHES
from ..operators.console import Console
from ..operators.view import View
from .plotting import KNOWN_COLOURS

__all__ = ["INPUT_TYPES", "MAX_COORDINATE", "MAX_INPUT_BYTES", "MAX_POLYGON_POINTS", "Frames",
           "WireError", "apply_input", "cells_png", "parse_input"]

#: The largest input message, bytes (an input is a few dozen).
MAX_INPUT_BYTES = 1024
#: The largest coordinate an input may carry (scene units or radians).
MAX_COORDINATE = 1e4
#: The kinds of input and the fields each takes.
INPUT_TYPES = {"key": ("key", "repeat"), "keyup": ("key",),
               "press": ("pane", "point", "button", "shift"), "drag": ("pane", "point", "shift"),
               "release": ("pane",), "scroll": ("pane", "notches"), "stick": ("axes",),
               "target": ("text",), "start": ()}
#: The longest text the target box sends (``"x, y, phi"``), characters.
MAX_TARGET_TEXT = 80
#: The most points of an obstacle's rings a frame carries (a finer one is simplified).
MAX_POLYGON_POINTS = 4096
_KEY = re.compile(r"[a-z0-9\[\]]|right|left|up|down|space|enter|escape|home|end|backspace")
_PANES = ("wspace", "cspace")


class WireError(CspaceAssistError):
    """An input that the page may not send: its one line says which field and why."""


def parse_input(raw: str | bytes) -> dict[str, Any]:
    """Return an input message checked field by field, or raise `WireError`.

    ``{"type": "key", "key": "right", "repeat": false}``, ``{"type": "keyup", "key": ...}``,
    ``{"type": "press", "pane": "cspace", "point": [t1, t2], "button": 1, "shift": false}``,
    ``"drag"`` (pane, point, shift), ``"release"`` (pane), ``{"type": "scroll", "pane":
    "cspace", "notches": -1}``, ``{"type": "stick", "axes": [across, up, turn]}`` (a
    gamepad's sticks, each in [-1, 1]; turn may be left out), ``{"type": "target", "text":
    "0.2, 1.4"}`` (the target box), ``{"type": "start"}`` (the page shows the task). Keys are
    the console's names (``right``, ``space``, ``u``, ``[``); a point is two finite numbers.
    Any input may carry a ``"stamp"`` (the page's time, a number), which the next frame
    echoes: the page measures its input-to-frame latency.

    Examples
    --------
    >>> parse_input('{"type": "key", "key": "right"}')
    {'type': 'key', 'key': 'right', 'repeat': False}
    >>> parse_input('{"type": "press", "pane": "disk", "point": [0, 0]}')
    Traceback (most recent call last):
    ...
    cspace_assist.apps.web_wire.WireError: input pane: 'disk' is not one of wspace, cspace
    """
    if len(raw) > MAX_INPUT_BYTES:
        raise WireError(f"input: {len(raw)} bytes, more than {MAX_INPUT_BYTES}")
    try:
        message = json.loads(raw)
    except (ValueError, RecursionError) as exc:
        raise WireError(f"input: not JSON ({type(exc).__name__})") from None
    if not isinstance(message, dict) or message.get("type") not in INPUT_TYPES:
        kinds = ", ".join(INPUT_TYPES)
        raise WireError(f"input type: not one of {kinds}")
    kind = message["type"]
    extra = set(message) - {"type", "stamp", *INPUT_TYPES[kind]}
    if extra:
        raise WireError(f"input {kind}: unknown field {sorted(extra)[0]!r}")
    checked: dict[str, Any] = {"type": kind}
    if "stamp" in message:  # the page's time of the input, echoed by the next frame
        stamp = message["stamp"]
        if (isinstance(stamp, bool) or not isinstance(stamp, (int, float))
                or not math.isfinite(stamp) or abs(stamp) > 1e15):
            raise WireError("input stamp: a finite number (the page's milliseconds)")
        checked["stamp"] = stamp
    if "key" in INPUT_TYPES[kind]:
        key = message.get("key")
        if not isinstance(key, str) or not _KEY.fullmatch(key):
            raise WireError(f"input key: {str(key)[:20]!r} is not a key the console takes")
        checked["key"] = key
    if kind == "key":
        checked["repeat"] = message.get("repeat", False) is True
    if "pane" in INPUT_TYPES[kind]:
        pane = message.get("pane")
        if pane not in _PANES:
            raise WireError(f"input pane: {str(pane)[:20]!r} is not one of {', '.join(_PANES)}")
        checked["pane"] = pane
    if "point" in INPUT_TYPES[kind]:
        point = message.get("point")
        if (not isinstance(point, list) or len(point) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) and abs(v) <= MAX_COORDINATE for v in point)):
            raise WireError(f"input point: two finite numbers of at most {MAX_COORDINATE:g}")
        checked["point"] = np.array(point, dtype=float)
    if "shift" in INPUT_TYPES[kind]:  # held: a tip drag turns the tip's orientation
        checked["shift"] = message.get("shift", False) is True
    if kind == "press":
        button = message.get("button", 1)
        if button not in (1, 2, 3) or isinstance(button, bool):
            raise WireError("input button: 1, 2 or 3")
        checked["button"] = int(button)
    if kind == "stick":
        axes = message.get("axes")
        if (not isinstance(axes, list) or len(axes) not in (2, 3)
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) and abs(v) <= 1.0 for v in axes)):
            raise WireError("input axes: two or three numbers in [-1, 1]")
        checked["axes"] = np.array(axes, dtype=float)
    if kind == "target":
        text = message.get("text")
        if not isinstance(text, str) or len(text) > MAX_TARGET_TEXT or not text.isprintable():
            raise WireError(f"input text: at most {MAX_TARGET_TEXT} printable characters")
        checked["text"] = text
    if kind == "scroll":
        notches = message.get("notches")
        if (not isinstance(notches, int) or isinstance(notches, bool)
                or abs(notches) > MAX_SCROLL_NOTCHES):
            raise WireError(f"input notches: a whole number of at most {MAX_SCROLL_NOTCHES}")
        checked["notches"] = notches
    return checked


def apply_input(console: Console, message: dict[str, Any]) -> None:
    """Hand a checked input (`parse_input`) to the console."""
    kind = message["type"]
    if kind == "key":
        console.key(message["key"], repeat=message["repeat"])
    elif kind == "keyup":
        console.key_release(message["key"])
    elif kind == "press":
        console.press(message["pane"], message["point"], button=message["button"],
                      shift=message["shift"])
    elif kind == "drag":
        console.drag(message["pane"], message["point"], shift=message["shift"])
    elif kind == "release":
        console.release(message["pane"])
    elif kind == "scroll":
        console.scroll(message["pane"], message["notches"])
    elif kind == "stick":
        console.stick(message["axes"])
    elif kind == "target":
        commands.type_target(console, message["text"])
    elif kind == "start":
        console.start()


def cells_png(cells: np.ndarray, shade: np.ndarray | None = None) -> str:
    """Return the C-space pane's picture as a PNG, base64: rows up, columns along the x axis.

    ``cells`` (N, N) int8, indexed [x cell, y cell]: ``1`` blocked, ``0`` free, ``-1`` fog,
    in the figure's colours (`KNOWN_COLOURS`); ``shade`` (N, N) bool, the warning cells,
    drawn orange.
    """
    from matplotlib.colors import to_rgba_array
    from PIL import Image

    palette = (to_rgba_array(KNOWN_COLOURS)[:, :3] * 255).round().astype(np.uint8)
    rgb = palette[np.asarray(cells, dtype=np.int8).T[::-1] + 1]
    if shade is not None:
        rgb[np.asarray(shade).T[::-1]] = (253, 174, 97)
    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb), "RGB").save(buffer, "PNG")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _rings(geometry: shapely.Geometry) -> list[list[list[list[float]]]]:
    """Return a geometry's polygons as rings of points: [[exterior, *holes], ...]."""
    polygons = []
    for part in shapely.get_parts(geometry):
        if not isinstance(part, shapely.Polygon) or part.is_empty:
            continue
        if len(part.exterior.coords) + sum(len(r.coords) for r in part.interiors) > \
                MAX_POLYGON_POINTS:
            part = part.simplify(part.length / MAX_POLYGON_POINTS)
        rings = [part.exterior, *part.interiors]
        polygons.append([np.round(np.asarray(r.coords), 6).tolist() for r in rings])
    return polygons


@dataclass
class Frames:
    """The frames of one page: what it was sent, so that the next frame sends what changed."""

    _sent: dict[str, Any] = field(default_factory=dict)  # part -> the object it was made of
    _samples: int = 0  # how many samples of the trace the page has

    def frame(self, view: View) -> dict[str, Any]:
        """Return the frame of ``view``: everything small, and the large parts that changed."""
        frame: dict[str, Any] = {
            "type": "view", "panes": list(view.panes), "status": list(view.status),
            "instruction": view.instruction, "message": view.message, "mode": view.mode,
            "reached": view.reached, "over": view.over, "closed": view.closed,
            "ticking": view.ticking, "shown": list(view.shown), "controls": view.controls}
        theta = view.theta
        if len(theta) < self._samples:  # started over: the whole trace again
            self._samples = 0
        frame["trace_from"] = self._samples
        frame["trace"] = np.round(theta[self._samples:], 6).tolist()
        self._samples = len(theta)
        if view.targets is not None:
            frame["targets"] = np.round(view.targets, 6).tolist()
        frame["overlays"] = [{"kind": o.kind, "label": o.label, "colour": o.colour,
                              "path": np.round(o.path, 6).tolist()} for o in view.overlays]
        if view.world is not None:
            world = view.world
            frame["joints"] = np.round(world.joints, 6).tolist()
            if self._changed("world", world.obstacles):  # the geometries, one by one
                frame["world"] = {"obstacles": [_rings(g) for g in world.obstacles],
                                  "names": list(world.names)}
        if view.cspace is not None:
            pane = view.cspace
            if self._changed("cspace", (pane.cells, pane.shade)):
                frame["cspace"] = {"png": cells_png(pane.cells, pane.shade),
                                   "resolution": pane.resolution, "shown": list(pane.shown)}
        if view.overview is not None:
            overview = view.overview
            if self._changed("overview", (overview.cells,)):
                frame["overview"] = {
                    "angles": np.round(overview.angles, 6).tolist(),
                    "png": [cells_png(c.astype(np.int8)) for c in overview.cells],
                    "strip": np.round(overview.strip, 4).tolist(), "turned": overview.turned}
        return frame

    def _changed(self, part: str, made_of: tuple) -> bool:
        """Return whether ``part`` is made of other objects than it was last sent with.

        The objects themselves are kept (not their ids, which a new object may take over):
        the view's panes are the same objects while what they show holds.
        """
        sent = self._sent.get(part)
        if sent is not None and len(sent) == len(made_of) and all(
                a is b for a, b in zip(sent, made_of, strict=True)):
            return False
        self._sent[part] = made_of
        return True
