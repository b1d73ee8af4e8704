"""Back-face detection alone as the visibility method: no depth test at all.

Faces are culled per ``front_mask`` (the plan passes the course's V.N test, see
:mod:`renderlab.visibility.backface`) and the survivors drawn in submitted order, later
faces overwriting earlier ones. On a convex closed object this is already correct (front
faces never overlap); on a concave object or several objects it shows exactly where the
course says culling alone fails: a farther front face drawn later covers a nearer one.
"""

from __future__ import annotations

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.rasterize import draw_faces
from renderlab.registry import Method

__all__ = ["backface_only", "METHOD"]


def backface_only(geometry, camera, front_mask=None, samples: int = 1, *,
                  pattern: str = "grid") -> FragmentBuffer:
    """Draw the faces kept by ``front_mask`` in order, without a depth test.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`); here None draws every face.

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S) the last face drawn at each sample, its view ``depth`` (H, W, S)
        and perspective-correct ``bary`` (H, W, S, 2).
    """
    return draw_faces(geometry, camera, front_mask, samples, depth_test=False,
                      method="backface_only", pattern=pattern)


METHOD = Method("backface_only", "visibility", backface_only,
                "back-face detection alone, faces drawn in order, no depth test "
                "(section 5.1, method 1)", needs=frozenset({"culling", "sample_pattern"}),
                scratch_bytes=0)
