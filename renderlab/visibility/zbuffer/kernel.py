"""The fast path of the depth buffer: the compiled rasterizer in depth-buffer mode.

:mod:`renderlab.raster.rasterize` bins the triangles into bands of rows, tests every
sample of a triangle's bounding box with the raster core's inside test and depth
(:mod:`renderlab.raster.core`), and keeps the nearest (the first drawn on ties, its test
is strict ``<``); the band's winners are then resolved into view depth and
perspective-correct barycentrics.
"""

from __future__ import annotations

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import draw_faces

__all__ = ["depth_buffer"]


def depth_buffer(geometry, camera, front_mask=None, samples: int = 1,
                 pattern: str = "grid") -> FragmentBuffer:
    """The depth buffer's FragmentBuffer (see :func:`renderlab.visibility.zbuffer.zbuffer`)."""
    return draw_faces(geometry, camera, front_mask, samples, depth_test=True,
                      method="zbuffer", pattern=pattern)
