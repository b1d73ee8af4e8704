"""Render one reference job in its own worker process.

Mitsuba's memory grows when many scenes are loaded in one process and JIT variants can
stall over many small scenes, so :func:`render_job` starts a fresh interpreter
(``python -m renderlab.reference.worker JOB OUT``) per job; the child sets
``DRJIT_LIBLLVM_PATH`` before importing Mitsuba, renders, and writes its arrays as ``.npz``.

A job renders ``batches`` independent stratified images (seeds 0..B-1) and averages them;
the spread of the batch means gives the per-pixel standard error. The background is
composited with the box-filtered coverage: ``rgb + (1 - alpha) * background``. The AOV
pass casts one un-jittered ray through each pixel centre.

With ``render.depth_cue`` set, the composited image (and its standard error) goes through
the same :func:`renderlab.color.depth_cue.apply_depth_cue` as renderlab's own render, with
the reference's own depth: the textbook z = (position - eye) . forward at the pixel centre
(:func:`cue_depth`), so the AOV pass always runs then.
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from renderlab.config.schema import PATH_TRACED_KINDS
from renderlab.errors import RenderlabError

__all__ = ["ReferenceJob", "render_job", "batch_plan", "run_job", "cue_depth",
           "load_job_scene", "composite", "path_depth"]

#: The path depth of ``kind: direct``: the camera ray's hit and one light-sampling step
#: (Mitsuba counts the emitter the camera sees as depth 1).
DIRECT_DEPTH = 2

#: Seconds one worker may run before it is stopped.
WORKER_TIMEOUT = 3600


@dataclass(frozen=True)
class ReferenceJob:
    """Everything the worker needs (pickled to the child).

    Attributes
    ----------
    scene : renderlab.config.schema.Scene
    geometry : renderlab.scene.geometry.Geometry
    variant : {"llvm_ad_rgb", "scalar_rgb"}
        Already resolved (``variant.resolve_variant``).
    kind : {"textbook", "analytic", "physical", "direct"}
    spp : int
        Samples per pixel wanted (rounded, see :func:`batch_plan`).
    pixel_centres : bool
        One un-jittered pixel-centre ray per pixel instead of ``spp`` (exact, for tests).
    aovs : bool
        Also run the AOV pass.
    """

    scene: object
    geometry: object
    variant: str
    kind: str
    spp: int
    pixel_centres: bool = False
    aovs: bool = True


def batch_plan(spp: int) -> tuple[int, int]:
    """(batches, spp per batch): per-batch counts are perfect squares (stratified sampler).

    Prefers 16, then 8, 4, 2 batches of at least 4 samples each; otherwise one batch of the
    nearest square count. The product is the spp actually rendered.
    """
    for b in (16, 8, 4, 2):
        s = spp // b
        if spp % b == 0 and s >= 4 and math.isqrt(s) ** 2 == s:
            return b, s
    root = max(1, round(math.sqrt(spp)))
    return 1, root * root


def path_depth(job: ReferenceJob) -> int:
    """The ``path`` integrator's ``max_depth`` for a path-traced ``job``."""
    return DIRECT_DEPTH if job.kind == "direct" else int(job.scene.reference.max_depth)


def cue_depth(depth, alpha) -> np.ndarray:
    """The depth the reference's depth cue reads: the pixel-centre depth, and where the
    centre ray misses but part of the pixel is covered (an edge pixel, alpha > 0), the
    nearest finite depth of its 3 x 3 neighbours: renderlab cues such a pixel by its
    nearest covered sample, and its surface part must not take the background's factor."""
    d = np.asarray(depth, np.float64)
    fill = ~np.isfinite(d) & (np.asarray(alpha) > 0)
    if not fill.any():
        return d
    pad = np.pad(d, 1, constant_values=np.inf)
    h, w = d.shape
    near = np.min([pad[i:i + h, j:j + w] for i in range(3) for j in range(3)], axis=0)
    return np.where(fill, near, d)


# --------------------------------------------------------------------------- the child
def _aov_pass(mi, job, camera) -> dict:
    """Position, depth (along forward), normals and object id at the pixel centres."""
    from renderlab.reference.convert import scene_dict
    from renderlab.reference.textbook_integrator import object_index_of_id
    import drjit as dr

    d, _ = scene_dict(mi, job.scene, job.geometry, camera, kind=job.kind, pixel_centres=True,
                      emitters=False)
    mscene = mi.load_dict(d)
    integ = mi.load_dict({"type": "aov",
                          "aovs": "pp:position,gn:geo_normal,sn:sh_normal,si:shape_index"})
    img = np.asarray(mi.render(mscene, integrator=integ, spp=1), np.float64)
    names = integ.aov_names()
    ch = {n: img[..., k] for k, n in enumerate(names)}
    pos = np.stack([ch["pp.X"], ch["pp.Y"], ch["pp.Z"]], -1)
    gn = np.stack([ch["gn.X"], ch["gn.Y"], ch["gn.Z"]], -1)
    sn = np.stack([ch["sn.X"], ch["sn.Y"], ch["sn.Z"]], -1)
    index = np.rint(ch["si.I"]).astype(np.int64)
    # shape_index: a registry id in JIT variants, 1 + position in scene.shapes() in scalar
    lut = {}
    for k, s in enumerate(mscene.shapes()):
        key = (int(dr.reinterpret_array(mi.UInt32, mi.ShapePtr(s))[0])
               if mi.variant().startswith(("llvm", "cuda")) else k + 1)
        lut[key] = object_index_of_id(s.id())
    obj = np.full(index.shape, -1, np.int32)
    for key, o in lut.items():
        obj[index == key] = o
    hit = obj >= 0
    depth = np.where(hit, (pos - camera.eye) @ camera.forward, np.inf)
    return {"position": pos, "geo_normal": gn, "normal": sn, "object_id": obj, "depth": depth}


def load_job_scene(mi, job: ReferenceJob, camera, spp: int):
    """Load ``job``'s scene and integrator into Mitsuba once.

    Returns
    -------
    mscene : mitsuba.Scene
    integrator : mitsuba.Integrator
        The textbook integrator (``kind`` textbook or analytic) or ``path``
        (:func:`path_depth`).
    parts : dict
        ``analytic`` / ``mesh``: the objects Mitsuba sees as true shapes and as meshes.
    """
    from renderlab.reference.convert import scene_dict, shows_emitters, textbook_setup
    from renderlab.reference.textbook_integrator import make_integrator

    d, parts = scene_dict(mi, job.scene, job.geometry, camera, kind=job.kind, spp=spp,
                          pixel_centres=job.pixel_centres)
    mscene = mi.load_dict(d)
    if job.kind in PATH_TRACED_KINDS:
        integ = mi.load_dict({"type": "path", "max_depth": path_depth(job),
                              "hide_emitters": not shows_emitters(job.scene, job.kind)})
    else:
        integ = make_integrator(mscene, textbook_setup(job.scene, job.geometry))
    return mscene, integ, parts


def composite(job: ReferenceJob, image) -> tuple[np.ndarray, np.ndarray]:
    """A rendered film over the scene's background.

    Parameters
    ----------
    image : (H, W, C) Mitsuba tensor or array
        The film ``mi.render`` returns: RGBA, and for the textbook integrator a fifth
        channel, its ``coverage`` AOV (the box-filtered alpha through transparent
        surfaces), which is the alpha used.

    Returns
    -------
    rgb : (H, W, 3) float64
        ``rgb + (1 - alpha) * background``.
    alpha : (H, W) float64
    """
    img = np.asarray(image, np.float64)
    alpha = img[..., 3] if job.kind in PATH_TRACED_KINDS else img[..., 4]
    bg = np.asarray(job.scene.image.background, np.float64)
    return img[..., :3] + (1.0 - alpha[..., None]) * bg, alpha


def _render_child(job: ReferenceJob) -> dict:
    from renderlab.metrics.visibility import terminator_mask
    from renderlab.reference.variant import import_mitsuba
    from renderlab.scene.camera import camera_from_config

    t0 = time.perf_counter()
    mi = import_mitsuba(job.variant)
    t_import = time.perf_counter() - t0
    scene = job.scene
    camera = camera_from_config(scene.camera, scene.image.width, scene.image.height,
                                job.geometry)  # camera.fit frames the same geometry
    batches, per = (1, 1) if job.pixel_centres else batch_plan(job.spp)
    mscene, integ, parts = load_job_scene(mi, job, camera, per)
    t_load = time.perf_counter() - t0 - t_import
    images, alphas = [], []
    for b in range(batches):
        rgb, alpha = composite(job, mi.render(mscene, integrator=integ, spp=per, seed=b))
        images.append(rgb)
        alphas.append(alpha)
    t_render = time.perf_counter() - t0 - t_import - t_load
    stack = np.stack(images)
    rgb = stack.mean(0)
    stderr = (stack.std(0, ddof=1) / math.sqrt(batches)) if batches > 1 else np.zeros_like(rgb)
    out = {"rgb": rgb.astype(np.float32), "alpha": np.mean(alphas, 0).astype(np.float32),
           "stderr": stderr.astype(np.float32)}
    info = {"variant": mi.variant(), "batches": batches, "spp_per_batch": per,
            "spp": batches * per, "pixel_centres": job.pixel_centres,
            "analytic_objects": parts["analytic"], "mesh_objects": parts["mesh"],
            "max_depth": path_depth(job) if job.kind in PATH_TRACED_KINDS else None,
            "seconds": {"import": t_import, "load": t_load, "render": t_render}}
    cue = scene.render.depth_cue
    aov = None
    if job.aovs or cue is not None:
        t1 = time.perf_counter()
        aov = _aov_pass(mi, job, camera)
        aov["terminator"] = terminator_mask(aov["position"], aov["normal"], aov["geo_normal"],
                                            camera, job.scene.lights, aov["object_id"] >= 0)
        info["seconds"]["aov"] = time.perf_counter() - t1
    if cue is not None:  # the same blend as renderlab's depth_cue stage, on our own depth
        from renderlab.color.depth_cue import apply_depth_cue, depth_cue_factor

        d = cue_depth(aov["depth"], out["alpha"])
        out["rgb"] = apply_depth_cue(out["rgb"], d, scene.image.background, cue)
        out["stderr"] = (out["stderr"] * np.abs(depth_cue_factor(d, cue))[..., None]
                         ).astype(np.float32)
        info["depth_cue"] = cue.model_dump(mode="json")
    if job.aovs:
        out.update({k: (v.astype(np.float32) if v.dtype.kind == "f" else v)
                    for k, v in aov.items()})
    info["seconds"]["total"] = time.perf_counter() - t0
    return out, info


def _child_main(job_path: str, out_path: str) -> int:
    with open(job_path, "rb") as f:
        job = pickle.load(f)
    arrays, info = _render_child(job)
    tmp = out_path + ".tmp.npz"
    np.savez(tmp, info=np.frombuffer(pickle.dumps(info), np.uint8), **arrays)
    os.replace(tmp, out_path)
    return 0


# --------------------------------------------------------------------------- the parent
def run_worker(module: str, job, read, timeout: float, what: str):
    """Run ``python -m module JOB OUT`` in a fresh interpreter with Mitsuba's environment.

    Parameters
    ----------
    module : str
        The worker's module; it reads the pickled ``job`` from JOB and writes OUT.
    job : object
        Pickled to the child.
    read : callable(str) -> object
        Reads OUT (a path) before the temporary folder goes.
    timeout : float
        Seconds before the worker is stopped.
    what : str
        The worker's name in errors (``"reference worker"``).

    Returns
    -------
    value : object
        ``read(OUT)``.
    wall : float
        Seconds the whole process took.

    Raises
    ------
    RenderlabError
        The worker timed out, failed, or wrote nothing (with its last output lines).
    """
    from renderlab.reference.variant import mitsuba_env

    with tempfile.TemporaryDirectory(prefix="renderlab-worker-") as tmp:
        job_path, out_path = os.path.join(tmp, "job.pkl"), os.path.join(tmp, "out")
        with open(job_path, "wb") as f:
            pickle.dump(job, f)
        env = mitsuba_env()
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([sys.executable, "-m", module, job_path, out_path], env=env,
                                  capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            raise RenderlabError(f"{what} timed out after {timeout} s") from exc
        wall = time.perf_counter() - t0
        if proc.returncode != 0 or not os.path.exists(out_path):
            tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
            raise RenderlabError(f"{what} failed (exit {proc.returncode}):\n{tail}")
        return read(out_path), wall


def run_job(job: ReferenceJob, timeout: float = WORKER_TIMEOUT) -> tuple[dict, dict]:
    """Run ``job`` in a fresh worker process.

    Returns
    -------
    arrays : dict of str -> ndarray
        ``rgb`` (H, W, 3) float32 composited over the background, ``alpha`` (H, W),
        ``stderr`` (H, W, 3) (zero for one batch); with ``aovs``: ``position`` (H, W, 3),
        ``normal`` / ``geo_normal`` (H, W, 3) (as Mitsuba reports them, not flipped),
        ``depth`` (H, W) (along the camera's forward axis; inf on background),
        ``object_id`` (H, W) int32 (-1 background), ``terminator`` (H, W) bool.
    info : dict
        ``variant``, ``spp``, ``batches``, ``spp_per_batch``, ``seconds`` (import, load,
        render, aov, total, worker: wall time of the whole process).
    """
    def read(out_path):
        with np.load(out_path) as z:
            return ({k: z[k] for k in z.files if k != "info"},
                    pickle.loads(z["info"].tobytes()))

    (arrays, info), wall = run_worker("renderlab.reference.worker", job, read, timeout,
                                      "reference worker")
    info["seconds"]["worker"] = wall
    return arrays, info


def render_job(scene, geometry, *, kind: str | None = None, spp: int | None = None,
               variant: str | None = None, pixel_centres: bool = False, aovs: bool = True,
               timeout: float = WORKER_TIMEOUT):
    """Render a reference for ``scene`` in a worker process; see :func:`run_job`.

    ``kind``, ``spp`` and ``variant`` default to ``scene.reference``'s; ``variant`` may be
    ``auto`` (probe LLVM once, fall back to ``scalar_rgb``).
    """
    from renderlab.reference.variant import resolve_variant

    from renderlab.reference.convert import check_path_traced

    ref = scene.reference
    check_path_traced(scene, kind or ref.kind)
    job = ReferenceJob(scene=scene, geometry=geometry,
                       variant=resolve_variant(variant or ref.variant),
                       kind=kind or ref.kind, spp=int(spp or ref.spp),
                       pixel_centres=pixel_centres, aovs=aovs)
    return run_job(job, timeout)
