"""The depth-buffer method as the course states it (section 5.1.2), in plain Python.

This is the readable version, beside the compiled :mod:`.kernel`; both give the same
FragmentBuffer, sample for sample and bit for bit (the method's tests compare them). It is
slow (a Python loop over every sample of every surface), so use it on small images::

    renderlab render scene.yaml render.zbuffer.implementation=reference \\
        image.width=64 image.height=48

The chapter's steps, with each screen-space triangle of
:func:`renderlab.raster.triangles.triangle_list` as one surface:

1. **Initialize** "all positions in the depth buffer" to the farthest depth and "the
   refresh buffer ... to the background" (here: no surface, -1).
2. **Process each surface listed in the polygon tables**, one scan line at a time,
   "calculating the depth (z-value) at each (x, y)" sample it covers. Whether it covers
   the sample is the raster core's inside test (:func:`renderlab.raster.core.covers`: every
   edge value positive, or zero on a top-left edge), its depth the plane's there
   (:func:`renderlab.raster.core.depth_at`, the screen-affine depth the course's
   ``z' = z - A/C`` steps through).
3. **Compare the calculated depth to the value previously stored**: if the new surface is
   nearer, store its depth and put the surface in the refresh buffer at that position.

renderlab keeps NDC z, which grows away from the viewer, where the course's z grows
towards it: the buffer starts at +inf instead of 0 and the *smaller* value is the nearer.
The test is strict, so on equal depth the surface processed first stays. The refresh
buffer holds the surface, not yet its intensity: its view depth and perspective-correct
barycentrics at each sample are computed as every method's are,
:func:`renderlab.raster.triangles.fragments_from_ids`, and shading comes later.
"""

from __future__ import annotations

import numpy as np

from renderlab.raster.core import covers, depth_at, table_of
from renderlab.raster.setup import sample_bbox
from renderlab.raster.triangles import fragments_from_ids, triangle_list

__all__ = ["depth_buffer"]

_covers, _depth_at, _sample_bbox = covers.py_func, depth_at.py_func, sample_bbox.py_func


def samples_of_surface(tris, t):
    """The (row, column, sample) positions of the samples in surface ``t``'s bounding box
    (the only ones it can cover), as the rasterizer bounds them."""
    xy, offsets = tris.xy[t], tris.offsets
    i0, i1, j0, j1 = _sample_bbox(xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(),
                                  xy[:, 1].max(), offsets[:, 0].min(), offsets[:, 0].max(),
                                  offsets[:, 1].min(), offsets[:, 1].max(), tris.width,
                                  tris.height)
    for i in range(i0, i1 + 1):                 # one scan line at a time
        for s, (dx, dy) in enumerate(offsets):
            for j in range(j0, j1 + 1):
                yield i, j, s, j + dx, i + dy


def depth_buffer(geometry, camera, front_mask=None, samples: int = 1, pattern: str = "grid"):
    """The depth buffer's FragmentBuffer, computed as the chapter states the method.

    ``geometry, camera, front_mask, samples``: as every visible-surface method
    (:mod:`renderlab.visibility`).

    Returns
    -------
    FragmentBuffer
        With ``stats``: the setup's counters, ``method``, ``implementation``,
        ``samples_covered`` (inside tests passed), ``samples_written`` (depth buffer
        writes) and ``samples_visible``.
    """
    tris = triangle_list(geometry, camera, front_mask, samples, pattern)
    E, TL, inva, valid, z = table_of(tris)
    shape = (tris.height, tris.width, len(tris.offsets))
    depth = np.full(shape, np.inf)               # 1. the depth buffer: nothing yet
    refresh = np.full(shape, -1, np.int32)       #    the refresh buffer: background
    covered = written = 0
    for t in range(len(tris)):                   # 2. each surface in turn
        if not valid[t]:
            continue                             # zero area: it covers nothing
        for i, j, s, px, py in samples_of_surface(tris, t):
            inside, e0, e1, e2 = _covers(E, TL, t, px, py)
            if not inside:
                continue
            covered += 1
            zt = _depth_at(z, inva, t, e0, e1, e2)
            if zt < depth[i, j, s]:              # 3. nearer than what is stored
                depth[i, j, s] = zt
                refresh[i, j, s] = t
                written += 1
    stats = {"method": "zbuffer", "implementation": "reference",
             "samples_covered": covered, "samples_written": written,
             "samples_visible": int((refresh >= 0).sum())}
    return fragments_from_ids(tris, refresh, stats, reuse_ids=True)
