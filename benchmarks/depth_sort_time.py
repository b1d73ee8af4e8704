"""Timing of the depth-sorting method against the depth buffer (not a test).

Usage: python benchmarks/depth_sort_time.py
Prints median-of-3 wall times after a warm-up and the ratio to ``zbuffer`` measured in the
same run: configs/bench/sphere-20k.yaml at 1024x1024, and 50 overlapping large quads at
different depths (depth complexity ~50) at 1024x1024.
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
from renderlab.scene.camera import camera_from_config  # noqa: E402
from renderlab.visibility.backface import front_facing  # noqa: E402
from renderlab.visibility.depth_sort import depth_sort  # noqa: E402
from renderlab.visibility.zbuffer import zbuffer  # noqa: E402
from tests.helpers import look_at, mesh  # noqa: E402


def _median(fn, reps=3):
    fn()
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def _quads(n=50, seed=1):
    rng = np.random.default_rng(seed)
    verts, faces = [], []
    for k in range(n):
        c = rng.uniform(-0.4, 0.4, 2)
        hw = rng.uniform(1.2, 2.0, 2)
        z = -k * 0.05 + rng.uniform(-0.01, 0.01)
        tilt = rng.uniform(-0.02, 0.02, 2)
        corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
        o = len(verts)
        for sx, sy in corners:
            x, y = c[0] + sx * hw[0], c[1] + sy * hw[1]
            verts.append((x, y, z + tilt[0] * x + tilt[1] * y))
        faces += [(o, o + 1, o + 2), (o, o + 2, o + 3)]
    order = rng.permutation(len(faces))       # submission order unrelated to depth
    return mesh(np.array(verts), np.array(faces)[order])


def main():
    w = h = 1024
    scene = renderlab.load_scene(ROOT / "configs/bench/sphere-20k.yaml",
                                 [f"image.width={w}", f"image.height={h}"])
    g = build_geometry(scene, scene_dir(scene))
    cam = camera_from_config(scene.camera, w, h)
    cases = [("sphere-20k, culled", g, cam, front_facing(g, cam)),
             ("sphere-20k, no culling", g, cam, None),
             ("50 quads", _quads(), look_at((0, 0, 4), (0, 0, 0), fov=60, width=w, height=h),
              None)]
    for name, geo, cm, fm in cases:
        tz, zb = _median(lambda: zbuffer(geo, cm, fm, 1))
        td, ds = _median(lambda: depth_sort(geo, cm, fm, 1))
        same = int((zb.prim != ds.prim).sum())
        s = ds.stats
        print(f"{name:24s} zbuffer {tz * 1e3:8.1f} ms  depth_sort {td * 1e3:8.1f} ms  "
              f"ratio {td / tz:5.2f}  differing samples {same}  comparisons "
              f"{s['comparisons']} reorders {s['reorders']} splits {s['splits']}")


if __name__ == "__main__":
    main()
