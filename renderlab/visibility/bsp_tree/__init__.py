"""Binary space partitioning trees (Fuchs, Kedem and Naylor 1980), a visible-surface method
beyond the chapter.

The painter's algorithm needs a depth order, which the depth sort finds anew for every view
with its tests, reorders and splits. A BSP tree finds it once for the scene: each node's
plane divides space into a front and a back half, polygons straddling a plane are split on
it (:mod:`.tree`), and then for ANY eye a walk of the tree gives a back-to-front order:
the half the eye is not in, the node's own polygons, the half the eye is in. Painting in
that order leaves the visible surface on top.

- :mod:`.reference`: the algorithm as stated, plain Python (slow: small scenes and images);
- :mod:`.tree` and :mod:`.kernel`: the same build, walk and painting compiled, the
  painting parallel over bands of rows (the default);
- :mod:`.explain`: the figure, the pieces of the partition by tree depth and the painting
  order.

``render.bsp_tree.implementation: reference`` runs the readable one. Both decide coverage
with the depth buffer's own inside test (:mod:`renderlab.raster.core`) on the listed
triangles, and settle coplanar polygons with its depth and tie rule, so the visible
surface of every sample is the depth buffer's.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from renderlab.registry import Method, MethodOptions, implementation_note

__all__ = ["bsp_tree", "BspTreeOptions", "METHOD"]


class BspTreeOptions(MethodOptions):
    """``render.bsp_tree``."""

    #: kernel: compiled, parallel; reference: the readable plain Python version of the
    #: same algorithm (slow: small scenes and images).
    implementation: Literal["kernel", "reference"] = "kernel"


def bsp_tree(geometry, camera, front_mask=None, samples: int = 1, *,
             implementation: str = "kernel", pattern: str = "grid",
             record: dict | None = None):
    """Find every sample's visible surface by painting the BSP tree back to front.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`); ``implementation``: see :class:`BspTreeOptions`. A
    ``record`` dict (``renderlab explain``) is filled with ``paint_step`` ((H, W) int32: the
    painting step, back to front, that left sample 0 of each pixel, -1 for none), ``steps``
    (nodes painted), ``listed_faces`` (the faces drawn after culling and clipping) and
    ``tree`` (the compiled tree, for its pieces).

    Returns
    -------
    FragmentBuffer
        With ``stats``: the setup's counters, ``method``, ``implementation``,
        ``bsp_nodes``, ``bsp_depth``, ``bsp_pieces``, ``bsp_splits``, ``samples_painted``
        and ``coplanar_ties`` (paints onto a sample a coplanar piece of the same node had
        painted, settled by depth). Counts only: a render's stats do not depend on the
        machine.
    """
    from renderlab._threads import threads_for
    from renderlab.raster.triangles import fragments_from_ids, triangle_list
    from renderlab.visibility.bsp_tree import kernel, reference
    from renderlab.visibility.bsp_tree.tree import face_planes, scene_tree

    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    from renderlab.raster.core import table_of

    E, TL, inva, valid, z = table_of(tris)
    face_start = np.searchsorted(tris.face, np.arange(geometry.n_faces + 1)).astype(np.int64)
    h, w, n = tris.height, tris.width, len(tris.offsets)
    if implementation == "reference":
        root, size = reference.build_tree(geometry.vertices, geometry.faces)
        normals, origins, _ = face_planes(geometry.vertices, geometry.faces)
        order = reference.back_to_front(root, normals, origins, camera)
        ids, painted, (writes, ties) = reference.paint(order, (E, TL, inva, z), tris,
                                                       face_start)
        step, steps = painted[..., 0].copy(), len(order)
        tree = scene_tree(geometry) if record is not None else None
    else:
        tree = scene_tree(geometry)
        size = {"nodes": tree.n_nodes, "depth": tree.depth, "pieces": tree.n_pieces,
                "splits": tree.splits}
        order = np.empty(tree.n_nodes, np.int32)
        steps = kernel.back_to_front(tree.node_face, tree.node_front, tree.node_back,
                                     tree.normals, tree.origins,
                                     np.asarray(camera.eye, np.float64),
                                     np.asarray(camera.forward, np.float64),
                                     bool(camera.perspective), order)
        items = kernel.paint_items(order, tree.node_first, tree.node_count,
                                   tree.node_pieces, tree.piece_face, tree.piece_cut,
                                   tree.cut_d, tree.cut_front, tree.cut_parent, face_start,
                                   valid, np.ascontiguousarray(tris.bary),
                                   np.ascontiguousarray(tris.invw))
        ids = np.empty((h, w, n), np.int32)
        step = np.empty((h, w) if record is not None else (0, 0), np.int32)
        with threads_for(h * w * n):
            writes, ties = kernel.paint(E, TL, inva, z, tris.offsets, w, h, *items,
                                        np.ascontiguousarray(tris.xy), ids, step)
    if record is not None:
        record.update(paint_step=step, steps=int(steps), tree=tree,
                      listed_faces=np.unique(tris.face))
    stats = {"method": "bsp_tree", "implementation": implementation,
             "bsp_nodes": int(size["nodes"]), "bsp_depth": int(size["depth"]),
             "bsp_pieces": int(size["pieces"]), "bsp_splits": int(size["splits"]),
             "samples_painted": int(writes), "coplanar_ties": int(ties)}
    return fragments_from_ids(tris, ids, stats, reuse_ids=True)


METHOD = Method("bsp_tree", "visibility", bsp_tree,
                "BSP tree (Fuchs, Kedem and Naylor): space split by the polygons' planes "
                "once per scene, then painted back to front from the eye (beyond the "
                "chapter)",
                options=BspTreeOptions, produces=frozenset({"record"}),
                needs=frozenset({"sample_pattern"}),
                note=implementation_note("bsp_tree", "the BSP tree painted back to front"),
                figures=("bsp_partition",),
                explain="renderlab.visibility.bsp_tree.explain")
