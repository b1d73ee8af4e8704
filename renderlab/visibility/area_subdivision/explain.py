"""Area-subdivision (Warnock) figure: the quadtree over the image, each leaf coloured by the
stop condition that ended it, with counts per condition."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image, srgb_image
from renderlab.visibility.area_subdivision import STOP_CONDITIONS

__all__ = ["explain_part", "leaves", "describe"]

#: Leaf colours by ``STOP_CONDITIONS`` index.
_COLOURS = np.array([[0.55, 0.55, 0.55], [0.20, 0.60, 0.95], [0.20, 0.80, 0.30],
                     [0.95, 0.35, 0.20]])
_LABELS = ("1: all outside (background)", "2: one surface", "3: surrounding obscures",
           "pixel: resolved per sample")


def leaves(record) -> np.ndarray:
    """The recorded quadtree's leaves.

    Parameters
    ----------
    record : dict
        ``leaf_at`` (H, W) int32 and ``leaf_cond`` (H, W) int8 from
        :func:`renderlab.visibility.area_subdivision.area_subdivision` (either
        implementation).

    Returns
    -------
    (n, 5) int64
        ``i0, i1, j0, j1`` (inclusive pixel rows and columns) and the stop condition index,
        one row per leaf, found from the maps alone (a leaf is the set of pixels sharing a
        ``leaf_at`` value).
    """
    at = np.asarray(record["leaf_at"], np.int64)
    h, w = at.shape
    if at.size == 0:
        return np.zeros((0, 5), np.int64)
    keys, inv = np.unique(at.ravel(), return_inverse=True)
    ii, jj = np.divmod(np.arange(h * w), w)
    n = len(keys)
    i0 = np.full(n, h, np.int64)
    j0 = np.full(n, w, np.int64)
    i1 = np.full(n, -1, np.int64)
    j1 = np.full(n, -1, np.int64)
    np.minimum.at(i0, inv, ii)
    np.minimum.at(j0, inv, jj)
    np.maximum.at(i1, inv, ii)
    np.maximum.at(j1, inv, jj)
    cond = np.asarray(record["leaf_cond"], np.int64).ravel()[i0 * w + j0]
    return np.stack([i0, i1, j0, j1, cond], axis=1)


def explain_part(ctx):
    """The quadtree figure and its numbers.

    Returns
    -------
    figures : dict
        ``quadtree``.
    numbers : dict
        ``leaves``, ``leaves_by_stop_condition`` (counted from the recorded leaves, keyed by
        ``STOP_CONDITIONS``), ``areas_by_stop_condition`` / ``areas_visited`` /
        ``areas_subdivided`` (the run's counters), ``largest_leaf`` (pixels).
    """
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Patch

    r = ctx.result
    rec = r.record
    if "leaf_at" not in rec:
        return {}, {"note": f"not recorded: the plan ran {r.plan.visibility_run}"}
    lv = leaves(rec)
    counts = np.bincount(lv[:, 4], minlength=len(STOP_CONDITIONS)) if len(lv) else \
        np.zeros(len(STOP_CONDITIONS), np.int64)
    h, w = r.image.shape[:2]
    base = srgb_image(r.image).astype(np.float64) / 255.0
    cond = np.asarray(rec["leaf_cond"], np.int64)
    tint = _COLOURS[np.clip(cond, 0, 3)]
    shown = 0.45 * base + 0.55 * tint
    fig, (ax,) = new_figure(8, 8 * h / w + 0.9)
    show_image(ax, shown, "Warnock's quadtree: leaves coloured by the condition that "
                          "stopped them")
    i0, i1, j0, j1 = lv[:, 0], lv[:, 1] + 1, lv[:, 2], lv[:, 3] + 1
    segs = np.stack([np.stack([j0, i0, j1, i0], 1), np.stack([j1, i0, j1, i1], 1),
                     np.stack([j1, i1, j0, i1], 1), np.stack([j0, i1, j0, i0], 1)], 1)
    ax.add_collection(LineCollection(segs.reshape(-1, 2, 2).astype(np.float64),
                                     colors=[(0, 0, 0, 0.55)],
                                     linewidths=0.4 if len(lv) < 4000 else 0.15))
    ax.legend(handles=[Patch(color=_COLOURS[k], label=f"{_LABELS[k]}: {int(counts[k])}")
                       for k in range(len(STOP_CONDITIONS))],
              fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2)
    stats = r.fragments.stats
    sizes = (i1 - i0) * (j1 - j0)
    numbers = {"leaves": int(len(lv)),
               "leaves_by_stop_condition": {k: int(counts[i])
                                            for i, k in enumerate(STOP_CONDITIONS)},
               "areas_by_stop_condition": dict(stats.get("areas_by_stop_condition", {})),
               "areas_visited": stats.get("areas_visited"),
               "areas_subdivided": stats.get("areas_subdivided"),
               "largest_leaf": int(sizes.max()) if len(lv) else 0}
    return {"quadtree": ("area_subdivision_quadtree.png", png_bytes(fig))}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the quadtree figure."""
    if name != "quadtree":
        return ""
    return ", ".join(f"{k} {v}" for k, v in numbers["leaves_by_stop_condition"].items())
