"""The A-buffer prunes while it builds: the same lists, images and visible fragments as
building every fragment first and pruning after (``_abuffer(..., prune_early=False)``), and
fragment storage that follows the visible layers, not the depth complexity."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from renderlab.config.loader import scene_from_dict
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import light_table, material_table
from renderlab.shading.composite import composite
from renderlab.visibility.abuffer import _BAND_H, _abuffer
from tests.helpers import CONFIGS, config_view, look_at, mesh

LIST_FIELDS = ("pixel_start", "frag_tri", "frag_face", "frag_z", "frag_mask")
#: stats only the pruning-while-building path has, or that count storage, not results
STORAGE = {"peak_fragments", "fragments_dropped_on_arrival", "fragments_dropped_late",
           "peak_band_fragments", "fragments_buffered"}


def _both(g, cam, samples, opacity):
    a = _abuffer(g, cam, None, samples, opacity, True)
    b = _abuffer(g, cam, None, samples, opacity, False)
    for k in LIST_FIELDS:
        np.testing.assert_array_equal(getattr(a.lists, k), getattr(b.lists, k), err_msg=k)
    np.testing.assert_array_equal(a.prim, b.prim)
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.bary, b.bary)
    assert ({k: v for k, v in a.stats.items() if k not in STORAGE}
            == {k: v for k, v in b.stats.items() if k not in STORAGE})
    s = a.stats
    assert s["fragments_pruned"] == s["fragments_built"] - s["fragments"]
    assert s["fragments_pruned"] == s["fragments_dropped_on_arrival"] + s["fragments_dropped_late"]
    return a, b


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 60),
       samples=st.sampled_from([1, 4, 8]), transparent=st.sampled_from([0.0, 0.3, 1.0]))
def test_random_scenes_same_lists_as_pruning_after(seed, n, samples, transparent):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1, 1, (n, 1, 3))
    v = (c + rng.uniform(-0.8, 0.8, (n, 3, 3))).reshape(-1, 3)
    g = mesh(v, np.arange(3 * n).reshape(-1, 3))
    cam = look_at((0.3, 0.4, 5.0), (0, 0, 0), fov=45, width=48, height=40)
    opacity = np.where(rng.uniform(size=n) < transparent, 0.5, 1.0)
    _both(g, cam, samples, opacity if transparent > 0 else None)


@pytest.mark.parametrize("path", CONFIGS[:6], ids=lambda p: p.stem)
def test_configs_same_lists(path):
    _, g, cam = config_view(path, 64, 48, "render.visibility=zbuffer")
    _both(g, cam, 4, None)


def _quad(z):
    return {"type": "polygons", "vertices": [[-9, -9, z], [9, -9, z], [9, 9, z], [-9, 9, z]],
            "faces": [[0, 1, 2, 3]]}


def _layers(n_opaque, n_transparent, front_to_back, w=32, h=64):
    """Full-screen quads, the transparent ones in front; submitted front to back or back
    to front."""
    mats, objs = {}, []
    zs = [float(k) for k in range(n_opaque + n_transparent)][::-1]   # nearest first
    for k, z in enumerate(zs):
        op = 0.5 if k < n_transparent else 1.0
        mats[f"m{k}"] = {"ka": [0.1 * (k % 7), 0.5, 1.0 - 0.015 * k], "kd": 0.0, "opacity": op}
        objs.append({"name": f"q{k}", "shape": _quad(z), "material": f"m{k}"})
    if not front_to_back:
        objs = objs[::-1]
    return scene_from_dict({
        "image": {"width": w, "height": h, "background": [0, 0, 0]},
        "camera": {"type": "orthographic", "origin": [0, 0, 60], "target": [0, 0, 0],
                   "height": 3},
        "materials": mats, "objects": objs,
        "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "abuffer", "shading": "flat"}})


@pytest.mark.parametrize("front_to_back", [True, False])
@pytest.mark.parametrize("samples", [1, 4])
def test_stacked_planes_image_unchanged_and_storage_bounded(front_to_back, samples):
    # 50 opaque and 3 transparent full-screen quads: depth complexity 53 (x1-2 triangles)
    scene = _layers(50, 3, front_to_back)
    g = build_geometry(scene, None)
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    mats = material_table(scene.materials, g.material_names)
    lights = light_table(scene.lights)
    opacity = mats.opacity[g.face_material]
    a, b = _both(g, cam, samples, opacity)
    # the composited image is bitwise the same (the lists are)
    ra, aa = composite(a, g, cam, mats, lights, "phong", "flat")
    rb, ab_ = composite(b, g, cam, mats, lights, "phong", "flat")
    np.testing.assert_array_equal(ra, rb)
    np.testing.assert_array_equal(aa, ab_)
    np.testing.assert_allclose(aa, 1.0, atol=1e-6)
    s, w, h = a.stats, scene.image.width, scene.image.height
    # visible layers: the 3 transparent quads and the front opaque one, each by the one or
    # two triangles of its quad that cover some sample of the pixel
    lengths = a.lists.list_lengths()
    assert lengths.min() >= 4 and lengths.max() <= 8
    assert s["fragments"] == lengths.sum()
    assert s["fragments_built"] >= 53 * w * h
    band_visible = max(int(lengths[r:r + _BAND_H].sum()) for r in range(0, h, _BAND_H))
    if front_to_back:
        # every fragment behind the front opaque quad is dropped on arrival: a band never
        # holds more than its visible layers, and nothing is dropped late
        assert s["fragments_dropped_late"] == 0
        assert s["peak_band_fragments"] == band_visible
    else:
        # back to front, a band holds what arrived before the nearer quads did
        assert s["peak_band_fragments"] <= 53 * 2 * _BAND_H * w
    # storage: the kept lists plus one band per thread, against every fragment at once
    assert s["fragments"] + s["peak_band_fragments"] <= s["peak_fragments"]
    assert s["peak_fragments"] <= 2 * s["fragments"] + 2 * s["peak_band_fragments"]
    assert b.stats["peak_fragments"] >= s["fragments_built"]
    if front_to_back:
        assert s["peak_fragments"] < s["fragments_built"] / 5
