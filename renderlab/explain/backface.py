"""Back-face detection figure: the culled faces tinted over a wireframe, the count, and the
course's V.N test worked through for a picked face (section 5.1.1)."""

from __future__ import annotations

import numpy as np

from renderlab.draw import (
    new_figure,
    png_bytes,
    projected_faces,
    show_image,
    srgb_image,
)

__all__ = ["explain_part", "FILE", "describe"]

FILE = "backface.png"
#: At most this many faces are drawn as outlines (every k-th face beyond it, said so).
_MAX_DRAWN = 60000


def _face_numbers(geometry, camera, vn, f: int) -> dict:
    from renderlab.visibility.backface import classify

    a = int(geometry.faces[f, 0])
    v = camera.view_vectors(geometry.vertices[a][None])[0]
    n = np.asarray(geometry.face_normals[f], np.float64)
    return {"face": int(f), "object": geometry.object_names[int(geometry.face_object[f])],
            "V": [float(x) for x in v], "N": [float(x) for x in n],
            "V_dot_N": float(vn[f, 0]), "verdict": classify(n, v),
            "rule": "V.N > 0 back face (removed), V.N < 0 front face, 0 edge-on (kept)"}


def explain_part(ctx):
    """The back-face figure and its numbers.

    Returns
    -------
    figures : dict
        ``{"backface": (file name, PNG bytes)}``.
    numbers : dict
        ``faces``, ``faces_culled`` (counted from the recorded mask), ``objects_culled``,
        ``picked_culled`` / ``picked_kept`` (face, object, V, N, V.N, verdict) or None.
    """
    from matplotlib.collections import PolyCollection

    from renderlab.visibility.backface import view_dot_normal

    r = ctx.result
    geo, cam = r.geometry, r.camera
    mask = r.record.get("front_mask")
    nf = int(geo.n_faces)
    culled = np.zeros(nf, bool) if mask is None else ~np.asarray(mask, bool)
    vn = view_dot_normal(geo, cam)
    rel = vn[:, 0] / np.maximum(vn[:, 1], 1e-300)
    xy, xy_ok = projected_faces(geo, cam)
    ok = xy_ok.copy()
    picked_culled = picked_kept = None
    if culled.any():   # the most clearly turned-away culled face
        cand = np.flatnonzero(culled)
        picked_culled = _face_numbers(geo, cam, vn, int(cand[np.argmax(rel[cand])]))
    kept = np.flatnonzero(~culled & (geo.face_normals != 0).any(axis=1))
    if len(kept):      # the kept face most squarely facing the eye
        picked_kept = _face_numbers(geo, cam, vn, int(kept[np.argmin(rel[kept])]))

    h, w = r.image.shape[:2]
    stride = max(1, -(-nf // _MAX_DRAWN))
    drawn = np.zeros(nf, bool)
    drawn[::stride] = True
    ok = ok & drawn
    fig, (ax0, ax1) = new_figure(10, 10 * h / w * 0.55 + 1.2, ncols=2)
    show_image(ax0, srgb_image(r.image), "the render")
    show_image(ax1, np.full((h, w, 3), 255, np.uint8),
               f"{int(culled.sum())} of {nf} faces culled (red), kept faces as wireframe"
               + (f" (every {_ordinal(stride)} face drawn)" if stride > 1 else ""))
    ax1.add_collection(PolyCollection(xy[ok & culled], facecolors=(0.9, 0.1, 0.1, 0.25),
                                      edgecolors=(0.8, 0.0, 0.0, 0.5), linewidths=0.3))
    ax1.add_collection(PolyCollection(xy[ok & ~culled], facecolors="none",
                                      edgecolors=(0.2, 0.2, 0.2, 0.7), linewidths=0.3))
    lines = []
    for tag, p, colour in (("culled", picked_culled, "red"), ("kept", picked_kept, "blue")):
        if p is None:
            continue
        f = p["face"]
        if xy_ok[f]:
            ax1.add_collection(PolyCollection(xy[f:f + 1], facecolors="none",
                                              edgecolors=colour, linewidths=1.5))
        lines.append(f"{tag}: face {f} ({p['object']}): V.N = {p['V_dot_N']:+.4g} -> "
                     f"{p['verdict']}")
    ax1.set_xlabel("\n".join(lines) or "no faces", fontsize=8)
    numbers = {"faces": nf, "faces_culled": int(culled.sum()),
               "objects_culled": list(r.stats.get("objects_culled", [])),
               "culling": r.plan.culling if isinstance(r.plan.culling, str) else str(r.plan.culling),
               "picked_culled": picked_culled, "picked_kept": picked_kept,
               "outlines_drawn_every": int(stride)}
    return {"backface": (FILE, png_bytes(fig))}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the back-face figure."""
    if name != "backface":
        return ""
    return f"{numbers['faces_culled']} of {numbers['faces']} faces culled"


def _ordinal(n: int) -> str:
    """``2nd``, ``3rd``, ``11th``, ``21st``."""
    suffix = {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{'th' if 10 <= n % 100 <= 20 else suffix}"
