"""Edge error of the sample patterns and of exact coverage, and the cost of exact (not a
test).

    .venv/bin/python benchmarks/coverage_patterns.py [--scene configs/concave-torus.yaml]
        [--width 160] [--height 120] [--repeat 5]

The truth is the same scene rendered by the depth buffer at 4 x 4 times the resolution
with 16 grid samples per pixel (256 samples per output pixel, a 16 x 16 grid), each block
of 4 x 4 pixels averaged: the box-filtered image. Edge pixels are those whose block is
neither wholly covered nor wholly empty, or spans a depth step (an occlusion edge): there
the sample pattern and the coverage rule matter. Reported: the mean absolute error of
linear RGB over the edge pixels (mean of the channels), per pattern and coverage, on the
A-buffer; and the A-buffer's render time, samples against exact coverage, warm, median of
``--repeat`` (renderlab.timing.measure), at the error's size and, alternated round by round
so both see the same load, at twice the width and height.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import renderlab
from renderlab.timing import measure

ROOT = Path(__file__).resolve().parents[1]
UP = 4


def truth(scene_path, w, h):
    scene = renderlab.load_scene(scene_path, [f"image.width={w * UP}", f"image.height={h * UP}",
                                              "render.visibility=zbuffer", "render.samples=16"])
    r = renderlab.render(scene)
    img = r.image.astype(np.float64).reshape(h, UP, w, UP, 3).mean(axis=(1, 3))
    cov = r.alpha.astype(np.float64).reshape(h, UP, w, UP).mean(axis=(1, 3))
    depth = r.depth.reshape(h, UP, w, UP).transpose(0, 2, 1, 3).reshape(h, w, -1)
    # a depth step inside the block: an occlusion edge (background blocks have none)
    near = np.where(np.isfinite(depth), depth, np.inf).min(axis=2)
    far = np.where(np.isfinite(depth), depth, -np.inf).max(axis=2)
    step = np.isfinite(near) & (far - near > 0.05 * near)
    edge = ((cov > 0) & (cov < 1)) | step
    return img, edge


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=str(ROOT / "configs/concave-torus.yaml"))
    ap.add_argument("--width", type=int, default=160)
    ap.add_argument("--height", type=int, default=120)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "bench/coverage_patterns.json"))
    a = ap.parse_args(argv)
    ref, edge = truth(a.scene, a.width, a.height)
    rows = []
    base = [f"image.width={a.width}", f"image.height={a.height}", "render.visibility=abuffer"]
    for samples in (1, 4, 16):
        for pattern, coverage in (("grid", "samples"), ("stratified", "samples"),
                                  ("halton", "samples"), ("grid", "exact"),
                                  ("halton", "exact")):
            scene = renderlab.load_scene(a.scene, base + [
                f"render.samples={samples}", f"render.sample_pattern={pattern}",
                f"render.coverage={coverage}"])
            r, spread, _ = measure(lambda: renderlab.render(scene), repeat=a.repeat)
            err = np.abs(r.image.astype(np.float64) - ref).mean(axis=2)
            rows.append({"samples": samples, "pattern": pattern, "coverage": coverage,
                         "edge_mae": float(err[edge].mean()),
                         "edge_max": float(err[edge].max()),
                         "interior_mae": float(err[~edge].mean()),
                         "render_s": spread.median,
                         "render_spread_s": [spread.min, spread.max]})
            print(f"S={samples:2d} {pattern:10s} {coverage:7s} edge MAE {rows[-1]['edge_mae']:.5f}"
                  f"  max {rows[-1]['edge_max']:.4f}  interior {rows[-1]['interior_mae']:.5f}"
                  f"  render {spread.median * 1e3:8.1f} ms", flush=True)
    # the cost, at a larger image: samples and exact alternated round by round, so both see
    # the same load on a shared machine; the ratio is the median of the rounds' ratios
    cost = []
    for samples in (4, 16):
        scenes = {c: renderlab.load_scene(a.scene, [
            f"image.width={2 * a.width}", f"image.height={2 * a.height}",
            "render.visibility=abuffer", f"render.samples={samples}", f"render.coverage={c}"])
            for c in ("samples", "exact")}
        rounds = []
        for _ in range(3):
            t = {c: measure(lambda: renderlab.render(sc), repeat=a.repeat)[1].median
                 for c, sc in scenes.items()}
            rounds.append(t)
        med = {c: float(np.median([r[c] for r in rounds])) for c in scenes}
        ratio = float(np.median([r["exact"] / r["samples"] for r in rounds]))
        cost.append({"samples": samples, "width": 2 * a.width, "height": 2 * a.height,
                     "samples_s": med["samples"], "exact_s": med["exact"], "ratio": ratio})
        print(f"cost at {2 * a.width}x{2 * a.height}, S={samples}: samples "
              f"{med['samples'] * 1e3:.1f} ms, exact {med['exact'] * 1e3:.1f} ms, "
              f"exact / samples {ratio:.2f} (median of 3 alternated rounds)", flush=True)
    out = {"scene": a.scene, "cost": cost, "width": a.width, "height": a.height,
           "edge_pixels": int(edge.sum()),
           "truth": f"zbuffer at {UP}x{UP} the resolution, 16 grid samples, box-averaged",
           "rows": rows}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(f"{int(edge.sum())} edge pixels of {a.width * a.height}; wrote {a.out}")


if __name__ == "__main__":
    main()
