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
* A point light exactly at P (d = 0) has no direction and contributes nothing.
* No clamping: colour stays linear and unbounded until the output encoding.

Exact area lights (``sampling: exact``). The diffuse term of a rectangle of radiance L is
Lambert's closed form instead of its sub-lights' sum: ``Kd * L * N.Phi(P)`` with

    Phi = 1/2 sum_i theta_i unit(r_i x r_(i+1)),   r_i = q_i - P,  theta_i = angle(r_i, r_(i+1)),

over the edges of the polygon q_0 .. q_(k-1) that is the rectangle clipped to P's upper
half-space N.(x - P) >= 0 (the part below the horizon counts nothing, as max(N.L, 0) does
on the grid), the corners counter-clockwise about the emitter normal (so the sum is taken
with a minus sign). N.Phi / pi is the polygon's form factor; E = L N.Phi is the integral of
``L cos(theta_light) cos(theta) / d^2 dA`` that the grid's midpoint rule approximates. A
point on or behind the light's plane gets 0. The sub-lights of such a light are still
point lights, marked diffuse 0: they add only their specular term (:func:`light_block`
skips them entirely in blocks without a specular term). :mod:`.polygon_light` is the
formula as a student reads it, in numpy, tested equal to :func:`polygon_irradiance`.

Two-sided lighting. :func:`illuminate` lights the side N points to, as given;
:func:`illuminate_two_sided` first flips N towards the viewer where N.V < 0 (flat shading
uses it with the polygon normal). Gouraud and Phong decide the flip per *face*, from the
geometric face normal (see :func:`face_side`), and apply it to the interpolated vertex
normals, so a back face seen from behind is lit on its visible side while a smooth normal
that tilts away from the eye near a silhouette is not flipped on its own.

Two evaluators of the same model:

* :func:`illuminate` - one point, scalar arguments and the packed tables; the readable
  reference, used where few points are lit (flat shading: one per polygon).
* :func:`light_block` - a block of points held as structure-of-arrays buffers, written
  branch-free so LLVM vectorizes it (AVX2 / AVX-512): several times the throughput of the
  scalar form. Phong shading lights every sample through it, Gouraud every vertex (via
  :func:`illuminate_points`). It returns the material-free sums ``D = sum w IL max(N.L,0)``
  and ``S = sum w IL spec`` per channel; ``I = Ia*Ka + Kd*D + Ks*S`` (:func:`combine`).

Packed tables (what the kernels read; built by :func:`pack_materials`, :func:`pack_lights`):

* materials ``(nm, 10)``: ka (0:3), kd (3:6), ks (6:9), shininess (9);
* point lights ``(np, 13)``: position (0:3), intensity (3:6), attenuation a0 a1 a2 (6:9),
  emitter normal (9:12), diffuse weight (12: 1, or 0 for an exact area light's sub-light);
* directional lights ``(nd, 6)``: unit travel direction (0:3), intensity (3:6);
* polygon lights ``(na, 18)``: the rectangle's corners q0..q3 (0:12, counter-clockwise
  about the emitter normal), radiance L (12:15), unit emitter normal (15:18).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit, prange

__all__ = [
    "SPECULAR_MODELS", "specular_code", "pack_materials", "pack_lights", "pack_camera",
    "integer_shininess", "view_vector", "face_side", "power", "specular_term", "illuminate",
    "illuminate_two_sided", "light_block", "combine", "visible_face_mask",
    "illuminate_points", "BLOCK", "SPECULAR_NONE",
    "specular_materials", "light_source", "specular_power", "combine_block",
    "add_samples", "write_means", "polygon_irradiance", "without_specular_only",
    "int_power", "power_bits",
]

#: Specular models by name, and the integer code the kernels take.
SPECULAR_MODELS = {"phong": 0, "blinn": 1}
#: The kernel code for "no specular term": :func:`light_block` (and
#: :func:`specular_term`) then evaluate neither the reflection / halfway vector nor the
#: power, and the specular sums are 0. The kernels pass it for blocks of points whose
#: materials all have ks = 0 (:func:`specular_materials`), where Ks * S is 0 anyway: the
#: image is bit-identical.
SPECULAR_NONE = 2
#: The plan's rule "no specular term for a material with ks = 0" (tests switch it off to
#: compare with the path that evaluates it).
SKIP_ZERO_SPECULAR = True

#: Shininess values that are integers up to this bound take the exact, vectorizable
#: repeated-squaring power (11 bits); any other value uses ``pow``.
_MAX_INT_SHININESS = 2047.0

#: Samples per structure-of-arrays block: the 16 float64 buffers of a block stay in a
#: 32 KiB L1 data cache.
BLOCK = 256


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


def specular_materials(mats: np.ndarray) -> np.ndarray:
    """(nm,) bool: the packed materials whose specular term is evaluated (ks != 0 in some
    channel; every material when :data:`SKIP_ZERO_SPECULAR` is off)."""
    if not SKIP_ZERO_SPECULAR:
        return np.ones(mats.shape[0], np.bool_)
    return np.ascontiguousarray((mats[:, 6:9] != 0.0).any(axis=1))


def integer_shininess(mats: np.ndarray) -> bool:
    """True where every shininess of the packed table is an integer in [0, 2047].

    Those take :func:`light_block`'s exact repeated-squaring power, which vectorizes;
    otherwise the block uses ``pow``.
    """
    n = mats[:, 9]
    return bool(np.all((n == np.floor(n)) & (n >= 0.0) & (n <= _MAX_INT_SHININESS)))


def pack_lights(lights):
    """Pack a :class:`~renderlab.scene.lights.LightTable` for the kernels.

    Parameters
    ----------
    lights : LightTable

    Returns
    -------
    ambient : (3,) float64
        Ia.
    points : (np, 13) float64
        Position, intensity, attenuation (a0, a1, a2), emitter normal, diffuse weight per
        point light.
    dirs : (nd, 6) float64
        Unit travel direction (renormalized here), intensity per directional light.
    polys : (na, 18) float64
        Corners, radiance, unit emitter normal per exact area light.
    """
    ambient = np.ascontiguousarray(np.asarray(lights.ambient, np.float64).reshape(3))
    position = np.asarray(lights.point_position, np.float64).reshape(-1, 3)
    points = np.empty((len(position), 13))
    points[:, 0:3] = position
    points[:, 3:6] = np.asarray(lights.point_intensity, np.float64).reshape(-1, 3)
    points[:, 6:9] = np.asarray(lights.point_attenuation, np.float64).reshape(-1, 3)
    points[:, 9:12] = np.asarray(lights.point_normal, np.float64).reshape(-1, 3)
    diffuse = np.asarray(lights.point_diffuse, np.float64).reshape(-1)
    points[:, 12] = diffuse if len(diffuse) else 1.0  # empty: every light's diffuse counts
    d = np.asarray(lights.dir_direction, np.float64).reshape(-1, 3)
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.divide(d, norm, out=np.zeros_like(d), where=norm > 0)
    dirs = np.ascontiguousarray(
        np.concatenate([d, np.asarray(lights.dir_intensity, np.float64).reshape(-1, 3)], axis=1))
    corners = np.asarray(lights.area_corners, np.float64).reshape(-1, 4, 3)
    polys = np.empty((len(corners), 18))
    if len(corners):
        normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 3] - corners[:, 0])
        polys[:, 0:12] = corners.reshape(-1, 12)
        polys[:, 12:15] = np.asarray(lights.area_radiance, np.float64).reshape(-1, 3)
        # a degenerate rectangle (not from a validated scene) gets a zero normal: no light
        polys[:, 15:18] = normal / np.maximum(np.linalg.norm(normal, axis=1, keepdims=True),
                                              np.finfo(np.float64).tiny)
    return ambient, points, dirs, polys


def without_specular_only(lights):
    """``lights`` without the point lights that carry only a specular term (an exact area
    light's sub-lights, ``point_diffuse`` 0): for materials that all have ks = 0, where
    they add nothing and would still be visited per block or cost fast Phong four
    quadratics each. The same object when there are none."""
    keep = np.asarray(lights.point_diffuse, np.float64).reshape(-1) != 0.0
    if keep.all():
        return lights
    return dataclasses.replace(
        lights, point_position=lights.point_position[keep],
        point_intensity=lights.point_intensity[keep],
        point_attenuation=lights.point_attenuation[keep],
        point_normal=lights.point_normal[keep], point_diffuse=lights.point_diffuse[keep])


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
# Device functions are compiled once each and left to LLVM to inline into the loops that
# call them. numba's own IR-level inlining (inline="always") deep-copies the callee's IR
# into every call site before typing: on the light loops' 21 specialized call sites that
# is most of a minute of compiling, for about a tenth less time per added light.
# error_model="numpy" drops Python's ZeroDivisionError checks (each division here is
# guarded or its result masked), which the vectorizer needs.
_DEVICE = dict(cache=True, error_model="numpy")
#: Options of every kernel that calls the device functions.
KERNEL = dict(cache=True, error_model="numpy")


@njit(**_DEVICE)
def view_vector(px, py, pz, perspective, ex, ey, ez, fx, fy, fz):
    """Unit vector from the point P towards the viewer.

    Parameters
    ----------
    px, py, pz : float
        The point.
    perspective : bool
    ex, ey, ez : float
        The eye.
    fx, fy, fz : float
        The camera's unit forward axis.

    Returns
    -------
    (vx, vy, vz) : tuple of float
        ``(eye - P)/|eye - P|`` for perspective cameras (``-forward`` if P is the eye);
        ``-forward`` for orthographic ones.
    """
    if perspective:
        vx, vy, vz = ex - px, ey - py, ez - pz
        d2 = vx * vx + vy * vy + vz * vz
        if d2 > 0.0:
            inv = 1.0 / math.sqrt(d2)
            return vx * inv, vy * inv, vz * inv
    return -fx, -fy, -fz


@njit(**_DEVICE)
def face_side(fx, fy, fz, vx, vy, vz):
    """+1.0 where the face normal F faces the view vector V (from the surface towards the
    eye), -1.0 where the viewer sees the face's back (F.V < 0). Edge-on and zero normals
    give +1. V need not be unit."""
    if fx * vx + fy * vy + fz * vz < 0.0:
        return -1.0
    return 1.0


@njit(**_DEVICE)
def power(x, n):
    """``max(x, 0)**n`` with ``0**0 = 1``; exact repeated squaring for integer n <= 2047.

    Shininess is almost always an integer, and a few multiplications are several times
    cheaper than ``pow`` (exp/log); they differ from ``pow`` by a few ulps times log2(n).
    """
    if x <= 0.0:
        return 1.0 if n == 0.0 else 0.0
    if 0.0 <= n <= _MAX_INT_SHININESS and n == math.floor(n):
        k = int(n)
        r = 1.0
        while k:
            if k & 1:
                r *= x
            x *= x
            k >>= 1
        return r
    return x ** n


@njit(**_DEVICE)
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
    if model == SPECULAR_NONE:
        return 0.0
    if shininess == 0.0:
        return 1.0
    if model == 1:
        hx, hy, hz = lx + vx, ly + vy, lz + vz
        h2 = hx * hx + hy * hy + hz * hz
        if h2 == 0.0:
            return 0.0  # L = -V: no halfway vector
        c = (nx * hx + ny * hy + nz * hz) / math.sqrt(h2)
    else:
        # R.V = (2 (N.L) N - L).V
        c = 2.0 * ndl * (nx * vx + ny * vy + nz * vz) - (lx * vx + ly * vy + lz * vz)
    return power(c, shininess)


@njit(**_DEVICE)
def _edge_term(ax, ay, az, bx, by, bz, nx, ny, nz):
    """theta N.unit(a x b) for one edge of a polygon seen along a and b from the point:
    theta the angle between a and b (atan2, accurate for small and obtuse angles). 0 where
    a x b = 0 (a corner on the point, or an edge through it)."""
    cx = ay * bz - az * by
    cy = az * bx - ax * bz
    cz = ax * by - ay * bx
    s = math.sqrt(cx * cx + cy * cy + cz * cz)
    if s <= 0.0:
        return 0.0
    return math.atan2(s, ax * bx + ay * by + az * bz) * (nx * cx + ny * cy + nz * cz) / s


@njit(cache=True, error_model="numpy")
def polygon_irradiance(px, py, pz, nx, ny, nz, polys, k):
    """N.Phi(P) of polygon light ``k``: its irradiance at P per unit radiance.

    The rectangle is clipped against P's tangent plane N.(x - P) >= 0 (Sutherland-Hodgman
    for one plane, streamed: each vertex of the clipped polygon adds the edge from the one
    before, so no vertex list is kept), then Lambert's sum runs over the clipped edges.

    Parameters
    ----------
    px, py, pz : float
        The point P.
    nx, ny, nz : float
        Unit normal N, already oriented (zero: 0).
    polys : (na, 18) float64
        Packed polygon lights (:func:`pack_lights`).
    k : int
        The row.

    Returns
    -------
    float
        ``>= 0``; 0 where P is on or behind the light's plane or the rectangle lies wholly
        below the horizon.
    """
    ex, ey, ez = polys[k, 15], polys[k, 16], polys[k, 17]
    if ex * (px - polys[k, 0]) + ey * (py - polys[k, 1]) + ez * (pz - polys[k, 2]) <= 0.0:
        return 0.0  # the light emits only to the side its normal points to
    total = 0.0
    count = 0
    fx = fy = fz = 0.0  # the clipped polygon's first vertex (relative to P)
    qx = qy = qz = 0.0  # and its latest
    ax, ay, az = polys[k, 9] - px, polys[k, 10] - py, polys[k, 11] - pz
    da = nx * ax + ny * ay + nz * az
    for i in range(4):  # edges q3 -> q0, q0 -> q1, q1 -> q2, q2 -> q3
        bx, by, bz = polys[k, 3 * i] - px, polys[k, 3 * i + 1] - py, polys[k, 3 * i + 2] - pz
        db = nx * bx + ny * by + nz * bz
        for emit in range(2):
            if emit == 0:  # where the edge crosses the horizon
                if (da >= 0.0) == (db >= 0.0):
                    continue
                t = da / (da - db)
                cx, cy, cz = ax + t * (bx - ax), ay + t * (by - ay), az + t * (bz - az)
            else:  # the edge's end, where above
                if db < 0.0:
                    continue
                cx, cy, cz = bx, by, bz
            if count == 0:
                fx, fy, fz = cx, cy, cz
            else:
                total += _edge_term(qx, qy, qz, cx, cy, cz, nx, ny, nz)
            qx, qy, qz = cx, cy, cz
            count += 1
        ax, ay, az, da = bx, by, bz, db
    if count > 2:
        total += _edge_term(qx, qy, qz, fx, fy, fz, nx, ny, nz)
    # seen from P the corners run counter-clockwise, so each r_a x r_b points back from
    # the light, below P's horizon: the sum is minus the cosine-weighted solid angle
    g = -0.5 * total
    return g if g > 0.0 else 0.0


@njit(**_DEVICE)
def illuminate(px, py, pz, nx, ny, nz, vx, vy, vz, m, mats, ambient, points, dirs, polys,
               model):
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
    points : (np, 13) float64
        Packed point lights (:func:`pack_lights`).
    dirs : (nd, 6) float64
        Packed directional lights.
    polys : (na, 18) float64
        Packed polygon lights (their diffuse term).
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
    no_spec = ksr == 0.0 and ksg == 0.0 and ksb == 0.0
    for k in range(points.shape[0]):
        dw = points[k, 12]
        if dw == 0.0 and no_spec:
            continue  # an exact area light's sub-light: only a specular term
        lx = points[k, 0] - px
        ly = points[k, 1] - py
        lz = points[k, 2] - pz
        d2 = lx * lx + ly * ly + lz * lz
        if d2 <= 0.0:
            continue  # the light sits on the point: no direction, no contribution
        inv = 1.0 / math.sqrt(d2)
        d = d2 * inv
        lx *= inv
        ly *= inv
        lz *= inv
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
        r += w * points[k, 3] * (kdr * ndl * dw + ksr * s)
        g += w * points[k, 4] * (kdg * ndl * dw + ksg * s)
        b += w * points[k, 5] * (kdb * ndl * dw + ksb * s)
    for k in range(polys.shape[0]):
        e = polygon_irradiance(px, py, pz, nx, ny, nz, polys, k)
        r += kdr * polys[k, 12] * e
        g += kdg * polys[k, 13] * e
        b += kdb * polys[k, 14] * e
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


@njit(**_DEVICE)
def illuminate_two_sided(px, py, pz, nx, ny, nz, vx, vy, vz, m, mats, ambient, points, dirs,
                         polys, model):
    """:func:`illuminate` after flipping N towards the viewer where N.V < 0.

    Same parameters and result as :func:`illuminate`.
    """
    if nx * vx + ny * vy + nz * vz < 0.0:
        nx, ny, nz = -nx, -ny, -nz
    return illuminate(px, py, pz, nx, ny, nz, vx, vy, vz, m, mats, ambient, points, dirs,
                      polys, model)


# --------------------------------------------------------------------------- block evaluator
@njit(**_DEVICE)
def light_source(points, dirs, k):
    """Light ``k`` of the packed tables, point lights first.

    Returns
    -------
    (point, lx, ly, lz, ir, ig, ib, a0, a1, a2, ex, ey, ez, one_sided, diffuse)
        ``point`` True for a point light, whose position is (lx, ly, lz); a parallel
        light gives its constant unit L (minus the travel direction) there, attenuation
        (1, 0, 0) and no emitter normal. IL is (ir, ig, ib); ``one_sided`` where the
        emitter normal (ex, ey, ez) is nonzero; ``diffuse`` the weight (1.0 or 0.0) of
        the light's diffuse term.
    """
    if k < points.shape[0]:
        ex, ey, ez = points[k, 9], points[k, 10], points[k, 11]
        return (True, points[k, 0], points[k, 1], points[k, 2], points[k, 3], points[k, 4],
                points[k, 5], points[k, 6], points[k, 7], points[k, 8], ex, ey, ez,
                ex * ex + ey * ey + ez * ez > 0.0, points[k, 12])
    kd = k - points.shape[0]
    return (False, -dirs[kd, 0], -dirs[kd, 1], -dirs[kd, 2], dirs[kd, 3], dirs[kd, 4],
            dirs[kd, 5], 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, False, 1.0)


#: Light kinds of :func:`_light_sample` (a constant per loop, so each loop carries only
#: its own kind's arithmetic).
_ISOTROPIC, _ONE_SIDED, _DIRECTIONAL = 0, 1, 2
#: Exponent bits of the repeated-squaring power per loop: 7 covers shininess up to 127
#: (nearly every material) in 7 squarings instead of 11; the rest of [0, 2047] takes 11.
_SHORT_POWER_BITS = 7
_POWER_BITS = 11


@njit(**_DEVICE)
def int_power(x, k, bits):
    """``x**k`` for x >= 0 and integer 0 <= k < 2**bits, branch-free (0**0 = 1).

    The exponent bits above k's highest are 0 and leave r alone, so the result does not
    depend on ``bits`` past that; a constant ``bits`` lets the loop unroll and vectorize.
    """
    r = 1.0
    for bit in range(bits):
        r = r * x if (k >> bit) & 1 else r
        x = x * x
    return r


@njit(**_DEVICE)
def power_bits(shin, n, int_shin, ke):
    """The power's length for points ``0 .. n - 1``: their exponents' bits.

    Where ``int_shin`` stores each integer exponent in ``ke`` (>= n,) int64 and returns
    7 if every shininess is below 128, else 11 (the loops of :func:`int_power`); returns
    -1 (``pow``) otherwise, leaving ``ke`` alone.
    """
    if not int_shin:
        return -1
    top = 0.0
    for t in range(n):
        ke[t] = np.int64(shin[t])
        top = max(top, shin[t])
    return _SHORT_POWER_BITS if top < 2.0 ** _SHORT_POWER_BITS else _POWER_BITS


@njit(**_DEVICE)
def specular_power(c, shininess, int_shin):
    """``c**n`` for a cosine c >= 0: :func:`int_power` where ``int_shin`` (every shininess
    an integer in [0, 2047], :func:`integer_shininess`: exact and vectorizable), else
    ``pow``."""
    if int_shin:
        return int_power(c, np.int64(shininess), _POWER_BITS)
    return c ** shininess


@njit(**KERNEL)
def light_block(n, px, py, pz, nx, ny, nz, vx, vy, vz, shin, points, dirs, polys, model,
                int_shin, dr, dg, db, sr, sg, sb, overwrite):
    """The lights' diffuse and specular sums over a block of points.

    The work every light shares is done once per block: the sums are cleared, N.V (for
    Phong's R.V) and the integer exponents are taken per point, and the largest exponent
    picks the power's length. Each light is then one loop over the points, specialized
    to the light's kind (isotropic, one-sided, directional), the specular model and the
    power, and branch-free over the points (selects, no early exits), so it vectorizes.
    The polygon lights' closed form clips per point and runs after them. Points with a
    zero normal receive nothing (use that for uncovered samples).

    Parameters
    ----------
    n : int
        Points in the block (the first ``n`` entries of each buffer).
    px, py, pz : (>= n,) float64
        Positions.
    nx, ny, nz : (>= n,) float64
        Unit normals, already oriented, or zero.
    vx, vy, vz : (>= n,) float64
        Unit view vectors towards the eye.
    shin : (>= n,) float64
        Shininess of each point's material.
    points : (np, 13) float64
    dirs : (nd, 6) float64
    polys : (na, 18) float64
        Packed lights (:func:`pack_lights`). A point light of diffuse weight 0 adds only
        to S, and nothing at all under :data:`SPECULAR_NONE`; a polygon light only to D.
    model : int
        Specular model code; :data:`SPECULAR_NONE`: no specular term (S = 0).
    int_shin : bool
        Every ``shin`` is an integer in [0, 2047] (:func:`integer_shininess`): use the
        exact repeated-squaring power, which vectorizes; otherwise ``pow``.
    dr, dg, db : (>= n,) float64
        Receive ``sum_lights w * IL * max(N.L, 0)`` (w = fatt * emitter cosine).
    sr, sg, sb : (>= n,) float64
        Receive ``sum_lights w * IL * spec``.
    overwrite : bool
        Store the sums (the buffers' old contents are ignored, and set to 0 where there
        are no lights) instead of adding them to what the buffers hold.
    """
    spec = model != SPECULAR_NONE
    sums = (dr, dg, db, sr, sg, sb)
    if overwrite:
        # every light then adds, in the same order: 0 + x is x, so the sums are the same
        for t in range(n):
            dr[t] = dg[t] = db[t] = sr[t] = sg[t] = sb[t] = 0.0
    shared = spec and points.shape[0] + dirs.shape[0] > 0
    nv = np.empty(n if shared else 0)
    ke = np.empty(n if shared and int_shin else 0, np.int64)
    bits = -1  # -1: pow
    if shared:
        for t in range(n):
            nv[t] = nx[t] * vx[t] + ny[t] * vy[t] + nz[t] * vz[t]
        bits = power_bits(shin, n, int_shin, ke)
    for k in range(points.shape[0]):
        if not spec and points[k, 12] == 0.0:
            continue  # a specular-only sub-light where no specular term is wanted
        ex, ey, ez = points[k, 9], points[k, 10], points[k, 11]
        light = (points[k, 0], points[k, 1], points[k, 2], points[k, 3], points[k, 4],
                 points[k, 5], points[k, 6], points[k, 7], points[k, 8], ex, ey, ez,
                 points[k, 12])
        if ex * ex + ey * ey + ez * ez > 0.0:
            _light_pass(n, _ONE_SIDED, model, bits, light, px, py, pz, nx, ny, nz, vx, vy,
                        vz, nv, shin, ke, sums)
        else:
            _light_pass(n, _ISOTROPIC, model, bits, light, px, py, pz, nx, ny, nz, vx, vy,
                        vz, nv, shin, ke, sums)
    for k in range(dirs.shape[0]):
        light = (-dirs[k, 0], -dirs[k, 1], -dirs[k, 2], dirs[k, 3], dirs[k, 4], dirs[k, 5],
                 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
        _light_pass(n, _DIRECTIONAL, model, bits, light, px, py, pz, nx, ny, nz, vx, vy,
                    vz, nv, shin, ke, sums)
    for k in range(polys.shape[0]):
        for t in range(n):
            _polygon_sample(t, polys, k, px, py, pz, nx, ny, nz, sums)


@njit(**_DEVICE)
def _light_pass(n, kind, model, bits, light, px, py, pz, nx, ny, nz, vx, vy, vz, nv, shin,
                ke, sums):
    """One light over the block's points: one loop per specular model and power length,
    each calling :func:`_light_sample` with constants, so that no loop tests them."""
    if model == SPECULAR_NONE:
        for t in range(n):
            _light_sample(t, kind, SPECULAR_NONE, 0, light, px, py, pz, nx, ny, nz, vx, vy,
                          vz, nv, shin, ke, sums)
    elif model == 1:
        if bits == _SHORT_POWER_BITS:
            for t in range(n):
                _light_sample(t, kind, 1, _SHORT_POWER_BITS, light, px, py, pz, nx, ny, nz,
                              vx, vy, vz, nv, shin, ke, sums)
        elif bits == _POWER_BITS:
            for t in range(n):
                _light_sample(t, kind, 1, _POWER_BITS, light, px, py, pz, nx, ny, nz, vx,
                              vy, vz, nv, shin, ke, sums)
        else:
            for t in range(n):
                _light_sample(t, kind, 1, -1, light, px, py, pz, nx, ny, nz, vx, vy, vz,
                              nv, shin, ke, sums)
    else:
        if bits == _SHORT_POWER_BITS:
            for t in range(n):
                _light_sample(t, kind, 0, _SHORT_POWER_BITS, light, px, py, pz, nx, ny, nz,
                              vx, vy, vz, nv, shin, ke, sums)
        elif bits == _POWER_BITS:
            for t in range(n):
                _light_sample(t, kind, 0, _POWER_BITS, light, px, py, pz, nx, ny, nz, vx,
                              vy, vz, nv, shin, ke, sums)
        else:
            for t in range(n):
                _light_sample(t, kind, 0, -1, light, px, py, pz, nx, ny, nz, vx, vy, vz,
                              nv, shin, ke, sums)


@njit(**_DEVICE)
def _polygon_sample(t, polys, k, px, py, pz, nx, ny, nz, sums):
    """Polygon light ``k``'s diffuse term ``L N.Phi`` at point ``t``, added to the D
    sums."""
    dr, dg, db, _, _, _ = sums
    e = polygon_irradiance(px[t], py[t], pz[t], nx[t], ny[t], nz[t], polys, k)
    dr[t] += polys[k, 12] * e
    dg[t] += polys[k, 13] * e
    db[t] += polys[k, 14] * e


@njit(**_DEVICE)
def _light_sample(t, kind, model, bits, light, px, py, pz, nx, ny, nz, vx, vy, vz, nv, shin,
                  ke, sums):
    """One light's terms at point ``t`` of :func:`light_block`'s buffers, added to its
    ``sums`` (dr, dg, db, sr, sg, sb).

    ``light`` is (position or, for a directional light, the unit L; IL; a0, a1, a2;
    emitter normal; diffuse weight). ``kind``, ``model`` (:data:`SPECULAR_NONE`: S gets
    0) and ``bits`` (the power's length, -1 for ``pow``) are constants at every call.
    ``nv`` holds N.V and ``ke`` the integer exponents per point. (Few enough arguments
    that Python passes them one by one: numba inlines no ``*args`` call.)
    """
    lpx, lpy, lpz, ir, ig, ib, a0, a1, a2, ex, ey, ez, diffuse = light
    dr, dg, db, sr, sg, sb = sums
    if kind == _DIRECTIONAL:
        lx, ly, lz = lpx, lpy, lpz
        w = 1.0
    else:
        lx = lpx - px[t]
        ly = lpy - py[t]
        lz = lpz - pz[t]
        d2 = lx * lx + ly * ly + lz * lz
        d = math.sqrt(d2)
        den = a0 + a1 * d + a2 * d2
        # one division for both 1/d and fatt = 1/den
        q = 1.0 / (d * den) if d2 > 0.0 else 0.0
        inv = den * q
        w = d * q
        lx *= inv
        ly *= inv
        lz *= inv
        if kind == _ONE_SIDED:
            c = -(ex * lx + ey * ly + ez * lz)
            w = w * c if c > 0.0 else 0.0
    ndl = nx[t] * lx + ny[t] * ly + nz[t] * lz
    s = 0.0
    if model != SPECULAR_NONE:
        if model == 1:
            hx, hy, hz = lx + vx[t], ly + vy[t], lz + vz[t]
            h2 = hx * hx + hy * hy + hz * hz
            hinv = 1.0 / math.sqrt(h2) if h2 > 0.0 else 0.0
            c = (nx[t] * hx + ny[t] * hy + nz[t] * hz) * hinv
        else:
            c = 2.0 * ndl * nv[t] - (lx * vx[t] + ly * vy[t] + lz * vz[t])
        c = c if c > 0.0 else 0.0
        s = int_power(c, ke[t], bits) if bits > 0 else c ** shin[t]
    lit = ndl > 0.0
    wd = w * ndl if lit else 0.0
    ws = w * s if lit else 0.0
    # diffuse is 1.0 (exact: the same bits) or 0.0, and loop-invariant (hoisted)
    dr[t] += (ir * diffuse) * wd
    dg[t] += (ig * diffuse) * wd
    db[t] += (ib * diffuse) * wd
    sr[t] += ir * ws
    sg[t] += ig * ws
    sb[t] += ib * ws


@njit(**_DEVICE)
def combine(m, mats, ambient, dr, dg, db, sr, sg, sb):
    """``I = Ia*Ka + Kd*D + Ks*S`` for material ``m``: (r, g, b) tuple of float64."""
    return (ambient[0] * mats[m, 0] + mats[m, 3] * dr + mats[m, 6] * sr,
            ambient[1] * mats[m, 1] + mats[m, 4] * dg + mats[m, 7] * sg,
            ambient[2] * mats[m, 2] + mats[m, 5] * db + mats[m, 8] * sb)


@njit(**_DEVICE)
def combine_block(n, bm, mb, mats, ambient, buf, d, s):
    """``I = Ia*Ka + Kd*D + Ks*S`` over the first ``n`` points of a block, into its D rows.

    ``buf`` (rows, >= n) float64 holds D in rows d, d + 1, d + 2 and S in rows s, s + 1,
    s + 2. Where every point has material ``bm`` (>= 0, the usual case: materials are per
    object) the loops run per channel and vectorize; else (``bm`` < 0) each point takes
    its own material ``mb[t]`` (:func:`combine`).
    """
    if bm >= 0:
        for c in range(3):
            a = ambient[c] * mats[bm, c]
            kd = mats[bm, 3 + c]
            ks = mats[bm, 6 + c]
            for t in range(n):
                buf[d + c, t] = a + kd * buf[d + c, t] + ks * buf[s + c, t]
    else:
        for t in range(n):
            r, g, b = combine(np.uint32(mb[t]), mats, ambient, buf[d, t], buf[d + 1, t],
                              buf[d + 2, t], buf[s, t], buf[s + 1, t], buf[s + 2, t])
            buf[d, t], buf[d + 1, t], buf[d + 2, t] = r, g, b


# --------------------------------------------------------------------------- the box filter
@njit(**_DEVICE)
def add_samples(n, pix, src, c, acc):
    """Add the colours of samples ``0 .. n - 1`` to their pixels' sums.

    ``src`` (rows, >= n) float64 holds sample ``t``'s colour in rows c, c + 1, c + 2;
    ``pix`` (>= n,) int its pixel, a column of ``acc`` (3, pixels) float64.
    """
    for t in range(n):
        p = pix[t]
        acc[0, p] += src[c, t]
        acc[1, p] += src[c + 1, t]
        acc[2, p] += src[c + 2, t]


@njit(**_DEVICE)
def write_means(acc, npx, inv_ns, out, i, j0):
    """Pixels ``j0 .. j0 + npx - 1`` of row ``i`` of ``out`` (H, W, 3) float32: the sums
    ``acc[:, 0 .. npx - 1]`` times ``inv_ns`` (1 / samples per pixel; uncovered samples
    add 0)."""
    for jj in range(npx):
        out[i, j0 + jj, 0] = acc[0, jj] * inv_ns
        out[i, j0 + jj, 1] = acc[1, jj] * inv_ns
        out[i, j0 + jj, 2] = acc[2, jj] * inv_ns


# --------------------------------------------------------------------------- shared kernels
@njit(parallel=True, **KERNEL)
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


@njit(parallel=True, **KERNEL)
def _illuminate_points_kernel(pts, nrm, view, mat, mats, ambient, points, dirs, polys, model,
                              int_shin, two_sided, spec_mat, out):
    n = pts.shape[0]
    nblocks = (n + BLOCK - 1) // BLOCK
    for blk in prange(nblocks):
        t0 = blk * BLOCK
        cnt = min(BLOCK, n - t0)
        buf = np.empty((16, BLOCK))
        spec = False  # some point of the block has a material with ks != 0
        for t in range(cnt):
            u = t0 + t
            spec = spec or spec_mat[mat[u]]
            nx, ny, nz = nrm[u, 0], nrm[u, 1], nrm[u, 2]
            vx, vy, vz = view[u, 0], view[u, 1], view[u, 2]
            if two_sided and nx * vx + ny * vy + nz * vz < 0.0:
                nx, ny, nz = -nx, -ny, -nz
            buf[0, t], buf[1, t], buf[2, t] = pts[u, 0], pts[u, 1], pts[u, 2]
            buf[3, t], buf[4, t], buf[5, t] = nx, ny, nz
            buf[6, t], buf[7, t], buf[8, t] = vx, vy, vz
            buf[9, t] = mats[mat[u], 9]
        light_block(cnt, buf[0], buf[1], buf[2], buf[3], buf[4], buf[5], buf[6], buf[7],
                    buf[8], buf[9], points, dirs, polys, model if spec else SPECULAR_NONE,
                    int_shin, buf[10], buf[11], buf[12], buf[13], buf[14], buf[15], True)
        for t in range(cnt):
            u = t0 + t
            r, g, b = combine(mat[u], mats, ambient, buf[10, t], buf[11, t], buf[12, t],
                              buf[13, t], buf[14, t], buf[15, t])
            out[u, 0] = r
            out[u, 1] = g
            out[u, 2] = b


def illuminate_points(points, normals, view, material, materials, lights, specular="phong",
                      two_sided=False):
    """Evaluate the illumination model at many points (the block evaluator, in parallel).

    Parameters
    ----------
    points : (n, 3) float
        World-space positions.
    normals : (n, 3) float
        Unit normals (zero: ambient only).
    view : (n, 3) float
        Unit view vectors from each point towards the eye.
    material : int or (n,) int
        Material index (into ``materials``) per point.
    materials : MaterialTable
    lights : LightTable
    specular : {"phong", "blinn"}
    two_sided : bool
        Flip each normal towards the viewer where N.V < 0 first.

    Returns
    -------
    (n, 3) float64
        Linear RGB intensity.
    """
    pts = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 3))
    nrm = np.ascontiguousarray(np.asarray(normals, np.float64).reshape(-1, 3))
    view = np.ascontiguousarray(np.asarray(view, np.float64).reshape(-1, 3))
    mat = np.ascontiguousarray(np.broadcast_to(np.asarray(material, np.int64), (len(pts),)))
    mats = pack_materials(materials)
    spec_mat = specular_materials(mats)
    if not spec_mat.any():
        lights = without_specular_only(lights)
    ambient, pl, dl, pg = pack_lights(lights)
    out = np.empty((len(pts), 3), np.float64)
    _illuminate_points_kernel(pts, nrm, view, mat, mats, ambient, pl, dl, pg,
                              specular_code(specular), integer_shininess(mats),
                              bool(two_sided), spec_mat, out)
    return out


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
