"""Mitsuba's time-against-error curve, measured as Mitsuba's own users would run it.

A comparison is only as honest as its anchor at its best, so the curve is measured the way
someone timing Mitsuba on purpose would:

- one worker process loads the scene once, in the fastest variant that works here
  (``llvm_ad_rgb`` where LLVM >= 16 is found, else ``scalar_rgb``;
  :func:`renderlab.reference.variant.resolve_variant`) and with the same thread count as
  renderlab's render (``drjit.set_thread_count``);
- one warm-up render compiles the kernels; then, at each sample count (1, 4, 16, 64, 256
  by default), one more untimed render (a new sample count may trace a new kernel) and
  ``repeat`` timed renders, each with its own seed, of which the median and min-max are
  kept. The time is the ``mi.render`` call alone, its image brought to the host
  (``numpy.asarray``) included and nothing else;
- each image is scored against one *high* reference (:func:`high_reference`): the same
  scene and integrator at 16x the curve's top sample count (4096 spp by default), cached
  like any reference, so no point is ever scored against itself. That reference's own
  noise (:func:`noise_floor`) is the floor below which no error can be read.

Nothing is cached about the curve itself: its times belong to this machine, now.
"""

from __future__ import annotations

import math
import os
import pickle
import sys
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["CURVE_SPP", "HIGH_FACTOR", "high_reference", "measure_curve", "score_curve",
           "noise_floor", "CurveJob"]

#: Mitsuba's sample counts on the curve.
CURVE_SPP = (1, 4, 16, 64, 256)

#: The high reference has at least this many times the curve's top sample count.
HIGH_FACTOR = 16

#: Seconds one curve worker may run.
CURVE_TIMEOUT = 3600


def high_reference(scene, geometry, root="references", top_spp: int = max(CURVE_SPP), *,
                   timeout: float | None = None):
    """The reference the curve and renderlab's points are scored against: ``scene``'s
    own reference (kind, variant, integrator) at ``max(scene.reference.spp, 16 *
    top_spp)`` samples per pixel, made or found in ``root/<scene name>-<spp>spp/``.

    Returns
    -------
    renderlab.reference.cache.ReferenceResult
    """
    from renderlab.reference.cache import make_reference

    spp = max(int(scene.reference.spp), HIGH_FACTOR * int(top_spp))
    high = scene.model_copy(update={"reference": scene.reference.model_copy(
        update={"spp": spp})})
    return make_reference(high, geometry, root, name=f"{scene.name}-{spp}spp",
                          timeout=timeout)


def noise_floor(ref) -> float:
    """The RMSE a reference has against the truth it estimates: the root mean square of its
    per-pixel standard error (its independent batches give it). An error below this
    cannot be read against it."""
    err = np.asarray(ref.stderr, np.float64)
    return float(np.sqrt(np.mean(err * err))) if err.size else 0.0


@dataclass(frozen=True)
class CurveJob:
    """What the curve worker needs (pickled to the child).

    Attributes
    ----------
    scene : renderlab.config.schema.Scene
    geometry : renderlab.scene.geometry.Geometry
    variant : str
        Resolved (:func:`renderlab.reference.variant.resolve_variant`).
    spps : tuple of int
        Perfect squares (the stratified sampler's counts).
    repeat : int
        Timed renders per sample count.
    threads : int or None
        drjit's thread count; None keeps drjit's default (every core).
    """

    scene: object
    geometry: object
    variant: str
    spps: tuple
    repeat: int
    threads: int | None


def measure_curve(scene, geometry, spps=CURVE_SPP, *, repeat: int | None = None,
                  threads: int | None = None, variant: str = "auto",
                  timeout: float = CURVE_TIMEOUT) -> dict:
    """Time Mitsuba's render of ``scene`` at each of ``spps`` in one warm worker process.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
        Rendered with ``scene.reference.kind``'s integrator (the textbook one unless
        ``physical`` or ``direct``, Mitsuba's ``path``), as its reference is.
    geometry : renderlab.scene.geometry.Geometry
    spps : sequence of int
        Sample counts; each must be a perfect square.
    repeat : int, optional
        Timed renders per count (default :data:`renderlab.timing.DEFAULT_REPEAT`).
    threads : int, optional
        Threads Mitsuba may use; pass renderlab's (``renderlab.timing.threads()``).
    variant : str
        ``"auto"`` (the fastest that works) or a variant name.

    Returns
    -------
    dict
        ``variant``, ``threads`` (what drjit ran with), ``seconds`` (``import``, ``load``,
        ``warmup``, ``worker``) and ``points``: per sample count ``{"spp", "time"
        (renderlab.timing.Spread), "first_s", "images": (repeat, H, W, 3) float32}``.
    """
    from renderlab.reference.render import run_worker
    from renderlab.reference.variant import resolve_variant
    from renderlab.timing import DEFAULT_REPEAT

    spps = tuple(int(s) for s in spps)
    bad = [s for s in spps if s < 1 or math.isqrt(s) ** 2 != s]
    if bad:
        raise ValueError(f"Mitsuba's curve needs perfect-square sample counts (the "
                         f"stratified sampler's); got {bad}")
    job = CurveJob(scene=scene, geometry=geometry, variant=resolve_variant(variant),
                   spps=spps, repeat=max(1, int(repeat or DEFAULT_REPEAT)),
                   threads=int(threads) if threads else None)
    def read(out_path):
        with open(out_path, "rb") as f:
            return pickle.load(f)

    out, wall = run_worker("renderlab.reference.curve", job, read, timeout,
                           "Mitsuba curve worker")
    out["seconds"]["worker"] = wall
    return out


def score_curve(measured: dict, ref) -> list[dict]:
    """Each curve point's time and errors against ``ref`` (the high reference).

    Returns
    -------
    list of dict
        In spp order: ``spp``, ``time`` (``median_s``, ``min_s``, ``max_s``, ``n``),
        ``first_s`` and for each of ``rmse``, ``relmse``, ``flip`` ``{"median", "min",
        "max"}`` over the repeats' images.
    """
    from renderlab.metrics.image import flip, relmse, rmse

    scored = []
    for p in measured["points"]:
        errs = {"rmse": [], "relmse": [], "flip": []}
        for img in p["images"]:
            errs["rmse"].append(rmse(img, ref.rgb))
            errs["relmse"].append(relmse(img, ref.rgb))
            errs["flip"].append(flip(img, ref.rgb))
        t = p["time"]
        entry = {"spp": p["spp"], "time": {"median_s": t.median, "min_s": t.min,
                                           "max_s": t.max, "n": t.n},
                 "first_s": p["first_s"]}
        for m, v in errs.items():
            entry[m] = {"median": float(np.median(v)), "min": float(np.min(v)),
                        "max": float(np.max(v))}
        scored.append(entry)
    return scored


# --------------------------------------------------------------------------- the child
def _measure_child(job: CurveJob) -> dict:
    from renderlab.reference.render import ReferenceJob, _aov_pass, composite, cue_depth, \
        load_job_scene
    from renderlab.reference.variant import import_mitsuba
    from renderlab.scene.camera import camera_from_config
    from renderlab.timing import measure

    t0 = time.perf_counter()
    mi = import_mitsuba(job.variant)
    import drjit as dr

    if job.threads:
        dr.set_thread_count(job.threads)
    t_import = time.perf_counter() - t0
    scene = job.scene
    ref_job = ReferenceJob(scene=scene, geometry=job.geometry, variant=job.variant,
                           kind=scene.reference.kind, spp=job.spps[0], aovs=False)
    camera = camera_from_config(scene.camera, scene.image.width, scene.image.height,
                                job.geometry)
    mscene, integ, _ = load_job_scene(mi, ref_job, camera, job.spps[0])
    t_load = time.perf_counter() - t0 - t_import
    seed = [0]

    def render(spp):
        def call():
            seed[0] += 1
            return np.asarray(mi.render(mscene, integrator=integ, spp=spp, seed=seed[0]))
        return call

    t1 = time.perf_counter()
    render(job.spps[0])()
    t_warm = time.perf_counter() - t1
    cue = scene.render.depth_cue
    depth = None
    if cue is not None:  # applied after the timing, as the reference applies it
        depth = _aov_pass(mi, ref_job, camera)["depth"]
    points = []
    for spp in job.spps:
        images = []

        def keep(call=render(spp)):
            img = call()
            images.append(img)
            return img

        _, spread, first = measure(keep, job.repeat, warmup=1)
        del images[0]  # the untimed call's
        out = []
        for img in images:
            rgb, alpha = composite(ref_job, img)
            if cue is not None:
                from renderlab.color.depth_cue import apply_depth_cue

                rgb = apply_depth_cue(rgb, cue_depth(depth, alpha), scene.image.background,
                                      cue)
            out.append(rgb.astype(np.float32))
        points.append({"spp": spp, "time": spread, "first_s": first,
                       "images": np.stack(out)})
    return {"variant": mi.variant(), "threads": int(dr.thread_count()),
            "points": points,
            "seconds": {"import": t_import, "load": t_load, "warmup": t_warm}}


def _child_main(job_path: str, out_path: str) -> int:
    with open(job_path, "rb") as f:
        job = pickle.load(f)
    out = _measure_child(job)
    tmp = out_path + ".tmp"
    with open(tmp, "wb") as f:
        pickle.dump(out, f)
    os.replace(tmp, out_path)
    return 0


if __name__ == "__main__":
    raise SystemExit(_child_main(sys.argv[1], sys.argv[2]))
