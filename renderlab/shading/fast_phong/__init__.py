"""Fast Phong shading (Bishop and Weimer, SIGGRAPH 1986), the course's section 5.2.2.4.

"Fast Phong shading approximates the intensity calculations using a Taylor series
expansion and triangular surface patches": over each triangle the normal is the linear
function N = Ax + By + C of the raster position, the diffuse ratio L.N / (|L| |N|) is
evaluated incrementally along the scan lines, and the specular term is a second-order
Taylor polynomial about the triangle's centroid.

- :mod:`.reference`: the chapter's steps, in its words, plain Python and numpy (slow:
  small images);
- :mod:`.kernel`: the same method compiled, parallel over rows (the default); its
  docstring derives the bound of the Taylor error that the tests assert.

``render.fast_phong.implementation: reference`` runs the readable one. The two agree to
``TOL.fast_phong_reference`` (they round differently: see that tolerance).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from renderlab.registry import Method, MethodOptions

__all__ = ["fast_phong", "FastPhongOptions", "METHOD"]


class FastPhongOptions(MethodOptions):
    """``render.fast_phong``."""

    implementation: Literal["kernel", "reference"] = Field(
        "kernel", description="kernel: compiled, parallel; reference: the readable plain "
                              "Python version of the same method (slow: small images)")


def fast_phong(fragments, geometry, camera, materials, lights, specular="phong", *,
               implementation: str = "kernel", stats=None):
    """Fast-Phong-shade a fragment buffer.

    ``fragments, geometry, camera, materials, lights, specular, stats``: as every shading
    method (:mod:`renderlab.shading`); this one reads ``Geometry.normals``.

    Parameters
    ----------
    implementation : {"kernel", "reference"}
        :func:`.kernel.shade_fast_phong` (its ``stats`` also count the set-up triangles
        and scan-line runs) or :func:`.reference.shade`.

    Returns
    -------
    (H, W, 3) float32
        Linear RGB averaged over the S samples of each pixel, uncovered samples counting 0.
    """
    if implementation == "reference":
        from renderlab.shading.fast_phong import reference

        out = reference.shade(fragments, geometry, camera, materials, lights, specular)
        if stats is not None:
            stats["samples_lit"] = int(np.count_nonzero(np.asarray(fragments.prim) >= 0))
        return out
    from renderlab.shading.fast_phong import kernel

    return kernel.shade_fast_phong(fragments, geometry, camera, materials, lights, specular,
                                   stats=stats)


METHOD = Method("fast_phong", "shading", fast_phong,
                "fast Phong (Bishop and Weimer): N = Ax + By + C per triangle, the diffuse "
                "ratio incremental along the scan line, the specular term a 2nd-order Taylor "
                "expansion (section 5.2.2.4)",
                options=FastPhongOptions, needs=frozenset({"vertex_normals"}))
