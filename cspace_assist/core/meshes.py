"""Mesh files (STL, binary or ASCII, and OBJ) read as the convex hulls of their vertices.

A mesh obstacle or link is taken by its convex hull, which contains it: a motion certified
free of the hull is free of the mesh (conservative), and a configuration may be refused
where only the hull's extra volume touches. `read_hull` reads the vertices (at most
`MAX_MESH_VERTICES`, finite, at most `MAX_MESH_COORDINATE` from the origin), scales them,
and returns the hull's vertices (scipy's Qhull); a mesh that is flat, or has fewer than four
distinct vertices, has no volume and is refused. Every refusal is one line naming the file.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> cube = [f"v {x} {y} {z}" for x in (0, 1) for y in (0, 1) for z in (0, 1)]
>>> _ = (folder / "cube.obj").write_text("".join(v + chr(10) for v in cube + ["v .5 .5 .5"]))
>>> read_hull(folder / "cube.obj", np.array([2.0, 2.0, 2.0])).shape  # the centre is inside
(8, 3)
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["MAX_MESH_BYTES", "MAX_MESH_COORDINATE", "MAX_MESH_VERTICES", "MeshError",
           "read_hull", "read_vertices"]

#: The largest mesh file read, bytes.
MAX_MESH_BYTES = 50_000_000
#: The most vertices read from one mesh file (a binary STL has three a triangle).
MAX_MESH_VERTICES = 3_000_000
#: The farthest a vertex may lie from the mesh's origin, in the file's units.
MAX_MESH_COORDINATE = 1e4


class MeshError(InputError):
    """A mesh file cannot be taken: the file and what is wrong, on one line."""


def read_vertices(file: str | os.PathLike[str]) -> np.ndarray:
    """Return a mesh file's vertices, (V, 3), as written (STL by content, OBJ by suffix).

    Raises
    ------
    MeshError
        If the file cannot be read, is of another kind, or its vertices are too many, not
        finite or too far.
    """
    path = Path(file)
    try:
        if path.stat().st_size > MAX_MESH_BYTES:
            raise MeshError(f"{path}: more than {MAX_MESH_BYTES} bytes")
        data = path.read_bytes()
    except OSError as exc:
        raise MeshError(f"{path}: cannot read ({exc.strerror or exc})") from None
    suffix = path.suffix.lower()
    if suffix == ".obj":
        points = _obj_vertices(data, path)
    elif suffix == ".stl":
        points = _stl_vertices(data, path)
    else:
        raise MeshError(f"{path}: a mesh must be an .stl or an .obj file")
    if not len(points):
        raise MeshError(f"{path}: no vertices")
    if not np.isfinite(points).all() or np.abs(points).max() > MAX_MESH_COORDINATE:
        raise MeshError(f"{path}: vertices must be finite and within "
                        f"{MAX_MESH_COORDINATE:g} of the origin")
    return points


def read_hull(file: str | os.PathLike[str], scale: np.ndarray | None = None) -> np.ndarray:
    """Return the vertices (H, 3) of the convex hull of a mesh file's vertices, scaled.

    ``scale`` (3,): along x, y, z (ones by default).

    Raises
    ------
    MeshError
        As `read_vertices`, or if the mesh has no volume (flat, or fewer than four points).
    """
    from scipy.spatial import ConvexHull, QhullError

    points = read_vertices(file) * (np.ones(3) if scale is None else np.asarray(scale))
    unique = np.unique(points, axis=0)
    if len(unique) < 4:
        raise MeshError(f"{file}: fewer than four distinct vertices: no volume")
    try:
        hull = ConvexHull(unique)
    except QhullError:
        raise MeshError(f"{file}: the vertices are flat: no volume") from None
    if not hull.volume > 1e-15:
        raise MeshError(f"{file}: the vertices are flat: no volume")
    return unique[hull.vertices]


def _obj_vertices(data: bytes, path: Path) -> np.ndarray:
    """Return the ``v x y z`` lines of an OBJ file."""
    points = []
    for number, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        parts = line.split()
        if not parts or parts[0] != "v":
            continue
        points.append(_vertex(parts[1:4], path, number, len(points)))
    return np.array(points, dtype=float).reshape(-1, 3)


def _vertex(parts: list[str], path: Path, number: int, count: int) -> list[float]:
    """Return a vertex line's three numbers (the ``count``-th vertex, on line ``number``)."""
    if count >= MAX_MESH_VERTICES:
        raise MeshError(f"{path}: more than {MAX_MESH_VERTICES} vertices")
    try:
        point = [float(v) for v in parts]
    except ValueError:
        point = []
    if len(point) != 3:
        raise MeshError(f"{path}: line {number}: a vertex is three numbers")
    return point


def _stl_vertices(data: bytes, path: Path) -> np.ndarray:
    """Return an STL file's vertices: binary when its size says so, else ASCII."""
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * count:  # binary: a header, a count, 50 bytes a triangle
            if 3 * count > MAX_MESH_VERTICES:
                raise MeshError(f"{path}: more than {MAX_MESH_VERTICES} vertices")
            triangles = np.frombuffer(data, dtype=np.dtype([
                ("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")]),
                count=count, offset=84)
            return triangles["vertices"].reshape(-1, 3).astype(float)
    text = data.decode("ascii", errors="replace")
    if not text.lstrip().startswith("solid"):
        raise MeshError(f"{path}: neither a binary STL (its size is not 84 + 50 per triangle) "
                        "nor an ASCII one")
    points = []
    for number, line in enumerate(text.splitlines(), 1):
        parts = line.split()
        if parts and parts[0] == "vertex":
            points.append(_vertex(parts[1:], path, number, len(points)))
    return np.array(points, dtype=float).reshape(-1, 3)
