"""Depth-sort (painter's) figure, course section 5.1.5: the painting order as an animated
PNG, one frame per step (a batch of surfaces per frame for big scenes), split pieces
outlined, each reorder and split labelled with the test that decided it.

Every frame is the real partial painting: the recorded pieces (``record["pieces"]``) are
painted in the recorded order with the method's own ``kernel.paint``, and the samples are
shaded and resolved as the pipeline does (``ctx.reshade``). A frame has two titled
panels side by side, each the image upscaled by an integer factor: on the left the painting
alone, on the right the same with the outlines of the pieces, each outline clipped to its
panel; the caption below names the step. The left panel of the last frame is the
depth-sort render itself, pixel for pixel (``image.png``).
"""

from __future__ import annotations

import io

import numpy as np

from renderlab.draw import scale_for, srgb_image

__all__ = ["explain_part", "MAX_FRAMES", "replay_ids", "FILE", "describe", "TITLES",
           "JUST_PAINTED", "SPLIT_PIECE"]

FILE = "depth_sort_animation.png"
#: At most this many painting frames; above it each frame paints a batch of surfaces.
MAX_FRAMES = 60
_EVENTS_LISTED = 200
_LABEL_H = 52
#: Height of the panels' title strip, and the gap between the panels (pixels).
_TITLE_H = 16
_GAP = 8
#: Outline colours: the pieces just painted, and the pieces made by splits.
JUST_PAINTED = (0, 230, 255)
SPLIT_PIECE = (255, 220, 0)
TITLES = ("the painting so far", "pieces: just painted (cyan), split (yellow)")


def replay_ids(record, upto: int, ids=None, start: int = 0) -> np.ndarray:
    """Paint the recorded pieces ``order[start:upto]`` over ``ids`` with the method's kernel.

    Parameters
    ----------
    record : dict
        The depth sort's record (``pieces``, ``order``, ``offsets``, ``band_h``).
    upto, start : int
        Painting positions (``order`` indices).
    ids : (H, W, S) int32, optional
        An earlier painting (positions in ``order``); default none (-1). Painted in place.

    Returns
    -------
    (H, W, S) int32
        Position in ``order`` of the last piece painted over each sample; -1 for none.
    """
    from renderlab.visibility.depth_sort.kernel import paint

    off = np.ascontiguousarray(record["offsets"], np.float64)
    if ids is None:
        raise ValueError("ids: pass an (H, W, S) int32 array full of -1")
    sel = np.asarray(record["order"][start:upto], np.int64)
    if len(sel) and ids.size:
        # over the earlier painting, with the tie groups (coplanar overlaps settled per
        # sample by depth, as the method does)
        paint(np.ascontiguousarray(record["pieces"][sel]), off, int(record["band_h"]), ids,
              record.get("ties"), start)
    return ids


def _faces(rec, ids) -> np.ndarray:
    """(H, W, S) int: the source face of the piece at each painted position; -1 for none."""
    painted = np.asarray(rec["piece_face"])[np.asarray(rec["order"], np.int64)]
    if not len(painted):
        return np.full(ids.shape, -1, np.int64)
    return np.where(ids >= 0, painted[np.maximum(ids, 0)], -1)


def _frame_fragments(ctx, rec, tris, face_row, ids, final_ids):
    """The partial painting as a FragmentBuffer: the render's own fragments wherever the
    sample already shows its final piece, the painted face's plane elsewhere."""
    from dataclasses import replace

    from renderlab.raster.triangles import fragments_from_ids

    fr = ctx.result.fragments
    face = _faces(rec, ids)
    rows = np.where(face >= 0, face_row[np.maximum(face, 0)], -1).astype(np.int32)
    fb = fragments_from_ids(tris, rows)
    same = ids == final_ids
    return replace(fr, prim=np.where(same, fr.prim, fb.prim),
                   depth=np.where(same, fr.depth, fb.depth),
                   bary=np.where(same[..., None], fr.bary, fb.bary), lists=None)


def _label(e, rec) -> str:
    pf = rec["piece_face"]
    if e["kind"] == "reorder":
        return (f"reorder: S'={e['q']} (face {pf[e['q']]}) moved before S={e['p']} "
                f"(face {pf[e['p']]}): no test passed")
    return (f"split ({e.get('cut', '?')}): {e.get('target')} cut into "
            f"{len(e.get('new', []))} pieces, cycle between {e['p']} and {e['q']}")


def explain_part(ctx):
    """The painting animation and its numbers.

    Returns
    -------
    figures : dict
        ``depth_sort_animation`` (an animated PNG).
    numbers : dict
        ``pieces_painted``, ``pieces_split``, ``frames``, ``pieces_per_frame`` (the batch
        size), ``frame_layout`` (``scale``, ``render_box`` and ``annotated_box`` [x, y, w,
        h] of the two panels, their ``titles``), ``reorders`` / ``splits`` (events counted), the first 200 events, and
        ``replay_matches_render`` (the faces of the replayed painting equal the render's
        ``prim`` at every sample).
    """
    from PIL import Image, ImageDraw, ImageFont

    from renderlab.raster.triangles import triangle_list

    r = ctx.result
    rec = r.record               # depth_sort's entry produces "record": the render's own
    order = np.asarray(rec["order"], np.int64)
    k = len(order)
    h, w = r.image.shape[:2]
    S = r.plan.samples
    tris = triangle_list(r.geometry, r.camera, rec.get("front_mask"), S,
                         r.plan.sample_pattern)
    face_row = np.full(int(r.geometry.n_faces), -1, np.int64)
    face_row[tris.face[::-1]] = np.arange(len(tris))[::-1]   # first row of each face
    final = replay_ids(rec, k, np.full((h, w, S), -1, np.int32))
    painted_face = _faces(rec, final)
    replay_ok = bool(np.array_equal(painted_face, r.fragments.prim))

    batch = max(1, -(-k // MAX_FRAMES))
    bounds = list(range(0, k, batch)) + [k] if k else [0, 0]
    f = scale_for(w, h, 360)
    try:
        font = ImageFont.load_default(size=11)
    except TypeError:   # Pillow without FreeType sizes
        font = ImageFont.load_default()
    split_rows = np.flatnonzero(rec["piece_split"])
    events = rec.get("events", [])
    ids = np.full((h, w, S), -1, np.int32)
    frames = []
    for n, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        replay_ids(rec, b, ids, a)
        img = srgb_image(ctx.reshade(_frame_fragments(ctx, rec, tris, face_row, ids, final)))
        big = np.repeat(np.repeat(img, f, axis=0), f, axis=1)
        canvas = Image.new("RGB", (2 * w * f + _GAP, _TITLE_H + h * f + _LABEL_H),
                           (255, 255, 255))
        canvas.paste(Image.fromarray(big), (0, _TITLE_H))
        # the outlines are drawn on the right panel alone, so PIL clips them to it
        right = Image.fromarray(big)
        d = ImageDraw.Draw(right)
        done = set(order[:b].tolist())
        for t in split_rows:
            if int(t) in done:
                d.polygon([(x * f, y * f) for x, y in rec["pieces"][t]], outline=SPLIT_PIECE)
        for t in order[a:b]:
            d.polygon([(x * f, y * f) for x, y in rec["pieces"][t]], outline=JUST_PAINTED)
        canvas.paste(right, (w * f + _GAP, _TITLE_H))
        d = ImageDraw.Draw(canvas)
        for x, title in ((0, TITLES[0]), (w * f + _GAP, TITLES[1])):
            d.text((x + 2, 2), title, fill=(0, 0, 0), font=font)
        here = [e for e in events if a <= e["step"] < b] if b < k or not events else \
            [e for e in events if e["step"] >= a]
        text = (f"step {n + 1}/{len(bounds) - 1}: painted {b} of {k} pieces "
                f"({batch} per frame); cyan: just painted, yellow: split pieces")
        for e in here[:2]:
            text += f"\nbefore painting: {_label(e, rec)}"
        if len(here) > 2:
            text += f"  (+{len(here) - 2} more events)"
        d.multiline_text((4, _TITLE_H + h * f + 3), text, fill=(0, 0, 0), font=font)
        frames.append(canvas)
    buf = io.BytesIO()
    frames[0].save(buf, format="PNG", save_all=True, append_images=frames[1:],
                   duration=[300] * (len(frames) - 1) + [2000], loop=0)
    reorders = sum(e["kind"] == "reorder" for e in events)
    numbers = {"pieces_painted": int(k),
               "pieces_split": int(np.count_nonzero(rec["piece_split"][order])),
               "frames": len(frames), "pieces_per_frame": int(batch),
               "frame_layout": {"scale": int(f), "render_box": [0, _TITLE_H, w * f, h * f],
                                "annotated_box": [w * f + _GAP, _TITLE_H, w * f, h * f],
                                "titles": list(TITLES)},
               "reorders": int(reorders), "splits": int(len(events) - reorders),
               "events": events[:_EVENTS_LISTED],
               "replay_matches_render": replay_ok,
               "run_counters": {k_: v for k_, v in r.fragments.stats.items()
                                if k_ in ("comparisons", "reorders", "splits", "unresolved",
                                          "pieces", "passed_depth", "passed_x", "passed_y",
                                          "passed_behind", "passed_front",
                                          "passed_projection")}}
    return {"depth_sort_animation": (FILE, buf.getvalue())}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the painter's animation."""
    if name != "depth_sort_animation":
        return ""
    return (f"{numbers.get('frames')} frames, {numbers.get('pieces_per_frame')} piece(s) "
            f"per frame")
