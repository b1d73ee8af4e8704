"""A second measurement of the samples sweep's points, to hold the report's numbers against.

Its own loops, not :mod:`renderlab.timing`'s or the report's: renderlab's
``renderlab.render`` and Mitsuba's ``mi.render`` (the textbook integrator, ``llvm_ad_rgb``
when it works, 2 threads), each called once untimed and then ``--repeat`` times; prints the
medians, one line each, then as one JSON line. Compare them with ``make report``'s table for ``samples``: they should
agree within about 25 %. Asserts nothing.

    .venv/bin/python -m benchmarks.time_error_check [--repeat 7]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "configs/experiments/samples.yaml"


def _median(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=7)
    args = p.parse_args(argv)
    import renderlab
    from renderlab.config.loader import load_scene

    out = {}
    for v in ("zbuffer", "abuffer"):
        for s in (1, 4, 16):
            scene = load_scene(SCENE, [f"render.visibility={v}", f"render.samples={s}",
                                       "sweep=null"])
            out[f"visibility={v},samples={s}"] = _median(lambda: renderlab.render(scene),
                                                         args.repeat)
    from renderlab.reference.render import ReferenceJob, load_job_scene
    from renderlab.reference.variant import import_mitsuba, resolve_variant
    from renderlab.scene.build import build_geometry
    from renderlab.scene.camera import camera_from_config

    scene = load_scene(SCENE, ["sweep=null"])
    geometry = build_geometry(scene, scene.base_dir)
    mi = import_mitsuba(resolve_variant("auto"))
    import drjit as dr

    dr.set_thread_count(2)
    job = ReferenceJob(scene=scene, geometry=geometry, variant=mi.variant(), kind="textbook",
                       spp=1, aovs=False)
    camera = camera_from_config(scene.camera, scene.image.width, scene.image.height, geometry)
    mscene, integrator, _ = load_job_scene(mi, job, camera, 1)
    seed = [0]

    def mitsuba(spp):
        seed[0] += 1
        np.asarray(mi.render(mscene, integrator=integrator, spp=spp, seed=seed[0]))

    for spp in (1, 4, 16, 64, 256):
        out[f"mitsuba {spp} spp"] = _median(lambda: mitsuba(spp), args.repeat)
    for k, v in out.items():
        print(f"{k:<32} {v * 1e3:9.2f} ms")
    print(json.dumps({"median_ms": {k: round(v * 1e3, 3) for k, v in out.items()}}))


if __name__ == "__main__":
    main()
