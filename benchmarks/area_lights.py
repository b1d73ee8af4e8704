"""Area-light error and time against the number of sub-lights N (not a test).

    .venv/bin/python -m benchmarks.area_lights [--size 160 120] [--spp 16384] [--n 1 4 16 64 256]

``configs/tube-light.yaml`` (a 3 x 0.12 tube light over a diffuse floor, a ball and a box)
at a small size. The textbook reference integrates the rectangle itself (Monte Carlo over
the light, ``--spp`` stratified samples per pixel); it is rendered once and cached in
``bench/references/`` (its hash leaves out N, so every N shares it). For each N renderlab
renders the course's N cosine sub-lights; the table gives the error against the
reference (RMSE and mean relative error, over the pixels away from silhouettes and the
box's creases, where the error is the light's discretization, not aliasing; and RMSE over
all pixels), the reference's own noise floor, and the shading-stage time (median after a
warm-up). Writes ``bench/area_lights.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import renderlab
from renderlab.reference.cache import load_reference, make_reference
from renderlab.scene.lights import area_grid

ROOT = Path(__file__).resolve().parents[1]


def _edges(ids: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Pixels next to a change of visible object or of surface normal (a crease)."""
    out = np.zeros(ids.shape, bool)
    for axis in (0, 1):
        for step in (1, -1):
            other_id = np.roll(ids, step, axis)
            other_n = np.roll(normal, step, axis)
            out |= (ids != other_id) | (np.sum(normal * other_n, -1) < 0.999)
    out[0, :] = out[-1, :] = out[:, 0] = out[:, -1] = True
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, nargs=2, default=[160, 120])
    ap.add_argument("--spp", type=int, default=16384)
    ap.add_argument("--n", type=int, nargs="*", default=[1, 4, 16, 64, 256])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "bench" / "area_lights.json"))
    args = ap.parse_args()
    w, h = args.size
    path = ROOT / "configs" / "tube-light.yaml"
    over = [f"image.width={w}", f"image.height={h}", f"reference.spp={args.spp}"]
    scene = renderlab.load_scene(path, over)
    t0 = time.perf_counter()
    res = make_reference(scene, renderlab.render(scene).geometry, ROOT / "bench" / "references",
                         name=f"tube-light-{w}x{h}-{args.spp}spp")
    t_ref = time.perf_counter() - t0
    ref = load_reference(res.path)
    rgb = ref.rgb.astype(np.float64)
    keep = ~_edges(ref.object_id, ref.normal) & (ref.object_id >= 0)
    noise = float(np.sqrt(np.mean(ref.stderr[keep].astype(np.float64) ** 2)))
    noise_rel = float(np.mean(np.sqrt(2 / np.pi) * ref.stderr[keep] / np.maximum(rgb[keep], 1e-3)))
    print(f"tube light {w}x{h}; textbook reference {ref.meta['spp']} spp "
          f"({ref.meta['variant']}, {res.status}, {t_ref:.1f} s); {int(keep.sum())} pixels "
          f"away from edges; reference noise RMS {noise:.2e}, mean rel {noise_rel:.2e}")
    print(f"{'N':>5} {'grid':>7} {'rmse':>9} {'mean rel':>9} {'rmse all':>9} "
          f"{'shading ms':>11} {'min ms':>8}")
    area = next(i for i, l in enumerate(scene.lights) if l.type == "area")
    rows = []
    for n in args.n:
        s = renderlab.load_scene(path, over + [f"lights[{area}].samples={n}"])
        renderlab.render(s)  # warm-up
        times, result = [], None
        for _ in range(args.repeat):
            result = renderlab.render(s)
            times.append(result.timings["shading"])
        img = result.image.astype(np.float64)
        err = img - rgb
        light = s.lights[area]
        row = {"n": n, "grid": list(area_grid(light.u, light.v, n)),
               "rmse": float(np.sqrt(np.mean(err[keep] ** 2))),
               "mean_rel": float(np.mean(np.abs(err[keep]) / np.maximum(rgb[keep], 1e-3))),
               "rmse_all": float(np.sqrt(np.mean(err ** 2))),
               "shading_s": statistics.median(times), "shading_min_s": min(times)}
        rows.append(row)
        print(f"{n:>5} {'x'.join(map(str, row['grid'])):>7} {row['rmse']:>9.2e} "
              f"{row['mean_rel']:>9.2e} {row['rmse_all']:>9.2e} "
              f"{1e3 * row['shading_s']:>11.2f} {1e3 * row['shading_min_s']:>8.2f}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "benchmark": "area_lights", "scene": "configs/tube-light.yaml", "size": [w, h],
        "reference": {"spp": ref.meta["spp"], "variant": ref.meta["variant"],
                      "hash": ref.meta["hash"], "noise_rmse": noise,
                      "noise_mean_rel": noise_rel, "seconds": t_ref, "status": res.status},
        "pixels": int(keep.sum()), "repeat": args.repeat, "machine": platform.machine(),
        "python": platform.python_version(), "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
