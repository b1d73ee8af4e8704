"""Sweep plots for the accuracy report: time against error, log-log, Pareto front marked.

Each renderlab point is (``run.json``'s ``total_s``, RMSE against the reference). On the
same axes, Mitsuba's own curve: the scene's reference rendered at 1, 4, 16, 64 and 256 spp
(cached in the reference root as ``<name>-spp<N>-<hash>``), each timed (``meta.json``'s
``seconds.render``) and scored (RMSE) against the sweep's high-spp reference. For each
point, where Mitsuba's curve (interpolated log-log) reaches its error, the report prints
how many times faster renderlab is at equal error.
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["sweep_plots", "pareto_front", "mitsuba_curve", "equal_error_time", "SPP_CURVE"]

SPP_CURVE = (1, 4, 16, 64, 256)


def pareto_front(points):
    """Indices of the (time, error) points no other point beats on both (sorted by time)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def equal_error_time(curve, error):
    """Mitsuba's time at ``error`` on ``curve`` ([(seconds, rmse)], log-log interpolation);
    None when the curve never gets that low or high."""
    pts = sorted((t, e) for t, e in curve if t and e and t > 0 and e > 0)
    if not pts or error <= 0:
        return None
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        lo, hi = min(e0, e1), max(e0, e1)
        if lo <= error <= hi and e0 != e1:
            f = (math.log(error) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    if any(abs(e - error) <= 1e-15 for _, e in pts):
        return next(t for t, e in pts if abs(e - error) <= 1e-15)
    if error >= max(e for _, e in pts):
        top = max(e for _, e in pts)
        return min(t for t, e in pts if e == top)
    return None


def mitsuba_curve(job, high_ref_path, root="references", spps=SPP_CURVE):
    """[(spp, seconds, rmse)] for the job's scene rendered by Mitsuba at each spp."""
    from renderlab.config.loader import load_scene
    from renderlab.metrics.image import rmse
    from renderlab.reference import make_reference, reference_hash
    from renderlab.reference.cache import load_reference
    from renderlab.scene.build import build_geometry

    high = load_reference(high_ref_path)
    base = load_scene(job.scene, job.overrides)
    geometry = build_geometry(base, base.base_dir)
    out = []
    for n in spps:
        scene = base.model_copy(update={"reference": base.reference.model_copy(
            update={"spp": n, "kind": "textbook"})})
        digest = reference_hash(scene, geometry)
        res = make_reference(scene, geometry, root,
                             name=f"{scene.name or Path(job.scene).stem}-spp{n}-{digest[:10]}")
        ref = load_reference(res.path)
        secs = (ref.meta.get("seconds") or {})
        t = secs.get("render") or secs.get("total")
        out.append((n, float(t), rmse(ref.rgb, high.rgb)))
    return out


def sweep_plots(rows, jobs, out, *, root="references", mitsuba_curve: bool = True,
                log=print) -> list[dict]:
    """One plot per sweep (rows with a point id): ``out/img/sweep_<scene>.png``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from renderlab.report.page import _slug

    curve_fn = globals()["mitsuba_curve"]
    by_out = {j.out: j for j in jobs}
    groups: dict = {}
    for r in rows:
        if r["point_id"] and r["metrics"].get("rmse") and r["total_s"]:
            groups.setdefault((r["file"], r["scene"]), []).append(r)
    sweeps = []
    for (file, scene), group in groups.items():
        pts = [(r["total_s"], r["metrics"]["rmse"]) for r in group]
        front = pareto_front(pts)
        curve, note = [], None
        if mitsuba_curve and group[0]["reference"].get("path"):
            try:
                curve = curve_fn(by_out[group[0]["out"]], group[0]["reference"]["path"], root)
            except Exception as exc:  # noqa: BLE001 - the plot goes on without it
                note = f"Mitsuba curve not made: {type(exc).__name__}: {exc}"
                log(f"report: {scene}: {note}")
        fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=100)
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], c="tab:blue", label="renderlab")
        for r, (t, e) in zip(group, pts):
            ax.annotate(str(r["point_id"]), (t, e), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
        fx = [pts[i] for i in front]
        ax.plot([p[0] for p in fx], [p[1] for p in fx], "-o", c="tab:red", mfc="none",
                ms=10, label="Pareto front")
        crossings = []
        if curve:
            ax.plot([c[1] for c in curve], [c[2] for c in curve], "-s", c="tab:green",
                    label="Mitsuba 1-256 spp")
            for n, t, e in curve:
                ax.annotate(f"{n} spp", (t, e), fontsize=7, xytext=(3, -9),
                            textcoords="offset points")
            for r, (t, e) in zip(group, pts):
                tm = equal_error_time([(c[1], c[2]) for c in curve], e)
                crossings.append(f"{r['point_id']}: " + (
                    f"{tm / t:.3g} x faster at equal error (Mitsuba {tm:.3g} s vs {t:.3g} s, "
                    f"RMSE {e:.3g})" if tm else f"not reached (RMSE {e:.3g} outside "
                                                 "Mitsuba's 1-256 spp curve)"))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("RMSE vs reference")
        ax.set_title(f"{scene}: time against error")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        name = f"img/sweep_{_slug(scene)}.png"
        (Path(out) / "img").mkdir(parents=True, exist_ok=True)
        fig.savefig(Path(out) / name)
        plt.close(fig)
        for c in crossings:
            log(f"report: {scene}: {c}")
        sweeps.append({"scene": scene, "file": file, "plot": name,
                       "points": [{"point_id": r["point_id"], "seconds": t, "rmse": e}
                                  for r, (t, e) in zip(group, pts)],
                       "pareto": [group[i]["point_id"] for i in front],
                       "mitsuba": [{"spp": n, "seconds": t, "rmse": e} for n, t, e in curve],
                       "crossings": crossings, "note": note})
    return sweeps
