"""The scan-line method: equal to the depth buffer on every sample, and its coherence counters."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.visibility.backface import front_facing
from renderlab.visibility.scanline import scanline
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import (CONFIGS, ROOT, config_view, examples_in_suite, interpenetrating_pair,
                           look_at, mesh, pixel_ortho, random_cubes, random_triangles, raster_quad,
                           raster_to_world, stack)

W, H = 96, 72


def _same(geometry, camera, front_mask=None, samples=1):
    """Both methods; asserts prim (and so depth, bary) agree on every sample."""
    ref = zbuffer(geometry, camera, front_mask, samples)
    fb = scanline(geometry, camera, front_mask, samples)
    bad = ref.prim != fb.prim
    assert not bad.any(), f"{bad.sum()} samples differ, e.g. {np.argwhere(bad)[:5]}"
    np.testing.assert_array_equal(fb.depth, ref.depth)
    np.testing.assert_array_equal(fb.bary[ref.prim >= 0], ref.bary[ref.prim >= 0])
    # the same coverage test: every covered sample counted once per covering surface
    assert fb.stats["samples_covered"] == ref.stats["samples_covered"]
    assert fb.stats["method"] == "scanline"
    st_ = fb.stats
    assert st_["depth_evaluations"] + st_["depth_evaluations_saved"] == st_["samples_covered"]
    assert st_["single_surface_samples"] + st_["overlap_samples"] == int((fb.prim >= 0).sum())
    return ref, fb


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_configs_equal_zbuffer(path):
    assert len(CONFIGS) >= 6
    _, g, cam = config_view(path, W, H, "render.visibility=zbuffer")
    for mask in (None, front_facing(g, cam)):
        for samples in (1, 4):
            ref, fb = _same(g, cam, mask, samples)
            assert (ref.prim >= 0).any()


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 30),
       kind=st.sampled_from(["perspective", "orthographic"]), samples=st.sampled_from([1, 4]))
def test_random_triangles_equal_zbuffer(seed, n, kind, samples):
    g = random_triangles(seed, n)
    cam = look_at((0.2, 0.1, 4.0), (0, 0, -1), fov=60, width=64, height=48, near=0.5,
                  kind=kind, ortho_height=6.0)
    _same(g, cam, None, samples)


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6), cull=st.booleans(),
       samples=st.sampled_from([1, 4]))
def test_random_cubes_equal_zbuffer(seed, n, cull, samples):
    g = random_cubes(seed, n)
    cam = look_at((0.0, 0.5, 5.0), (0, 0, -2), fov=55, width=64, height=48, near=0.5)
    _same(g, cam, front_facing(g, cam) if cull else None, samples)


def test_intersecting_triangles_and_rechecks():
    # two interpenetrating triangles: the visible one switches along the intersection line
    t1, t2 = interpenetrating_pair()
    g = mesh(np.vstack([t1, t2]), [[0, 1, 2], [3, 4, 5]])
    cam = look_at((0.3, 0.2, 6.0), (0, 0, 0), fov=50, width=96, height=80)
    ref, fb = _same(g, cam, None, 4)
    assert set(np.unique(fb.prim)) == {-1, 0, 1}
    assert fb.stats["depth_evaluations"] > 0


def test_coincident_faces_tie_like_zbuffer():
    # the same triangle twice (an exact tie everywhere): the depth buffer keeps the first
    # drawn; the scan-line method's exact re-check breaks ties the same way
    v = raster_to_world([[5.3, 4.1], [40.7, 9.2], [12.2, 37.9]], 48, 48, -1.0)
    g = mesh(np.vstack([v, v]), [[0, 1, 2], [3, 4, 5]])
    ref, fb = _same(g, pixel_ortho(48, 48), None, 1)
    assert set(np.unique(fb.prim)) == {-1, 0}
    n = int((fb.prim == 0).sum())
    assert fb.stats["depth_evaluations"] == 2 * n
    assert fb.stats["depth_rechecks"] == 2 * n


def _coverage(g, cam):
    return zbuffer(g, cam, None, 1).prim[..., 0] >= 0


def test_two_surfaces_course_example():
    """The course's figure: S1 (nearer) and S2 on the same scan lines.

    On the upper scan lines (like "scan line 1") the two surfaces lie side by side: each
    span has one flag on, no depth is computed. Lower down (like "scan line 2") the spans
    overlap: only there are depths computed, two per sample (one per surface).
    """
    w, h = 96, 64
    cam = pixel_ortho(w, h)
    # S1: a slanted quad ABCD on the left; S2: EFGH, right of S1 at the top and
    # overlapping it further down (the x-extent of S1 grows with y)
    s1 = raster_quad([[10.3, 6.2], [40.2, 6.2], [60.7, 50.4], [10.3, 50.4]], 2.0, w, h)
    s2 = raster_quad([[45.6, 3.1], [85.2, 3.1], [85.2, 58.3], [45.6, 58.3]], -3.0, w, h)
    g1, g2 = mesh(*s1), mesh(*s2)
    c1, c2 = _coverage(g1, cam), _coverage(g2, cam)
    both = c1 & c2
    rows_both = np.flatnonzero(both.any(axis=1))
    rows_side = np.flatnonzero((c1.any(axis=1) & c2.any(axis=1)) & ~both.any(axis=1))
    assert len(rows_side) > 5 and len(rows_both) > 5    # scan lines of both kinds

    g = mesh(*stack(s2, s1))                                      # S2 first
    ref, fb = _same(g, cam, None, 1)
    prim = fb.prim[..., 0]
    assert np.all(prim[both] // 2 == 1)                   # S1 (faces 2, 3) in front
    assert np.all(prim[c2 & ~c1] // 2 == 0)
    st_ = fb.stats
    n_ov = int(both.sum())
    assert st_["overlap_samples"] == n_ov
    assert st_["depth_evaluations"] == 2 * n_ov
    assert st_["depth_rechecks"] == 0                     # depths far apart: no re-check
    assert st_["single_surface_samples"] == int((c1 | c2).sum()) - n_ov
    assert st_["depth_evaluations_saved"] == int(c1.sum() + c2.sum()) - 2 * n_ov

    # only the side-by-side scan lines: crop S1 to the upper rows -> no depth at all
    top = rows_side.max() + 0.2
    s1t = raster_quad([[10.3, 6.2], [40.2, 6.2], [40.2 + 20.5 * (top - 6.2) / 44.2, top],
                       [10.3, top]], 2.0, w, h)
    gt = mesh(*stack(s2, s1t))
    _, fbt = _same(gt, cam, None, 1)
    assert fbt.stats["depth_evaluations"] == 0
    assert fbt.stats["overlap_samples"] == 0
    assert fbt.stats["depth_evaluations_saved"] == fbt.stats["samples_covered"] > 0
    # spans per side-by-side scan line: S1 (split by its diagonal) and S2 (split too)
    assert fbt.stats["spans"] >= 2 * len(rows_side)


def test_two_surfaces_samples4_counts():
    w, h = 64, 48
    cam = pixel_ortho(w, h)
    s1 = raster_quad([[8.3, 6.1], [40.3, 6.1], [40.3, 30.6], [8.3, 30.6]], 1.0, w, h)
    s2 = raster_quad([[25.4, 15.2], [55.7, 15.2], [55.7, 40.9], [25.4, 40.9]], -1.0, w, h)
    g = mesh(*stack(s1, s2))
    ref, fb = _same(g, cam, None, 4)
    # samples at (j + 0.25|0.75, i + 0.25|0.75): count the overlap analytically
    xs = np.add.outer(np.arange(w), [0.25, 0.75]).ravel()
    ys = np.add.outer(np.arange(h), [0.25, 0.75]).ravel()
    nx = ((xs > 25.4) & (xs < 40.3)).sum()
    ny = ((ys > 15.2) & (ys < 30.6)).sum()
    assert fb.stats["depth_evaluations"] == 2 * nx * ny
    n1 = ((xs > 8.3) & (xs < 40.3)).sum() * ((ys > 6.1) & (ys < 30.6)).sum()
    n2 = ((xs > 25.4) & (xs < 55.7)).sum() * ((ys > 15.2) & (ys < 40.9)).sum()
    assert (fb.prim // 2 == 0).sum() == n1                # S1 (nearer) whole
    assert (fb.prim // 2 == 1).sum() == n2 - nx * ny      # S2 less the overlap
    assert fb.stats["overlap_samples"] == nx * ny


def test_coherence_saves_depth_on_separate_surfaces():
    # a grid of separate quads, mostly not overlapping: almost no depth evaluations
    w, h = 96, 64
    quads = []
    for r in range(4):
        for c in range(6):
            x0, y0 = 2.3 + 15.5 * c, 1.7 + 15.5 * r
            size = 14.0 if (r, c) != (1, 2) else 24.0   # one quad overlaps its neighbours
            quads.append(raster_quad([[x0, y0], [x0 + size, y0], [x0 + size, y0 + size],
                                      [x0, y0 + size]], -float(len(quads) % 5), w, h))
    g = mesh(*stack(*quads))
    ref, fb = _same(g, pixel_ortho(w, h), None, 1)
    st_ = fb.stats
    assert st_["depth_evaluations"] > 0
    assert st_["depth_evaluations_saved"] > 0.8 * st_["samples_covered"]
    assert st_["spans"] > 0

    # and a culled sphere (no overlaps at all): every depth evaluation saved
    _, gs, cam = config_view(ROOT / "configs" / "spheres-shading.yaml", 64, 48)
    _, fbs = _same(gs, cam, front_facing(gs, cam), 1)
    assert fbs.stats["depth_evaluations"] == 0
    assert fbs.stats["depth_evaluations_saved"] == fbs.stats["samples_covered"] > 0


def test_empty_and_offscreen():
    g = mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int32))
    fb = scanline(g, pixel_ortho(16, 16), None, 4)
    assert np.all(fb.prim == -1) and fb.stats["spans"] == 0
    v = raster_to_world([[-40.0, -30.0], [-10.0, -35.0], [-20.0, -5.0]], 16, 16, 0.0)
    _same(mesh(v, [[0, 1, 2]]), pixel_ortho(16, 16), None, 1)
