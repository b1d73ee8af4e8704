"""Ray casting (Appel 1968), a visible-surface method beyond the chapter.

Where the depth buffer walks the triangles and asks which samples each one covers, ray
casting walks the samples and asks which triangle each one sees: one ray from the eye
through every sample, the nearest hit wins. Testing every triangle per ray would cost
rays x triangles, so the rays walk a bounding volume hierarchy (:mod:`.bvh`), built once
per scene, and test only the triangles in the boxes they enter.

- :mod:`.reference`: the algorithm as stated, plain Python (slow: small images);
- :mod:`.kernel`: the same walk compiled, parallel over rows (the default);
- :mod:`.explain`: the figure, the rays' traversal cost per pixel.

``render.ray_casting.implementation: reference`` runs the readable one. Both decide a hit
with the depth buffer's own edge and depth test (:mod:`renderlab.raster.core`), so the
visible surface of every sample is the depth buffer's.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from renderlab.registry import Method, MethodOptions, implementation_note

__all__ = ["ray_casting", "RayCastingOptions", "METHOD"]


class RayCastingOptions(MethodOptions):
    """``render.ray_casting``."""

    implementation: Literal["kernel", "reference"] = Field(
        "kernel", description="kernel: compiled, parallel; reference: the readable plain "
                              "Python version of the same algorithm (slow: small images)")


def _depth_inverse(camera):
    """(perspective, p22, p23) and a Python function: NDC depth -> view depth."""
    p = camera.projection_matrix()
    p22, p23, persp = float(p[2, 2]), float(p[2, 3]), bool(camera.perspective)

    def view_depth(zn):
        if persp:
            return p23 / (zn + p22) if zn + p22 != 0.0 else np.inf
        return (p23 - zn) / p22

    return persp, p22, p23, view_depth


def ray_casting(geometry, camera, front_mask=None, samples: int = 1, *,
                implementation: str = "kernel", pattern: str = "grid",
                record: dict | None = None):
    """Find every sample's visible surface by casting a ray through it.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`); ``implementation``: see :class:`RayCastingOptions`. A
    ``record`` dict (``renderlab explain``) is filled with ``ray_visits`` and ``ray_tests``
    ((H, W) int32: BVH boxes entered and triangles tested per pixel), ``listed`` (the
    triangles after culling and clipping) and ``bvh`` (its size).

    Returns
    -------
    FragmentBuffer
        With ``stats``: the setup's counters, ``method``, ``implementation``,
        ``bvh_nodes``, ``bvh_depth``, ``boxes_entered``, ``triangles_tested`` (counts
        only: a render's stats do not depend on the machine).
    """
    from renderlab.raster.core import table_of
    from renderlab.raster.triangles import fragments_from_ids, triangle_list
    from renderlab.visibility.ray_casting import kernel, reference
    from renderlab.visibility.ray_casting.bvh import scene_bvh

    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    bvh = scene_bvh(geometry)
    E, TL, inva, _, z = table_of(tris)
    table = (E, TL, inva, z)
    face_start = np.searchsorted(tris.face, np.arange(geometry.n_faces + 1)).astype(np.int64)
    persp, p22, p23, view_depth = _depth_inverse(camera)
    h, w, n = tris.height, tris.width, len(tris.offsets)
    if implementation == "reference":
        ids, visits, tests = reference.cast(table, face_start, bvh, camera, tris.offsets,
                                            view_depth)
    else:
        ids = np.empty((h, w, n), np.int32)
        visits, tests = np.empty((h, w), np.int32), np.empty((h, w), np.int32)
        kernel.cast(E, TL, inva, z, face_start, bvh.lo, bvh.hi, bvh.left, bvh.right,
                    bvh.start, bvh.count, bvh.order, tris.offsets, w, h,
                    np.asarray(camera.eye, np.float64), np.asarray(camera.forward, np.float64),
                    np.asarray(camera.right, np.float64), np.asarray(camera.up, np.float64),
                    float(camera.half_width), float(camera.half_height), persp, p22, p23,
                    bvh.depth + 2, ids, visits, tests)
    if record is not None:
        record.update(ray_visits=visits, ray_tests=tests, listed=len(tris),
                      bvh={"nodes": bvh.n_nodes, "depth": bvh.depth,
                           "leaves": int((bvh.left < 0).sum()), "build_s": bvh.seconds})
    stats = {"method": "ray_casting", "implementation": implementation,
             "bvh_nodes": bvh.n_nodes, "bvh_depth": bvh.depth,
             "boxes_entered": int(visits.sum()),
             "triangles_tested": int(tests.sum())}
    return fragments_from_ids(tris, ids, stats, reuse_ids=True)


METHOD = Method("ray_casting", "visibility", ray_casting,
                "ray casting (Appel): a ray through every sample, the nearest hit wins, "
                "through a bounding volume hierarchy (beyond the chapter)",
                options=RayCastingOptions, produces=frozenset({"record"}),
                needs=frozenset({"sample_pattern"}),
                note=implementation_note("ray_casting", "one ray per sample through a BVH"),
                figures=("ray_casting_cost",),
                explain="renderlab.visibility.ray_casting.explain")
