"""The references of an area light from an object (``from_object``): the textbook
integrator's shadow rays pass through the lamp, and the path-traced kinds make the lamp's
own area emitter the light (its emission: the light's radiance is the emission over pi in
the course's units, and lights carry pi into Mitsuba's)."""

import math

import numpy as np
import pytest

import renderlab
from renderlab.errors import RenderlabError
from renderlab.reference.convert import check_path_traced, textbook_setup
from renderlab.reference.render import render_job
from renderlab.scene.build import build_geometry
from tests.helpers import LAMP, LAMP_BOX as BOX, LAMP_CAMERA as LOW, LAMP_FLOOR as FLOOR
from tests.helpers import LAMP_H as H, LAMP_LIGHT as LIGHT, make_scene

EMISSION = [3.0 * math.pi, 2.5 * math.pi, 2.0 * math.pi]   # a light of radiance 3, 2.5, 2
MATERIALS = {"m": {"kd": [0.6, 0.5, 0.4], "ka": 0.0, "ks": 0.0},
             "glow": {"kd": 0.0, "ka": 0.0, "emission": EMISSION}}


def _scene(objects=(FLOOR, LAMP), lights=(LIGHT,), size=(24, 18), **extra):
    scene = make_scene(list(objects), MATERIALS, list(lights), LOW, *size, **extra)
    return scene, build_geometry(scene, scene.base_dir)


def test_the_textbook_tables_name_the_lamp_as_its_lights_source():
    hand = {"type": "area", "center": [0, 3, 0], "u": [1, 0, 0], "v": [0, 0, -1],
            "radiance": 1.0}
    scene, geo = _scene(lights=[hand, LIGHT])
    setup = textbook_setup(scene, geo)
    assert setup.area_source.tolist() == [-1, 1]
    np.testing.assert_array_equal(setup.area_center[1], [0.0, H, 0.0])
    np.testing.assert_array_equal(setup.area_radiance[1], np.divide(EMISSION, math.pi))


@pytest.mark.parametrize("kind", ["direct", "physical"])
def test_path_traced_kinds_accept_the_lamp_and_still_refuse_other_area_lights(kind):
    scene, _ = _scene()
    check_path_traced(scene, kind)
    hand = {"type": "area", "center": [0, 3, 0], "u": [1, 0, 0], "v": [0, 0, -1],
            "radiance": 1.0}
    scene, _ = _scene(lights=[LIGHT, hand])
    with pytest.raises(RenderlabError) as info:
        check_path_traced(scene, kind)
    assert str(info.value).startswith(f"lights[1]: reference.kind {kind} shows emissive")
    assert "\n" not in str(info.value)


def test_the_textbook_shadow_rays_pass_through_the_lamp_and_stop_at_a_box():
    scene, geo = _scene()
    lit, _ = render_job(scene, geo, kind="textbook", spp=4, aovs=False)
    scene_s, _ = _scene(render={"shadows": "ray"})
    ray, _ = render_job(scene_s, geo, kind="textbook", spp=4, aovs=False)
    assert lit["rgb"].max() > 0.1
    # the same samples (shadow rays draw no random numbers): the same pixels
    np.testing.assert_array_equal(ray["rgb"], lit["rgb"])
    scene_b, geo_b = _scene(objects=(FLOOR, LAMP, BOX), render={"shadows": "ray"})
    boxed, _ = render_job(scene_b, geo_b, kind="textbook", spp=4, aovs=False)
    open_b, _ = render_job(_scene(objects=(FLOOR, LAMP, BOX))[0], geo_b, kind="textbook",
                           spp=4, aovs=False)
    assert (boxed["rgb"] < 0.5 * open_b["rgb"]).any()
    assert (boxed["rgb"] <= open_b["rgb"] + 1e-6).all()


def test_direct_lights_the_floor_as_renderlab_does():
    """kind direct (Mitsuba's path tracer, depth 2): the lamp's area emitter of radiance
    ``emission`` lights the floor as renderlab's light of radiance emission / pi does."""
    scene, geo = _scene(size=(16, 12), reference={"kind": "direct", "spp": 64})
    ours = renderlab.render(scene)
    ref, _ = render_job(scene, geo, aovs=False)
    floor = (ours.object_id == 0) & (ours.alpha == 1.0) & (ref["alpha"] == 1.0)
    assert floor.sum() > 60
    a, b = ref["rgb"][floor].astype(np.float64), ours.image[floor].astype(np.float64)
    assert abs(a.sum() / b.sum() - 1.0) < 0.02       # 64 spp: the sum's noise ~0.3 %
    assert np.median(np.abs(a / b - 1.0)) < 0.05


def test_direct_sees_the_lamp_as_renderlab_draws_it():
    """Seen from below (the side its emitter faces), the lamp's pixels in the direct
    reference are its emission, as in renderlab's render."""
    up = {"origin": [0.2, 0.4, 1.5], "target": [0.0, H, 0.0], "fov": 50}
    scene = make_scene([FLOOR, LAMP], MATERIALS, [LIGHT], up, 32, 24,
                       reference={"kind": "direct", "spp": 4})
    geo = build_geometry(scene, scene.base_dir)
    ours = renderlab.render(scene)
    ref, _ = render_job(scene, geo, aovs=False)
    lamp = (ours.object_id == 1) & (ours.alpha == 1.0) & (ref["alpha"] == 1.0)
    assert lamp.sum() > 20
    np.testing.assert_allclose(ours.image[lamp], np.broadcast_to(EMISSION, (lamp.sum(), 3)),
                               rtol=1e-6)
    np.testing.assert_allclose(ref["rgb"][lamp], ours.image[lamp], rtol=1e-5)
