"""The depth-buffer (z-buffer) method (course section 5.1.2), an image-space method.

For every sample the nearest surface wins. The course initializes the buffer to 0 and keeps
the *larger* z (its z grows towards the viewer); renderlab keeps NDC z, which grows away
from the viewer, so the buffer starts at +inf and the *smaller* value wins: the same test.
The course's incremental ``Z' = Z - A/C`` along a scan line is what a screen-affine depth
means; renderlab evaluates it directly per sample from the edge functions (no accumulated
round-off), see :mod:`renderlab.raster.rasterize`.
"""

from __future__ import annotations

import dataclasses

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import rasterize
from renderlab.raster.setup import prepare
from renderlab.registry import Method

__all__ = ["zbuffer", "METHOD"]


def zbuffer(geometry, camera, front_mask=None, samples: int = 1) -> FragmentBuffer:
    """Render visibility with a depth buffer.

    Parameters
    ----------
    geometry : Geometry
        World-space mesh: ``vertices`` (nv, 3), ``faces`` (nf, 3).
    camera : CameraModel
    front_mask : (nf,) bool or None
        Faces to keep (back-face culling done by the caller); None keeps every face.
    samples : int
        Samples per pixel (``raster.samples.SUPPORTED_SAMPLES``).

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2), with ``stats``:
        triangles_in, culled, rejected, clipped, clipped_subtriangles, empty, rasterized,
        samples_covered, samples_written, samples_visible.
    """
    tris = prepare(geometry, camera, front_mask, samples)
    frags = rasterize(tris, depth_test=True)
    return dataclasses.replace(frags, stats={**frags.stats, "method": "zbuffer"})


METHOD = Method("zbuffer", "visibility", zbuffer,
                "depth buffer: the nearest surface wins at every sample (section 5.1.2)",
                figures=("depth", "depth_complexity"), explain="renderlab.explain.zbuffer",
                scratch_bytes=0)
