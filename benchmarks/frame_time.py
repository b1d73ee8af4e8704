"""Frame time at 1024x1024: one point light, per-pixel Phong, smooth spheres of ~20k and ~1M
triangles (configs/bench/). Prints the median per stage, Mpixel/s, and ratios to Mesa's
llvmpipe (published figures for this machine kind) and to a plain numba z-buffer measured
in the same run. Nothing here asserts a time.

    python -m benchmarks.frame_time [--repeat N] [CONFIG ...]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import renderlab
from benchmarks.baseline_zbuffer import baseline_depth

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = [ROOT / "configs/bench/sphere-20k.yaml", ROOT / "configs/bench/sphere-1m.yaml"]
#: llvmpipe frame times measured on this machine kind (architecture.md), by triangle count.
LLVMPIPE_MS = {20480: 12.0, 1310720: 85.0}

_STAGES = ("geometry", "backface", "visibility", "shading", "composite")


def _bench(path: Path, repeat: int) -> None:
    scene = renderlab.load_scene(path)
    renderlab.render(scene)  # compile / warm caches
    frames, stages = [], {k: [] for k in _STAGES}
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = renderlab.render(scene)
        frames.append(time.perf_counter() - t0)
        for k in _STAGES:
            stages[k].append(result.timings.get(k, 0.0))
    nf = result.stats["faces"]
    frame_ms = 1e3 * statistics.median(frames)
    render_ms = 1e3 * statistics.median(
        [sum(v[i] for k, v in stages.items() if k != "geometry") for i in range(repeat)])
    # baseline, same geometry and camera
    geo, cam = result.geometry, result.camera
    baseline_depth(geo.vertices, geo.faces, cam)
    bt = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        base = baseline_depth(geo.vertices, geo.faces, cam)
        bt.append(time.perf_counter() - t0)
    base_ms = 1e3 * statistics.median(bt)
    agree = float(np.mean((base >= 0) == (result.fragments.prim[..., 0] >= 0)))
    mpix = scene.image.width * scene.image.height / 1e6
    print(f"\n{scene.name}: {nf:,} triangles, {scene.image.width}x{scene.image.height}, "
          f"{result.plan.visibility} + {'/'.join(result.plan.shading_methods)}, "
          f"median of {repeat}")
    for k in _STAGES:
        print(f"  {k:<11} {1e3 * statistics.median(stages[k]):8.2f} ms")
    print(f"  render (no geometry build) {render_ms:8.2f} ms   {mpix / render_ms * 1e3:7.1f} Mpixel/s")
    print(f"  whole call incl. geometry  {frame_ms:8.2f} ms")
    ref = LLVMPIPE_MS.get(nf)
    if ref:
        print(f"  ratio to llvmpipe ({ref:.0f} ms, published)      {render_ms / ref:6.2f}x  (goal <= 2x)")
    print(f"  plain numba z-buffer (depth only, same run) {base_ms:8.2f} ms; "
          f"ratio {render_ms / base_ms:5.2f}x; coverage agreement {agree:.5f}")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("configs", nargs="*", type=Path, default=CONFIGS)
    args = p.parse_args(argv)
    for path in args.configs:
        _bench(path, args.repeat)


if __name__ == "__main__":
    main()
