"""The reference cache: content hash, 'cached' without rendering, atomic files, loading."""

import json

import numpy as np
import pytest

import renderlab.reference.render as render_mod
from renderlab.reference.cache import load_reference, make_reference, reference_hash

from tests.helpers import make_geometry, make_scene, polygon_object, quad

LIGHT = {"type": "point", "position": [0.3, 2.0, 0.5], "intensity": [2, 2, 2]}
CAM = {"type": "perspective", "origin": [0.3, 3.0, 2.0], "target": [0, 0, 0], "fov": 60}


def _scene(**over):
    v, f = quad(3.0)
    d = dict(objects=[polygon_object(v, f, name="floor")], materials={"m": {"kd": 0.5}},
             lights=[LIGHT], camera=CAM, width=16, height=12, reference={"spp": 4})
    d.update(over)
    objects, materials, lights, camera = (d.pop(k) for k in ("objects", "materials", "lights",
                                                             "camera"))
    return make_scene(objects, materials, lights, camera, **d)


def _geo(v=None):
    qv, f = quad(3.0)
    return make_geometry([(qv if v is None else v, f, False, None, "m")])


def test_unchanged_is_cached_and_not_rendered(tmp_path, monkeypatch):
    scene, geo = _scene(), _geo()
    first = make_reference(scene, geo, tmp_path)
    assert first.status == "rendered"
    files = {p.name for p in first.path.iterdir()}
    assert files == {"reference.exr", "aov.exr", "stderr.exr", "meta.json"}  # no temp files
    meta = json.loads((first.path / "meta.json").read_text())
    assert meta["hash"] == reference_hash(scene, geo)
    assert meta["variant"] in ("llvm_ad_rgb", "scalar_rgb") and meta["spp"] == 4
    assert meta["kind"] == "textbook" and meta["seconds"]["render"] > 0
    assert meta["versions"]["mitsuba"] and meta["versions"]["drjit"]

    def boom(*a, **k):
        raise AssertionError("rendered although the reference is current")

    monkeypatch.setattr(render_mod, "render_job", boom)
    mtime = (first.path / "reference.exr").stat().st_mtime_ns
    again = make_reference(scene, geo, tmp_path)
    assert again.status == "cached" and again.meta["hash"] == first.meta["hash"]
    assert (first.path / "reference.exr").stat().st_mtime_ns == mtime


def test_change_renders_again_and_force(tmp_path):
    scene, geo = _scene(), _geo()
    assert make_reference(scene, geo, tmp_path).status == "rendered"
    assert make_reference(scene, geo, tmp_path, force=True).status == "rendered"
    changed = _scene(materials={"m": {"kd": 0.7}})
    res = make_reference(changed, geo, tmp_path)
    assert res.status == "rendered" and res.meta["hash"] == reference_hash(changed, geo)


def test_load_reference_round_trip(tmp_path):
    scene, geo = _scene(image={"width": 16, "height": 12, "background": [0.1, 0.2, 0.3]}), _geo()
    res = make_reference(scene, geo, tmp_path)
    ref = load_reference(res.path)
    direct, _ = render_mod.render_job(scene, geo)
    assert ref.rgb.shape == (12, 16, 3) and ref.object_id.dtype == np.int32
    np.testing.assert_array_equal(ref.object_id, direct["object_id"])
    np.testing.assert_allclose(ref.depth, direct["depth"], rtol=1e-6)
    np.testing.assert_allclose(ref.rgb, direct["rgb"], rtol=1e-6)  # same seeds: same image
    assert (ref.alpha == 0).sum() > 20
    np.testing.assert_allclose(ref.rgb[ref.alpha == 0][:, 2], 0.3, rtol=1e-6)
    assert ref.meta["hash"] == res.meta["hash"]
    assert np.all(ref.stderr >= 0) and ref.stderr.shape == (12, 16, 3)


def _moved_vertex():
    v, _ = quad(3.0)
    v = v.copy()
    v[0, 1] += 1e-6
    return v


CHANGES = {
    "mesh": lambda: (_scene(), _geo(_moved_vertex())),
    "transform": lambda: (_scene(objects=[dict(polygon_object(*quad(3.0), name="floor"),
                                               transform={"translate": [0, 0.1, 0]})]), _geo()),
    "material": lambda: (_scene(materials={"m": {"kd": 0.5, "ks": 0.1}}), _geo()),
    "light": lambda: (_scene(lights=[dict(LIGHT, intensity=[2, 2, 2.1])]), _geo()),
    "attenuation": lambda: (_scene(lights=[dict(LIGHT, attenuation=[0, 0.1, 1])]), _geo()),
    "camera": lambda: (_scene(camera=dict(CAM, fov=61)), _geo()),
    "resolution": lambda: (_scene(width=17), _geo()),
    "background": lambda: (_scene(image={"width": 16, "height": 12,
                                         "background": [0, 0, 0.1]}), _geo()),
    "spp": lambda: (_scene(reference={"spp": 16}), _geo()),
    "kind": lambda: (_scene(reference={"spp": 4, "kind": "physical"}), _geo()),
    "specular": lambda: (_scene(render={"specular": "blinn"}), _geo()),
}


@pytest.mark.parametrize("what", list(CHANGES))
def test_every_input_changes_the_hash(what):
    base = reference_hash(_scene(), _geo())
    assert reference_hash(_scene(), _geo()) == base  # deterministic
    assert reference_hash(*CHANGES[what]()) != base


def test_renderlab_only_settings_keep_the_hash():
    base = reference_hash(_scene(), _geo())
    for render in ({"shading": "gouraud"}, {"visibility": "scanline"}, {"samples": 4}):
        assert reference_hash(_scene(render=render), _geo()) == base
    assert reference_hash(_scene(output={"formats": ["png"]}), _geo()) == base
    v, f = quad(3.0)
    per_object = [dict(polygon_object(v, f, name="floor"), shading="flat")]
    assert reference_hash(_scene(objects=per_object), _geo()) == base


def test_each_kind_has_its_own_hash():
    hashes = {kind: reference_hash(_scene(reference={"spp": 4, "kind": kind}), _geo())
              for kind in ("textbook", "analytic", "physical", "direct")}
    assert len(set(hashes.values())) == len(hashes)


def test_direct_meta_says_what_it_traced(tmp_path):
    meta = make_reference(_scene(reference={"spp": 4, "kind": "direct"}), _geo(), tmp_path).meta
    assert meta["kind"] == "direct" and meta["max_depth"] == 2
    assert meta["ambient"].startswith("omitted (direct light only")
