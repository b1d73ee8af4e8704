"""Coplanar and nearly coplanar overlapping faces (z-fighting).

* Exactly coplanar faces (same plane, different corners and diagonals, so their depths
  at a sample come from different roundings): the result is deterministic across runs
  and identical across every depth method, because all of them decide with the depth
  buffer's float64 NDC z and the same tie rule (first submitted wins).
* Float32 against float64 depth: for two faces a relative distance ``delta`` apart, how
  often a float32 depth (what a GPU depth buffer stores) orders them differently from
  float64 (what renderlab's depth test compares). Measured and printed, asserted only to
  be 0 where the float64 gap is far above float32's resolution.

Remedy, as it exists: renderlab's depth test is float64 NDC z (``raster/rasterize.py``,
``zb``), exact ties go to the first submitted face, and every method reuses that rule
(depth sort, scan-line, area subdivision and A-buffer docstrings), so z-fighting is
deterministic and method-independent. There is no depth-offset (polygon offset) option:
a scene that wants one surface on top of a coplanar one must move it (a decal offset
of ~1e-6 of the view distance is resolved in float64 at any far / near the loader
accepts).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.helpers import look_at, mesh, raycast, stack
from tests.stress.common import (DEPTH_METHODS, examples, ids_agree, measure,
                                 visibility_every_method)

SIZE = 48


def tilted_quad(center, half, normal, spin):
    """(vertices (4, 3), faces (2, 3)) of a square in the plane (center, normal)."""
    n = np.asarray(normal, float)
    n /= np.linalg.norm(n)
    a = np.cross(n, [0.3, 1.0, 0.2])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    c, s = np.cos(spin), np.sin(spin)
    u, w = c * a + s * b, -s * a + c * b
    p = np.asarray(center, float)
    v = np.array([p - half * u - half * w, p + half * u - half * w, p + half * u + half * w,
                  p - half * u + half * w])
    return v, np.array([[0, 1, 2], [0, 2, 3]])


NORMAL = (0.2, 0.3, 1.0)
CAM = dict(origin=(0.4, 0.5, 6.0), target=(0.0, 0.0, 0.0), width=SIZE, height=SIZE,
           fov=40, near=0.5, far=50.0)


def coplanar_pair(shift, spin):
    """Two overlapping squares in one plane, the second shifted in-plane and spun."""
    v0, f0 = tilted_quad((0, 0, 0), 1.2, NORMAL, 0.0)
    n = np.asarray(NORMAL) / np.linalg.norm(NORMAL)
    d = np.cross(n, [1.0, 0, 0])
    v1, f1 = tilted_quad(shift * d - np.dot(shift * d, n) * n, 1.0, NORMAL, spin)
    return stack((v0, f0), (v1, f1))


OTHERS = [m for m in DEPTH_METHODS if m != "zbuffer"]


@pytest.mark.parametrize("method", OTHERS)
@examples(6, full=60)
@given(shift=st.floats(-0.5, 0.5), spin=st.floats(0.0, 1.5))
def test_coplanar_deterministic_and_method_independent(method, shift, spin):
    v, f = coplanar_pair(shift, spin)
    g = mesh(v, f, smooth=False)
    cam = look_at(**CAM)
    first = visibility_every_method(g, cam, methods=("zbuffer", method))
    again = visibility_every_method(g, cam, methods=("zbuffer", method))
    for m in first:
        assert np.array_equal(first[m].prim, again[m].prim), f"{m} not deterministic"
    assert ids_agree(first, methods=(method,)) == {method: 0}


def test_coplanar_zfighting_pattern_is_identical_across_methods():
    """The pattern itself (which face wins where) exists and is the same everywhere."""
    v, f = coplanar_pair(0.23, 0.7)
    g = mesh(v, f, smooth=False)
    bufs = visibility_every_method(g, look_at(**CAM))
    ref = bufs["zbuffer"].prim
    both = np.isin(ref, [0, 1]) | np.isin(ref, [2, 3])
    won_second = int(np.isin(ref, [2, 3]).sum())
    agree = ids_agree(bufs)
    measure("coplanar ties", f"two coplanar squares: second face wins {won_second} of "
                             f"{int(both.sum())} covered samples in the depth buffer; "
                             f"samples differing from it: {agree}")
    assert agree == {m: 0 for m in DEPTH_METHODS}


def ndc_z(depth, near, far):
    """Perspective NDC z in [-1, 1] of view depth (float64)."""
    return (far + near) / (far - near) - 2.0 * far * near / ((far - near) * depth)


def disagreement(delta, near=CAM["near"], far=CAM["far"]):
    """(fraction of overlap samples where float32 NDC z orders the two faces differently
    from float64, float64 ids vs renderlab mismatches) for a square ``delta`` (relative to
    the view distance) in front of a bigger one."""
    cam = look_at(**dict(CAM, near=near, far=far))
    dist = np.linalg.norm(np.asarray(CAM["origin"]))
    n = np.asarray(NORMAL) / np.linalg.norm(NORMAL)
    back = tilted_quad((0, 0, 0), 1.2, NORMAL, 0.0)
    front = tilted_quad(delta * dist * n, 1.0, NORMAL, 0.6)
    d_back = raycast(mesh(*back, smooth=False), cam)[1][..., 0]
    d_front = raycast(mesh(*front, smooth=False), cam)[1][..., 0]
    both = np.isfinite(d_back) & np.isfinite(d_front)
    z64b, z64f = ndc_z(d_back, near, far), ndc_z(d_front, near, far)
    z32b, z32f = z64b.astype(np.float32), z64f.astype(np.float32)
    # both submitted back first: a tie keeps the back face (first submitted)
    front64 = z64f < z64b
    front32 = z32f < z32b
    frac = float(np.count_nonzero((front64 != front32) & both) / max(both.sum(), 1))
    g = mesh(*stack(back, front), smooth=False)
    fb = visibility_every_method(g, cam, methods=("zbuffer",))["zbuffer"]
    ours = np.isin(fb.prim[..., 0], [2, 3])
    mism = int(np.count_nonzero((ours != front64) & both))
    return frac, mism, int(both.sum())


@pytest.mark.parametrize("far", [50.0, 5000.0])
def test_float32_vs_float64_depth_disagreement(far):
    rows = []
    for delta in (1e-3, 1e-5, 1e-6, 1e-7, 1e-8):
        frac, mism, n = disagreement(delta, far=far)
        rows.append(f"{delta:g}: {frac:.1%}")
        assert mism == 0, f"renderlab's float64 ordering differs at {mism} samples"
        if delta >= 1e-5 and far <= 50:
            assert frac == 0.0
    measure(f"f32 vs f64 depth (far/near {far / CAM['near']:g})",
            "front face wrongly ordered by float32 NDC z at: " + ", ".join(rows)
            + "; float64 (renderlab) right at every sample")


def face_on_pair():
    """Two overlapping squares in a plane facing the eye: every corner has one NDC z."""
    cam = look_at((0.0, 0.0, 6.0), (0.0, 0.0, 0.0), width=SIZE, height=SIZE, fov=40,
                  near=0.5, far=50.0)
    q0 = tilted_quad((0, 0, 0), 1.2, (0, 0, 1), 0.0)
    q1 = tilted_quad((0.3, 0.1, 0), 1.0, (0, 0, 1), 0.7)
    return mesh(*stack(q0, q1), smooth=False), cam


@pytest.mark.parametrize("scene", ["tilted", "face_on"])
@pytest.mark.parametrize("samples", [1, 4])
def test_depth_sort_settles_tie_groups_with_the_depth_buffers_depths(scene, samples):
    from renderlab.visibility.depth_sort.kernel import paint as _paint, run as _depth_sort
    from renderlab.visibility.zbuffer import zbuffer

    if scene == "tilted":
        g, cam = mesh(*coplanar_pair(0.23, 0.7), smooth=False), look_at(**CAM)
    else:
        g, cam = face_on_pair()
    z = zbuffer(g, cam, None, samples)
    rec, rec_unbinned = {}, {}
    a = _depth_sort(g, cam, None, samples, True, rec, 0)
    b = _depth_sort(g, cam, None, samples, True, rec_unbinned, -1)
    assert np.array_equal(a.prim, z.prim) and np.array_equal(b.prim, z.prim)
    assert a.stats["coplanar_pairs"] > 0 and a.stats["tie_groups"] == 1
    assert a.stats["tie_samples"] > 0
    for key in ("tie_pairs", "tie_group", "order", "pieces"):
        assert np.array_equal(rec[key], rec_unbinned[key])
    # the record replays to the method's ids with its tie groups, and not without them:
    # a plain painter's order is wrong on part of the overlap (the z-fighting pattern)
    order = rec["order"]
    painted = rec["piece_face"][order]

    def replay(ties, batches):
        ids = np.full(a.prim.shape, -1, np.int32)
        for j0, j1 in batches:
            _paint(np.ascontiguousarray(rec["pieces"][order[j0:j1]]), rec["offsets"],
                   rec["band_h"], ids, ties, j0)
        return np.where(ids >= 0, painted[np.maximum(ids, 0)], -1)

    k = len(order)
    assert np.array_equal(replay(rec["ties"], [(0, k)]), a.prim)
    assert np.array_equal(replay(rec["ties"], [(j, j + 1) for j in range(k)]), a.prim)
    assert np.count_nonzero(replay(None, [(0, k)]) != a.prim) > 10 * samples



@examples(16, full=200)
@given(seed=st.integers(0, 2**31 - 1), crossing=st.booleans())
def test_depth_sort_equals_depth_buffer_on_coplanar_stacks(seed, crossing):
    """2 to 5 coplanar squares, with triangles crossing their plane (splits of tie group
    members, whose pieces take their place in the group): every sample as the depth
    buffer, binned or not."""
    from renderlab.visibility.depth_sort.kernel import run as _depth_sort
    from renderlab.visibility.zbuffer import zbuffer

    rng = np.random.default_rng(seed)
    n = np.asarray(NORMAL) / np.linalg.norm(NORMAL)
    d1 = np.cross(n, [1.0, 0, 0])
    d1 /= np.linalg.norm(d1)
    d2 = np.cross(n, d1)
    parts = [tilted_quad(rng.uniform(-0.6, 0.6) * d1 + rng.uniform(-0.6, 0.6) * d2,
                         rng.uniform(0.3, 1.0), NORMAL, rng.uniform(0, 3))
             for _ in range(rng.integers(2, 6))]
    if crossing:
        parts += [(rng.uniform(-1, 1, (3, 3)), np.array([[0, 1, 2]])) for _ in range(3)]
    g = mesh(*stack(*parts), smooth=False)
    cam = look_at(**CAM)
    for samples in (1, 4):
        want = zbuffer(g, cam, None, samples).prim
        for tile in (0, -1):
            got = _depth_sort(g, cam, None, samples, True, None, tile)
            assert np.count_nonzero(got.prim != want) == 0, (samples, tile)


def test_explain_painter_replays_a_coplanar_overlap(tmp_path):
    """The explain figure's replay of the painting settles the ties as the render does."""
    import renderlab
    from renderlab.config.loader import scene_from_dict
    from renderlab.explain import explain

    objs = [{"name": f"p{k}", "shape": {"type": "plane", "size": [2, 2]}, "material": f"m{k}",
             "transform": {"rotate": {"axis": [0, 1, 0], "angle": a},
                           "translate": [t, 0, 0]}}
            for k, (a, t) in enumerate(((0, 0.0), (35, 0.4)))]
    data = {
        "name": "coplanar", "image": {"width": 40, "height": 30},
        "camera": {"type": "perspective", "origin": [0.4, 3, 4], "target": [0, 0, 0],
                   "fov": 45},
        "materials": {"m0": {"kd": [0.8, 0.2, 0.1]}, "m1": {"kd": [0.1, 0.3, 0.9]}},
        "objects": objs, "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "depth_sort", "backface_culling": "off"}}
    scene = scene_from_dict(data)
    ours = renderlab.render(scene)
    ref = renderlab.render(scene_from_dict(
        dict(data, render=dict(data["render"], visibility="zbuffer"))))
    assert ours.stats["visibility"]["tie_samples"] > 0
    assert np.array_equal(ours.fragments.prim, ref.fragments.prim)
    doc = explain(scene, tmp_path, reference=False)
    assert doc["depth_sort"]["replay_matches_render"]
