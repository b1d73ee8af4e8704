"""A-buffer figures (section 5.1, method 3): fragments per pixel, and a zoom on an edge pixel
showing each fragment's coverage-mask bits and the composited result.

The zoomed pixel is the most informative one (:func:`edge_pixel`): several fragments and
partial coverage where there are any. At one sample per pixel with opaque surfaces every
list holds one fully covering fragment; the figures say so and zoom on a silhouette."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image, srgb_image

__all__ = ["explain_part", "fragment_lists", "edge_pixel", "describe"]

#: What the figures say when every list holds one fully covering fragment.
TRIVIAL = ("{s} per pixel: every list holds one fragment covering the whole pixel, the "
           "surface seen there; render.samples=4 (or more) shows partial coverage masks")


def fragment_lists(ctx):
    """The render's FragmentLists, and a note when they come from a separate run.

    With no transparency and one sample the plan runs the depth buffer instead (identical
    image, see ``plan.py``); the figure then runs the A-buffer itself on the same culled
    geometry, so there are lists to show.
    """
    from renderlab.registry import VISIBILITY
    from renderlab.scene.lights import material_table

    r = ctx.result
    if r.fragments.lists is not None:
        return r.fragments.lists, r.fragments.stats, None
    geo = r.geometry
    op = material_table(ctx.scene.materials, geo.material_names).opacity[geo.face_material]
    fb = VISIBILITY["abuffer"](geo, r.camera, r.record.get("front_mask"), r.plan.samples,
                               opacity=op if (op < 1).any() else None,
                               pattern=r.plan.sample_pattern)
    return fb.lists, fb.stats, (f"the plan ran {r.plan.visibility_run} (identical image); "
                                f"the lists are from a separate A-buffer run")


def edge_pixel(lists) -> tuple[int, int] | None:
    """The most informative pixel to zoom on; None when no list has a fragment.

    In order of preference: several fragments, one of them covering only some of the
    samples; several fragments; a partial coverage mask; then, where every list holds one
    fully covering fragment (one sample per pixel, opaque surfaces), a silhouette pixel:
    its fragment's face differs from a neighbour's (or a neighbour sees nothing). Among
    the preferred ones: the most fragments, then the nearest the image centre.
    """
    h, w, s = lists.height, lists.width, lists.samples
    lengths = np.diff(lists.pixel_start)
    if not len(lists.frag_mask):
        return None
    full = _full_mask(s)
    pix = np.repeat(np.arange(w * h), lengths)
    partial = np.zeros(w * h, bool)
    partial[pix[lists.frag_mask != full]] = True
    several = lengths >= 2
    for cand in (several & partial, several, partial, _silhouette(lists, lengths),
                 lengths > 0):
        if cand.any():
            break
    cand = np.flatnonzero(cand)
    best = cand[lengths[cand] == lengths[cand].max()]
    i, j = np.divmod(best, w)
    k = np.argmin((i - h / 2) ** 2 + (j - w / 2) ** 2)
    return int(i[k]), int(j[k])


def _silhouette(lists, lengths) -> np.ndarray:
    """(H*W,) bool: covered pixels whose first fragment's face differs from a 4-neighbour's
    (-1 where a neighbour's list is empty)."""
    h, w = lists.height, lists.width
    face = np.full(h * w, -1, np.int64)
    covered = lengths > 0
    face[covered] = lists.frag_face[lists.pixel_start[:-1][covered]]
    face = np.pad(face.reshape(h, w), 1, constant_values=-2)   # the border: not a neighbour
    mid = face[1:-1, 1:-1]
    edge = np.zeros((h, w), bool)
    for nb in (face[:-2, 1:-1], face[2:, 1:-1], face[1:-1, :-2], face[1:-1, 2:]):
        edge |= (nb != -2) & (nb != mid)
    return (edge & (mid >= 0)).reshape(-1)


def _full_mask(s: int) -> np.uint64:
    """The coverage mask of a fragment covering all ``s`` samples."""
    return np.uint64((1 << s) - 1) if s < 64 else np.uint64(0xFFFFFFFFFFFFFFFF)


def _trivial(lists) -> bool:
    """Whether every list holds at most one fragment, covering every sample."""
    return bool(np.diff(lists.pixel_start).max(initial=0) <= 1
                and (lists.frag_mask == _full_mask(lists.samples)).all())


def explain_part(ctx):
    """The A-buffer figures and their numbers.

    Returns
    -------
    figures : dict
        ``abuffer_fragments`` and ``abuffer_zoom``.
    numbers : dict
        ``fragments`` (summed list lengths), ``run_fragments`` / ``fragments_built`` (the
        method's counters), ``max_list_length``, ``zoom`` (pixel, its fragments front to
        back: face, NDC z, mask bits, and the composited RGB), ``note``, ``trivial``
        (what the figures say when every list holds one fully covering fragment, else
        None; the zoom then shows a silhouette pixel).
    """
    from matplotlib.patches import Rectangle

    r = ctx.result
    lists, stats, note = fragment_lists(ctx)
    lengths = lists.list_lengths()
    h, w = lengths.shape
    fig, (ax,) = new_figure(6, 6 * h / w + 0.8)
    im = show_image(ax, lengths, f"A-buffer: {lists.n_fragments} fragments in the lists",
                    cmap="magma", vmin=0, vmax=max(1, int(lengths.max(initial=0))))
    fig.colorbar(im, ax=ax, shrink=0.8, label="fragments per pixel")
    s = lists.samples
    trivial = (TRIVIAL.format(s=f"{s} sample" + ("s" if s > 1 else "")) if _trivial(lists)
               else None)
    if trivial:
        ax.set_xlabel(f"{stats.get('fragments_built')} fragments built, the hidden ones "
                      f"dropped.\n{trivial}", fontsize=7)
    px = edge_pixel(lists)
    if px is not None:
        ax.add_patch(Rectangle((px[1], px[0]), 1, 1, fill=False, ec="cyan", lw=1.5))
    frag_png = png_bytes(fig)

    zoom = None
    fig, (a, b, c) = new_figure(11, 4.2, ncols=3)
    if px is not None:
        i, j = px
        p = i * w + j
        sl = slice(int(lists.pixel_start[p]), int(lists.pixel_start[p + 1]))
        off = lists.tris.offsets
        frags = [{"face": int(f), "object": r.geometry.object_names[
                      int(r.geometry.face_object[f])], "z": float(z),
                  "mask": format(int(m), f"0{s}b")[::-1],
                  "samples_covered": int(bin(int(m)).count("1"))}
                 for f, z, m in zip(lists.frag_face[sl], lists.frag_z[sl], lists.frag_mask[sl])]
        rgb = [float(x) for x in r.image[i, j]]
        zoom = {"pixel": [i, j], "samples": s,
                "mask_bit_order": "bit s = sample s (row-major over the sample grid)",
                "fragments_front_to_back": frags, "composited_rgb": rgb}
        r0, r1, c0, c1 = max(0, i - 4), min(h, i + 5), max(0, j - 4), min(w, j + 5)
        show_image(a, srgb_image(r.image)[r0:r1, c0:c1],
                   f"{'silhouette ' if trivial else ''}pixel ({i}, {j}) and around")
        a.add_patch(Rectangle((j - c0, i - r0), 1, 1, fill=False, ec="cyan", lw=2))
        colours = [f"C{k % 10}" for k in range(len(frags))]
        b.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec="k"))
        for k, fr in enumerate(frags):
            bits = [bit == "1" for bit in fr["mask"]]
            for q in range(s):
                if bits[q]:
                    b.scatter(off[q, 0] + 0.02 * k, off[q, 1] + 0.02 * k, s=60 - 8 * min(k, 5),
                              color=colours[k], zorder=3 + len(frags) - k)
        b.scatter(off[:, 0], off[:, 1], s=8, facecolors="none", edgecolors="k", zorder=10)
        b.set_xlim(-0.05, 1.05)
        b.set_ylim(1.05, -0.05)
        b.set_aspect("equal")
        b.set_title(f"{s} samples; dots: fragments covering them", fontsize=9)
        c.axis("off")
        lines = [f"front to back ({len(frags)} fragments):"]
        for k, fr in enumerate(frags[:12]):
            lines.append(f"C{k % 10}  face {fr['face']} ({fr['object']}) z={fr['z']:.5f}\n"
                         f"     mask {fr['mask']}  ({fr['samples_covered']}/{s})")
        lines.append(f"composited (linear RGB): {rgb[0]:.3f} {rgb[1]:.3f} {rgb[2]:.3f}")
        c.text(0, 1, "\n".join(lines), va="top", family="monospace", fontsize=7)
        c.add_patch(Rectangle((0.75, 0.02), 0.2, 0.2, transform=c.transAxes,
                              color=srgb_image(r.image[i:i + 1, j:j + 1])[0, 0] / 255.0))
    if trivial:
        fig.suptitle(trivial, fontsize=8)
    zoom_png = png_bytes(fig)
    numbers = {"fragments": int(lengths.sum()), "run_fragments": stats.get("fragments"),
               "fragments_built": stats.get("fragments_built"),
               "max_list_length": int(lengths.max(initial=0)), "zoom": zoom, "note": note,
               "trivial": trivial}
    return {"abuffer_fragments": ("abuffer_fragments.png", frag_png),
            "abuffer_zoom": ("abuffer_zoom.png", zoom_png)}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the A-buffer figures."""
    return f"{numbers['fragments']} fragments" if name == "abuffer_fragments" else ""
