"""A-buffer figures (section 5.1, method 3): fragments per pixel, and a zoom on an edge pixel
showing each fragment's coverage-mask bits and the composited result."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image, srgb_image

__all__ = ["explain_part", "fragment_lists", "edge_pixel", "describe"]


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
                               opacity=op if (op < 1).any() else None)
    return fb.lists, fb.stats, (f"the plan ran {r.plan.visibility_run} (identical image); "
                                f"the lists are from a separate A-buffer run")


def edge_pixel(lists) -> tuple[int, int] | None:
    """An edge pixel: among pixels with the most fragments, one where a fragment covers only
    some of the samples (nearest the image centre); None when there is none."""
    s = lists.samples
    full = np.uint64((1 << s) - 1) if s < 64 else np.uint64(0xFFFFFFFFFFFFFFFF)
    partial = lists.frag_mask != full
    n = len(lists.frag_mask)
    if not n:
        return None
    pix = np.repeat(np.arange(lists.width * lists.height), np.diff(lists.pixel_start))
    has_partial = np.zeros(lists.width * lists.height, bool)
    has_partial[pix[partial]] = True
    lengths = np.diff(lists.pixel_start)
    cand = np.flatnonzero(has_partial & (lengths >= 2))
    if not len(cand):
        cand = np.flatnonzero(has_partial)
    if not len(cand):
        cand = np.flatnonzero(lengths > 0)
    best = cand[lengths[cand] == lengths[cand].max()]
    i, j = np.divmod(best, lists.width)
    k = np.argmin((i - lists.height / 2) ** 2 + (j - lists.width / 2) ** 2)
    return int(i[k]), int(j[k])


def explain_part(ctx):
    """The A-buffer figures and their numbers.

    Returns
    -------
    figures : dict
        ``abuffer_fragments`` and ``abuffer_zoom``.
    numbers : dict
        ``fragments`` (summed list lengths), ``run_fragments`` / ``fragments_built`` (the
        method's counters), ``max_list_length``, ``zoom`` (pixel, its fragments front to
        back: face, NDC z, mask bits, and the composited RGB), ``note``.
    """
    from matplotlib.patches import Rectangle

    from renderlab.raster.samples import sample_offsets

    r = ctx.result
    lists, stats, note = fragment_lists(ctx)
    lengths = lists.list_lengths()
    h, w = lengths.shape
    fig, (ax,) = new_figure(6, 6 * h / w + 0.8)
    im = show_image(ax, lengths, f"A-buffer: {lists.n_fragments} fragments in the lists",
                    cmap="magma", vmin=0, vmax=max(1, int(lengths.max(initial=0))))
    fig.colorbar(im, ax=ax, shrink=0.8, label="fragments per pixel")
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
        s = lists.samples
        off = sample_offsets(s)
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
        show_image(a, srgb_image(r.image)[r0:r1, c0:c1], f"pixel ({i}, {j}) and around")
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
    zoom_png = png_bytes(fig)
    numbers = {"fragments": int(lengths.sum()), "run_fragments": stats.get("fragments"),
               "fragments_built": stats.get("fragments_built"),
               "max_list_length": int(lengths.max(initial=0)), "zoom": zoom, "note": note}
    return {"abuffer_fragments": ("abuffer_fragments.png", frag_png),
            "abuffer_zoom": ("abuffer_zoom.png", zoom_png)}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the A-buffer figures."""
    return f"{numbers['fragments']} fragments" if name == "abuffer_fragments" else ""
