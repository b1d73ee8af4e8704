"""explain.json's numbers match the run's counters (run.json's ``visibility`` block), each
derived again from what was recorded, or by another method, not copied from the counter."""

import numpy as np
import pytest

import renderlab
from renderlab.explain import explain
from renderlab.visibility.area_subdivision.explain import leaves
from renderlab.visibility.scanline.explain import coherence_maps
from renderlab.raster.rasterize import coverage_counts
from renderlab.raster.setup import prepare
from renderlab.visibility.area_subdivision import STOP_CONDITIONS
from tests.helpers import ROOT

SCENES = [("coloured-lights", ["image.width=80", "image.height=60"]),
          ("concave-torus", ["image.width=64", "image.height=48"]),
          ("spheres-shading", ["image.width=72", "image.height=40", "render.samples=4"])]


def _scene(name, extra, method):
    return renderlab.load_scene(ROOT / f"configs/{name}.yaml",
                                extra + [f"render.visibility={method}"])


@pytest.mark.parametrize("name,extra", SCENES, ids=[s[0] for s in SCENES])
def test_warnock_leaves_per_stop_condition(name, extra, tmp_path):
    scene = _scene(name, extra, "area_subdivision")
    doc = explain(scene, tmp_path, reference=False)
    plain = renderlab.render(scene).stats["visibility"]          # what run.json holds
    assert doc["area_subdivision"]["leaves_by_stop_condition"] == \
        plain["areas_by_stop_condition"]
    # from the recorded quadtree: leaves tile the image, and every visited area is a leaf
    # or was subdivided
    rec = renderlab.render(scene, record=True).record
    lv = leaves(rec)
    h, w = scene.image.height, scene.image.width
    assert ((lv[:, 1] - lv[:, 0] + 1) * (lv[:, 3] - lv[:, 2] + 1)).sum() == h * w
    assert (rec["leaf_at"] >= 0).all()
    assert len(lv) + plain["areas_subdivided"] == plain["areas_visited"]
    counted = np.bincount(lv[:, 4], minlength=4)
    assert {k: int(counted[i]) for i, k in enumerate(STOP_CONDITIONS)} == \
        plain["areas_by_stop_condition"]
    # a leaf stopped by "one surface" or "surrounding obscures" shows one face
    prim = renderlab.render(scene).fragments.prim
    for i0, i1, j0, j1, c in lv[(lv[:, 4] == 2)][:50]:
        assert len(np.unique(prim[i0:i1 + 1, j0:j1 + 1])) == 1


@pytest.mark.parametrize("name,extra", SCENES, ids=[s[0] for s in SCENES])
def test_scanline_saved_depth_evaluations(name, extra, tmp_path):
    scene = _scene(name, extra, "scanline")
    doc = explain(scene, tmp_path, reference=False)["scanline"]
    r = renderlab.render(scene, record=True)
    st = renderlab.render(scene).stats["visibility"]
    assert doc["depth_evaluations"] == st["depth_evaluations"]
    assert doc["depth_evaluations_saved"] == st["depth_evaluations_saved"]
    # flags on per sample = the surfaces covering it, counted by the depth buffer's
    # rasterizer (another code path)
    cc = coverage_counts(prepare(r.geometry, r.camera, r.record["front_mask"],
                                 scene.render.samples))
    assert np.array_equal(r.record["flags_on"], cc)
    ev, sv = coherence_maps(r.record)
    assert ev.sum() + sv.sum() == cc.sum() == st["samples_covered"]
    # the recorded active list, row by row: its spans add up to the flags on that row
    row = doc["row"]
    on = np.zeros(scene.image.width, np.int64)
    for e in doc["active_edge_list"]:
        if e["first_col"] >= 0:
            on[e["first_col"]:e["end_col"]] += 1
    assert np.array_equal(on, cc[row, :, 0])
    assert doc["active_edge_list_length"] <= st["ael_max"]


def test_faces_culled_and_the_picked_face(tmp_path):
    scene = _scene("spheres-shading", ["image.width=64", "image.height=24"], "zbuffer")
    doc = explain(scene, tmp_path, reference=False)["backface"]
    r = renderlab.render(scene)
    assert doc["faces_culled"] == r.stats["faces_culled"] > 0
    g = r.geometry
    for key, sign in (("picked_culled", 1), ("picked_kept", -1)):
        p = doc[key]
        v = np.asarray(p["V"])
        n = np.asarray(p["N"])
        assert np.isclose(v @ n, p["V_dot_N"], rtol=1e-12)
        assert np.sign(p["V_dot_N"]) == sign
        assert p["verdict"] == ("back" if sign > 0 else "front")
        # V from the eye to the face's first vertex, N its normal (recomputed here)
        f = p["face"]
        a, b, c = g.vertices[g.faces[f]]
        assert np.allclose(v, a - r.camera.eye)
        nn = np.cross(b - a, c - a)
        assert np.allclose(n / np.linalg.norm(n), nn / np.linalg.norm(nn))


def test_depth_complexity_counts_the_depth_tests(tmp_path):
    scene = _scene("coloured-lights", ["image.width=80", "image.height=60",
                                       "render.samples=4"], "zbuffer")
    doc = explain(scene, tmp_path, reference=False)["zbuffer"]
    zb = renderlab.render(scene).stats["visibility"]
    sl = renderlab.render(scene.model_copy(update={"render": scene.render.model_copy(
        update={"visibility": "scanline"})})).stats["visibility"]
    assert doc["fragments_tested"] == zb["samples_covered"] == sl["samples_covered"]


def test_abuffer_fragment_counts_and_zoom(tmp_path):
    scene = _scene("coloured-lights", ["image.width=80", "image.height=60",
                                       "render.samples=4"], "abuffer")
    doc = explain(scene, tmp_path, reference=False)["abuffer"]
    r = renderlab.render(scene)
    lists = r.fragments.lists
    assert doc["fragments"] == r.stats["visibility"]["fragments"] == lists.n_fragments
    z = doc["zoom"]
    i, j = z["pixel"]
    assert z["composited_rgb"] == [float(x) for x in r.image[i, j]]
    masks = [int(f["mask"][::-1], 2) for f in z["fragments_front_to_back"]]
    p = i * scene.image.width + j
    assert masks == [int(m) for m in lists.frag_mask[lists.pixel_start[p]:
                                                      lists.pixel_start[p + 1]]]
    full = (1 << 4) - 1
    assert any(m != full for m in masks)          # an edge pixel: a partial mask
    # the visible sample's face is the first fragment covering it, front to back
    for s in range(4):
        cover = [f["face"] for f, m in zip(z["fragments_front_to_back"], masks)
                 if m >> s & 1]
        assert (cover[0] if cover else -1) == r.fragments.prim[i, j, s]


def test_abuffer_run_as_the_depth_buffer_still_shows_lists(tmp_path):
    scene = _scene("coloured-lights", ["image.width=48", "image.height=36"], "abuffer")
    doc = explain(scene, tmp_path, reference=False)
    assert doc["visibility_run"] == "zbuffer" and doc["abuffer"]["note"]
    assert doc["abuffer"]["fragments"] > 0


@pytest.mark.parametrize("method", ["area_subdivision", "scanline", "abuffer"])
def test_explain_json_against_run_json(method, tmp_path):
    """The files themselves: ``renderlab render``'s run.json and ``renderlab explain``'s
    explain.json agree on the counters the figures show."""
    import json

    from renderlab.cli import main

    args = [str(ROOT / "configs/coloured-lights.yaml"), "image.width=56", "image.height=40",
            f"render.visibility={method}", "render.samples=4"]
    assert main(["render", *args, "--out", str(tmp_path / "r")]) == 0
    assert main(["explain", *args, "--out", str(tmp_path / "e")]) == 0
    run = json.loads((tmp_path / "r/run.json").read_text())["stats"]
    ex = json.loads((tmp_path / "e/explain.json").read_text())
    vis = run["visibility"]
    assert ex["backface"]["faces_culled"] == run["faces_culled"]
    assert ex["run_stats"]["visibility"] == vis
    if method == "area_subdivision":
        assert ex[method]["leaves_by_stop_condition"] == vis["areas_by_stop_condition"]
    elif method == "scanline":
        assert ex[method]["depth_evaluations_saved"] == vis["depth_evaluations_saved"]
        assert ex[method]["depth_evaluations"] == vis["depth_evaluations"]
    else:
        assert ex[method]["fragments"] == vis["fragments"]
