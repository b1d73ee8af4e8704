"""The illumination model at a point: both evaluators against the closed form."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from renderlab.shading.illumination import (
    BLOCK, illuminate, illuminate_points, illuminate_two_sided, integer_shininess,
    light_block, pack_lights, pack_materials, power, specular_code)
from tests.helpers import examples_in_suite, tol


def scalar(P, N, V, mats, lts, specular="phong", m=0, two_sided=False):
    """The scalar device function, called from Python."""
    ambient, points, dirs, polys = pack_lights(lts)
    fn = illuminate_two_sided if two_sided else illuminate
    return np.array(fn(*map(float, P), *map(float, N), *map(float, V), m,
                       pack_materials(mats), ambient, points, dirs, polys,
                       specular_code(specular)))


def block(P, N, V, mats, lts, specular="phong", m=0):
    """The block evaluator on a block of one point, combined with the material by hand."""
    pm = pack_materials(mats)
    ambient, points, dirs, polys = pack_lights(lts)
    cols = [np.array([float(x)]) for x in (*P, *N, *V)]
    acc = [np.full(1, np.nan) for _ in range(6)]  # overwrite mode ignores old contents
    light_block(1, *cols, np.array([pm[m, 9]]), points, dirs, polys, specular_code(specular),
                integer_shininess(pm), *acc, True)
    d = np.array([a[0] for a in acc[:3]])
    s = np.array([a[0] for a in acc[3:]])
    return lts.ambient * pm[m, 0:3] + pm[m, 3:6] * d + pm[m, 6:9] * s


EVALUATORS = [scalar, block, lambda *a, **k: illuminate_points(
    [a[0]], [a[1]], [a[2]], k.get("m", 0), a[3], a[4], k.get("specular", "phong"))[0]]
IDS = ["scalar", "block", "illuminate_points"]


@pytest.mark.parametrize("ev", EVALUATORS, ids=IDS)
def test_light_straight_above_is_ambient_plus_kd_plus_ks_over_d2(kit, ev):
    # N = L = V = R = +y: N.L = R.V = 1, fatt = 1/h^2
    mats = kit.materials()
    h = 2.5
    lts = kit.lights(points=[((0, h, 0), (2.0, 3.0, 4.0))])
    got = ev((0, 0, 0), (0, 1, 0), (0, 1, 0), mats, lts)
    want = lts.ambient * mats.ka[0] + np.array([2.0, 3.0, 4.0]) / h**2 * (mats.kd[0] + mats.ks[0])
    np.testing.assert_allclose(got, want, rtol=tol.f64)


@pytest.mark.parametrize("ev", EVALUATORS, ids=IDS)
def test_general_attenuation(kit, ev):
    # d = 2: fatt = 1 / (1 + 0.5*2 + 0.25*4) = 1/3
    mats = kit.materials()
    lts = kit.lights(points=[((0, 2, 0), (1.0, 1.0, 1.0), (1.0, 0.5, 0.25))])
    got = ev((0, 0, 0), (0, 1, 0), (0, 1, 0), mats, lts)
    want = lts.ambient * mats.ka[0] + (mats.kd[0] + mats.ks[0]) / 3.0
    np.testing.assert_allclose(got, want, rtol=tol.f64)


@pytest.mark.parametrize("ev", EVALUATORS, ids=IDS)
@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_light_behind_the_surface_adds_nothing(kit, ev, specular):
    for n in (0.0, 1.0, 16.0):
        mats = kit.materials(ks=(5.0, 5.0, 5.0), shininess=n)
        lts = kit.lights(points=[((0.3, -1.0, 0.0), (9.0, 9.0, 9.0))],
                         dirs=[((0.0, 1.0, 0.2), (9.0, 9.0, 9.0))])  # travels upwards
        got = ev((0, 0, 0), (0, 1, 0), (0, 1, 0), mats, lts, specular=specular)
        np.testing.assert_allclose(got, lts.ambient * mats.ka[0], rtol=tol.f64_short)


@pytest.mark.parametrize("ev", EVALUATORS, ids=IDS)
def test_shininess_zero_gives_spec_one_wherever_lit(kit, ev):
    # grazing light from +x, reflected towards -x, viewer at +x: R.V < 0 < N.L: spec = 1
    mats = kit.materials(shininess=0.0)
    L = np.array([1.0, 0.2, 0.0]) / math.hypot(1.0, 0.2)
    V = np.array([1.0, 0.1, 0.0]) / math.hypot(1.0, 0.1)
    lts = kit.lights(dirs=[(-L, (1.0, 1.0, 1.0))])
    R = 2 * L[1] * np.array([0, 1, 0]) - L
    assert R @ V < 0
    got = ev((0, 0, 0), (0, 1, 0), V, mats, lts)
    want = lts.ambient * mats.ka[0] + mats.kd[0] * L[1] + mats.ks[0] * 1.0
    np.testing.assert_allclose(got, want, rtol=tol.f64)


@pytest.mark.parametrize("ev", EVALUATORS, ids=IDS)
def test_one_sided_emitter_cosine(kit, ev):
    # emitter at (0, 2, 0); the surface point (1, 0, 0) is at 45 degrees below its normal
    mats = kit.materials(ks=(0, 0, 0))
    P = np.array([1.0, 0.0, 0.0])
    pos = np.array([0.0, 2.0, 0.0])
    for ne, cos in [((0, -1, 0), 2 / math.sqrt(5)), ((0, 1, 0), 0.0),
                    ((-1, 0, 0), 0.0), ((1, 0, 0), 1 / math.sqrt(5))]:
        lts = kit.lights(points=[(pos, (1, 1, 1), (0, 0, 1), ne)])
        got = ev(P, (0, 1, 0), (0, 1, 0), mats, lts)
        d2 = 5.0
        ndl = 2 / math.sqrt(5)
        want = lts.ambient * mats.ka[0] + cos * mats.kd[0] * ndl / d2
        np.testing.assert_allclose(got, want, rtol=tol.f64)


@pytest.mark.parametrize("ev", EVALUATORS, ids=IDS)
def test_light_at_the_point_contributes_nothing(kit, ev):
    mats = kit.materials()
    lts = kit.lights(points=[((0.5, 0.0, 0.5), (1, 1, 1), (1, 0, 0))])
    got = ev((0.5, 0.0, 0.5), (0, 1, 0), (0, 1, 0), mats, lts)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, lts.ambient * mats.ka[0], rtol=tol.f64_short)


def test_two_sided_flips_the_normal_towards_the_viewer(kit):
    mats = kit.materials()
    lts = kit.lights(points=[((0.2, 1.5, 0.1), (1, 1, 1))])
    V = np.array([0.1, 1.0, 0.0]) / math.hypot(0.1, 1.0)
    up = scalar((0, 0, 0), (0, 1, 0), V, mats, lts)
    flipped = scalar((0, 0, 0), (0, -1, 0), V, mats, lts, two_sided=True)
    unflipped = scalar((0, 0, 0), (0, -1, 0), V, mats, lts)
    np.testing.assert_allclose(flipped, up, rtol=tol.f64_short)
    np.testing.assert_allclose(unflipped, lts.ambient * mats.ka[0], rtol=tol.f64_short)
    assert np.all(up > unflipped + 0.01)


def test_power():
    x = np.linspace(0.01, 1.0, 50)
    for n in (1.0, 2.0, 7.0, 32.0, 100.0, 2047.0, 0.5, 13.7, 3000.0):
        got = np.array([power(float(v), n) for v in x])
        np.testing.assert_allclose(got, x ** n, rtol=tol.f64, atol=tol.tiny)
    assert power(0.0, 0.0) == 1.0
    assert power(-0.5, 0.0) == 1.0
    assert power(0.0, 3.0) == 0.0
    assert power(-0.5, 3.0) == 0.0


def test_unknown_specular_model():
    with pytest.raises(ValueError, match="specular"):
        specular_code("cook-torrance")


unit = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: np.linalg.norm(v) > 0.2)
coord = st.floats(-3, 3)


@settings(max_examples=examples_in_suite(150), deadline=None)
@given(P=st.tuples(coord, coord, coord), N=unit, V=unit,
       pts=st.lists(st.tuples(st.tuples(coord, coord, coord),
                              st.tuples(*[st.floats(0, 5)] * 3),
                              st.sampled_from([(0, 0, 1), (1, 0.5, 0.25), (1, 0, 0),
                                               (0, 2, 0)]),
                              st.sampled_from([(0, 0, 0), (0, -1, 0), (0.6, -0.8, 0)])),
                    max_size=3),
       drs=st.lists(st.tuples(unit, st.tuples(*[st.floats(0, 5)] * 3)), max_size=2),
       n=st.sampled_from([0.0, 1.0, 5.0, 32.0, 0.5, 7.3]),
       specular=st.sampled_from(["phong", "blinn"]))
def test_random_points_match_closed_form(kit, P, N, V, pts, drs, n, specular):
    N = np.asarray(N) / np.linalg.norm(N)
    V = np.asarray(V) / np.linalg.norm(V)
    P = np.asarray(P, float)
    for pos, *_ in pts:
        Lv = np.asarray(pos) - P
        assume(np.linalg.norm(Lv) > 0.1)
        L = Lv / np.linalg.norm(Lv)
        assume(abs(N @ L) > 1e-6)  # the step of the specular term at N.L = 0
        assume(np.linalg.norm(L + V) > 1e-3)
    for d, _ in drs:
        L = -np.asarray(d) / np.linalg.norm(d)
        assume(abs(N @ L) > 1e-6)
        assume(np.linalg.norm(L + V) > 1e-3)
    mats = kit.materials(ka=(0.1, 0.2, 0.3), kd=(0.7, 0.5, 0.3), ks=(0.4, 0.6, 0.8),
                         shininess=n)
    lts = kit.lights(ambient=(0.3, 0.2, 0.1), points=pts,
                     dirs=[(np.asarray(d) / np.linalg.norm(d), i) for d, i in drs])
    want = kit.closed_form(P[None], N[None], V[None], mats, lts, blinn=specular == "blinn")[0]
    for ev in EVALUATORS:
        got = ev(P, N, V, mats, lts, specular=specular)
        np.testing.assert_allclose(got, want, rtol=tol.f64_loose, atol=tol.f64)


def test_many_points_several_blocks_mixed_materials(kit):
    rng = np.random.default_rng(7)
    n = 3 * BLOCK + 17
    P = rng.uniform(-1, 1, (n, 3))
    N = rng.normal(size=(n, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    V = rng.normal(size=(n, 3))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    m = rng.integers(0, 3, n)
    for shin in ([8.0, 20.0, 0.0], [8.0, 2.5, 0.0]):  # integer path, pow path
        mats = kit.materials(ka=[(0.1, 0.1, 0.1), (0.2, 0.1, 0.0), (0.0, 0.0, 0.3)],
                             kd=[(0.5, 0.5, 0.5), (0.9, 0.1, 0.1), (0.2, 0.8, 0.2)],
                             ks=[(0.3, 0.3, 0.3), (0.5, 0.5, 0.0), (0.1, 0.1, 0.9)],
                             shininess=shin)
        lts = kit.lights(points=[((0.5, 2.0, 0.3), (3, 2, 1), (1, 0.5, 0.25))],
                         dirs=[((0.2, -1.0, 0.1), (0.5, 0.7, 0.9))])
        got = illuminate_points(P, N, V, m, mats, lts, "phong")
        want = np.stack([kit.closed_form(P[i:i + 1], N[i:i + 1], V[i:i + 1], mats, lts,
                                         m=int(m[i]))[0] for i in range(n)])
        np.testing.assert_allclose(got, want, rtol=tol.f64_loose, atol=tol.f64)


def test_light_block_accumulates_unless_overwriting(kit):
    _, points, dirs, polys = pack_lights(kit.lights(points=[((0, 2, 0), (1.0, 2.0, 3.0))]))
    cols = [np.array([x, x]) for x in (0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0)]
    acc = [np.array([10.0, 20.0]) for _ in range(6)]
    light_block(2, *cols, np.array([16.0, 16.0]), points, dirs, polys, 0, True, *acc, False)
    np.testing.assert_allclose([a[0] for a in acc], np.array([10.25, 10.5, 10.75] * 2))
    np.testing.assert_allclose([a[1] for a in acc], np.array([20.25, 20.5, 20.75] * 2))
    _, no_points, no_dirs, no_polys = pack_lights(kit.lights())
    light_block(2, *cols, np.array([16.0, 16.0]), no_points, no_dirs, no_polys, 0, True,
                *acc, True)
    assert all(np.all(a == 0.0) for a in acc)
