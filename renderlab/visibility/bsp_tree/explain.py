"""BSP-tree figure: the partition, as the outlines of the tree's pieces over the rendered
image coloured by the depth of their node, beside the painting order (which step of the
back-to-front walk left each pixel's visible surface)."""

from __future__ import annotations

import numpy as np

from renderlab.draw import new_figure, png_bytes, show_image, srgb_image

__all__ = ["explain_part", "describe", "piece_outlines"]


def piece_outlines(tree, camera, faces=None):
    """Raster outlines of the tree's pieces.

    Parameters
    ----------
    tree : renderlab.visibility.bsp_tree.tree.BspTree
    camera : CameraModel
    faces : array of int, optional
        Only the pieces of these faces (the ones drawn after culling); default all.

    Returns
    -------
    outlines : list of (k + 1, 2) float64
        Closed raster polylines; pieces with a corner at or behind the eye's plane
        (perspective) are left out, since they cannot be drawn without clipping.
    depths : (n,) int
        Tree depth of each outline's node.
    """
    keep = None if faces is None else set(int(f) for f in faces)
    outlines, depths = [], []
    for face, depth, corners in tree.pieces():
        if keep is not None and face not in keep:
            continue
        p = camera.to_raster(np.asarray(corners, np.float64))
        if (camera.perspective and not (p[:, 2] > 0).all()) or not np.isfinite(p).all():
            continue
        outlines.append(np.vstack([p[:, :2], p[:1, :2]]))
        depths.append(depth)
    return outlines, np.asarray(depths, np.int64)


def explain_part(ctx):
    """The partition figure and its numbers.

    Returns
    -------
    figures : dict
        ``bsp_partition``: (file name, PNG bytes).
    numbers : dict
        ``nodes``, ``depth``, ``pieces``, ``splits``, ``faces`` (the tree), ``coplanar``
        (pieces sharing a node with its splitter), ``steps`` (nodes painted),
        ``samples_painted`` (paints, overdraw included), ``visible_samples`` and
        ``build_s`` (the tree's build time).
    """
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection

    r = ctx.result
    rec = r.record
    tree = rec["tree"]
    st = r.stats["visibility"]
    step = np.asarray(rec["paint_step"])
    h, w = step.shape
    outlines, depths = piece_outlines(tree, r.camera, rec["listed_faces"])
    fig, axes = new_figure(11, 5.5 * h / w + 1.4, ncols=2)
    show_image(axes[0], srgb_image(r.image),
               f"{len(outlines)} pieces of the drawn faces, by tree depth")
    top = max(1, int(tree.depth))
    if outlines:
        lines = LineCollection(outlines, cmap="viridis", linewidths=0.6)
        lines.set_array(depths.astype(np.float64))
        lines.set_clim(1, top)
        axes[0].add_collection(lines)
        fig.colorbar(lines, ax=axes[0], shrink=0.8, label="depth of the piece's node")
    shown = np.ma.masked_less(step, 0)
    im = show_image(axes[1], shown,
                    f"painting order: {rec['steps']} nodes, back to front",
                    cmap=colormaps["magma"].with_extremes(bad="0.9"),
                    vmin=0, vmax=max(1, rec["steps"] - 1))
    fig.colorbar(im, ax=axes[1], shrink=0.8, label="step that painted the visible piece")
    coplanar = tree.n_pieces - int((tree.node_face >= 0).sum())
    fig.suptitle(f"BSP tree: {tree.n_nodes} nodes, depth {tree.depth}, {tree.n_pieces} "
                 f"pieces from {len(tree.normals)} faces ({tree.splits} splits)",
                 fontsize=10)
    numbers = {"nodes": int(tree.n_nodes), "depth": int(tree.depth),
               "pieces": int(tree.n_pieces), "splits": int(tree.splits),
               "faces": int(len(tree.normals)), "coplanar": int(coplanar),
               "steps": int(rec["steps"]), "samples_painted": int(st["samples_painted"]),
               "visible_samples": int((r.fragments.prim >= 0).sum()),
               "build_s": float(tree.seconds)}
    return {"bsp_partition": ("bsp_partition.png", png_bytes(fig))}, numbers


def describe(numbers: dict, name: str) -> str:
    """The printed line's words on the partition figure."""
    if name != "bsp_partition":
        return ""
    return (f"{numbers['pieces']} pieces from {numbers['faces']} faces "
            f"({numbers['splits']} splits), tree depth {numbers['depth']}")
