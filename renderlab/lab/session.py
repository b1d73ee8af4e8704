"""One lab session: loading a scene with the page's overrides, and the render job.

A job (run on the worker thread, :mod:`renderlab.lab.worker`) renders the scene, writes
``render.png`` into its own folder ``OUT/jobs/<job>/``, finds the scene's Mitsuba
reference in the cache (the committed ``references/`` and the lab's own
``OUT/references/``; a reference is rendered only when the page asks, into the latter),
compares (``report/compare.py``: ``metrics.json``, ``error.png``), publishes, and then asks
``renderlab.explain`` for the chosen method's figures when that package is there, drawn
from a render at most :data:`EXPLAIN_MAX_SIDE` pixels a side (:func:`explain_scene`).
Before any of it, the job's memory estimate, the render's and then the figures'
(``plan.explain_memory``), is checked: a job that would not fit is refused in one line.

A render is timed by :func:`renderlab.pipeline.time_render` (one untimed first call, then
:data:`LAB_REPEAT` timed ones); each published render adds a point (the warm median, the
RMSE) to the session's history, grouped by :meth:`LabSession.plot` into one plot per scene
(:mod:`renderlab.lab.plot`). Every file goes through ``renderlab/io/atomic.py`` and stays
inside OUT; scenes and their mesh files are read only from the folders the lab serves
(``meshfile.confine_reads``).
"""

from __future__ import annotations

import json
import os
import shutil
import threading
import time
from pathlib import Path

from renderlab.errors import RenderlabError, SceneError
from renderlab.lab.forms import error_controls, form_json, overrides_from, scene_controls
from renderlab.lab.paths import SceneRoots
from renderlab.lab.plot import LAB_REPEAT, make_point, plot_json
from renderlab.lab.worker import JobContext, Worker

__all__ = ["LabSession", "find_reference", "explain_api", "explain_scene", "check_job_memory",
           "LAB_REPEAT", "EXPLAIN_MAX_SIDE"]

#: Job folders kept in OUT/jobs/ (older ones, this lab's own outputs, are removed).
KEPT_JOBS = 40
#: The explain figures are drawn from a render at most this many pixels on its longer side:
#: at the page's size a larger one shows nothing more, for many times the memory and time.
EXPLAIN_MAX_SIDE = 1024
_REF_FILES = ("reference.exr", "aov.exr", "stderr.exr", "meta.json")
_METRIC_ROWS = ("rmse", "relmse", "psnr", "ssim", "flip", "max_abs_error", "p95_abs_error")


def explain_api():
    """``renderlab.explain.explain`` when that package is there and imports, else None."""
    try:
        from renderlab.explain import explain
    except Exception:  # noqa: BLE001  missing, or half-installed: the page says so
        return None
    return explain


def explain_scene(scene):
    """``scene`` at most :data:`EXPLAIN_MAX_SIDE` pixels on its longer side (the aspect
    kept): the scene the lab's explain figures are drawn from."""
    w, h = scene.image.width, scene.image.height
    k = EXPLAIN_MAX_SIDE / max(w, h)
    if k >= 1:
        return scene
    image = scene.image.model_copy(update={"width": max(1, round(w * k)),
                                           "height": max(1, round(h * k))})
    return scene.model_copy(update={"image": image})


def check_job_memory(scene, figures_scene=None) -> None:
    """Refuse, in the render's one line (:func:`renderlab.plan.check_memory`), a job whose
    render, or explain figures drawn from ``figures_scene`` after it, would not fit."""
    from renderlab.plan import check_memory, explain_memory, make_plan

    estimate = make_plan(scene).memory
    if figures_scene is not None:
        estimate = estimate.with_stage("explain", explain_memory(figures_scene))
    check_memory(estimate)


def _explain_reference(ref_dir: Path | None, lab_references: Path):
    """``explain``'s ``reference`` argument that never writes outside the lab's folder:
    the lab's own cache root when the reference came from there (anything it renders stays
    inside), None (read ``references/`` only) for a committed one, False (its stand-in)
    when there is none."""
    if ref_dir is None:
        return False
    return ref_dir.parent if ref_dir.parent == lab_references else None


def find_reference(scene, geometry, roots) -> Path | None:
    """The folder of a complete cached reference of ``scene`` in one of ``roots``, or None.

    Looks at ``<root>/<name>`` (the scene as written) and ``<root>/<name>-<hash10>`` (a
    variant, as ``renderlab compare`` names them) for a ``meta.json`` with this scene's
    reference hash; reads only, renders nothing.
    """
    from renderlab.io.outputs import output_folder_name
    from renderlab.reference import reference_hash

    digest = reference_hash(scene, geometry)
    name = output_folder_name(scene.name or "scene")
    for root in roots:
        for folder in (Path(root) / name, Path(root) / f"{name}-{digest[:10]}"):
            try:
                meta = json.loads((folder / "meta.json").read_text())
            except (OSError, ValueError):
                continue
            if meta.get("hash") == digest and all((folder / f).is_file() for f in _REF_FILES):
                return folder
    return None


class LabSession:
    """The state behind one lab page: its folders, its worker, its history.

    Parameters
    ----------
    roots : SceneRoots
    out : Path
        The only folder the lab writes into (default ``out/lab``).
    base_overrides : list of str
        Overrides from the command line, applied before the page's.
    reference_roots : sequence of Path
        Read-only reference caches (default ``references/``); the lab's own,
        ``OUT/references``, is searched after them and is where it renders one.
    worker : {"thread", "processes", None}
        Where jobs run (:mod:`renderlab.lab.worker`): in the worker's thread, stopped at
        their next stage when superseded; in child processes, killed at once when
        superseded (``renderlab lab``); None: no worker (a job process's own session).
    tag : str, optional
        The prefix of the job folders (default: the start time and the process id).
    """

    def __init__(self, roots: SceneRoots, out, base_overrides=(),
                 reference_roots=(Path("references"),), worker: str | None = "thread",
                 tag: str | None = None):
        self.roots = roots
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        self.out = out.resolve()
        self.lab_references = self.out / "references"
        self.reference_roots = [Path(r) for r in reference_roots] + [self.lab_references]
        self.base_overrides = list(base_overrides)
        self.history: list[dict] = []
        self._history_lock = threading.Lock()
        self.tag = tag or time.strftime("%Y%m%d-%H%M%S") + f"-{os.getpid()}"
        args = {"roots": roots, "out": self.out, "base_overrides": self.base_overrides,
                "reference_roots": list(reference_roots), "tag": self.tag}
        self.worker = None if worker is None else Worker(
            self.run_job, processes=args if worker == "processes" else None,
            on_point=self._append_point)

    # ------------------------------------------------------------------ loading
    def load(self, scene_id: str, values: dict | None = None):
        """Load ``scene_id`` with the page's ``values`` (``{control path: text}``).

        Returns
        -------
        scene : Scene
        label : str
            The path given to the loader (error lines start with it, as on the CLI).
        overrides : list of str
            Everything applied: the command line's, then the page's.
        notes : list of str

        Raises
        ------
        LabPathError
            For a scene id the lab does not serve.
        SceneError
            The loader's lines, as the CLI prints them.
        """
        import renderlab
        from renderlab.scene.shapes.meshfile import confine_reads

        path = self.roots.resolve(scene_id)
        label = str(path)
        base, notes = list(self.base_overrides), []
        with confine_reads(self.roots.folders):
            scene = renderlab.load_scene(path, base)
            if scene.sweep is not None:
                base.append("sweep=null")
                notes.append("this scene has a sweep: block; the lab shows its base scene "
                             "(renderlab sweep renders the points)")
                scene = renderlab.load_scene(path, base)
            page = overrides_from(values or {}, scene_controls(scene))
            if page:
                scene = renderlab.load_scene(path, base + page)
        return scene, label, base + page, notes

    def form(self, scene_id: str) -> dict:
        """The form of ``scene_id``: its controls with their current values, and notes."""
        scene, _, _, notes = self.load(scene_id)
        return {"scene": scene_id, "name": scene.name, **form_json(scene), "notes": notes,
                "explain_available": explain_api() is not None}

    def check(self, scene_id: str, values: dict):
        """``load`` for a request: (scene, label, overrides, notes) or (None, errors)
        where errors are ``{"line", "control"}`` items (:func:`forms.error_controls`)."""
        try:
            return self.load(scene_id, values), None
        except SceneError as exc:
            try:
                plain, label, _, _ = self.load(scene_id)
                controls = scene_controls(plain)
            except SceneError:
                label, controls = str(self.roots.resolve(scene_id)), []
            sent = overrides_from(values or {}, None)
            lines = [ln for p in exc.problems for ln in p.splitlines()]
            return None, error_controls(lines, label, list(self.base_overrides) + sent,
                                        controls)

    def submit(self, scene_id: str, overrides: list, kind: str = "render") -> int:
        return self.worker.submit({"scene": scene_id, "overrides": overrides, "kind": kind})

    def plot(self) -> dict:
        """The history grouped for the page's plots: :func:`renderlab.lab.plot.plot_json`."""
        with self._history_lock:
            points = [dict(p) for p in self.history]
        return plot_json(points)

    # ------------------------------------------------------------------ the job
    def job_dir(self, job_id: int) -> Path:
        return self.out / "jobs" / f"{self.tag}-{job_id:04d}"

    def url(self, path: Path) -> str:
        return "/out/" + path.resolve().relative_to(self.out).as_posix()

    def run_job(self, job: dict, ctx: JobContext) -> None:
        """Run ``job`` (``{"scene", "overrides", "kind"}``), reporting through ``ctx``."""
        from renderlab.scene.shapes.meshfile import confine_reads

        with confine_reads(self.roots.folders):
            self._render_job(job, ctx)

    def _render_job(self, job: dict, ctx: JobContext) -> None:
        import renderlab
        from renderlab.io.images import write_png
        from renderlab.pipeline import time_render

        ctx.step("loading")
        path = self.roots.resolve(job["scene"])
        scene = renderlab.load_scene(path, job["overrides"])
        explain = explain_api()
        figures_scene = explain_scene(scene) if explain is not None else None
        check_job_memory(scene, figures_scene)
        if job.get("kind") == "reference":
            ctx.step("reference: rendering with Mitsuba")
            self._make_reference(scene)
        ctx.step(f"rendering: once, then {LAB_REPEAT} timed")
        result, timing = time_render(scene, repeat=LAB_REPEAT)
        seconds = timing.render.median
        folder = self.job_dir(ctx.id)
        ctx.step("writing")
        self._prune()
        write_png(folder / "render.png", result.image)
        shown = {"scene": job["scene"], "overrides": job["overrides"],
                 "image": self.url(folder / "render.png"),
                 "width": scene.image.width, "height": scene.image.height,
                 "seconds": seconds, "timing": timing.as_dict(),
                 "first_seconds": timing.first_s,
                 "timings": {k: v.median for k, v in timing.stages.items()},
                 "plan": {"visibility": result.plan.visibility,
                          "visibility_run": result.plan.visibility_run,
                          "shading": list(result.plan.shading_methods),
                          "samples": result.plan.samples},
                 "faces": result.stats.get("faces"),
                 "faces_culled": result.stats.get("faces_culled"),
                 "warnings": result.stats.get("warnings", [])}
        ctx.step("reference: looking in the cache")
        shown.update(self._compare(scene, result, folder, ctx))
        ref_dir = shown.pop("_reference_dir", None)
        ctx.publish(shown)
        self._add_point(ctx, job, result, timing, shown)
        del result              # the render's buffers are not held while explain draws
        if explain is None:
            ctx.publish({"explain": {"status": "not available",
                                     "message": "figures not available"}}, final=True)
            return
        ctx.step("explain")
        smaller = figures_scene is not scene
        try:    # a smaller render has no cached reference: its stand-in, never a new one
            info = explain(figures_scene, folder / "explain",
                           reference=False if smaller else _explain_reference(
                               ref_dir, self.lab_references))
        except RenderlabError as exc:
            ctx.publish({"explain": {"status": "failed", "message": str(exc)}}, final=True)
            return
        except Exception as exc:  # noqa: BLE001  a figure failing must not hide the render
            ctx.publish({"explain": {"status": "failed", "message": f"internal error: "
                                     f"{type(exc).__name__}: {exc}"}}, final=True)
            return
        figures = {name: self.url(folder / "explain" / fn)
                   for name, fn in (info or {}).get("figures", {}).items()
                   if (folder / "explain" / fn).is_file()}
        done = {"status": "done", "figures": figures}
        if smaller:
            fi = figures_scene.image
            done["note"] = (f"figures drawn from a {fi.width}x{fi.height} render of the scene "
                            f"(at most {EXPLAIN_MAX_SIDE} pixels a side; this job is "
                            f"{scene.image.width}x{scene.image.height})")
        ctx.publish({"explain": done}, final=True)

    def _make_reference(self, scene) -> None:
        from renderlab.io.outputs import output_folder_name
        from renderlab.reference import make_reference, reference_hash
        from renderlab.scene.build import build_geometry

        geometry = build_geometry(scene, scene.base_dir)
        if find_reference(scene, geometry, self.reference_roots) is not None:
            return
        digest = reference_hash(scene, geometry)
        make_reference(scene, geometry, self.lab_references,
                       name=f"{output_folder_name(scene.name or 'scene')}-{digest[:10]}")

    def _compare(self, scene, result, folder: Path, ctx: JobContext) -> dict:
        """The reference, error map and metrics of ``result``, if a reference is cached."""
        from renderlab.io.images import write_png
        from renderlab.reference import load_reference
        from renderlab.report.compare import compare_result

        ref_dir = find_reference(scene, result.geometry, self.reference_roots)
        if ref_dir is None:
            return {"reference": {"status": "missing",
                                  "message": "no cached reference for this variant of the "
                                             "scene; render one (Mitsuba, a few seconds at "
                                             "small sizes)"},
                    "metrics": None}
        ctx.step("comparing")
        ref = load_reference(ref_dir)
        metrics = compare_result(result, ref, folder / "compare")
        write_png(folder / "reference.png", ref.rgb)
        im = metrics["image"]
        rows = [[k, im.get(k)] for k in _METRIC_ROWS if k in im]
        rows += [["reference noise (RMS std. error)", metrics["reference"].get("noise_rmse")],
                 ["visible object differs (fraction)",
                  metrics["visibility"].get("mismatch_fraction")]]
        return {"reference": {"status": "cached", "image": self.url(folder / "reference.png"),
                              "folder": str(ref_dir), "spp": ref.meta.get("spp"),
                              "kind": ref.meta.get("kind")},
                "error_map": self.url(folder / "compare" / "error.png"),
                "heatmap_vmax": metrics.get("heatmap_vmax"),
                "metrics": rows, "rmse": im.get("rmse"), "_reference_dir": ref_dir}

    def _add_point(self, ctx: JobContext, job: dict, result, timing, shown: dict) -> None:
        page = job["overrides"][len(self.base_overrides):]
        point = make_point(ctx.id, job["scene"], result.plan, timing, shown.get("rmse"), page)
        point["overrides"] = job["overrides"]
        ctx.record_point(point)

    def _append_point(self, point: dict) -> None:
        with self._history_lock:
            self.history.append(point)

    def _prune(self) -> None:
        """Keep the newest :data:`KEPT_JOBS` job folders (all are this lab's outputs)."""
        jobs = self.out / "jobs"
        if not jobs.is_dir():
            return
        folders = sorted((p for p in jobs.iterdir() if p.is_dir() and not p.is_symlink()),
                         key=lambda p: p.stat().st_mtime)
        for old in folders[:max(0, len(folders) - KEPT_JOBS)]:
            shutil.rmtree(old, ignore_errors=True)
