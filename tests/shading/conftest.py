"""Synthetic inputs for the shading tests, and an independent closed form of the model.

Everything here is plain numpy, written without the shading package: tiny meshes, cameras
built with ``camera_from_config``, fragment buffers from brute-force ray casting of the
sample rays (Moller-Trumbore barycentrics), and the course's illumination model evaluated
directly with explicit reflection / halfway vectors.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

from renderlab.raster.fragments import FragmentBuffer
from renderlab.raster.samples import sample_offsets
from renderlab.scene.camera import camera_from_config
from renderlab.scene.geometry import Geometry
from renderlab.scene.lights import LightTable, MaterialTable


# --------------------------------------------------------------------------- scene pieces
def geometry(vertices, faces, normals=None, polygons=None, materials=None):
    """A one-object Geometry; vertex normals default to the (shared) face normal."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int32).reshape(-1, 3)
    cr = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    area2 = np.linalg.norm(cr, axis=1)
    fn = cr / np.where(area2 > 0, area2, 1.0)[:, None]
    if normals is None:
        normals = np.zeros_like(v)
        for i, tri in enumerate(f):
            normals[tri] = fn[i]
    normals = np.asarray(normals, np.float64)
    poly = np.arange(len(f)) if polygons is None else np.asarray(polygons)
    npoly = int(poly.max()) + 1
    cent = np.zeros((npoly, 3))
    pn = np.zeros((npoly, 3))
    for p in range(npoly):
        sel = poly == p
        w = area2[sel]
        cent[p] = (v[f[sel]].mean(axis=1) * w[:, None]).sum(0) / w.sum()
        s = cr[sel].sum(0)
        pn[p] = s / np.linalg.norm(s)
    mat = np.zeros(len(f), np.int32) if materials is None else np.asarray(materials, np.int32)
    return Geometry(vertices=v, normals=normals, faces=f, face_normals=fn,
                    face_object=np.zeros(len(f), np.int32), face_material=mat,
                    face_polygon=poly.astype(np.int32), polygon_centroids=cent,
                    polygon_normals=pn, object_names=("obj",),
                    object_closed=np.zeros(1, bool), object_smooth=np.ones(1, bool),
                    material_names=tuple(f"m{i}" for i in range(int(mat.max()) + 1)))


def quad(x0=-1.0, x1=1.0, z0=-1.0, z1=1.0, normals=None):
    """Two triangles in the plane y = 0 facing +y, one source polygon."""
    v = [(x0, 0, z1), (x1, 0, z1), (x1, 0, z0), (x0, 0, z0)]
    return geometry(v, [(0, 1, 2), (0, 2, 3)], normals=normals, polygons=[0, 0])


def ortho_down(size=16, height=2.0):
    """Orthographic camera 5 above the origin looking straight down; image up = -z."""
    cam = types.SimpleNamespace(type="orthographic", origin=(0.0, 5.0, 0.0),
                                target=(0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0),
                                height=height, near=0.1, far=100.0)
    return camera_from_config(cam, size, size)


def ortho_up(size=16, height=2.0):
    """Orthographic camera 5 below the origin looking straight up."""
    cam = types.SimpleNamespace(type="orthographic", origin=(0.0, -5.0, 0.0),
                                target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0),
                                height=height, near=0.1, far=100.0)
    return camera_from_config(cam, size, size)


def perspective(origin=(0.4, 2.5, 0.7), target=(0.0, 0.0, 0.0), size=24, fov=50.0):
    cam = types.SimpleNamespace(type="perspective", origin=origin, target=target,
                                up=(0.0, 1.0, 0.0) if abs(origin[0]) + abs(origin[2]) > 0
                                else (0.0, 0.0, -1.0),
                                fov=fov, fov_axis="y", near=0.1, far=100.0)
    return camera_from_config(cam, size, size)


def materials(ka=(0.2, 0.3, 0.4), kd=(0.6, 0.5, 0.4), ks=(0.5, 0.4, 0.3), shininess=16.0):
    ka, kd, ks = (np.atleast_2d(np.asarray(x, np.float64)) for x in (ka, kd, ks))
    sh = np.atleast_1d(np.asarray(shininess, np.float64))
    return MaterialTable(ka=ka, kd=kd, ks=ks, shininess=sh, opacity=np.ones(len(sh)),
                         names=tuple(f"m{i}" for i in range(len(sh))))


def lights(ambient=(0.1, 0.1, 0.1), points=(), dirs=()):
    """points: (position, intensity[, attenuation[, emitter normal]]); dirs: (dir, I)."""
    pp, pi, pa, pn = [], [], [], []
    for p in points:
        pp.append(p[0])
        pi.append(p[1])
        pa.append(p[2] if len(p) > 2 else (0.0, 0.0, 1.0))
        pn.append(p[3] if len(p) > 3 else (0.0, 0.0, 0.0))
    dd = [np.asarray(d[0], float) / np.linalg.norm(d[0]) for d in dirs]
    di = [d[1] for d in dirs]

    def arr(x):
        return np.asarray(x, np.float64).reshape(-1, 3)

    return LightTable(ambient=np.asarray(ambient, np.float64), point_position=arr(pp),
                      point_intensity=arr(pi), point_attenuation=arr(pa),
                      point_normal=arr(pn), dir_direction=arr(dd), dir_intensity=arr(di))


# --------------------------------------------------------------------------- rays, fragments
def sample_rays(camera, samples=1):
    """Ray origins and unit directions through every sample: (H, W, S, 3) each."""
    off = sample_offsets(samples)
    h, w = camera.height, camera.width
    jj, ii = np.meshgrid(np.arange(w), np.arange(h))
    x = jj[..., None] + off[:, 0]  # raster x (columns)
    y = ii[..., None] + off[:, 1]  # raster y (rows, down)
    xn = 2.0 * x / w - 1.0
    yn = 1.0 - 2.0 * y / h
    r, u, f = camera.right, camera.up, camera.forward
    if camera.perspective:
        d = (f + xn[..., None] * camera.half_width * r + yn[..., None] * camera.half_height * u)
        o = np.broadcast_to(camera.eye, d.shape)
    else:
        o = (camera.eye + xn[..., None] * camera.half_width * r
             + yn[..., None] * camera.half_height * u)
        d = np.broadcast_to(f, o.shape)
    d = d / np.linalg.norm(d, axis=-1, keepdims=True)
    return np.array(o), np.array(d)


def fragments(geom, camera, samples=1):
    """Brute-force ray cast of every sample against every face (Moller-Trumbore)."""
    o, d = sample_rays(camera, samples)
    shape = o.shape[:3]
    prim = np.full(shape, -1, np.int32)
    best = np.full(shape, np.inf)
    bary = np.zeros(shape + (2,))
    for fi, tri in enumerate(geom.faces):
        p0, p1, p2 = geom.vertices[tri]
        e1, e2 = p1 - p0, p2 - p0
        pv = np.cross(d, e2)
        det = pv @ e1
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            tv = o - p0
            b1 = np.einsum("...k,...k", tv, pv) * inv
            qv = np.cross(tv, e1)
            b2 = np.einsum("...k,...k", d, qv) * inv
            t = (qv @ e2) * inv
        eps = 1e-12
        hit = ((np.abs(det) > 1e-15) & (b1 >= -eps) & (b2 >= -eps) & (b1 + b2 <= 1 + eps)
               & (t > 0) & (t < best))
        prim[hit] = fi
        best[hit] = t[hit]
        bary[hit, 0] = b1[hit]
        bary[hit, 1] = b2[hit]
    depth = np.where(prim >= 0, np.einsum("...k,k", o - camera.eye, camera.forward)
                     + best * (d @ camera.forward), np.inf)
    return FragmentBuffer(prim=prim, depth=depth.astype(np.float32),
                          bary=bary.astype(np.float32), offsets=sample_offsets(samples))


def plane_hits(camera, samples=1, y=0.0):
    """Where each sample ray meets the plane y = const, analytically: (H, W, S, 3)."""
    o, d = sample_rays(camera, samples)
    t = (y - o[..., 1]) / d[..., 1]
    return o + t[..., None] * d


def to_eye(camera, points):
    """Unit view vectors from points (..., 3) towards the eye."""
    points = np.asarray(points, np.float64)
    if camera.perspective:
        v = camera.eye - points
        return v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.broadcast_to(-camera.forward, points.shape)


# --------------------------------------------------------------------------- closed form
def closed_form(P, N, V, mats, lts, m=0, blinn=False):
    """The course's model at points P (..., 3) with unit N, V, straight from the formulas."""
    P = np.asarray(P, np.float64)
    N = np.broadcast_to(np.asarray(N, np.float64), P.shape)
    V = np.broadcast_to(np.asarray(V, np.float64), P.shape)
    ka, kd, ks, n = mats.ka[m], mats.kd[m], mats.ks[m], mats.shininess[m]
    out = np.broadcast_to(lts.ambient * ka, P.shape).copy()

    def add(L, IL, w):
        ndl = np.sum(N * L, axis=-1)
        if blinn:
            H = L + V
            H = H / np.linalg.norm(H, axis=-1, keepdims=True)
            c = np.sum(N * H, axis=-1)
        else:
            R = 2.0 * ndl[..., None] * N - L
            c = np.sum(R * V, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            spec = np.maximum(c, 0.0) ** n  # numpy: 0.0 ** 0.0 == 1.0
        spec = np.where(ndl > 0, spec, 0.0)
        diff = np.maximum(ndl, 0.0)
        return w[..., None] * IL * (kd * diff[..., None] + ks * spec[..., None])

    for pos, IL, att, ne in zip(lts.point_position, lts.point_intensity,
                                lts.point_attenuation, lts.point_normal):
        Lv = pos - P
        d = np.linalg.norm(Lv, axis=-1)
        L = Lv / d[..., None]
        w = 1.0 / (att[0] + att[1] * d + att[2] * d * d)
        if np.any(ne != 0):
            w = w * np.maximum(0.0, np.sum(ne * (P - pos), axis=-1) / d)
        out += add(L, IL, w)
    for dr, IL in zip(lts.dir_direction, lts.dir_intensity):
        L = np.broadcast_to(-dr / np.linalg.norm(dr), P.shape)
        out += add(L, IL, np.ones(P.shape[:-1]))
    return out


def rel_err(a, b):
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-12))


@pytest.fixture(scope="session")
def kit():
    """The helpers above, as one namespace."""
    return types.SimpleNamespace(
        geometry=geometry, quad=quad, ortho_down=ortho_down, ortho_up=ortho_up,
        perspective=perspective, materials=materials, lights=lights,
        sample_rays=sample_rays, fragments=fragments, plane_hits=plane_hits, to_eye=to_eye,
        closed_form=closed_form, rel_err=rel_err)
