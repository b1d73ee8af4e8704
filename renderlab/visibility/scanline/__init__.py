"""The scan-line method (course section 5.1.4, "4. Scan Line Method"), an image-space method.

"As each scan line is processed, all polygon surfaces intersecting that line are examined
to determine which are visible": the polygons (each screen-space triangle of
:func:`renderlab.raster.triangles.triangle_list`) are entered in an edge table and a
polygon table; per scan line the active edge list holds the edges crossing it, sorted by
x; walking it left to right turns each polygon's in/out flag on and off, and the depth is
computed only where more than one flag is on. With ``samples > 1`` every distinct sample
row offset (:func:`renderlab.raster.samples.sample_offsets`) is its own scan line.

- :mod:`.reference`: the algorithm as the chapter states it, plain Python (slow: small
  images);
- :mod:`.kernel`: the same steps compiled, parallel over bands of scan lines, with
  incremental depth and a rounding guard (the default);
- :mod:`.explain`: the figures, the active edge list along a row and where coherence
  saved depth evaluations.

``render.scanline.implementation: reference`` runs the readable one. Both decide coverage
with the depth buffer's own inside test (:mod:`renderlab.raster.core`) and settle
overlaps with its depth and tie rule, so the visible surface of every sample is the
depth buffer's.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from renderlab.raster.fragments import FragmentBuffer
from renderlab.registry import Method, MethodOptions

__all__ = ["scanline", "ScanlineOptions", "METHOD"]


class ScanlineOptions(MethodOptions):
    """``render.scanline``."""

    implementation: Literal["kernel", "reference"] = Field(
        "kernel", description="kernel: compiled, parallel over bands of scan lines, "
                              "incremental depth; reference: the chapter's edge table, "
                              "active edge list and flags in plain Python, the same "
                              "visible surface per sample (slow: small images)")


def scanline(geometry, camera, front_mask=None, samples: int = 1, *,
             implementation: str = "kernel", pattern: str = "grid",
             record: dict | None = None) -> FragmentBuffer:
    """Render visibility with the scan-line method.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`).

    Parameters
    ----------
    implementation : {"kernel", "reference"}
    record : dict, optional
        ``renderlab explain`` (``render(record=True)``): read ``record["row"]`` (pixel row,
        default the middle) and fill ``flags_on`` (H, W, S) int32 (flags on per sample:
        depth was evaluated where > 1, saved elsewhere), ``ael_tri`` (n,) int64 (the active
        list at that row's first scan line, screen-triangle indices), ``ael_cols`` (n, 2)
        int64 (first covered column, one past the last; -1 when none), ``tri_face`` (m,)
        and ``tri_xy`` (m, 3, 2) (the screen triangles). None: nothing recorded.

    Returns
    -------
    FragmentBuffer
        ``prim`` (H, W, S) int32, ``depth`` (H, W, S) float32, ``bary`` (H, W, S, 2)
        float32, the depth buffer's; ``stats``: the setup counters plus ``method``
        ('scanline'), ``samples_covered``, ``depth_evaluations``,
        ``depth_evaluations_saved``, ``depth_rechecks``, ``spans``,
        ``single_surface_samples``, ``overlap_samples``, ``scan_lines``, ``ael_max``
        (:mod:`.kernel`; the reference's ``implementation`` and ``depth_rechecks`` 0: its
        depths are exact).
    """
    from renderlab.raster.triangles import fragments_from_ids, triangle_list

    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    row = None
    if record is not None:
        row = record.get("row")
        row = tris.height // 2 if row is None else int(row)
    if implementation == "reference":
        from renderlab.visibility.scanline.reference import scan
    else:
        from renderlab.visibility.scanline.kernel import scan
    ids, c, recorded = scan(tris, row)
    if record is not None:
        flags, tri, cols = recorded
        record.update(flags_on=flags, row=row, ael_tri=tri, ael_cols=cols,
                      tri_face=tris.face.copy(), tri_xy=tris.xy.copy())
    covered = int(c[0])
    stats = {
        "method": "scanline",
        "samples_covered": covered,
        "depth_evaluations": int(c[1]),
        "depth_evaluations_saved": covered - int(c[1]),
        "depth_rechecks": int(c[2]),
        "spans": int(c[3]),
        "single_surface_samples": int(c[4]),
        "overlap_samples": int(c[5]),
        "scan_lines": int(c[6]),
        "ael_max": int(c[7]),
    }
    if implementation == "reference":
        stats["implementation"] = "reference"
    return fragments_from_ids(tris, ids, stats)


METHOD = Method("scanline", "visibility", scanline,
                "scan-line: edge table, active edge list, in/out flags; depth only where "
                "spans overlap (section 5.1.4)", options=ScanlineOptions,
                produces=frozenset({"record"}), needs=frozenset({"sample_pattern"}),
                figures=("scanline_row", "scanline_coherence"),
                explain="renderlab.visibility.scanline.explain")
