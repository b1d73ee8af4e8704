"""Back-face detection alone as the visibility method: no depth test at all.

Faces are culled per ``front_mask`` (the plan passes the course's V.N test, see
:mod:`renderlab.visibility.backface`) and the survivors drawn in submitted order, later
faces overwriting earlier ones. On a convex closed object this is already correct (front
faces never overlap); on a concave object or several objects it shows exactly where the
course says culling alone fails: a farther front face drawn later covers a nearer one.
"""

from __future__ import annotations

import dataclasses

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import rasterize
from renderlab.raster.setup import prepare
from renderlab.registry import Method

__all__ = ["backface_only", "METHOD"]


def backface_only(geometry, camera, front_mask=None, samples: int = 1) -> FragmentBuffer:
    """Draw the faces kept by ``front_mask`` in order, without a depth test.

    Parameters
    ----------
    geometry : Geometry
        World-space mesh: ``vertices`` (nv, 3), ``faces`` (nf, 3).
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces to draw; None draws every face.
    samples : int
        Samples per pixel.

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S) the last face drawn at each sample, its view ``depth`` (H, W, S)
        and perspective-correct ``bary`` (H, W, S, 2).
    """
    tris = prepare(geometry, camera, front_mask, samples)
    frags = rasterize(tris, depth_test=False)
    return dataclasses.replace(frags, stats={**frags.stats, "method": "backface_only"})


METHOD = Method("backface_only", "visibility", backface_only,
                "back-face detection alone, faces drawn in order, no depth test "
                "(section 5.1, method 1)", needs=frozenset({"culling"}), scratch_bytes=0)
