"""The A-buffer's kernel builds the lists of its readable reference, with transparent faces
too: the same fragments (triangle, face, centre depth, coverage mask) in the same order,
the same nearest fragment per sample and the same counters, so the composited image is
the same, bit for bit. Its storage follows the visible layers, not the depth complexity:
hidden fragments are dropped while the lists are built."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from renderlab.config.loader import scene_from_dict
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import light_table, material_table
from renderlab.shading.composite import composite
from renderlab.visibility.abuffer import abuffer
from renderlab.visibility.abuffer.kernel import BAND_H
from tests.helpers import CONFIGS, config_view, examples_in_suite, look_at, mesh

#: what the shading stage reads of the lists (composite walks them per sample)
LIST_FIELDS = ("pixel_start", "frag_tri", "frag_face", "frag_z", "frag_mask", "coef",
               "flags", "opacity")
#: the kernel's storage counters (the reference stores every fragment)
STORAGE = {"peak_fragments", "fragments_dropped_on_arrival", "fragments_dropped_late",
           "peak_band_fragments", "fragments_buffered", "implementation"}


def _both(g, cam, samples, opacity):
    a = abuffer(g, cam, None, samples, opacity)
    b = abuffer(g, cam, None, samples, opacity, implementation="reference")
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


@settings(max_examples=examples_in_suite(15), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 40),
       samples=st.sampled_from([1, 4, 8]), transparent=st.sampled_from([0.0, 0.3, 1.0]))
def test_random_scenes_same_lists_as_reference(seed, n, samples, transparent):
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1, 1, (n, 1, 3))
    v = (c + rng.uniform(-0.8, 0.8, (n, 3, 3))).reshape(-1, 3)
    g = mesh(v, np.arange(3 * n).reshape(-1, 3))
    cam = look_at((0.3, 0.4, 5.0), (0, 0, 0), fov=45, width=28, height=22)
    opacity = np.where(rng.uniform(size=n) < transparent, 0.5, 1.0)
    _both(g, cam, samples, opacity if transparent > 0 else None)


@pytest.mark.parametrize("path", CONFIGS[:4], ids=lambda p: p.stem)
def test_configs_same_lists(path):
    _, g, cam = config_view(path, 32, 24, "render.visibility=zbuffer")
    _both(g, cam, 4, None)


def _quad(z):
    return {"type": "polygons", "vertices": [[-9, -9, z], [9, -9, z], [9, 9, z], [-9, 9, z]],
            "faces": [[0, 1, 2, 3]]}


def _layers(n_opaque, n_transparent, front_to_back, w, h, tilt=0.0):
    """Full-screen quads, the transparent ones in front; submitted front to back or back
    to front; ``tilt`` turns each about y (neighbours then interpenetrate)."""
    mats, objs = {}, []
    zs = [float(k) for k in range(n_opaque + n_transparent)][::-1]   # nearest first
    for k, z in enumerate(zs):
        op = 0.5 if k < n_transparent else 1.0
        mats[f"m{k}"] = {"ka": [0.1 * (k % 7), 0.5, 1.0 - 0.015 * k], "kd": 0.0, "opacity": op}
        objs.append({"name": f"q{k}", "shape": _quad(0.0), "material": f"m{k}",
                     "transform": {"rotate": [{"axis": [0, 1, 0],
                                               "angle": tilt * (-1) ** k}],
                                   "translate": [0, 0, z]}})
    if not front_to_back:
        objs = objs[::-1]
    return scene_from_dict({
        "image": {"width": w, "height": h, "background": [0, 0, 0]},
        "camera": {"type": "orthographic", "origin": [0, 0, 60], "target": [0, 0, 0],
                   "height": 3},
        "materials": mats, "objects": objs,
        "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "abuffer", "shading": "flat"}})


def _composited(scene, samples):
    g = build_geometry(scene, None)
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    mats = material_table(scene.materials, g.material_names)
    lights = light_table(scene.lights)
    return g, cam, mats, lights, mats.opacity[g.face_material]


@pytest.mark.parametrize("tilt", [0.0, 20.0])
@pytest.mark.parametrize("samples", [1, 4])
def test_transparent_layers_composite_the_same_as_reference(samples, tilt):
    # 2 transparent quads over 4 opaque ones, interpenetrating when tilted: the kernel's
    # lists, as the shading stage reads them, are the reference's, so the image is too
    g, cam, mats, lights, opacity = _composited(_layers(4, 2, False, 20, 16, tilt), samples)
    assert (opacity < 1).any()
    a, b = _both(g, cam, samples, opacity)
    assert a.lists.list_lengths().max() >= 3        # something to composite
    ra, aa = composite(a, g, cam, mats, lights, "phong", "flat")
    rb, ab_ = composite(b, g, cam, mats, lights, "phong", "flat")
    np.testing.assert_array_equal(ra, rb)
    np.testing.assert_array_equal(aa, ab_)


@pytest.mark.parametrize("front_to_back", [True, False])
@pytest.mark.parametrize("samples", [1, 4])
def test_stacked_planes_storage_follows_visible_layers(front_to_back, samples):
    # 50 opaque and 3 transparent full-screen quads: depth complexity 53 (x1-2 triangles)
    scene = _layers(50, 3, front_to_back, 32, 64)
    g, cam, mats, lights, opacity = _composited(scene, samples)
    fb = abuffer(g, cam, None, samples, opacity)
    rgb, alpha = composite(fb, g, cam, mats, lights, "phong", "flat")
    np.testing.assert_allclose(alpha, 1.0, atol=1e-6)
    s, w, h = fb.stats, scene.image.width, scene.image.height
    # visible layers: the 3 transparent quads and the front opaque one, each by the one or
    # two triangles of its quad that cover some sample of the pixel
    lengths = fb.lists.list_lengths()
    assert lengths.min() >= 4 and lengths.max() <= 8
    assert s["fragments"] == lengths.sum()
    assert s["fragments_built"] >= 53 * w * h
    assert s["fragments_pruned"] == s["fragments_dropped_on_arrival"] + s["fragments_dropped_late"]
    band_visible = max(int(lengths[r:r + BAND_H].sum()) for r in range(0, h, BAND_H))
    if front_to_back:
        # every fragment behind the front opaque quad is dropped on arrival: a band never
        # holds more than its visible layers, and nothing is dropped late
        assert s["fragments_dropped_late"] == 0
        assert s["peak_band_fragments"] == band_visible
        assert s["peak_fragments"] < s["fragments_built"] / 5
    else:
        # back to front, a band holds what arrived before the nearer quads did
        assert s["peak_band_fragments"] <= 53 * 2 * BAND_H * w
    # storage: the kept lists plus one band per thread
    assert s["fragments"] + s["peak_band_fragments"] <= s["peak_fragments"]
    assert s["peak_fragments"] <= 2 * s["fragments"] + 2 * s["peak_band_fragments"]
