"""Peak memory of the A-buffer on a scene of high depth complexity (not a test).

    .venv/bin/python -m benchmarks.abuffer_memory [--size 1024] [--samples 1 4]

50 opaque and 5 half-transparent full-screen quads (depth complexity 55, submitted in a
random order) at ``size`` x ``size``, orthographic. Each case runs in a fresh process:
after a small warm-up render (kernels loaded), one call of the A-buffer's visibility stage
(its kernel, which drops hidden fragments while it builds the lists). Prints the growth of
the peak RSS (``resource.getrusage``) over the call, the fragments built and kept, the
peak fragment storage (``stats["peak_fragments"]``), what storing every fragment built
would take (20 bytes each: triangle, depth, mask) and the time. Asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import numpy as np


def _scene(w, h, n_opaque=50, n_transparent=5, seed=1):
    from renderlab.config.loader import scene_from_dict

    def quad(z):
        return {"type": "polygons", "faces": [[0, 1, 2, 3]],
                "vertices": [[-9, -9, z], [9, -9, z], [9, 9, z], [-9, 9, z]]}

    mats, objs = {}, []
    for k in range(n_opaque + n_transparent):       # the transparent quads are nearest
        mats[f"m{k}"] = {"kd": 0.5, "opacity": 0.5 if k >= n_opaque else 1.0}
        objs.append({"name": f"q{k}", "shape": quad(float(k)), "material": f"m{k}"})
    objs = [objs[i] for i in np.random.default_rng(seed).permutation(len(objs))]
    return scene_from_dict({
        "image": {"width": w, "height": h},
        "camera": {"type": "orthographic", "origin": [0, 0, 100], "target": [0, 0, 0],
                   "height": 3},
        "materials": mats, "objects": objs,
        "lights": [{"type": "ambient", "intensity": 1.0}], "render": {"visibility": "abuffer"}})


def _child(size, samples):
    from renderlab.scene.build import build_geometry
    from renderlab.scene.camera import camera_from_config
    from renderlab.scene.lights import material_table
    from renderlab.visibility.abuffer import abuffer

    def setup(n):
        sc = _scene(n, n)
        g = build_geometry(sc, None)
        op = material_table(sc.materials, g.material_names).opacity[g.face_material]
        return g, camera_from_config(sc.camera, n, n), op

    g, cam, op = setup(64)
    abuffer(g, cam, None, samples, op)       # load the kernels
    g, cam, op = setup(size)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    s = abuffer(g, cam, None, samples, op).stats
    dt = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"rss_growth_mb": (after - before) / 1024, "seconds": dt,
                      "built": s["fragments_built"], "kept": s["fragments"],
                      "peak_fragments": s["peak_fragments"]}))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=1024)
    p.add_argument("--samples", type=int, nargs="+", default=[1, 4])
    p.add_argument("--child", nargs=2, type=int, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        _child(*args.child)
        return
    print(f"50 opaque + 5 transparent full-screen quads, {args.size}x{args.size}")
    for samples in args.samples:
        out = subprocess.run([sys.executable, "-m", "benchmarks.abuffer_memory", "--child",
                              str(args.size), str(samples)],
                             capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"  S={samples:<2} peak RSS +{r['rss_growth_mb']:7.0f} MB  "
              f"peak fragments {r['peak_fragments']:>11,}  built {r['built']:>11,} "
              f"({r['built'] * 20 / 2**20:.0f} MB if all stored)  kept {r['kept']:>10,}  "
              f"{r['seconds'] * 1e3:8.0f} ms")


if __name__ == "__main__":
    main()
