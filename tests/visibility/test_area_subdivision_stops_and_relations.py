"""Area subdivision (Warnock): equal to the depth buffer, the chapter's stopping tests on
scenes where their outcome is known, and the four relations of a surface to an area."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.raster.samples import sample_offsets
from renderlab.visibility.area_subdivision import STOP_CONDITIONS, area_subdivision
from renderlab.visibility.area_subdivision.kernel import classify_triangle
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import (CONFIGS, ROOT, config_view, cube, examples_in_suite, look_at, mesh,
                           pixel_ortho, raster_square, raster_to_world, stack)


def _check_equal(g, cam, front_mask=None, samples=1):
    a = area_subdivision(g, cam, front_mask, samples)
    b = zbuffer(g, cam, front_mask, samples)
    assert a.prim.shape == b.prim.shape
    bad = np.argwhere(a.prim != b.prim)
    assert len(bad) == 0, f"{len(bad)} samples differ, first {bad[:5].tolist()}"
    np.testing.assert_array_equal(a.depth, b.depth)
    np.testing.assert_array_equal(a.bary[a.prim >= 0], b.bary[b.prim >= 0])
    st_ = a.stats
    assert st_["method"] == "area_subdivision"
    by = st_["areas_by_stop_condition"]
    assert set(by) == set(STOP_CONDITIONS)
    # every visited area either stopped or was subdivided
    assert sum(by.values()) + st_["areas_subdivided"] == st_["areas_visited"]
    return a


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
@pytest.mark.parametrize("samples", [1, 4])
def test_configs_equal_zbuffer(path, samples):
    w, h = 96, 72
    _, g, cam = config_view(path, w, h, "render.visibility=zbuffer")
    _check_equal(g, cam, None, samples)
    _check_equal(g, cam, front_facing(g, cam), samples)


def test_pipeline_zbuffer_agrees():
    # the depth buffer through the whole pipeline is the same truth as calling it directly
    path = ROOT / "configs" / "depth-buffer-s1-s2.yaml"
    _, g, cam = config_view(path, 64, 48)
    a = _check_equal(g, cam)
    assert (a.prim >= 0).any() and (a.prim < 0).any()


def _cube(center, size, angles):
    ax, ay = angles
    rx = np.array([[1, 0, 0], [0, np.cos(ax), -np.sin(ax)], [0, np.sin(ax), np.cos(ax)]])
    ry = np.array([[np.cos(ay), 0, np.sin(ay)], [0, 1, 0], [-np.sin(ay), 0, np.cos(ay)]])
    return cube(center, size, rx @ ry, interleaved=False)


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(st.lists(st.tuples(*[st.floats(-3.0, 3.0)] * 9), min_size=1, max_size=14),
       st.sampled_from([1, 4]))
def test_random_triangles_equal_zbuffer(tris, samples):
    v = np.array(tris, float).reshape(-1, 3)
    v[:, 2] -= 2.0                    # mostly in front of the eye at z = 4, some behind
    f = np.arange(len(v)).reshape(-1, 3)
    g = mesh(v, f)
    cam = look_at((0.0, 0.0, 4.0), (0.0, 0.0, 0.0), width=40, height=32, near=0.5)
    _check_equal(g, cam, None, samples)


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(st.lists(st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-2.0, 1.0),
                          st.floats(0.2, 0.9), st.floats(0, 3.0), st.floats(0, 3.0)),
                min_size=1, max_size=5),
       st.booleans())
def test_random_cubes_equal_zbuffer(cubes, cull):
    g = mesh(*stack(*[_cube(np.array([cx, cy, cz]), s, (ax, ay))
                      for cx, cy, cz, s, ax, ay in cubes]))
    cam = look_at((0.3, 0.5, 5.0), (0.0, 0.0, 0.0), width=48, height=40, near=0.5)
    _check_equal(g, cam, front_facing(g, cam) if cull else None, 1)


def test_samples4_equal_on_overlapping_squares():
    w, h = 64, 64
    rng = np.random.default_rng(7)
    squares = []
    for k in range(12):
        x0, y0 = rng.uniform(-8, 50, 2)
        x1, y1 = x0 + rng.uniform(5, 40), y0 + rng.uniform(5, 40)
        squares.append(raster_square(x0, y0, x1, y1, -1.0 - 0.37 * k, w, h))
    g = mesh(*stack(*squares))
    for s in (1, 4, 16):
        a = _check_equal(g, pixel_ortho(w, h), None, s)
        assert a.stats["areas_by_stop_condition"]["surrounding_obscures"] > 0


def test_big_front_quad_stops_early():
    w, h = 128, 96
    rng = np.random.default_rng(3)
    vs, fs = [], []
    # a quad covering the whole screen, nearest of all, submitted last
    for k in range(300):
        c = rng.uniform([0, 0], [w, h])
        p = c + rng.uniform(-3, 3, (3, 2))
        vs.append(raster_to_world(p, w, h, rng.uniform(-9.0, -2.0)))
        fs.append(np.arange(3) + 3 * k)
    v, f = raster_square(-4, -4, w + 4, h + 4, 0.0, w, h)
    fs.append(f + 3 * 300)
    vs.append(v)
    g = mesh(np.vstack(vs), np.vstack(fs))
    a = _check_equal(g, pixel_ortho(w, h))
    assert set(np.unique(a.prim)) == {300, 301}           # only the quad is visible
    by = a.stats["areas_by_stop_condition"]
    assert by["surrounding_obscures"] > 0
    assert a.stats["areas_visited"] < w * h / 8
    # without the quad, the small triangles need many more areas
    g2 = mesh(np.vstack(vs[:-1]), np.vstack(fs[:-1]))
    b = _check_equal(g2, pixel_ortho(w, h))
    assert b.stats["areas_visited"] > 2 * a.stats["areas_visited"]


IMPLEMENTATIONS = ("kernel", "reference")


def _stops(g, cam, implementation, samples=1):
    """The run, its counters by stopping test and its recorded leaves (after checking it
    against the depth buffer)."""
    rec = {}
    a = area_subdivision(g, cam, None, samples, rec, implementation=implementation)
    np.testing.assert_array_equal(a.prim, zbuffer(g, cam, None, samples).prim)
    assert a.stats["implementation"] == implementation
    return a, a.stats["areas_by_stop_condition"], rec


@pytest.mark.parametrize("implementation", IMPLEMENTATIONS)
def test_empty_scene_one_area(implementation):
    g = mesh(np.zeros((0, 3)), np.zeros((0, 3)))
    a, by, rec = _stops(g, pixel_ortho(64, 48), implementation)
    assert a.stats["areas_visited"] == 1 and by["all_outside"] == 1
    assert np.all(a.prim == -1) and np.all(np.isinf(a.depth))
    assert np.all(rec["leaf_at"] == 0) and np.all(rec["leaf_cond"] == 0)
    # a triangle entirely off screen is outside the whole viewport too
    v = raster_to_world([[100, 100], [120, 100], [100, 120]], 64, 48, 0.0)
    a, by, _ = _stops(mesh(v, [[0, 1, 2]]), pixel_ortho(64, 48), implementation)
    assert a.stats["areas_visited"] == 1 and np.all(a.prim == -1)


@pytest.mark.parametrize("implementation", IMPLEMENTATIONS)
def test_single_surface_condition(implementation):
    w, h = 64, 64
    v, f = raster_square(10.3, 12.7, 33.2, 30.1, -1.0, w, h)
    a, by, _ = _stops(mesh(v[:3], f[:1]), pixel_ortho(w, h), implementation)  # one triangle
    assert by["single_surface"] == 1 and a.stats["areas_visited"] == 1
    assert (a.prim == 0).sum() > 100


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("implementation", IMPLEMENTATIONS)
def test_a_surrounding_surface_hiding_the_rest_stops_at_the_whole_view(implementation,
                                                                      samples):
    """The chapter's third test on the first area: one triangle encloses the viewport and
    is nearer than the small triangles behind it, so the whole view is one area, never
    subdivided, and shows that triangle alone."""
    w, h = 24, 18
    rng = np.random.default_rng(5)
    vs = [raster_to_world(rng.uniform([0, 0], [w, h]) + rng.uniform(-3, 3, (3, 2)), w, h,
                          rng.uniform(-6.0, -2.0)) for _ in range(8)]
    vs.append(raster_to_world([[-10, -10], [4 * w, -10], [-10, 4 * h]], w, h, 0.0))
    g = mesh(np.vstack(vs), np.arange(3 * len(vs)).reshape(-1, 3))
    a, by, rec = _stops(g, pixel_ortho(w, h), implementation, samples)
    assert np.all(a.prim == 8)
    assert a.stats["areas_visited"] == 1 and a.stats["areas_subdivided"] == 0
    assert by == {"all_outside": 0, "single_surface": 0, "surrounding_obscures": 1,
                  "pixel": 0}
    assert np.all(rec["leaf_at"] == 0) and np.all(rec["leaf_cond"] == 2)
    # behind the small ones instead, it obscures nothing: the view is subdivided
    vs[-1] = raster_to_world([[-10, -10], [4 * w, -10], [-10, 4 * h]], w, h, -9.0)
    g = mesh(np.vstack(vs), np.arange(3 * len(vs)).reshape(-1, 3))
    a, by, _ = _stops(g, pixel_ortho(w, h), implementation, samples)
    assert a.stats["areas_subdivided"] > 0 and (a.prim != 8).any() and (a.prim == 8).any()


@pytest.mark.parametrize("implementation", IMPLEMENTATIONS)
def test_two_inside_surfaces_split_once(implementation):
    """Two triangles inside the view, one in its top-left quarter, one in its bottom-right:
    two surfaces, so the view is divided into four equal parts, and then each part holds
    one surface or none."""
    w = h = 16
    g = mesh(np.vstack([raster_to_world([[1, 1], [7, 1], [1, 7]], w, h, -1.0),
                        raster_to_world([[9, 9], [15, 9], [9, 15]], w, h, -2.0)]),
             [[0, 1, 2], [3, 4, 5]])
    a, by, rec = _stops(g, pixel_ortho(w, h), implementation)
    assert a.stats["areas_visited"] == 5 and a.stats["areas_subdivided"] == 1
    assert by == {"all_outside": 2, "single_surface": 2, "surrounding_obscures": 0,
                  "pixel": 0}
    quarters = np.array([[0, 8], [8 * w, 8 * w + 8]])
    np.testing.assert_array_equal(rec["leaf_at"], np.kron(quarters, np.ones((8, 8), int)))
    np.testing.assert_array_equal(rec["leaf_cond"], np.kron([[1, 0], [0, 1]],
                                                            np.ones((8, 8), int)))


# --- the classifier -------------------------------------------------------------------

AREA = (0, 7, 0, 7)            # rows 0..7, columns 0..7: samples at 0.5 .. 7.5


@pytest.mark.parametrize("xy, rel", [
    ([(-10, -10), (40, -10), (-10, 40)], "surrounding"),
    ([(2, 2), (5, 2), (2, 5)], "inside"),
    ([(4, 4), (20, 4), (4, 20)], "overlapping"),
    ([(-20, 3), (30, 3.2), (5, 40)], "overlapping"),        # straddles the top side
    ([(20, 20), (30, 20), (20, 30)], "outside"),            # separated on the x/y axes
    ([(30, 0), (0, 30), (30, 30)], "outside"),              # separated by its own edge
    ([(0, 0), (7.5, 0.5), (0.5, 7.5)], "inside"),           # its sample box is the area's
    ([(0, 0), (8.5, 0.5), (0.5, 7.5)], "overlapping"),      # one column beyond
])
def test_classifier_cases(xy, rel):
    assert classify_triangle(xy, AREA) == rel
    assert classify_triangle(np.asarray(xy)[::-1], AREA) == rel     # either winding


def test_classifier_edge_ties_follow_top_left_rule():
    # samples of AREA at x, y in 0.5 .. 7.5; edges exactly through sample columns / rows
    # a triangle right of x = 7.5: the line is its left edge, the column is covered
    assert classify_triangle([(7.5, -10), (30, -10), (7.5, 30)], AREA) == "overlapping"
    # a triangle left of x = 0.5: the line is its right edge, nothing covered
    assert classify_triangle([(0.5, -10), (0.5, 30), (-30, 10)], AREA) == "outside"
    # left edge on x = 0.5, covering everything else: surrounding
    assert classify_triangle([(0.5, -10), (40, 10), (0.5, 40)], AREA) == "surrounding"
    # a triangle above y = 0.5 with its bottom edge on it: outside; below with top: covered
    assert classify_triangle([(-10, 0.5), (-10, -30), (30, 0.5)], AREA) == "outside"
    assert classify_triangle([(-10, 0.5), (40, 0.5), (-10, 40)], AREA) == "surrounding"


_COORD = st.one_of(st.floats(-4.0, 36.0), st.sampled_from([k / 2.0 for k in range(-2, 70)]))


@settings(max_examples=examples_in_suite(25), deadline=None)
@given(st.lists(_COORD, min_size=6, max_size=6),
       st.tuples(st.integers(0, 31), st.integers(0, 31), st.integers(0, 31),
                 st.integers(0, 31)),
       st.sampled_from([1, 4]))
def test_classifier_agrees_with_rasterizer(corners, area, samples):
    w = h = 32
    xy = np.array(corners).reshape(3, 2)
    xy[np.abs(xy) < 1e-6] = 0.0
    i0, i1 = sorted(area[:2])
    j0, j1 = sorted(area[2:])
    g = mesh(raster_to_world(xy, w, h, -1.0), [[0, 1, 2]])
    cov = zbuffer(g, pixel_ortho(w, h), None, samples).prim[..., :] >= 0   # (H, W, S)
    rel = classify_triangle(xy, (i0, i1, j0, j1), sample_offsets(samples), w, h)
    inner = cov[i0:i1 + 1, j0:j1 + 1]
    if rel == "outside":
        assert not inner.any()
    elif rel == "surrounding":
        assert inner.all()
    elif rel == "inside":
        outer = cov.copy()
        outer[i0:i1 + 1, j0:j1 + 1] = False
        assert not outer.any()
    if inner.all():
        assert rel == "surrounding"         # complete: every covered area is recognised
    if rel == "surrounding" and cov.sum() > inner.sum():
        assert inner.all()
