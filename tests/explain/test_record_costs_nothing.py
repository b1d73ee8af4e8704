"""Recording is off in a plain render and changes nothing: a recorded render's outputs are
bitwise those of a plain one, and a plain render records nothing."""

import pytest

import renderlab
from renderlab.registry import INPUTS, VISIBILITY
from tests.helpers import ROOT

CASES = [("coloured-lights", 1), ("concave-torus", 4), ("spheres-shading", 1)]


def _same(a, b):
    for name in ("image", "alpha", "depth", "object_id"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name
    for name in ("prim", "depth", "bary"):
        x, y = getattr(a.fragments, name), getattr(b.fragments, name)
        assert x.tobytes() == y.tobytes(), name
    assert a.stats == b.stats


@pytest.mark.parametrize("method", list(VISIBILITY))
@pytest.mark.parametrize("name,samples", CASES, ids=[c[0] for c in CASES])
def test_recorded_render_is_bitwise_the_plain_one(name, samples, method):
    scene = renderlab.load_scene(ROOT / f"configs/{name}.yaml",
                                 ["image.width=64", "image.height=48",
                                  f"render.samples={samples}", f"render.visibility={method}"])
    plain = renderlab.render(scene)
    rec = renderlab.render(scene, record={"row": 11})
    _same(plain, rec)
    assert plain.record is None
    assert "front_mask" in rec.record
    declared = "record" in VISIBILITY[plain.plan.visibility_run].produces
    assert (set(rec.record) > {"front_mask", "row"}) == declared


def test_record_is_a_declared_input():
    assert "record" in INPUTS
    assert {m for m in VISIBILITY if "record" in VISIBILITY[m].produces} >= \
        {"scanline", "area_subdivision"}


@pytest.mark.parametrize("method", ["scanline", "area_subdivision"])
def test_the_method_without_record_does_no_recording(method, monkeypatch):
    """Off, the kernels get zero-size record arrays (nothing is written or allocated per
    pixel); on, per-pixel ones."""
    import renderlab.visibility.area_subdivision.kernel as asd
    import renderlab.visibility.scanline.kernel as sl

    mod, kernel, args = ((sl, "scan_convert", (-2, -1)) if method == "scanline"
                         else (asd, "warnock", (-2, -1)))
    seen = []
    real = getattr(mod, kernel)

    def spy(*a):
        seen.append(tuple(a[i].size for i in args))
        return real(*a)

    monkeypatch.setattr(mod, kernel, spy)
    scene = renderlab.load_scene(ROOT / "configs/coloured-lights.yaml",
                                 ["image.width=32", "image.height=24",
                                  f"render.visibility={method}"])
    renderlab.render(scene)
    renderlab.render(scene, record=True)
    assert seen[0] == (0, 0) and min(seen[1]) > 0
