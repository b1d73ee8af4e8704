"""Geometry stage timings (prints figures; not a test, nothing asserted).

Reports the best and median wall time, and the best CPU time, of the primitive builder
alone and of ``build_geometry`` (smooth and faceted) for icospheres of levels 5 and 8, and
of merging an STL-like triangle soup (every triangle with its own three vertices).

    python -m benchmarks.geometry_time [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

from renderlab.scene.build import build_geometry
from renderlab.scene.normals import merge_vertices
from renderlab.scene.shapes import icosphere
from tests.helpers import make_scene


def timed(fn, repeat):
    fn()                                                     # warm-up: numba cache, pages
    wall, cpu = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return min(wall), statistics.median(wall), min(cpu)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    print(f"{'case':44s} {'faces':>9s} {'best s':>8s} {'median s':>9s} {'cpu s':>7s}")
    for level in (5, 8):
        n = 20 * 4 ** level
        best, med, cpu = timed(lambda: icosphere(level), args.repeat)
        print(f"{f'icosphere({level}) builder':44s} {n:9d} {best:8.3f} {med:9.3f} {cpu:7.3f}")
        for smooth in (True, False):
            s = make_scene({"shape": {"type": "sphere", "subdivisions": level},
                            "smooth": smooth})
            best, med, cpu = timed(lambda: build_geometry(s), args.repeat)
            label = f"build_geometry level {level} {'smooth' if smooth else 'faceted'}"
            print(f"{label:44s} {n:9d} {best:8.3f} {med:9.3f} {cpu:7.3f}")
    v, f, _ = icosphere(7)
    soup = v[f.ravel()]
    best, med, cpu = timed(lambda: merge_vertices(soup), args.repeat)
    label = f"merge_vertices, soup of {len(soup)} vertices"
    print(f"{label:44s} {len(f):9d} {best:8.3f} {med:9.3f} {cpu:7.3f}")


if __name__ == "__main__":
    main()
