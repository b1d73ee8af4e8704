"""Depth cueing: f(d) = max + (min - max) clamp((d - near)/(far - near), 0, 1), colour
f c + (1 - f) background; renderlab's stage and the textbook reference's blend against the
closed form, the plan's step, the reference hash, bad input."""

import numpy as np
import pytest

import renderlab
from renderlab.color.depth_cue import apply_depth_cue, depth_cue_factor
from renderlab.config.loader import scene_from_dict
from renderlab.errors import SceneError
from renderlab.reference.cache import _hash_inputs, reference_hash

CUE = {"near": 4.0, "far": 12.0, "min": 0.2, "max": 0.9}
#: Depths of the five quads: in front of near, at near, halfway, at far, beyond far.
DEPTHS = (2.0, 4.0, 8.0, 12.0, 16.0)
#: ... and their intensity factors, from the definition.
FACTORS = (0.9, 0.9, 0.55, 0.2, 0.2)
KD = np.array([0.8, 0.4, 0.2])
BG = np.array([0.3, 0.5, 0.7])
IA, IL = 0.2, 0.7
EYE_Z = 10.0


def quads_scene(cue=CUE, **render):
    """Five quads facing an orthographic camera at z = 10 (looking down -z), at the view
    depths ``DEPTHS``, lit head-on: each shows c = Ia Ka + Kd IL = 0.9 Kd exactly."""
    objects = []
    for k, d in enumerate(DEPTHS):
        cx, z = -4.0 + 2.0 * k, EYE_Z - d
        objects.append({"name": f"q{k}", "material": "m", "shape": {
            "type": "polygons", "faces": [[0, 1, 2, 3]],
            "vertices": [[cx - 0.8, -0.8, z], [cx + 0.8, -0.8, z], [cx + 0.8, 0.8, z],
                         [cx - 0.8, 0.8, z]]}})
    r = {"shading": "phong", **render}
    if cue is not None:
        r["depth_cue"] = cue
    return scene_from_dict({
        "name": "cue-quads",
        "image": {"width": 50, "height": 10, "background": BG.tolist()},
        "camera": {"type": "orthographic", "origin": [0, 0, EYE_Z], "target": [0, 0, 0],
                   "height": 2.0},
        "materials": {"m": {"kd": KD.tolist()}},
        "objects": objects,
        "lights": [{"type": "ambient", "intensity": IA},
                   {"type": "directional", "direction": [0, 0, -1], "intensity": IL}],
        "render": r})


#: The pixel at the middle of each quad (pixel side 0.2; quad k spans x = -4.8 + 2k ... ).
PIXELS = [(5, int(round((-4.0 + 2.0 * k + 5.0) / 0.2))) for k in range(5)]


def expected(k):
    f = FACTORS[k]
    return f * (IA + IL) * KD + (1 - f) * BG


# --------------------------------------------------------------------------- the function
def test_factor_at_near_far_beyond_and_halfway():
    d = np.array([4.0, 12.0, -3.0, 1.0, 13.0, 1e6, 8.0, 6.0])
    want = [0.9, 0.2, 0.9, 0.9, 0.2, 0.2, 0.55, 0.9 - 0.7 * 0.25]
    np.testing.assert_allclose(depth_cue_factor(d, CUE), want, rtol=0, atol=1e-15)


def test_blend_toward_background_and_background_unchanged():
    c = np.array([[[0.8, 0.1, 0.4], [0.0, 0.0, 0.0]]])
    depth = np.array([[8.0, np.inf]])
    out = apply_depth_cue(np.concatenate([c[:, :1], BG[None, None]], 1), depth, BG, CUE)
    np.testing.assert_allclose(out[0, 0], 0.55 * c[0, 0] + 0.45 * BG, rtol=1e-6)
    np.testing.assert_allclose(out[0, 1], BG, rtol=1e-7)  # nothing there: stays background


def test_partially_covered_pixel_cues_only_its_surface_part():
    a, c, f = 0.25, np.array([0.9, 0.6, 0.1]), 0.2  # depth 12: factor min
    pixel = a * c + (1 - a) * BG
    out = apply_depth_cue(pixel[None, None], np.array([[12.0]]), BG, CUE)[0, 0]
    np.testing.assert_allclose(out, a * (f * c + (1 - f) * BG) + (1 - a) * BG, rtol=1e-6)


# --------------------------------------------------------------------------- the stage
def test_render_matches_closed_form_and_plan_says_so():
    result = renderlab.render(quads_scene())
    for k, (i, j) in enumerate(PIXELS):
        assert result.depth[i, j] == pytest.approx(DEPTHS[k], rel=1e-6)
        np.testing.assert_allclose(result.image[i, j], expected(k), rtol=1e-5)
    assert np.allclose(result.image[0, 0], BG) and result.alpha[0, 0] == 0
    step = {s.stage: s for s in result.plan.steps}["depth_cue"]
    assert step.ran and step.why.startswith("near 4 -> far 12: intensity factor 0.9 -> 0.2")
    assert "depth_cue" in result.timings


def test_unset_means_skipped():
    result = renderlab.render(quads_scene(cue=None))
    step = {s.stage: s for s in result.plan.steps}["depth_cue"]
    assert not step.ran and step.why == "render.depth_cue not set"
    assert "depth_cue" not in result.timings
    for i, j in PIXELS:  # uncued: every quad shows its own colour
        np.testing.assert_allclose(result.image[i, j], (IA + IL) * KD, rtol=1e-5)


def test_with_several_samples_edges_blend_only_the_covered_part():
    plain = renderlab.render(quads_scene(cue=None, samples=4))
    cued = renderlab.render(quads_scene(samples=4))
    f = depth_cue_factor(plain.depth, CUE)[..., None]
    np.testing.assert_allclose(cued.image, BG + f * (plain.image - BG), rtol=1e-5, atol=1e-6)


# --------------------------------------------------------------------------- the reference
def test_reference_applies_the_same_blend_to_its_own_depth():
    from renderlab.reference.render import render_job

    scene = quads_scene()
    result = renderlab.render(scene)
    arrays, _ = render_job(scene, result.geometry, pixel_centres=True)
    for k, (i, j) in enumerate(PIXELS):
        assert arrays["depth"][i, j] == pytest.approx(DEPTHS[k], rel=1e-5)
        np.testing.assert_allclose(arrays["rgb"][i, j], expected(k), rtol=1e-5)
    np.testing.assert_allclose(arrays["rgb"], result.image, rtol=1e-5, atol=1e-6)


def test_reference_hash_has_depth_cue_only_when_set():
    geometry = renderlab.render(quads_scene(cue=None)).geometry
    unset, cued = quads_scene(cue=None), quads_scene()
    assert "depth_cue" not in _hash_inputs(unset)
    assert _hash_inputs(cued)["depth_cue"] == CUE
    assert reference_hash(unset, geometry) != reference_hash(cued, geometry)
    other = quads_scene(cue=dict(CUE, far=13.0))
    assert reference_hash(other, geometry) != reference_hash(cued, geometry)


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("near,far", [(5, 5), (6, 2)])
def test_near_not_before_far_is_one_located_line(tmp_path, near, far):
    text = ("image: {width: 8, height: 8}\n"
            "camera: {origin: [0, 0, 5], target: [0, 0, 0]}\n"
            "materials: {m: {kd: 0.5}}\n"
            "objects:\n  - {shape: {type: sphere}, material: m}\n"
            f"render:\n  depth_cue: {{near: {near}, far: {far}}}\n")
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        renderlab.load_scene(path)
    assert len(info.value.problems) == 1
    col = text.splitlines()[6].index("far") + 1
    assert info.value.problems[0] == (
        f"{path}:7:{col}: render.depth_cue.far: depth_cue far ({float(far)}) must be greater "
        f"than near ({float(near)})")
