"""NaN and Inf in mesh files, in every format and spelling: always one located line from
``validate`` and ``render`` (tests/scene/test_hostile_meshes.py: ``mesh_error``), never
a NaN pixel or a traceback. Unused NaN (a normal the loader recomputes anyway, a vertex no
face uses) is either that error or a clean render: never a non-finite image.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from renderlab.config import scene_from_dict
from renderlab.errors import RenderlabError
from tests.scene.test_hostile_meshes import mesh_error, run, scene_with
from tests.stress.common import examples, measure

NONFINITE = "NaN or infinite"
SPELLINGS = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e999", "-1e400"]


def obj(vals):
    """A two-triangle OBJ with the 12 vertex coordinates ``vals`` (strings)."""
    v = "".join(f"v {vals[3 * i]} {vals[3 * i + 1]} {vals[3 * i + 2]}\n" for i in range(4))
    return v + "f 1 2 3\nf 1 3 4\n"


def binary_stl(coords):
    """A binary STL of triangles (n, 3, 3) float32 (nan/inf kept bit for bit)."""
    tris = np.asarray(coords, np.float32).reshape(-1, 3, 3)
    body = b"".join(struct.pack("<3f", 0, 0, 1) + t.astype("<f4").tobytes() + b"\0\0"
                    for t in tris)
    return b"\0" * 80 + struct.pack("<I", len(tris)) + body


def binary_ply(coords):
    """A binary little-endian PLY with vertices (n, 3) float32 and one fan of faces."""
    v = np.asarray(coords, np.float32).reshape(-1, 3)
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(v)}\n"
            "property float x\nproperty float y\nproperty float z\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n").encode()
    return head + v.astype("<f4").tobytes() + struct.pack("<B3i", 3, 0, 1, 2)


def ascii_ply(vals):
    rows = "".join(f"{vals[3 * i]} {vals[3 * i + 1]} {vals[3 * i + 2]}\n" for i in range(3))
    return ("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n" + rows + "3 0 1 2\n")


def ascii_stl(vals):
    rows = "".join(f"vertex {vals[3 * i]} {vals[3 * i + 1]} {vals[3 * i + 2]}\n"
                   for i in range(3))
    return f"solid t\nfacet normal 0 0 1\nouter loop\n{rows}endloop\nendfacet\nendsolid t\n"


GOOD = ["0", "0", "0", "1", "0", "0", "1", "1", "0", "0", "1", "0"]


def spoil(k, spelling, n=12):
    vals = list(GOOD[:n])
    vals[k] = spelling
    return vals


@pytest.mark.parametrize("spelling", SPELLINGS)
def test_obj_every_spelling(tmp_path, capsys, spelling):
    msg = mesh_error(tmp_path, capsys, "bad.obj", obj(spoil(4, spelling)))
    assert NONFINITE in msg, msg


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("fmt", ["stl", "ply"])
def test_binary_formats(tmp_path, capsys, value, fmt):
    coords = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    coords[1, 2] = value
    data = binary_stl(coords) if fmt == "stl" else binary_ply(coords)
    msg = mesh_error(tmp_path, capsys, f"bad.{fmt}", data)
    assert NONFINITE in msg, msg


@pytest.mark.parametrize("spelling", ["nan", "inf", "-inf"])
@pytest.mark.parametrize("fmt", ["stl", "ply"])
def test_ascii_formats(tmp_path, capsys, spelling, fmt):
    vals = spoil(7, spelling, 9)
    msg = mesh_error(tmp_path, capsys, f"bad.{fmt}",
                     ascii_stl(vals) if fmt == "stl" else ascii_ply(vals))
    assert NONFINITE in msg, msg


@examples(10)
@given(k=st.integers(0, 11), spelling=st.sampled_from(SPELLINGS))
def test_obj_any_coordinate(tmp_path_factory, k, spelling):
    from renderlab.cli import main

    tmp = tmp_path_factory.mktemp("nan")
    path, _ = scene_with(tmp, "bad.obj", obj(spoil(k, spelling)))
    assert main(["validate", str(path)]) == 1


@pytest.mark.parametrize("content", [
    obj(GOOD) + "vn nan 0 1\n",                     # a normal: recomputed anyway
    obj(GOOD) + "v nan nan nan\n",                  # a vertex no face uses
], ids=["normal", "unused-vertex"])
def test_unused_nonfinite_is_an_error_or_a_clean_render(tmp_path, capsys, content):
    path, _ = scene_with(tmp_path, "odd.obj", content)
    code, lines = run(capsys, "render", str(path), "--out", str(tmp_path / "out"))
    if code == 0:  # the pipeline's last step refuses a non-finite image before writing
        assert (tmp_path / "out" / "image.exr").exists() and lines == []
        how = "renders cleanly"
    else:
        assert len(lines) == 1 and NONFINITE in lines[0], lines
        how = "refused in one line"
    measure(f"nan in a mesh ({content.splitlines()[-1]})", how)


@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_inline_polygons(value):
    d = {"image": {"width": 8, "height": 8},
         "camera": {"type": "perspective", "origin": [0, 0, 5], "target": [0, 0, 0]},
         "materials": {"m": {}},
         "objects": [{"shape": {"type": "polygons",
                                "vertices": [[0, 0, 0], [1, 0, value], [0, 1, 0]],
                                "faces": [[0, 1, 2]]}, "material": "m"}]}
    with pytest.raises(RenderlabError) as info:
        scene_from_dict(d)
    assert len(str(info.value).splitlines()) == 1 and "vertices[1]" in str(info.value)
