"""Shading time against the number of point lights (not a test: asserts nothing).

    .venv/bin/python -m benchmarks.light_count [--size 512 1024] [--lights 0 1 2 4 16 64]
        [--shading phong] [--repeat 7]

``configs/bench/sphere-20k.yaml`` (smooth icosphere, 20,480 triangles, per-pixel Phong
unless ``--shading`` names other methods) at ``size`` x ``size``. Visibility runs once per
size: every light count shades the same FragmentBuffer, so the times are the shading stage
alone. The k lights sit on a ring above the sphere, each of intensity 25 / k (the image
keeps its brightness); 0 lights is the ambient term alone.

Each repeat times every light count once, in turn, so that a load change on a shared
machine reaches all of them alike (after one warm-up round). Per repeat r:

* the first light's cost ``t_r(1) - t_r(0)``;
* the cost per added light ``(t_r(k) - t_r(1)) / (k - 1)`` for k > 1;
* their ratio, the figure of merit (at most 0.5: each added light costs at most half the
  first, because the per-sample work that does not depend on the light is paid once).

The table prints medians over the repeats and the ratio's spread (min .. max). Writes
``bench/light_count.json``. Run it with another tree's ``renderlab`` on PYTHONPATH
(``python benchmarks/light_count.py``) to compare two versions on the same machine.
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
SCENE = "configs/bench/sphere-20k.yaml"


def ring_lights(base: LightTable, k: int) -> LightTable:
    """``k`` isotropic point lights on a ring of radius 4 at height 3, total intensity 25
    (none for k = 0: the ambient term alone)."""
    a = 2 * math.pi * np.arange(k) / k
    pos = np.stack([4 * np.cos(a), np.full(k, 3.0), 4 + 4 * np.sin(a) * 0.5], -1)
    return LightTable(ambient=base.ambient, point_position=pos.reshape(k, 3),
                      point_intensity=np.full((k, 3), 25.0 / max(k, 1)),
                      point_attenuation=np.tile([0.0, 0.0, 1.0], (k, 1)),
                      point_normal=np.zeros((k, 3)), dir_direction=np.zeros((0, 3)),
                      dir_intensity=np.zeros((0, 3)))


def time_counts(shade_with, counts, repeat):
    """{k: [seconds per repeat]}: every count once per round, after a warm-up round."""
    for k in counts:
        shade_with(k)
    times = {k: [] for k in counts}
    for _ in range(repeat):
        for k in counts:
            t = time.perf_counter()
            shade_with(k)
            times[k].append(time.perf_counter() - t)
    return times


def spread(values):
    """Median, min and max of a list (NaN-free)."""
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def per_light_ratios(times):
    """The first light's cost, the cost per added light and their ratio, per repeat.

    ``times`` {k: [s per repeat]} with 0 and 1 among the counts. Returns
    {k: {"per_added_s", "ratio"}: spread} for every k > 1, and the first light's spread.
    """
    first = [t1 - t0 for t0, t1 in zip(times[0], times[1])]
    out = {}
    for k in sorted(times):
        if k > 1:
            added = [(tk - t1) / (k - 1) for tk, t1 in zip(times[k], times[1])]
            out[k] = {"per_added_s": spread(added),
                      "ratio": spread([a / f for a, f in zip(added, first)])}
    return spread(first), out


def run_size(size, methods, counts, repeat):
    scene = renderlab.load_scene(ROOT / SCENE, [f"image.width={size}", f"image.height={size}"])
    geometry = build_geometry(scene, scene_dir(scene))
    camera = camera_from_config(scene.camera, size, size)
    materials = material_table(scene.materials, geometry.material_names)
    base = light_table(scene.lights)
    fragments = zbuffer(geometry, camera, front_facing(geometry, camera), 1)  # once
    visible = int((fragments.prim >= 0).sum())
    tables = {k: ring_lights(base, k) for k in counts}
    results = []
    for method in methods:
        def shade_with(k):
            shade(fragments, geometry, camera, materials, tables[k], scene.render.specular,
                  [method] * len(scene.objects))
        times = time_counts(shade_with, counts, repeat)
        rows = [{"lights": k, "median_s": statistics.median(times[k]), "min_s": min(times[k])}
                for k in counts]
        result = {"size": size, "shading": method, "faces": int(geometry.n_faces),
                  "visible_samples": visible, "rows": rows}
        if 0 in times and 1 in times:
            first, added = per_light_ratios(times)
            result["first_light_s"] = first
            for r in rows:
                r.update(added.get(r["lights"], {}))
        print(f"\n{method}, {size}x{size}, {visible} visible samples, "
              f"{numba.get_num_threads()} threads, medians of {repeat}")
        if "first_light_s" in result:
            print(f"first light t(1) - t(0): {1e3 * result['first_light_s']['median']:.2f} ms")
        print(f"{'lights':>6} {'median ms':>10} {'min ms':>8} {'per added ms':>13} "
              f"{'added/first':>12} {'spread':>14}")
        for r in rows:
            line = f"{r['lights']:>6} {1e3 * r['median_s']:>10.2f} {1e3 * r['min_s']:>8.2f}"
            if "ratio" in r:
                q = r["ratio"]
                line += (f" {1e3 * r['per_added_s']['median']:>13.3f} {q['median']:>12.3f}"
                         f" {q['min']:>6.3f}..{q['max']:<6.3f}")
            print(line)
        results.append(result)
    return results


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, nargs="+", default=[512, 1024])
    ap.add_argument("--lights", type=int, nargs="+", default=[0, 1, 2, 4, 16, 64])
    ap.add_argument("--shading", nargs="+", default=["phong"])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out", default=str(ROOT / "bench" / "light_count.json"))
    args = ap.parse_args()
    counts = sorted(set(args.lights))
    results = [r for size in args.size
               for r in run_size(size, args.shading, counts, args.repeat)]
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "benchmark": "light_count", "scene": SCENE, "visibility_runs": 1,
        "renderlab": str(Path(renderlab.__file__).parent),
        "threads": numba.get_num_threads(), "repeat": args.repeat,
        "machine": platform.machine(), "python": platform.python_version(),
        "results": results}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
