"""Mesh files read as the convex hulls of their vertices: STL (binary, ASCII) and OBJ."""

import struct

import numpy as np
import pytest

from cspace_assist.core import meshes
from cspace_assist.core.meshes import MeshError, read_hull, read_vertices

CORNERS = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
#: A cube's 12 triangles, by its corners' indices.
TRIANGLES = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]


def binary_stl(triangles):
    data = b"\0" * 80 + struct.pack("<I", len(triangles))
    for t in triangles:
        data += struct.pack("<3f", 0, 0, 0) + b"".join(
            struct.pack("<3f", *CORNERS[k]) for k in t) + b"\0\0"
    return data


def ascii_stl(triangles):
    lines = ["solid cube"]
    for t in triangles:
        lines += ["facet normal 0 0 0", "outer loop",
                  *(f"vertex {x} {y} {z}" for x, y, z in CORNERS[list(t)]), "endloop",
                  "endfacet"]
    return "\n".join([*lines, "endsolid cube"])


@pytest.mark.parametrize("name, write", [
    ("cube.stl", lambda f: f.write_bytes(binary_stl(TRIANGLES))),
    ("cube.stl", lambda f: f.write_text(ascii_stl(TRIANGLES))),
    ("cube.obj", lambda f: f.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in CORNERS)
                                        + "f 1 2 3\n")),
], ids=["binary-stl", "ascii-stl", "obj"])
def test_a_cube_s_hull_is_its_eight_corners(tmp_path, name, write):
    file = tmp_path / name
    write(file)
    assert len(read_vertices(file)) in (8, 36)
    hull = read_hull(file, np.array([1.0, 2.0, 3.0]))
    assert sorted(map(tuple, hull)) == sorted(map(tuple, CORNERS * [1, 2, 3]))


@pytest.mark.parametrize("name, content, words", [
    ("flat.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n", "no volume"),
    ("few.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "fewer than four"),
    ("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nv 0 0 1\n", "finite"),
    ("far.obj", "v 0 0 1e9\nv 1 0 0\nv 0 1 0\nv 0 0 1\n", "finite and within"),
    ("short.obj", "v 0 0\n", "line 1: a vertex is three numbers"),
    ("empty.obj", "# nothing\n", "no vertices"),
    ("junk.stl", "not a mesh at all", "neither a binary STL"),
    ("cube.ply", "ply\n", "an .stl or an .obj"),
])
def test_a_mesh_that_cannot_be_taken_is_refused_in_one_line_naming_the_file(tmp_path, name,
                                                                           content, words):
    file = tmp_path / name
    file.write_text(content)
    with pytest.raises(MeshError) as caught:
        read_hull(file)
    assert str(caught.value).startswith(str(file)) and words in str(caught.value)


def test_a_mesh_of_too_many_vertices_is_refused_before_it_is_built(tmp_path, monkeypatch):
    monkeypatch.setattr(meshes, "MAX_MESH_VERTICES", 30)
    (tmp_path / "big.stl").write_bytes(binary_stl(TRIANGLES))  # 36 vertices
    with pytest.raises(MeshError, match="more than 30 vertices"):
        read_vertices(tmp_path / "big.stl")
    (tmp_path / "big.stl").write_text(ascii_stl(TRIANGLES))
    with pytest.raises(MeshError, match="more than 30 vertices"):
        read_vertices(tmp_path / "big.stl")
