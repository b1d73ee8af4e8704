"""Fast Phong shading (Bishop and Weimer) against exact Phong and against its derived bound.

The bound is the one derived in :mod:`renderlab.shading.fast_phong.kernel`'s docstring;
everything it needs is computed here from the geometry alone, in numpy, per triangle:

* the turning rate omega_X = max_k |X_k - X_c| / m_X of each interpolated vector X (N, and
  for point lights and perspective cameras L = p_light - P and V = eye - P), m_X a lower
  bound of |X| over the triangle;
* the Taylor remainder eps of the specular cosine: ``2 omega_N^3`` (R.V) or
  ``omega_N^3 / 2`` (N.H) when only N varies, the majorant-series bound when N, L, V vary;
* per sample, ``sum_lights w IL Ks min(1, n min(1, c+ + eps)^(n-1) eps)``.

The "exact" reference is Phong itself where the method's only approximation is the Taylor
expansion (orthographic camera, parallel light), and otherwise the illumination model
evaluated exactly at the screen-affine interpolated N, L, V
(:func:`~renderlab.shading.illumination.illuminate_points`).
"""

import math

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_dir
from renderlab.plan import make_plan
from renderlab.registry import SHADING
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.shading.fast_phong.kernel import shade_fast_phong
from renderlab.shading.illumination import illuminate_points
from renderlab.shading.phong import shade_phong
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import make_scene, tol

ORTHO = {"type": "orthographic", "origin": [0.3, 0.5, 5.0], "target": [0, 0, 0], "height": 2.4}
PERSP = {"type": "perspective", "origin": [0.0, 0.6, 3.2], "target": [0, 0, 0], "fov": 45}
#: Close enough that the triangles nearest the eye cross the near plane (clipped): those are
#: parametrized by the perspective-correct barycentrics.
CLOSE = {"type": "perspective", "origin": [0.0, 0.2, 1.32], "target": [0, 0, 0], "fov": 70,
         "near": 0.36}
KS = np.array([0.5, 0.45, 0.4])
SHININESS = 40.0
#: Directional light: from above right, towards -z-ish; l.v > 0 so the specular cosine is
#: negative at the terminator (no specular jump where rounding flips N.L > 0).
DIR_LIGHT = ((-0.5, -0.6, -0.9), (0.9, 0.85, 0.8))


def _materials(kit, ks=KS, shininess=SHININESS):
    return kit.materials(ka=(0.1, 0.1, 0.1), kd=(0.6, 0.2, 0.15), ks=ks, shininess=shininess)


def _sphere(level, camera, size=160):
    scene = make_scene({"shape": {"type": "sphere", "subdivisions": level}, "smooth": True},
                       {"m": {}}, camera=camera, width=size, height=size)
    geom = build_geometry(scene, scene_dir(scene))
    cam = camera_from_config(scene.camera, size, size)
    return geom, cam, zbuffer(geom, cam, front_facing(geom, cam), 1)


def _interior(prim):
    """Covered pixels whose 3x3 neighbourhood is covered (away from the silhouette)."""
    cov = prim[..., 0] >= 0
    inner = cov.copy()
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            inner &= np.roll(np.roll(cov, di, 0), dj, 1)
    return inner


# --------------------------------------------------------------------------- the bound, in numpy
def _rate(X):
    """omega of the unit vector of an affine vector with corner values X (m, 3, 3), and
    its centroid unit vector (m, 3): max_k |X_k - X_c| / (lower bound of |X| over T)."""
    xc = X.mean(axis=1)
    delta = np.linalg.norm(X - xc[:, None], axis=2).max(axis=1)
    nrm = np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0])
    ln = np.linalg.norm(nrm, axis=1)
    plane = np.abs(np.einsum("ij,ij->i", nrm, X[:, 0])) / np.where(ln > 0, ln, np.inf)
    m = np.maximum(np.linalg.norm(xc, axis=1) - delta, plane)
    with np.errstate(divide="ignore"):
        omega = np.where(m > 0, delta / np.where(m > 0, m, 1.0), np.inf)
    return omega, xc / np.linalg.norm(xc, axis=1, keepdims=True)


def _E(s):
    """The lemma's majorant of a unit vector turning at rate s: (m, 4) series coefficients
    1, s, s^2/sqrt(3), s^3/2 (mu_k / k! s^k, mu = 1, 1, 2/sqrt 3, 3)."""
    s = np.asarray(s, np.float64)
    return np.stack([np.ones_like(s), s, s * s / math.sqrt(3.0), s ** 3 / 2.0], axis=-1)


def _mul(*series):
    out = series[0]
    for b in series[1:]:
        c = np.zeros_like(out)
        for k in range(4):
            for i in range(k + 1):
                c[..., k] += out[..., i] * b[..., k - i]
        out = c
    return out


def _taylor_eps(specular, a, b=None, e=None, sigma=None):
    """The bound on |c^ - c| per triangle: (i) when only N varies (b, e None), (ii) else."""
    if b is None and e is None:
        return 2.0 * a ** 3 if specular == "phong" else 0.5 * a ** 3
    A, B, V = _E(a), _E(b), _E(e)
    if specular == "phong":
        return (2.0 * _mul(A, A, B, V) + _mul(B, V))[..., 3]
    # blinn: (E(at)E(bt) + E(at)E(et)) * sigma^-1 (1 - 2 Z / sigma^2)^(-1/2), Z = E(bt)E(et) - 1
    Z = _mul(B, V)
    Z[..., 0] = 0.0
    x = Z * (2.0 / sigma ** 2)[..., None]
    one = np.zeros_like(x)
    one[..., 0] = 1.0
    x2 = _mul(x, x)
    x3 = _mul(x2, x)
    phi = (one + x / 2.0 + 3.0 * x2 / 8.0 + 5.0 * x3 / 16.0) / sigma[..., None]
    return _mul(_mul(A, B) + _mul(A, V), phi)[..., 3]


def _sides(geom, cam):
    v = geom.vertices[geom.faces]
    fn = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    to_eye = (cam.eye - v[:, 0]) if cam.perspective else -cam.forward
    return np.where(np.einsum("ij,ij->i", fn, np.broadcast_to(to_eye, fn.shape)) < 0, -1.0, 1.0)


def _bound(geom, cam, frags, mats, lights, specular, c_plus, weights, lights_eps):
    """Per-pixel, per-channel bound sum_l w IL Ks min(1, n min(1, c+ + eps)^(n-1) eps)."""
    prim = frags.prim[..., 0]
    cov = prim >= 0
    n = mats.shininess[0]
    intens = np.concatenate([lights.point_intensity, lights.dir_intensity])
    bound = np.zeros(prim.shape + (3,))
    for k, eps_face in enumerate(lights_eps):
        eps = np.where(cov, eps_face[np.maximum(prim, 0)], 0.0)
        ds = np.minimum(1.0, n * np.minimum(1.0, c_plus[k] + eps) ** (n - 1) * eps)
        bound += (weights[k] * ds)[..., None] * intens[k] * mats.ks[0]
    return bound


# --------------------------------------------------------------------------- (i): against Phong
@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("level", [2, 3, 4])
def test_within_the_bound_of_exact_phong_on_a_sphere(kit, level, specular):
    """Orthographic camera, parallel light: the Taylor expansion is the only approximation,
    so |fast - Phong| <= sum w IL Ks n min(1, c+ + eps)^(n-1) eps with eps = K omega_N^3."""
    geom, cam, frags = _sphere(level, ORTHO)
    mats = _materials(kit)
    lights = kit.lights(ambient=(0.1, 0.1, 0.1), dirs=[DIR_LIGHT])
    fast = shade_fast_phong(frags, geom, cam, mats, lights, specular)
    exact = shade_phong(frags, geom, cam, mats, lights, specular)
    prim = frags.prim[..., 0]
    cov = prim >= 0
    # the exact cosine, from Phong's own normals (affine = perspective-correct here)
    side = _sides(geom, cam)
    f = np.maximum(prim, 0)
    b1, b2 = frags.bary[..., 0, 0].astype(np.float64), frags.bary[..., 0, 1].astype(np.float64)
    nv = geom.normals[geom.faces[f]] * side[f][..., None, None]
    N = nv[..., 0, :] * (1 - b1 - b2)[..., None] + nv[..., 1, :] * b1[..., None] \
        + nv[..., 2, :] * b2[..., None]
    N /= np.linalg.norm(N, axis=-1, keepdims=True)
    L = -np.asarray(lights.dir_direction[0])
    V = -cam.forward
    if specular == "phong":
        c = 2 * (N @ L) * (N @ V) - L @ V
    else:
        H = (L + V) / np.linalg.norm(L + V)
        c = N @ H
    omega, _ = _rate(geom.normals[geom.faces] * side[:, None, None])
    eps = _taylor_eps(specular, omega)
    lit = (N @ L) > 0
    bound = _bound(geom, cam, frags, mats, lights, specular, [np.maximum(c, 0)],
                   [lit.astype(float)], [eps])
    err = np.abs(fast.astype(np.float64) - exact)
    assert np.all(err[cov] <= bound[cov] + tol.shade), (
        f"worst excess {np.max(err[cov] - bound[cov]):.3g}")
    # the bound is a real constraint: far below the highlight, and not 100x loose
    visible = np.unique(prim[cov])
    assert np.max(omega[visible]) < 0.3
    matte = shade_phong(frags, geom, cam, _materials(kit, ks=(0.0, 0.0, 0.0)), lights, specular)
    peak = np.max(exact[cov] - matte[cov])
    assert np.max(bound[cov]) < 0.5 * peak
    assert np.max(err[cov]) > 0.01 * np.max(bound[cov])


# --------------------------------------------------------------------------- (ii): N, L, V vary
def _affine_reference(geom, cam, frags, mats, lights, specular):
    """The model evaluated exactly at the screen-affine N, L, V (the buffer's
    perspective-correct barycentrics for triangles that cross the near plane), with the
    bound's per-sample inputs: (image, mask of samples, c+ per light, weight per light)."""
    prim = frags.prim[..., 0]
    cov = prim >= 0
    h, w = prim.shape
    f = prim[cov]
    tri = geom.vertices[geom.faces[f]]                          # (n, 3, 3)
    raster = cam.to_raster(geom.vertices)
    xy = raster[geom.faces[f], :2]
    depth_min = raster[geom.faces[f], 2].min(axis=1)
    jj, ii = np.meshgrid(np.arange(w), np.arange(h))
    px = jj[cov] + frags.offsets[0, 0]
    py = ii[cov] + frags.offsets[0, 1]
    d1, d2 = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    l1 = ((px - xy[:, 0, 0]) * d2[:, 1] - (py - xy[:, 0, 1]) * d2[:, 0]) / det
    l2 = (d1[:, 0] * (py - xy[:, 0, 1]) - d1[:, 1] * (px - xy[:, 0, 0])) / det
    clipped = cam.perspective & (depth_min < cam.near)
    l1 = np.where(clipped, frags.bary[..., 0, 0][cov], l1)
    l2 = np.where(clipped, frags.bary[..., 0, 1][cov], l2)
    lam = np.stack([1 - l1 - l2, l1, l2], axis=1)
    side = _sides(geom, cam)[f]
    P = np.einsum("nk,nkj->nj", lam, tri)
    N = np.einsum("nk,nkj->nj", lam, geom.normals[geom.faces[f]]) * side[:, None]
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    V = (cam.eye - P) if cam.perspective else np.broadcast_to(-cam.forward, P.shape)
    V = V / np.linalg.norm(V, axis=1, keepdims=True)
    rgb = illuminate_points(P, N, V, 0, mats, lights, specular)
    image = np.zeros((h, w, 3))
    image[cov] = rgb
    cplus, weights = [], []
    for k in range(len(lights.point_position)):
        Lv = lights.point_position[k] - P
        d = np.linalg.norm(Lv, axis=1)
        Lu = Lv / d[:, None]
        a0, a1, a2 = lights.point_attenuation[k]
        wgt = 1.0 / (a0 + a1 * d + a2 * d * d)
        ne = lights.point_normal[k]
        if np.any(ne):
            wgt = wgt * np.maximum(0.0, -(Lu @ ne))
        cplus.append(Lu)
        weights.append(wgt)
    for k in range(len(lights.dir_direction)):
        cplus.append(np.broadcast_to(-lights.dir_direction[k], P.shape))
        weights.append(np.ones(len(P)))
    out_c, out_w = [], []
    for Lu, wgt in zip(cplus, weights):
        if specular == "phong":
            c = 2 * np.einsum("ij,ij->i", N, Lu) * np.einsum("ij,ij->i", N, V) \
                - np.einsum("ij,ij->i", Lu, V)
        else:
            H = Lu + V
            c = np.einsum("ij,ij->i", N, H / np.linalg.norm(H, axis=1, keepdims=True))
        cp, wp = np.zeros((h, w)), np.zeros((h, w))
        cp[cov], wp[cov] = np.maximum(c, 0.0), wgt
        out_c.append(cp)
        out_w.append(wp)
    return image, clipped, out_c, out_w


def _general_eps(geom, cam, lights, specular):
    """(ii)'s eps per triangle and light, rates from the triangles' corner values."""
    side = _sides(geom, cam)
    tri = geom.vertices[geom.faces]
    a, _ = _rate(geom.normals[geom.faces] * side[:, None, None])
    if cam.perspective:
        e, vc = _rate(cam.eye - tri)
    else:
        e, vc = np.zeros(len(tri)), np.broadcast_to(-cam.forward, (len(tri), 3))
    eps = []
    for p in lights.point_position:
        b, lc = _rate(p - tri)
        sigma = np.linalg.norm(lc + vc, axis=1) - b - e
        eps.append(np.where(sigma > 0, _taylor_eps(specular, a, b, e, np.maximum(sigma, 1e-300)),
                            np.inf))
    for d in lights.dir_direction:
        lc = np.broadcast_to(-np.asarray(d), (len(tri), 3))
        b = np.zeros(len(tri))
        sigma = np.linalg.norm(lc + vc, axis=1) - e
        eps.append(np.where(sigma > 0, _taylor_eps(specular, a, b, e, np.maximum(sigma, 1e-300)),
                            np.inf))
    return eps


GENERAL_LIGHTS = dict(points=[((2.0, 2.5, 3.0), (9.0, 8.5, 8.0), (0.0, 0.0, 1.0)),
                              ((-2.5, 1.0, 2.0), (3.0, 3.0, 3.5), (1.0, 0.2, 0.05),
                               (0.6, -0.2, -0.77))],
                      dirs=[DIR_LIGHT])


@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("camera,level", [("persp", 3), ("persp", 4), ("close", 4)])
def test_within_the_bound_of_the_affine_model_with_point_lights(kit, camera, level, specular):
    """Perspective camera, point lights (attenuated, one of them a one-sided emitter) and a
    parallel light: N, L and V all vary; the Taylor remainder is bounded by (ii)."""
    geom, cam, frags = _sphere(level, PERSP if camera == "persp" else CLOSE)
    mats = _materials(kit)
    lights = kit.lights(ambient=(0.1, 0.1, 0.1), **GENERAL_LIGHTS)
    stats = {}
    fast = shade_fast_phong(frags, geom, cam, mats, lights, specular, stats=stats)
    ref, clipped, cplus, weights = _affine_reference(geom, cam, frags, mats, lights, specular)
    eps = _general_eps(geom, cam, lights, specular)
    bound = _bound(geom, cam, frags, mats, lights, specular, cplus, weights, eps)
    cov = frags.prim[..., 0] >= 0
    err = np.abs(fast.astype(np.float64) - ref)
    assert np.all(err[cov] <= bound[cov] + tol.shade), (
        f"worst excess {np.max(err[cov] - bound[cov]):.3g}")
    assert np.max(err[cov]) > 0.01 * np.max(bound[cov])
    # the close view really exercises the near-clipped triangles' parametrization
    assert (stats["triangles_by_barycentrics"] > 0) == (camera == "close")
    assert (clipped.sum() > 100) == (camera == "close")


# --------------------------------------------------------------------------- flat: identical
@pytest.mark.parametrize("samples", [1, 4])
@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_identical_to_phong_on_a_flat_triangle(kit, specular, samples):
    """Constant normal, parallel lights, orthographic view: N, L, V constant, the Taylor
    polynomial is exact and the diffuse ratio is Phong's: identical within 1e-6."""
    tilt = np.array([0.2, 1.0, -0.1])
    tilt /= np.linalg.norm(tilt)
    v = np.array([[-0.9, 0.0, -0.8], [0.9, 0.1, -0.8], [0.0, -0.2, 0.9]])
    geom = kit.geometry(v, [[0, 2, 1]], normals=np.repeat(tilt[None], 3, axis=0))
    cam = kit.ortho_down()
    frags = kit.fragments(geom, cam, samples)
    assert 0.2 < frags.coverage.mean() < 0.9
    lights = kit.lights(ambient=(0.1, 0.1, 0.1),
                        dirs=[((-0.1, -1.0, 0.2), (0.9, 0.8, 0.7)),
                              ((0.4, -0.8, -0.3), (0.3, 0.4, 0.5))])
    mats = kit.materials(ks=(0.5, 0.4, 0.3), shininess=16.0)
    fast = shade_fast_phong(frags, geom, cam, mats, lights, specular)
    exact = shade_phong(frags, geom, cam, mats, lights, specular)
    assert np.max(np.abs(fast - exact)) <= 1e-6
    # with a visible specular term (it is what the expansion approximates)
    matte = shade_phong(frags, geom, cam, kit.materials(ks=(0.0, 0.0, 0.0), shininess=16.0),
                        lights, specular)
    assert np.max(exact - matte) > 0.05


def test_identical_to_phong_without_specular_whatever_the_view(kit):
    """The diffuse term is the exact ratio: with Ks = 0 a flat triangle under perspective,
    partly nearer than the near plane (its barycentric parametrization), matches Phong."""
    v = np.array([[-3.0, 0.0, -3.0], [3.0, 0.0, -3.0], [0.0, 0.0, 3.0]])
    geom = kit.geometry(v, [[0, 2, 1]], normals=np.tile([0.0, 1.0, 0.0], (3, 1)))
    cam = kit.perspective(origin=(0.0, 0.35, 2.2), target=(0.0, 0.0, 0.0), fov=80.0)
    cam = type(cam)(**{**cam.__dict__, "near": 0.5})
    frags = zbuffer(geom, cam, None, 1)
    mats = kit.materials(ks=(0.0, 0.0, 0.0))
    lights = kit.lights(dirs=[((-0.2, -1.0, 0.3), (0.8, 0.8, 0.8))])
    stats = {}
    fast = shade_fast_phong(frags, geom, cam, mats, lights, "phong", stats=stats)
    exact = shade_phong(frags, geom, cam, mats, lights, "phong")
    assert stats["triangles_by_barycentrics"] == 1
    assert (frags.prim >= 0).mean() > 0.3
    assert np.max(np.abs(fast - exact)) <= 1e-6


# --------------------------------------------------------------------------- smaller triangles
@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_rmse_falls_monotonically_with_subdivision(kit, specular):
    """Against exact Phong (perspective, a point light: Taylor and screen-affine
    interpolation together), over icosphere levels 1 to 5."""
    lights = kit.lights(ambient=(0.08, 0.08, 0.08), points=[((3.0, 4.0, 6.0), (60.0,) * 3)])
    mats = _materials(kit)
    rmse = []
    for level in range(1, 6):
        geom, cam, frags = _sphere(level, PERSP, size=192)
        fast = shade_fast_phong(frags, geom, cam, mats, lights, specular)
        exact = shade_phong(frags, geom, cam, mats, lights, specular)
        inner = _interior(frags.prim)
        rmse.append(float(np.sqrt(np.mean((fast[inner] - exact[inner]) ** 2))))
    assert all(a > b for a, b in zip(rmse, rmse[1:])), rmse
    assert rmse[-1] > 0.0
    assert rmse[0] > 4.0 * rmse[-1]


# --------------------------------------------------------------------------- no scan lines
@pytest.mark.parametrize("camera", ["persp", "close"])
def test_a_stacked_buffer_shades_as_the_image_buffer(kit, camera):
    """The A-buffer's compositor stacks samples into one (H, W*S, 1) buffer: fast Phong
    recovers each sample's raster position from its barycentrics and agrees with the
    scan-line evaluation of the image-shaped buffer (to float32 barycentric rounding)."""
    geom, cam, _ = _sphere(3, PERSP if camera == "persp" else CLOSE, size=64)
    frags = zbuffer(geom, cam, front_facing(geom, cam), 4)
    mats = _materials(kit)
    lights = kit.lights(ambient=(0.1, 0.1, 0.1), **GENERAL_LIGHTS)
    h, w, S = frags.prim.shape
    screen = shade_fast_phong(frags, geom, cam, mats, lights, "phong")
    stacked = type(frags)(prim=frags.prim.reshape(h, w * S, 1),
                          depth=frags.depth.reshape(h, w * S, 1),
                          bary=frags.bary.reshape(h, w * S, 1, 2),
                          offsets=np.array([[0.5, 0.5]]))
    stats = {}
    col = shade_fast_phong(stacked, geom, cam, mats, lights, "phong", stats=stats)
    assert stats["scanline_runs"] == 0
    np.testing.assert_allclose(col.reshape(h, w, S, 3).mean(axis=2), screen, rtol=tol.shade,
                               atol=tol.f32)


# --------------------------------------------------------------------------- the method in scenes
def test_registered_and_planned_per_object():
    assert "fast_phong" in SHADING.names() and "fast_phong" not in SHADING.planned
    assert SHADING["fast_phong"].needs == frozenset({"vertex_normals"})
    sphere = {"shape": {"type": "sphere", "subdivisions": 2}, "smooth": True}
    scene = make_scene([dict(sphere, name="a", shading="fast_phong"),
                        dict(sphere, name="b", transform={"translate": [2.2, 0, 0]})],
                       {"m": {"ks": 0.4, "shininess": 20}},
                       lights=[{"type": "point", "position": [2, 3, 5], "intensity": 30}],
                       width=48, height=24)
    plan = make_plan(scene)
    assert set(plan.shading_methods) == {"fast_phong", "phong"}
    result = renderlab.render(scene)
    assert np.isfinite(result.image).all() and result.image.max() > 0.05
