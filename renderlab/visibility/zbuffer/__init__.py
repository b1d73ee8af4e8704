"""The depth-buffer (z-buffer) method (course section 5.1.2), an image-space method.

For every sample the nearest surface wins. The course initializes the buffer to 0 and keeps
the *larger* z (its z grows towards the viewer); renderlab keeps NDC z, which grows away
from the viewer, so the buffer starts at +inf and the *smaller* value wins: the same test.
The course's incremental ``Z' = Z - A/C`` along a scan line is what a screen-affine depth
means; renderlab evaluates it directly per sample from the edge functions (no accumulated
round-off), see :mod:`renderlab.raster.core`.

- :mod:`.reference`: the algorithm as the chapter states it, plain Python (slow: small
  images);
- :mod:`.kernel`: the compiled rasterizer in depth-buffer mode, parallel over bands of
  rows (the default);
- :mod:`.explain`: the figures, the depth image and the depth complexity.

``render.zbuffer.implementation: reference`` runs the readable one. Every other
visible-surface method is checked against this one's kernel.
"""

from __future__ import annotations

from typing import Literal

from renderlab.raster.fragments import FragmentBuffer
from renderlab.registry import Method, MethodOptions

__all__ = ["zbuffer", "ZbufferOptions", "METHOD"]


class ZbufferOptions(MethodOptions):
    """``render.zbuffer``."""

    #: kernel: the compiled rasterizer, parallel over bands of rows; reference: the
    #: chapter's depth-buffer algorithm in plain Python, the same buffers bit for bit
    #: (slow: small images).
    implementation: Literal["kernel", "reference"] = "kernel"


def zbuffer(geometry, camera, front_mask=None, samples: int = 1, *,
            implementation: str = "kernel", pattern: str = "grid") -> FragmentBuffer:
    """Render visibility with a depth buffer.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`).

    Parameters
    ----------
    implementation : {"kernel", "reference"}

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S), ``depth`` (H, W, S), ``bary`` (H, W, S, 2), with ``stats``:
        the setup's counters, ``method``, ``samples_covered``, ``samples_written``,
        ``samples_visible`` (and the kernel's ``bands``, ``depth_test``; the reference's
        ``implementation``).
    """
    if implementation == "reference":
        from renderlab.visibility.zbuffer.reference import depth_buffer

        return depth_buffer(geometry, camera, front_mask, samples, pattern)
    from renderlab.visibility.zbuffer.kernel import depth_buffer

    return depth_buffer(geometry, camera, front_mask, samples, pattern)


METHOD = Method("zbuffer", "visibility", zbuffer,
                "depth buffer: the nearest surface wins at every sample (section 5.1.2)",
                options=ZbufferOptions, needs=frozenset({"sample_pattern"}),
                figures=("depth", "depth_complexity"),
                explain="renderlab.visibility.zbuffer.explain", scratch_bytes=0)
