"""Scan-line figures (section 5.1.4): the active edge list and the in/out flags along a
chosen row, and where coherence saved depth evaluations."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image, srgb_image

__all__ = ["explain_part", "coherence_maps", "describe"]

#: At most this many active polygons are drawn as bars (all are listed in explain.json
#: up to ``_LIST_MAX``).
_BARS_MAX = 48
_LIST_MAX = 500


def coherence_maps(record) -> tuple[np.ndarray, np.ndarray]:
    """Per-pixel depth evaluations and evaluations saved, from the recorded flags.

    Parameters
    ----------
    record : dict
        The scan-line's record (``flags_on`` (H, W, S) int32: flags on per sample).

    Returns
    -------
    evaluated, saved : (H, W) int64
        A sample with ``k`` flags on costs ``k`` incremental depth evaluations when
        ``k > 1`` and none when ``k == 1`` (the surface is known); a depth buffer would
        test it ``k`` times, so ``saved = k - evaluated`` (the kernel's own definition of
        ``depth_evaluations_saved``).
    """
    k = np.asarray(record["flags_on"], np.int64)
    ev = np.where(k > 1, k, 0)
    return ev.sum(axis=2), (k - ev).sum(axis=2)


def explain_part(ctx):
    """The scan-line figures and their numbers.

    Returns
    -------
    figures : dict
        ``scanline_row`` and ``scanline_coherence``.
    numbers : dict
        ``row``, ``active_edge_list`` (length, and up to 500 entries: screen triangle,
        face, first covered column, one past the last), ``depth_evaluations`` and
        ``depth_evaluations_saved`` (summed from the recorded map), ``run_counters`` (the
        kernel's, as run.json has them).
    """
    from matplotlib import colormaps

    r = ctx.result
    rec = r.record
    if "flags_on" not in rec:   # the plan ran another method (cannot happen today)
        return {}, {"note": f"not recorded: the plan ran {r.plan.visibility_run}"}
    row = int(rec["row"])
    tri, cols = rec["ael_tri"], rec["ael_cols"]
    faces = rec["tri_face"][tri] if len(tri) else np.zeros(0, np.int64)
    flags_row = rec["flags_on"][row, :, 0]
    h, w = r.image.shape[:2]

    fig, (ax0, ax1) = new_figure(9, 9 * h / w * 0.5 + 4.2, nrows=2)
    show_image(ax0, srgb_image(r.image), f"row {row} (the scan line at its first sample)")
    ax0.axhline(row + 0.5, color="yellow", lw=1.0)
    on_row = np.flatnonzero(cols[:, 0] >= 0) if len(cols) else np.zeros(0, np.int64)
    shown = on_row[:_BARS_MAX]
    top = max(len(shown), int(flags_row.max(initial=0))) + 1.5
    ax1.imshow(srgb_image(r.image[row:row + 1]), extent=(0, w, -0.5, top), aspect="auto",
               interpolation="nearest", alpha=0.45)   # the row itself, under its spans
    cmap = colormaps["tab20"]
    for k, u in enumerate(shown):
        c0, c1 = int(cols[u, 0]), int(cols[u, 1])
        colour = cmap(int(faces[u]) % 20)
        ax1.barh(k + 1, c1 - c0, left=c0, height=0.7, color=colour, alpha=0.8)
        ax1.plot([c0], [k + 1], marker=">", color="k", ms=4)     # flag turns on
        ax1.plot([c1], [k + 1], marker="<", color="k", ms=4)     # flag turns off
    ax1.step(np.arange(w + 1), np.r_[flags_row, flags_row[-1:]] if w else [0],
             where="post", color="k", lw=1.2, label="flags on (covering surfaces)")
    ax1.set_xlim(0, w)
    ax1.set_ylim(-0.5, top)
    ax1.set_xlabel("column (pixel); bars: each active polygon's span, > flag on, < flag off")
    ax1.set_ylabel("active polygon # / flags on")
    more = f", {len(on_row) - len(shown)} more not drawn" if len(on_row) > len(shown) else ""
    ax1.set_title(f"active edge list at row {row}: {len(tri)} polygons "
                  f"({len(on_row)} cover samples on the row{more}); depth is evaluated only "
                  f"where 2+ flags are on", fontsize=8)
    ax1.legend(fontsize=7, loc="upper right")
    row_png = png_bytes(fig)

    ev, sv = coherence_maps(rec)
    stats = r.fragments.stats
    fig, (a, b) = new_figure(10, 10 * h / w * 0.5 + 1.0, ncols=2)
    vmax = max(1, int(max(ev.max(initial=0), sv.max(initial=0))))
    im = show_image(a, ev, f"depth evaluated: {int(ev.sum())} (run.json "
                           f"depth_evaluations {stats.get('depth_evaluations')})",
                    cmap="inferno", vmin=0, vmax=vmax)
    show_image(b, sv, f"saved by coherence: {int(sv.sum())} (run.json "
                      f"depth_evaluations_saved {stats.get('depth_evaluations_saved')})",
               cmap="inferno", vmin=0, vmax=vmax)
    fig.colorbar(im, ax=[a, b], shrink=0.8, label="per pixel (summed over samples)")
    coh_png = png_bytes(fig)

    ael = [{"tri": int(t), "face": int(f), "first_col": int(c[0]), "end_col": int(c[1])}
           for t, f, c in zip(tri[:_LIST_MAX], faces[:_LIST_MAX], cols[:_LIST_MAX])]
    numbers = {"row": row, "active_edge_list_length": int(len(tri)),
               "active_polygons_covering_row": int(len(on_row)), "active_edge_list": ael,
               "depth_evaluations": int(ev.sum()), "depth_evaluations_saved": int(sv.sum()),
               "run_counters": {k: stats.get(k) for k in (
                   "samples_covered", "depth_evaluations", "depth_evaluations_saved",
                   "depth_rechecks", "spans", "single_surface_samples", "overlap_samples",
                   "scan_lines", "ael_max")}}
    return {"scanline_row": ("scanline_row.png", row_png),
            "scanline_coherence": ("scanline_coherence.png", coh_png)}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the scan-line figures."""
    if name == "scanline_row":
        return f"row {numbers['row']}: {numbers['active_edge_list_length']} active polygons"
    if name == "scanline_coherence":
        return (f"{numbers['depth_evaluations']} depth evaluations, "
                f"{numbers['depth_evaluations_saved']} saved")
    return ""
