"""Timing of the visibility stage (not a test): zbuffer at 1024x1024 on icospheres.

Run: .venv/bin/python tests/visibility/bench_zbuffer.py [--repeat N] [--size 1024]
Prints the median wall time after warm-up, with and without a back-face mask.
"""

from __future__ import annotations

import argparse
import math
import time

import numba
import numpy as np

from renderlab.scene.camera import CameraModel
from renderlab.scene.geometry import Geometry
from renderlab.visibility import METHODS
from renderlab.visibility.backface import front_facing


def icosphere(level):
    """Geometry of a unit icosphere with ``20 * 4**level`` faces (the project's shape when
    available, else a local copy with the same face order: children of face i at 4i..4i+3)."""
    try:
        from renderlab.scene.shapes.icosphere import icosphere as shape
        v, f, _ = shape(level)
        return _geometry(v, f)
    except ImportError:
        pass
    p = (1.0 + 5.0 ** 0.5) / 2.0
    v = np.array([[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0], [0, -1, p], [0, 1, p],
                  [0, -1, -p], [0, 1, -p], [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]],
                 float)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]], np.int64)
    for _ in range(level):
        nv, m = len(v), len(f)
        e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
        lo, hi = e.min(axis=1), e.max(axis=1)
        keys, first, inv = np.unique(lo * nv + hi, return_index=True, return_inverse=True)
        mid = v[lo[first]] + v[hi[first]]
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        mids = (inv.reshape(3, m) + nv).T
        a, b, c = f.T
        ab, bc, ca = mids.T
        f = np.stack([np.stack(x, 1) for x in
                      ([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca])], 1).reshape(-1, 3)
        v = np.concatenate([v, mid])
    return _geometry(v, f)


def _geometry(v, f):
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    nf = len(f)
    return Geometry(vertices=v, normals=v.copy(), faces=f.astype(np.int32), face_normals=n,
                    face_object=np.zeros(nf, np.int32), face_material=np.zeros(nf, np.int32),
                    face_polygon=np.arange(nf, dtype=np.int32),
                    polygon_centroids=v[f].mean(axis=1), polygon_normals=n,
                    object_names=("sphere",), object_closed=np.array([True]),
                    object_smooth=np.array([True]), material_names=("m",))


def camera(size, fov=45.0, dist=3.0):
    t = math.tan(math.radians(fov) / 2)
    return CameraModel(kind="perspective", eye=np.array([0.0, 0.0, dist]),
                       forward=np.array([0.0, 0.0, -1.0]), right=np.array([1.0, 0.0, 0.0]),
                       up=np.array([0.0, 1.0, 0.0]), width=size, height=size,
                       half_width=t, half_height=t, near=0.1, far=100.0)


def median_ms(fn, repeat):
    """Median and minimum wall time (ms) of ``fn()`` after two warm-up calls."""
    fn()
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts)), 1e3 * float(np.min(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--levels", type=int, nargs="*", default=[5, 8])
    args = ap.parse_args()
    cam = camera(args.size)
    zb = METHODS["zbuffer"]
    for level in args.levels:
        g = icosphere(level)
        mask = front_facing(g, cam)
        t_none = median_ms(lambda: zb(g, cam, None, 1), args.repeat)
        t_mask = median_ms(lambda: zb(g, cam, mask, 1), args.repeat)
        t_ff = median_ms(lambda: front_facing(g, cam), args.repeat)
        st = zb(g, cam, mask, 1).stats
        print(f"{g.n_faces:>8} faces {args.size}x{args.size} ({numba.get_num_threads()} threads), "
              f"median (min) ms: zbuffer no culling {t_none[0]:6.1f} ({t_none[1]:6.1f}), "
              f"with front_mask {t_mask[0]:6.1f} ({t_mask[1]:6.1f}), "
              f"front_facing {t_ff[0]:5.1f} ({t_ff[1]:5.1f}); "
              f"visible samples {st['samples_visible']}")


if __name__ == "__main__":
    main()
