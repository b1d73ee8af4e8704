"""The area-subdivision method (Warnock's algorithm; course section 5.1, "Area-Subdivision
Method"), an image-space method.

The viewing area is divided into four equal parts, again and again, until each area is
easy to decide: every surface is related to an area as surrounding, overlapping, inside
or outside, and an area needs no further subdivision when all surfaces are outside it,
when only one inside, overlapping or surrounding surface is in it, or when a surrounding
surface obscures all the others; an area of one pixel is decided sample by sample, the
nearest surface at each.

- :mod:`.reference`: the method as the chapter states it, plain Python and numpy (slow:
  small images);
- :mod:`.kernel`: the same subdivision compiled, parallel over the areas of the top
  levels (the default);
- :mod:`.explain`: the figure, the quadtree's leaves coloured by the stopping test that
  ended each.

``render.area_subdivision.implementation: reference`` runs the readable one. Both decide
coverage and depth at a sample with the depth buffer's own test
(:mod:`renderlab.raster.core`), so the visible surface of every sample is the depth
buffer's.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from renderlab.registry import Method, MethodOptions, implementation_note

__all__ = ["area_subdivision", "AreaSubdivisionOptions", "METHOD", "STOP_CONDITIONS"]

#: Keys of ``stats['areas_by_stop_condition']``, the chapter's three stopping tests in its
#: order, then the pixel level (the recorded ``leaf_cond`` is the index here).
STOP_CONDITIONS = ("all_outside", "single_surface", "surrounding_obscures", "pixel")


class AreaSubdivisionOptions(MethodOptions):
    """``render.area_subdivision``."""

    implementation: Literal["kernel", "reference"] = Field(
        "kernel", description="kernel: compiled, parallel; reference: the readable plain "
                              "Python version of the same subdivision (slow: small images)")


def area_subdivision(geometry, camera, front_mask=None, samples: int = 1,
                     record: dict | None = None, *, implementation: str = "kernel",
                     pattern: str = "grid"):
    """Find every sample's visible surface by area subdivision (Warnock's algorithm).

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`). Areas are pixel rectangles; at a single pixel each
    sample is resolved.

    Parameters
    ----------
    record : dict, optional
        ``renderlab explain`` (``render(record=True)``): filled with the quadtree's leaves
        as two (H, W) maps, ``leaf_at`` int32 (top-left pixel ``i0 * W + j0`` of the leaf
        holding each pixel) and ``leaf_cond`` int8 (index in ``STOP_CONDITIONS`` of the
        test that ended it). None: nothing recorded.
    implementation : {"kernel", "reference"}

    Returns
    -------
    FragmentBuffer
        Equal to the depth buffer's (``prim`` on every sample). ``stats`` adds ``method``,
        ``implementation``, ``areas_visited`` (the whole viewport included),
        ``areas_subdivided`` and ``areas_by_stop_condition``, a dict of counts keyed by
        ``STOP_CONDITIONS``. With one sample per pixel the kernel's one-pixel areas hold
        only surrounding triangles, so the obscuring test settles them unless two depths
        are within rounding of each other: its 'pixel' count is then usually 0. The
        reference relates surfaces to an area by its samples and the kernel by the
        area's extreme samples and the surfaces' sample boxes, so their counts may
        differ; their ids do not.
    """
    from renderlab.raster.triangles import fragments_from_ids, triangle_list
    from renderlab.visibility.area_subdivision import kernel, reference

    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    run = reference.subdivide if implementation == "reference" else kernel.subdivide
    ids, counters, leaf_at, leaf_cond = run(tris, record is not None)
    if record is not None:
        record.update(leaf_at=leaf_at, leaf_cond=leaf_cond)
    stats = {
        "method": "area_subdivision",
        "implementation": implementation,
        "areas_visited": int(counters[0]),
        "areas_subdivided": int(counters[5]),
        "areas_by_stop_condition": {k: int(counters[1 + i])
                                    for i, k in enumerate(STOP_CONDITIONS)},
    }
    # ids is this call's scratch: its storage becomes prim
    return fragments_from_ids(tris, ids, stats, reuse_ids=True)


METHOD = Method("area_subdivision", "visibility", area_subdivision,
                "area subdivision (Warnock): split the view until each area is "
                "simple (section 5.1, method 5)", options=AreaSubdivisionOptions,
                note=implementation_note("area_subdivision", "Warnock's quadtree of areas"),
                produces=frozenset({"record"}), needs=frozenset({"sample_pattern"}),
                figures=("quadtree",),
                explain="renderlab.visibility.area_subdivision.explain")
