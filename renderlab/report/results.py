"""``renderlab report``: run scenes and sweeps as a batch, gather every job's numbers.

:func:`build_report` runs :func:`renderlab.batch.run_batch` (render, reference when
missing, compare; current jobs are skipped) into ``OUT/runs/``, and reads folders of
results as they are (any folder holding ``run.json`` records: a render's, a sweep's, a
batch's). Each job's ``run.json`` and ``compare/metrics.json`` become one row per scene x
sweep point: methods, metrics, the warm render time (median and min-max of the repeats,
:mod:`renderlab.timing`), stage times in ms in pipeline order, plan skips and the scene's
``expect:`` gates. Every value read from a file is checked for its type first: a file
renderlab did not write (or a damaged one) gives a blank, never a crash. Sweeps get their
time-against-error analysis (:mod:`renderlab.report.sweeps`). Then ``OUT/results.json``,
``OUT/results.csv`` and ``OUT/index.html`` (:mod:`renderlab.report.page`).
"""

from __future__ import annotations

import csv
import io
import json
import math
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


def _read_json(path: Path):
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def _methods_text(methods: dict | None) -> str:
    if not methods:
        return ""
    parts = []
    for k, v in methods.items():
        v = "+".join(map(str, v)) if isinstance(v, list) else v
        parts.append(f"{k}={v}")
    return " ".join(parts)


def _gates(job, metrics, check_expectations):
    """[{gate, bound, passed, message}] for each ``expect`` key set in the job's scene."""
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
    failed = check_expectations(scene, metrics)
    out = []
    for k, v in set_.items():
        lines = [ln for ln in failed if ln.startswith(f"expect.{k}:")]
        out.append({"gate": k, "bound": v, "passed": not lines,
                    "message": lines[0] if lines else f"expect.{k}: {v} passed"})
    return out


def _stage_ms(timing: dict, times: dict) -> dict:
    """{stage: median ms} in pipeline order: the warm repeats' medians when the run was
    timed so, else the single render's stages."""
    from renderlab.timing import Spread, in_pipeline_order

    stages = {}
    for name, d in ((timing.get("stages") or {}) if isinstance(timing, dict) else {}).items():
        sp = Spread.from_dict(d)
        if sp is not None:
            stages[name] = sp.median * 1e3
    if not stages:
        stages = {k: v * 1e3 for k, v in (times or {}).items() if _number(v) and k != "write"}
    write = timing.get("write_s") if isinstance(timing, dict) else None
    if _number(write):
        stages["write"] = write * 1e3
    elif _number((times or {}).get("write")):
        stages["write"] = times["write"] * 1e3
    return {k: stages[k] for k in in_pipeline_order(stages)}


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _dict(v) -> dict:
    return v if isinstance(v, dict) else {}


def _row(job, run: dict, metrics, entry: dict, check_expectations, source: str) -> dict:
    """One job's row: identity, methods, metrics, timing, plan skips, gates."""
    from renderlab.timing import Spread

    run, metrics = _dict(run), (metrics if isinstance(metrics, dict) else None)
    image = _dict((metrics or {}).get("image"))
    ref = _dict((metrics or {}).get("reference"))
    vis = _dict((metrics or {}).get("visibility"))
    steps = [s for s in (_dict(run.get("plan")).get("steps") or []) if isinstance(s, dict)]
    timing = _dict(run.get("timing"))
    render = Spread.from_dict(timing.get("render"))
    times = {k: v for k, v in _dict(run.get("timings_s")).items() if _number(v)}
    name = run.get("name") if isinstance(run.get("name"), str) else Path(job.scene).stem
    row = {
        "scene": name, "file": job.scene, "point_id": job.point_id, "label": job.label,
        "out": job.out, "source": source, "overrides": _overrides_json(job.overrides),
        "status": entry.get("status", "failed" if job.error else "unknown"),
        "error": entry.get("error") or job.error,
        "methods": _dict(run.get("methods")),
        "method": _method_name(_dict(run.get("methods"))) or job.point_id or "",
        "metrics": {k: (image.get(k) if _number(image.get(k)) else None) for k in METRICS},
        "noise_rmse": ref.get("noise_rmse") if _number(ref.get("noise_rmse")) else None,
        "mismatch_fraction": vis.get("mismatch_fraction")
        if _number(vis.get("mismatch_fraction")) else None,
        "mismatch_interior": vis.get("mismatch_fraction_interior")
        if _number(vis.get("mismatch_fraction_interior")) else None,
        "reference": {"kind": ref.get("kind"), "spp": ref.get("spp"), "hash": ref.get("hash"),
                      "path": ref.get("path") if isinstance(ref.get("path"), str) else None},
        "heatmap_vmax": (metrics or {}).get("heatmap_vmax")
        if _number((metrics or {}).get("heatmap_vmax")) else None,
        "render_s": render.as_dict() if render else None,
        "first_s": timing.get("first_s") if _number(timing.get("first_s")) else None,
        "threads": timing.get("threads") if isinstance(timing.get("threads"), int) else None,
        "stages_ms": _stage_ms(timing, times),
        "stages_s": {k: sp.as_dict() for k, sp in
                     ((k, Spread.from_dict(v)) for k, v in _dict(timing.get("stages")).items())
                     if sp is not None},
        "times": times, "total_s": run.get("total_s") if _number(run.get("total_s")) else None,
        "skips": [f"{s.get('stage')}: {s.get('why', '')}" for s in steps
                  if not s.get("ran", True)],
        "image": _dict(_dict(run.get("scene")).get("image")),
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


def gather_rows(jobs, summary, check_expectations) -> list[dict]:
    """One dict per job of a batch just run: what its folder holds, and its status."""
    status = {e["out"]: e for e in summary["jobs"]}
    rows = []
    for job in jobs:
        folder = Path(job.out)
        rows.append(_row(job, _read_json(folder / "run.json") or {},
                         _read_json(folder / "compare" / "metrics.json"),
                         status.get(job.out, {}), check_expectations, "rendered"))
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


def _job_of_folder(folder: Path, run: dict):
    """The Job a result folder was made by: its job.json (a batch's), else what run.json
    says (a sweep point's choices, the scene file read)."""
    from renderlab.io.job import JOB_FILE, Job, override_from_text

    done = _dict(_read_json(folder / JOB_FILE))
    scene_file = done.get("scene") if isinstance(done.get("scene"), str) else None
    if scene_file is None:
        for entry in run.get("files_read") or []:
            if isinstance(entry, dict) and entry.get("field") == "scene":
                scene_file = str(entry.get("path"))
                break
    sweep = _dict(_dict(run.get("stats")).get("sweep"))
    point = done.get("point_id") if "point_id" in done else sweep.get("point_id")
    point = point if isinstance(point, str) else None
    given = done.get("overrides") if "overrides" in done else sweep.get("overrides")
    if isinstance(given, list) and all(isinstance(o, str) for o in given):
        overrides = tuple(override_from_text(o) for o in given)
    else:
        overrides = tuple((k, v) for k, v in _dict(sweep.get("choices")).items())
    scene_file = scene_file or str(folder / "run.json")
    label = f"{folder}" + (f" [{point}]" if point else "")
    return Job(scene_file, overrides, point, str(folder), label)


def rows_from_results(paths, check_expectations) -> list[dict]:
    """One row per render folder below ``paths`` (results already there: nothing is
    rendered)."""
    rows = []
    for path in paths:
        for folder in result_folders(path):
            run = _read_json(folder / "run.json")
            if not isinstance(run, dict):
                continue
            job = _job_of_folder(folder, run)
            rows.append(_row(job, run, _read_json(folder / "compare" / "metrics.json"),
                             {"status": "from results"}, check_expectations, "results"))
    return rows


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


def compare_baseline(rows, baseline: dict) -> list[dict]:
    """Mark regressions against an earlier ``results.json``.

    An error metric is worse when it moved the wrong way by more than the reference's
    noise (``noise_rmse``, the RMS of its standard error; the larger of this run's and the
    baseline's). A time (the warm render and each stage) is slower as
    :func:`time_regression` says: beyond both runs' spread, by 20 % and by 1 ms.
    Each row gets ``regressions`` (list of {what, now, before, why}); returns them all.
    """
    baseline = _dict(baseline)
    before = {_key(r): r for r in (baseline.get("rows") or []) if isinstance(r, dict)
              and "scene" in r and "point_id" in r}
    found = []
    for row in rows:
        row["regressions"] = []
        old = before.get(_key(row))
        if old is None:
            continue
        old_noise = old.get("noise_rmse") if _number(old.get("noise_rmse")) else 0.0
        noise = max(row.get("noise_rmse") or 0.0, old_noise)
        for k in METRICS:
            now, was = row["metrics"].get(k), _dict(old.get("metrics")).get(k)
            if not _number(now) or not _number(was):
                continue
            tol = _metric_tolerance(k, row, noise)
            worse = (was - now) if k in HIGHER_IS_BETTER else (now - was)
            if worse > tol:
                row["regressions"].append({"what": k, "now": now, "before": was,
                                           "why": f"worse by {worse:.3g} > noise {tol:.3g}"})
        times = {"render": (row.get("render_s"), old.get("render_s"))}
        old_stages = _dict(old.get("stages_s"))
        times |= {f"{s}_ms": (v, old_stages.get(s))
                  for s, v in _dict(row.get("stages_s")).items()}
        for what, (now, was) in times.items():
            why = time_regression(now, was)
            if why:
                now_s, was_s = (d.get("median_s") if isinstance(d, dict) else d
                                for d in (now, was))
                row["regressions"].append({"what": what, "now": now_s, "before": was_s,
                                           "why": why})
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
                 repeat: int | None = None, progress=None, log=print) -> dict:
    """Run ``paths`` and write the report into ``out``; return ``results.json``'s dict.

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

    Raises
    ------
    RenderlabError
        A path holds nothing to report; the baseline is not a results.json.
    """
    from renderlab.errors import RenderlabError
    from renderlab.io.atomic import write_text_atomic
    from renderlab.report.page import write_page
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
    base = None
    if baseline is not None:
        base = _read_json(Path(baseline))
        if not isinstance(base, dict) or not isinstance(base.get("rows"), list):
            raise RenderlabError(f"--baseline {baseline}: not a readable results.json "
                                 f"(give the results.json of an earlier report)")
    out.mkdir(parents=True, exist_ok=True)
    rows, failed, batch_seconds = [], [], 0.0
    if scene_paths:
        runs = out / "runs"
        jobs_list = batch.expand_jobs(scene_paths, choices, runs)
        summary = batch.run_batch(scene_paths, choices, runs, jobs=jobs, root=root,
                                  progress=progress, repeat=repeat)
        rows += gather_rows(jobs_list, summary, check_expectations)
        failed, batch_seconds = summary["failed"], summary["seconds"]
    rows += rows_from_results(result_paths, check_expectations)
    if not rows:
        raise RenderlabError(f"{', '.join(paths)}: nothing to report (no job and no run.json)")
    sweeps = sweep_sections(rows, out, root=root, mitsuba_curve=mitsuba_curve, repeat=repeat,
                            log=log)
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
    write_page(results, out)
    write_text_atomic(out / "results.json", json.dumps(results, indent=2, default=str) + "\n")
    write_text_atomic(out / "results.csv", _csv_text(rows))
    results["seconds"] = time.perf_counter() - t0
    return results
