"""A geometry cache file whose bytes were changed, truncated, replaced by garbage or made to
hold a NaN (with a matching checksum) is dropped and rebuilt, said once as a warning, and
the image is that of a fresh build; never a traceback, never another image."""

import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

import renderlab
from renderlab.scene import geometry_cache as gc
from renderlab.scene.build import build_geometry_report
from tests.helpers import PYRAMID_OBJ as OBJ, ROOT


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "geometry"
    monkeypatch.setenv("RENDERLAB_GEOMETRY_CACHE_DIR", str(folder))
    gc.wait()
    gc.clear_memory()
    gc._REJECTED.clear()
    yield folder
    gc.wait()
    gc.clear_memory()


def _scene_file(tmp_path):
    (tmp_path / "pyramid.obj").write_text(OBJ)
    data = {"name": "pyramid", "image": {"width": 32, "height": 24},
            "camera": {"origin": [0.5, 1.5, 4], "target": [0.5, 0.3, 0], "fov": 50},
            "materials": {"m": {"kd": 0.6, "ks": 0.2, "shininess": 8}},
            "objects": [{"name": "pyramid", "shape": {"type": "mesh", "path": "pyramid.obj"},
                         "material": "m"}],
            "lights": [{"type": "point", "position": [1, 3, 3], "intensity": 6}]}
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _header(path):
    raw = path.read_bytes()
    n = int.from_bytes(raw[len(gc._MAGIC):len(gc._MAGIC) + 8], "little")
    start = len(gc._MAGIC) + 8
    return raw, json.loads(raw[start:start + n]), start, n


def _array_offset(head, name):
    for a, dtype, shape, offset in head["arrays"]:
        if a == name:
            return offset, np.dtype(dtype), tuple(shape)
    raise KeyError(name)


def _flip_vertex_byte(path):
    raw, head, _, _ = _header(path)
    offset, _, _ = _array_offset(head, "vertices")
    data = bytearray(raw)
    data[offset + 5] ^= 0x40            # a vertex coordinate changes, the header does not
    path.write_bytes(bytes(data))


def _nan_with_matching_checksum(path):
    """A NaN vertex written with its checksum recomputed: only the finite check finds it."""
    raw, head, start, n = _header(path)
    offset, dtype, shape = _array_offset(head, "vertices")
    data = bytearray(raw)
    v = np.frombuffer(bytes(data[offset:offset + dtype.itemsize * int(np.prod(shape))]),
                      dtype).reshape(shape).copy()
    v[1, 0] = np.nan
    data[offset:offset + v.nbytes] = v.tobytes()
    head["sha256"]["vertices"] = hashlib.sha256(v.tobytes()).hexdigest()
    text = json.dumps(head).encode()
    assert len(text) <= n + (offset - start - n)        # fits before the first array
    data[start - 8:start] = len(text).to_bytes(8, "little")
    data[start:start + len(text)] = text
    path.write_bytes(bytes(data))


def _truncate(path):
    path.write_bytes(path.read_bytes()[:-40])


def _garbage(path):
    path.write_bytes(os.urandom(path.stat().st_size))


def _wrong_size(path):
    """Fewer vertices than the faces index, all checksums consistent."""
    raw, head, start, n = _header(path)
    for spec in head["arrays"]:
        if spec[0] in ("vertices", "normals"):
            spec[2] = [2, 3]
    for name in ("vertices", "normals"):
        offset, dtype, shape = _array_offset(head, name)
        head["sha256"][name] = hashlib.sha256(raw[offset:offset + 2 * 3 * 8]).hexdigest()
    text = json.dumps(head).encode()
    data = bytearray(raw)
    data[start - 8:start] = len(text).to_bytes(8, "little")
    data[start:start + len(text)] = text
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage,why", [
    (_flip_vertex_byte, "bytes of vertices differ from their checksum"),
    (_nan_with_matching_checksum, "NaN"),
    (_truncate, "truncated"),
    (_garbage, ""),
    (_wrong_size, "indices out of range"),
])
def test_a_damaged_file_is_rebuilt_and_said_once(tmp_path, cache, damage, why):
    scene = renderlab.load_scene(_scene_file(tmp_path))
    fresh, fresh_warnings = build_geometry_report(scene, scene.base_dir, cache=False)
    build_geometry_report(scene, scene.base_dir)
    gc.wait()
    (path,) = cache.glob("*.geom")
    damage(path)
    gc.clear_memory()
    before = dict(gc.STATS)
    sources = []
    got, warnings = build_geometry_report(scene, scene.base_dir, sources=sources)
    gc.wait()
    assert gc.STATS["disk_rejected"] == before["disk_rejected"] + 1
    assert [s["source"] for s in sources] == ["built"]
    np.testing.assert_array_equal(got.vertices, fresh.vertices)
    np.testing.assert_array_equal(got.faces, fresh.faces)
    dropped = [w for w in warnings if "geometry cache file was unusable" in w]
    assert len(dropped) == 1 and why in dropped[0] and path.name in dropped[0]
    assert [w for w in warnings if w not in dropped] == fresh_warnings
    # rewritten: the next process's load is a clean disk hit, with no warning
    gc.clear_memory()
    sources = []
    again, warnings = build_geometry_report(scene, scene.base_dir, sources=sources)
    assert [s["source"] for s in sources] == ["disk"]
    assert not [w for w in warnings if "geometry cache" in w]
    np.testing.assert_array_equal(again.vertices, fresh.vertices)


def _render(scene, out, env):
    return subprocess.run([sys.executable, "-m", "renderlab", "render", str(scene), "--out",
                           str(out)], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600)


def test_a_changed_byte_never_renders_another_image(tmp_path):
    """Real processes: render, change one vertex byte of the cache file, render again."""
    from PIL import Image

    scene = _scene_file(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(ROOT),
               RENDERLAB_GEOMETRY_CACHE_DIR=str(tmp_path / "geometry"))
    first = _render(scene, tmp_path / "a", env)
    assert first.returncode == 0, first.stderr
    (path,) = (tmp_path / "geometry").glob("*.geom")
    _flip_vertex_byte(path)
    second = _render(scene, tmp_path / "b", env)
    assert second.returncode == 0, second.stderr
    assert "Traceback" not in second.stderr
    lines = [ln for ln in second.stderr.splitlines() if "geometry cache" in ln]
    assert len(lines) == 1 and lines[0].startswith("renderlab: warning: pyramid: ")
    assert "differ from their checksum" in lines[0]
    a = np.asarray(Image.open(tmp_path / "a" / "image.png"))
    b = np.asarray(Image.open(tmp_path / "b" / "image.png"))
    np.testing.assert_array_equal(a, b)
    third = _render(scene, tmp_path / "c", env)
    assert third.returncode == 0 and "geometry cache" not in third.stderr
    run = json.loads((tmp_path / "c" / "run.json").read_text())
    assert "reused from the disk cache" in json.dumps(run)
