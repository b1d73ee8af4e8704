"""Batch jobs: what a ``renderlab batch`` argument expands to, and one job's work.

A :class:`Job` is (scene file, overrides, point id, output folder). :func:`expand_jobs`
turns scene files, folders of scenes (their ``*.yaml``, sorted) and sweeps (one job per
point, :func:`renderlab.config.sweep.sweep_points`) into jobs, the command-line overrides
and choices applying to all. A plain scene's job writes ``OUT/<name>/``; a sweep point's
``OUT/<name>/<point-id>/``, as ``renderlab sweep`` does.

:func:`run_job` (top level, picklable: the local and the Dask executors submit it as is)
renders, writes the render's files (all or nothing, :mod:`renderlab.io.atomic`), makes the
reference when missing (the shared cache, locked per folder, so two jobs needing one
reference render it once), compares, and writes ``job.json`` last, atomically. ``job.json``
holds the job's input key (:func:`job_key`: sha256 of the scene file, of every mesh file
it reads, of the overrides and of ``renderlab.__version__``) and the files it made;
:func:`job_state` says a job is done when its ``job.json`` has the same key and lists every
file the job makes, each there with the size and sha256 it records; a ``job.json`` of any
other shape is "not done". A job killed part way has no ``job.json`` and is redone.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from pathlib import Path

from renderlab.errors import RenderlabError, SceneError
from renderlab.io.job import (JOB_FILE, Job, file_entry, files_intact, override_text,
                              read_job_record)

__all__ = ["Job", "expand_jobs", "job_key", "job_state", "run_job", "JOB_FILE"]

def _error_text(exc: Exception, path) -> str:
    """The one-line error ``renderlab render`` prints, without its ``renderlab: error:``."""
    lines = list(exc.problems) if isinstance(exc, SceneError) else str(exc).splitlines()
    lines = [ln if ln.startswith(str(path)) else f"{path}: {ln}" for ln in lines if ln]
    return " | ".join(lines) or f"{path}: {type(exc).__name__}"


def _scene_files(paths) -> list[Path]:
    files = []
    for p in map(Path, paths):
        if p.is_dir():
            files += sorted(q for q in p.iterdir() if q.suffix in (".yaml", ".yml")
                            and q.is_file())
        else:
            files.append(p)
    return files


def expand_jobs(paths, choices=(), out="out") -> list[Job]:
    """The jobs of ``paths`` (scene files, mesh files, folders of scenes, sweeps).

    Parameters
    ----------
    paths : iterable of str or Path
    choices : iterable of str
        ``path=value`` overrides and ``path=v1,v2`` sweep choices, applied to every scene
        (as ``renderlab sweep`` applies them: several values make an axis).
    out : str or Path
        The batch's folder.

    Returns
    -------
    list of Job
        In order; a scene that does not load is one job carrying its ``error``.
    """
    from renderlab.config.loader import load_scene
    from renderlab.config.sweep import sweep_points
    from renderlab.io.outputs import output_folder_name

    choices = list(choices)
    jobs: list[Job] = []
    for path in _scene_files(paths):
        try:
            if not path.exists():
                raise RenderlabError("no such scene file; overrides are key=value")
            base = load_scene(path)
            points = sweep_points(base, choices)
        except RenderlabError as exc:
            jobs.append(Job(str(path), (), None, str(Path(out) / path.stem), str(path),
                            error=_error_text(exc, path)))
            continue
        folder = Path(out) / output_folder_name(base.name or path.stem, fallback=path.stem)
        if len(points) == 1 and not points[0].choices and not base.sweep:
            jobs.append(Job(str(path), points[0].overrides, None, str(folder), str(path)))
            continue
        for p in points:
            jobs.append(Job(str(path), p.overrides, p.point_id, str(folder / p.point_id),
                            f"{path} [{p.point_id}]"))
    return jobs


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _mesh_files(scene) -> dict:
    """``{path: sha256}`` of every file the scene's meshes read: each
    ``objects[i].shape.path`` and the files it refers to (an OBJ's .mtl, a glTF's
    buffers), by content, as the loader read them (``meshfile.files_read``)."""
    from renderlab.scene.shapes.meshfile import files_read

    base = Path(scene.base_dir) if scene.base_dir else Path(".")
    found = {}
    for obj in scene.objects:
        p = getattr(obj.shape, "path", None)
        if not p:
            continue
        read = files_read(p, base)
        if not read:                    # not parsed in this process: the file itself
            path = Path(p).expanduser()
            path = path if path.is_absolute() else base / path
            read = [{"path": str(path), "sha256": _sha(path.read_bytes())}]
        found.update({str(e["path"]): e["sha256"] for e in read})
    return found


def job_key(job: Job, scene=None) -> str:
    """sha256 of the job's inputs: the scene file's bytes, the content of every mesh file
    it reads (and of the files those refer to), the overrides, the point id and
    ``renderlab.__version__``."""
    import renderlab
    from renderlab.config.loader import load_scene

    if scene is None:
        scene = load_scene(job.scene, job.overrides)
    parts = {"scene": _sha(Path(job.scene).read_bytes()),
             "meshes": _mesh_files(scene),
             "overrides": override_text(job.overrides), "point": job.point_id,
             "version": renderlab.__version__}
    return _sha(json.dumps(parts, sort_keys=True).encode())


def _repeat(repeat: int | None) -> int:
    from renderlab.timing import DEFAULT_REPEAT

    return DEFAULT_REPEAT if repeat is None else max(0, int(repeat))


#: What every finished job lists in ``job.json``, and what a compared one adds.
_REQUIRED = ("run.json",)
_COMPARE_FILES = ("compare/metrics.json", "compare/error.png", "compare/side_by_side.png")


def job_state(job: Job, repeat: int | None = None,
              compare: bool = True) -> tuple[str, str | None]:
    """``("skip", key)`` when the job's ``job.json`` holds its current key, was timed with
    the same ``repeat``, lists ``run.json`` (and with ``compare`` the comparison's files)
    and every file it lists is there with the size and sha256 it records
    (:func:`renderlab.io.job.files_intact`); ``("run", key)`` otherwise, whatever the
    record's shape; ``("failed", None)`` when the scene does not load (:func:`run_job`
    reports the error)."""
    if job.error:
        return "failed", None
    try:
        key = job_key(job)
    except (RenderlabError, OSError):
        return "run", None
    done = read_job_record(job.out)
    if (done is not None and done.get("key") == key and done.get("repeat") == _repeat(repeat)
            and files_intact(job.out, done.get("files"),
                             _REQUIRED + (_COMPARE_FILES if compare else ()))):
        return "skip", key
    return "run", key


_AS_WRITTEN: dict = {}       # scene file -> reference hash of the scene as written


def _reference_name(job: Job, scene, geometry) -> tuple[str, str]:
    from renderlab.commands import reference_folder_name
    from renderlab.config.loader import load_scene
    from renderlab.reference import reference_hash
    from renderlab.scene.build import build_geometry

    digest = reference_hash(scene, geometry)
    if job.scene not in _AS_WRITTEN:
        base = load_scene(job.scene)
        _AS_WRITTEN[job.scene] = reference_hash(base, build_geometry(base, base.base_dir))
    return reference_folder_name(scene.name, digest, _AS_WRITTEN[job.scene]), digest


def _remove_stale_temporaries(folder: Path) -> None:
    """Temporaries a killed earlier attempt left in the job's folders."""
    from renderlab.io.atomic import _TMP_NAME

    for sub in (folder, folder / "compare"):
        try:
            entries = list(os.scandir(sub))
        except OSError:
            continue
        for e in entries:
            if _TMP_NAME.match(e.name) and e.is_file(follow_symlinks=False):
                try:
                    os.unlink(e.path)
                except OSError:
                    pass


class _Abandoned(Exception):
    """The batch asked this job to stop (``run_job``'s ``abandon``)."""


def _check_abandon(abandon) -> None:
    if abandon is not None and abandon():
        raise _Abandoned


def run_job(job: Job, root="references", key: str | None = None,
            numba_threads: int | None = None, compare: bool = True,
            repeat: int | None = None, abandon=None) -> dict:
    """Render, write, reference when missing, compare, then ``job.json``: one job.

    The render is timed as every renderlab figure is (:func:`renderlab.pipeline.time_render`:
    an untimed first render, then ``repeat`` timed ones); run.json's ``timing`` holds them
    and the time writing the files took, apart.

    Parameters
    ----------
    job : Job
    root : str or Path
        The reference cache folder, shared by every job.
    key : str, optional
        The job's input key (:func:`job_key`), computed here when not given.
    numba_threads : int, optional
        ``NUMBA_NUM_THREADS`` for this process, set when numba is not imported yet.
    compare : bool
        Make the reference and compare (default); False renders only.
    repeat : int, optional
        Timed renders after the first (default :data:`renderlab.timing.DEFAULT_REPEAT`).
    abandon : callable, optional
        Asked before each write: true stops the job there, without a ``job.json``
        (status ``killed``; a batch stopped twice on a cluster it cannot kill).

    Returns
    -------
    dict
        ``label``, ``out``, ``status`` (``ok`` / ``failed`` / ``killed``), ``error`` (one
        line), ``seconds``, ``rmse``, ``reference`` (``rendered`` / ``cached``).
    """
    if numba_threads and "numba" not in sys.modules:
        os.environ["NUMBA_NUM_THREADS"] = str(numba_threads)
    t0 = time.perf_counter()
    res = {"label": job.label, "out": job.out, "status": "failed", "error": job.error,
           "seconds": 0.0, "rmse": None, "reference": None}
    if job.error:
        return res
    out = Path(job.out)
    try:
        import renderlab
        from renderlab.io.atomic import write_text_atomic
        from renderlab.io.outputs import write_error_message, write_outputs

        scene = renderlab.load_scene(job.scene, job.overrides)
        key = key or job_key(job, scene)
        _remove_stale_temporaries(out)
        (out / JOB_FILE).unlink(missing_ok=True)
        from renderlab.pipeline import time_render

        result, timing = time_render(scene, repeat=_repeat(repeat))
        _check_abandon(abandon)
        try:
            written = write_outputs(result, out, timing=timing)
        except OSError as exc:
            raise RenderlabError(write_error_message(out, exc)) from None
        files = sorted(Path(p).name for p in written.values())
        if compare:
            from renderlab.reference import make_reference
            from renderlab.report.compare import compare_result

            name, _ = _reference_name(job, scene, result.geometry)
            _check_abandon(abandon)
            ref = make_reference(scene, result.geometry, root, name=name)
            _check_abandon(abandon)
            metrics = compare_result(result, ref.images or ref.path, out / "compare")
            files += ["compare/metrics.json", "compare/error.png", "compare/side_by_side.png"]
            res.update(rmse=metrics["image"].get("rmse"), reference=ref.status)
        record = {"key": key, "scene": job.scene, "point_id": job.point_id,
                  "overrides": override_text(job.overrides),
                  "files": [file_entry(out, f) for f in files], "compare": compare,
                  "version": renderlab.__version__, "rmse": res["rmse"],
                  "repeat": _repeat(repeat),
                  "seconds": round(time.perf_counter() - t0, 6)}
        _check_abandon(abandon)
        write_text_atomic(out / JOB_FILE, json.dumps(record, indent=2) + "\n")
        res.update(status="ok", error=None)
    except _Abandoned:
        res.update(status="killed", error=f"{job.label}: stopped by the second signal "
                                          f"before it wrote its job.json")
    except (RenderlabError, OSError, MemoryError) as exc:
        res["error"] = _error_text(exc, job.label)
    res["seconds"] = time.perf_counter() - t0
    return res
