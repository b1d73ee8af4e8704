"""The LLVM probe is recorded, and a render works with whichever variant it picks."""

import json
from pathlib import Path

import numpy as np

from renderlab.reference.render import render_job
from renderlab.reference.variant import VARIANTS, probe_llvm, resolve_variant

from tests.helpers import plane_scene


def test_probe_is_recorded_and_cached():
    first = probe_llvm()
    assert isinstance(first["ok"], bool) and first["reason"]
    assert first["cache_file"] and Path(first["cache_file"]).exists()
    stored = json.loads(Path(first["cache_file"]).read_text())
    assert stored["key"] == first["key"] and stored["ok"] == first["ok"]
    again = probe_llvm()
    assert again["cached"] is True and again["ok"] == first["ok"]


def test_render_with_resolved_variant():
    variant = resolve_variant("auto")
    assert variant in VARIANTS
    assert variant == ("llvm_ad_rgb" if probe_llvm()["ok"] else "scalar_rgb")
    scene, geo = plane_scene([{"type": "point", "position": [0, 2, 0], "intensity": [2, 2, 2]}],
                             width=16, height=12)
    arrays, info = render_job(scene, geo, pixel_centres=True, aovs=False)
    assert info["variant"] == variant
    assert arrays["rgb"].shape == (12, 16, 3)
    assert np.isfinite(arrays["rgb"]).all() and arrays["rgb"].max() > 0


def test_scalar_variant_matches_auto():
    scene, geo = plane_scene([{"type": "point", "position": [0, 2, 0], "intensity": [2, 2, 2]}],
                             width=16, height=12)
    a, _ = render_job(scene, geo, pixel_centres=True, aovs=False)
    b, info = render_job(scene, geo, pixel_centres=True, aovs=False, variant="scalar_rgb")
    assert info["variant"] == "scalar_rgb"
    np.testing.assert_allclose(a["rgb"], b["rgb"], rtol=1e-4, atol=1e-6)


def test_scalar_and_jit_map_shapes_to_the_same_objects():
    """shape_index is 1 + position in scene.shapes() in scalar, a registry id in JIT."""
    from tests.helpers import make_scene

    objs = [{"shape": {"type": "plane", "size": [6, 6]}, "material": "m"},
            {"shape": {"type": "torus"}, "material": "m",        # no exact form: the mesh
             "transform": {"translate": [-1.2, 0.3, 0]}},
            {"shape": {"type": "cylinder"}, "material": "m",     # side + two caps
             "transform": {"scale": [0.4, 0.5, 0.4], "translate": [1.0, 0.5, 0.2]}},
            {"shape": {"type": "sphere"}, "material": "m",
             "transform": {"scale": 0.4, "translate": [0.0, 0.4, 1.0]}}]
    cam = {"type": "perspective", "origin": [0.5, 3.0, 4.0], "target": [0, 0.3, 0], "fov": 50}
    scene = make_scene(objs, {"m": {}}, [{"type": "point", "position": [1, 3, 2],
                                          "intensity": [5, 5, 5]}], cam, 32, 24,
                       reference={"kind": "analytic"})
    from renderlab.scene.build import build_geometry

    geo = build_geometry(scene)
    a, ia = render_job(scene, geo, pixel_centres=True)
    b, ib = render_job(scene, geo, pixel_centres=True, variant="scalar_rgb")
    assert ia["analytic_objects"] == ib["analytic_objects"] == [0, 2, 3]
    assert set(np.unique(b["object_id"])) >= {-1, 0, 2, 3}
    np.testing.assert_array_equal(a["object_id"], b["object_id"])
    # float32 intersections differ slightly between the variants at grazing angles
    np.testing.assert_allclose(a["rgb"], b["rgb"], rtol=1e-3, atol=1e-6)


def test_failed_probe_falls_back_to_scalar(monkeypatch):
    import pytest

    import renderlab.reference.variant as variant
    from renderlab.errors import RenderlabError

    monkeypatch.setattr(variant, "probe_llvm", lambda force=False: {
        "ok": False, "reason": "exit 134: LLVM ERROR: Cannot select fminimum"})
    assert variant.resolve_variant("auto") == "scalar_rgb"
    assert variant.resolve_variant("scalar_rgb") == "scalar_rgb"
    with pytest.raises(RenderlabError, match="llvm_ad_rgb cannot run"):
        variant.resolve_variant("llvm_ad_rgb")


def test_cache_dir_off_names_no_folder(monkeypatch):
    """``RENDERLAB_CACHE_DIR=off`` turns the caches off; the probe's record never lands
    in a folder called ``off``."""
    from renderlab.reference import variant

    monkeypatch.setenv("RENDERLAB_CACHE_DIR", "off")
    assert Path("off") not in variant._cache_dirs()
    monkeypatch.setenv("RENDERLAB_CACHE_DIR", "/tmp/somewhere")
    assert variant._cache_dirs()[0] == Path("/tmp/somewhere")
