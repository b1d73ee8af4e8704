"""Each sweep's time against error: renderlab's points, Mitsuba's measured curve, the
equal-error and equal-time tables, and the plot.

For every sweep in a report (rows with a point id, grouped by scene file, scene and
reference), :func:`sweep_sections`:

1. takes each point's warm render time (run.json's ``timing.render``: the median and
   min-max of repeated renders, files not written; :mod:`renderlab.timing`). A point
   rendered once only has no such time and is listed, not plotted;
2. measures Mitsuba on the same scene as its users would run it
   (:func:`renderlab.reference.curve.measure_curve`: one process, the fastest variant, the
   same thread count, a warm-up render, then the render call alone repeated at 1, 4, 16,
   64 and 256 spp);
3. scores Mitsuba's images *and* renderlab's against one high reference of at least 16x
   the curve's top spp (:func:`renderlab.reference.curve.high_reference`, 4096 spp by
   default, cached), whose own noise is the floor below which no error can be read;
4. makes the equal-error / equal-time table (:mod:`renderlab.report.tradeoff`) in RMSE,
   relMSE and FLIP, with no claim for a point whose visible surfaces are wrong;
5. draws the plot (:func:`renderlab.report.figures.draw_time_error`).
"""

from __future__ import annotations

import math
from pathlib import Path

from renderlab.reference.curve import CURVE_SPP as SPP_CURVE

__all__ = ["sweep_sections", "pareto_front", "point_errors", "SPP_CURVE"]


def pareto_front(points):
    """Indices of the (time, error) points no other point beats on both (sorted by time)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def point_errors(image, reference_rgb) -> dict:
    """RMSE, relMSE and FLIP of an (H, W, 3) linear image against the reference's."""
    from renderlab.metrics.image import flip, relmse, rmse

    return {"rmse": rmse(image, reference_rgb), "relmse": relmse(image, reference_rgb),
            "flip": flip(image, reference_rgb)}


def _label(point_id: str) -> str:
    """The point's choices other than its methods (``samples=4``): what tells apart the
    points of one method on the plot."""
    parts = [p for p in str(point_id or "").split(",")
             if p.split("=")[0] not in ("visibility", "shading")]
    return ",".join(parts)


def _claim(row) -> tuple[bool, str | None]:
    """Whether a point's error may be compared at all: its visible surfaces must be the
    reference's away from silhouettes (backface_only on a concave scene is wrong by
    design, however fast)."""
    from renderlab.tolerances import TOL

    inside = row.get("mismatch_interior")
    if inside is not None and inside > TOL.visibility_interior_mismatch:
        return False, (f"visibility check failed: another surface than the reference's in "
                       f"{inside:.2%} of the pixels away from silhouettes (at most "
                       f"{TOL.visibility_interior_mismatch:.2%})")
    return True, None


def _scene_of(row):
    from renderlab.config.loader import load_scene
    from renderlab.io.job import Job, override_from_text

    job = Job(row["file"], tuple(override_from_text(o) if isinstance(o, str) else tuple(o)
                                 for o in row.get("overrides") or ()))
    return load_scene(job.scene, job.overrides)


def _group_key(row):
    return (row["file"], row["scene"], (row.get("reference") or {}).get("hash"))


def _timed(row) -> bool:
    return bool(row.get("point_id")) and row.get("render_s") is not None and \
        row.get("status") in ("ok", "skipped", "from results")


def _curve(row, root, log, repeat):
    """(scored curve, high reference path, floor, info) for the sweep of ``row``."""
    from renderlab.reference.curve import (high_reference, measure_curve, noise_floor,
                                           score_curve)
    from renderlab.reference.cache import load_reference
    from renderlab.scene.build import build_geometry

    scene = _scene_of(row)
    geometry = build_geometry(scene, scene.base_dir)
    high = high_reference(scene, geometry, root, top_spp=max(SPP_CURVE))
    ref = load_reference(high.path)
    log(f"report: {row['scene']}: timing Mitsuba at {', '.join(map(str, SPP_CURVE))} spp "
        f"(reference {ref.meta.get('spp')} spp, {high.status})")
    measured = measure_curve(scene, geometry, spps=SPP_CURVE, threads=row.get("threads"),
                             repeat=repeat)
    scored = score_curve(measured, ref)
    info = {"variant": measured.get("variant"), "threads": measured.get("threads"),
            "seconds": measured.get("seconds"), "reference": str(high.path),
            "reference_spp": ref.meta.get("spp"), "reference_status": high.status}
    return scored, ref, noise_floor(ref), info


#: Why a point is not scored when its sweep has no reference.
_NO_REFERENCE = "no reference to score it against"


def _own_reference(row, roots):
    """(the reference the row was compared against, or None; why there is none). One
    outside ``roots`` is not read."""
    from renderlab.reference.cache import load_reference
    from renderlab.report.image_roots import WITHHELD

    path = (row.get("reference") or {}).get("path")
    if not path:
        return None, _NO_REFERENCE
    if roots is not None and not roots.folder_inside(path):
        return None, f"reference {WITHHELD}"
    try:
        return load_reference(path), None
    except Exception:  # noqa: BLE001 - the section says the points could not be scored
        return None, _NO_REFERENCE


def _points(group, ref, roots, no_ref=_NO_REFERENCE):
    """The plotted points: warm time, errors against ``ref``, claim (a point's image.exr
    is read only from inside ``roots``)."""
    from renderlab.io.images import read_exr
    from renderlab.report.image_roots import WITHHELD

    pts, skipped = [], []
    for r in group:
        if not _timed(r):
            skipped.append(f"{r['point_id']}: no warm render time (rendered once, or failed)")
            continue
        errors, why = None, no_ref
        exr = Path(r["out"]) / "image.exr"
        if ref is not None and roots is not None and not roots.inside(exr):
            why = f"image.exr {WITHHELD}"
        elif ref is not None:
            try:
                img = read_exr(exr)
                rgb = img.get("RGB")
                if rgb is None:
                    import numpy as np

                    rgb = np.stack([img["R"], img["G"], img["B"]], -1)
                if rgb.shape == ref.rgb.shape:
                    errors = point_errors(rgb, ref.rgb)
                else:
                    why = (f"image.exr is {rgb.shape[1]} x {rgb.shape[0]}, the reference "
                           f"{ref.rgb.shape[1]} x {ref.rgb.shape[0]}")
            except (OSError, KeyError, ValueError, RuntimeError) as exc:
                why = f"no readable image.exr in {r['out']} ({type(exc).__name__})"
        if errors is None:
            skipped.append(f"{r['point_id']}: not scored: {why}")
            continue
        claim, why = _claim(r)
        pts.append({"point_id": r["point_id"], "method": r["method"],
                    "label": _label(r["point_id"]), "time": r["render_s"], "errors": errors,
                    "claim": claim, "why": why, "first_s": r.get("first_s")})
    return pts, skipped


def sweep_sections(rows, out, *, root="references", mitsuba_curve: bool = True,
                   repeat: int | None = None, log=print, roots=None) -> list[dict]:
    """One section per sweep of ``rows``: its plot ``out/img/sweep_<scene>.png``, its
    points, Mitsuba's curve and the equal-error / equal-time table; printed as it goes.
    ``roots`` (:class:`renderlab.report.image_roots.ImageRoots`): the folders a point's
    image and its own reference are read from (None: anywhere)."""
    from renderlab.report.figures import draw_time_error
    from renderlab.report.page import _slug
    from renderlab.report.tradeoff import tradeoff_rows

    groups: dict = {}
    for r in rows:
        if r.get("point_id"):
            groups.setdefault(_group_key(r), []).append(r)
    sections = []
    for (file, scene, ref_hash), group in groups.items():
        note, curve, info, floor, ref, no_ref = None, [], None, None, None, _NO_REFERENCE
        timed = [r for r in group if _timed(r)]
        if mitsuba_curve and timed:
            try:
                curve, ref, floor, info = _curve(timed[0], root, log, repeat)
            except Exception as exc:  # noqa: BLE001 - the section goes on without it
                note = f"Mitsuba's curve not measured: {type(exc).__name__}: {exc}"
                log(f"report: {scene}: {note}")
        if ref is None:
            ref, no_ref = _own_reference(timed[0], roots) if timed else (None, no_ref)
            if ref is not None:
                from renderlab.reference.curve import noise_floor

                floor = noise_floor(ref)
        pts, skipped = _points(group, ref, roots, no_ref or _NO_REFERENCE)
        claimed = [k for k, p in enumerate(pts) if p["claim"]]
        front = [claimed[i] for i in pareto_front(
            [(pts[k]["time"]["median_s"], pts[k]["errors"]["rmse"]) for k in claimed])]
        for k, p in enumerate(pts):
            p["pareto"] = k in front
        table = tradeoff_rows(pts, curve, floor=floor)
        ref_spp = (ref.meta.get("spp") if ref is not None else None)
        section = {"scene": scene, "file": file, "reference_hash": ref_hash,
                   "reference": {"path": str(ref.path) if ref is not None and ref.path
                                 else None, "spp": ref_spp,
                                 "kind": ref.meta.get("kind") if ref is not None else None,
                                 "noise_rmse": floor},
                   "points": pts, "mitsuba": curve, "mitsuba_info": info, "table": table,
                   "pareto": [pts[i]["point_id"] for i in front], "skipped": skipped,
                   "note": note, "plot": None}
        if pts:
            name = f"img/sweep_{_slug(scene)}.png"
            (Path(out) / "img").mkdir(parents=True, exist_ok=True)
            label = (f"Mitsuba 3 ({info['variant']}, {info['threads']} threads)"
                     if info else "Mitsuba 3")
            drawn = draw_time_error(
                Path(out) / name, title=f"{scene}: time against error",
                points=[{"method": p["method"], "label": p["label"],
                         "time": (p["time"]["median_s"], p["time"]["min_s"],
                                  p["time"]["max_s"]),
                         "error": p["errors"]["rmse"], "pareto": p["pareto"],
                         "claim": p["claim"]} for p in pts],
                curve=[{"spp": c["spp"], "time": (c["time"]["median_s"], c["time"]["min_s"],
                                                  c["time"]["max_s"]),
                        "error": (c["rmse"]["median"], c["rmse"]["min"], c["rmse"]["max"])}
                       for c in curve] or None,
                floor=floor, curve_label=label,
                error_label=f"RMSE (linear RGB) against the {ref_spp}-spp reference")
            section["plot"] = name
            section["plot_legend"] = drawn.get("legend")
        for line in table_lines(section):
            log(f"report: {scene}: {line}")
        sections.append(section)
    return sections


def _ms(s) -> str:
    return "n/a" if s is None else (f"{s * 1e3:.3g} ms" if s < 1 else f"{s:.3g} s")


def _range(lo, hi, fmt) -> str:
    return f"{fmt(lo)}-{fmt(hi)}"


def _comparison_text(entry: dict, key: str, words) -> str:
    """One table cell for the comparison ``entry[key]``: ``"n/a"`` when it is missing, its
    bound when only a bound is known, else ``words(comparison)``."""
    comparison = entry.get(key)
    if not comparison:
        return "n/a"
    if comparison.get("bound"):
        return comparison["bound"]
    return words(comparison)


def _equal_error_words(ee: dict) -> str:
    x, (lo, hi) = ee["speedup"], ee["speedup_interval"]
    t, (tlo, thi) = ee["mitsuba_s"], ee["interval_s"]
    return (f"Mitsuba {_ms(t)} ({_range(tlo, thi, _ms)}): {x:.3g}x "
            f"({lo:.3g}-{hi:.3g}x)")


def _equal_time_words(et: dict) -> str:
    lo, hi = et["interval"]
    return (f"Mitsuba {et['mitsuba_error']:.3g} ({lo:.3g}-{hi:.3g}): "
            f"{et['ratio']:.3g}x renderlab's")


def equal_error_text(entry: dict) -> str:
    """``"61.2 ms (55.0-70.3): 5.1x (4.3-6.0)"`` or the bound, for one table cell."""
    return _comparison_text(entry, "equal_error", _equal_error_words)


def equal_time_text(entry: dict) -> str:
    """``"Mitsuba 1.2e-2 (1.1e-2-1.3e-2): 1.8x renderlab's"`` or the bound."""
    return _comparison_text(entry, "equal_time", _equal_time_words)


def table_lines(section: dict) -> list[str]:
    """The equal-error and equal-time table of a section as plain lines (``make report``
    prints them)."""
    lines = []
    ref = section["reference"]
    if section.get("mitsuba"):
        c = section["mitsuba"]
        lines.append("Mitsuba: " + ", ".join(
            f"{p['spp']} spp {_ms(p['time']['median_s'])} RMSE {p['rmse']['median']:.3g}"
            for p in c) + f"; errors against the {ref['spp']}-spp reference (noise "
            f"{ref['noise_rmse']:.2g})" if ref.get("noise_rmse") else "")
    for row in section["table"]:
        t = row["time"]
        head = (f"{row['point_id']}: {_ms(t['median_s'])} "
                f"({_range(t['min_s'], t['max_s'], _ms)})")
        if not row["claim"]:
            lines.append(f"{head}: no claim ({row['why']})")
            continue
        for m in ("rmse", "relmse", "flip"):
            entry = row.get(m) or {}
            if entry.get("error") is None:
                continue
            lines.append(f"{head}, {m} {entry['error']:.3g}: equal error "
                         f"{equal_error_text(entry)}; equal time {equal_time_text(entry)}")
    for s in section.get("skipped", []):
        lines.append(f"not plotted: {s}")
    return lines
