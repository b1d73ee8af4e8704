"""Shadow rays: how much of each light reaches a surface point, through the scene's BVH.

From a visible point P a ray goes towards each light (a point light's position; for a
parallel source, against the way its light travels, without end). Every face the ray
crosses before the light lets through ``1 - opacity`` of what reaches it, so an opaque
face stops the light and a see-through one dims it; the point's own face is not tested.
The ray leaves from P moved ``TOL.shadow_offset`` of the scene's size along the face
normal, to the side the light is on, so that rounding on P cannot hit the point's own
neighbours at t ~ 0 (shadow acne), and ends the same distance short of a point light.

A light made of many sources (an area light's sub-lights) is one *group*: the point's
visible fraction of the group is the average over its sources of what gets through,
weighted by what each source would add to the diffuse term there (intensity x
attenuation x emitter cosine x N.L, N the shading normal: the interpolated vertex normal,
turned with the face to the eye). For one point or parallel light that is simply whether
(or how much of) it gets through. A source with N.L <= 0 adds nothing and weighs nothing;
where every source does, the fraction is 1 (nothing to take away). A source in front of
the shading normal but behind the face's own plane (a smooth normal tilting past the
terminator) gets its ray from that side of the face, and the point's own object counts as
an occluder: it is the body the surface bounds that stands between.

A ray is first held against the objects' boxes (in scenes of up to :data:`MAX_BOXES`
objects): one that enters none is unblocked with no walk of the tree (on a floor beside a few objects, most rays). The point's own object
is left out where it cannot shadow the point: a plane never shadows itself, and a closed
convex shape never shadows its outside (the segment between two points of its surface
stays inside it). Otherwise the walk is :mod:`renderlab.visibility.ray_casting`'s (the
same boxes and slab test, :func:`~renderlab.visibility.ray_casting.bvh.slab`), stopping
at the first opaque face;
the triangle test is Moller-Trumbore in float64 with closed inequalities, so a ray through
an edge two occluder faces share is stopped by both, never slipping between.
:mod:`renderlab.shadows.reference` is the same decision written plainly, over every face.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from renderlab.visibility.ray_casting.bvh import slab

__all__ = ["group_visibility", "ambient_visibility", "ray_hits_face", "sample_frames_kernel",
           "CHUNK", "MAX_BOXES"]

#: Points per parallel task: each task allocates one BVH walk stack.
CHUNK = 256
#: Scenes of up to this many objects have every ray held against each object's box
#: before the tree is walked.
MAX_BOXES = 32


@njit(cache=True)
def ray_hits_face(ox, oy, oz, dx, dy, dz, tmax, verts, faces, f):
    """Whether the ray ``o + t d``, 0 < t < tmax, crosses face ``f`` (Moller-Trumbore,
    edges and corners included)."""
    i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
    ax, ay, az = verts[i0, 0], verts[i0, 1], verts[i0, 2]
    e1x, e1y, e1z = verts[i1, 0] - ax, verts[i1, 1] - ay, verts[i1, 2] - az
    e2x, e2y, e2z = verts[i2, 0] - ax, verts[i2, 1] - ay, verts[i2, 2] - az
    px = dy * e2z - dz * e2y
    py = dz * e2x - dx * e2z
    pz = dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if det == 0.0:
        return False  # the ray runs in the face's plane: it crosses no area
    inv = 1.0 / det
    sx, sy, sz = ox - ax, oy - ay, oz - az
    u = (sx * px + sy * py + sz * pz) * inv
    if u < 0.0 or u > 1.0:
        return False
    qx = sy * e1z - sz * e1y
    qy = sz * e1x - sx * e1z
    qz = sx * e1y - sy * e1x
    v = (dx * qx + dy * qy + dz * qz) * inv
    if v < 0.0 or u + v > 1.0:
        return False
    t = (e2x * qx + e2y * qy + e2z * qz) * inv
    return 0.0 < t < tmax


@njit(cache=True)
def _transmitted(ox, oy, oz, dx, dy, dz, tmax, own, own_obj, safe, verts, faces, passes,
                 face_obj, obj_lo, obj_hi, lo, hi, left, right, start, count, order, stack):
    """The fraction of light the faces between ``o`` and ``o + tmax d`` let through.

    First the objects' boxes: a ray that enters none of them (its own object's left out
    where that cannot shadow it, ``safe``) is unblocked without a walk of the tree; on a
    floor beside a few objects that is most rays."""
    ix = 1.0 / dx if dx != 0.0 else np.inf
    iy = 1.0 / dy if dy != 0.0 else np.inf
    iz = 1.0 / dz if dz != 0.0 else np.inf
    near = obj_lo.shape[0] > MAX_BOXES  # many objects: the tree's own boxes are faster
    for o in range(obj_lo.shape[0] if not near else 0):
        if safe and o == own_obj:
            continue
        if slab(obj_lo, obj_hi, o, ox, oy, oz, ix, iy, iz) < tmax:
            near = True
            break
    if not near:
        return 1.0
    through = 1.0
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        node = stack[top]
        if slab(lo, hi, node, ox, oy, oz, ix, iy, iz) >= tmax:
            continue
        if left[node] < 0:
            for k in range(start[node], start[node] + count[node]):
                f = order[k]
                if f == own or (safe and face_obj[f] == own_obj):
                    continue
                if ray_hits_face(ox, oy, oz, dx, dy, dz, tmax, verts, faces, f):
                    through *= passes[f]
                    if through == 0.0:
                        return 0.0
        else:
            stack[top] = left[node]
            stack[top + 1] = right[node]
            top += 2
    return through


@njit(cache=True, parallel=True, error_model="numpy")
def group_visibility(pts, nrm, snrm, own, own_obj, safe, points, dirs, verts, faces, passes,
                     face_obj, obj_lo, obj_hi, lo, hi, left, right, start, count, order,
                     stack_size, offset, out):
    """The visible fraction of one light group at each point.

    Parameters
    ----------
    pts : (n, 3) float64
        The points.
    nrm : (n, 3) float64
        Unit face normals, turned to the side the eye sees.
    snrm : (n, 3) float64
        Unit shading normals (interpolated vertex normals, turned with the face), which
        weigh the sources as the shading does.
    own : (n,) int32
        Each point's face (not tested against its own rays).
    own_obj : (n,) int32
        Each point's object.
    safe : (n,) bool
        The point's own object cannot shadow it where a source is in front of the face
        (:func:`renderlab.shadows.stage.object_kinds`): its faces are then not tested.
    points : (np, >= 12) float64
    dirs : (nd, 6) float64
        The group's lights, packed (:func:`renderlab.shading.illumination.pack_lights`).
    verts : (nv, 3) float64
    faces : (nf, 3) int32
    passes : (nf,) float64
        ``1 - opacity`` of each face.
    face_obj : (nf,) int32
    obj_lo, obj_hi : (nobj, 3) float64
        Each object's bounding box, grown by the BVH's pad.
    lo, hi, left, right, start, count, order :
        The BVH (:class:`~renderlab.visibility.ray_casting.bvh.Bvh`).
    stack_size : int
        The BVH's depth plus two.
    offset : float
        How far a ray starts from its point along the normal (world units).
    out : (n,) float64
        Receives the fractions, in [0, 1].

    Returns
    -------
    int
        Rays cast (sources with a positive weight, summed over the points).
    """
    n = pts.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    rays = np.zeros(nchunks, np.int64)
    for c in prange(nchunks):
        stack = np.empty(stack_size, np.int32)
        cast = 0
        for u in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
            nx, ny, nz = nrm[u, 0], nrm[u, 1], nrm[u, 2]
            sx, sy, sz = snrm[u, 0], snrm[u, 1], snrm[u, 2]
            px, py, pz = pts[u, 0], pts[u, 1], pts[u, 2]
            total = 0.0
            lit = 0.0
            for k in range(points.shape[0]):
                lx, ly, lz = points[k, 0] - px, points[k, 1] - py, points[k, 2] - pz
                d2 = lx * lx + ly * ly + lz * lz
                if d2 <= 0.0:
                    continue
                d = math.sqrt(d2)
                lx, ly, lz = lx / d, ly / d, lz / d
                ndl = sx * lx + sy * ly + sz * lz
                if ndl <= 0.0:
                    continue
                # a source behind the face's own plane, lit only by a tilted smooth
                # normal: the ray leaves on that side, and the point's own object (the
                # body the surface bounds) may stand between
                front = nx * lx + ny * ly + nz * lz > 0.0
                side = offset if front else -offset
                w = ndl / (points[k, 6] + points[k, 7] * d + points[k, 8] * d2)
                ex, ey, ez = points[k, 9], points[k, 10], points[k, 11]
                if ex * ex + ey * ey + ez * ez > 0.0:
                    ce = -(ex * lx + ey * ly + ez * lz)
                    if ce <= 0.0:
                        continue
                    w *= ce
                w *= points[k, 3] + points[k, 4] + points[k, 5]
                if w <= 0.0:
                    continue
                ox, oy, oz = px + side * nx, py + side * ny, pz + side * nz
                # the light's distance from the moved origin, shortened by the move
                tx, ty, tz = points[k, 0] - ox, points[k, 1] - oy, points[k, 2] - oz
                dist = math.sqrt(tx * tx + ty * ty + tz * tz)
                # stop short of the light by the same margin, so that a face the light
                # lies on (an emitter's own polygon) does not shadow it
                tmax = dist - offset
                if tmax <= 0.0:
                    continue
                t = _transmitted(ox, oy, oz, tx / dist, ty / dist, tz / dist, tmax, own[u],
                                 own_obj[u], safe[u] and front, verts, faces, passes,
                                 face_obj, obj_lo, obj_hi, lo, hi, left, right, start, count,
                                 order, stack)
                cast += 1
                total += w
                lit += w * t
            for k in range(dirs.shape[0]):
                lx, ly, lz = -dirs[k, 0], -dirs[k, 1], -dirs[k, 2]
                ndl = sx * lx + sy * ly + sz * lz
                w = ndl * (dirs[k, 3] + dirs[k, 4] + dirs[k, 5])
                if ndl <= 0.0 or w <= 0.0:
                    continue
                front = nx * lx + ny * ly + nz * lz > 0.0
                side = offset if front else -offset
                t = _transmitted(px + side * nx, py + side * ny, pz + side * nz, lx, ly,
                                 lz, np.inf, own[u], own_obj[u], safe[u] and front, verts,
                                 faces, passes, face_obj, obj_lo, obj_hi, lo, hi, left, right,
                                 start, count, order, stack)
                cast += 1
                total += w
                lit += w * t
            out[u] = lit / total if total > 0.0 else 1.0
        rays[c] = cast
    return rays.sum()


@njit(cache=True)
def _hash01(a, b):
    """A number in [0, 1) from two integers (a fixed integer hash: the same every run)."""
    h = np.uint64(a) * np.uint64(0x9E3779B97F4A7C15)
    h ^= np.uint64(b) + np.uint64(0x632BE59BD9B4E019)
    h ^= h >> np.uint64(31)
    h *= np.uint64(0xBF58476D1CE4E5B9)
    h ^= h >> np.uint64(27)
    return np.float64(h >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, parallel=True, error_model="numpy")
def ambient_visibility(pts, nrm, own, own_obj, safe, n_rays, distance, verts, faces, passes,
                       face_obj, obj_lo, obj_hi, lo, hi, left, right, start, count, order,
                       stack_size, offset, out):
    """The unoccluded fraction of each point's hemisphere, cosine-weighted, within
    ``distance``: ambient occlusion.

    Ray k of a point goes through the k-th of ``n_rays`` strata of the unit square
    ((k + 1/2) / n across, the golden-ratio sequence along), both shifted by the point's
    own fixed random offset (so neighbouring points' patterns differ and the result is
    the same every run), mapped to the hemisphere about the normal by Malley's method
    (uniform on the disc, lifted): cosine-weighted, so the plain mean of what gets
    through is the cosine-weighted fraction. Parameters as :func:`group_visibility`;
    ``distance`` inf: the whole scene. Returns the rays cast.
    """
    n = pts.shape[0]
    nchunks = (n + CHUNK - 1) // CHUNK
    golden = 0.6180339887498949
    for c in prange(nchunks):
        stack = np.empty(stack_size, np.int32)
        for u in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
            nx, ny, nz = nrm[u, 0], nrm[u, 1], nrm[u, 2]
            # an orthonormal frame about N (Duff et al.'s branchless construction)
            sg = 1.0 if nz >= 0.0 else -1.0
            a = -1.0 / (sg + nz)
            b = nx * ny * a
            tx, ty, tz = 1.0 + sg * nx * nx * a, sg * b, -sg * nx
            bx, by, bz = b, sg + ny * ny * a, -ny
            ox = pts[u, 0] + offset * nx
            oy = pts[u, 1] + offset * ny
            oz = pts[u, 2] + offset * nz
            j1 = _hash01(u, 1)
            j2 = _hash01(u, 2)
            seen = 0.0
            for k in range(n_rays):
                u1 = ((k + 0.5) / n_rays + j1) % 1.0
                u2 = (k * golden + j2) % 1.0
                r = math.sqrt(u1)
                phi = 2.0 * math.pi * u2
                x, y = r * math.cos(phi), r * math.sin(phi)
                zc = math.sqrt(max(0.0, 1.0 - u1))
                dx = x * tx + y * bx + zc * nx
                dy = x * ty + y * by + zc * ny
                dz = x * tz + y * bz + zc * nz
                seen += _transmitted(ox, oy, oz, dx, dy, dz, distance, own[u], own_obj[u],
                                     safe[u], verts, faces, passes, face_obj, obj_lo, obj_hi,
                                     lo, hi, left, right, start, count, order, stack)
            out[u] = seen / n_rays
    return n * n_rays


@njit(cache=True, parallel=True)
def sample_frames_kernel(prim, bary, flat, verts, vnorms, faces, fnorm, face_obj, obj_kind,
                         obj_smooth, perspective, eye, forward, pts, nrm, snrm, own, own_obj,
                         safe):
    """Each covered sample's point, eye-side face normal, shading normal, face, object, and
    whether its own object can shadow it.

    ``prim`` (m,) int32 and ``bary`` (m, 2) float32 are the fragment buffer's, flattened;
    ``flat`` (n,) int64 the covered samples; ``obj_kind`` (nobj,) int8 is 2 for a planar
    object (it never shadows itself), 1 for a closed convex one (it never shadows its
    outside), 0 otherwise; ``vnorms`` (nv, 3) the vertex normals, read for the objects
    ``obj_smooth`` (nobj,) bool marks (the others take the face normal). Outputs are (n, 3)
    float64 (three of them), (n,) int32, (n,) int32, (n,) bool.
    """
    n = flat.shape[0]
    for u in prange(n):
        t = flat[u]
        f = prim[t]
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        b1 = np.float64(bary[t, 0])
        b2 = np.float64(bary[t, 1])
        for c in range(3):
            o = verts[i0, c]
            pts[u, c] = o + b1 * (verts[i1, c] - o) + b2 * (verts[i2, c] - o)
        nx, ny, nz = fnorm[f, 0], fnorm[f, 1], fnorm[f, 2]
        if perspective:
            side = (nx * (eye[0] - verts[i0, 0]) + ny * (eye[1] - verts[i0, 1])
                    + nz * (eye[2] - verts[i0, 2]))
        else:
            side = -(nx * forward[0] + ny * forward[1] + nz * forward[2])
        flip = side < 0.0
        s = -1.0 if flip else 1.0
        nrm[u, 0], nrm[u, 1], nrm[u, 2] = s * nx, s * ny, s * nz
        # the shading normal as Phong interpolates it; zero vertex normals (a build
        # without them, or normals that cancel): the face's
        b0 = 1.0 - b1 - b2
        mx = b0 * vnorms[i0, 0] + b1 * vnorms[i1, 0] + b2 * vnorms[i2, 0]
        my = b0 * vnorms[i0, 1] + b1 * vnorms[i1, 1] + b2 * vnorms[i2, 1]
        mz = b0 * vnorms[i0, 2] + b1 * vnorms[i1, 2] + b2 * vnorms[i2, 2]
        mm = math.sqrt(mx * mx + my * my + mz * mz)
        if obj_smooth[face_obj[f]] and mm > 1e-12:
            snrm[u, 0], snrm[u, 1], snrm[u, 2] = s * mx / mm, s * my / mm, s * mz / mm
        else:
            snrm[u, 0], snrm[u, 1], snrm[u, 2] = nrm[u, 0], nrm[u, 1], nrm[u, 2]
        own[u] = f
        ob = face_obj[f]
        own_obj[u] = ob
        kind = obj_kind[ob]
        safe[u] = kind == 2 or (kind == 1 and not flip)


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
