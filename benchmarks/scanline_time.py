"""Visibility time of the scan-line method against the depth buffer, measured in one run.

Scenes: configs/bench/sphere-20k.yaml (1024x1024, 20,480 triangles; with and without
back-face culling) and a high depth-complexity scene (50 large overlapping quads at
different depths, 1024x1024). Median of ``--repeat`` runs after a warm-up; prints the
ratio scanline / zbuffer and the scan-line method's counters. Nothing here asserts a time.

    python -m benchmarks.scanline_time [--repeat N] [--samples S]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import renderlab
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import CameraModel, camera_from_config
from renderlab.scene.geometry import Geometry
from renderlab.visibility.backface import front_facing
from renderlab.visibility.scanline import scanline
from renderlab.visibility.zbuffer import zbuffer

ROOT = Path(__file__).resolve().parent.parent


def _quads(n: int = 50, size: int = 1024, seed: int = 1):
    """``n`` large overlapping screen-aligned-ish quads at different depths (orthographic)."""
    rng = np.random.default_rng(seed)
    vs, fs = [], []
    for k in range(n):
        cx, cy = rng.uniform(0.35, 0.65, 2) * size
        hw, hh = rng.uniform(0.3, 0.45, 2) * size
        z = -1.0 - 80.0 * rng.random()
        tilt = rng.uniform(-0.02, 0.02, 2)
        pts = np.array([[cx - hw, cy - hh], [cx + hw, cy - hh], [cx + hw, cy + hh],
                        [cx - hw, cy + hh]])
        v = np.empty((4, 3))
        v[:, 0] = pts[:, 0] - size / 2
        v[:, 1] = size / 2 - pts[:, 1]
        v[:, 2] = z + tilt[0] * (pts[:, 0] - cx) + tilt[1] * (pts[:, 1] - cy)
        vs.append(v)
        fs.append(np.array([[0, 1, 2], [0, 2, 3]]) + 4 * k)
    v = np.vstack(vs)
    f = np.vstack(fs).astype(np.int32)
    nf = len(f)
    nrm = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    g = Geometry(vertices=v, normals=np.zeros_like(v), faces=f, face_normals=nrm,
                 face_object=np.zeros(nf, np.int32), face_material=np.zeros(nf, np.int32),
                 face_polygon=np.arange(nf, dtype=np.int32),
                 polygon_centroids=v[f].mean(axis=1), polygon_normals=nrm,
                 object_names=("quads",), object_closed=np.array([False]),
                 object_smooth=np.array([False]), material_names=("m",))
    cam = CameraModel(kind="orthographic", eye=np.array([0.0, 0.0, 10.0]),
                      forward=np.array([0.0, 0.0, -1.0]), right=np.array([1.0, 0.0, 0.0]),
                      up=np.array([0.0, 1.0, 0.0]), width=size, height=size,
                      half_width=size / 2.0, half_height=size / 2.0, near=0.5, far=200.0)
    return g, cam


def _time(fn, args, repeat):
    fn(*args)  # warm-up (compile, caches)
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", type=int, default=1)
    args = ap.parse_args(argv)

    scene = renderlab.load_scene(ROOT / "configs/bench/sphere-20k.yaml")
    g = build_geometry(scene, ROOT / "configs/bench")
    cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
    cases = [("sphere-20k (all faces)", g, cam, None),
             ("sphere-20k (back faces culled)", g, cam, front_facing(g, cam))]
    gq, cq = _quads()
    cases.append(("50 overlapping quads", gq, cq, None))
    for name, geo, camera, mask in cases:
        tz, ref = _time(zbuffer, (geo, camera, mask, args.samples), args.repeat)
        ts, fb = _time(scanline, (geo, camera, mask, args.samples), args.repeat)
        same = bool(np.array_equal(ref.prim, fb.prim))
        st = fb.stats
        print(f"{name}: {camera.width}x{camera.height} S={args.samples} "
              f"faces={len(geo.faces)}  zbuffer {1e3 * tz:.1f} ms  scanline {1e3 * ts:.1f} ms"
              f"  ratio scanline/zbuffer {ts / tz:.2f}  prim equal: {same}")
        print(f"    covered={st['samples_covered']} depth_evaluations="
              f"{st['depth_evaluations']} saved={st['depth_evaluations_saved']} "
              f"rechecks={st['depth_rechecks']} spans={st['spans']} ael_max={st['ael_max']}")


if __name__ == "__main__":
    main()
