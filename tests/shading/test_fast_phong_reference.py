"""Fast Phong's readable reference against its kernel, and against the chapter's formula.

The two implementations evaluate the same quadratics in float64 in a different order, so
they are compared to ``TOL.fast_phong_reference`` (one float32 rounding of the result,
with room for shininess amplifying a ~1e-13 cosine difference), not bitwise: see that
tolerance's note. A wrong step in either (a dropped Taylor coefficient, a scan line
started one pixel off, the other specular model) changes highlights by percents.
"""

import numpy as np
import pytest

import renderlab
from renderlab.registry import SHADING
from renderlab.shading.fast_phong import fast_phong, quadratics, reference
from renderlab.tolerances import TOL
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer
from tests.helpers import make_scene, tol
from tests.shading.test_fast_phong_bound import (CLOSE, DIR_LIGHT, GENERAL_LIGHTS, ORTHO, PERSP,
                                              _materials, _sphere)


def _agree(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    allowed = TOL.fast_phong_reference * np.maximum(1.0, np.abs(a))
    assert np.all(np.abs(a - b) <= allowed), f"worst {np.max(np.abs(a - b) - allowed):.3g}"


def _both(frags, geom, cam, mats, lights, specular):
    stats = {}
    kernel = fast_phong(frags, geom, cam, mats, lights, specular, stats=stats)
    readable = fast_phong(frags, geom, cam, mats, lights, specular,
                          implementation="reference")
    return kernel, readable, stats


@pytest.mark.parametrize("specular", ["phong", "blinn"])
@pytest.mark.parametrize("camera", ["ortho", "persp", "close"])
@pytest.mark.parametrize("lighting", ["parallel", "points"])
def test_reference_gives_the_kernels_image(kit, camera, lighting, specular):
    """A smooth sphere, 32 x 24 pixels: parallel light alone, or attenuated point lights
    (one a one-sided emitter) with it; the close view has near-clipped triangles, which
    both parametrize by their barycentrics."""
    geom, cam, frags = _sphere(2, {"ortho": ORTHO, "persp": PERSP, "close": CLOSE}[camera],
                               size=32)
    lights = (kit.lights(ambient=(0.1, 0.1, 0.1), dirs=[DIR_LIGHT]) if lighting == "parallel"
              else kit.lights(ambient=(0.1, 0.1, 0.1), **GENERAL_LIGHTS))
    kernel, readable, stats = _both(frags, geom, cam, _materials(kit), lights, specular)
    _agree(kernel, readable)
    assert (stats["triangles_by_barycentrics"] > 0) == (camera == "close")
    # a specular highlight the Taylor polynomial shapes, not a matte image
    matte = fast_phong(frags, geom, cam, _materials(kit, ks=(0.0, 0.0, 0.0)), lights, specular)
    assert np.max(kernel - matte) > 0.05


def test_reference_gives_the_kernels_image_with_samples_and_stacked(kit):
    """Four samples per pixel (a scan line per sample index), and the same samples stacked
    into one (H, W*S, 1) buffer as the A-buffer's compositor does (no scan lines: each
    sample's raster position recovered from its barycentrics)."""
    geom, cam, _ = _sphere(2, PERSP, size=24)
    frags = zbuffer(geom, cam, front_facing(geom, cam), 4)
    lights = kit.lights(ambient=(0.1, 0.1, 0.1), **GENERAL_LIGHTS)
    kernel, readable, _ = _both(frags, geom, cam, _materials(kit), lights, "phong")
    _agree(kernel, readable)
    h, w, s = frags.prim.shape
    stacked = type(frags)(prim=frags.prim.reshape(h, w * s, 1),
                          depth=frags.depth.reshape(h, w * s, 1),
                          bary=frags.bary.reshape(h, w * s, 1, 2),
                          offsets=np.array([[0.5, 0.5]]))
    kernel, readable, stats = _both(stacked, geom, cam, _materials(kit), lights, "phong")
    assert stats["scanline_runs"] == 0
    _agree(kernel, readable)


def test_cancelling_normals_are_lit_with_the_face_normal(kit):
    """Zero vertex normals: N = Ax + By + C is 0 everywhere, so both light every sample
    exactly with the face normal, as Phong does."""
    v = np.array([[-0.9, 0.0, -0.8], [0.9, 0.1, -0.8], [0.0, -0.2, 0.9]])
    geom = kit.geometry(v, [[0, 2, 1]], normals=np.zeros((3, 3)))
    cam = kit.ortho_down()
    frags = kit.fragments(geom, cam, 1)
    lights = kit.lights(ambient=(0.1, 0.1, 0.1), points=[((0.3, 2.0, 0.2), (2.0, 2.0, 2.0))])
    mats = kit.materials(ks=(0.5, 0.4, 0.3), shininess=16.0)
    kernel, readable, _ = _both(frags, geom, cam, mats, lights, "phong")
    _agree(kernel, readable)
    phong = SHADING["phong"](frags, geom, cam, mats, lights, "phong")
    np.testing.assert_allclose(readable, phong, rtol=tol.shade, atol=tol.shade)


def test_diffuse_term_is_the_chapters_ratio(kit):
    """The chapter's I_diff(x, y) = ((L.A)x + (L.B)y + L.C) / (|L| |Ax + By + C|), with
    A, B, C solved here from N_k = A x_k + B y_k + C at the corners' raster positions:
    with Ks = 0 and one parallel light the image is Ia Ka + Kd IL max(I_diff, 0)."""
    v = np.array([[-0.9, 0.0, -0.8], [0.9, 0.1, -0.8], [0.0, -0.2, 0.9]])
    n = np.array([[0.3, 1.0, 0.1], [-0.4, 1.0, 0.0], [0.1, 0.8, -0.5]])
    geom = kit.geometry(v, [[0, 2, 1]], normals=n / np.linalg.norm(n, axis=1)[:, None])
    cam = kit.perspective(origin=(0.2, 2.4, 0.6), size=24)
    frags = kit.fragments(geom, cam, 1)
    ka, kd, il = np.array([0.2, 0.3, 0.4]), np.array([0.6, 0.5, 0.4]), np.array([0.9, 0.8, 0.7])
    mats = kit.materials(ka=ka, kd=kd, ks=(0.0, 0.0, 0.0))
    light = np.array([0.2, -1.0, 0.3])
    lights = kit.lights(ambient=(1.0, 1.0, 1.0), dirs=[(light, il)])
    raster = cam.to_raster(v)[:, :2]
    abc = np.linalg.solve(np.column_stack([raster, np.ones(3)]), geom.normals)
    ii, jj = np.nonzero(frags.prim[..., 0] >= 0)
    x, y = jj + 0.5, ii + 0.5
    L = -light / np.linalg.norm(light)
    N = x[:, None] * abc[0] + y[:, None] * abc[1] + abc[2]
    ratio = ((L @ abc[0]) * x + (L @ abc[1]) * y + L @ abc[2]) / np.linalg.norm(N, axis=1)
    expected = ka + kd * il * np.maximum(ratio, 0.0)[:, None]
    assert len(ii) > 40 and np.ptp(ratio) > 0.05
    for implementation in ("kernel", "reference"):
        image = fast_phong(frags, geom, cam, mats, lights, implementation=implementation)
        np.testing.assert_allclose(image[ii, jj], expected, rtol=tol.shade, atol=tol.shade)


def test_the_chapters_vertex_equations():
    """N_k = A x_k + B y_k + C at the three corners, and the Taylor arithmetic: the
    product of two linear functions is exact, 1/|a| matches its value and slopes."""
    xy = np.array([[2.0, 3.0], [10.0, 4.0], [5.0, 12.0]])
    normals = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, 0.6, 0.8]])
    a, b = reference.vertex_equations(xy, normals)
    c = normals[0] - a * xy[0, 0] - b * xy[0, 1]
    np.testing.assert_allclose(xy[:, :1] * a + xy[:, 1:] * b + c, normals, atol=1e-14)
    p, q = np.array([1.0, 2.0, -1.0, 0, 0, 0]), np.array([3.0, 0.5, 4.0, 0, 0, 0])
    assert np.array_equal(quadratics.times(p, q), [3.0, 6.5, 1.0, 1.0, 7.5, -4.0])
    origin, da, db = np.array([1.0, 2.0, 2.0]), np.array([0.1, 0, 0]), np.array([0, -0.2, 0.1])
    u = reference.unit(quadratics.linear(origin, da, db))
    step = 1e-4
    ahead = origin + step * da
    np.testing.assert_allclose(u[0], origin / 3.0, atol=1e-15)
    np.testing.assert_allclose(u[1], (ahead / np.linalg.norm(ahead) - origin / 3.0) / step,
                               atol=1e-5)


def test_the_option_reaches_the_method_from_a_scene(monkeypatch):
    """``render.fast_phong.implementation: reference`` runs the reference, which renders
    the kernel's image."""
    calls = []
    shade = reference.shade
    monkeypatch.setattr(reference, "shade", lambda *a: calls.append(1) or shade(*a))
    sphere = {"shape": {"type": "sphere", "subdivisions": 1}, "smooth": True,
              "shading": "fast_phong"}
    images = {}
    for implementation in ("kernel", "reference"):
        scene = make_scene([dict(sphere, name="a")], {"m": {"ks": 0.4, "shininess": 20}},
                           lights=[{"type": "point", "position": [2, 3, 5], "intensity": 30}],
                           width=24, height=16,
                           render={"fast_phong": {"implementation": implementation}})
        assert scene.render.fast_phong.implementation == implementation
        images[implementation] = renderlab.render(scene).image
        assert len(calls) == (implementation == "reference")
    _agree(images["kernel"], images["reference"])
    assert images["kernel"].max() > 0.05


@pytest.mark.parametrize("camera", ["persp", "close"])
def test_reference_gives_the_kernels_image_with_an_exact_area_light(kit, camera):
    """An exact area light beside the sphere (its horizon cuts the light on part of it):
    Lambert's formula at the screen-affine P and N in both, the sub-lights' highlight."""
    from renderlab.config.schema import AmbientLight, AreaLight
    from renderlab.scene.lights import light_table

    geom, cam, frags = _sphere(2, {"persp": PERSP, "close": CLOSE}[camera], size=32)
    lights = light_table([
        AmbientLight(type="ambient", intensity=0.1),
        AreaLight(type="area", center=[1.2, 1.5, 1.0], u=[1.0, 0.0, 0.3], v=[0.2, -0.6, 0.5],
                  radiance=[3.0, 2.5, 2.0], samples=9)])
    assert lights.n_area == 1
    kernel, readable, _ = _both(frags, geom, cam, _materials(kit), lights, "phong")
    _agree(kernel, readable)
    matte = fast_phong(frags, geom, cam, _materials(kit, ks=(0.0, 0.0, 0.0)), lights, "phong")
    assert np.max(matte) > 0.1             # the polygon's diffuse light (ambient: 0.01)
    assert np.max(kernel - matte) > 0.05   # and the sub-lights' highlight
