"""Shading time against the number of point lights (not a test: asserts nothing).

    .venv/bin/python -m benchmarks.light_count [--size 512] [--lights 1 4 16 64] [--repeat 5]

``configs/bench/sphere-20k.yaml`` (smooth icosphere, 20,480 triangles, per-pixel Phong) at
``size`` x ``size``. Visibility runs once: every light count shades the same
FragmentBuffer, so the times are the shading stage alone (median after a warm-up). The
k lights sit on a ring above the sphere, each of intensity 25 / k (the image keeps its
brightness). The ratio to one light is measured in the same run; ``per_light`` is
t(k) / (k t(1)), at most about 1 when the cost is linear in the lights (below 1: the
per-sample work that does not depend on the lights is shared). Writes
``bench/light_count.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import time
from pathlib import Path

import numba
import numpy as np

import renderlab
from renderlab.config.loader import scene_dir
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import LightTable, light_table, material_table
from renderlab.shading.stage import shade
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer

ROOT = Path(__file__).resolve().parents[1]


def median_time(fn, repeat):
    fn()  # warm-up (compilation, caches)
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts)


def ring_lights(base: LightTable, k: int) -> LightTable:
    """``k`` isotropic point lights on a ring of radius 4 at height 3, total intensity 25."""
    a = 2 * math.pi * np.arange(k) / k
    pos = np.stack([4 * np.cos(a), np.full(k, 3.0), 4 + 4 * np.sin(a) * 0.5], -1)
    return LightTable(ambient=base.ambient, point_position=pos,
                      point_intensity=np.full((k, 3), 25.0 / k),
                      point_attenuation=np.tile([0.0, 0.0, 1.0], (k, 1)),
                      point_normal=np.zeros((k, 3)), dir_direction=np.zeros((0, 3)),
                      dir_intensity=np.zeros((0, 3)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--lights", type=int, nargs="*", default=[1, 4, 16, 64])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "bench" / "light_count.json"))
    args = ap.parse_args()

    scene = renderlab.load_scene(ROOT / "configs" / "bench" / "sphere-20k.yaml",
                                 [f"image.width={args.size}", f"image.height={args.size}"])
    geometry = build_geometry(scene, scene_dir(scene))
    camera = camera_from_config(scene.camera, args.size, args.size)
    materials = material_table(scene.materials, geometry.material_names)
    base = light_table(scene.lights)
    t0 = time.perf_counter()
    fragments = zbuffer(geometry, camera, front_facing(geometry, camera), 1)  # once
    t_vis = time.perf_counter() - t0
    methods = [o.shading or scene.render.shading for o in scene.objects]

    rows = []
    for k in args.lights:
        lights = ring_lights(base, k)
        med, best = median_time(lambda: shade(fragments, geometry, camera, materials, lights,
                                              scene.render.specular, methods), args.repeat)
        rows.append({"lights": k, "median_s": med, "min_s": best})
    t1 = rows[0]["median_s"] if rows and rows[0]["lights"] == 1 else None
    print(f"{geometry.n_faces} faces, {args.size}x{args.size}, "
          f"{int((fragments.prim >= 0).sum())} visible samples, phong, "
          f"{numba.get_num_threads()} threads; visibility once: {1e3 * t_vis:.1f} ms (cold)")
    print(f"{'lights':>6} {'median ms':>10} {'min ms':>8} {'x 1 light':>10} {'per light':>10}")
    for r in rows:
        if t1:
            r["ratio_to_one"] = r["median_s"] / t1
            r["per_light"] = r["median_s"] / (r["lights"] * t1)
        print(f"{r['lights']:>6} {1e3 * r['median_s']:>10.2f} {1e3 * r['min_s']:>8.2f} "
              f"{r.get('ratio_to_one', float('nan')):>10.2f} "
              f"{r.get('per_light', float('nan')):>10.3f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "benchmark": "light_count", "scene": "configs/bench/sphere-20k.yaml",
        "size": args.size, "faces": int(geometry.n_faces), "shading": methods[0],
        "visible_samples": int((fragments.prim >= 0).sum()), "visibility_runs": 1,
        "threads": numba.get_num_threads(), "repeat": args.repeat,
        "machine": platform.machine(), "python": platform.python_version(),
        "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
