"""The geometry cache: an unchanged object's build is reused from memory and from disk,
bit for bit; edits invalidate it; a corrupt or stale file is rebuilt, never an error."""

import os
import subprocess
import sys

import numpy as np
import pytest

import renderlab
from renderlab.scene import geometry_cache as gc
from renderlab.scene.build import build_geometry_report
from tests.helpers import PYRAMID_OBJ as OBJ, ROOT

FIELDS = ("vertices", "normals", "faces", "face_normals", "face_object", "face_material",
          "face_polygon", "polygon_centroids", "polygon_normals", "object_closed",
          "object_smooth", "object_bounds")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh, empty disk cache in tmp_path, the memory table cleared, small primitives
    written to disk too (so the tests stay small)."""
    folder = tmp_path / "geometry"
    monkeypatch.setenv("RENDERLAB_GEOMETRY_CACHE_DIR", str(folder))
    gc.wait()                           # no write of an earlier test still running
    monkeypatch.setattr(gc, "DISK_MIN_FACES", 0)
    gc.clear_memory()
    yield folder
    gc.wait()
    gc.clear_memory()


def _scene(tmp_path, mesh_text=OBJ, **render):
    (tmp_path / "pyramid.obj").write_text(mesh_text)
    data = {"image": {"width": 24, "height": 20},
            "camera": {"origin": [0.5, 1.5, 4], "target": [0.5, 0.3, 0], "fov": 50},
            "materials": {"m": {"kd": 0.6, "ks": 0.2, "shininess": 8}},
            "objects": [
                {"name": "ball", "shape": {"type": "sphere", "subdivisions": 2},
                 "material": "m", "smooth": True, "transform": {"translate": [-1, 0, 0]}},
                {"name": "pyramid", "shape": {"type": "mesh", "path": "pyramid.obj"},
                 "material": "m"}],
            "lights": [{"type": "point", "position": [1, 3, 3], "intensity": 6}],
            "render": render}
    return renderlab.load_scene(_write(tmp_path, data))


def _write(tmp_path, data):
    import yaml

    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _same_geometry(a, b):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype, name
        np.testing.assert_array_equal(x, y, err_msg=name)
    assert a.object_names == b.object_names and a.degenerate_faces == b.degenerate_faces


def _counts():
    gc.wait()                           # earlier builds' background writes counted first
    return dict(gc.STATS)


def _delta(before):
    gc.wait()                           # disk writes run in the background
    return {k: gc.STATS[k] - before[k] for k in before if gc.STATS[k] != before[k]}


def test_memory_then_disk_hits_equal_a_fresh_build(tmp_path, cache):
    scene = _scene(tmp_path)
    fresh, fresh_warn = build_geometry_report(scene, scene.base_dir, cache=False)
    before = _counts()
    first, w1 = build_geometry_report(scene, scene.base_dir)
    assert _delta(before) == {"misses": 2, "disk_writes": 2}
    assert len(list(cache.glob("*.geom"))) == 2
    before = _counts()
    sources = []
    second, w2 = build_geometry_report(scene, scene.base_dir, sources=sources)
    assert _delta(before) == {"memory_hits": 2}
    assert [s["source"] for s in sources] == ["memory", "memory"]
    gc.clear_memory()
    before = _counts()
    third, w3 = build_geometry_report(scene, scene.base_dir, sources=sources)
    assert _delta(before) == {"disk_hits": 2}
    for g in (first, second, third):
        _same_geometry(g, fresh)
    assert w1 == w2 == w3 == fresh_warn


def test_the_plan_says_where_the_geometry_came_from(tmp_path, cache):
    scene = _scene(tmp_path)
    a = renderlab.render(scene)
    why = {s.stage: s for s in a.plan.steps}["geometry"].why
    assert "built: ball, pyramid" in why and "saved to the disk cache" in why
    b = renderlab.render(scene)
    why = {s.stage: s for s in b.plan.steps}["geometry"].why
    assert why == "2 object(s): reused from the memory cache: ball (320 faces), pyramid (6 faces)"
    np.testing.assert_array_equal(a.image, b.image)


def test_editing_the_mesh_file_invalidates(tmp_path, cache):
    scene = _scene(tmp_path)
    old, _ = build_geometry_report(scene, scene.base_dir)
    moved = OBJ.replace("v 0.5 0.5 1", "v 0.5 0.5 2")
    scene2 = _scene(tmp_path, moved)     # same path, new content (size unchanged)
    before = _counts()
    new, _ = build_geometry_report(scene2, scene2.base_dir)
    assert _delta(before) == {"memory_hits": 1, "misses": 1, "disk_writes": 1}
    assert new.vertices[:, 2].max() == 2.0 and old.vertices[:, 2].max() == 1.0
    _same_geometry(new, build_geometry_report(scene2, scene2.base_dir, cache=False)[0])


def test_changed_settings_and_vertex_normals_are_other_keys(tmp_path, cache):
    scene = _scene(tmp_path)
    build_geometry_report(scene, scene.base_dir)
    before = _counts()
    flat, _ = build_geometry_report(scene, scene.base_dir, vertex_normals=False)
    # the smooth ball again, without normals; the faceted pyramid has no vertex normals
    assert _delta(before) == {"memory_hits": 1, "misses": 1, "disk_writes": 1}
    assert not flat.vertex_normals
    other = scene.model_copy(update={"objects": [
        scene.objects[0].model_copy(update={"normal_weighting": "area"}), scene.objects[1]]})
    before = _counts()
    build_geometry_report(other, scene.base_dir)
    assert _delta(before) == {"memory_hits": 1, "misses": 1, "disk_writes": 1}


@pytest.mark.parametrize("damage", ["garbage", "truncated", "other_key"])
def test_a_corrupt_or_stale_file_is_rebuilt(tmp_path, cache, damage):
    scene = _scene(tmp_path)
    fresh, _ = build_geometry_report(scene, scene.base_dir, cache=False)
    build_geometry_report(scene, scene.base_dir)
    gc.wait()
    files = sorted(cache.glob("*.geom"), key=lambda p: p.stat().st_size)
    target = files[-1]                                    # the ball's
    data = target.read_bytes()
    if damage == "garbage":
        target.write_bytes(b"not a zip file at all" * 10)
    elif damage == "truncated":
        target.write_bytes(data[: len(data) // 2])
    else:
        target.write_bytes(files[0].read_bytes())         # the pyramid's file, ball's name
    gc.clear_memory()
    before = _counts()
    got, _ = build_geometry_report(scene, scene.base_dir)
    assert _delta(before) == {"disk_hits": 1, "disk_rejected": 1, "misses": 1,
                              "disk_writes": 1}
    _same_geometry(got, fresh)
    gc.clear_memory()
    before = _counts()
    build_geometry_report(scene, scene.base_dir)                # rewritten: a hit now
    assert _delta(before) == {"disk_hits": 2}


def test_cache_off_writes_nothing(tmp_path, monkeypatch):
    gc.wait()
    monkeypatch.setenv("RENDERLAB_GEOMETRY_CACHE_DIR", "off")
    monkeypatch.setattr(gc, "DISK_MIN_FACES", 0)
    gc.clear_memory()
    scene = _scene(tmp_path)
    before = _counts()
    build_geometry_report(scene, scene.base_dir)
    assert _delta(before) == {"misses": 2}
    assert gc.cache_dir() is None
    gc.clear_memory()


def test_small_primitives_stay_off_disk(tmp_path, monkeypatch):
    gc.wait()
    monkeypatch.setenv("RENDERLAB_GEOMETRY_CACHE_DIR", str(tmp_path / "g"))
    gc.clear_memory()
    scene = _scene(tmp_path)
    before = _counts()
    build_geometry_report(scene, scene.base_dir)
    assert _delta(before) == {"misses": 2, "disk_writes": 1}   # the mesh file only
    gc.clear_memory()


def test_the_suite_does_not_use_the_home_cache():
    """conftest points the disk cache at a temporary folder for the whole session."""
    folder = gc.cache_dir()
    assert folder is not None and not str(folder).startswith(
        os.path.join(os.path.expanduser("~"), ".cache"))


def test_a_new_process_hits_the_disk_cache(tmp_path, cache):
    scene = _scene(tmp_path)
    first, _ = build_geometry_report(scene, scene.base_dir)
    gc.wait()
    code = (
        "import sys, renderlab\n"
        "from renderlab.scene import geometry_cache as gc\n"
        "from renderlab.scene.build import build_geometry_report\n"
        "gc.DISK_MIN_FACES = 0\n"
        f"s = renderlab.load_scene({str(scene.source)!r})\n"
        "g, _ = build_geometry_report(s, s.base_dir)\n"
        "import numpy as np\n"
        f"np.save({str(tmp_path / 'v.npy')!r}, g.vertices)\n"
        "print(gc.STATS['disk_hits'], gc.STATS['misses'])\n")
    env = dict(os.environ, RENDERLAB_GEOMETRY_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    assert out == ["2", "0"]
    np.testing.assert_array_equal(np.load(tmp_path / "v.npy"), first.vertices)


@pytest.mark.parametrize("old", ["version_1", "int64_indices"])
def test_a_file_of_the_old_format_is_rebuilt(tmp_path, cache, monkeypatch, old):
    """Format 2 holds faces and face_polygon as int32 (the Geometry's own arrays); a file
    of format 1 (int64 indices), or int64 indices under the new magic, is not read."""
    import dataclasses

    scene = _scene(tmp_path)
    fresh, _ = build_geometry_report(scene, scene.base_dir, cache=False)
    build_geometry_report(scene, scene.base_dir)
    gc.wait()
    for path in cache.glob("*.geom"):                 # rewrite each file the old way
        key = path.stem
        mesh, warnings = gc._read_disk(path, key)
        assert mesh.faces.dtype == np.int32 and mesh.face_polygon.dtype == np.int32
        wide = dataclasses.replace(mesh, faces=mesh.faces.astype(np.int64),
                                   face_polygon=mesh.face_polygon.astype(np.int64))
        with monkeypatch.context() as m:
            if old == "version_1":
                m.setattr(gc, "_MAGIC", b"renderlab-geometry 1\n")
            gc._write_disk(cache, key, wide, warnings)
        assert gc._read_disk(path, key) is None
    gc.clear_memory()
    before = _counts()
    got, _ = build_geometry_report(scene, scene.base_dir)
    assert _delta(before) == {"disk_rejected": 2, "misses": 2, "disk_writes": 2}
    _same_geometry(got, fresh)
    gc.clear_memory()
    before = _counts()
    again, _ = build_geometry_report(scene, scene.base_dir)
    assert _delta(before) == {"disk_hits": 2}
    _same_geometry(again, fresh)


def test_one_object_shares_its_cached_index_arrays(tmp_path, cache):
    """The Geometry of a one-object scene holds the cached build's int32 arrays themselves
    (no int64 copies kept beside them)."""
    scene = renderlab.load_scene(_write(tmp_path, {
        "image": {"width": 8, "height": 8}, "camera": {"origin": [0, 0, 5], "target": [0, 0, 0]},
        "materials": {"m": {}},
        "objects": [{"shape": {"type": "uv_sphere", "stacks": 8, "slices": 12},
                     "material": "m", "smooth": True}]}))
    g, _ = build_geometry_report(scene, scene.base_dir)
    mesh = next(iter(gc._MEMORY.values()))[0]
    assert np.shares_memory(g.faces, mesh.faces)
    assert np.shares_memory(g.face_polygon, mesh.face_polygon)
    assert g.faces.dtype == np.int32 and g.face_polygon.dtype == np.int32
