"""Time area subdivision (Warnock) against the depth buffer; not a test.

Usage: ``.venv/bin/python benchmarks/area_subdivision_time.py``

Two scenes: ``configs/bench/sphere-20k.yaml`` (1024 x 1024, 20,480 triangles; with and
without back-face culling) and a high depth-complexity scene of 50 large overlapping quads
at different depths (1024 x 1024). Median of 3 runs after a warm-up; the ratio to the depth
buffer is measured in the same run.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import renderlab  # noqa: E402
from renderlab.config.loader import scene_dir  # noqa: E402
from renderlab.scene.build import build_geometry  # noqa: E402
from renderlab.scene.camera import CameraModel, camera_from_config  # noqa: E402
from renderlab.scene.geometry import Geometry  # noqa: E402
from renderlab.visibility.area_subdivision import area_subdivision  # noqa: E402
from renderlab.visibility.backface import front_facing  # noqa: E402
from renderlab.visibility.zbuffer import zbuffer  # noqa: E402


def _median(fn, reps=3):
    fn()                                   # warm-up (JIT, caches)
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def _quads(n=50, w=1024, h=1024, seed=1):
    """n large axis-aligned quads (2 triangles each) at distinct depths, orthographic."""
    rng = np.random.default_rng(seed)
    vs, fs = [], []
    for k in range(n):
        x0, y0 = rng.uniform(-0.2, 0.5, 2) * (w, h)
        x1, y1 = x0 + rng.uniform(0.4, 0.8) * w, y0 + rng.uniform(0.4, 0.8) * h
        z = -1.0 - 0.1 * rng.permutation(n)[k] - rng.uniform(0, 0.05)
        q = np.array([[x0, y1], [x1, y1], [x1, y0], [x0, y0]])
        v = np.column_stack([q[:, 0] - w / 2, h / 2 - q[:, 1], np.full(4, z)])
        fs.append(np.array([[0, 1, 2], [0, 2, 3]]) + 4 * k)
        vs.append(v)
    v = np.vstack(vs)
    f = np.vstack(fs).astype(np.int32)
    nf = len(f)
    nrm = np.tile([0.0, 0.0, 1.0], (nf, 1))
    g = Geometry(vertices=v, normals=np.zeros_like(v), faces=f, face_normals=nrm,
                 face_object=np.zeros(nf, np.int32), face_material=np.zeros(nf, np.int32),
                 face_polygon=np.arange(nf, dtype=np.int32), polygon_centroids=v[f].mean(1),
                 polygon_normals=nrm, object_names=("quads",),
                 object_closed=np.array([False]), object_smooth=np.array([False]),
                 material_names=("m",))
    cam = CameraModel(kind="orthographic", eye=np.array([0.0, 0.0, 10.0]),
                      forward=np.array([0.0, 0.0, -1.0]), right=np.array([1.0, 0.0, 0.0]),
                      up=np.array([0.0, 1.0, 0.0]), width=w, height=h, half_width=w / 2.0,
                      half_height=h / 2.0, near=0.5, far=100.0)
    return g, cam


def _compare(name, g, cam, mask):
    tz, zb = _median(lambda: zbuffer(g, cam, mask, 1))
    ta, ar = _median(lambda: area_subdivision(g, cam, mask, 1))
    same = bool(np.array_equal(zb.prim, ar.prim))
    st = ar.stats
    print(f"{name:32s} zbuffer {tz * 1e3:8.1f} ms  area_subdivision {ta * 1e3:8.1f} ms  "
          f"ratio {ta / tz:6.2f}  prim equal {same}  areas {st['areas_visited']} "
          f"{st['areas_by_stop_condition']}")


def main():
    scene = renderlab.load_scene(ROOT / "configs/bench/sphere-20k.yaml")
    g = build_geometry(scene, scene_dir(scene))
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    _compare("sphere-20k 1024^2 (culled)", g, cam, front_facing(g, cam))
    _compare("sphere-20k 1024^2 (all faces)", g, cam, None)
    g, cam = _quads()
    _compare("50 quads 1024^2", g, cam, None)


if __name__ == "__main__":
    main()
