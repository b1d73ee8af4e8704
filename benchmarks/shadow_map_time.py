"""Timing of shadow maps: building them, and looking up a million points (not a test).

    NUMBA_NUM_THREADS=1 .venv/bin/python -m benchmarks.shadow_map_time [--sizes 1024 2048]

A sphere (subdivisions 6, 81,920 triangles) over a 24 x 24 plane, a point light above
it. For each map size: building (a new :class:`ShadowMaps` and its six cube faces, or the
directional light's one map) and looking up 1M random floor points, pcf 1 and 3; warm
(one untimed call), median and range of ``--repeat`` (:func:`renderlab.timing.measure`).
Prints one JSON line per figure. Asserts nothing.
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024, 2048])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)

    from renderlab.config.schema import Scene
    from renderlab.scene.build import build_geometry
    from renderlab.shadows.shadow_map import ShadowMaps
    from renderlab.timing import measure, threads

    scene = Scene.model_validate({
        "image": {"width": 8, "height": 8}, "materials": {"m": {}},
        "camera": {"origin": [0, 3, 10], "target": [0, 0, 0]},
        "objects": [{"shape": {"type": "plane", "size": [24, 24]}, "material": "m"},
                    {"shape": {"type": "sphere", "subdivisions": 6}, "material": "m",
                     "transform": {"translate": [0, 2, 0]}}]})
    geometry = build_geometry(scene)
    rng = np.random.default_rng(0)
    pts = np.zeros((args.points, 3))
    pts[:, [0, 2]] = rng.uniform(-6, 6, (args.points, 2))
    normals = np.tile([0.0, 1.0, 0.0], (args.points, 1))
    light, direction = np.array([0.0, 5.0, 0.0]), np.array([0.3, -1.0, 0.2])
    for size in args.sizes:
        for kind in ("point", "directional"):
            def build():
                sm = ShadowMaps(geometry, size, 1)
                if kind == "point":
                    sm.point(light, pts[:1], normals[:1])
                else:
                    sm.directional(direction, pts[:1], normals[:1])
                return sm
            sm, spread, _ = measure(build, repeat=args.repeat)
            print(json.dumps({"size": size, "light": kind, "what": "build",
                              "maps": sm.stats["maps_rendered"], "faces": int(geometry.n_faces),
                              "threads": threads(), **spread.as_dict()}))
            for pcf in (1, 3):
                sm.pcf = pcf
                look = ((lambda: sm.point(light, pts, normals)) if kind == "point" else
                        (lambda: sm.directional(direction, pts, normals)))
                vis, spread, _ = measure(look, repeat=args.repeat)
                print(json.dumps({"size": size, "light": kind, "what": "lookup",
                                  "pcf": pcf, "points": args.points,
                                  "shadowed": round(float(1 - vis.mean()), 4),
                                  "threads": threads(), **spread.as_dict()}))


if __name__ == "__main__":
    main()
