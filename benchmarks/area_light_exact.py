"""Exact area lights against the sub-light grid: time and error by N (not a test).

    python -m benchmarks.area_light_exact [--size 256] [--n 16 64 256 4096] [--repeat 5]
                                          [--shading phong fast_phong] [--ks 0]

A diffuse floor (y = 0) under a 1.6 x 1.2 rectangle light at height 0.8, seen straight down
by an orthographic camera (one sample at each pixel centre, so every pixel is a floor
point whose irradiance has a closed form). The closed form is independent of Lambert's
polygon formula: the four-corner superposition of the corner-of-a-parallel-rectangle form
factor, ``E(x, z) = sum_corners +- G(x_c - x, z_c - z)``, G odd in both arguments (see
``tests/shading/test_exact_area_light.py``). For each shading method and each N,
``sampling: grid`` and ``sampling: exact`` render the same scene (Phong and fast Phong by
default, which light every sample; flat and Gouraud light the plane's one polygon or four
vertices, so their error would be the interpolation's): the render time (median
and spread of ``--repeat`` renders after a warm-up, :func:`renderlab.timing.measure`), the
shading stage's median, and the error of the image against kd E: the largest and the RMS
relative error over the floor. With ``--ks 0`` (the default) exact's sub-lights carry only
a specular term that the kernels skip, so its time does not grow with N; with ks > 0 they
are evaluated for the highlight (whose error is not in this table: the closed form is the
diffuse term's, so ``--ks`` reports the diffuse error only when 0).

Writes ``bench/area_light_exact.json``. Nothing here asserts a time; the machine may be
shared, so compare rows of one run.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
from pathlib import Path

import numba
import numpy as np

import renderlab
from renderlab.config.loader import scene_from_dict
from renderlab.timing import measure

ROOT = Path(__file__).resolve().parents[1]
KD = 0.6
L = 2.0
HEIGHT = 0.8
HALF = (0.8, 0.6)   # the light's half-sides along x and z
VIEW = 3.0          # the orthographic view's side


def scene(size, shading, sampling, n, ks):
    d = {"name": "area-light-exact", "image": {"width": size, "height": size},
         "camera": {"type": "orthographic", "origin": [0, 5, 0], "target": [0, 0, 0],
                    "up": [0, 0, -1], "height": VIEW},
         "materials": {"m": {"kd": KD, "ka": 0.0, "ks": ks, "shininess": 8}},
         "objects": [{"name": "floor", "shape": {"type": "plane", "size": [8, 8]},
                      "material": "m"}],
         "lights": [{"type": "area", "center": [0, HEIGHT, 0], "u": [2 * HALF[0], 0, 0],
                     "v": [0, 0, 2 * HALF[1]], "radiance": L, "samples": n,
                     "sampling": sampling}],
         "render": {"shading": shading}}
    return scene_from_dict(d)


def _corner(a, b, h):
    """The integral over [0, a] x [0, b] of h^2 / (s^2 + t^2 + h^2)^2: odd in a and in b."""
    A, B = abs(a) / h, abs(b) / h
    q = 0.5 * (A / math.sqrt(1 + A * A) * math.atan(B / math.sqrt(1 + A * A))
               + B / math.sqrt(1 + B * B) * math.atan(A / math.sqrt(1 + B * B)))
    return math.copysign(1.0, a) * math.copysign(1.0, b) * q


def closed_form(size):
    """(size, size) float64: kd E at the pixel centres (row 0 at z < 0, as up = -z)."""
    c = ((np.arange(size) + 0.5) / size * 2 - 1) * VIEW / 2
    out = np.empty((size, size))
    for i, z in enumerate(c):
        for j, x in enumerate(c):
            e = 0.0
            for sx, xc in ((1, HALF[0]), (-1, -HALF[0])):
                for sz, zc in ((1, HALF[1]), (-1, -HALF[1])):
                    e += sx * sz * _corner(xc - x, zc - z, HEIGHT)
            out[i, j] = KD * L * e
    return out


def row(size, shading, sampling, n, ks, truth, repeat):
    s = scene(size, shading, sampling, n, ks)
    shading_s = []

    def render():
        r = renderlab.render(s)
        shading_s.append(r.timings["shading"])
        return r

    result, spread, first = measure(render, repeat=repeat)
    img = result.image[..., 0].astype(np.float64)
    rel = np.abs(img - truth) / truth
    timed = shading_s[1:]  # after the warm-up
    return {"shading": shading, "sampling": sampling, "n": n,
            "render_ms": 1e3 * spread.median, "render_min_ms": 1e3 * spread.min,
            "render_max_ms": 1e3 * spread.max,
            "shading_ms": 1e3 * float(np.median(timed)),
            "max_rel_error": float(rel.max()), "rms_rel_error": float(np.sqrt(np.mean(rel ** 2)))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--n", type=int, nargs="*", default=[16, 64, 256, 4096])
    ap.add_argument("--shading", nargs="*", default=["phong", "fast_phong"])
    ap.add_argument("--ks", type=float, default=0.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "bench" / "area_light_exact.json"))
    args = ap.parse_args(argv)

    truth = closed_form(args.size)
    rows = []
    print(f"floor under a {2 * HALF[0]} x {2 * HALF[1]} light at height {HEIGHT}, "
          f"{args.size}x{args.size}, ks {args.ks}, {numba.get_num_threads()} threads, "
          f"median of {args.repeat} renders after a warm-up")
    print(f"{'shading':>10} {'sampling':>8} {'N':>5} {'render ms':>10} {'min-max ms':>15} "
          f"{'shading ms':>10} {'max rel err':>11} {'rms rel err':>11}")
    for shading in args.shading:
        for n in args.n:
            for sampling in ("grid", "exact"):
                r = row(args.size, shading, sampling, n, args.ks, truth, args.repeat)
                rows.append(r)
                print(f"{shading:>10} {sampling:>8} {n:>5} {r['render_ms']:>10.2f} "
                      f"{r['render_min_ms']:>7.2f}-{r['render_max_ms']:<7.2f} "
                      f"{r['shading_ms']:>10.2f} {r['max_rel_error']:>11.2e} "
                      f"{r['rms_rel_error']:>11.2e}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({
        "benchmark": "area_light_exact", "size": args.size, "ks": args.ks,
        "light": {"half_sides": HALF, "height": HEIGHT, "radiance": L}, "kd": KD,
        "repeat": args.repeat, "threads": numba.get_num_threads(),
        "machine": platform.machine(), "python": platform.python_version(),
        "rows": rows}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
