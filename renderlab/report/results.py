"""``renderlab report``: run scenes and sweeps as a batch, gather every job's numbers.

:func:`build_report` runs :func:`renderlab.batch.run_batch` (render, reference when
missing, compare; current jobs are skipped) into ``OUT/runs/``, and reads folders of
results as they are (any folder holding ``run.json`` records: a render's, a sweep's, a
batch's). Each job's ``run.json`` and ``compare/metrics.json`` become one row per scene x
sweep point: methods, metrics, the warm render time (median and min-max of the repeats,
:mod:`renderlab.timing`), stage times in ms in pipeline order, plan skips and the scene's
``expect:`` gates. Every file read is checked first (:mod:`renderlab.report.records`): a
field that is absent is a blank; a run whose run.json or metrics.json has a field of
another type, or is not JSON, is left out with one warning line naming the file and the
field, never a crash; a baseline of the wrong shape is refused in one line. Sweeps get their
time-against-error analysis (:mod:`renderlab.report.sweeps`). Then ``OUT/results.json``,
``OUT/results.csv`` and ``OUT/index.html`` (:mod:`renderlab.report.page`).
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
import time
from pathlib import Path

__all__ = ["build_report", "gather_rows", "rows_from_results", "compare_baseline",
           "time_regression", "result_folders", "is_results_path", "METRICS", "GATES"]

#: Metric columns (metrics.json's ``image``), the ones ``renderlab compare`` prints, then
#: the percentiles of the per-pixel absolute error.
METRICS = ("rmse", "relmse", "psnr", "ssim", "flip", "max_abs_error",
           "p50_abs_error", "p95_abs_error", "p99_abs_error")
#: Higher is better for these; lower for every other metric.
HIGHER_IS_BETTER = ("psnr", "ssim")
GATES = ("max_rmse", "max_visibility_mismatch", "p50_abs_error", "p95_abs_error",
         "p99_abs_error")
#: A time counts as a regression only when this much slower than the baseline's median...
SLOWER = 0.20
#: ... and at least this many seconds slower (a sub-millisecond stage's jitter is no news).
SLOWER_ABS_S = 1e-3


def _methods_text(methods: dict | None) -> str:
    if not methods:
        return ""
    parts = []
    for k, v in methods.items():
        v = "+".join(map(str, v)) if isinstance(v, list) else v
        parts.append(f"{k}={v}")
    return " ".join(parts)


def _gates(job, metrics, check_expectations):
    """[{gate, bound, passed, message}] for each ``expect`` key set in the job's scene
    (``metrics``: a checked :class:`~renderlab.report.records.MetricsRecord` or None)."""
    from renderlab.config.loader import load_scene

    if not Path(job.scene).is_file() or Path(job.scene).name == "run.json":
        return []           # results whose scene file is gone or unnamed: gates unknown
    try:
        scene = load_scene(job.scene, job.overrides)
    except Exception as exc:  # noqa: BLE001 - the row shows why
        return [{"gate": "scene", "bound": None, "passed": False, "message": str(exc)}]
    if scene.expect is None:
        return []
    set_ = {k: v for k, v in scene.expect.model_dump().items() if v is not None}
    if not set_:
        return []
    if metrics is None:
        return [{"gate": k, "bound": v, "passed": False, "message": "no metrics"}
                for k, v in set_.items()]
    failed = check_expectations(scene, metrics.gate_input())
    out = []
    for k, v in set_.items():
        lines = [ln for ln in failed if ln.startswith(f"expect.{k}:")]
        out.append({"gate": k, "bound": v, "passed": not lines,
                    "message": lines[0] if lines else f"expect.{k}: {v} passed"})
    return out


def _stage_ms(timing, times: dict) -> dict:
    """{stage: median ms} in pipeline order: the warm repeats' medians when the run was
    timed so, else the single render's stages (``timing``: a TimingRecord or None)."""
    from renderlab.timing import in_pipeline_order

    stages = {}
    for name, d in (timing.stages if timing is not None else {}).items():
        sp = d.spread()
        if sp is not None:
            stages[name] = sp.median * 1e3
    if not stages:
        stages = {k: v * 1e3 for k, v in times.items() if k != "write"}
    write = timing.write_s if timing is not None else None
    if write is not None:
        stages["write"] = write * 1e3
    elif times.get("write") is not None:
        stages["write"] = times["write"] * 1e3
    return {k: stages[k] for k in in_pipeline_order(stages)}


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _row(job, run, metrics, entry: dict, check_expectations, source: str) -> dict:
    """One job's row: identity, methods, metrics, timing, plan skips, gates (``run``,
    ``metrics``: checked records, or None when the file is absent)."""
    from renderlab.report.records import MetricsRecord, RunRecord

    run = run if run is not None else RunRecord()
    m = metrics if metrics is not None else MetricsRecord()
    image, ref, vis = m.image, m.reference, m.visibility
    steps = run.plan.steps if run.plan is not None else []
    timing = run.timing
    render = timing.render.spread() if timing is not None and timing.render else None
    methods = run.methods.model_dump(exclude_unset=True) if run.methods is not None else {}
    scene_image = run.scene.image if run.scene is not None else None
    times = {k: v for k, v in run.timings_s.items() if v is not None}
    row = {
        "scene": run.name if run.name is not None else Path(job.scene).stem,
        "file": job.scene, "point_id": job.point_id, "label": job.label,
        "out": job.out, "source": source, "overrides": _overrides_json(job.overrides),
        "status": entry.get("status", "failed" if job.error else "unknown"),
        "error": entry.get("error") or job.error,
        "methods": methods,
        "method": _method_name(methods) or job.point_id or "",
        "metrics": {k: getattr(image, k) if image is not None else None for k in METRICS},
        "noise_rmse": ref.noise_rmse if ref is not None else None,
        "mismatch_fraction": vis.mismatch_fraction if vis is not None else None,
        "mismatch_interior": vis.mismatch_fraction_interior if vis is not None else None,
        "reference": {"kind": ref.kind, "spp": ref.spp, "hash": ref.hash, "path": ref.path}
        if ref is not None else {"kind": None, "spp": None, "hash": None, "path": None},
        "heatmap_vmax": m.heatmap_vmax,
        "render_s": render.as_dict() if render else None,
        "first_s": timing.first_s if timing is not None else None,
        "threads": timing.threads if timing is not None else None,
        "stages_ms": _stage_ms(timing, times),
        "stages_s": {k: sp.as_dict() for k, sp in
                     ((k, v.spread()) for k, v in
                      (timing.stages if timing is not None else {}).items())
                     if sp is not None},
        "times": times, "total_s": run.total_s,
        "skips": [f"{s.stage}: {s.why}" for s in steps if not s.ran],
        "image": scene_image.model_dump(exclude_unset=True) if scene_image is not None
        else {},
    }
    row["gates"] = (_gates(job, metrics, check_expectations)
                    if not job.error and row["status"] in ("ok", "skipped", "from results")
                    else [])
    return row


def _overrides_json(overrides) -> list:
    from renderlab.io.job import override_text

    return override_text(overrides)


def _method_name(methods: dict) -> str:
    """``zbuffer + phong``, ``scanline + flat/gouraud/phong``, ``... 4 samples``."""
    vis = methods.get("visibility")
    if not isinstance(vis, str):
        return ""
    shading = methods.get("shading")
    shading = "/".join(map(str, shading)) if isinstance(shading, list) else str(shading or "")
    return f"{vis} + {shading}" if shading else vis


def _records(folder: Path, warn):
    """(run, metrics) of a render folder, checked; None for a file that is absent. A file
    of the wrong shape leaves the whole run out: ``(False, None)``, and one warning line."""
    from renderlab.report.records import (METRICS_FIX, RUN_FIX, MetricsRecord, RunRecord,
                                          read_record)

    run, problem = read_record(folder / "run.json", RunRecord)
    fix = RUN_FIX
    if problem is None:
        metrics, problem = read_record(folder / "compare" / "metrics.json", MetricsRecord)
        fix = METRICS_FIX
    if problem is not None:
        warn(f"report: {problem}; {fix}; this run is left out of the report")
        return False, None
    return run, metrics


def gather_rows(jobs, summary, check_expectations, warn=None) -> list[dict]:
    """One dict per job of a batch just run: what its folder holds, and its status (a
    job whose run.json or metrics.json is of the wrong shape is left out, said by
    ``warn``)."""
    warn = warn or _warn
    status = {e["out"]: e for e in summary["jobs"]}
    rows = []
    for job in jobs:
        run, metrics = _records(Path(job.out), warn)
        if run is False:
            continue
        rows.append(_row(job, run, metrics, status.get(job.out, {}), check_expectations,
                         "rendered"))
    return rows


def result_folders(path) -> list[Path]:
    """The folders at or below ``path`` that hold a render's ``run.json`` (sorted; a
    ``compare/`` folder is a render's own and is not searched)."""
    path = Path(path)
    if path.is_file():
        return [path.parent] if path.name == "run.json" else []
    found = []
    for run in sorted(path.rglob("run.json")):
        if "compare" not in run.relative_to(path).parts[:-1] and run.is_file():
            found.append(run.parent)
    return found


def is_results_path(path) -> bool:
    """True for a results folder (run.json records below it and no scene file of its own)
    or a run.json file; False for scenes and folders of scenes."""
    path = Path(path)
    if path.is_file():
        return path.name == "run.json"
    if not path.is_dir():
        return False
    if any(q.suffix in (".yaml", ".yml") and q.is_file() for q in path.iterdir()):
        return False
    return bool(result_folders(path))


def _job_of_folder(folder: Path, run):
    """The Job a result folder was made by: its job.json (a batch's), else what run.json
    (a checked RunRecord) says: a sweep point's choices, the scene file read."""
    from renderlab.io.job import Job, override_from_text, read_job_record

    done = read_job_record(folder) or {}
    scene_file = done.get("scene") if isinstance(done.get("scene"), str) else None
    if scene_file is None:
        for entry in run.files_read:
            if entry.field == "scene" and entry.path is not None:
                scene_file = entry.path
                break
    sweep = run.stats.sweep if run.stats is not None else None
    point = done.get("point_id") if "point_id" in done else (sweep.point_id if sweep else None)
    point = point if isinstance(point, str) else None
    given = done.get("overrides") if "overrides" in done else (sweep.overrides if sweep
                                                                else None)
    if isinstance(given, list) and all(isinstance(o, str) for o in given):
        overrides = tuple(override_from_text(o) for o in given)
    else:
        overrides = tuple((sweep.choices or {}).items()) if sweep else ()
    scene_file = scene_file or str(folder / "run.json")
    label = f"{folder}" + (f" [{point}]" if point else "")
    return Job(scene_file, overrides, point, str(folder), label)


def rows_from_results(paths, check_expectations, warn=None) -> list[dict]:
    """One row per render folder below ``paths`` (results already there: nothing is
    rendered). A folder whose run.json or metrics.json is not of the shape renderlab
    writes is left out, in one line through ``warn``."""
    warn = warn or _warn
    rows = []
    for path in paths:
        for folder in result_folders(path):
            run, metrics = _records(folder, warn)
            if run is False or run is None:
                continue
            job = _job_of_folder(folder, run)
            rows.append(_row(job, run, metrics, {"status": "from results"},
                             check_expectations, "results"))
    return rows


def _warn(line: str) -> None:
    print(f"renderlab: warning: {line}", file=sys.stderr, flush=True)


def _csv_text(rows) -> str:
    from renderlab.timing import in_pipeline_order

    stages = in_pipeline_order({s for r in rows for s in r["stages_ms"]})
    head = (["scene", "point_id", "status", "methods", *METRICS, "noise_rmse",
             "mismatch_fraction", "render_ms_median", "render_ms_min", "render_ms_max",
             "render_repeats", "first_render_ms", *[f"{s}_ms" for s in stages], "skips",
             "gates", "gates_failed"])
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for r in rows:
        sp = r["render_s"] or {}
        ms = [None if sp.get(k) is None else sp[k] * 1e3 for k in ("median_s", "min_s",
                                                                   "max_s")]
        w.writerow([r["scene"], r["point_id"] or "", r["status"], _methods_text(r["methods"]),
                    *[r["metrics"].get(k) for k in METRICS], r["noise_rmse"],
                    r["mismatch_fraction"], *ms, sp.get("n"),
                    None if r["first_s"] is None else r["first_s"] * 1e3,
                    *[r["stages_ms"].get(s) for s in stages], " | ".join(r["skips"]),
                    " | ".join(f"{g['gate']}<={g['bound']}:{'pass' if g['passed'] else 'FAIL'}"
                               for g in r["gates"]),
                    sum(not g["passed"] for g in r["gates"])])
    return buf.getvalue()


def _key(row) -> str:
    return f"{row['scene']}[{row['point_id'] or ''}]"


def _metric_tolerance(k: str, row: dict, noise: float) -> float:
    """How far ``k`` may move before it is worse beyond the reference's noise ``noise``
    (the RMS of its standard error, in the image's units)."""
    r = row["metrics"].get("rmse") or 0.0
    if k == "psnr":     # dB: the noise's share of the RMSE
        return 20 * math.log10((r + noise) / r) if r > 0 and noise > 0 else 0.0
    if k == "relmse":   # a squared error: (r + n)^2 - r^2 over the squares' scale
        from renderlab.metrics.image import RELMSE_EPS

        return (2 * r * noise + noise * noise) / RELMSE_EPS if noise > 0 else 0.0
    return noise


def time_regression(now, was) -> str | None:
    """Why ``now`` is slower than ``was`` (Spread dicts or plain seconds), or None.

    Slower means all three: beyond both runs' spread (the fastest of now above the slowest
    of before), by at least :data:`SLOWER` of the median, and by at least
    :data:`SLOWER_ABS_S`. Sub-millisecond stages jitter by more than 20 % between runs;
    only a change larger than the noise of both is one."""
    from renderlab.timing import Spread

    def spread(v):
        if isinstance(v, dict):
            return Spread.from_dict(v)
        return Spread((float(v),)) if _number(v) and v >= 0 else None

    a, b = spread(now), spread(was)
    if a is None or b is None or b.median <= 0:
        return None
    if not (a.min > b.max and a.median >= b.median * (1 + SLOWER)
            and a.median - b.median >= SLOWER_ABS_S):
        return None
    return (f"{(a.median / b.median - 1) * 100:.0f} % slower (median {b.median * 1e3:.3g} -> "
            f"{a.median * 1e3:.3g} ms; now {a.min * 1e3:.3g}-{a.max * 1e3:.3g} ms, before "
            f"{b.min * 1e3:.3g}-{b.max * 1e3:.3g} ms)")


def _median_s(d):
    """The median seconds of a Spread dict (its ``median_s``, else its samples'), or a
    plain number as it is."""
    from renderlab.timing import Spread

    if not isinstance(d, dict):
        return d
    if d.get("median_s") is not None:
        return d["median_s"]
    sp = Spread.from_dict(d)
    return sp.median if sp is not None else None


def _spread_dict(record) -> dict | None:
    return record.model_dump() if record is not None else None


def compare_baseline(rows, baseline) -> list[dict]:
    """Mark regressions against an earlier ``results.json``.

    An error metric is worse when it moved the wrong way by more than the reference's
    noise (``noise_rmse``, the RMS of its standard error; the larger of this run's and the
    baseline's). A time (the warm render and each stage) is slower as
    :func:`time_regression` says: beyond both runs' spread, by 20 % and by 1 ms.
    Each row gets ``regressions`` (list of {what, now, before, why}); returns them all.

    Parameters
    ----------
    rows : list of dict
        This report's rows.
    baseline : dict or renderlab.report.records.Baseline
        The earlier results.json (a dict is checked first).

    Raises
    ------
    renderlab.report.records.BaselineError
        ``baseline`` is not of a results.json's shape (one line naming the field).
    """
    from renderlab.report.records import check_baseline

    before = {_key(r.model_dump()): r for r in check_baseline(baseline).rows}
    found = []
    for row in rows:
        row["regressions"] = []
        old = before.get(_key(row))
        if old is None:
            continue
        old_noise = old.noise_rmse if old.noise_rmse is not None else 0.0
        noise = max(row.get("noise_rmse") or 0.0, old_noise)
        for k in METRICS:
            now, was = row["metrics"].get(k), old.metrics.get(k)
            if not _number(now) or not _number(was):
                continue
            tol = _metric_tolerance(k, row, noise)
            worse = (was - now) if k in HIGHER_IS_BETTER else (now - was)
            if worse > tol:
                row["regressions"].append({"what": k, "now": now, "before": was,
                                           "why": f"worse by {worse:.3g} > noise {tol:.3g}"})
        times = {"render": (row.get("render_s"), _spread_dict(old.render_s))}
        times |= {f"{s}_ms": (v, _spread_dict(old.stages_s.get(s)))
                  for s, v in (row.get("stages_s") or {}).items()}
        for what, (now, was) in times.items():
            why = time_regression(now, was)
            if why:
                row["regressions"].append({"what": what, "now": _median_s(now),
                                           "before": _median_s(was), "why": why})
        found += [dict(r, scene=row["scene"], point_id=row["point_id"])
                  for r in row["regressions"]]
    return found


def split_paths(paths) -> tuple[list[str], list[str]]:
    """(scene paths to run, results paths to read): see :func:`is_results_path`."""
    scenes, results = [], []
    for p in paths:
        (results if is_results_path(p) else scenes).append(str(p))
    return scenes, results


def build_report(paths, out="reports", *, batch, check_expectations, choices=(),
                 root="references", jobs: int = 1, baseline=None, mitsuba_curve: bool = True,
                 repeat: int | None = None, progress=None, log=print, warn=None) -> dict:
    """Run ``paths`` and write the report into ``out``; return ``results.json``'s dict.

    Every run.json, metrics.json and the baseline are checked
    (:mod:`renderlab.report.records`): a run whose files are of the wrong shape is left
    out, said in one warning line. Images are read only from inside ``out``, the results
    folders given and ``root`` (:mod:`renderlab.report.image_roots`); the page withholds
    any other, in one warning line each. The warnings are ``results.json``'s ``warnings``.

    Parameters
    ----------
    paths : iterable of str or Path
        Scene files, folders of scenes, sweeps: run as a batch into ``out/runs``. Folders
        of results (a render's, a sweep's, a batch's ``run.json`` records, no scene file
        of their own) and ``run.json`` files are reported as they are, nothing rendered.
    out : str or Path
        ``index.html``, ``results.json``, ``results.csv``, ``img/``, ``runs/`` (the batch).
    choices : iterable of str
        Overrides for every scene.
    root : str or Path
        Reference cache.
    batch : module
        ``renderlab.batch`` (its ``expand_jobs`` and ``run_batch``), passed in by the CLI:
        report sits below batch and commands in the import graph.
    check_expectations : callable
        ``renderlab.commands.check_expectations``.
    baseline : str or Path, optional
        An earlier ``results.json``: regressions are marked.
    mitsuba_curve : bool
        Measure Mitsuba's own time-error curve for each sweep (``report/sweeps.py``).
    repeat : int, optional
        Timed renders per job (:mod:`renderlab.timing`).
    log : callable(str)
        Progress lines (the sweeps' tables).
    warn : callable(str), optional
        Each warning line (default: ``renderlab: warning: ...`` on stderr).

    Raises
    ------
    RenderlabError
        A path holds nothing to report.
    renderlab.report.records.BaselineError
        The baseline is not a results.json (a RenderlabError; the CLI exits 2).
    """
    from renderlab.errors import RenderlabError
    from renderlab.io.atomic import write_text_atomic
    from renderlab.report.image_roots import ImageRoots
    from renderlab.report.page import write_page
    from renderlab.report.records import read_baseline
    from renderlab.report.sweeps import sweep_sections

    t0 = time.perf_counter()
    out = Path(out)
    paths, choices = [str(p) for p in paths], list(choices)
    scene_paths, result_paths = split_paths(paths)
    for p in scene_paths:
        if Path(p).is_dir() and not batch.expand_jobs([p], choices, out / "runs"):
            raise RenderlabError(f"{p}: nothing to report: no scene file (*.yaml) in it and "
                                 f"no run.json below it; give scenes, sweeps or a folder "
                                 f"a render, sweep or batch wrote")
    base = read_baseline(baseline) if baseline is not None else None
    out.mkdir(parents=True, exist_ok=True)
    warnings = []

    def warned(line: str) -> None:
        warnings.append(line)
        (warn or _warn)(line)

    roots = ImageRoots([out, root, *(p if Path(p).is_dir() else Path(p).parent
                                     for p in result_paths)])
    rows, failed, batch_seconds = [], [], 0.0
    if scene_paths:
        runs = out / "runs"
        jobs_list = batch.expand_jobs(scene_paths, choices, runs)
        summary = batch.run_batch(scene_paths, choices, runs, jobs=jobs, root=root,
                                  progress=progress, repeat=repeat)
        rows += gather_rows(jobs_list, summary, check_expectations, warned)
        failed, batch_seconds = summary["failed"], summary["seconds"]
    rows += rows_from_results(result_paths, check_expectations, warned)
    if not rows:
        why = (f"every run was left out ({len(warnings)} warning(s) above)" if warnings
               else "no job and no run.json")
        raise RenderlabError(f"{', '.join(paths)}: nothing to report ({why})")
    sweeps = sweep_sections(rows, out, root=root, mitsuba_curve=mitsuba_curve, repeat=repeat,
                            log=log, roots=roots)
    results = {"generated": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "paths": paths,
               "choices": choices, "rows": rows, "sweeps": sweeps,
               "gates_failed": [f"{_key(r)} {g['message']}" for r in rows for g in r["gates"]
                                if not g["passed"]],
               "failed_jobs": failed, "batch_seconds": batch_seconds}
    if base is not None:
        results["baseline"] = {"path": str(baseline),
                               "noise": "error metrics: beyond the reference's noise_rmse "
                                        "(RMS of its standard error); times: beyond both "
                                        "runs' min-max, by 20 % and 1 ms",
                               "regressions": compare_baseline(rows, base)}
    results["warnings"] = warnings          # the page's images add theirs as it is made
    write_page(results, out, roots=roots, warn=warned)
    write_text_atomic(out / "results.json", json.dumps(results, indent=2, default=str) + "\n")
    write_text_atomic(out / "results.csv", _csv_text(rows))
    results["seconds"] = time.perf_counter() - t0
    return results
