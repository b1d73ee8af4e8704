"""The A-buffer (course section 5.1, method 3): fragment lists with coverage masks, and
compositing.

* opaque scenes: per sample the nearest fragment is the depth buffer's answer, bitwise
  (prim, depth, bary), on every config scene and on random scenes, for 1 and 4 samples;
* coverage: a half-plane edge crossing pixels gives, per pixel, exactly the samples inside
  the line, and an area fraction within the stratified grid's bound of the exact area;
* transparency: closed-form front-to-back compositing of one and two transparent layers
  over an opaque one, independent of the submission order;
* the Mitsuba "textbook" reference composites opacity the same way (where available).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from renderlab.config.loader import scene_from_dict
from renderlab.raster.samples import sample_offsets
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import light_table, material_table
from renderlab.shading import METHODS as SHADING
from renderlab.shading.composite import composite
from renderlab.raster.fragment_lists import FragmentLists
from renderlab.visibility.abuffer import abuffer
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import (CONFIGS, ROOT, config_view, cube, examples_in_suite, look_at, mesh,
                           pixel_ortho, raster_to_world, stack, tol)

W, H = 96, 72
HYP = settings(max_examples=examples_in_suite(25), deadline=None,
               suppress_health_check=[HealthCheck.too_slow])


def assert_same_as_zbuffer(geometry, camera, front_mask=None, samples=1):
    a = abuffer(geometry, camera, front_mask, samples)
    z = zbuffer(geometry, camera, front_mask, samples)
    np.testing.assert_array_equal(a.prim, z.prim)
    np.testing.assert_array_equal(a.depth, z.depth)
    np.testing.assert_array_equal(a.bary[a.prim >= 0], z.bary[z.prim >= 0])
    assert a.stats["method"] == "abuffer"
    assert a.stats["samples_visible"] == int(np.count_nonzero(z.prim >= 0))
    return a


# --------------------------------------------------------------------------- opaque = zbuffer
@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: Path(p).stem)
def test_configs_identical_to_zbuffer(path):
    _, geometry, camera = config_view(path, W, H, "render.visibility=zbuffer")
    for mask in (None, front_facing(geometry, camera)):
        for s in (1, 4):
            a = assert_same_as_zbuffer(geometry, camera, mask, s)
            lists = a.lists
            assert isinstance(lists, FragmentLists)
            # opaque lists are pruned to what some sample sees
            assert lists.n_fragments <= a.stats["fragments_built"]
            assert lists.n_fragments >= len(np.unique(a.prim[a.prim >= 0]))
            if s == 1:  # one sample per pixel, opaque: exactly the visible fragment
                assert lists.n_fragments == int(np.count_nonzero(a.prim >= 0))


@st.composite
def random_triangles(draw):
    n = draw(st.integers(1, 12))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    v = rng.uniform(-1.5, 1.5, (3 * n, 3))
    v[:, 2] = rng.uniform(-4.0, 1.0, 3 * n)  # some behind the near plane: clipping
    return v, np.arange(3 * n).reshape(n, 3)


@HYP
@given(random_triangles(), st.sampled_from([1, 4]))
def test_random_triangles_identical_to_zbuffer(tris, samples):
    v, f = tris
    geometry = mesh(v, f)
    camera = look_at((0.0, 0.0, 3.0), (0.0, 0.0, 0.0), width=48, height=40, near=0.5)
    assert_same_as_zbuffer(geometry, camera, None, samples)


@HYP
@given(st.integers(1, 6), st.integers(0, 2**31 - 1), st.sampled_from([1, 4]))
def test_random_cubes_identical_to_zbuffer(n, seed, samples):
    rng = np.random.default_rng(seed)
    cubes = []
    for _ in range(n):
        a, b = rng.uniform(0, 2 * np.pi, 2)
        ra = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        rb = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
        cubes.append(cube(rng.uniform(-1.5, 1.5, 3), rng.uniform(0.2, 0.8), ra @ rb,
                          interleaved=False))
    geometry = mesh(*stack(*cubes))
    camera = look_at((0.3, 0.4, 5.0), (0.0, 0.0, 0.0), width=48, height=40)
    assert_same_as_zbuffer(geometry, camera, None, samples)
    assert_same_as_zbuffer(geometry, camera, front_facing(geometry, camera), samples)


# --------------------------------------------------------------------------- coverage
def _square_area_inside(j, i, p, q):
    """Exact area of pixel [j, j+1] x [i, i+1] left of the directed line p -> q
    (E(x) = (q - p) x (x - p) > 0), by clipping the square (Sutherland-Hodgman)."""
    sq = [(j, i), (j + 1, i), (j + 1, i + 1), (j, i + 1)]
    d = (q[0] - p[0], q[1] - p[1])

    def e(x):
        return d[0] * (x[1] - p[1]) - d[1] * (x[0] - p[0])

    out = []
    for k in range(4):
        a, b = sq[k], sq[(k + 1) % 4]
        ea, eb = e(a), e(b)
        if ea >= 0:
            out.append(a)
        if (ea >= 0) != (eb >= 0):
            t = ea / (ea - eb)
            out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
    if len(out) < 3:
        return 0.0
    x = np.array(out)
    return 0.5 * abs(np.dot(x[:, 0], np.roll(x[:, 1], -1)) - np.dot(np.roll(x[:, 0], -1),
                                                                   x[:, 1]))


@pytest.mark.parametrize("samples,grid", [(4, (2, 2)), (16, (4, 4))])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_edge_coverage_is_area_fraction(samples, grid, seed):
    rng = np.random.default_rng(seed)
    w = h = 32
    # one edge p -> q crossing the image; the third corner far away on its inside
    ang = rng.uniform(0, 2 * np.pi)
    d = np.array([np.cos(ang), np.sin(ang)])
    c = np.array([16.0, 16.0]) + rng.uniform(-3, 3, 2)
    p, q = c - 60 * d, c + 60 * d
    nrm = np.array([-d[1], d[0]])  # E > 0 on this side (raster y down)
    r = c + 80 * nrm
    if (q - p)[0] * (r - p)[1] - (q - p)[1] * (r - p)[0] < 0:
        r = c - 80 * nrm
    corners = raster_to_world(np.array([p, q, r]), w, h)
    geometry = mesh(corners, [[0, 1, 2]])
    fb = abuffer(geometry, pixel_ortho(w, h), None, samples)
    off = sample_offsets(samples)
    jj, ii = np.meshgrid(np.arange(w), np.arange(h))
    sx = jj[..., None] + off[:, 0]
    sy = ii[..., None] + off[:, 1]
    ev = (q[0] - p[0]) * (sy - p[1]) - (q[1] - p[1]) * (sx - p[0])
    assert np.abs(ev).min() > 1e-6  # no sample on the edge: the count below is exact
    # masks: exactly the samples on the inside of the line (the triangle is huge)
    np.testing.assert_array_equal(fb.prim >= 0, ev > 0)
    lists = fb.lists
    cnt = np.zeros(h * w, np.int64)
    for k in range(h * w):
        for m in lists.frag_mask[lists.pixel_start[k]:lists.pixel_start[k + 1]]:
            cnt[k] += bin(int(m)).count("1")
    np.testing.assert_array_equal(cnt.reshape(h, w), (ev > 0).sum(axis=2))
    # area: the stratified grid errs by at most half a cell per cell the line cuts, and a
    # line cuts at most nx + ny - 1 cells of an nx x ny grid
    nx, ny = grid
    exact = np.array([[_square_area_inside(j, i, p, q) for j in range(w)] for i in range(h)])
    err = np.abs(fb.coverage - exact)
    assert err.max() <= (nx + ny - 1) / (2 * samples) + tol.f64_loose
    crossed = (exact > 0) & (exact < 1)
    assert crossed.sum() > 20
    # away from the edge, coverage is exactly 0 or 1
    np.testing.assert_array_equal(fb.coverage[~crossed], exact[~crossed])
    # on average along the edge, much better than the bound (measured: 0.067 for S = 4, about 1 / (4 S))
    assert err[crossed].mean() <= 1.0 / samples


# --------------------------------------------------------------------------- transparency
RED, GREEN, BLUE = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def _quad(x0, x1, y0, y1, z):
    return {"type": "polygons",
            "vertices": [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]],
            "faces": [[0, 1, 2, 3]]}


def _layered_scene(layers, w=32, h=24):
    """Ortho view down -z of quads [(colour, opacity, z, (x0, x1, y0, y1)), ...]."""
    mats, objs = {}, []
    for k, (col, op, z, box) in enumerate(layers):
        mats[f"m{k}"] = {"ka": list(col), "kd": [0.0, 0.0, 0.0], "opacity": op}
        objs.append({"name": f"q{k}", "shape": _quad(*box, z), "material": f"m{k}"})
    return scene_from_dict({
        "image": {"width": w, "height": h, "background": [0, 0, 0]},
        "camera": {"type": "orthographic", "origin": [0, 0, 10], "target": [0, 0, 0],
                   "height": 3},
        "materials": mats, "objects": objs,
        "lights": [{"type": "ambient", "intensity": 1.0}],
        "render": {"visibility": "zbuffer", "shading": "flat"}})


def _render(scene, samples=1, shading="flat", geometry=None):
    w, h = scene.image.width, scene.image.height
    geometry = build_geometry(scene, None) if geometry is None else geometry
    camera = camera_from_config(scene.camera, w, h)
    mats = material_table(scene.materials, geometry.material_names)
    lights = light_table(scene.lights)
    opacity = mats.opacity[geometry.face_material]
    fb = abuffer(geometry, camera, None, samples, opacity=opacity)
    st_ = {}
    rgb, alpha = composite(fb, geometry, camera, mats, lights, "phong", shading, stats=st_)
    return fb, rgb, alpha, st_, (geometry, camera, mats, lights)


BIG = (-2.5, 2.5, -2.0, 2.0)  # covers the whole 3 x 4 (ortho height 3, 32 x 24) view


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_half_transparent_red_over_blue(shading):
    scene = _layered_scene([(RED, 0.5, 1.0, BIG), (BLUE, 1.0, 0.0, BIG)])
    fb, rgb, alpha, st_, _ = _render(scene, shading=shading)
    np.testing.assert_allclose(rgb, np.broadcast_to([0.5, 0.0, 0.5], rgb.shape), atol=tol.f32)
    np.testing.assert_allclose(alpha, 1.0, atol=tol.f32_ulp)
    assert st_["composite_layers"] == 2
    # the lists hold both quads, one triangle of each per pixel centre
    assert fb.stats["max_list_length"] == 2
    assert fb.stats["fragments"] == 2 * 32 * 24


def test_two_transparent_layers_and_partial_cover():
    # red 0.5 in front of green 0.25 in front of opaque blue (left half only)
    scene = _layered_scene([(RED, 0.5, 2.0, BIG), (GREEN, 0.25, 1.0, BIG),
                            (BLUE, 1.0, 0.0, (-2.5, 0.0, -2.0, 2.0))])
    fb, rgb, alpha, st_, _ = _render(scene)
    left = np.array([0.5, 0.5 * 0.25, 0.5 * 0.75])
    right = np.array([0.5, 0.5 * 0.25, 0.0])
    np.testing.assert_allclose(rgb[:, :16], np.broadcast_to(left, (24, 16, 3)), atol=tol.f32)
    np.testing.assert_allclose(rgb[:, 16:], np.broadcast_to(right, (24, 16, 3)), atol=tol.f32)
    np.testing.assert_allclose(alpha[:, :16], 1.0, atol=tol.f32_ulp)
    np.testing.assert_allclose(alpha[:, 16:], 1.0 - 0.5 * 0.75, atol=tol.f32_ulp)
    # the composite of the FragmentBuffer's front layer alone is the red quad
    assert np.all(fb.prim >= 0)
    assert st_["composite_layers"] == 3


def test_transparent_edge_antialiased():
    # half-transparent red covers the left half; samples=4 on a pixel-aligned edge is exact
    scene = _layered_scene([(RED, 0.5, 1.0, (-2.5, 0.0 + 0.0625, -2.0, 2.0)),
                            (BLUE, 1.0, 0.0, BIG)])
    fb, rgb, alpha, st_, _ = _render(scene, samples=4)
    # the red edge at x = 0.0625 world = raster column 16 + 0.0625 * 8 = 16.5 (1 px = 1/8)
    np.testing.assert_allclose(rgb[:, 16], np.broadcast_to([0.25, 0, 0.75], (24, 3)),
                               atol=tol.f32)
    np.testing.assert_allclose(rgb[:, 15], np.broadcast_to([0.5, 0, 0.5], (24, 3)), atol=tol.f32)
    np.testing.assert_allclose(rgb[:, 17], np.broadcast_to([0, 0, 1.0], (24, 3)), atol=tol.f32)


def _reversed(geometry):
    r = slice(None, None, -1)
    return dataclasses.replace(
        geometry, faces=np.ascontiguousarray(geometry.faces[r]),
        face_normals=np.ascontiguousarray(geometry.face_normals[r]),
        face_object=np.ascontiguousarray(geometry.face_object[r]),
        face_material=np.ascontiguousarray(geometry.face_material[r]),
        face_polygon=np.ascontiguousarray(geometry.face_polygon[r]))


@pytest.mark.parametrize("samples", [1, 4])
def test_order_independent(samples):
    rng = np.random.default_rng(3)
    layers = []
    for k in range(6):
        x0, y0 = rng.uniform(-2.4, 0.0, 2)
        layers.append((tuple(rng.uniform(0, 1, 3)), float(rng.choice([0.3, 0.6, 1.0])),
                       float(k) * 0.5 - 1.0, (x0, x0 + rng.uniform(1, 2.4),
                                              y0, y0 + rng.uniform(1, 2.0))))
    scene = _layered_scene(layers)
    geometry = build_geometry(scene, None)
    _, rgb, alpha, _, _ = _render(scene, samples, "phong", geometry)
    _, rgb2, alpha2, _, _ = _render(scene, samples, "phong", _reversed(geometry))
    np.testing.assert_array_equal(rgb, rgb2)
    np.testing.assert_array_equal(alpha, alpha2)
    assert np.unique(alpha).size > 2  # partly transparent, partly opaque, partly empty


@pytest.mark.parametrize("shading", ["flat", "phong"])
def test_opaque_composite_equals_zbuffer_shading(shading):
    scene, geometry, camera = config_view(ROOT / "configs" / "spheres-shading.yaml", W, H)
    mats = material_table(scene.materials, geometry.material_names)
    lights = light_table(scene.lights)
    fb = abuffer(geometry, camera, None, 1)
    rgb, alpha = composite(fb, geometry, camera, mats, lights, "phong", shading)
    z = zbuffer(geometry, camera, None, 1)
    ref = SHADING[shading](z, geometry, camera, mats, lights, "phong")
    np.testing.assert_array_equal(rgb, ref)
    np.testing.assert_array_equal(alpha, z.coverage)


def test_opaque_lists_refuse_transparent_materials():
    scene = _layered_scene([(RED, 0.5, 1.0, BIG), (BLUE, 1.0, 0.0, BIG)])
    geometry = build_geometry(scene, None)
    camera = camera_from_config(scene.camera, 32, 24)
    mats = material_table(scene.materials, geometry.material_names)
    fb = abuffer(geometry, camera)  # opacity None: pruned as if opaque
    with pytest.raises(ValueError, match="opacity"):
        composite(fb, geometry, camera, mats, light_table(scene.lights), "phong", "flat")
    with pytest.raises(ValueError, match="composite"):
        composite(zbuffer(geometry, camera), geometry, camera, mats,
                  light_table(scene.lights), "phong", "flat")


def test_stats_depth_complexity():
    # 5 full-screen quads (2 triangles each): every pixel has 5 fragments before pruning
    scene = _layered_scene([(RED, 1.0, float(z), BIG) for z in range(5)])
    fb, rgb, alpha, _, _ = _render(scene)
    s = fb.stats
    assert s["method"] == "abuffer"
    assert s["fragments_built"] == 5 * 32 * 24
    assert s["mean_depth_complexity"] == 5.0
    assert s["fragments"] == 32 * 24  # opaque: only the front quad survives
    assert s["max_list_length"] == 1
    scene = _layered_scene([(RED, 0.5, float(z), BIG) for z in range(5)])
    fb, rgb, alpha, st_, _ = _render(scene)
    assert fb.stats["fragments"] == 5 * 32 * 24
    assert st_["composite_layers"] == 5
    np.testing.assert_allclose(alpha, 1 - 0.5 ** 5, atol=tol.f32_ulp)


def test_matches_mitsuba_textbook_reference():
    """Two transparent layers over an opaque one, lit by a point light, against the lead's
    Mitsuba reference ("textbook" integrator: the course's model, ``a F + (1 - a) B``
    front to back), one ray through each pixel centre. Both evaluate the same closed form
    at the same points; the tolerance covers Mitsuba's float32 arithmetic (a few ulps of
    values <= 1: 1e-5) and nothing else."""
    pytest.importorskip("mitsuba")
    from renderlab.reference.render import render_job

    layers = [(RED, 0.5, 2.0, BIG), (GREEN, 0.25, 1.0, (-2.5, 1.0, -2.0, 2.0)),
              (BLUE, 1.0, 0.0, (-2.5, 0.0, -2.0, 1.0))]
    data = _layered_scene(layers).model_dump(mode="json")
    for k, (col, _, _, _) in enumerate(layers):
        data["materials"][f"m{k}"].update(kd=[0.6 * c for c in col], ka=[0.2] * 3)
    data["lights"] = [{"type": "ambient", "intensity": 0.5},
                      {"type": "point", "position": [1.0, 1.0, 4.0], "intensity": 3.0}]
    scene = scene_from_dict(data)
    geometry = build_geometry(scene, None)
    _, rgb, alpha, st_, _ = _render(scene, shading="phong", geometry=geometry)
    assert st_["composite_layers"] == 3
    arrays, _ = render_job(scene, geometry, kind="textbook", spp=1, pixel_centres=True)
    np.testing.assert_allclose(rgb, arrays["rgb"], atol=tol.f32_arith)
    np.testing.assert_allclose(alpha, arrays["alpha"], atol=tol.f32)
    assert np.unique(np.round(alpha, 4)).size == 3  # 0.5, 0.625, 1: all cases present
