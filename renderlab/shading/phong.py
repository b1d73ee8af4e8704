"""Phong shading: interpolate vertex normals, renormalize, light every visible sample.

Per covered sample of face f with barycentrics (b0, b1, b2), b0 = 1 - b1 - b2:

* N = normalize(b0*N0 + b1*N1 + b2*N2) from ``Geometry.normals``; where the interpolated
  normal is shorter than ``TOL.zero_normal`` (vertex normals that cancel), the face's
  geometric normal is used instead;
* P = b0*P0 + b1*P1 + b2*P2 (the barycentrics are perspective-correct, so this is the
  visible world point);
* V = the unit vector from P towards the eye (``-forward`` for orthographic cameras);
* two-sided: where the eye is behind the *face's* plane (F.(eye - P0) < 0 with F the
  geometric face normal (P1 - P0) x (P2 - P0), the direction of ``Geometry.face_normals``,
  computed from the vertices; for orthographic cameras F.forward > 0)
  the interpolated normal is negated, so a back face seen from behind is lit on its
  visible side; the smooth normal is otherwise used as interpolated, even where it tilts
  away from the eye near a silhouette.

The pixel value is the sum over its covered samples divided by S (uncovered samples add
0; the background is composited later with ``FragmentBuffer.coverage``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .._threads import threads_for
from ..tolerances import TOL
from ..registry import Method
from .illumination import (BLOCK, KERNEL, SPECULAR_NONE, add_samples, combine_block,
                           face_side, integer_shininess, light_block, pack_camera,
                           pack_lights, pack_materials, specular_code, specular_materials,
                           without_specular_only, write_means)

__all__ = ["shade_phong", "METHOD"]


@njit(parallel=True, **KERNEL)
def _phong_kernel(prim, bary, verts, vnorms, faces, fmat, mats, ambient, points, dirs, polys,
                  model, int_shin, perspective, eye, forward, zero_normal, spec_mat, out):
    h, w, ns = prim.shape
    inv_ns = 1.0 / ns
    ex, ey, ez = eye[0], eye[1], eye[2]
    fwx, fwy, fwz = forward[0], forward[1], forward[2]
    zn2 = zero_normal * zero_normal
    per_block = max(1, BLOCK // ns)  # pixels per block
    cap = per_block * ns
    single_material = mats.shape[0] == 1
    # ambient light alone needs neither N nor V: the first light pays for them
    lit = points.shape[0] + dirs.shape[0] + polys.shape[0] > 0
    for i in prange(h):
        # A block's covered samples, compacted, as structure-of-arrays buffers: P (0:3),
        # N (3:6), V (6:9), shininess (9), D (10:13), S (13:16); each one's material and
        # pixel (within the block). Uncovered samples cost nothing past the first test.
        buf = np.empty((16, cap))
        mb = np.empty(cap, np.int32)
        pix = np.empty(cap, np.int32)
        acc = np.empty((3, per_block))
        # the current face, cached: consecutive samples mostly see the same face
        last = -1
        ox = oy = oz = e1x = e1y = e1z = e2x = e2y = e2z = 0.0
        mx = my = mz = d1x = d1y = d1z = d2x = d2y = d2z = 0.0
        fx = fy = fz = side = 0.0
        m = np.int32(0)
        shin = mats[0, 9] if mats.shape[0] > 0 else 0.0
        fspec = spec_mat[0] if mats.shape[0] > 0 else False  # the face's ks != 0
        prow = prim[i].reshape(w * ns)  # the row's samples, pixel-major
        brow = bary[i].reshape(w * ns, 2)
        for j0 in range(0, w, per_block):
            npx = min(per_block, w - j0)
            bm = np.int32(-1)  # the block's one material, -2 where it has several
            bspec = False  # some sample of the block has a material with ks != 0
            # 1. gather: interpolated position and normal, oriented by the face's side
            n = 0
            for jj in range(npx):
                for k in range(ns):
                    t = (j0 + jj) * ns + k
                    f = prow[t]
                    if f < 0:
                        continue
                    if f != last:
                        last = f
                        u = np.uint32(f)  # unsigned indices skip negative-index wraparound
                        i0, i1, i2 = faces[u, 0], faces[u, 1], faces[u, 2]
                        ox, oy, oz = verts[i0, 0], verts[i0, 1], verts[i0, 2]
                        e1x, e1y, e1z = verts[i1, 0] - ox, verts[i1, 1] - oy, verts[i1, 2] - oz
                        e2x, e2y, e2z = verts[i2, 0] - ox, verts[i2, 1] - oy, verts[i2, 2] - oz
                        mx, my, mz = vnorms[i0, 0], vnorms[i0, 1], vnorms[i0, 2]
                        d1x, d1y, d1z = (vnorms[i1, 0] - mx, vnorms[i1, 1] - my,
                                         vnorms[i1, 2] - mz)
                        d2x, d2y, d2z = (vnorms[i2, 0] - mx, vnorms[i2, 1] - my,
                                         vnorms[i2, 2] - mz)
                        # the geometric normal, E1 x E2 (Geometry.face_normals unnormalized;
                        # computed, not loaded: one cache miss less per face on big meshes)
                        fx = e1y * e2z - e1z * e2y
                        fy = e1z * e2x - e1x * e2z
                        fz = e1x * e2y - e1y * e2x
                        # the side the eye is on is one for the face's whole plane
                        if perspective:
                            side = face_side(fx, fy, fz, ex - ox, ey - oy, ez - oz)
                        else:
                            side = face_side(fx, fy, fz, -fwx, -fwy, -fwz)
                        if not single_material:
                            m = np.int32(fmat[u])
                            shin = mats[fmat[u], 9]
                            fspec = spec_mat[fmat[u]]
                    bspec = bspec or fspec
                    if bm != m:
                        bm = m if bm == -1 else np.int32(-2)
                    b1 = np.float64(brow[t, 0])
                    b2 = np.float64(brow[t, 1])
                    nx = mx + b1 * d1x + b2 * d2x
                    ny = my + b1 * d1y + b2 * d2y
                    nz = mz + b1 * d1z + b2 * d2z
                    if nx * nx + ny * ny + nz * nz < zn2:  # cancelling vertex normals:
                        nx, ny, nz = fx, fy, fz  # the face normal (normalized in step 2)
                    buf[0, n] = ox + b1 * e1x + b2 * e2x
                    buf[1, n] = oy + b1 * e1y + b2 * e2y
                    buf[2, n] = oz + b1 * e1z + b2 * e2z
                    buf[3, n], buf[4, n], buf[5, n] = side * nx, side * ny, side * nz
                    buf[9, n] = shin
                    mb[n] = m
                    pix[n] = jj
                    n += 1
            if n > 0:
                # 2. normalize N, view vectors (vectorizes; one division for both)
                if not lit:
                    pass
                elif perspective:
                    for t in range(n):
                        nx, ny, nz = buf[3, t], buf[4, t], buf[5, t]
                        vx, vy, vz = ex - buf[0, t], ey - buf[1, t], ez - buf[2, t]
                        sn = math.sqrt(nx * nx + ny * ny + nz * nz)
                        sv = math.sqrt(vx * vx + vy * vy + vz * vz)
                        snv = sn * sv
                        q = 1.0 / snv if snv > 0.0 else 0.0
                        qn = sv * q  # 1/|N|
                        qv = sn * q  # 1/|V|
                        buf[3, t], buf[4, t], buf[5, t] = nx * qn, ny * qn, nz * qn
                        buf[6, t], buf[7, t], buf[8, t] = vx * qv, vy * qv, vz * qv
                else:
                    for t in range(n):
                        nx, ny, nz = buf[3, t], buf[4, t], buf[5, t]
                        nn = nx * nx + ny * ny + nz * nz
                        q = 1.0 / math.sqrt(nn) if nn > 0.0 else 0.0
                        buf[3, t], buf[4, t], buf[5, t] = nx * q, ny * q, nz * q
                        buf[6, t], buf[7, t], buf[8, t] = -fwx, -fwy, -fwz
                # 3. light (vectorizes); no specular term where every material has ks = 0
                light_block(n, buf[0], buf[1], buf[2], buf[3], buf[4], buf[5], buf[6],
                            buf[7], buf[8], buf[9], points, dirs, polys,
                            model if bspec else SPECULAR_NONE, int_shin,
                            buf[10], buf[11], buf[12], buf[13], buf[14], buf[15], True)
                # 4. I = Ia*Ka + Kd*D + Ks*S into D; vectorized where the block has one
                #    material (the usual case: materials are per object), else per sample
                combine_block(n, bm, mb, mats, ambient, buf, 10, 13)
            # 5. the box filter over each pixel's samples (uncovered ones add 0)
            if n == npx * ns and ns == 1:  # every pixel covered once: a plain copy
                for jj in range(npx):
                    out[i, j0 + jj, 0] = buf[10, jj]
                    out[i, j0 + jj, 1] = buf[11, jj]
                    out[i, j0 + jj, 2] = buf[12, jj]
            else:
                for jj in range(npx):
                    acc[0, jj] = acc[1, jj] = acc[2, jj] = 0.0
                add_samples(n, pix, buf, 10, acc)
                write_means(acc, npx, inv_ns, out, i, j0)


def shade_phong(fragments, geometry, camera, materials, lights, specular="phong", *,
                stats=None):
    """Phong-shade a fragment buffer.

    ``fragments, geometry, camera, materials, lights, specular, stats``: as every shading
    method (:mod:`renderlab.shading`). Reads the buffer's ``prim`` and ``bary`` and the
    geometry's ``vertices``, ``normals``, ``faces`` and ``face_material`` (the geometric
    face normal is recomputed from the vertices, cheaper than fetching ``face_normals`` on
    a large mesh); ``stats`` gets ``samples_lit`` (covered samples, each lit once).
    """
    model = specular_code(specular)
    prim = np.ascontiguousarray(fragments.prim, np.int32)
    bary = np.ascontiguousarray(fragments.bary, np.float32)
    h, w, _ = prim.shape
    out = np.empty((h, w, 3), np.float32)
    mats = pack_materials(materials)
    if not specular_materials(mats).any():
        lights = without_specular_only(lights)
    ambient, points, dirs, polys = pack_lights(lights)
    perspective, eye, forward = pack_camera(camera)
    with threads_for(prim.size):  # one thread for tiny images
        _phong_kernel(prim, bary,
                      np.ascontiguousarray(geometry.vertices, np.float64),
                      np.ascontiguousarray(geometry.normals, np.float64),
                      np.ascontiguousarray(geometry.faces, np.int32).view(np.uint32),
                      np.ascontiguousarray(geometry.face_material, np.int32).view(np.uint32),
                      mats, ambient, points, dirs, polys, model, integer_shininess(mats),
                      perspective, eye, forward, float(TOL.zero_normal),
                      specular_materials(mats), out)
    if stats is not None:
        stats["samples_lit"] = int(np.count_nonzero(prim >= 0))
    return out


METHOD = Method("phong", "shading", shade_phong,
                "Phong: normals interpolated, every visible sample lit (section 5.2.4)",
                needs=frozenset({"vertex_normals"}))


from renderlab._jit import key_cache_on_imports  # noqa: E402  (after the kernels)

key_cache_on_imports(globals())
