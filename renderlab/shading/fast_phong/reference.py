"""Fast Phong shading as the course states it (section 5.2.2.4), in plain Python and numpy.

The chapter's steps, for every triangle the buffer sees:

1. "We can express the surface normal N at any point (x, y) over a triangle as
   N = Ax + By + C, where A, B, C are determined from the three vertex equations
   N_k = A x_k + B y_k + C": :func:`vertex_equations` solves them, for N and likewise for
   the surface point P, so that L = p_light - P and V = eye - P are linear too.
2. "I_diff(x, y) = L.N / (|L| |N|)": L.N, |N|^2 and |L|^2 are quadratics in (x, y).
3. "approximates the intensity calculations using a Taylor series expansion": the specular
   cosine (R.V, or N.H for Blinn) of the unit vectors of N, L, V is replaced by its
   second-order Taylor polynomial about the triangle's centroid, computed here by
   arithmetic on polynomials truncated after the second order
   (:func:`.quadratics.times`).
4. "incremental methods are used to evaluate ... along each individual scan line": each
   quadratic is stepped from sample to sample by forward differences (:func:`scan_line`).
5. The reflectivity and attenuation put back: ``I = Ia Ka + sum_lights w IL (Kd L.N /
   (|L| |N|) + Ks c^n)``, c the Taylor polynomial clamped to [0, 1], nothing from a light
   where L.N <= 0 (:mod:`renderlab.shading.illumination` states the model). An exact area
   light's diffuse term is Lambert's formula (:mod:`renderlab.shading.polygon_light`) at
   the linearly interpolated P and N; its sub-lights add only their specular term.

As in :mod:`.kernel` (whose docstring gives the error bound): normals are first turned to
the side of the face the eye is on; a triangle that cannot be projected linearly (a corner
nearer than the near plane, or a degenerate screen triangle) takes the perspective-correct
barycentrics (b1, b2) as its parameters instead of (x, y); a buffer not laid out as the
image (the A-buffer compositor's stacked layers) has no scan lines, so there each sample's
raster position is recovered from its barycentrics; where N cancels to nothing the sample
is lit exactly with the face normal.
"""

from __future__ import annotations

import numpy as np

from renderlab.shading.fast_phong.quadratics import at, dot, linear, times
from renderlab.shading.illumination import (illuminate_points, pack_lights, pack_materials,
                                            specular_code)
from renderlab.shading.polygon_light import polygon_irradiance
from renderlab.tolerances import TOL

__all__ = ["shade", "vertex_equations", "unit", "scan_line"]

# A quadratic: its 6 coefficients of 1, dx, dy, dx^2, dx dy, dy^2, dx and dy measured from
# the triangle's centroid (:mod:`.quadratics`).


def unit(a):
    """a / |a| to second order, or None where a = 0 at the centroid.

    1/|a| = q^(-1/2), q = a.a, by its Taylor series about q0: q0^(-1/2) (1 - e/2 + 3e^2/8)
    with e = (q - q0) / q0, which starts at the first order.
    """
    q = dot(a, a)
    if not q[0] > 0.0:
        return None
    e = q / q[0]
    e[0] = 0.0
    inv = (np.eye(6)[0] - 0.5 * e + 0.375 * times(e, e)) / np.sqrt(q[0])
    return np.stack([times(a[:, i], inv) for i in range(3)], axis=1)


def vertex_equations(xy, values):
    """A, B of ``values_k = A x_k + B y_k + C``, k = 0, 1, 2 (3 equations per component)."""
    abc = np.linalg.solve(np.column_stack([xy, np.ones(3)]), values)
    return abc[0], abc[1]


def triangle(f, geometry, camera, points, dirs, model):
    """The chapter's set-up of one triangle: its parameters and quadratics."""
    corners = np.asarray(geometry.faces[f])
    p = np.asarray(geometry.vertices, np.float64)[corners]
    n = np.asarray(geometry.normals, np.float64)[corners]
    face = np.cross(p[1] - p[0], p[2] - p[0])
    towards_eye = camera.eye - p[0] if camera.perspective else -camera.forward
    side = -1.0 if face @ towards_eye < 0.0 else 1.0   # the face's side the eye is on
    n = side * n
    r = camera.to_raster(p)
    xy, w = r[:, :2], (r[:, 2] if camera.perspective else np.ones(3))
    edges = np.array([xy[1] - xy[0], xy[2] - xy[0]])    # rows: x1 - x0, x2 - x0 per axis
    det = edges[0, 0] * edges[1, 1] - edges[1, 0] * edges[0, 1]
    size = np.abs(edges).max()
    raster = ((not camera.perspective or r[:, 2].min() >= camera.near)
              and abs(det) > 1e-9 * size * size and np.isfinite(det))
    if raster:   # 1. N = Ax + By + C (and P likewise) from the vertex equations
        (na, nb), (pa, pb) = vertex_equations(xy, n), vertex_equations(xy, p)
        centre = xy.mean(axis=0)
    else:        # the same in the perspective-correct barycentrics
        na, nb, pa, pb = n[1] - n[0], n[2] - n[0], p[1] - p[0], p[2] - p[0]
        centre = np.array([1.0, 1.0]) / 3.0
    N = linear(n.mean(axis=0), na, nb)
    P = linear(p.mean(axis=0), pa, pb)
    V = linear(camera.eye) - P if camera.perspective else linear(-camera.forward)
    quads = [dot(N, N)]
    for k in range(len(points) + len(dirs)):
        if k < len(points):
            L, emitter = linear(points[k, :3]) - P, points[k, 9:12]
            length2 = dot(L, L)
        else:
            L, emitter = linear(-dirs[k - len(points), :3]), np.zeros(3)
            length2 = np.eye(6)[0]    # a parallel light's L is a constant unit vector
        # 3. the specular cosine's Taylor polynomial
        nu, lu, vu = unit(N), unit(L), unit(V)
        spec = np.zeros(6)
        if nu is not None and lu is not None and vu is not None:
            if model == 1:
                hu = unit(lu + vu)
                spec = dot(nu, hu) if hu is not None else spec
            else:
                spec = 2.0 * times(dot(nu, lu), dot(nu, vu)) - dot(lu, vu)
        quads += [dot(L, N), length2, spec, emitter @ L.T]   # 2. L.N and |L|^2; n_e.L
    return dict(raster=raster, centre=centre, side=side, edges=edges, w=w, quads=quads,
                material=int(geometry.face_material[f]), p=p, n=n)


def scan_line(q, dx0, dy, count):
    """4. A quadratic at dx = dx0, dx0 + 1, ..., on the scan line dy, by forward
    differences: Q = alpha + beta dx + gamma dx^2, each value the previous plus the first
    difference, which grows by the second difference 2 gamma."""
    alpha = q[0] + dy * (q[2] + dy * q[5])
    beta, gamma = q[1] + q[4] * dy, q[3]
    value, step = alpha + dx0 * (beta + dx0 * gamma), beta + gamma * (2.0 * dx0 + 1.0)
    out = np.empty(count)
    for t in range(count):
        out[t] = value
        value, step = value + step, step + 2.0 * gamma
    return out


def intensity(t, values, mats, ambient, points, dirs):
    """5. The illumination model from the quadratics' values (one triangle's samples)."""
    m = mats[t["material"]]
    diffuse, specular = np.zeros((3, len(values[0]))), np.zeros((3, len(values[0])))
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_n = np.where(values[0] > 0.0, 1.0 / np.sqrt(values[0]), 0.0)
        for k in range(len(points) + len(dirs)):
            ln, ll, c, ne_l = values[1 + 4 * k: 5 + 4 * k]
            a0, a1, a2 = points[k, 6:9] if k < len(points) else (1.0, 0.0, 0.0)
            il = points[k, 3:6] if k < len(points) else dirs[k - len(points), 3:6]
            dw = points[k, 12] if k < len(points) else 1.0   # 0: diffuse from the polygon
            d = np.sqrt(np.maximum(ll, 0.0))
            inv_l = np.where(ll > 0.0, 1.0 / d, 0.0)
            w = np.where(ll > 0.0, 1.0 / (a0 + a1 * d + a2 * ll), 0.0)
            if k < len(points) and points[k, 9:12] @ points[k, 9:12] > 0.0:
                w = w * np.maximum(-ne_l * inv_l, 0.0)   # a one-sided emitter's cosine
            ratio = ln * inv_l * inv_n                    # L.N / (|L| |N|)
            lit = ratio > 0.0
            diffuse += dw * il[:, None] * np.where(lit, w * ratio, 0.0)
            specular += il[:, None] * np.where(lit, w * np.clip(c, 0.0, 1.0) ** m[9], 0.0)
    return (ambient * m[0:3])[:, None] + m[3:6, None] * diffuse + m[6:9, None] * specular


def polygon_diffuse(t, b, mats, polys):
    """(3, n): Kd L E of the exact area lights at one triangle's samples (perspective-
    correct barycentrics b (n, 2)), P and N interpolated like step 1's linear functions."""
    corner = np.column_stack([1.0 - b[:, 0] - b[:, 1], b])
    if t["raster"]:   # the screen-linear parameters behind the perspective-correct ones
        corner = corner * t["w"]
        corner = corner / corner.sum(axis=1)[:, None]
    P, N = corner @ t["p"], corner @ t["n"]
    length = np.linalg.norm(N, axis=1)
    out = np.zeros((3, len(b)))
    for row in polys:
        corners, radiance = row[:12].reshape(4, 3), row[12:15]
        e = np.array([polygon_irradiance(corners, p, n / ln) if ln > 0.0 else 0.0
                      for p, n, ln in zip(P, N, length)])
        out += mats[t["material"], 3:6, None] * radiance[:, None] * e
    return out


def shade(fragments, geometry, camera, materials, lights, specular="phong"):
    """Fast-Phong-shade a fragment buffer: (H, W, 3) float32, as the kernel's result."""
    model = specular_code(specular)
    ambient, points, dirs, polys = pack_lights(lights)
    mats = pack_materials(materials)
    prim, bary = np.asarray(fragments.prim), np.asarray(fragments.bary, np.float64)
    offsets = np.asarray(fragments.offsets, np.float64).reshape(-1, 2)
    h, w, ns = prim.shape
    screen = (h, w) == (int(camera.height), int(camera.width))
    triangles = {f: triangle(f, geometry, camera, points, dirs, model)
                 for f in np.unique(prim[prim >= 0])}
    total = np.zeros((h, w, 3))
    for i in range(h):
        for k in range(ns):
            j = 0
            while j < w:   # one run of consecutive samples that see the same triangle
                f, j1 = prim[i, j, k], j + 1
                while j1 < w and prim[i, j1, k] == f:
                    j1 += 1
                if f < 0:
                    j = j1
                    continue
                t = triangles[f]
                b = bary[i, j:j1, k]
                if t["raster"] and screen:
                    dx0, dy = np.array([j, i]) + offsets[k] - t["centre"]
                    values = [scan_line(q, dx0, dy, j1 - j) for q in t["quads"]]
                else:
                    if t["raster"]:   # the raster position from the barycentrics
                        corner = np.column_stack([1.0 - b[:, 0] - b[:, 1], b]) * t["w"]
                        affine = corner[:, 1:] / corner.sum(axis=1)[:, None] - 1.0 / 3.0
                        dx, dy = (affine @ t["edges"]).T
                    else:
                        dx, dy = b[:, 0] - 1.0 / 3.0, b[:, 1] - 1.0 / 3.0
                    values = [at(q, dx, dy) for q in t["quads"]]
                rgb = intensity(t, values, mats, ambient, points, dirs)
                if len(polys):
                    rgb += polygon_diffuse(t, b, mats, polys)
                flat = values[0] < TOL.zero_normal ** 2   # N cancels: the face normal, exactly
                if flat.any():
                    p = t["p"]
                    at_p = p[0] + b[flat] @ np.array([p[1] - p[0], p[2] - p[0]])
                    face = np.cross(p[1] - p[0], p[2] - p[0])
                    normal = t["side"] * face / np.linalg.norm(face)
                    view = (camera.eye - at_p) if camera.perspective else -camera.forward
                    view = np.broadcast_to(view, at_p.shape)
                    view = view / np.linalg.norm(view, axis=1)[:, None]
                    rgb[:, flat] = illuminate_points(at_p, np.broadcast_to(normal, at_p.shape),
                                                     view, t["material"], materials, lights,
                                                     specular).T
                total[i, j:j1] += rgb.T
                j = j1
    return (total / ns).astype(np.float32)
