"""``renderlab report``: run scenes and sweeps as a batch, gather every job's numbers.

:func:`build_report` runs :func:`renderlab.batch.run_batch` (render, reference when
missing, compare; current jobs are skipped) into ``OUT/runs/``, then reads each job's
``run.json`` and ``compare/metrics.json`` into one row per scene x sweep point, checks the
scene's ``expect:`` gates, and writes ``OUT/results.json``, ``OUT/results.csv`` and
``OUT/index.html`` (:mod:`renderlab.report.page`) with its images beside it.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path

__all__ = ["build_report", "gather_rows", "compare_baseline", "METRICS", "GATES"]

#: Metric columns (metrics.json's ``image``), the ones ``renderlab compare`` prints, then
#: the percentiles of the per-pixel absolute error.
METRICS = ("rmse", "relmse", "psnr", "ssim", "flip", "max_abs_error",
           "p50_abs_error", "p95_abs_error", "p99_abs_error")
#: Higher is better for these; lower for every other metric.
HIGHER_IS_BETTER = ("psnr", "ssim")
GATES = ("max_rmse", "max_visibility_mismatch", "p50_abs_error", "p95_abs_error",
         "p99_abs_error")
#: A time counts as a regression when it is this much slower than the baseline's.
SLOWER = 0.20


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


def gather_rows(jobs, summary, check_expectations) -> list[dict]:
    """One dict per job: identity, methods, metrics, stage times, plan skips, gates."""
    status = {e["out"]: e for e in summary["jobs"]}
    rows = []
    for job in jobs:
        folder = Path(job.out)
        run = _read_json(folder / "run.json") or {}
        metrics = _read_json(folder / "compare" / "metrics.json")
        entry = status.get(job.out, {})
        image = (metrics or {}).get("image", {})
        ref = (metrics or {}).get("reference", {})
        ref_meta = _read_json(Path(ref["path"]) / "meta.json") if ref.get("path") else None
        vis = (metrics or {}).get("visibility", {})
        steps = (run.get("plan") or {}).get("steps", [])
        row = {
            "scene": run.get("name") or Path(job.scene).stem, "file": job.scene,
            "point_id": job.point_id, "label": job.label, "out": job.out,
            "status": entry.get("status", "failed" if job.error else "unknown"),
            "error": entry.get("error") or job.error,
            "methods": run.get("methods") or {},
            "method": job.point_id or _methods_text(run.get("methods")),
            "metrics": {k: image.get(k) for k in METRICS},
            "noise_rmse": ref.get("noise_rmse"),
            "mismatch_fraction": vis.get("mismatch_fraction"),
            "reference": {"kind": ref.get("kind"), "spp": ref.get("spp"),
                          "path": ref.get("path"),
                          "seconds": ((ref_meta or {}).get("seconds") or {}).get("total")},
            "times": run.get("timings_s") or {}, "total_s": run.get("total_s"),
            "skips": [f"{s['stage']}: {s.get('why', '')}" for s in steps
                      if not s.get("ran", True)],
            "image": run.get("scene", {}).get("image", {}),
        }
        row["gates"] = _gates(job, metrics, check_expectations) if not job.error else []
        rows.append(row)
    return rows


def _csv_text(rows) -> str:
    stages = sorted({s for r in rows for s in r["times"]})
    head = (["scene", "point_id", "status", "methods", *METRICS, "noise_rmse",
             "mismatch_fraction", "total_s", *[f"time_{s}" for s in stages], "skips",
             "gates", "gates_failed"])
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for r in rows:
        w.writerow([r["scene"], r["point_id"] or "", r["status"], _methods_text(r["methods"]),
                    *[r["metrics"].get(k) for k in METRICS], r["noise_rmse"],
                    r["mismatch_fraction"], r["total_s"],
                    *[r["times"].get(s) for s in stages], " | ".join(r["skips"]),
                    " | ".join(f"{g['gate']}<={g['bound']}:{'pass' if g['passed'] else 'FAIL'}"
                               for g in r["gates"]),
                    sum(not g["passed"] for g in r["gates"])])
    return buf.getvalue()


def _key(row) -> str:
    return f"{row['scene']}[{row['point_id'] or ''}]"


def compare_baseline(rows, baseline: dict) -> list[dict]:
    """Mark regressions against an earlier ``results.json``.

    An error metric is worse when it moved the wrong way by more than the reference's
    noise (``noise_rmse``, the RMS of its standard error; the larger of this run's and the
    baseline's); a time (the total and each stage) when it is more than 20 % slower.
    Each row gets ``regressions`` (list of {what, now, before, why}); returns them all.
    """
    before = {_key(r): r for r in baseline.get("rows", [])}
    found = []
    for row in rows:
        row["regressions"] = []
        old = before.get(_key(row))
        if old is None:
            continue
        noise = max(row.get("noise_rmse") or 0.0, old.get("noise_rmse") or 0.0)
        for k in METRICS:
            now, was = row["metrics"].get(k), (old.get("metrics") or {}).get(k)
            if now is None or was is None:
                continue
            if k == "psnr":
                # PSNR is in dB: its noise is that of the RMSE, 20 log10((r + n) / r).
                import math
                r = row["metrics"].get("rmse") or 0.0
                tol = 20 * math.log10((r + noise) / r) if r > 0 and noise > 0 else 0.0
            elif k == "ssim" or k == "flip":
                tol = noise
            else:
                tol = noise
            worse = (was - now) if k in HIGHER_IS_BETTER else (now - was)
            if worse > tol:
                row["regressions"].append({"what": k, "now": now, "before": was,
                                           "why": f"worse by {worse:.3g} > noise {tol:.3g}"})
        times = {"total_s": (row.get("total_s"), old.get("total_s"))}
        times |= {f"time_{s}": (v, (old.get("times") or {}).get(s))
                  for s, v in row["times"].items()}
        for what, (now, was) in times.items():
            if now is None or not was:
                continue
            if now > was * (1 + SLOWER):
                row["regressions"].append({"what": what, "now": now, "before": was,
                                           "why": f"{(now / was - 1) * 100:.0f} % slower"})
        found += [dict(r, scene=row["scene"], point_id=row["point_id"])
                  for r in row["regressions"]]
    return found


def build_report(paths, out="reports", *, batch, check_expectations, choices=(),
                 root="references", jobs: int = 1,
                 baseline=None, mitsuba_curve: bool = True, progress=None, log=print) -> dict:
    """Run ``paths`` and write the report into ``out``; return ``results.json``'s dict.

    Parameters
    ----------
    paths : iterable of str or Path
        Scene files, folders of scenes, sweeps.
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
        Render each sweep's reference at 1, 4, 16, 64 and 256 spp for Mitsuba's own
        time-error curve (cached in ``root``).
    """
    expand_jobs, run_batch = batch.expand_jobs, batch.run_batch
    from renderlab.io.atomic import write_text_atomic
    from renderlab.report.page import write_page
    from renderlab.report.plots import sweep_plots

    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = out / "runs"
    paths, choices = [str(p) for p in paths], list(choices)
    jobs_list = expand_jobs(paths, choices, runs)
    summary = run_batch(paths, choices, runs, jobs=jobs, root=root, progress=progress)
    rows = gather_rows(jobs_list, summary, check_expectations)
    sweeps = sweep_plots(rows, jobs_list, out, root=root, mitsuba_curve=mitsuba_curve,
                         log=log)
    results = {"generated": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "paths": paths,
               "choices": choices, "rows": rows, "sweeps": sweeps,
               "gates_failed": [f"{_key(r)} {g['message']}" for r in rows for g in r["gates"]
                                if not g["passed"]],
               "failed_jobs": summary["failed"], "batch_seconds": summary["seconds"]}
    if baseline is not None:
        base = _read_json(Path(baseline))
        if base is None:
            from renderlab.errors import RenderlabError
            raise RenderlabError(f"--baseline {baseline}: not a readable results.json")
        results["baseline"] = {"path": str(baseline),
                               "noise": "error metrics: the reference's noise_rmse (RMS of "
                                        "its standard error); times: 20 % slower",
                               "regressions": compare_baseline(rows, base)}
    write_page(results, out)
    write_text_atomic(out / "results.json", json.dumps(results, indent=2, default=str) + "\n")
    write_text_atomic(out / "results.csv", _csv_text(rows))
    results["seconds"] = time.perf_counter() - t0
    return results
