"""Hostile and unlucky mesh files: validation reads every mesh, and every problem is one
located line.

Each case runs ``renderlab validate F`` and ``renderlab render F --out DIR`` on a scene
whose mesh is the hostile file, and checks the exit code, that the error is one line
naming the place (``file:line:col: objects[0].shape.path: ...``, the ``path`` field's
position), that there is no traceback, and that no file is left behind.
"""

from __future__ import annotations

import re
import struct

import numpy as np
import pytest
import trimesh

from renderlab.cli import main
from renderlab.config import load_scene, scene_from_dict
from renderlab.errors import RenderlabError
from renderlab.scene.build import build_geometry
from renderlab.scene.shapes.meshfile import MeshFileError, load_mesh

SCENE = """\
image: {width: 16, height: 12}
camera: {type: perspective, origin: [0, 0, 5], target: [0, 0, 0]}
materials:
  red: {kd: [0.8, 0.1, 0.1]}
objects:
  - name: model
    shape: {type: mesh, path: MESH}
    material: red
lights:
  - {type: point, position: [3, 4, 5], intensity: 20}
"""
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def scene_with(tmp_path, name: str, content) -> tuple:
    """A scene whose mesh is `content` (bytes, str, or None for nothing written)."""
    mesh = tmp_path / name
    if isinstance(content, str):
        content = content.encode("latin-1")
    if content is not None:
        mesh.write_bytes(content)
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE.replace("MESH", name))
    return path, mesh


def run(capsys, *argv):
    code = main(list(argv))
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err.splitlines()


def mesh_error(tmp_path, capsys, name: str, content) -> str:
    """validate and render both fail with one line at the ``path`` field (line 7, its
    column); nothing is written. Returns the message after the field path."""
    path, _ = scene_with(tmp_path, name, content)
    before = sorted(tmp_path.rglob("*"))
    col = SCENE.splitlines()[6].index("path") + 1
    head = f"{path}:7:{col}: objects[0].shape.path: "
    code, lines = run(capsys, "validate", str(path))
    assert code == 1 and len(lines) == 1, lines
    assert lines[0].startswith(head), lines[0]
    out = tmp_path / "out"
    code, rlines = run(capsys, "render", str(path), "--out", str(out))
    assert code == 1 and rlines == [f"renderlab: error: {lines[0]}"], rlines
    assert not out.exists() and sorted(tmp_path.rglob("*")) == before
    return lines[0][len(head):]


def renders(tmp_path, capsys, name: str, content) -> None:
    path, _ = scene_with(tmp_path, name, content)
    code, lines = run(capsys, "validate", str(path))
    assert code == 0 and lines == []
    code, lines = run(capsys, "render", str(path), "--out", str(tmp_path / "out"))
    assert code == 0 and lines == []
    assert (tmp_path / "out" / "image.exr").exists()


# --------------------------------------------------------------------------- encodings
@pytest.mark.parametrize("name, content", [
    ("latin1-comment.obj", "# caf\xe9 au lait\n" + TRIANGLE),
    ("latin1-name.obj", "o ma\xefson\n" + TRIANGLE),
    ("latin1-group.obj", "g t\xeate\n" + TRIANGLE + "# \xff\xfe\n"),
    ("latin1.stl", "solid t\xe9st\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                   "vertex 0 1 0\nendloop\nendfacet\nendsolid t\xe9st\n"),
    ("latin1.ply", "ply\nformat ascii 1.0\ncomment caf\xe9\nelement vertex 3\nproperty float x\n"
                   "property float y\nproperty float z\nelement face 1\n"
                   "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                   "3 0 1 2\n"),
])
def test_non_utf8_bytes_in_names_and_comments_do_not_matter(tmp_path, capsys, name, content):
    renders(tmp_path, capsys, name, content)
    v, f, _ = load_mesh(tmp_path / name)
    assert v.shape == (3, 3) and f.shape == (1, 3)


def test_binary_stl_with_a_latin1_header_loads(tmp_path, capsys):
    header = b"made by caf\xe9 exporter".ljust(80, b" ")
    tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0)
    renders(tmp_path, capsys, "header.stl", header + struct.pack("<I", 1) + tri)


# --------------------------------------------------------------------------- garbage
RNG = np.random.default_rng(7)
GARBAGE = bytes(RNG.integers(0, 256, 3000, dtype=np.uint8))


@pytest.mark.parametrize("name, content, expected", [
    ("garbage.obj", GARBAGE, "cannot read the OBJ file: not an OBJ file (it holds binary data"),
    ("garbage.stl", GARBAGE, "cannot read the STL file: not an STL file (as binary STL its "
                             "header announces"),
    ("tiny.stl", b"\x01\x02", "cannot read the STL file: not an STL file (2 bytes, shorter"),
    ("garbage.ply", GARBAGE, "cannot read the PLY file: not a PLY file (it does not start"),
    ("garbage.glb", GARBAGE, "cannot read the GLB file: not a GLB file (it does not start"),
    ("garbage.gltf", GARBAGE, "cannot read the GLTF file: not a glTF file (glTF is JSON"),
    ("yaml.obj", "image: {width: 3}\nname: x\n", "cannot read the OBJ file: not an OBJ file "
                                                 "(no vertex ('v') or face ('f') lines)"),
])
def test_garbage_is_not_the_format(tmp_path, capsys, name, content, expected):
    msg = mesh_error(tmp_path, capsys, name, content)
    assert expected in msg and "charset" not in msg and "module" not in msg


def test_truncated_binary_stl_says_so(tmp_path, capsys):
    trimesh.creation.box().export(tmp_path / "box.stl")
    data = (tmp_path / "box.stl").read_bytes()
    msg = mesh_error(tmp_path, capsys, "cut.stl", data[:len(data) // 2])
    assert "header announces 12 triangles, 684 bytes, but the file has 342 (truncated?)" in msg


# --------------------------------------------------------------------------- content
@pytest.mark.parametrize("name, content, expected", [
    ("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "1 vertices have NaN or infinite"),
    ("inf.obj", "v 0 0 inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "1 vertices have NaN or infinite"),
    ("index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "face indices out of range"),
    ("cut-vertex.obj", "v 0 0 0\nv 1 0 0\nv 0", "cannot read the OBJ file: line 3, 'v 0', a "
                                                   "vertex needs 3 coordinates (a truncated file?)"),
    ("cut-face.obj", TRIANGLE[:-4], "line 4, 'f 1', a face needs at least 3 corners"),
    ("word.obj", "v 0 0 x\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "cannot read the OBJ file (a 'v' or "
                                                         "'f' line holds something that is not"),
    ("empty.obj", "", "the file has no triangles"),
    ("blank.stl", "   \n", "the file has no triangles"),
    ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "the file has no triangles"),
    ("huge.obj", "v 1e308 0 0\nv 0 1e308 0\nv 0 0 1e308\nf 1 2 3\n",
     "3 vertices have coordinates beyond +-1e15 (largest 1e+308)"),
    ("big.obj", "v 2e15 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n",
     "1 vertices have coordinates beyond +-1e15"),
])
def test_unusable_meshes_fail_validation(tmp_path, capsys, name, content, expected):
    msg = mesh_error(tmp_path, capsys, name, content)
    assert msg.startswith(f"'{name}' -> {(tmp_path / name).resolve()}: ") and expected in msg


def test_huge_but_accepted_coordinates_render_without_warnings(tmp_path, capsys, recwarn):
    renders(tmp_path, capsys, "wide.obj", "v 1e15 0 0\nv 0 1e15 0\nv 0 0 1e15\nf 1 2 3\n")
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_folder_and_missing_mesh_paths(tmp_path, capsys):
    (tmp_path / "dir.obj").mkdir()
    msg = mesh_error(tmp_path, capsys, "dir.obj", None)
    assert msg == f"mesh file is a folder, not a file: {tmp_path / 'dir.obj'}"
    msg = mesh_error(tmp_path, capsys, "none.obj", None)
    assert msg == f"mesh file not found: {tmp_path / 'none.obj'}"


def test_paths_the_system_refuses_are_one_line(tmp_path, capsys):
    msg = mesh_error(tmp_path, capsys, "x" * 5000 + ".obj", None)
    assert msg.startswith("mesh path cannot be used: File name too long")
    with pytest.raises(MeshFileError, match="the path cannot be used"):
        load_mesh("y" * 5000 + ".obj", tmp_path)


def test_errors_name_the_second_mesh_at_its_own_line(tmp_path, capsys):
    (tmp_path / "ok.obj").write_text(TRIANGLE)
    (tmp_path / "bad.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n")
    text = SCENE.replace("MESH", "ok.obj") + (
        "  - {shape: {type: mesh, path: bad.obj}, material: red}\n")
    text = text.replace("lights:\n  - {type: point, position: [3, 4, 5], intensity: 20}\n", "")
    text += "lights: []\n"
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    code, lines = run(capsys, "validate", str(path))
    col = text.splitlines()[8].index("path") + 1
    assert code == 1 and len(lines) == 1
    assert lines[0].startswith(f"{path}:9:{col}: objects[1].shape.path: 'bad.obj' -> ")


def test_meshes_are_read_once_for_validate_and_render(tmp_path):
    path, mesh = scene_with(tmp_path, "tri.obj", TRIANGLE)
    scene = load_scene(path)
    assert build_geometry(scene, scene.base_dir).n_faces == 1
    mesh.write_text(TRIANGLE + "v 0 0 1\nf 1 3 4\n")       # a new size: read again
    assert build_geometry(scene, scene.base_dir).n_faces == 2
    v1, _, _ = load_mesh(mesh)
    v1 += 5                                                  # copies: the cache is safe
    assert load_mesh(mesh)[0].max() == 1


def test_built_outside_the_loader_still_one_line(tmp_path):
    (tmp_path / "huge.obj").write_text("v 1e308 0 0\nv 0 1e308 0\nv 0 0 1e308\nf 1 2 3\n")
    scene = scene_from_dict({
        "image": {"width": 8, "height": 8},
        "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
        "materials": {"m": {}},
        "objects": [{"shape": {"type": "mesh", "path": "huge.obj"}, "material": "m"}],
    }, source=tmp_path / "s.yaml")
    with pytest.raises(MeshFileError) as info:
        build_geometry(scene, scene.base_dir)
    assert re.fullmatch(r"objects\[0\]\.shape\.path: 'huge\.obj' -> \S+: 3 vertices .*",
                        str(info.value))
    assert isinstance(info.value, RenderlabError)
