"""renderlab against its Mitsuba ground truth.

Uses the references committed under references/ (``make references`` renders them), so
these tests run without Mitsuba except the three-way closed-form check, which renders a
tiny pixel-centre reference in a worker process.
"""

from pathlib import Path

import numpy as np
import pytest

import renderlab
from renderlab.config.loader import scene_dir
from renderlab.metrics.visibility import silhouette_mask, visibility_metrics
from renderlab.reference import load_reference, reference_hash
from renderlab.scene.build import build_geometry
from tests.helpers import (PLANE_DIRECTIONAL, PLANE_ORTHO, PLANE_PERSP, lit_plane_closed_form,
                           lit_plane_points, lit_plane_scene, tol)

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


def _opaque(path):
    scene = renderlab.load_scene(path)
    return all(scene.materials[o.material].opacity == 1 for o in scene.objects)


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_committed_reference_is_current(path):
    scene = renderlab.load_scene(path)
    meta_path = ROOT / "references" / scene.name / "meta.json"
    assert meta_path.exists(), f"no committed reference for {path.name}: run make references"
    ref = load_reference(meta_path.parent)
    digest = reference_hash(scene, build_geometry(scene, scene_dir(scene)))
    assert ref.meta["hash"] == digest, f"{path.name}: committed reference is stale; make references"


@pytest.mark.parametrize("path", [p for p in CONFIGS if _opaque(p)], ids=lambda p: p.stem)
def test_depth_buffer_visibility_matches_reference(path):
    # the depth buffer's answer, whatever method the scene itself names
    scene = renderlab.load_scene(path, ["render.visibility=zbuffer", "render.samples=1"])
    result = renderlab.render(scene)
    ref = load_reference(ROOT / "references" / scene.name)
    vis = visibility_metrics(result.object_id, ref.object_id, result.depth, ref.depth,
                             return_masks=True)
    assert vis["mismatch_fraction"] <= 1e-3
    # every mismatch sits within one pixel of a silhouette (of either image)
    near_edge = silhouette_mask(ref.object_id) | silhouette_mask(result.object_id)
    assert not (vis["masks"]["mismatch"] & ~near_edge).any()
    assert vis["depth_rel_error_max"] < 1e-4


def _rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_phong_sphere_close_to_reference_and_beats_gouraud_and_flat():
    """Phong shading is what the textbook reference computes (Mitsuba interpolates the same
    vertex normals with the same barycentrics and lights each point), so away from
    silhouettes the only differences are (a) the reference's Monte Carlo noise and (b)
    pixel-centre evaluation vs the box-filtered pixel average, |I(c) - mean I| <=
    (|Ixx| + |Iyy|) / 24 per pixel, largest in the highlight. With 256 spp the noise RMS is
    ~2e-4 and (b) stays below ~1e-3, so 4 x noise + 2e-3 bounds the interior RMSE with
    margin while a wrong normal, light unit or specular form (errors of 1e-2 and more) fails.
    """
    path = ROOT / "configs/spheres-shading.yaml"
    ref = load_reference(ROOT / "references/spheres-shading")
    interior = ~silhouette_mask(ref.object_id)
    noise = float(np.sqrt(np.mean(ref.stderr[interior] ** 2)))
    errors = {}
    for method in ("flat", "gouraud", "phong"):
        ov = [f"objects[{i}].shading={method}" for i in range(3)]
        result = renderlab.render(renderlab.load_scene(path, ov))
        errors[method] = _rmse(result.image[interior], ref.rgb[interior])
    assert errors["phong"] < 4 * noise + 2e-3, errors
    assert errors["flat"] > errors["gouraud"] > errors["phong"], errors
    assert errors["gouraud"] > 2 * errors["phong"], errors


@pytest.mark.parametrize("camera", [PLANE_ORTHO, PLANE_PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("lights", [
    [{"type": "point", "position": [0.3, 2.0, 0.4], "intensity": 5.0}], [PLANE_DIRECTIONAL]],
    ids=["point", "directional"])
def test_diffuse_plane_three_way(camera, lights):
    """renderlab, the textbook reference and the closed form agree to 1e-4 relative."""
    from renderlab.reference.render import render_job

    scene = lit_plane_scene(camera, lights, size=(20, 14))
    scene = scene.model_copy(update={"materials": {"m": scene.materials["m"].model_copy(
        update={"ks": (0.0, 0.0, 0.0)})}})
    result = renderlab.render(scene)
    arrays, info = render_job(scene, result.geometry, spp=1, pixel_centres=True)
    p, v = lit_plane_points(result.camera)
    expect = lit_plane_closed_form(p, v, lights, "phong", ks=0.0)
    mine, theirs = result.image[..., 0], arrays["rgb"][..., 0]
    assert np.max(np.abs(mine - expect) / expect) < 1e-4
    assert np.max(np.abs(theirs - expect) / expect) < 1e-4, info.get("variant")


@pytest.mark.parametrize("samples", [4, 16])
def test_abuffer_edge_coverage_against_box_filtered_reference(samples):
    """The reference's alpha is the box-filtered covered area (256 stratified spp, error
    ~5e-3). The A-buffer's alpha is the fraction of its S stratified samples covered: on a
    straight edge through an nx x ny sample grid a pixel is off by at most (nx+ny-1)/(2S)
    (each cut cell by at most half a cell), and on average by far less than 1/S."""
    scene = renderlab.load_scene(ROOT / "configs/spheres-shading.yaml",
                                 ["render.visibility=abuffer", f"render.samples={samples}"])
    result = renderlab.render(scene)
    ref = load_reference(ROOT / "references/spheres-shading")
    edge = (ref.alpha > 0.0) & (ref.alpha < 1.0)
    assert edge.sum() > 200
    err = np.abs(result.alpha - ref.alpha)
    nx, ny = {4: (2, 2), 16: (4, 4)}[samples]
    assert err[edge].max() <= (nx + ny - 1) / (2 * samples) + 0.01
    assert err[edge].mean() <= 1.0 / samples
    assert err[~edge].max() <= tol.f32  # fully inside or outside: exact
