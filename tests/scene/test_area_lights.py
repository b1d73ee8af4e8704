"""Distributed (area) light sources: the course's N cosine sub-lights against closed forms
and against the textbook reference, which integrates the rectangle itself.

The closed form used below. A Lambertian rectangle of radiance L lights a point x of a
diffuse surface with irradiance (course units, no pi)

    E(x) = integral over the rectangle of L cos(theta_light) cos(theta) / d^2 dA.

For x directly below the centre of a rectangle of half-sides a, b parallel to the
receiving plane at height h, cos(theta_light) = cos(theta) = h / d, d^2 = s^2 + t^2 + h^2,
so E = L * 4 * Q(a, b) with one quadrant

    Q(a, b) = integral_0^a integral_0^b h^2 / (s^2 + t^2 + h^2)^2 dt ds
            = 1/2 [ A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2)) ],

A = a/h, B = b/h. (The inner integral over t is
h^2 [t / (2 c^2 (t^2 + c^2)) + atan(t/c) / (2 c^3)]_0^b with c^2 = s^2 + h^2; the outer
one then gives the bracket: it is pi times the classic differential-area-to-parallel-
rectangle form factor.) ``test_closed_form_matches_numerical_integration`` checks it
against scipy's dblquad. A diffuse surface shows kd * E; renderlab's sub-light grid is the
midpoint rule for this integral.

A light of side s << h tends to a point light of intensity L * A with a cosine falloff:
kd * L A cos(theta_light) cos(theta) / d^2, off by O((s/h)^2).
"""

import math

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_from_dict
from renderlab.errors import SceneError
from renderlab.plan import make_plan
from renderlab.scene.lights import area_grid, area_sub_lights, light_table

KD = 0.6


def rectangle_irradiance(L, a, b, h):
    """E directly below the centre of a 2a x 2b rectangle at height h (module docstring)."""
    A, B = a / h, b / h
    q = 0.5 * (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
               + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B)))
    return 4.0 * L * q


def floor_scene(light, size=33, view=1.65, floor=6.0, **extra):
    """A diffuse floor (y = 0) seen straight down by an orthographic camera whose middle
    pixel centre (size odd) is the origin; pixel side view / size."""
    d = {"name": "area-floor", "image": {"width": size, "height": size},
         "camera": {"type": "orthographic", "origin": [0, 5, 0], "target": [0, 0, 0],
                    "up": [0, 0, -1], "height": view},
         "materials": {"m": {"kd": KD, "ka": 0.0}},
         "objects": [{"name": "floor", "shape": {"type": "plane", "size": [floor, floor]},
                      "material": "m"}],
         "lights": [light], "render": {"shading": "phong"}}
    d.update(extra)
    return scene_from_dict(d)


def square_light(side, h, L=2.0, samples=16, up=False, sampling="grid"):
    """The grid unless told: most tests here are about the sub-lights."""
    u, v = [side, 0, 0], [0, 0, side]
    if up:
        u, v = v, u
    return {"type": "area", "center": [0, h, 0], "u": u, "v": v, "radiance": L,
            "samples": samples, "sampling": sampling}


def with_samples(scene, n):
    lights = [l.model_copy(update={"samples": n}) if l.type == "area" else l
              for l in scene.lights]
    return scene.model_copy(update={"lights": lights})


def floor_points(camera):
    """World points of the pixel centres on the floor (orthographic, looking down -y)."""
    j, i = np.meshgrid(np.arange(camera.width) + 0.5, np.arange(camera.height) + 0.5)
    x = (j / camera.width * 2 - 1) * camera.half_width
    z = (i / camera.height * 2 - 1) * camera.half_height  # up = -z: row 0 at z < 0
    return np.stack([x, np.zeros_like(x), z], -1)


# --------------------------------------------------------------------------- the grid
def test_closed_form_matches_numerical_integration():
    from scipy import integrate

    for a, b, h in [(0.8, 0.8, 0.8), (1.5, 0.06, 2.2), (0.3, 1.1, 0.5)]:
        num, _ = integrate.dblquad(lambda t, s: h * h / (s * s + t * t + h * h) ** 2,
                                   -a, a, -b, b, epsabs=1e-13, epsrel=1e-12)
        assert rectangle_irradiance(1.0, a, b, h) == pytest.approx(num, rel=1e-9)


@pytest.mark.parametrize("u,v,n,grid", [
    ([1, 0, 0], [0, 0, 1], 16, (4, 4)), ([1, 0, 0], [0, 0, 1], 64, (8, 8)),
    ([3, 0, 0], [0, 0, 0.12], 64, (32, 2)), ([0.12, 0, 0], [0, 0, 3], 64, (2, 32)),
    ([4, 0, 0], [0, 0, 0.05], 64, (64, 1)),
    ([2, 0, 0], [0, 0, 1], 8, (4, 2)), ([1, 0, 0], [0, 0, 1], 7, (7, 1)),
    ([1, 0, 0], [0, 0, 1], 1, (1, 1)),
])
def test_grid_has_n_cells_closest_to_square(u, v, n, grid):
    assert area_grid(u, v, n) == grid


def test_sub_lights_carry_L_A_over_N_and_face_u_cross_v():
    pos, inten, normal = area_sub_lights([0.5, 2, -1], [2, 0, 0], [0, 0, 1], [3, 2, 1], 8)
    assert pos.shape == (8, 3)
    np.testing.assert_allclose(inten.sum(0), np.array([3, 2, 1]) * 2.0)  # L * A in total
    np.testing.assert_allclose(normal, np.tile([0, -1, 0], (8, 1)))     # [2,0,0] x [0,0,1]
    np.testing.assert_allclose(pos.mean(0), [0.5, 2, -1], atol=1e-15)   # cell centres
    assert np.ptp(pos[:, 0]) == pytest.approx(2 * (1 - 1 / 4))          # 4 x 2 cells
    assert np.ptp(pos[:, 2]) == pytest.approx(1 - 1 / 2)
    scene = floor_scene(square_light(1.0, 2.0, samples=16))
    table = light_table(scene.lights)
    assert table.n_point == 16
    np.testing.assert_allclose(table.point_attenuation, np.tile([0, 0, 1], (16, 1)))


# --------------------------------------------------------------------------- closed forms
def test_small_light_far_away_is_a_point_light_of_intensity_L_A():
    side, h, L = 0.05, 5.0, 40.0
    scene = floor_scene(square_light(side, h, L=L, samples=16), size=17, view=8.0,
                        floor=10.0)
    result = renderlab.render(scene)
    p = floor_points(result.camera)
    lv = np.array([0, h, 0]) - p
    d2 = np.sum(lv * lv, -1)
    cos = h / np.sqrt(d2)  # cos(theta) at the floor = cos(theta_light) at the light
    want = KD * L * side * side * cos * cos / d2
    got = result.image[..., 0]
    assert np.max(np.abs(got - want) / want) < 1e-3  # O((side/h)^2) = 1e-4, float32
    # and the cosine falloff matters: an isotropic point light of L*A is far brighter
    iso = KD * L * side * side * cos / d2
    assert np.max(np.abs(got - iso) / iso) > 0.3


def test_under_the_centre_of_a_square_light_exact_form_factor_at_N_256():
    side, h, L = 1.6, 0.8, 2.0
    exact = KD * rectangle_irradiance(L, side / 2, side / 2, h)
    centre = {}
    for n in (1, 256):
        result = renderlab.render(floor_scene(square_light(side, h, L=L, samples=n)))
        centre[n] = float(result.image[16, 16, 0])
    assert abs(centre[256] - exact) / exact < 0.01, (centre, exact)
    assert abs(centre[1] - exact) / exact > 0.5  # one point source of L*A: 2.3 x too bright


@pytest.mark.parametrize("sampling", ["grid", "exact"])
def test_light_is_one_sided(sampling):
    down = renderlab.render(floor_scene(square_light(1.0, 1.0, sampling=sampling)))
    up = renderlab.render(floor_scene(square_light(1.0, 1.0, up=True, sampling=sampling)))
    assert down.image[16, 16, 0] > 0.1
    assert np.all(up.image == 0)  # u x v points up: the floor below gets nothing


def test_plan_runs_direct_light_for_an_area_light_alone():
    steps = {s.stage: s for s in make_plan(floor_scene(square_light(1.0, 1.0))).steps}
    assert "direct" not in steps  # a skipped step would be listed with ran False


# --------------------------------------------------------------------------- the reference
@pytest.fixture(scope="module")
def reference_floor():
    """The textbook reference of a floor under a square light (16 batches x 256 stratified
    spp: the rectangle integrated by Monte Carlo, standard error per pixel)."""
    from renderlab.reference.render import render_job

    scene = floor_scene(square_light(1.6, 0.8, L=2.0), reference={"spp": 4096})
    geometry = renderlab.render(scene).geometry
    arrays, info = render_job(scene, geometry, aovs=False)
    return scene, arrays, info


def test_reference_integrates_the_rectangle(reference_floor):
    scene, arrays, _ = reference_floor
    exact = KD * rectangle_irradiance(2.0, 0.8, 0.8, 0.8)
    got, se = float(arrays["rgb"][16, 16, 0]), float(arrays["stderr"][16, 16, 0])
    # the pixel's footprint (side 0.05) averages E, which peaks here: -(0.05^2/6) E''/2,
    # about 1e-3 relative
    assert abs(got - exact) <= 4 * se + 2e-3 * exact, (got, exact, se)


@pytest.mark.parametrize("up", [False, True], ids=["facing-down", "facing-up"])
def test_physical_emitter_orientation_and_units(up):
    """kind: physical: the converter's Mitsuba rectangle with an area emitter of radiance
    pi L (Mitsuba's diffuse BSDF divides by pi) gives the same closed form, and emits only
    toward u x v."""
    from renderlab.reference.render import render_job

    scene = floor_scene(square_light(1.6, 0.8, L=2.0, up=up),
                        reference={"kind": "physical", "spp": 1024})
    arrays, _ = render_job(scene, renderlab.render(scene).geometry, aovs=False)
    if up:
        assert np.all(arrays["rgb"] == 0)
        return
    exact = KD * rectangle_irradiance(2.0, 0.8, 0.8, 0.8)
    got, se = float(arrays["rgb"][16, 16, 0]), float(arrays["stderr"][16, 16, 0])
    assert 0 < se < 0.01 * exact
    assert abs(got - exact) <= 4 * se + 2e-3 * exact, (got, exact, se)


def test_N_64_within_its_discretization_error_of_the_reference(reference_floor):
    """err(N) = mean |renderlab_N - reference| / reference over the image; disc(N) = mean
    |renderlab_N - renderlab_4096| / renderlab_4096, renderlab's own discretization error
    (the midpoint rule's error falls as 1/N, so N = 4096 stands for the integral). The
    reference's noise (its standard error, as a mean relative error) is the floor."""
    scene, arrays, _ = reference_floor
    ref = arrays["rgb"][..., 0].astype(np.float64)
    noise = float(np.mean(np.sqrt(2 / np.pi) * arrays["stderr"][..., 0] / ref))
    limit = renderlab.render(with_samples(scene, 4096)).image[..., 0].astype(np.float64)
    err, disc = {}, {}
    for n in (4, 16, 64):
        img = renderlab.render(with_samples(scene, n)).image[..., 0]
        err[n] = float(np.mean(np.abs(img - ref) / ref))
        disc[n] = float(np.mean(np.abs(img - limit) / limit))
    assert disc[4] > disc[16] > disc[64]
    assert err[64] <= disc[64] + 3 * noise, (err, disc, noise)
    assert err[4] > 5 * noise and err[4] == pytest.approx(disc[4], rel=0.2)  # a visible curve
    # the reference notes measured 2.0e-3 at N = 64 on their scene; this light is closer
    # (half-side / height = 1), so the bound here is the error measured for this scene
    assert float(np.mean(np.abs(limit - ref) / ref)) <= 3 * noise + 1e-4


def test_exact_sampling_within_the_reference_noise(reference_floor):
    """sampling: exact has no discretization error: its mean relative error against the
    reference is the reference's noise, below the grid's at N = 64."""
    scene, arrays, _ = reference_floor
    ref = arrays["rgb"][..., 0].astype(np.float64)
    noise = float(np.mean(np.sqrt(2 / np.pi) * arrays["stderr"][..., 0] / ref))
    lights = [l.model_copy(update={"sampling": "exact"}) if l.type == "area" else l
              for l in scene.lights]
    exact = renderlab.render(scene.model_copy(update={"lights": lights})).image[..., 0]
    grid = renderlab.render(with_samples(scene, 64)).image[..., 0]
    err = float(np.mean(np.abs(exact - ref) / ref))
    assert err <= 1.5 * noise + 1e-4, (err, noise)
    assert err < float(np.mean(np.abs(grid - ref) / ref))


# --------------------------------------------------------------------------- bad input
def _one_problem(tmp_path, text):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        renderlab.load_scene(path)
    assert len(info.value.problems) == 1, info.value.problems
    line = info.value.problems[0]
    assert "\n" not in line
    return line.replace(str(path), "FILE")


BASE = """\
image: {width: 8, height: 8}
camera: {origin: [0, 3, 3], target: [0, 0, 0]}
materials: {m: {kd: 0.5}}
objects:
  - {shape: {type: plane}, material: m}
lights:
"""


def test_zero_area_light_is_one_located_line(tmp_path):
    text = BASE + "  - {type: area, center: [0, 2, 0], u: [1, 0, 0], v: [-2, 0, 0], radiance: 1}\n"
    line = _one_problem(tmp_path, text)
    col = text.splitlines()[6].index("v:") + 1
    assert line.startswith(f"FILE:7:{col}: lights[0].v: the area light has zero area: "
                           f"u [1.0, 0.0, 0.0] and v [-2.0, 0.0, 0.0] are parallel"), line


def test_zero_samples_is_one_located_line(tmp_path):
    text = BASE + ("  - {type: area, center: [0, 2, 0], u: [1, 0, 0], v: [0, 0, 1], "
                   "radiance: 1, samples: 0}\n")
    line = _one_problem(tmp_path, text)
    col = text.splitlines()[6].index("samples") + 1
    assert line == f"FILE:7:{col}: lights[0].samples: expected an integer >= 1, found 0"


def test_reference_hash_ignores_the_number_of_sub_lights():
    """The reference integrates the rectangle: N is renderlab's discretization only."""
    from renderlab.reference.cache import reference_hash

    a = floor_scene(square_light(1.0, 1.0, samples=16))
    geometry = renderlab.render(a).geometry
    assert reference_hash(with_samples(a, 64), geometry) == reference_hash(a, geometry)
    bigger = floor_scene(square_light(1.2, 1.0, samples=16))
    assert reference_hash(bigger, geometry) != reference_hash(a, geometry)
