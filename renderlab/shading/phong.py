"""Phong shading: interpolate vertex normals, renormalize, light every visible sample.

Per covered sample of face f with barycentrics (b0, b1, b2), b0 = 1 - b1 - b2:

* N = normalize(b0*N0 + b1*N1 + b2*N2) from ``Geometry.normals``; where the interpolated
  normal is shorter than ``TOL.zero_normal`` (vertex normals that cancel), the face's
  geometric normal is used instead;
* P = b0*P0 + b1*P1 + b2*P2 (the barycentrics are perspective-correct, so this is the
  visible world point);
* V = the unit vector from P towards the eye (``-forward`` for orthographic cameras);
* two-sided: where the *face* normal points away from the viewer (F.V < 0) the
  interpolated normal is negated, so a back face seen from behind is lit on its visible
  side; the smooth normal is otherwise used as interpolated.

The pixel value is the sum over its covered samples divided by S (uncovered samples add
0; the background is composited later with ``FragmentBuffer.coverage``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..tolerances import TOL
from .illumination import (face_side, illuminate, pack_camera, pack_lights, pack_materials,
                           specular_code, view_vector)

__all__ = ["shade_phong"]


@njit(parallel=True, cache=True)
def _phong_kernel(prim, bary, verts, vnorms, faces, fnorms, fmat, mats, ambient, points, dirs,
                  model, perspective, eye, forward, zero_normal, out):
    h, w, ns = prim.shape
    inv = 1.0 / ns
    for i in prange(h):
        for j in range(w):
            r = 0.0
            g = 0.0
            b = 0.0
            for k in range(ns):
                f = prim[i, j, k]
                if f < 0:
                    continue
                b1 = np.float64(bary[i, j, k, 0])
                b2 = np.float64(bary[i, j, k, 1])
                b0 = 1.0 - b1 - b2
                i0, i1, i2 = faces[f, 0], faces[f, 1], faces[f, 2]
                px = b0 * verts[i0, 0] + b1 * verts[i1, 0] + b2 * verts[i2, 0]
                py = b0 * verts[i0, 1] + b1 * verts[i1, 1] + b2 * verts[i2, 1]
                pz = b0 * verts[i0, 2] + b1 * verts[i1, 2] + b2 * verts[i2, 2]
                nx = b0 * vnorms[i0, 0] + b1 * vnorms[i1, 0] + b2 * vnorms[i2, 0]
                ny = b0 * vnorms[i0, 1] + b1 * vnorms[i1, 1] + b2 * vnorms[i2, 1]
                nz = b0 * vnorms[i0, 2] + b1 * vnorms[i1, 2] + b2 * vnorms[i2, 2]
                fx, fy, fz = fnorms[f, 0], fnorms[f, 1], fnorms[f, 2]
                nn = math.sqrt(nx * nx + ny * ny + nz * nz)
                if nn < zero_normal:
                    nx, ny, nz = fx, fy, fz
                else:
                    nx /= nn
                    ny /= nn
                    nz /= nn
                vx, vy, vz = view_vector(px, py, pz, perspective, eye, forward)
                s = face_side(fx, fy, fz, vx, vy, vz)
                cr, cg, cb = illuminate(px, py, pz, s * nx, s * ny, s * nz, vx, vy, vz,
                                        fmat[f], mats, ambient, points, dirs, model)
                r += cr
                g += cg
                b += cb
            out[i, j, 0] = r * inv
            out[i, j, 1] = g * inv
            out[i, j, 2] = b * inv


def shade_phong(fragments, geometry, camera, materials, lights, specular="phong", *,
                stats=None):
    """Phong-shade a fragment buffer.

    Parameters
    ----------
    fragments : FragmentBuffer
        ``prim`` (H, W, S) int32, ``bary`` (H, W, S, 2) float32.
    geometry : Geometry
        ``vertices``, ``normals`` (nv, 3); ``faces`` (nf, 3); ``face_normals`` (nf, 3);
        ``face_material`` (nf,).
    camera : CameraModel
    materials : MaterialTable
    lights : LightTable
    specular : {"phong", "blinn"}
    stats : dict, optional
        Filled with ``samples_lit`` (covered samples, each lit once).

    Returns
    -------
    (H, W, 3) float32
        Linear RGB averaged over the S samples of each pixel, uncovered samples counting 0.
    """
    model = specular_code(specular)
    prim = np.ascontiguousarray(fragments.prim, np.int32)
    bary = np.ascontiguousarray(fragments.bary, np.float32)
    h, w, _ = prim.shape
    out = np.empty((h, w, 3), np.float32)
    ambient, points, dirs = pack_lights(lights)
    perspective, eye, forward = pack_camera(camera)
    _phong_kernel(prim, bary,
                  np.ascontiguousarray(geometry.vertices, np.float64),
                  np.ascontiguousarray(geometry.normals, np.float64),
                  np.ascontiguousarray(geometry.faces, np.int32),
                  np.ascontiguousarray(geometry.face_normals, np.float64),
                  np.ascontiguousarray(geometry.face_material, np.int32),
                  pack_materials(materials), ambient, points, dirs, model,
                  perspective, eye, forward, float(TOL.zero_normal), out)
    if stats is not None:
        stats["samples_lit"] = int(np.count_nonzero(prim >= 0))
    return out
