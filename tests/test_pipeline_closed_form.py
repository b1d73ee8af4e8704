"""Closed-form pixel values at pixel centres through the whole pipeline.

A plane under a point light (ambient + diffuse + specular, orthographic and perspective
cameras, two attenuation forms) and under a directional light; relative error < 1e-5.
"""

import numpy as np
import pytest

import renderlab
from tests.helpers import (PLANE_DIRECTIONAL, PLANE_ORTHO, PLANE_PERSP, lit_plane_closed_form,
                           lit_plane_points, lit_plane_scene, tol)

POINT = {"type": "point", "position": [0.3, 2.0, 0.4], "intensity": 5.0}
POINT_ATT = {"type": "point", "position": [-0.5, 1.5, 0.8], "intensity": 3.0,
             "attenuation": [1.0, 0.5, 0.25]}


@pytest.mark.parametrize("camera", [PLANE_ORTHO, PLANE_PERSP], ids=["ortho", "persp"])
@pytest.mark.parametrize("lights", [[POINT], [POINT_ATT], [PLANE_DIRECTIONAL],
                                    [POINT, PLANE_DIRECTIONAL]],
                         ids=["point", "point-att", "directional", "both"])
@pytest.mark.parametrize("specular", ["phong", "blinn"])
def test_plane_matches_closed_form(camera, lights, specular):
    result = renderlab.render(lit_plane_scene(camera, lights, specular))
    p, v = lit_plane_points(result.camera)
    expect = lit_plane_closed_form(p, v, lights, specular)
    got = result.image[..., 0]
    assert (result.object_id == 0).all()
    rel = np.abs(got - expect) / np.abs(expect)
    assert rel.max() < tol.shade, f"max relative error {rel.max():.3g}"


def test_depth_channel_is_view_depth():
    result = renderlab.render(lit_plane_scene(PLANE_PERSP, [POINT]))
    p, _ = lit_plane_points(result.camera)
    expect = (p - result.camera.eye) @ result.camera.forward
    assert np.allclose(result.depth, expect, rtol=tol.shade)
