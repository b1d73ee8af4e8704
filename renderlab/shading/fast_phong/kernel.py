"""Fast Phong shading (Bishop and Weimer, SIGGRAPH 1986): the compiled kernel.

The course's steps, stated plainly, are :mod:`.reference`; this module is the same method
arranged for speed (a parallel per-triangle set-up table, runs of forward differences in
four interleaved chains, branch-free lighting over a row's samples).

Formulation
-----------
Per visible triangle, in raster space (x, y) (pixels; sample positions are the pixel's
corner plus ``FragmentBuffer.offsets``):

* **The normal is a linear function N = Ax + By + C over the triangle**: the vertex normals
  (``Geometry.normals``, negated where the eye is behind the face's plane, as
  :mod:`~renderlab.shading.phong` does) interpolated with the triangle's *screen-space*
  (affine) barycentrics, A, B, C solved from the three vertex equations
  ``N_k = A x_k + B y_k + C``. Exact Phong interpolates with perspective-correct
  barycentrics instead: that is this method's own approximation (none with an
  orthographic camera, where the two coincide). N is not normalized as a vector: the
  ratios below divide by |N| = sqrt(N.N).
* The surface point P is interpolated the same way, so a point light's
  ``L = p_light - P`` and the view vector ``V = eye - P`` are affine over the triangle
  too: "L interpolated like N". A parallel light's L and an orthographic camera's V are
  constant.
* **Diffuse: the course's ratio** ``L.N / (|L| |N|)``. ``L.N``, ``|N|^2`` and ``|L|^2``
  are polynomials of degree <= 2 in (x, y) (``L.N`` of degree 1 for a parallel light),
  each evaluated *incrementally along the scan line* by forward differences (two
  additions per sample), then one square root and one division per sample: exact for the
  interpolated N and L. The attenuation uses ``d = |L| = sqrt(|L|^2)`` and a one-sided
  emitter's cosine ``-n_e.L / |L|`` (``n_e.L`` linear): also exact for the interpolated L.
* **Specular: the second-order Taylor expansion.** The specular cosine c(x, y) - with
  n, l, v the unit vectors of the interpolated N, L, V, ``c = R.V = 2(n.l)(n.v) - l.v``
  for ``specular: phong`` and ``c = n.h``, ``h = (l + v)/|l + v|``, for ``specular: blinn``
  - is replaced by its second-order Taylor polynomial about the triangle's screen
  centroid (x_c, y_c),
  ``c^ = c + c_x dx + c_y dy + (c_xx dx^2 + 2 c_xy dx dy + c_yy dy^2) / 2``,
  whose six coefficients come from the exact first and second derivatives of c at the
  centroid (once per triangle and light). c^ is evaluated by forward differences like the
  diffuse terms, clamped to [0, 1] (c itself lies in [-1, 1]; clamping only brings c^
  nearer to ``max(c, 0)``) and raised to the power n per sample, as Bishop and Weimer raise
  their expanded N.H to the power n (they read it from a table). As in the model the
  specular term is 0 where N.L <= 0 (the exact ratio decides).
  With a constant normal, light and view (a flat triangle, parallel lights, an
  orthographic camera) c is constant, the expansion is exact and the result is Phong's.

An exact area light (``sampling: exact``) adds its diffuse term by Lambert's closed form
(:func:`~renderlab.shading.illumination.polygon_irradiance`) per sample, at the
screen-affine P and N of this method (recovered from the buffer's barycentrics), not by
forward differences: it is no polynomial. Its sub-lights keep their specular quadratics
and add nothing to D; a row whose materials all have ks = 0 skips them.

Forward differences run over each scan-line run of consecutive pixels that see the same
triangle (per sub-sample index); a run starts with a direct evaluation (runs of 8 pixels or
more keep four interleaved chains stepping 4 pixels, still two additions per sample).
Triangles that cannot be projected affinely (a vertex nearer than the near plane, which the
rasterizer clips; or a degenerate screen triangle) take the buffer's perspective-correct
barycentrics (b1, b2) as their parameters instead of (x, y), expanded about (1/3, 1/3) and
evaluated directly per sample. A buffer that is not laid out as the image (the A-buffer's
compositor stacks layers and samples into one, :mod:`~renderlab.shading.composite`) has no
scan lines: there each sample's raster position is recovered from its perspective-correct
barycentrics b (the screen-affine ones are ``l_k = b_k w_k / sum_j b_j w_j``, w_k the
corners' clip w) and the same quadratics are evaluated at it directly. Where the
interpolated normal is shorter than ``TOL.zero_normal`` (cancelling vertex normals) a
sample is lit exactly with the face normal at its perspective-correct point, as in Phong.

The bound (what ``tests/shading/test_fast_phong_bound.py`` asserts)
-------------------------------------------------------------------
For a sample p of triangle T let g(t) = c(p_c + t (p - p_c)), t in [0, 1], along the
segment from the centroid. Taylor's theorem with the Lagrange remainder:
``|c^(p) - c(p)| = |g'''(xi)| / 6`` for some xi in (0, 1).

*Lemma (the unit vector of an affine vector).* Let X(t) = X_0 + t U and x = X/|X|. Then
``|x'| <= a``, ``|x''| <= (2/sqrt 3) a^2`` and ``|x'''| <= 3 a^3`` with ``a = |U| / |X(t)|``.
Proof: x turns in the plane of the line and the origin. With q the distance from the
origin to the line and s = |U|(t - t_0)/q (t_0 the foot of the perpendicular), the angle
is theta = atan(s) and kappa = |U|/q, ``a = kappa / sqrt(1 + s^2)``:
``theta' = kappa/(1+s^2)``, ``theta'' = -2 kappa^2 s/(1+s^2)^2``,
``theta''' = kappa^3 (6 s^2 - 2)/(1+s^2)^3``, and ``|x'| = theta'``,
``|x''|^2 = theta'^4 + theta''^2``, ``|x'''|^2 = (theta''' - theta'^3)^2 + 9 theta'^2 theta''^2``,
which give ``|x'| = a / sqrt(1+s^2)``, ``|x''| = a^2 sqrt(1+4s^2)/(1+s^2) <= (2/sqrt 3) a^2``
(the maximum, at s^2 = 1/2) and ``|x'''| = 3 a^3 sqrt(1+4s^4)/(1+s^2)^(3/2) <= 3 a^3``
(since 1 + 4s^4 <= (1 + s^2)^3). On the segment, for N (and likewise L, V),
``a(xi) <= omega_N = max_k |N_k - N_c| / m_N``, N_c = N(p_c) the mean of the three (oriented)
vertex normals, m_N a lower bound of |N| over T (e.g. ``|N_c| - max_k |N_k - N_c|``, or the
distance from 0 to the plane through N_0, N_1, N_2). omega is the largest turning rate of
the unit vector, in radians per unit of the segment, over any segment from the centroid
within T: roughly the angle between the centroid's normal and the farthest vertex normal.

(i) *Only N varies* (parallel lights, orthographic camera: L, V constant).
Phong (R.V): on the great circle n = cos(theta) e1 + sin(theta) e2 that n follows,
``2 (n.l)(n.v) = beta + rho cos(2 theta - phi)`` with ``rho = |l_plane| |v_plane| <= 1``;
with psi = 2 theta - phi, ``|g'''| <= rho sqrt((psi'^3 - psi''')^2 + 9 psi'^2 psi''^2)
= 12 rho kappa^3 / (1+s^2)^2 <= 12 a^3``, so ``|c^ - c| <= 2 omega_N^3``.
Blinn (n.h, h constant): ``|g'''| <= |n'''| <= 3 a^3``, so ``|c^ - c| <= omega_N^3 / 2``.

(ii) *N, L and V all vary* (point lights, perspective), with rates a = omega_N,
b = omega_L, e = omega_V over T: the lemma bounds the k-th derivative of each unit vector
by mu_k times its rate^k (mu = 1, 1, 2/sqrt 3, 3), so Leibniz' rule (and Faa di Bruno's
for Blinn's normalization) makes the third Taylor coefficient of c at any xi at most the
t^3 coefficient of a majorant series. With ``E(s) = 1 + s + s^2/sqrt(3) + s^3/2``
(= sum mu_k s^k / k!) and [t^3] the t^3 coefficient:

* Phong: ``|c^ - c| <= [t^3] (2 E(at)^2 E(bt) E(et) + E(bt) E(et))``;
* Blinn: h = (l + v) / sqrt(2 + 2 l.v), so with sigma a lower bound of |l + v| over T
  (e.g. ``|l_c + v_c| - b - e``):
  ``|c^ - c| <= [t^3] (E(at) E(bt) + E(at) E(et))
  * (1 - 2 (E(bt) E(et) - 1)/sigma^2)^(-1/2) / sigma``.

Both are O(omega^3): halving the triangles' size divides the Taylor error by about 8.

(iii) *From the cosine to the image.* For shininess n >= 1 the mean value theorem on
``x^n`` over [0, 1] gives ``|c^+^n - c+^n| <= n min(1, c+ + eps)^(n-1) eps`` with eps the
bound of (i) or (ii) and c+ = max(c, 0) (and the difference is at most 1: both powers lie
in [0, 1]; the test takes the smaller). Everything else (the diffuse ratio, attenuation,
emitter cosine, the lit test N.L > 0) is exact for the interpolated vectors, so per
channel

    |I_fast - I_affine| <= sum over lights of  w * IL * Ks * n * min(1, c+ + eps)^(n-1) * eps

where I_affine is the illumination model evaluated exactly with the screen-affine N, L, V
(w = attenuation times emitter cosine), plus float rounding. With an orthographic camera
I_affine *is* exact Phong (the barycentrics coincide): the test asserts this bound against
:func:`~renderlab.shading.phong.shade_phong` on a sphere under parallel light. With a
perspective camera and point lights it asserts (ii) against I_affine computed independently
with :func:`~renderlab.shading.illumination.illuminate_points`; the remaining difference
to exact Phong is the screen-affine interpolation, which this bound does not cover
(``benchmarks/fast_phong.py`` measures the total against Phong by subdivision level).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from renderlab._threads import threads_for
from renderlab.shading.illumination import (KERNEL, add_samples, combine_block, face_side,
                                            illuminate, int_power, integer_shininess,
                                            light_source, pack_camera, pack_lights,
                                            pack_materials, polygon_irradiance, power_bits,
                                            specular_code, specular_materials,
                                            view_vector, without_specular_only,
                                            write_means)
from renderlab.tolerances import TOL

__all__ = ["shade_fast_phong", "taylor_coefficients"]

_DEV = dict(cache=True, error_model="numpy")

#: Per-face table layout: mode (0 raster, 1 barycentric), the expansion point (x_c, y_c),
#: the face side (+-1), the raster edges x1 - x0, x2 - x0, y1 - y0, y2 - y0 and the corners'
#: clip w (to recover a sample's raster position from its barycentrics), then quadratics of
#: 6 coefficients (q0, qx, qy, qxx, qxy, qyy in dx = x - x_c, dy = y - y_c): |N|^2, then per
#: light L.N, |L|^2, c^ (specular), n_e.L.
_HEAD = 11
_PER_LIGHT = 4

_Z3 = (0.0, 0.0, 0.0)

#: Visible triangles above which the setup runs in parallel.
_PARALLEL_SETUP = 16384


# --------------------------------------------------------------------------- small vector algebra
@njit(**_DEV)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(**_DEV)
def _lc(p, a, q, b):
    """p*a + q*b for 3-tuples a, b."""
    return (p * a[0] + q * b[0], p * a[1] + q * b[1], p * a[2] + q * b[2])


@njit(**_DEV)
def _lc3(p, a, q, b, r, c):
    return (p * a[0] + q * b[0] + r * c[0], p * a[1] + q * b[1] + r * c[1],
            p * a[2] + q * b[2] + r * c[2])


@njit(**_DEV)
def _unit_jet(s, sx, sy, sxx, sxy, syy):
    """h = S/|S| and its partial derivatives to second order from those of S.

    With rho = |S|: rho_u = h.S_u, h_u = (S_u - h rho_u)/rho,
    rho_uw = h_u.S_w + h.S_uw, h_uw = (S_uw - h_u rho_w - h_w rho_u - h rho_uw)/rho.

    Returns ok (False where S = 0) and the jet (h, h_x, h_y, h_xx, h_xy, h_yy).
    """
    r2 = _dot(s, s)
    if not r2 > 0.0:
        return False, (_Z3, _Z3, _Z3, _Z3, _Z3, _Z3)
    ir = 1.0 / math.sqrt(r2)
    h = _lc(ir, s, 0.0, s)
    rx = _dot(h, sx)
    ry = _dot(h, sy)
    hx = _lc(ir, sx, -rx * ir, h)
    hy = _lc(ir, sy, -ry * ir, h)
    rxx = _dot(hx, sx) + _dot(h, sxx)
    rxy = _dot(hx, sy) + _dot(h, sxy)
    ryy = _dot(hy, sy) + _dot(h, syy)
    hxx = _lc3(ir, sxx, -2.0 * rx * ir, hx, -rxx * ir, h)
    hxy = _lc3(ir, sxy, -ry * ir, hx, -ir, _lc(rx, hy, rxy, h))
    hyy = _lc3(ir, syy, -2.0 * ry * ir, hy, -ryy * ir, h)
    return True, (h, hx, hy, hxx, hxy, hyy)


@njit(**_DEV)
def _dot_jet(a, b):
    """The jet (value, d/dx, d/dy, d2/dx2, d2/dxdy, d2/dy2) of a.b from the jets of a, b."""
    return (_dot(a[0], b[0]),
            _dot(a[1], b[0]) + _dot(a[0], b[1]),
            _dot(a[2], b[0]) + _dot(a[0], b[2]),
            _dot(a[3], b[0]) + 2.0 * _dot(a[1], b[1]) + _dot(a[0], b[3]),
            _dot(a[4], b[0]) + _dot(a[1], b[2]) + _dot(a[2], b[1]) + _dot(a[0], b[4]),
            _dot(a[5], b[0]) + 2.0 * _dot(a[2], b[2]) + _dot(a[0], b[5]))


@njit(**_DEV)
def _spec_jet(n, l, v, model):
    """Jet of the specular cosine: 2(n.l)(n.v) - l.v (model 0) or n.h (model 1)."""
    if model == 1:
        ok, h = _unit_jet(_lc(1.0, l[0], 1.0, v[0]), _lc(1.0, l[1], 1.0, v[1]),
                          _lc(1.0, l[2], 1.0, v[2]), _lc(1.0, l[3], 1.0, v[3]),
                          _lc(1.0, l[4], 1.0, v[4]), _lc(1.0, l[5], 1.0, v[5]))
        if not ok:
            return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # L = -V: no halfway vector
        return _dot_jet(n, h)
    a = _dot_jet(n, l)
    b = _dot_jet(n, v)
    d = _dot_jet(l, v)
    return (2.0 * a[0] * b[0] - d[0],
            2.0 * (a[1] * b[0] + a[0] * b[1]) - d[1],
            2.0 * (a[2] * b[0] + a[0] * b[2]) - d[2],
            2.0 * (a[3] * b[0] + 2.0 * a[1] * b[1] + a[0] * b[3]) - d[3],
            2.0 * (a[4] * b[0] + a[1] * b[2] + a[2] * b[1] + a[0] * b[4]) - d[4],
            2.0 * (a[5] * b[0] + 2.0 * a[2] * b[2] + a[0] * b[5]) - d[5])


@njit(**_DEV)
def _affine_jet(x, xa, xb):
    return (x, xa, xb, _Z3, _Z3, _Z3)


@njit(**_DEV)
def _put_product(coef, s, base, xc, xa, xb, yc, ya, yb):
    """Store the quadratic X.Y of two affine vectors X = xc + xa dx + xb dy, Y likewise."""
    coef[s, base] = _dot(xc, yc)
    coef[s, base + 1] = _dot(xa, yc) + _dot(xc, ya)
    coef[s, base + 2] = _dot(xb, yc) + _dot(xc, yb)
    coef[s, base + 3] = _dot(xa, ya)
    coef[s, base + 4] = _dot(xa, yb) + _dot(xb, ya)
    coef[s, base + 5] = _dot(xb, yb)


# --------------------------------------------------------------------------- triangle setup
@njit(parallel=True, **KERNEL)
def _setup_kernel(vis, verts, vnorms, faces, perspective, eye, forward, right, up, hw, hh,
                  width, height, near, points, dirs, model, coef):
    for s in prange(vis.shape[0]):
        _setup_face(s, vis[s], verts, vnorms, faces, perspective, eye, forward, right, up, hw,
                    hh, width, height, near, points, dirs, model, coef)


@njit(**KERNEL)
def _visible_slots(prim, n_faces):
    """Each visible face's row in the setup table (-1 for the others), and the visible
    faces in order of first appearance. Serial: one pass over the buffer costs less than
    starting a parallel region (which, on a loaded machine, waits for every thread)."""
    slot = np.full(n_faces, -1, np.int32)
    vis = np.empty(n_faces, np.int32)
    nv = 0
    flat = prim.reshape(prim.size)
    for t in range(flat.size):
        f = flat[t]
        if f >= 0 and slot[f] < 0:
            slot[f] = nv
            vis[nv] = f
            nv += 1
    return slot, vis[:nv]


@njit(**KERNEL)
def _setup_face(s, f, verts, vnorms, faces, perspective, eye, forward, right, up, hw, hh,
                width, height, near, points, dirs, model, coef):
    """Row ``s`` of the table for face ``f`` (a function of its own: numba's parfor pass
    mistakes the tuple algebra for array shapes)."""
    npts = points.shape[0]
    nl = npts + dirs.shape[0]
    ex, ey, ez = eye[0], eye[1], eye[2]
    fw = (forward[0], forward[1], forward[2])
    rt = (right[0], right[1], right[2])
    upv = (up[0], up[1], up[2])
    eyev = (ex, ey, ez)
    if True:
        i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
        p0 = (verts[i0, 0], verts[i0, 1], verts[i0, 2])
        p1 = (verts[i1, 0], verts[i1, 1], verts[i1, 2])
        p2 = (verts[i2, 0], verts[i2, 1], verts[i2, 2])
        e1 = _lc(1.0, p1, -1.0, p0)
        e2 = _lc(1.0, p2, -1.0, p0)
        fx = e1[1] * e2[2] - e1[2] * e2[1]
        fy = e1[2] * e2[0] - e1[0] * e2[2]
        fz = e1[0] * e2[1] - e1[1] * e2[0]
        if perspective:
            side = face_side(fx, fy, fz, ex - p0[0], ey - p0[1], ez - p0[2])
        else:
            side = face_side(fx, fy, fz, -fw[0], -fw[1], -fw[2])
        n0 = (side * vnorms[i0, 0], side * vnorms[i0, 1], side * vnorms[i0, 2])
        n1 = (side * vnorms[i1, 0], side * vnorms[i1, 1], side * vnorms[i1, 2])
        n2 = (side * vnorms[i2, 0], side * vnorms[i2, 1], side * vnorms[i2, 2])
        d1 = _lc(1.0, n1, -1.0, n0)
        d2 = _lc(1.0, n2, -1.0, n0)
        # raster positions of the corners (CameraModel.to_raster's arithmetic)
        q0 = _lc(1.0, p0, -1.0, eyev)
        q1 = _lc(1.0, p1, -1.0, eyev)
        q2 = _lc(1.0, p2, -1.0, eyev)
        z0, z1, z2 = _dot(q0, fw), _dot(q1, fw), _dot(q2, fw)
        affine = True
        if perspective:
            affine = min(z0, min(z1, z2)) >= near
            sx0, sy0 = hw * z0, hh * z0
            sx1, sy1 = hw * z1, hh * z1
            sx2, sy2 = hw * z2, hh * z2
        else:
            sx0 = sx1 = sx2 = hw
            sy0 = sy1 = sy2 = hh
        mode = 1.0
        xc = yc = 1.0 / 3.0
        ex1 = ex2 = ey1 = ey2 = 0.0
        na, nb, pa, pb = d1, d2, e1, e2  # derivatives in (b1, b2) (the fallback)
        if affine:
            x0 = (_dot(q0, rt) / sx0 + 1.0) * 0.5 * width
            y0 = (1.0 - _dot(q0, upv) / sy0) * 0.5 * height
            x1 = (_dot(q1, rt) / sx1 + 1.0) * 0.5 * width
            y1 = (1.0 - _dot(q1, upv) / sy1) * 0.5 * height
            x2 = (_dot(q2, rt) / sx2 + 1.0) * 0.5 * width
            y2 = (1.0 - _dot(q2, upv) / sy2) * 0.5 * height
            det = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            ext = max(max(abs(x1 - x0), abs(x2 - x0)), max(abs(y1 - y0), abs(y2 - y0)))
            if abs(det) > 1e-9 * ext * ext and math.isfinite(det):
                mode = 0.0
                ex1, ex2, ey1, ey2 = x1 - x0, x2 - x0, y1 - y0, y2 - y0
                xc = (x0 + x1 + x2) / 3.0
                yc = (y0 + y1 + y2) / 3.0
                # screen-affine barycentrics l1, l2 as functions of (x, y)
                l1x, l1y = (y2 - y0) / det, -(x2 - x0) / det
                l2x, l2y = -(y1 - y0) / det, (x1 - x0) / det
                na = _lc(l1x, d1, l2x, d2)
                nb = _lc(l1y, d1, l2y, d2)
                pa = _lc(l1x, e1, l2x, e2)
                pb = _lc(l1y, e1, l2y, e2)
        third = 1.0 / 3.0
        nc = _lc3(third, n0, third, n1, third, n2)
        pc = _lc3(third, p0, third, p1, third, p2)
        coef[s, 0] = mode
        coef[s, 1] = xc
        coef[s, 2] = yc
        coef[s, 3] = side
        coef[s, 4], coef[s, 5], coef[s, 6], coef[s, 7] = ex1, ex2, ey1, ey2
        if perspective:
            coef[s, 8], coef[s, 9], coef[s, 10] = z0, z1, z2
        else:
            coef[s, 8] = coef[s, 9] = coef[s, 10] = 1.0
        _put_product(coef, s, _HEAD, nc, na, nb, nc, na, nb)            # |N|^2
        okn, njet = _unit_jet(nc, na, nb, _Z3, _Z3, _Z3)
        if perspective:
            okv, vjet = _unit_jet(_lc(-1.0, pc, 1.0, eyev), _lc(-1.0, pa, 0.0, pa),
                                  _lc(-1.0, pb, 0.0, pb), _Z3, _Z3, _Z3)
        else:
            okv, vjet = True, _affine_jet((-fw[0], -fw[1], -fw[2]), _Z3, _Z3)
        for k in range(nl):
            base = _HEAD + 6 * (1 + _PER_LIGHT * k)
            if k < npts:
                lp = (points[k, 0], points[k, 1], points[k, 2])
                lc = _lc(1.0, lp, -1.0, pc)
                la = _lc(-1.0, pa, 0.0, pa)
                lb = _lc(-1.0, pb, 0.0, pb)
                _put_product(coef, s, base, lc, la, lb, nc, na, nb)       # L.N
                _put_product(coef, s, base + 6, lc, la, lb, lc, la, lb)   # |L|^2
                ne = (points[k, 9], points[k, 10], points[k, 11])
                okl, ljet = _unit_jet(lc, la, lb, _Z3, _Z3, _Z3)
            else:
                kd = k - npts
                lc = (-dirs[kd, 0], -dirs[kd, 1], -dirs[kd, 2])
                _put_product(coef, s, base, lc, _Z3, _Z3, nc, na, nb)     # L.N, linear
                coef[s, base + 6] = 1.0                                    # |L|^2 = 1
                for r in range(1, 6):
                    coef[s, base + 6 + r] = 0.0
                ne = _Z3
                la = lb = _Z3
                okl, ljet = True, _affine_jet(lc, _Z3, _Z3)
            # n_e . L (linear)
            coef[s, base + 18] = _dot(ne, lc)
            coef[s, base + 19] = _dot(ne, la)
            coef[s, base + 20] = _dot(ne, lb)
            coef[s, base + 21] = coef[s, base + 22] = coef[s, base + 23] = 0.0
            # the specular cosine's second-order Taylor polynomial about the centroid
            if okn and okl and okv:
                c = _spec_jet(njet, ljet, vjet, model)
            else:
                c = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            coef[s, base + 12] = c[0]
            coef[s, base + 13] = c[1]
            coef[s, base + 14] = c[2]
            coef[s, base + 15] = 0.5 * c[3]
            coef[s, base + 16] = c[4]
            coef[s, base + 17] = 0.5 * c[5]


@njit(**_DEV)
def _forward_differences(out, n0, ln, dx0, alpha, beta, gamma):
    """``out[n0 + t] = alpha + beta dx + gamma dx^2`` at dx = dx0 + t, t < ln, by forward
    differences: each value from the previous one by two additions (value += first
    difference, first difference += second difference, 2 gamma). Runs of 8 or more take
    four interleaved lanes stepping 4 pixels (second difference 32 gamma): the same two
    additions per sample, four independent chains the CPU overlaps."""
    if ln < 8:
        q = alpha + dx0 * (beta + dx0 * gamma)
        d = beta + gamma * (2.0 * dx0 + 1.0)
        dd = 2.0 * gamma
        for t in range(ln):
            out[n0 + t] = q
            q += d
            d += dd
        return
    x1, x2, x3 = dx0 + 1.0, dx0 + 2.0, dx0 + 3.0
    q0 = alpha + dx0 * (beta + dx0 * gamma)
    q1 = alpha + x1 * (beta + x1 * gamma)
    q2 = alpha + x2 * (beta + x2 * gamma)
    q3 = alpha + x3 * (beta + x3 * gamma)
    b4 = 4.0 * beta + 16.0 * gamma
    d0 = b4 + 8.0 * gamma * dx0
    d1 = b4 + 8.0 * gamma * x1
    d2 = b4 + 8.0 * gamma * x2
    d3 = b4 + 8.0 * gamma * x3
    dd = 32.0 * gamma
    m4 = ln - (ln & 3)
    for t in range(0, m4, 4):
        out[n0 + t] = q0
        out[n0 + t + 1] = q1
        out[n0 + t + 2] = q2
        out[n0 + t + 3] = q3
        q0 += d0
        q1 += d1
        q2 += d2
        q3 += d3
        d0 += dd
        d1 += dd
        d2 += dd
        d3 += dd
    rest = ln - m4
    if rest > 0:
        out[n0 + m4] = q0
    if rest > 1:
        out[n0 + m4 + 1] = q1
    if rest > 2:
        out[n0 + m4 + 2] = q2


# --------------------------------------------------------------------------- per-sample kernel
@njit(parallel=True, **KERNEL)
def _shade_kernel(prim, bary, offsets, slot, coef, nq, screen, verts, vnorms, faces, fmat,
                  mats, ambient, points, dirs, polys, model, int_shin, spec_mat, perspective,
                  eye, forward, zero_normal, out, runs):
    h, w, ns = prim.shape
    npts = points.shape[0]
    nl = npts + dirs.shape[0]
    npoly = polys.shape[0]
    inv_ns = 1.0 / ns
    zn2 = zero_normal * zero_normal
    third = 1.0 / 3.0
    for i in prange(h):
        val = np.empty((nq, w))     # the quadratics at each covered sample of the row
        sums = np.empty((6, w))     # D (0:3), S (3:6), then I (0:3)
        shin = np.empty(w)
        rn = np.empty(w)            # 1/|N|
        ke = np.empty(w, np.int64)  # integer exponents
        mb = np.empty(w, np.int32)
        col = np.empty(w, np.int32)
        fc = np.empty(w, np.int32)
        acc = np.zeros((3, w))
        nrun = 0
        for k in range(ns):
            ox, oy = offsets[k, 0], offsets[k, 1]
            y = i + oy
            # 1. the quadratics, incrementally along the scan line, one run at a time
            n = 0
            bm = np.int32(-1)  # the row's one material, -2 where it has several
            rspec = False      # some material of the row has ks != 0
            j = 0
            while j < w:
                f = prim[i, j, k]
                if f < 0:
                    j += 1
                    continue
                j1 = j + 1
                while j1 < w and prim[i, j1, k] == f:
                    j1 += 1
                ln = j1 - j
                s = slot[f]
                m = np.int32(fmat[f])
                if bm != m:
                    bm = m if bm == -1 else np.int32(-2)
                rspec = rspec or spec_mat[m]
                sh = mats[m, 9]
                for t in range(ln):
                    mb[n + t] = m
                    shin[n + t] = sh
                    col[n + t] = j + t
                    fc[n + t] = f
                if coef[s, 0] != 0.0 or not screen:  # evaluated directly per sample
                    for t in range(ln):
                        b1 = np.float64(bary[i, j + t, k, 0])
                        b2 = np.float64(bary[i, j + t, k, 1])
                        if coef[s, 0] != 0.0:  # parameters (b1, b2)
                            dx = b1 - third
                            dy = b2 - third
                        else:  # no scan lines: the raster position from the barycentrics
                            m0 = (1.0 - b1 - b2) * coef[s, 8]
                            m1 = b1 * coef[s, 9]
                            m2 = b2 * coef[s, 10]
                            sm = m0 + m1 + m2
                            l1 = m1 / sm - third
                            l2 = m2 / sm - third
                            dx = coef[s, 4] * l1 + coef[s, 5] * l2
                            dy = coef[s, 6] * l1 + coef[s, 7] * l2
                        for r in range(nq):
                            b = _HEAD + 6 * r
                            val[r, n + t] = (coef[s, b] + dx * (coef[s, b + 1]
                                                                + dx * coef[s, b + 3])
                                             + dy * (coef[s, b + 2] + dx * coef[s, b + 4]
                                                     + dy * coef[s, b + 5]))
                else:
                    dx0 = j + ox - coef[s, 1]
                    dy = y - coef[s, 2]
                    for r in range(nq):
                        b = _HEAD + 6 * r
                        # Q(dx, dy) = alpha + beta dx + gamma dx^2 along this scan line
                        alpha = coef[s, b] + dy * (coef[s, b + 2] + dy * coef[s, b + 5])
                        beta = coef[s, b + 1] + coef[s, b + 4] * dy
                        _forward_differences(val[r], n, ln, dx0, alpha, beta, coef[s, b + 3])
                    nrun += 1
                n += ln
                j = j1
            if n == 0:
                continue
            # 2. the lights (branch-free over the samples)
            for t in range(n):
                sums[0, t] = sums[1, t] = sums[2, t] = 0.0
                sums[3, t] = sums[4, t] = sums[5, t] = 0.0
            # what every light shares: 1/|N| and the integer exponents, once per sample
            for t in range(n):
                nn = val[0, t]
                rn[t] = 1.0 / math.sqrt(nn) if nn > 0.0 else 0.0
            bits = power_bits(shin, n, int_shin, ke)
            for lk in range(nl):
                (_, _, _, _, ir, ig, ib, a0, a1, a2, _, _, _, one_sided,
                 dw) = light_source(points, dirs, lk)
                if dw == 0.0 and not rspec:
                    continue  # a specular-only sub-light where every ks is 0
                light = (1 + _PER_LIGHT * lk, ir, ig, ib, a0, a1, a2, dw)
                if one_sided:
                    _light_pass(n, True, bits, light, val, rn, shin, ke, sums)
                else:
                    _light_pass(n, False, bits, light, val, rn, shin, ke, sums)
            # 2b. exact area lights' diffuse term, at the screen-affine P and N
            if npoly > 0:
                for t in range(n):
                    _polygon_diffuse(t, fc[t], slot[fc[t]], np.float64(bary[i, col[t], k, 0]),
                                     np.float64(bary[i, col[t], k, 1]), coef, verts, vnorms,
                                     faces, polys, zn2, sums)
            # 3. I = Ia*Ka + Kd*D + Ks*S into sums[0:3]
            combine_block(n, bm, mb, mats, ambient, sums, 0, 3)
            # 4. cancelling vertex normals: the face normal, lit exactly (as Phong)
            for t in range(n):
                if val[0, t] < zn2:
                    f = fc[t]
                    j = col[t]
                    side = coef[slot[f], 3]
                    i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
                    b1 = np.float64(bary[i, j, k, 0])
                    b2 = np.float64(bary[i, j, k, 1])
                    e1x, e1y, e1z = (verts[i1, 0] - verts[i0, 0], verts[i1, 1] - verts[i0, 1],
                                     verts[i1, 2] - verts[i0, 2])
                    e2x, e2y, e2z = (verts[i2, 0] - verts[i0, 0], verts[i2, 1] - verts[i0, 1],
                                     verts[i2, 2] - verts[i0, 2])
                    px = verts[i0, 0] + b1 * e1x + b2 * e2x
                    py = verts[i0, 1] + b1 * e1y + b2 * e2y
                    pz = verts[i0, 2] + b1 * e1z + b2 * e2z
                    fx = e1y * e2z - e1z * e2y
                    fy = e1z * e2x - e1x * e2z
                    fz = e1x * e2y - e1y * e2x
                    fl = math.sqrt(fx * fx + fy * fy + fz * fz)
                    qn = side / fl if fl > 0.0 else 0.0
                    vx, vy, vz = view_vector(px, py, pz, perspective, eye[0], eye[1], eye[2],
                                             forward[0], forward[1], forward[2])
                    r_, g_, b_ = illuminate(px, py, pz, fx * qn, fy * qn, fz * qn, vx, vy, vz,
                                            mb[t], mats, ambient, points, dirs, polys, model)
                    sums[0, t], sums[1, t], sums[2, t] = r_, g_, b_
            # 5. the box filter over each pixel's samples (uncovered ones add 0)
            add_samples(n, col, sums, 0, acc)
        write_means(acc, w, inv_ns, out, i, 0)
        runs[i] = nrun


@njit(**_DEV)
def _light_pass(n, one_sided, bits, light, val, rn, shin, ke, sums):
    """One light's terms over the row's samples ``0 .. n - 1``, added to ``sums``: one
    loop per power length, each calling :func:`_light_sample` with constants (so that
    no loop tests them, and each vectorizes)."""
    if bits == 7:
        for t in range(n):
            _light_sample(t, one_sided, 7, light, val, rn, shin, ke, sums)
    elif bits == 11:
        for t in range(n):
            _light_sample(t, one_sided, 11, light, val, rn, shin, ke, sums)
    else:
        for t in range(n):
            _light_sample(t, one_sided, -1, light, val, rn, shin, ke, sums)


@njit(**_DEV)
def _light_sample(t, one_sided, bits, light, val, rn, shin, ke, sums):
    """Light ``light`` = (its first quadratic's row, IL, a0, a1, a2, diffuse weight) at
    sample ``t`` from the quadratics ``val``: diffuse and specular terms added to
    ``sums`` rows 0:3 and 3:6. ``bits`` is :func:`int_power`'s length (-1: ``pow``);
    ``rn`` holds 1/|N| and ``ke`` the integer exponents per sample."""
    rln, ir, ig, ib, a0, a1, a2, dw = light
    ll = val[rln + 1, t]
    d = math.sqrt(ll) if ll > 0.0 else 0.0
    den = a0 + a1 * d + a2 * ll
    qq = 1.0 / (d * den) if ll > 0.0 else 0.0
    inv = den * qq  # 1/|L|
    wgt = d * qq    # fatt
    if one_sided:
        ce = -val[rln + 3, t] * inv
        wgt = wgt * ce if ce > 0.0 else 0.0
    ndl = val[rln, t] * inv * rn[t]  # L.N / (|L| |N|)
    c = min(max(val[rln + 2, t], 0.0), 1.0)
    sp = int_power(c, ke[t], bits) if bits > 0 else c ** shin[t]
    lit = ndl > 0.0
    wd = wgt * ndl if lit else 0.0
    ws = wgt * sp if lit else 0.0
    # diffuse weight 1.0 (exact: the same bits) or 0.0, loop-invariant (hoisted)
    sums[0, t] += (ir * dw) * wd
    sums[1, t] += (ig * dw) * wd
    sums[2, t] += (ib * dw) * wd
    sums[3, t] += ir * ws
    sums[4, t] += ig * ws
    sums[5, t] += ib * ws


@njit(**_DEV)
def _polygon_diffuse(t, f, s, b1, b2, coef, verts, vnorms, faces, polys, zn2, sums):
    """Add the polygon lights' ``L N.Phi`` to sample ``t``'s D sums (``sums`` rows 0:3),
    P and N interpolated like the method's own (screen-affine barycentrics, recovered from
    the perspective-correct ``b1, b2`` with the corners' clip w; the barycentric mode's
    parameters are b1, b2 themselves). Samples whose N cancels are left to step 4."""
    if coef[s, 0] == 0.0:
        m0 = (1.0 - b1 - b2) * coef[s, 8]
        m1 = b1 * coef[s, 9]
        m2 = b2 * coef[s, 10]
        sm = m0 + m1 + m2
        b1 = m1 / sm
        b2 = m2 / sm
    side = coef[s, 3]
    i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
    b0 = 1.0 - b1 - b2
    px = b0 * verts[i0, 0] + b1 * verts[i1, 0] + b2 * verts[i2, 0]
    py = b0 * verts[i0, 1] + b1 * verts[i1, 1] + b2 * verts[i2, 1]
    pz = b0 * verts[i0, 2] + b1 * verts[i1, 2] + b2 * verts[i2, 2]
    nx = side * (b0 * vnorms[i0, 0] + b1 * vnorms[i1, 0] + b2 * vnorms[i2, 0])
    ny = side * (b0 * vnorms[i0, 1] + b1 * vnorms[i1, 1] + b2 * vnorms[i2, 1])
    nz = side * (b0 * vnorms[i0, 2] + b1 * vnorms[i1, 2] + b2 * vnorms[i2, 2])
    nn = nx * nx + ny * ny + nz * nz
    if nn < zn2:
        return
    q = 1.0 / math.sqrt(nn)
    for g in range(polys.shape[0]):
        e = polygon_irradiance(px, py, pz, nx * q, ny * q, nz * q, polys, g)
        sums[0, t] += polys[g, 12] * e
        sums[1, t] += polys[g, 13] * e
        sums[2, t] += polys[g, 14] * e


def taylor_coefficients(faces, geometry, camera, lights, specular="phong"):
    """The per-triangle setup: expansion points and quadratic coefficients.

    Parameters
    ----------
    faces : (m,) int
        Face indices to set up.
    geometry : Geometry
    camera : CameraModel
    lights : LightTable
    specular : {"phong", "blinn"}

    Returns
    -------
    (m, 4 + 6 (1 + 4 nl)) float64
        Per face: mode (0: parameters are raster x, y; 1: the perspective-correct (b1, b2)),
        the expansion point, the face side, then quadratics ``(q0, qx, qy, qxx, qxy, qyy)``
        in (dx, dy) from the expansion point: ``|N|^2``, and per light (point lights first)
        ``L.N``, ``|L|^2``, the Taylor polynomial c^ of the specular cosine, ``n_e.L``.
    """
    _, points, dirs, _ = pack_lights(lights)
    perspective, eye, forward = pack_camera(camera)
    vis = np.ascontiguousarray(faces, np.int32)
    nq = 1 + _PER_LIGHT * (len(points) + len(dirs))
    coef = np.empty((len(vis), _HEAD + 6 * nq))
    if len(vis):
        # a few thousand triangles set up faster than a parallel region starts
        with threads_for(len(vis), _PARALLEL_SETUP + 1):
            _setup_kernel(vis, np.ascontiguousarray(geometry.vertices, np.float64),
                          np.ascontiguousarray(geometry.normals, np.float64),
                          np.ascontiguousarray(geometry.faces, np.int32), perspective, eye,
                          forward, np.ascontiguousarray(camera.right, np.float64),
                          np.ascontiguousarray(camera.up, np.float64),
                          float(camera.half_width), float(camera.half_height),
                          float(camera.width), float(camera.height), float(camera.near),
                          points, dirs, specular_code(specular), coef)
    return coef


def shade_fast_phong(fragments, geometry, camera, materials, lights, specular="phong", *,
                     stats=None):
    """Fast-Phong-shade a fragment buffer (see the module docstring for the method).

    ``fragments, geometry, camera, materials, lights, specular, stats``: as every shading
    method (:mod:`renderlab.shading`); the camera's raster mapping places the triangles on
    the screen (a buffer of another shape has no scan lines: see the module docstring).
    ``stats`` gets ``samples_lit``, ``triangles_set_up`` (visible triangles, each set up
    once), ``scanline_runs`` (runs of forward differences, each started directly) and
    ``triangles_by_barycentrics`` (near-clipped or degenerate screen triangles,
    parametrized by the perspective-correct barycentrics).
    """
    model = specular_code(specular)
    prim = np.ascontiguousarray(fragments.prim, np.int32)
    bary = np.ascontiguousarray(fragments.bary, np.float32)
    offsets = np.ascontiguousarray(fragments.offsets, np.float64).reshape(-1, 2)
    h, w, _ = prim.shape
    faces = np.ascontiguousarray(geometry.faces, np.int32)
    nf = len(faces)
    slot, vis = _visible_slots(prim, nf)
    mats = pack_materials(materials)
    if not specular_materials(mats).any():
        lights = without_specular_only(lights)
    coef = taylor_coefficients(vis, geometry, camera, lights, specular)
    ambient, points, dirs, polys = pack_lights(lights)
    perspective, eye, forward = pack_camera(camera)
    out = np.empty((h, w, 3), np.float32)
    runs = np.zeros(h, np.int64)
    # a buffer laid out as the image has scan lines; the A-buffer compositor's stacked
    # layers and samples do not (their positions come from the barycentrics)
    screen = (h, w) == (int(camera.height), int(camera.width))
    _shade_kernel(prim, bary, offsets, slot, coef, (coef.shape[1] - _HEAD) // 6, screen,
                  np.ascontiguousarray(geometry.vertices, np.float64),
                  np.ascontiguousarray(geometry.normals, np.float64), faces,
                  np.ascontiguousarray(geometry.face_material, np.int32), mats, ambient,
                  points, dirs, polys, model, integer_shininess(mats),
                  specular_materials(mats), perspective, eye, forward,
                  float(TOL.zero_normal), out, runs)
    if stats is not None:
        stats["samples_lit"] = int(np.count_nonzero(prim >= 0))
        stats["triangles_set_up"] = len(vis)
        stats["scanline_runs"] = int(runs.sum())
        stats["triangles_by_barycentrics"] = int(np.count_nonzero(coef[:, 0] != 0.0))
    return out


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
