"""Test helpers: Geometry and cameras built directly, and a brute-force ray caster.

Independent of the geometry builder and the config schema on purpose: the visibility
stage is checked against plain numpy ray/triangle intersection.
"""

from __future__ import annotations

import math

import numpy as np

from renderlab.scene.camera import CameraModel
from renderlab.scene.geometry import Geometry


def make_geometry(vertices, faces) -> Geometry:
    """Geometry of one object from (nv, 3) vertices and (nf, 3) faces (any winding)."""
    v = np.ascontiguousarray(vertices, np.float64).reshape(-1, 3)
    f = np.ascontiguousarray(faces, np.int32).reshape(-1, 3)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]) if len(f) else np.zeros((0, 3))
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.where(ln > 0, n / np.where(ln > 0, ln, 1.0), 0.0)
    nf = len(f)
    return Geometry(vertices=v, normals=np.zeros_like(v), faces=f, face_normals=n,
                    face_object=np.zeros(nf, np.int32), face_material=np.zeros(nf, np.int32),
                    face_polygon=np.arange(nf, dtype=np.int32),
                    polygon_centroids=v[f].mean(axis=1) if nf else np.zeros((0, 3)),
                    polygon_normals=n, object_names=("obj",),
                    object_closed=np.array([False]), object_smooth=np.array([False]),
                    material_names=("m",))


def pixel_ortho(width: int, height: int, eye_z: float = 10.0, near: float = 0.5,
                far: float = 100.0) -> CameraModel:
    """Orthographic camera where world (x, y) = raster (X - W/2, H/2 - Y), exactly.

    Looks down -z from (0, 0, eye_z); one world unit is one pixel. With power-of-two
    sizes every step of the projection is exact in float64.
    """
    return CameraModel(kind="orthographic", eye=np.array([0.0, 0.0, eye_z]),
                       forward=np.array([0.0, 0.0, -1.0]), right=np.array([1.0, 0.0, 0.0]),
                       up=np.array([0.0, 1.0, 0.0]), width=width, height=height,
                       half_width=width / 2.0, half_height=height / 2.0, near=near, far=far)


def raster_to_world(xy, width: int, height: int, z=0.0) -> np.ndarray:
    """(n, 2) raster points -> (n, 3) world points for :func:`pixel_ortho`."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    out = np.empty((len(xy), 3))
    out[:, 0] = xy[:, 0] - width / 2.0
    out[:, 1] = height / 2.0 - xy[:, 1]
    out[:, 2] = z
    return out


def look_at(origin, target, up=(0.0, 1.0, 0.0), fov=60.0, width=64, height=64, near=0.1,
            far=100.0, kind="perspective", ortho_height=2.0) -> CameraModel:
    """A CameraModel like ``camera_from_config`` (fov in degrees along y)."""
    eye = np.asarray(origin, np.float64)
    fwd = np.asarray(target, np.float64) - eye
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, up)
    right /= np.linalg.norm(right)
    upv = np.cross(right, fwd)
    aspect = width / height
    if kind == "perspective":
        hh = math.tan(math.radians(fov) / 2.0)
    else:
        hh = ortho_height / 2.0
    return CameraModel(kind=kind, eye=eye, forward=fwd, right=right, up=upv, width=width,
                       height=height, half_width=hh * aspect, half_height=hh, near=near,
                       far=far)


def pixel_rays(camera: CameraModel, offsets=((0.5, 0.5),)):
    """Rays through every sample: origins and directions (H, W, S, 3), dir.forward = 1."""
    offsets = np.asarray(offsets, np.float64)
    h, w = camera.height, camera.width
    jj, ii = np.meshgrid(np.arange(w), np.arange(h))
    px = jj[..., None] + offsets[:, 0]
    py = ii[..., None] + offsets[:, 1]
    nx = 2.0 * px / w - 1.0
    ny = 1.0 - 2.0 * py / h
    sx = (nx * camera.half_width)[..., None]
    sy = (ny * camera.half_height)[..., None]
    if camera.perspective:
        d = camera.forward + sx * camera.right + sy * camera.up
        o = np.broadcast_to(camera.eye, d.shape)
    else:
        o = camera.eye + sx * camera.right + sy * camera.up
        d = np.broadcast_to(camera.forward, o.shape)
    return np.ascontiguousarray(o), np.ascontiguousarray(d)


def raycast(geometry: Geometry, camera: CameraModel, offsets=((0.5, 0.5),)):
    """Nearest hit per sample, brute force over all triangles (numpy, Moller-Trumbore).

    Only hits with depth in [near, far] count (the view volume's depth range).

    Returns
    -------
    prim : (H, W, S) int
        -1 where nothing is hit.
    depth : (H, W, S) float64
        Depth along forward (inf for none).
    bary : (H, W, S, 2) float64
        (b1, b2) of the hit.
    margin : (H, W, S) float64
        min(b0, b1, b2) of the hit triangle (how far inside; for tie-tolerant comparison),
        and for misses the largest min-barycentric over triangles hit in depth range
        (negative: how far outside).
    """
    o, d = pixel_rays(camera, offsets)
    shp = o.shape[:-1]
    o = o.reshape(-1, 3)
    d = d.reshape(-1, 3)
    n = len(o)
    best_t = np.full(n, np.inf)
    prim = np.full(n, -1)
    bary = np.zeros((n, 2))
    margin = np.full(n, -np.inf)
    v = geometry.vertices
    for f, (a, b, c) in enumerate(geometry.faces):
        p0, p1, p2 = v[a], v[b], v[c]
        e1, e2 = p1 - p0, p2 - p0
        pv = np.cross(d, e2)
        det = pv @ e1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - p0
        u = np.einsum("ij,ij->i", tv, pv) * inv
        qv = np.cross(tv, e1)
        w = np.einsum("ij,ij->i", qv, d) * inv
        t = (qv @ e2) * inv
        depth = t * (d @ camera.forward)
        inrange = ok & (depth >= camera.near) & (depth <= camera.far)
        m = np.minimum(np.minimum(u, w), 1.0 - u - w)
        margin = np.where(inrange & (prim < 0), np.maximum(margin, m), margin)
        hit = inrange & (m >= 0) & (t < best_t)
        best_t = np.where(hit, t, best_t)
        prim = np.where(hit, f, prim)
        bary[hit, 0] = u[hit]
        bary[hit, 1] = w[hit]
        margin = np.where(hit, m, margin)
    depth = np.where(prim >= 0, best_t * (d @ camera.forward), np.inf)
    return (prim.reshape(shp), depth.reshape(shp), bary.reshape(shp + (2,)),
            margin.reshape(shp))


def point_in_triangles_count(points, tris2d):
    """Reference coverage count of (n, 2) points by (m, 3, 2) triangles with the
    perturbation model of the top-left rule: p counts as inside when p + (e, e * eta)
    is strictly inside, for infinitesimal e > 0 and 0 < eta << 1: a point on an edge counts
    when the edge's direction (inside on the left of the positive orientation) has
    dy < 0, or dy == 0 and dx > 0. Exact for inputs where float arithmetic is exact
    (small dyadic coordinates)."""
    pts = np.asarray(points, np.float64)
    cnt = np.zeros(len(pts), np.int64)
    for tri in np.asarray(tris2d, np.float64):
        area = ((tri[1, 0] - tri[0, 0]) * (tri[2, 1] - tri[0, 1])
                - (tri[1, 1] - tri[0, 1]) * (tri[2, 0] - tri[0, 0]))
        if area == 0:
            continue
        if area < 0:
            tri = tri[[0, 2, 1]]
        inside = np.ones(len(pts), bool)
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            dx, dy = b[0] - a[0], b[1] - a[1]
            e = dx * (pts[:, 1] - a[1]) - dy * (pts[:, 0] - a[0])
            # derivative of e along (1, eta): dx * eta - dy
            tie_in = (dy < 0) or (dy == 0 and dx > 0)
            inside &= (e > 0) | ((e == 0) & tie_in)
        cnt += inside
    return cnt
