"""The course's illumination model, as numba device functions shared by every shading method.

At a surface point P with unit normal N, unit view vector V (from P towards the eye) and
material m::

    I = Ia*Ka + sum_point fatt * IL * c * (Kd*max(N.L, 0) + Ks*spec)
              + sum_dir          IL *     (Kd*max(N.L, 0) + Ks*spec)

* L is the unit vector from P towards the light (for a parallel source, minus the
  direction the light travels); d = |light position - P|.
* ``fatt = 1 / (a0 + a1*d + a2*d^2)`` for point lights, 1 for directional ones.
* c is the cosine factor of one-sided emitters (an area light's sub-lights):
  ``max(0, n_e . (P - p) / |P - p|)`` where the light's ``point_normal`` n_e is nonzero,
  1 where it is zero (isotropic point lights). n_e is used as given (expected unit).
* spec is ``max(R.V, 0)^n`` with ``R = 2(N.L)N - L`` (``specular="phong"``) or
  ``max(N.H, 0)^n`` with ``H = (L + V)/|L + V|`` (``specular="blinn"``); it is 0 wherever
  N.L <= 0 (a light behind the surface contributes nothing at all). Shininess 0 is read
  as ``x^0 = 1`` for every x, 0 included: spec = 1 wherever N.L > 0.
* No clamping: colour stays linear and unbounded until the output encoding.

Two-sided lighting. :func:`illuminate` lights the side N points to, as given;
:func:`illuminate_two_sided` first flips N towards the viewer where N.V < 0 (flat shading
uses it with the polygon normal). Gouraud and Phong decide the flip per *face*, from the
geometric face normal (see :func:`face_side`), and apply it to the interpolated vertex
normals, so a back face seen from behind is lit on its visible side while a smooth normal
that tilts away from the eye near a silhouette is not flipped on its own.

Packed tables (what the kernels read; built by :func:`pack_materials`, :func:`pack_lights`):

* materials ``(nm, 10)``: ka (0:3), kd (3:6), ks (6:9), shininess (9);
* point lights ``(np, 12)``: position (0:3), intensity (3:6), attenuation a0 a1 a2 (6:9),
  emitter normal (9:12);
* directional lights ``(nd, 6)``: unit travel direction (0:3), intensity (3:6).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

__all__ = [
    "SPECULAR_MODELS", "specular_code", "pack_materials", "pack_lights", "pack_camera",
    "specular_term", "illuminate", "illuminate_two_sided", "face_side", "view_vector",
    "visible_face_mask", "illuminate_points",
]

#: Specular models by name, and the integer code the kernels take.
SPECULAR_MODELS = {"phong": 0, "blinn": 1}


def specular_code(specular: str) -> int:
    """The kernel code of a specular model name (``"phong"`` or ``"blinn"``)."""
    try:
        return SPECULAR_MODELS[specular]
    except KeyError:
        raise ValueError(f"specular must be one of {sorted(SPECULAR_MODELS)}, "
                         f"got {specular!r}") from None


def pack_materials(materials) -> np.ndarray:
    """Pack a :class:`~renderlab.scene.lights.MaterialTable` for the kernels.

    Parameters
    ----------
    materials : MaterialTable
        ``ka, kd, ks`` (nm, 3), ``shininess`` (nm,).

    Returns
    -------
    (nm, 10) float64, C-contiguous
        ka, kd, ks, shininess per row.
    """
    ka = np.asarray(materials.ka, np.float64).reshape(-1, 3)
    kd = np.asarray(materials.kd, np.float64).reshape(-1, 3)
    ks = np.asarray(materials.ks, np.float64).reshape(-1, 3)
    n = np.asarray(materials.shininess, np.float64).reshape(-1, 1)
    return np.ascontiguousarray(np.concatenate([ka, kd, ks, n], axis=1))


def pack_lights(lights):
    """Pack a :class:`~renderlab.scene.lights.LightTable` for the kernels.

    Parameters
    ----------
    lights : LightTable

    Returns
    -------
    ambient : (3,) float64
        Ia.
    points : (np, 12) float64
        Position, intensity, attenuation (a0, a1, a2), emitter normal per point light.
    dirs : (nd, 6) float64
        Unit travel direction (renormalized here), intensity per directional light.
    """
    ambient = np.ascontiguousarray(np.asarray(lights.ambient, np.float64).reshape(3))
    pts = [np.asarray(a, np.float64).reshape(-1, 3) for a in
           (lights.point_position, lights.point_intensity, lights.point_attenuation,
            lights.point_normal)]
    points = np.ascontiguousarray(np.concatenate(pts, axis=1))
    d = np.asarray(lights.dir_direction, np.float64).reshape(-1, 3)
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.divide(d, norm, out=np.zeros_like(d), where=norm > 0)
    dirs = np.ascontiguousarray(
        np.concatenate([d, np.asarray(lights.dir_intensity, np.float64).reshape(-1, 3)], axis=1))
    return ambient, points, dirs


def pack_camera(camera):
    """What the kernels need of a :class:`~renderlab.scene.camera.CameraModel`.

    Returns
    -------
    perspective : bool
    eye : (3,) float64
    forward : (3,) float64
        Unit; for orthographic cameras the view vector towards the eye is ``-forward``
        at every point.
    """
    return (bool(camera.perspective),
            np.ascontiguousarray(np.asarray(camera.eye, np.float64).reshape(3)),
            np.ascontiguousarray(np.asarray(camera.forward, np.float64).reshape(3)))


# --------------------------------------------------------------------------- device functions
@njit(cache=True)
def view_vector(px, py, pz, perspective, eye, forward):
    """Unit vector from the point (px, py, pz) towards the viewer.

    Perspective: ``(eye - P)/|eye - P|`` (``-forward`` if P is the eye itself);
    orthographic: ``-forward``. Returns a tuple (vx, vy, vz) of float64.
    """
    if perspective:
        vx, vy, vz = eye[0] - px, eye[1] - py, eye[2] - pz
        d = math.sqrt(vx * vx + vy * vy + vz * vz)
        if d > 0.0:
            return vx / d, vy / d, vz / d
    return -forward[0], -forward[1], -forward[2]


@njit(cache=True)
def face_side(fx, fy, fz, vx, vy, vz):
    """+1.0 where the face normal (fx, fy, fz) faces the view vector V (towards the eye),
    -1.0 where the viewer sees the face's back (F.V < 0). Edge-on and zero normals give +1."""
    if fx * vx + fy * vy + fz * vz < 0.0:
        return -1.0
    return 1.0


@njit(cache=True)
def specular_term(nx, ny, nz, lx, ly, lz, ndl, vx, vy, vz, shininess, model):
    """The specular factor for one light, where N.L = ``ndl`` > 0 (callers skip N.L <= 0).

    Parameters
    ----------
    nx, ny, nz : float
        Unit normal N.
    lx, ly, lz : float
        Unit vector L towards the light.
    ndl : float
        N.L.
    vx, vy, vz : float
        Unit view vector V towards the eye.
    shininess : float
        n >= 0; n == 0 gives 1.
    model : int
        0 Phong ``max(R.V, 0)^n``, R = 2(N.L)N - L; 1 Blinn ``max(N.H, 0)^n``.

    Returns
    -------
    float
    """
    if shininess == 0.0:
        return 1.0
    if model == 1:
        hx, hy, hz = lx + vx, ly + vy, lz + vz
        hn = math.sqrt(hx * hx + hy * hy + hz * hz)
        if hn == 0.0:
            return 0.0
        c = (nx * hx + ny * hy + nz * hz) / hn
    else:
        # R.V = (2 (N.L) N - L).V
        c = 2.0 * ndl * (nx * vx + ny * vy + nz * vz) - (lx * vx + ly * vy + lz * vz)
    if c <= 0.0:
        return 0.0
    if shininess == 1.0:
        return c
    return c ** shininess


@njit(cache=True)
def illuminate(px, py, pz, nx, ny, nz, vx, vy, vz, m, mats, ambient, points, dirs, model):
    """The illumination model at one point, lighting the side the normal points to.

    Parameters
    ----------
    px, py, pz : float
        World-space point P.
    nx, ny, nz : float
        Unit normal N, already oriented (no two-sided flip here). A zero normal gets
        ambient light only.
    vx, vy, vz : float
        Unit view vector V from P towards the eye.
    m : int
        Material row in ``mats``.
    mats : (nm, 10) float64
        Packed materials (:func:`pack_materials`).
    ambient : (3,) float64
        Ia.
    points : (np, 12) float64
        Packed point lights (:func:`pack_lights`).
    dirs : (nd, 6) float64
        Packed directional lights.
    model : int
        Specular model code (:data:`SPECULAR_MODELS`).

    Returns
    -------
    (r, g, b) : tuple of float64
        Linear intensity, unclamped.
    """
    r = ambient[0] * mats[m, 0]
    g = ambient[1] * mats[m, 1]
    b = ambient[2] * mats[m, 2]
    kdr, kdg, kdb = mats[m, 3], mats[m, 4], mats[m, 5]
    ksr, ksg, ksb = mats[m, 6], mats[m, 7], mats[m, 8]
    shin = mats[m, 9]
    for k in range(points.shape[0]):
        lx = points[k, 0] - px
        ly = points[k, 1] - py
        lz = points[k, 2] - pz
        d2 = lx * lx + ly * ly + lz * lz
        if d2 <= 0.0:
            continue  # the light sits on the point: no direction, no contribution
        d = math.sqrt(d2)
        lx /= d
        ly /= d
        lz /= d
        ndl = nx * lx + ny * ly + nz * lz
        if ndl <= 0.0:
            continue
        w = 1.0 / (points[k, 6] + points[k, 7] * d + points[k, 8] * d2)
        ex, ey, ez = points[k, 9], points[k, 10], points[k, 11]
        if ex * ex + ey * ey + ez * ez > 0.0:
            c = -(ex * lx + ey * ly + ez * lz)  # n_e . (P - p) / |P - p|
            if c <= 0.0:
                continue
            w *= c
        s = specular_term(nx, ny, nz, lx, ly, lz, ndl, vx, vy, vz, shin, model)
        r += w * points[k, 3] * (kdr * ndl + ksr * s)
        g += w * points[k, 4] * (kdg * ndl + ksg * s)
        b += w * points[k, 5] * (kdb * ndl + ksb * s)
    for k in range(dirs.shape[0]):
        lx, ly, lz = -dirs[k, 0], -dirs[k, 1], -dirs[k, 2]
        ndl = nx * lx + ny * ly + nz * lz
        if ndl <= 0.0:
            continue
        s = specular_term(nx, ny, nz, lx, ly, lz, ndl, vx, vy, vz, shin, model)
        r += dirs[k, 3] * (kdr * ndl + ksr * s)
        g += dirs[k, 4] * (kdg * ndl + ksg * s)
        b += dirs[k, 5] * (kdb * ndl + ksb * s)
    return r, g, b


@njit(cache=True)
def illuminate_two_sided(px, py, pz, nx, ny, nz, vx, vy, vz, m, mats, ambient, points, dirs,
                         model):
    """:func:`illuminate` after flipping N towards the viewer where N.V < 0.

    Same parameters and result as :func:`illuminate`.
    """
    if nx * vx + ny * vy + nz * vz < 0.0:
        nx, ny, nz = -nx, -ny, -nz
    return illuminate(px, py, pz, nx, ny, nz, vx, vy, vz, m, mats, ambient, points, dirs, model)


# --------------------------------------------------------------------------- shared kernels
@njit(parallel=True, cache=True)
def visible_face_mask(prim, n_faces):
    """Which faces the buffer sees.

    Parameters
    ----------
    prim : (H, W, S) int32
        ``FragmentBuffer.prim``; -1 for no surface.
    n_faces : int

    Returns
    -------
    (n_faces,) uint8
        1 where the face is the visible primitive of at least one sample.
    """
    mask = np.zeros(n_faces, np.uint8)
    h, w, s = prim.shape
    for i in prange(h):
        for j in range(w):
            for k in range(s):
                f = prim[i, j, k]
                if f >= 0:
                    mask[f] = 1  # every writer stores the same value: a benign race
    return mask


@njit(parallel=True, cache=True)
def _illuminate_points_kernel(pts, nrm, view, mat, mats, ambient, points, dirs, model,
                              two_sided, out):
    for i in prange(pts.shape[0]):
        nx, ny, nz = nrm[i, 0], nrm[i, 1], nrm[i, 2]
        vx, vy, vz = view[i, 0], view[i, 1], view[i, 2]
        if two_sided and nx * vx + ny * vy + nz * vz < 0.0:
            nx, ny, nz = -nx, -ny, -nz
        r, g, b = illuminate(pts[i, 0], pts[i, 1], pts[i, 2], nx, ny, nz, vx, vy, vz, mat[i],
                             mats, ambient, points, dirs, model)
        out[i, 0] = r
        out[i, 1] = g
        out[i, 2] = b


def illuminate_points(points, normals, view, material, materials, lights, specular="phong",
                      two_sided=True):
    """Evaluate the illumination model at many points (a convenience around the kernels).

    Parameters
    ----------
    points : (n, 3) float
        World-space positions.
    normals : (n, 3) float
        Unit normals.
    view : (n, 3) float
        Unit view vectors from each point towards the eye.
    material : int or (n,) int
        Material index (into ``materials``) per point.
    materials : MaterialTable
    lights : LightTable
    specular : {"phong", "blinn"}
    two_sided : bool
        Flip each normal towards the viewer where N.V < 0.

    Returns
    -------
    (n, 3) float64
        Linear RGB intensity.
    """
    pts = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 3))
    nrm = np.ascontiguousarray(np.asarray(normals, np.float64).reshape(-1, 3))
    view = np.ascontiguousarray(np.asarray(view, np.float64).reshape(-1, 3))
    mat = np.ascontiguousarray(np.broadcast_to(np.asarray(material, np.int64), (len(pts),)))
    ambient, pl, dl = pack_lights(lights)
    out = np.empty((len(pts), 3), np.float64)
    _illuminate_points_kernel(pts, nrm, view, mat, pack_materials(materials), ambient, pl, dl,
                              specular_code(specular), bool(two_sided), out)
    return out
