"""Flat, Gouraud and Phong shading of synthetic fragment buffers against closed forms."""

import numpy as np
import pytest

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.samples import sample_offsets
from renderlab.shading import METHODS
from tests.helpers import tol

UP = np.array([0.0, 1.0, 0.0])


def shade(method, frags, geom, cam, mats, lts, specular="phong", stats=None):
    out = METHODS[method](frags, geom, cam, mats, lts, specular, stats=stats)
    assert out.dtype == np.float32
    assert out.shape == frags.prim.shape[:2] + (3,)
    assert np.all(np.isfinite(out))
    return out


def test_registry():
    assert {"flat", "gouraud", "phong"} <= set(METHODS)
    assert all(callable(f) for f in METHODS.values())


# --------------------------------------------------------------------------- Phong, closed form
LIGHT_CASES = {
    "point_inverse_square": dict(points=[((0.3, 1.5, -0.2), (2.0, 1.5, 1.0), (0, 0, 1))]),
    "point_general_attenuation": dict(points=[((-0.4, 0.8, 0.5), (2.0, 2.0, 2.0),
                                               (1.0, 0.5, 0.25))]),
    "directional": dict(dirs=[((0.3, -1.0, 0.2), (0.8, 0.9, 1.0))]),
}


@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("case", sorted(LIGHT_CASES))
def test_phong_orthographic_matches_closed_form(kit, case, specular):
    geom, cam = kit.quad(), kit.ortho_down()
    frags = kit.fragments(geom, cam)
    assert np.all(frags.prim >= 0)  # the quad fills the view
    mats = kit.materials(shininess=8.0)
    lts = kit.lights(**LIGHT_CASES[case])
    got = shade("phong", frags, geom, cam, mats, lts, specular)
    P = kit.plane_hits(cam)[:, :, 0]
    want = kit.closed_form(P, UP, -cam.forward, mats, lts, blinn=specular == "blinn")
    assert kit.rel_err(got, want) < tol.shade
    assert np.ptp(want[..., 0]) > 0.05 or case == "directional"  # a real gradient


@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_phong_perspective_matches_closed_form(kit, specular):
    geom, cam = kit.quad(), kit.perspective(origin=(0.4, 2.5, 0.7))
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    assert 0.3 < cov.mean() < 1.0
    mats = kit.materials(shininess=24.0)
    lts = kit.lights(points=[((0.2, 0.9, 0.1), (1.5, 1.5, 1.5), (1.0, 0.5, 0.25))],
                     dirs=[((-0.2, -1.0, 0.3), (0.3, 0.3, 0.3))])
    got = shade("phong", frags, geom, cam, mats, lts, specular)
    P = kit.plane_hits(cam)[:, :, 0]
    want = kit.closed_form(P, UP, kit.to_eye(cam, P), mats, lts, blinn=specular == "blinn")
    assert kit.rel_err(got[cov], want[cov]) < tol.shade
    assert np.all(got[~cov] == 0.0)


@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_two_materials_side_by_side(kit, method, samples):
    geom = kit.quad()
    geom = type(geom)(**{**geom.__dict__, "face_material": np.array([0, 1], np.int32),
                         "face_polygon": np.array([0, 1], np.int32),
                         "polygon_centroids": geom.vertices[geom.faces].mean(axis=1),
                         "polygon_normals": geom.face_normals.copy()})
    cam = kit.ortho_down()
    frags = kit.fragments(geom, cam, samples)
    mats = kit.materials(ka=[(0.2, 0.3, 0.4), (0.5, 0.1, 0.0)],
                         kd=[(0.6, 0.5, 0.4), (0.1, 0.9, 0.2)],
                         ks=[(0.5, 0.4, 0.3), (0.0, 0.3, 0.9)], shininess=[8.0, 30.0])
    lts = kit.lights(points=[((0.3, 1.5, -0.2), (2.0, 1.5, 1.0), (1, 0.5, 0.25))])
    got = shade(method, frags, geom, cam, mats, lts)
    P = kit.plane_hits(cam, samples)
    per_sample = np.zeros(P.shape)
    for m in (0, 1):
        sel = frags.prim == m
        if method == "phong":
            per_sample[sel] = kit.closed_form(P[sel], UP, -cam.forward, mats, lts, m=m)
        elif method == "flat":
            c = geom.polygon_centroids[m:m + 1]
            per_sample[sel] = kit.closed_form(c, UP, -cam.forward, mats, lts, m=m)[0]
        else:
            tri = geom.faces[m]
            iv = kit.closed_form(geom.vertices[tri], UP, -cam.forward, mats, lts, m=m)
            b = frags.bary[sel].astype(np.float64)
            per_sample[sel] = np.stack([1 - b[:, 0] - b[:, 1], b[:, 0], b[:, 1]], -1) @ iv
    want = per_sample.mean(axis=2)
    assert kit.rel_err(got, want) < tol.shade
    assert {0, 1} <= set(np.unique(frags.prim))


# --------------------------------------------------------------------------- flat
@pytest.mark.parametrize("camera", ["ortho", "perspective"])
def test_flat_is_one_value_the_closed_form_at_the_centroid(kit, camera):
    geom = kit.quad(-0.7, 0.9, -0.6, 0.5)  # centroid (0.1, 0, -0.05)
    cam = kit.ortho_down() if camera == "ortho" else kit.perspective(origin=(0.4, 2.5, 0.7))
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    assert cov.sum() > 20 and set(np.unique(frags.prim[cov])) == {0, 1}
    mats = kit.materials()
    lts = kit.lights(points=[((0.3, 1.5, -0.2), (2.0, 1.5, 1.0), (1, 0.5, 0.25))])
    stats = {}
    got = shade("flat", frags, geom, cam, mats, lts, stats=stats)
    c = np.array([[0.1, 0.0, -0.05]])
    np.testing.assert_allclose(geom.polygon_centroids[0], c[0], atol=tol.f64)
    want = kit.closed_form(c, UP, kit.to_eye(cam, c), mats, lts)[0]
    assert kit.rel_err(got[cov], np.broadcast_to(want, got[cov].shape)) < tol.f32
    assert np.all(got[~cov] == 0.0)
    assert stats["polygons_lit"] == 1


def test_flat_lights_each_polygon_with_its_own_normal(kit):
    # two source polygons: a flat one and one tilted about the x axis
    v = [(-1, 0, 1), (0, 0, 1), (0, 0, -1), (-1, 0, -1),
         (0, 0, 1), (1, 0.5, 1), (1, 0.5, -1), (0, 0, -1)]
    geom = kit.geometry(v, [(0, 1, 2), (0, 2, 3), (4, 5, 6), (4, 6, 7)], polygons=[0, 0, 1, 1])
    cam = kit.ortho_down(size=20, height=2.5)
    frags = kit.fragments(geom, cam)
    mats = kit.materials()
    lts = kit.lights(points=[((0.1, 1.2, 0.3), (1.0, 1.0, 1.0))],
                     dirs=[((0.5, -1.0, 0.0), (1.0, 1.0, 1.0))])
    stats = {}
    got = shade("flat", frags, geom, cam, mats, lts, stats=stats)
    assert stats["polygons_lit"] == 2
    for p in (0, 1):
        sel = np.isin(frags.prim[..., 0], np.flatnonzero(geom.face_polygon == p))
        c = geom.polygon_centroids[p][None]
        want = kit.closed_form(c, geom.polygon_normals[p], -cam.forward, mats, lts)[0]
        assert sel.sum() > 10
        assert kit.rel_err(got[sel], np.broadcast_to(want, got[sel].shape)) < tol.f32


# --------------------------------------------------------------------------- Gouraud
def tilted_triangle(kit):
    v = [(-0.9, 0.0, 0.8), (0.9, 0.0, 0.7), (0.1, 0.0, -0.9)]
    n = np.array([(-0.3, 1.0, 0.2), (0.4, 1.0, 0.1), (0.0, 1.0, -0.5)])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return kit.geometry(v, [(0, 1, 2)], normals=n)


@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_gouraud_interpolates_closed_form_vertex_intensities(kit, specular):
    geom = tilted_triangle(kit)
    cam = kit.perspective(origin=(0.3, 2.0, 0.9))
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    assert cov.sum() > 50
    mats = kit.materials(shininess=10.0)
    lts = kit.lights(points=[((0.2, 1.0, 0.1), (1.5, 1.2, 1.0), (1.0, 0.5, 0.25))])
    stats = {}
    got = shade("gouraud", frags, geom, cam, mats, lts, specular, stats=stats)
    iv = kit.closed_form(geom.vertices, geom.normals, kit.to_eye(cam, geom.vertices), mats,
                         lts, blinn=specular == "blinn")  # (3, 3) vertex intensities
    b = frags.bary[..., 0, :].astype(np.float64)
    w = np.stack([1 - b[..., 0] - b[..., 1], b[..., 0], b[..., 1]], axis=-1)
    want = w @ iv
    assert kit.rel_err(got[cov], want[cov]) < tol.shade
    assert stats["vertices_lit"] == 3


def test_gouraud_and_phong_agree_for_constant_normal_diffuse_directional(kit):
    geom, cam = kit.quad(), kit.perspective(origin=(0.4, 2.5, 0.7))
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    mats = kit.materials(ks=(0.0, 0.0, 0.0))
    lts = kit.lights(dirs=[((0.3, -1.0, 0.2), (0.8, 0.9, 1.0))])
    g = shade("gouraud", frags, geom, cam, mats, lts)
    p = shade("phong", frags, geom, cam, mats, lts)
    f = shade("flat", frags, geom, cam, mats, lts)
    L = -np.array([0.3, -1.0, 0.2]) / np.linalg.norm([0.3, -1.0, 0.2])
    want = lts.ambient * mats.ka[0] + np.array([0.8, 0.9, 1.0]) * mats.kd[0] * L[1]
    for img in (g, p, f):
        assert kit.rel_err(img[cov], np.broadcast_to(want, img[cov].shape)) < tol.f32
    np.testing.assert_allclose(g[cov], p[cov], rtol=tol.f32)


def test_gouraud_and_phong_differ_under_a_point_light(kit):
    geom, cam = kit.quad(), kit.ortho_down()
    frags = kit.fragments(geom, cam)
    mats = kit.materials(shininess=20.0)
    lts = kit.lights(points=[((0.1, 0.6, 0.2), (1.0, 1.0, 1.0))])  # close: a sharp highlight
    g = shade("gouraud", frags, geom, cam, mats, lts)
    p = shade("phong", frags, geom, cam, mats, lts)
    P = kit.plane_hits(cam)[:, :, 0]
    want = kit.closed_form(P, UP, -cam.forward, mats, lts)
    assert kit.rel_err(p, want) < tol.shade
    assert np.max(np.abs(g - p)) > 0.1  # Gouraud misses the highlight inside the quad
    assert kit.rel_err(g, want) > 0.1


# --------------------------------------------------------------------------- two-sided
@pytest.mark.parametrize("camera", ["ortho", "perspective"])
@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_plane_seen_from_below_is_lit_as_its_underside(kit, method, camera):
    geom = kit.quad()
    cam = kit.ortho_up() if camera == "ortho" else kit.perspective(origin=(0.3, -2.5, 0.6))
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    assert cov.mean() > 0.3 and np.all(frags.depth[cov] > 0)
    mats = kit.materials(shininess=4.0)
    below = kit.lights(points=[((0.2, -1.2, 0.3), (2.0, 1.6, 1.2), (1, 0.5, 0.25))],
                       dirs=[((0.2, 1.0, -0.1), (0.5, 0.4, 0.3))])  # travels up, from below
    above = kit.lights(points=[((0.2, 1.2, 0.3), (2.0, 1.6, 1.2), (1, 0.5, 0.25))],
                       dirs=[((0.2, -1.0, -0.1), (0.5, 0.4, 0.3))])
    got = shade(method, frags, geom, cam, mats, below)
    if method == "phong":
        P = kit.plane_hits(cam)[:, :, 0]
        want = kit.closed_form(P, -UP, kit.to_eye(cam, P), mats, below)
        assert kit.rel_err(got[cov], want[cov]) < tol.shade
    elif method == "flat":
        c = geom.polygon_centroids[:1]
        want = kit.closed_form(c, -UP, kit.to_eye(cam, c), mats, below)[0]
        assert kit.rel_err(got[cov], np.broadcast_to(want, got[cov].shape)) < tol.f32
    assert np.all(got[cov] > lts_ambient(mats, below) + 0.1)
    dark = shade(method, frags, geom, cam, mats, above)
    np.testing.assert_allclose(dark[cov], np.broadcast_to(lts_ambient(mats, above),
                                                          dark[cov].shape), rtol=tol.f32)


def lts_ambient(mats, lts, m=0):
    return (lts.ambient * mats.ka[m]).astype(np.float32)


@pytest.mark.parametrize("method", ["gouraud", "phong"])
def test_folded_sheet_back_face_is_lit_on_its_visible_side(kit, method):
    # a consistently wound sheet folded over its edge x = 0 like a page: the eye above sees
    # the front of A and the back of B (B's normal points down); B lies over part of A
    v = [(-1, 0, 1), (0, 0, 1), (0, 0, -1), (-0.5, 0.5, 0)]
    faces = [(0, 1, 2), (2, 1, 3)]
    geom = kit.geometry(v, faces)
    na, nb = geom.face_normals
    assert na[1] > 0.99 and nb[1] < -0.5
    mid = (na + nb) / np.linalg.norm(na + nb)
    geom = kit.geometry(v, faces, normals=np.array([na, mid, mid, nb]))
    cam = kit.ortho_down(size=24, height=2.4)
    frags = kit.fragments(geom, cam)
    assert set(np.unique(frags.prim)) == {-1, 0, 1}
    mats = kit.materials(shininess=5.0)
    lts = kit.lights(dirs=[((0.1, -1.0, 0.05), (1.0, 1.0, 1.0))])
    stats = {}
    got = shade(method, frags, geom, cam, mats, lts, stats=stats)
    for f, sign in ((0, 1.0), (1, -1.0)):  # B is lit with its normals negated
        sel = frags.prim[..., 0] == f
        b = frags.bary[sel][:, 0].astype(np.float64)
        w = np.stack([1 - b[:, 0] - b[:, 1], b[:, 0], b[:, 1]], axis=-1)
        tri = geom.faces[f]
        if method == "gouraud":
            iv = kit.closed_form(geom.vertices[tri], sign * geom.normals[tri], -cam.forward,
                                 mats, lts)
            want = w @ iv
        else:
            n = w @ (sign * geom.normals[tri])
            n /= np.linalg.norm(n, axis=1, keepdims=True)
            want = kit.closed_form(w @ geom.vertices[tri], n, -cam.forward, mats, lts)
        assert sel.sum() > 20
        assert kit.rel_err(got[sel], want) < tol.shade
        assert got[sel].max() > lts_ambient(mats, lts).max() + 0.1  # lit, not just ambient
    if method == "gouraud":
        assert stats["vertices_lit"] == 6  # the shared edge's two vertices, once per side


# --------------------------------------------------------------------------- lights, samples
@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_coloured_lights_sum_per_channel(kit, method):
    geom, cam = kit.quad(), kit.perspective(origin=(0.4, 2.5, 0.7))
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    mats = kit.materials(ka=(1, 1, 1), kd=(0.7, 0.7, 0.7), ks=(0.3, 0.3, 0.3))
    red = ((0.5, 1.0, 0.0), (3.0, 0.0, 0.0), (1, 0, 1))
    green = ((0.3, -1.0, 0.2), (0.0, 0.9, 0.0))
    blue = ((-0.5, 0.7, -0.4), (0.0, 0.0, 2.0), (0, 1, 0))
    amb = (0.05, 0.1, 0.15)
    both = kit.lights(ambient=amb, points=[red, blue], dirs=[green])
    got = shade(method, frags, geom, cam, mats, both)
    if method == "phong":
        P = kit.plane_hits(cam)[:, :, 0]
        want = kit.closed_form(P, UP, kit.to_eye(cam, P), mats, both)
        assert kit.rel_err(got[cov], want[cov]) < tol.shade
    parts = [shade(method, frags, geom, cam, mats, kit.lights(ambient=a, points=p, dirs=d))
             for a, p, d in [(amb, [], []), ((0, 0, 0), [red], []), ((0, 0, 0), [], [green]),
                             ((0, 0, 0), [blue], [])]]
    np.testing.assert_allclose(got, sum(parts), rtol=tol.shade, atol=tol.f32_ulp)
    for c, part in zip(range(3), parts[1:]):  # each light only in its own channel
        assert np.all(part[..., [k for k in range(3) if k != c]] == 0)
        assert part[..., c][cov].min() >= 0 and part[..., c][cov].max() > 0.05


@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_four_samples_average_with_partial_coverage(kit, method):
    geom = kit.geometry([(-0.8, 0, 0.7), (0.75, 0, 0.5), (-0.1, 0, -0.77)], [(0, 1, 2)])
    cam = kit.ortho_down(size=16)
    frags = kit.fragments(geom, cam, samples=4)
    cov = frags.coverage
    assert {0.25, 0.5, 0.75} <= set(np.unique(cov).tolist()) and 0.0 in cov and 1.0 in cov
    mats = kit.materials(shininess=6.0)
    lts = kit.lights(points=[((0.1, 0.9, 0.2), (1.5, 1.5, 1.5), (1.0, 0.5, 0.25))])
    got = shade(method, frags, geom, cam, mats, lts)
    hit = frags.prim >= 0  # (H, W, 4)
    if method == "phong":
        per_sample = kit.closed_form(kit.plane_hits(cam, 4), UP, -cam.forward, mats, lts)
    elif method == "flat":
        c = geom.polygon_centroids[:1]
        per_sample = np.broadcast_to(kit.closed_form(c, UP, -cam.forward, mats, lts)[0],
                                     hit.shape + (3,))
    else:
        iv = kit.closed_form(geom.vertices, UP, -cam.forward, mats, lts)
        b = frags.bary.astype(np.float64)
        w = np.stack([1 - b[..., 0] - b[..., 1], b[..., 0], b[..., 1]], axis=-1)
        per_sample = np.einsum("hwsk,hwskc->hwsc", w, iv[geom.faces[np.maximum(frags.prim, 0)]])
    want = (per_sample * hit[..., None]).sum(axis=2) / 4.0
    inside = cov > 0
    assert kit.rel_err(got[inside], want[inside]) < tol.shade
    assert np.all(got[cov == 0] == 0.0)
    # a half-covered pixel is half as bright as its covered samples' mean
    i, j = np.argwhere(cov == 0.5)[0]
    mean_covered = per_sample[i, j][hit[i, j]].mean(axis=0)
    np.testing.assert_allclose(got[i, j], 0.5 * mean_covered, rtol=tol.shade)


# --------------------------------------------------------------------------- robustness
def hand_buffer(prim, bary):
    prim = np.asarray(prim, np.int32).reshape(1, -1, 1)
    bary = np.asarray(bary, np.float32).reshape(1, -1, 1, 2)
    return FragmentBuffer(prim=prim, depth=np.ones(prim.shape, np.float32), bary=bary,
                          offsets=sample_offsets(1))


@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_cancelling_vertex_normals_fall_back_to_the_face_normal(kit, method):
    v = [(-1, 0, 1), (1, 0, 1), (0, 0, -1)]
    n = [(0, 1, 0), (0, -1, 0), (0, 1, 0)]  # N0 + N1 = 0 halfway along the first edge
    geom = kit.geometry(v, [(0, 1, 2)], normals=n)
    cam = kit.ortho_down(size=3)
    frags = hand_buffer([0, 0, -1], [(0.5, 0.0), (0.25, 0.25), (0, 0)])
    mats = kit.materials()
    lts = kit.lights(points=[((0.2, 1.0, 0.3), (1, 1, 1))])
    got = shade(method, frags, geom, cam, mats, lts)
    assert np.all(got[0, 2] == 0)
    if method == "phong":
        P = np.array([[0.0, 0.0, 1.0]])  # midpoint of the first edge
        want = kit.closed_form(P, UP, UP, mats, lts)[0]
        assert kit.rel_err(got[0, 0], want) < tol.f32


def test_gouraud_zero_vertex_normal_falls_back_to_the_face_normal(kit):
    geom = tilted_triangle(kit)
    n = geom.normals.copy()
    n[2] = 0.0
    geom = type(geom)(**{**geom.__dict__, "normals": n})
    cam = kit.ortho_down()
    frags = kit.fragments(geom, cam)
    cov = frags.prim[..., 0] >= 0
    mats = kit.materials()
    lts = kit.lights(points=[((0.2, 1.0, 0.1), (1.5, 1.2, 1.0))])
    stats = {}
    got = shade("gouraud", frags, geom, cam, mats, lts, stats=stats)
    n[2] = geom.face_normals[0]
    iv = kit.closed_form(geom.vertices, n, -cam.forward, mats, lts)
    b = frags.bary[..., 0, :].astype(np.float64)
    want = np.stack([1 - b[..., 0] - b[..., 1], b[..., 0], b[..., 1]], axis=-1) @ iv
    assert kit.rel_err(got[cov], want[cov]) < tol.shade
    assert stats["vertices_lit"] == 3


@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_only_visible_fragments_are_shaded(kit, method):
    # a second face, never visible, carries NaN normals: shading it would poison the output
    v = [(-1, 0, 1), (1, 0, 1), (1, 0, -1), (-1, 0, -1), (5, 1, 5), (6, 1, 5), (5, 1, 6)]
    geom = kit.geometry(v, [(0, 1, 2), (0, 2, 3), (4, 5, 6)], polygons=[0, 0, 1])
    nan = np.full(3, np.nan)
    geom = type(geom)(**{**geom.__dict__,
                         "normals": np.vstack([geom.normals[:4], [nan, nan, nan]]),
                         "polygon_normals": np.vstack([geom.polygon_normals[:1], [nan]]),
                         "face_normals": np.vstack([geom.face_normals[:2], [nan]])})
    cam = kit.ortho_down()
    frags = kit.fragments(geom, cam)
    assert 2 not in frags.prim
    stats = {}
    got = shade(method, frags, geom, cam, kit.materials(), kit.lights(
        points=[((0.3, 1.5, -0.2), (2.0, 1.5, 1.0))]), stats=stats)
    assert np.all(got > 0)
    assert stats.get("polygons_lit", 1) == 1
    assert stats.get("vertices_lit", 4) == 4


@pytest.mark.parametrize("method", ["flat", "gouraud", "phong"])
def test_nothing_visible_is_black_and_bad_specular_raises(kit, method):
    geom, cam = kit.quad(), kit.ortho_down(size=8)
    frags = hand_buffer(np.full(8, -1), np.zeros((8, 2)))
    got = shade(method, frags, geom, cam, kit.materials(), kit.lights(
        points=[((0, 1, 0), (1, 1, 1))]))
    assert np.all(got == 0)
    with pytest.raises(ValueError, match="specular"):
        METHODS[method](frags, geom, cam, kit.materials(), kit.lights(), "cook-torrance")
