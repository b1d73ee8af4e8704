"""The Geometry's arrays are read-only views, on every path that makes one (a build, the
in-memory cache, the disk cache), so kernels see one argument type whatever the path and
a render after the first compiles nothing new; the arrays a caller passes stay writable."""

from __future__ import annotations

import dataclasses
import sys

import numpy as np
import pytest

import renderlab
from renderlab.scene import geometry_cache
from renderlab.scene.geometry import Geometry

SPHERE = ["objects[0].shape={type: uv_sphere, stacks: 4, slices: 8}",
          "image.width=24", "image.height=16"]


def _arrays(geometry):
    return {f.name: getattr(geometry, f.name) for f in dataclasses.fields(geometry)
            if isinstance(getattr(geometry, f.name), np.ndarray)}


def _signatures() -> int:
    from numba.core.registry import CPUDispatcher

    n = 0
    for name, mod in list(sys.modules.items()):
        if name.startswith("renderlab"):
            n += sum(len(v.signatures) for v in vars(mod).values()
                     if isinstance(v, CPUDispatcher))
    return n


def test_a_hand_built_geometry_is_read_only_and_leaves_the_callers_arrays_alone():
    faces = np.array([[0, 1, 2]], np.int32)
    verts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    g = Geometry(vertices=verts, normals=np.tile([0.0, 0, 1], (3, 1)), faces=faces,
                 face_normals=np.array([[0.0, 0, 1]]), face_object=np.zeros(1, np.int32),
                 face_material=np.zeros(1, np.int32), face_polygon=np.zeros(1, np.int32),
                 polygon_centroids=np.zeros((1, 3)), polygon_normals=np.array([[0.0, 0, 1]]),
                 object_names=("t",), object_closed=np.zeros(1, bool),
                 object_smooth=np.zeros(1, bool), material_names=("m",))
    assert all(not a.flags.writeable for a in _arrays(g).values())
    assert verts.flags.writeable and faces.flags.writeable
    assert np.shares_memory(g.vertices, verts)          # a view, not a copy
    with pytest.raises(ValueError):
        g.vertices[0, 0] = 1.0


@pytest.mark.parametrize("config", ["configs/spheres-shading.yaml",
                                    "configs/bench/sphere-20k.yaml"])
def test_every_path_gives_read_only_arrays_and_a_second_render_compiles_nothing(config):
    over = SPHERE if "bench" in config else ["image.width=24", "image.height=16"]
    scene = renderlab.load_scene(config, over)
    geometry_cache.clear_memory()
    built = renderlab.render(scene)                     # built (or read from disk)
    n = _signatures()
    again = renderlab.render(scene)                     # the in-memory cache
    for r in (built, again):
        assert all(not a.flags.writeable for a in _arrays(r.geometry).values())
    assert _signatures() == n
    assert np.array_equal(built.image, again.image)


def test_a_disk_cache_hit_compiles_nothing_new(monkeypatch):
    monkeypatch.setattr(geometry_cache, "DISK_MIN_FACES", 1)   # keep even a small sphere
    scene = renderlab.load_scene("configs/bench/sphere-20k.yaml", SPHERE)
    geometry_cache.clear_memory()
    first = renderlab.render(scene)
    n = _signatures()
    geometry_cache.clear_memory()
    hit = renderlab.render(scene)
    assert any("disk cache" in s.why for s in hit.plan.steps if s.stage == "geometry")
    assert all(not a.flags.writeable for a in _arrays(hit.geometry).values())
    assert _signatures() == n
    assert np.array_equal(first.image, hit.image)
