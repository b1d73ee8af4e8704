"""Every visible-surface method against the depth buffer, timed in the same run.

For each scene (1024x1024): the visibility stage alone (back-face pre-pass as the plan
decides it, then the method), timed by :func:`renderlab.timing.measure` (one untimed call,
then N timed: median and min-max), its ratio to the depth buffer's median measured in the
same run, and the fraction of samples whose visible face equals the depth buffer's. The
methods are the registry's (every one but ``backface_only``, culling alone), each at 1
sample, plus the depth buffer and the A-buffer at 8. Prints; asserts nothing.

    python -m benchmarks.visibility_methods [--repeat N] [--skip-1m]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import renderlab
from renderlab.config.loader import scene_dir
from renderlab.culling import cull_objects
from renderlab.scene.build import build_geometry
from renderlab.scene.camera import camera_from_config
from renderlab.registry import VISIBILITY
from renderlab.timing import measure
from renderlab.visibility.backface import front_facing

ROOT = Path(__file__).resolve().parent.parent
SCENES = {"sphere-20k": ROOT / "configs/bench/sphere-20k.yaml",
          "sphere-1m": ROOT / "configs/bench/sphere-1m.yaml",
          "layers (50 quads)": ROOT / "configs/bench/layers.yaml"}


def runs() -> list:
    """(method, samples) pairs: every solving method at 1 sample, then 8 samples for the
    depth buffer and the A-buffer (the one that resolves sub-pixel coverage itself)."""
    one = [(n, 1) for n in VISIBILITY.names() if "culling" not in VISIBILITY[n].needs]
    return one + [("zbuffer", 8), ("abuffer", 8)]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--skip-1m", action="store_true", help="leave out the 1.3M-triangle sphere")
    args = p.parse_args(argv)
    for label, path in SCENES.items():
        if args.skip_1m and "1m" in label:
            continue
        scene = renderlab.load_scene(path)
        geo = build_geometry(scene, scene_dir(scene))
        cam = camera_from_config(scene.camera, scene.image.width, scene.image.height)
        culled = cull_objects(geo, cam.eye, scene.render.backface_culling, cam)
        mask = (front_facing(geo, cam) | ~culled[geo.face_object]) if culled.any() else None
        print(f"\n{label}: {geo.n_faces:,} triangles, {cam.width}x{cam.height}, "
              f"culling {'on' if mask is not None else 'off'}, median (min-max) of "
              f"{args.repeat}")
        base = {}
        for method, samples in runs():
            frags, spread, _ = measure(lambda: VISIBILITY[method](geo, cam, mask, samples),
                                       repeat=args.repeat)
            t = spread.median
            if method == "zbuffer":
                base[samples] = (t, frags.prim)
            bt, bprim = base[samples]
            agree = float(np.mean(frags.prim == bprim))
            print(f"  {method:<17} S={samples:<2} {t * 1e3:9.1f} ms ({spread.min * 1e3:.1f}-"
                  f"{spread.max * 1e3:.1f})   x{t / bt:5.2f} of zbuffer S={samples}   "
                  f"same visible face on {agree:.6f} of samples")


if __name__ == "__main__":
    main()
