"""Frame time at 1024x1024: one point light, per-pixel Phong, smooth spheres of ~20k and ~1M
triangles (configs/bench/). Prints the median per stage, Mpixel/s, and ratios to Mesa's
llvmpipe (the same scene through moderngl, benchmarks/llvmpipe.py) and to a plain numba
z-buffer, both measured in the same run; renderlab and llvmpipe frames alternate round by
round so both see the same machine load. Without moderngl or EGL the table says
"llvmpipe not available (reason)": there is no remembered figure. Nothing here asserts a
time.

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
from benchmarks.llvmpipe import LlvmpipeUnavailable, open_llvmpipe

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = [ROOT / "configs/bench/sphere-20k.yaml", ROOT / "configs/bench/sphere-1m.yaml"]

_STAGES = ("geometry", "backface", "visibility", "shading", "composite")


def _bench(path: Path, repeat: int) -> None:
    from renderlab.scene.lights import light_table, material_table

    scene = renderlab.load_scene(path)
    result = renderlab.render(scene)  # compile / warm caches
    gl, gl_reason = None, ""
    try:
        gl = open_llvmpipe(result.geometry, result.camera,
                           material_table(scene.materials, result.geometry.material_names),
                           light_table(scene.lights))
        gl.time_frame()  # warm-up (shader compile, upload)
    except LlvmpipeUnavailable as e:
        gl_reason = str(e)
    frames, gl_frames, stages = [], [], {k: [] for k in _STAGES}
    for _ in range(repeat):  # interleaved rounds: renderlab, then llvmpipe
        t0 = time.perf_counter()
        result = renderlab.render(scene)
        frames.append(time.perf_counter() - t0)
        for k in _STAGES:
            stages[k].append(result.timings.get(k, 0.0))
        if gl is not None:
            gl_frames.append(gl.time_frame())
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
    covered = int(np.count_nonzero(result.fragments.prim[..., 0] >= 0))
    if gl is None:
        print(f"  llvmpipe not available ({gl_reason})")
    else:
        gl_ms = 1e3 * statistics.median(gl_frames)
        gl_cov = gl.covered_pixels()
        gl.release()
        print(f"  llvmpipe (same scene, same run; {gl.renderer}) {gl_ms:8.2f} ms")
        print(f"  ratio renderlab / llvmpipe {render_ms / gl_ms:8.2f}x  (goal <= 2x)")
        print(f"  covered pixels: renderlab {covered:,}, llvmpipe {gl_cov:,} "
              f"(difference {covered - gl_cov:+,}, {abs(covered - gl_cov) / max(gl_cov, 1):.4%})")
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
