"""Fast Phong against Phong: shading-stage time and error by subdivision level.

Scene: ``configs/bench/sphere-20k.yaml`` (1024x1024, one smooth icosphere filling the view,
one point light, Phong specular with shininess 32) at icosphere levels 1-5. For each level
the depth buffer's FragmentBuffer is computed once, then ``shade_phong`` and
``shade_fast_phong`` shade that same buffer, alternately, ``--repeat`` times after a
warm-up (median of each; their ratio is fast / Phong). Errors are |fast - Phong| over the
covered pixels' channels: RMSE and maximum.

A second table, the **Taylor expansion alone**: the same sphere under an orthographic camera
and a parallel light, where N, L and V of the two methods coincide (screen-affine =
perspective-correct barycentrics, L and V constant), so every difference is the
second-order Taylor remainder of the specular cosine. Next to it, omega (the largest
turning rate of the interpolated normal over a visible triangle) and the bound of
:mod:`renderlab.shading.fast_phong` it implies, ``Ks IL n K omega^3`` (K = 2 for R.V,
1/2 for N.H).

Prints both tables and writes them to ``bench/fast_phong.json``. Nothing here asserts a
time.

    python -m benchmarks.fast_phong [--repeat N] [--size PX] [--specular phong|blinn]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numba
import numpy as np

import renderlab
from renderlab.config.loader import scene_dir
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.scene.lights import light_table, material_table
from renderlab.shading.fast_phong.kernel import shade_fast_phong
from renderlab.shading.phong import shade_phong
from renderlab.visibility.backface import front_facing
from renderlab.visibility.zbuffer import zbuffer

ROOT = Path(__file__).resolve().parent.parent
CONFIG = ROOT / "configs/bench/sphere-20k.yaml"
OUT = ROOT / "bench/fast_phong.json"
LEVELS = (1, 2, 3, 4, 5)
#: The Taylor-only view: orthographic, the sphere filling it; a parallel light from the
#: point light's side.
ORTHO = ("camera={type: orthographic, origin: [0, 0, 3.2], target: [0, 0, 0], height: 2.3}",
         ("lights=[{type: ambient, intensity: 0.05}, "
          "{type: directional, direction: [-2, -3, -4], intensity: 0.9}]"))


def _setup(level, size, specular, extra=()):
    scene = renderlab.load_scene(CONFIG, [f"objects[0].shape.subdivisions={level}",
                                          f"image.width={size}", f"image.height={size}",
                                          f"render.specular={specular}", *extra])
    geometry = build_geometry(scene, scene_dir(scene))
    camera = camera_from_config(scene.camera, size, size)
    fragments = zbuffer(geometry, camera, front_facing(geometry, camera), 1)
    return (scene, geometry, camera, fragments,
            material_table(scene.materials, geometry.material_names), light_table(scene.lights))


def _errors(fast, exact, prim):
    cov = prim[..., 0] >= 0
    d = fast[cov].astype(np.float64) - exact[cov]
    return float(np.sqrt(np.mean(d * d))), float(np.max(np.abs(d)))


def _omega_max(geometry, camera, prim):
    """max over visible triangles of max_k |N_k - N_c| / (|N_c| - max_k |N_k - N_c|)."""
    faces = geometry.faces[np.unique(prim[prim >= 0])]
    n = geometry.normals[faces]
    nc = n.mean(axis=1)
    delta = np.linalg.norm(n - nc[:, None], axis=2).max(axis=1)
    return float(np.max(delta / (np.linalg.norm(nc, axis=1) - delta)))


def _timed(repeat, *calls):
    """Run each (fn, args) once, then ``repeat`` rounds alternating them; median seconds."""
    outs = [fn(*args) for fn, args in calls]
    times = [[] for _ in calls]
    for _ in range(repeat):
        for k, (fn, args) in enumerate(calls):
            t0 = time.perf_counter()
            fn(*args)
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times], outs


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--specular", choices=("phong", "blinn"), default="phong")
    args = ap.parse_args(argv)

    rows, taylor = [], []
    for level in LEVELS:
        _, geo, cam, fb, mats, lts = _setup(level, args.size, args.specular)
        stats: dict = {}
        shade_fast_phong(fb, geo, cam, mats, lts, args.specular, stats=stats)
        (tp, tf), (exact, fast) = _timed(
            args.repeat, (shade_phong, (fb, geo, cam, mats, lts, args.specular)),
            (shade_fast_phong, (fb, geo, cam, mats, lts, args.specular)))
        rmse, emax = _errors(fast, exact, fb.prim)
        rows.append({"level": level, "faces": len(geo.faces),
                     "triangles_set_up": stats["triangles_set_up"],
                     "samples": stats["samples_lit"],
                     "samples_per_run": stats["samples_lit"] / max(1, stats["scanline_runs"]),
                     "phong_ms": 1e3 * tp, "fast_phong_ms": 1e3 * tf, "ratio": tf / tp,
                     "rmse": rmse, "max_error": emax})
        # the Taylor expansion alone
        _, geo, cam, fb, mats, lts = _setup(level, args.size, args.specular, ORTHO)
        exact = shade_phong(fb, geo, cam, mats, lts, args.specular)
        fast = shade_fast_phong(fb, geo, cam, mats, lts, args.specular)
        rmse, emax = _errors(fast, exact, fb.prim)
        omega = _omega_max(geo, cam, fb.prim)
        k = 2.0 if args.specular == "phong" else 0.5
        n = float(mats.shininess[0])
        bound = float(np.max(mats.ks) * np.max(lts.dir_intensity)) * min(1.0, n * k * omega ** 3)
        taylor.append({"level": level, "omega_max": omega, "rmse": rmse, "max_error": emax,
                       "bound": bound})

    print(f"\nfast Phong vs Phong: {CONFIG.name} at {args.size}x{args.size}, specular "
          f"{args.specular}, {numba.get_num_threads()} threads, median of {args.repeat}")
    print(f"{'level':>5} {'faces':>7} {'set up':>7} {'px/run':>7} {'Phong ms':>9} "
          f"{'fast ms':>8} {'fast/Phong':>10} {'RMSE':>9} {'max err':>9}")
    for r in rows:
        print(f"{r['level']:>5} {r['faces']:>7} {r['triangles_set_up']:>7} "
              f"{r['samples_per_run']:>7.1f} {r['phong_ms']:>9.2f} {r['fast_phong_ms']:>8.2f} "
              f"{r['ratio']:>10.2f} {r['rmse']:>9.2e} {r['max_error']:>9.2e}")
    print("\nthe Taylor expansion alone (orthographic camera, parallel light):")
    print(f"{'level':>5} {'omega':>7} {'RMSE':>9} {'max err':>9} {'bound':>9} "
          f"{'RMSE ratio':>10}")
    for i, r in enumerate(taylor):
        ratio = f"{taylor[i - 1]['rmse'] / r['rmse']:10.1f}" if i else f"{'':>10}"
        print(f"{r['level']:>5} {r['omega_max']:>7.3f} {r['rmse']:>9.2e} "
              f"{r['max_error']:>9.2e} {r['bound']:>9.2e} {ratio}")

    OUT.parent.mkdir(parents=True, exist_ok=True)
    record = {"command": "python -m benchmarks.fast_phong " + " ".join(sys.argv[1:] if argv is None
                                                                      else argv),
              "config": str(CONFIG.relative_to(ROOT)), "size": args.size,
              "specular": args.specular, "repeat": args.repeat,
              "threads": numba.get_num_threads(), "cpus": os.cpu_count(),
              "machine": platform.machine(), "python": platform.python_version(),
              "numba": numba.__version__, "by_level": rows, "taylor_only": taylor}
    OUT.write_text(json.dumps(record, indent=2) + "\n")
    print(f"\nwrote {OUT.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
