"""Exact area lights (``sampling: exact``): Lambert's polygon formula against closed forms,
the midpoint rule and a fine numerical grid, in the kernels and in every shading method.

The closed form used here: a point P on the normal through a corner of a parallel
rectangle a x b at height h receives (course units, no pi; pi times the classic
differential-area-to-parallel-rectangle form factor)

    E / L = 1/2 [ A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2)) ],

A = a/h, B = b/h (``tests/scene/test_area_lights.py`` checks it against scipy's dblquad).
"""

import math

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict
from renderlab.config.schema import AmbientLight, AreaLight
from renderlab.scene.lights import area_corners, light_table
from renderlab.shading import polygon_light
from renderlab.shading.illumination import (illuminate, illuminate_points, integer_shininess,
                                            light_block, pack_lights, pack_materials,
                                            polygon_irradiance)
from tests.helpers import make_materials, tol


def corner_form(a, b, h):
    """E / L on the normal through a corner of a parallel a x b rectangle at height h."""
    A, B = a / h, b / h
    return 0.5 * (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
                  + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B)))


def area(center, u, v, radiance=1.0, samples=16, sampling="exact"):
    return AreaLight(type="area", center=center, u=u, v=v, radiance=radiance,
                     samples=samples, sampling=sampling)


def table(light):
    return light_table([AmbientLight(type="ambient", intensity=0.0), light])


def rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def kernel_value(P, N, lights):
    """E / L from the compiled device function (the first polygon light)."""
    _, _, _, polys = pack_lights(lights)
    return polygon_irradiance(*map(float, P), *map(float, N), polys, 0)


def diffuse_of_every_evaluator(P, N, lights):
    """kd E (kd = 1, ka = ks = 0) at the points P (n, 3) with normals N (n, 3) from the
    scalar evaluator, the block evaluator and illuminate_points: (3, n)."""
    mats = make_materials(ka=(0, 0, 0), kd=(1, 1, 1), ks=(0, 0, 0))
    pm = pack_materials(mats)
    ambient, points, dirs, polys = pack_lights(lights)
    view = np.tile([0.0, 1.0, 0.0], (len(P), 1))
    scalar = [illuminate(*map(float, p), *map(float, n), *map(float, w), 0, pm, ambient,
                         points, dirs, polys, 0)[0] for p, n, w in zip(P, N, view)]
    cols = [np.ascontiguousarray(c, np.float64) for c in (*P.T, *N.T, *view.T)]
    acc = [np.full(len(P), np.nan) for _ in range(6)]
    light_block(len(P), *cols, np.full(len(P), pm[0, 9]), points, dirs, polys, 2,
                integer_shininess(pm), *acc, True)
    assert np.all(acc[3] == 0.0)  # SPECULAR_NONE: the sub-lights add nothing
    batch = illuminate_points(P, N, view, 0, mats, lights)[:, 0]
    return np.array([scalar, acc[0], batch])


# --------------------------------------------------------------------------- the formula
@pytest.mark.parametrize("a,b,h", [(1.0, 1.0, 1.0), (2.0, 0.5, 0.7), (0.05, 3.0, 2.0),
                                   (0.3, 0.2, 5.0)])
@pytest.mark.parametrize("seed", [0, 1])
def test_corner_of_a_parallel_rectangle_is_the_closed_form(a, b, h, seed):
    """The rectangle [0, a] x [0, b] at height h facing down, P at the origin facing up, the
    whole set-up rotated and moved (the formula has no preferred axes)."""
    R = rotation(seed)
    shift = np.array([0.3, -1.2, 2.0])
    center = R @ np.array([a / 2, h, b / 2]) + shift
    light = area(center, R @ [a, 0, 0], R @ [0, 0, b])   # u x v = -ab y: emits downwards
    P, N = shift, R @ [0.0, 1.0, 0.0]
    want = corner_form(a, b, h)
    corners = area_corners(light.center, light.u, light.v)
    assert abs(polygon_light.polygon_irradiance(corners, P, N) - want) < tol.f64_loose * want
    assert abs(kernel_value(P, N, table(light)) - want) < tol.f64_loose * want
    got = diffuse_of_every_evaluator(P[None], N[None], table(light))
    np.testing.assert_allclose(got, want, rtol=tol.f64_loose)


def test_kernel_equals_the_readable_formula():
    """Random points, normals and rectangles, many cut by the horizon."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        u, v = rng.normal(size=3), rng.normal(size=3)
        light = area(rng.normal(size=3), u, v)
        P = rng.normal(size=3) * 2.0
        N = rng.normal(size=3)
        N /= np.linalg.norm(N)
        corners = area_corners(light.center, light.u, light.v)
        want = polygon_light.polygon_irradiance(corners, P, N)
        got = kernel_value(P, N, table(light))
        assert abs(got - want) <= tol.f64 * max(want, 1e-3)


def grid_irradiance(corners, P, N, cells):
    """E / L by the midpoint rule on cells x cells with max(N.L, 0) and the emitter's
    cosine, in numpy: an independent fine grid."""
    q0, q1, q3 = corners[0], corners[1], corners[3]
    u, v = q1 - q0, q3 - q0
    ne = np.cross(u, v)
    dA = np.linalg.norm(ne) / cells ** 2
    ne /= np.linalg.norm(ne)
    s = (np.arange(cells) + 0.5) / cells
    x = q0 + s[:, None, None] * u + s[None, :, None] * v
    r = (x - P).reshape(-1, 3)
    d2 = np.sum(r * r, axis=1)
    d = np.sqrt(d2)
    cos = np.maximum(r @ N / d, 0.0)
    cos_light = np.maximum(-(r @ ne) / d, 0.0)
    return float(np.sum(cos * cos_light / d2) * dA)


def test_agrees_with_the_grid_to_the_midpoint_rules_error():
    """Away from the horizon the sub-lights' sum is the midpoint rule, error ~ C/N: at
    N = 4096 exact and grid agree to a third of the step from N = 1024 to 4096."""
    rng = np.random.default_rng(3)
    P = np.column_stack([rng.uniform(-1.5, 1.5, 40), np.zeros(40), rng.uniform(-1.5, 1.5, 40)])
    N = np.tile([0.0, 1.0, 0.0], (40, 1))
    light = dict(center=[0.2, 1.0, -0.1], u=[1.2, 0, 0.3], v=[0.1, 0, 0.8])
    exact = diffuse_of_every_evaluator(P, N, table(area(**light)))
    grid = {n: diffuse_of_every_evaluator(P, N, table(area(**light, samples=n,
                                                           sampling="grid")))[1]
            for n in (1024, 4096)}
    step = np.abs(grid[1024] - grid[4096])
    assert np.all(np.abs(exact - grid[4096]) <= 0.5 * step + tol.f64 * exact)
    assert np.max(np.abs(exact[1] - grid[4096]) / exact[1]) < 1e-3   # and it is small
    # the other two evaluators agree with the block one
    np.testing.assert_allclose(exact, np.broadcast_to(exact[1], exact.shape), rtol=tol.f64)


@pytest.mark.parametrize("tilt", [0.9, 1.4, 2.0])
def test_horizon_clipping_against_a_fine_grid(tilt):
    """A receiver tilted so that its tangent plane cuts the rectangle: the part below
    counts nothing (max(N.L, 0)); the unclipped formula is far off."""
    light = area([0.0, 1.0, 0.0], [2.0, 0, 0], [0, 0, 1.5])
    corners = area_corners(light.center, light.u, light.v)
    P = np.array([0.3, 0.0, 0.1])
    N = np.array([math.sin(tilt), math.cos(tilt), 0.0])
    height = (corners - P) @ N
    assert height.min() < 0 < height.max()   # the horizon crosses the light
    fine = grid_irradiance(corners, P, N, 2000)
    got = kernel_value(P, N, table(light))
    assert abs(got - fine) < 1e-4 * fine
    assert abs(polygon_light.polygon_irradiance(corners, P, N) - fine) < 1e-4 * fine
    unclipped = -float(N @ polygon_light.lambert_phi(corners, P))
    assert abs(unclipped - fine) > 0.02 * fine


def test_below_the_horizon_and_behind_the_light_get_nothing():
    light = table(area([0.0, 1.0, 0.0], [1.0, 0, 0], [0, 0, 1.0]))   # emits downwards
    up, down = np.array([0.0, 1.0, 0.0]), np.array([0.0, -1.0, 0.0])
    P = np.array([[0.2, 0.0, 0.1],    # under it, facing away: below the horizon
                  [0.2, 2.0, 0.1],    # above it, facing it: behind the emitting side
                  [3.0, 1.0, 0.0],    # in its plane
                  [0.2, 0.0, 0.1]])   # under it, facing it: lit
    N = np.array([down, down, up, up])
    got = diffuse_of_every_evaluator(P, N, light)
    assert np.all(got[:, :3] == 0.0)
    assert np.all(got[:, 3] > 0.1)
    flipped = table(area([0.0, 1.0, 0.0], [0, 0, 1.0], [1.0, 0, 0]))  # emits upwards
    assert np.all(diffuse_of_every_evaluator(P[3:], N[3:], flipped) == 0.0)
    grid = table(area([0.0, 1.0, 0.0], [1.0, 0, 0], [0, 0, 1.0], samples=64, sampling="grid"))
    assert np.all(diffuse_of_every_evaluator(P[:3], N[:3], grid) == 0.0)  # as the grid


def test_light_table_marks_the_sub_lights_and_keeps_the_rectangle():
    exact = table(area([0.0, 1.0, 0.0], [1.0, 0, 0], [0, 0, 2.0], radiance=3.0, samples=8))
    grid = table(area([0.0, 1.0, 0.0], [1.0, 0, 0], [0, 0, 2.0], radiance=3.0, samples=8,
                      sampling="grid"))
    assert exact.n_point == grid.n_point == 8
    np.testing.assert_array_equal(exact.point_position, grid.point_position)
    assert np.all(exact.point_diffuse == 0.0) and np.all(grid.point_diffuse == 1.0)
    assert exact.n_area == 1 and grid.n_area == 0
    np.testing.assert_allclose(exact.area_radiance, [[3.0, 3.0, 3.0]])
    ne = polygon_light.emitter_normal(exact.area_corners[0])
    np.testing.assert_allclose(ne, [0, -1, 0])   # u x v


# --------------------------------------------------------------------------- renders
def floor(sampling, samples, shading, ks=0.0, light_u=(1.6, 0, 0.2)):
    d = {"name": "exact-floor", "image": {"width": 24, "height": 18},
         "camera": {"type": "perspective", "origin": [0.4, 2.6, 2.4], "target": [0, 0, 0]},
         "materials": {"m": {"kd": 0.6, "ka": 0.0, "ks": ks, "shininess": 6}},
         "objects": [{"name": "floor", "shape": {"type": "plane", "size": [5, 5]},
                      "material": "m"},
                     {"name": "ball", "shape": {"type": "sphere", "subdivisions": 2},
                      "smooth": True, "material": "m",
                      "transform": {"scale": 0.4, "translate": [0.6, 0.4, 0.3]}}],
         "lights": [{"type": "area", "center": [0, 1.0, 0], "u": list(light_u),
                     "v": [0, 0, 1.2], "radiance": 2.0, "samples": samples,
                     "sampling": sampling}],
         "render": {"shading": shading}}
    return scene_from_dict(d)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong", "fast_phong"])
def test_render_exact_against_grid_at_large_N(shading):
    """Every shading method: exact and grid at N = 4096 agree to the midpoint rule's error.
    On the floor the whole light is above the horizon and the grid's error is ~ C/N, a
    third of the step from N = 1024 to 4096, pixel by pixel; on the ball the horizon cuts
    the light, where the grid converges unevenly: there on average. And exact is not the
    grid at small N."""
    def img(sampling, n):
        result = renderlab.render(floor(sampling, n, shading))
        return result.image.astype(np.float64), result.object_id

    (exact, ids), (g4096, _), (g1024, _), (g16, _) = (
        img("exact", 16), img("grid", 4096), img("grid", 1024), img("grid", 16))
    err, step = np.abs(exact - g4096), np.abs(g1024 - g4096)
    on_floor, on_ball = ids == 0, ids == 1
    assert on_floor.sum() > 100 and on_ball.sum() > 20
    assert np.all(err[on_floor] <= 0.5 * step[on_floor] + 2 * tol.f32 * exact[on_floor])
    assert np.mean(err[on_ball]) < 0.5 * np.mean(step[on_ball])
    assert np.max(np.abs(exact - g16)) > 10 * np.max(err)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong", "fast_phong"])
def test_specular_term_stays_on_the_sub_lights(shading):
    """With ks != 0 exact adds the sub-lights' specular term: exact minus its matte image
    is the grid's highlight at the same N (to float32 rounding)."""
    def img(sampling, ks):
        return renderlab.render(floor(sampling, 64, shading, ks=ks)).image.astype(np.float64)

    highlight_exact = img("exact", 0.5) - img("exact", 0.0)
    highlight_grid = img("grid", 0.5) - img("grid", 0.0)
    assert np.max(highlight_grid) > 0.05
    np.testing.assert_allclose(highlight_exact, highlight_grid, atol=8 * tol.f32 * 4)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong", "fast_phong"])
def test_skipping_the_specular_only_sub_lights_changes_no_bit(shading, monkeypatch):
    """Where every ks is 0 the kernels drop the exact light's sub-lights; evaluating them
    (the skip switched off) adds exact zeros: the same image, bit for bit."""
    import renderlab.shading.illumination as illum

    scene = floor("exact", 64, shading)
    skipped = renderlab.render(scene).image
    monkeypatch.setattr(illum, "SKIP_ZERO_SPECULAR", False)
    evaluated = renderlab.render(scene).image
    np.testing.assert_array_equal(skipped, evaluated)
    assert np.max(skipped) > 0.5
