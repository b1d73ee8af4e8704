"""Triangle setup: Geometry -> clip space -> screen-space triangles, binned into bands.

The stage runs in four compiled passes, none of them per-triangle Python:

1. :func:`project_vertices` (parallel over vertices): clip coordinates, outcode, raster
   position ``(x, y)``, NDC ``z``, ``1/w`` and view depth of every mesh vertex, once.
2. :func:`classify_faces` (parallel over chunks of faces): each face is culled (by
   ``front_mask``), rejected (all vertices outside one plane or one side of the viewport),
   sent to the clipper (a vertex outside the near, far or guard-band planes), dropped as
   empty (zero screen area, or no sample point inside its bounding box) or drawn directly;
   drawn faces count into a per-(chunk, band) histogram.
3. :func:`clip_faces` (serial; only the few faces that need it): Sutherland-Hodgman in
   homogeneous clip space (:mod:`renderlab.raster.clip`), fan-triangulated; each
   sub-triangle's vertices carry their barycentric coordinates in the ORIGINAL triangle.
4. :func:`renderlab.raster.rasterize.fill_bins`: per band, the list of triangles whose
   sample bounding box overlaps it, in submission (face) order, sub-triangles in place of
   their parent.

A triangle reference ``ref`` is a face index when ``ref >= 0`` and the sub-triangle
``-ref - 2`` otherwise (-1 marks an empty sample in the rasterizer).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for
from renderlab.raster.clip import MAX_POLY, NCOMP, OUT_CLIP, clip_triangle, outcode
from renderlab.raster.samples import sample_offsets
from renderlab.tolerances import TOL

__all__ = ["ScreenTriangles", "prepare", "project_vertices", "classify_faces", "clip_faces",
           "canonical_area2", "sample_bbox", "triangle_bbox", "triangle_sample_box",
           "CULLED", "OUTSIDE", "CLIP", "EMPTY", "DRAW"]

#: Face status codes written by :func:`classify_faces`.
CULLED, OUTSIDE, CLIP, EMPTY, DRAW = 0, 1, 2, 3, 4
_NSTATUS = 5

#: Target number of samples in one band's depth buffer (fits in L2 with its id buffer).
_BAND_SAMPLES = 32768


@njit(cache=True)
def clip_coords(m, px, py, pz):
    """World point -> clip coordinates (x, y, z, w) with the (4, 4) matrix ``m``."""
    x = m[0, 0] * px + m[0, 1] * py + m[0, 2] * pz + m[0, 3]
    y = m[1, 0] * px + m[1, 1] * py + m[1, 2] * pz + m[1, 3]
    z = m[2, 0] * px + m[2, 1] * py + m[2, 2] * pz + m[2, 3]
    w = m[3, 0] * px + m[3, 1] * py + m[3, 2] * pz + m[3, 3]
    return x, y, z, w


@njit(cache=True)
def to_screen(x, y, z, w, width, height):
    """Clip coordinates (w > 0) -> raster x (column), raster y (row, down), NDC z, 1/w.

    The same arithmetic as ``CameraModel.ndc_to_raster``.
    """
    iw = 1.0 / w
    sx = (x * iw + 1.0) * 0.5 * width
    sy = (1.0 - y * iw) * 0.5 * height
    return sx, sy, z * iw, iw


@njit(cache=True)
def canonical_area2(x0, y0, x1, y1, x2, y2):
    """Twice the signed screen area, as the canonical edge function of v0->v1 at v2.

    The sign convention of the rasterizer's edge functions: inside samples have all three
    edge values of the same sign as this area (positive: clockwise on the raster grid,
    whose y axis points down, i.e. counter-clockwise as seen with y up).
    """
    sw = (x0 > x1) | ((x0 == x1) & (y0 > y1))
    ax = x1 if sw else x0
    ay = y1 if sw else y0
    dx = (x0 - x1) if sw else (x1 - x0)
    dy = (y0 - y1) if sw else (y1 - y0)
    r = dx * (y2 - ay) - dy * (x2 - ax)
    return -r if sw else r


@njit(cache=True)
def sample_bbox(xmin, xmax, ymin, ymax, oxmin, oxmax, oymin, oymax, width, height):
    """Pixel rows/columns whose samples may lie in [xmin, xmax] x [ymin, ymax].

    Sample s of pixel (i, j) sits at (j + ox[s], i + oy[s]). Returns ``(i0, i1, j0, j1)``,
    inclusive and clamped to the image; empty when ``i0 > i1`` or ``j0 > j1`` (also for
    NaN input).
    """
    if not (xmax >= xmin and ymax >= ymin):
        return 0, -1, 0, -1
    j0 = max(np.ceil(xmin - oxmax), 0.0)
    j1 = min(np.floor(xmax - oxmin), width - 1.0)
    i0 = max(np.ceil(ymin - oymax), 0.0)
    i1 = min(np.floor(ymax - oymin), height - 1.0)
    if j0 > j1 or i0 > i1:
        return 0, -1, 0, -1
    return int(i0), int(i1), int(j0), int(j1)


@njit(cache=True)
def triangle_bbox(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin, oymax, width, height):
    """:func:`sample_bbox` of the triangle with raster corners ``(x0, y0), (x1, y1),
    (x2, y2)``."""
    return sample_bbox(min(x0, min(x1, x2)), max(x0, max(x1, x2)),
                       min(y0, min(y1, y2)), max(y0, max(y1, y2)),
                       oxmin, oxmax, oymin, oymax, width, height)


@njit(cache=True)
def triangle_sample_box(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin, oymax, width, height):
    """:func:`triangle_bbox`, and empty (``i0 > i1``) when the triangle's canonical area is
    zero (it covers no sample)."""
    if canonical_area2(x0, y0, x1, y1, x2, y2) == 0.0:
        return 0, -1, 0, -1
    return triangle_bbox(x0, y0, x1, y1, x2, y2, oxmin, oxmax, oymin, oymax, width, height)


@njit(cache=True, parallel=True)
def project_vertices(vertices, m, drow, width, height, guard, scr, attr):
    """Project every vertex once.

    Parameters
    ----------
    vertices : (nv, 3) float64
        World positions.
    m : (4, 4) float64
        World -> clip matrix.
    drow : (4,) float64
        View depth as an affine function of the world point (``-view_matrix[2]``).
    width, height : int
    guard : float
        Guard-band factor.
    scr : (nv, 4) float64
        Out: raster x, raster y, NDC z (zeros where w <= 0: such vertices always clip) and
        the outcode (see :mod:`renderlab.raster.clip`) as a float, one 32-byte record per
        vertex so that the face passes touch one cache line per vertex.
    attr : (nv, 2) float64
        Out: 1/w, view depth.
    """
    for v in prange(vertices.shape[0]):
        px, py, pz = vertices[v, 0], vertices[v, 1], vertices[v, 2]
        x, y, z, w = clip_coords(m, px, py, pz)
        scr[v, 3] = outcode(x, y, z, w, guard)
        attr[v, 1] = drow[0] * px + drow[1] * py + drow[2] * pz + drow[3]
        if w > 0.0:
            sx, sy, zn, iw = to_screen(x, y, z, w, width, height)
            scr[v, 0] = sx
            scr[v, 1] = sy
            scr[v, 2] = zn
            attr[v, 0] = iw
        else:
            scr[v, 0] = 0.0
            scr[v, 1] = 0.0
            scr[v, 2] = 0.0
            attr[v, 0] = 0.0


@njit(cache=True, parallel=True)
def classify_faces(faces, scr, mask, use_mask, width, height, obounds, band_h, nchunks,
                   nthreads, status, bands, hist, counts):
    """Classify every face and count drawn faces per (chunk, band).

    Parameters
    ----------
    faces : (nf, 3) int32
    scr : (nv, 4) float64
        From :func:`project_vertices` (x, y, NDC z, outcode).
    mask : (nf,) bool
        Front-facing mask; ignored unless ``use_mask``.
    use_mask : bool
    width, height : int
    obounds : (4,) float64
        Sample offset bounds (min dx, max dx, min dy, max dy).
    band_h : int
        Rows per band.
    nchunks, nthreads : int
        Faces are split into ``nchunks`` contiguous chunks, chunk ``c`` done by thread
        ``c % nthreads``.
    status : (nf,) int8
        Out: CULLED, OUTSIDE, CLIP, EMPTY or DRAW.
    bands : (nf, 2) int32
        Out: first and last band of drawn faces.
    hist : (nchunks, nbands) int64
        Out (zeroed by the caller): drawn faces per chunk and band.
    counts : (nchunks, 5) int64
        Out (zeroed by the caller): faces per chunk and status.
    """
    nf = faces.shape[0]
    csize = (nf + nchunks - 1) // nchunks
    oxmin, oxmax, oymin, oymax = obounds[0], obounds[1], obounds[2], obounds[3]
    nbands = hist.shape[1]
    for t in prange(nthreads):
        # thread-local counters: no false sharing of hist / counts cache lines
        lh = np.zeros(nbands, np.int64)
        lc = np.zeros(_NSTATUS, np.int64)
        for c in range(t, nchunks, nthreads):
            lh[:] = 0
            lc[:] = 0
            for f in range(c * csize, min(nf, (c + 1) * csize)):
                st = DRAW
                if use_mask and not mask[f]:
                    st = CULLED
                else:
                    v0, v1, v2 = faces[f, 0], faces[f, 1], faces[f, 2]
                    c0, c1, c2 = int(scr[v0, 3]), int(scr[v1, 3]), int(scr[v2, 3])
                    if c0 & c1 & c2:
                        st = OUTSIDE
                    elif (c0 | c1 | c2) & OUT_CLIP:
                        st = CLIP
                    else:
                        x0, y0 = scr[v0, 0], scr[v0, 1]
                        x1, y1 = scr[v1, 0], scr[v1, 1]
                        x2, y2 = scr[v2, 0], scr[v2, 1]
                        i0, i1, j0, j1 = triangle_bbox(x0, y0, x1, y1, x2, y2, oxmin, oxmax,
                                                       oymin, oymax, width, height)
                        if i0 > i1 or j0 > j1:
                            st = EMPTY
                        elif canonical_area2(x0, y0, x1, y1, x2, y2) == 0.0:
                            st = EMPTY
                        else:
                            b0 = i0 // band_h
                            b1 = i1 // band_h
                            bands[f, 0] = b0
                            bands[f, 1] = b1
                            for b in range(b0, b1 + 1):
                                lh[b] += 1
                status[f] = st
                lc[st] += 1
            hist[c, :] = lh
            counts[c, :] = lc


@njit(cache=True)
def clip_faces(clip_list, vertices, faces, m, drow, scr, attr, width, height, guard,
               obounds, band_h, chunk_size, sub_face, sub_scr, sub_attr, sub_bary,
               sub_status, sub_bands, hist):
    """Clip the faces in ``clip_list`` and set up their sub-triangles.

    Parameters
    ----------
    clip_list : (k,) int64
        Faces with status CLIP, ascending.
    vertices, faces, m, drow, scr, attr
        As for :func:`project_vertices` / :func:`classify_faces`.
    width, height : int
    guard : float
    obounds : (4,) float64
    band_h, chunk_size : int
        Rows per band; faces per classification chunk (a sub-triangle counts in its
        parent's chunk of ``hist``).
    sub_face : (7 k,) int32
        Out: parent face of each sub-triangle.
    sub_scr : (7 k, 3, 3) float64
        Out: raster x, y and NDC z of each sub-triangle vertex.
    sub_attr : (7 k, 3, 2) float64
        Out: 1/w and view depth of each vertex.
    sub_bary : (7 k, 3, 3) float64
        Out: barycentric coordinates of each vertex in the parent (original) triangle.
    sub_status : (7 k,) int8
        Out: DRAW or EMPTY.
    sub_bands : (7 k, 2) int32
        Out: first and last band.
    hist : (nchunks, nbands) int64
        Updated with the drawn sub-triangles.

    Returns
    -------
    int
        Number of sub-triangles written.
    """
    tri = np.zeros((3, NCOMP))
    poly = np.empty((MAX_POLY, NCOMP))
    ps = np.empty((MAX_POLY, 5))
    oxmin, oxmax, oymin, oymax = obounds[0], obounds[1], obounds[2], obounds[3]
    ns = 0
    for q in range(clip_list.shape[0]):
        f = clip_list[q]
        planes = 0
        for k in range(3):
            v = faces[f, k]
            x, y, z, w = clip_coords(m, vertices[v, 0], vertices[v, 1], vertices[v, 2])
            tri[k, 0] = x
            tri[k, 1] = y
            tri[k, 2] = z
            tri[k, 3] = w
            tri[k, 4:7] = 0.0
            tri[k, 4 + k] = 1.0
            tri[k, 7] = attr[v, 1]
            tri[k, 8] = v
            planes |= int(scr[v, 3])
        n = clip_triangle(tri, planes & OUT_CLIP, guard, poly)
        if n < 3:
            continue
        for k in range(n):
            vid = int(poly[k, 8])
            if vid >= 0:
                # an original vertex: reuse its projection bit for bit (shared edges)
                ps[k, 0] = scr[vid, 0]
                ps[k, 1] = scr[vid, 1]
                ps[k, 2] = scr[vid, 2]
                ps[k, 3] = attr[vid, 0]
            else:
                sx, sy, zn, iw = to_screen(poly[k, 0], poly[k, 1], poly[k, 2], poly[k, 3],
                                           width, height)
                ps[k, 0] = sx
                ps[k, 1] = sy
                ps[k, 2] = zn
                ps[k, 3] = iw
            ps[k, 4] = poly[k, 7]
        for t in range(1, n - 1):
            idx = (0, t, t + 1)
            for k in range(3):
                r = idx[k]
                sub_scr[ns, k, 0] = ps[r, 0]
                sub_scr[ns, k, 1] = ps[r, 1]
                sub_scr[ns, k, 2] = ps[r, 2]
                sub_attr[ns, k, 0] = ps[r, 3]
                sub_attr[ns, k, 1] = ps[r, 4]
                sub_bary[ns, k, 0] = poly[r, 4]
                sub_bary[ns, k, 1] = poly[r, 5]
                sub_bary[ns, k, 2] = poly[r, 6]
            sub_face[ns] = f
            x0, y0 = sub_scr[ns, 0, 0], sub_scr[ns, 0, 1]
            x1, y1 = sub_scr[ns, 1, 0], sub_scr[ns, 1, 1]
            x2, y2 = sub_scr[ns, 2, 0], sub_scr[ns, 2, 1]
            i0, i1, j0, j1 = triangle_sample_box(x0, y0, x1, y1, x2, y2,
                                                 oxmin, oxmax, oymin, oymax, width, height)
            if i0 > i1 or j0 > j1:
                sub_status[ns] = EMPTY
            else:
                sub_status[ns] = DRAW
                b0 = i0 // band_h
                b1 = i1 // band_h
                sub_bands[ns, 0] = b0
                sub_bands[ns, 1] = b1
                c = f // chunk_size
                for b in range(b0, b1 + 1):
                    hist[c, b] += 1
            ns += 1
    return ns


@dataclass(frozen=True)
class ScreenTriangles:
    """Screen-space triangles ready for :func:`renderlab.raster.rasterize.rasterize`.

    Attributes
    ----------
    width, height : int
        Image size.
    offsets : (S, 2) float64
        Sample offsets from the pixel's top-left corner.
    faces : (nf, 3) int32
        Original faces (C-contiguous).
    scr : (nv, 4) float64
        Raster x, raster y, NDC z, outcode per vertex.
    attr : (nv, 2) float64
        1/w and view depth per vertex.
    status : (nf,) int8
        Per-face status (CULLED, OUTSIDE, CLIP, EMPTY, DRAW).
    bands : (nf, 2) int32
        First/last band of DRAW faces (undefined elsewhere).
    sub_face : (m,) int32
        Parent face of each sub-triangle made by clipping.
    sub_scr : (m, 3, 3) float64
    sub_attr : (m, 3, 2) float64
    sub_bary : (m, 3, 3) float64
        Barycentrics of the sub-triangle vertices in the parent triangle.
    sub_status : (m,) int8
    sub_bands : (m, 2) int32
    band_h, nbands : int
        Rows per band, number of bands.
    nchunks, chunk_size : int
        Face chunking used by the histogram.
    hist : (nchunks, nbands) int64
        Drawn triangles per chunk and band.
    stats : dict
        triangles_in, culled, rejected, clipped, clipped_subtriangles, empty, rasterized.
    """

    width: int
    height: int
    offsets: np.ndarray
    faces: np.ndarray
    scr: np.ndarray
    attr: np.ndarray
    status: np.ndarray
    bands: np.ndarray
    sub_face: np.ndarray
    sub_scr: np.ndarray
    sub_attr: np.ndarray
    sub_bary: np.ndarray
    sub_status: np.ndarray
    sub_bands: np.ndarray
    band_h: int
    nbands: int
    nchunks: int
    chunk_size: int
    hist: np.ndarray
    stats: dict = field(default_factory=dict)


def band_height(width: int, height: int, samples: int) -> int:
    """Rows per band: about ``_BAND_SAMPLES`` samples, at least 1 row."""
    return int(max(1, min(height, _BAND_SAMPLES // max(1, width * samples))))


def prepare(geometry, camera, front_mask=None, samples: int = 1,
            pattern: str = "grid") -> ScreenTriangles:
    """Project, cull, classify, clip and bin a Geometry for one camera.

    Parameters
    ----------
    geometry : renderlab.scene.geometry.Geometry
        World-space mesh (``vertices`` (nv, 3), ``faces`` (nf, 3)).
    camera : renderlab.scene.camera.CameraModel
    front_mask : (nf,) bool or None
        Faces to keep (True); None keeps all (no culling).
    samples : int
        Samples per pixel (see :func:`renderlab.raster.samples.sample_offsets`).
    pattern : {"grid", "stratified", "halton"}
        Where they lie in the pixel (``render.sample_pattern``).

    Returns
    -------
    ScreenTriangles
    """
    nv, nf = len(geometry.vertices), len(geometry.faces)
    with threads_for(max(nv, nf)):  # one thread for small meshes (no pause per kernel)
        return _prepare(geometry, camera, front_mask, samples, pattern)


def _prepare(geometry, camera, front_mask, samples, pattern) -> ScreenTriangles:
    width, height = int(camera.width), int(camera.height)
    offsets = sample_offsets(samples, pattern)
    obounds = np.array([offsets[:, 0].min(), offsets[:, 0].max(),
                        offsets[:, 1].min(), offsets[:, 1].max()])
    vertices = np.ascontiguousarray(geometry.vertices, np.float64)
    faces = np.ascontiguousarray(geometry.faces, np.int32)
    nv, nf = len(vertices), len(faces)
    m = np.ascontiguousarray(camera.clip_matrix(), np.float64)
    drow = np.ascontiguousarray(-camera.view_matrix()[2], np.float64)
    guard = float(TOL.guard_band)

    scr = np.empty((nv, 4))
    attr = np.empty((nv, 2))
    if nv:
        project_vertices(vertices, m, drow, width, height, guard, scr, attr)

    band_h = band_height(width, height, samples)
    nbands = (height + band_h - 1) // band_h
    nthreads = numba.get_num_threads()
    nchunks = max(1, min(8 * nthreads, nf))
    chunk_size = max(1, (nf + nchunks - 1) // nchunks)
    if front_mask is None:
        use_mask, mask = False, np.ones(0, np.bool_)
    else:
        mask = np.ascontiguousarray(front_mask, np.bool_)
        if mask.shape != (nf,):
            raise ValueError(f"front_mask must have shape ({nf},), got {mask.shape}")
        use_mask = True
    status = np.empty(nf, np.int8)
    bands = np.empty((nf, 2), np.int32)
    hist = np.zeros((nchunks, nbands), np.int64)
    counts = np.zeros((nchunks, _NSTATUS), np.int64)
    if nf:
        classify_faces(faces, scr, mask, use_mask, width, height, obounds, band_h,
                       nchunks, nthreads, status, bands, hist, counts)
    counts = counts.sum(axis=0)

    nclip = int(counts[CLIP])
    cap = 7 * nclip
    sub_face = np.empty(cap, np.int32)
    sub_scr = np.empty((cap, 3, 3))
    sub_attr = np.empty((cap, 3, 2))
    sub_bary = np.empty((cap, 3, 3))
    sub_status = np.empty(cap, np.int8)
    sub_bands = np.empty((cap, 2), np.int32)
    ns = 0
    if nclip:
        clip_list = np.flatnonzero(status == CLIP)
        ns = clip_faces(clip_list, vertices, faces, m, drow, scr, attr, width, height,
                        guard, obounds, band_h, chunk_size, sub_face, sub_scr, sub_attr,
                        sub_bary, sub_status, sub_bands, hist)
    sub_drawn = int((sub_status[:ns] == DRAW).sum())
    stats = {
        "triangles_in": nf,
        "culled": int(counts[CULLED]),
        "rejected": int(counts[OUTSIDE]),
        "clipped": nclip,
        "clipped_subtriangles": int(ns),
        "empty": int(counts[EMPTY]) + int(ns) - sub_drawn,
        "rasterized": int(counts[DRAW]) + sub_drawn,
    }
    return ScreenTriangles(
        width=width, height=height, offsets=offsets, faces=faces, scr=scr, attr=attr,
        status=status, bands=bands, sub_face=sub_face[:ns], sub_scr=sub_scr[:ns],
        sub_attr=sub_attr[:ns], sub_bary=sub_bary[:ns], sub_status=sub_status[:ns],
        sub_bands=sub_bands[:ns], band_h=band_h, nbands=nbands, nchunks=nchunks,
        chunk_size=chunk_size, hist=hist, stats=stats)


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
