"""Timing of the visibility stage (not a test): zbuffer at 1024x1024 on icospheres.

Prints the median wall time after warm-up, with and without a back-face mask.

    python -m benchmarks.zbuffer_time [--repeat N] [--size 1024] [--levels 5 8]
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from renderlab.scene.shapes.icosphere import icosphere
from renderlab.visibility import METHODS
from renderlab.visibility.backface import front_facing
from tests.helpers import look_at, mesh


def median_ms(fn, repeat):
    """Median and minimum wall time (ms) of ``fn()`` after two warm-up calls."""
    fn()
    fn()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts)), 1e3 * float(np.min(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--levels", type=int, nargs="*", default=[5, 8])
    args = ap.parse_args()
    cam = look_at((0.0, 0.0, 3.0), (0.0, 0.0, 0.0), fov=45.0, width=args.size,
                  height=args.size)
    zb = METHODS["zbuffer"]
    for level in args.levels:
        v, f, _ = icosphere(level)
        g = mesh(v, f)
        mask = front_facing(g, cam)
        t_none = median_ms(lambda: zb(g, cam, None, 1), args.repeat)
        t_mask = median_ms(lambda: zb(g, cam, mask, 1), args.repeat)
        t_ff = median_ms(lambda: front_facing(g, cam), args.repeat)
        st = zb(g, cam, mask, 1).stats
        print(f"{g.n_faces:>8} faces {args.size}x{args.size} ({numba.get_num_threads()} threads), "
              f"median (min) ms: zbuffer no culling {t_none[0]:6.1f} ({t_none[1]:6.1f}), "
              f"with front_mask {t_mask[0]:6.1f} ({t_mask[1]:6.1f}), "
              f"front_facing {t_ff[0]:5.1f} ({t_ff[1]:5.1f}); "
              f"visible samples {st['samples_visible']}")


if __name__ == "__main__":
    main()
