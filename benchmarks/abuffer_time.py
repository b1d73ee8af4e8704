"""Timing of the A-buffer against the depth buffer (not a test).

    .venv/bin/python benchmarks/abuffer_time.py [--quads-size 512] [--samples 1]

1. ``configs/bench/sphere-20k.yaml`` (1024 x 1024, 20,480 triangles), back faces culled as
   the pipeline does: visibility only, after a warm-up, median of 3.
2. A high depth-complexity scene: 50 overlapping large quads at different depths (random
   offsets), opaque, then with opacity 0.5 (the A-buffer's visibility plus its
   compositing, against the depth buffer plus flat shading).
Ratios are to the depth buffer measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import renderlab
from renderlab.config.loader import scene_dir, scene_from_dict
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import light_table, material_table
from renderlab.shading import METHODS as SHADING
from renderlab.shading.composite import composite
from renderlab.visibility.abuffer import abuffer
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer

ROOT = Path(__file__).resolve().parents[1]


def median_time(fn, reps=3):
    fn()  # warm-up (compilation, caches)
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def quads_scene(n, size, opacity, seed=0):
    rng = np.random.default_rng(seed)
    objs = []
    for k in range(n):
        cx, cy = rng.uniform(-0.3, 0.3, 2)
        z = -float(k) * 0.05
        objs.append({"name": f"q{k}", "material": "m", "shape": {
            "type": "polygons", "faces": [[0, 1, 2, 3]],
            "vertices": [[cx - 1.2, cy - 1.2, z], [cx + 1.2, cy - 1.2, z],
                         [cx + 1.2, cy + 1.2, z], [cx - 1.2, cy + 1.2, z]]}})
    return scene_from_dict({
        "image": {"width": size, "height": size},
        "camera": {"type": "orthographic", "origin": [0, 0, 10], "target": [0, 0, 0],
                   "height": 3},
        "materials": {"m": {"kd": [0.8, 0.3, 0.2], "opacity": opacity}},
        "objects": objs,
        "lights": [{"type": "ambient", "intensity": 0.3},
                   {"type": "directional", "direction": [0, 0, -1], "intensity": 0.7}],
        "render": {"visibility": "zbuffer", "shading": "flat"}})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quads-size", type=int, default=512)
    ap.add_argument("--quads", type=int, default=50)
    ap.add_argument("--samples", type=int, default=1)
    args = ap.parse_args()
    S = args.samples

    scene = renderlab.load_scene(ROOT / "configs" / "bench" / "sphere-20k.yaml")
    g = build_geometry(scene, scene_dir(scene))
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    mask = front_facing(g, cam)
    tz = median_time(lambda: zbuffer(g, cam, mask, S))
    ta = median_time(lambda: abuffer(g, cam, mask, S))
    st = abuffer(g, cam, mask, S).stats
    print(f"sphere-20k {scene.image.width}x{scene.image.height} S={S}: zbuffer {tz*1e3:.1f} ms,"
          f" abuffer {ta*1e3:.1f} ms, ratio {ta/tz:.2f}  (fragments {st['fragments']},"
          f" max list {st['max_list_length']})")

    for op in (1.0, 0.5):
        sc = quads_scene(args.quads, args.quads_size, op)
        g = build_geometry(sc, None)
        cam = camera_from_config(sc.camera, sc.image.width, sc.image.height)
        mats = material_table(sc.materials, g.material_names)
        lights = light_table(sc.lights)
        opacity = mats.opacity[g.face_material]
        tz = median_time(lambda: zbuffer(g, cam, None, S))
        ta = median_time(lambda: abuffer(g, cam, None, S, opacity=opacity))
        fb = abuffer(g, cam, None, S, opacity=opacity)
        st = fb.stats
        print(f"{args.quads} quads {args.quads_size}^2 S={S} opacity {op}: visibility zbuffer"
              f" {tz*1e3:.1f} ms, abuffer {ta*1e3:.1f} ms, ratio {ta/tz:.2f}  (depth complexity"
              f" {st['mean_depth_complexity']:.1f}, kept {st['fragments']} of"
              f" {st['fragments_built']})")

        def zshade():
            z = zbuffer(g, cam, None, S)
            return SHADING["flat"](z, g, cam, mats, lights)

        def ashade():
            a = abuffer(g, cam, None, S, opacity=opacity)
            return composite(a, g, cam, mats, lights, "phong", "flat")

        tz = median_time(zshade)
        ta = median_time(ashade)
        print(f"    + flat shading / compositing: zbuffer {tz*1e3:.1f} ms, abuffer"
              f" {ta*1e3:.1f} ms, ratio {ta/tz:.2f}")


if __name__ == "__main__":
    main()
