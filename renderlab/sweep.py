"""Running a sweep in this process: every point rendered, one geometry build and one
reference per group of points that can share them, and a summary.

:func:`renderlab.config.sweep.sweep_points` decides the points; this module renders them
one after another (``renderlab batch`` spreads the same points over processes). Each point
is validated like a render (its scene loaded with the point's overrides and planned)
before anything is rendered; a point that fails is reported in one line and the others
still run.

Reuse, recorded in each point's plan (``run.json``) and in ``sweep.json``:

- points whose objects and materials agree (:func:`renderlab.scene.build.geometry_key`:
  they differ only in methods, samples, lights, camera, image or outputs) share one
  geometry build; the later ones' plan says ``geometry: reused: built for point ...``;
- points whose reference hash agrees (they differ only in renderlab-only choices: the
  methods, samples, outputs; see ``reference/cache.py``) share one reference folder; with
  ``compare`` it is made (or found current) once.

Output: ``OUT/<point-id>/`` (the image files and ``run.json``) per point and
``OUT/sweep.json``; ``OUT`` defaults to ``out/<scene name>``.
"""

from __future__ import annotations

import contextlib
import json
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable, Iterable, Optional

from renderlab.config.loader import load_scene
from renderlab.config.sweep import SweepPoint, axes_text, sweep_points
from renderlab.errors import RenderlabError, SceneError
from renderlab.plan import Step, make_plan

__all__ = ["run_sweep", "check_sweep", "SWEEP_FILE"]

SWEEP_FILE = "sweep.json"


def _error_lines(exc: Exception) -> list[str]:
    return list(exc.problems) if isinstance(exc, SceneError) else str(exc).splitlines()


def _points(path, choices) -> tuple[object, list[SweepPoint]]:
    base = load_scene(path)
    return base, sweep_points(base, choices)


def _load_point(path, point: SweepPoint):
    """The point's scene, validated and planned (raises RenderlabError)."""
    scene = load_scene(path, point.overrides)
    make_plan(scene)
    return scene


def check_sweep(path, overrides: Iterable = ()) -> list[str]:
    """``renderlab validate`` for one scene: the plan of the scene, or of every point of
    its sweep; one line per problem, each point's led by ``sweep point <id>:``.

    Parameters
    ----------
    path : str or Path
    overrides : iterable of str
        Applied as in ``renderlab render``: one on a sweep axis restricts that axis.
    """
    scene = load_scene(path, overrides)
    if not scene.sweep:
        try:
            make_plan(scene)
        except RenderlabError as exc:
            return [f"{path}: {line}" for line in _error_lines(exc)]
        return []
    _, points = _points(path, [_as_choice(o) for o in overrides])
    problems = []
    for p in points:
        try:
            _load_point(path, p)
        except RenderlabError as exc:
            problems += [f"{path}: sweep point {p.point_id}: {_strip(line, path)}"
                         for line in _error_lines(exc)]
    return problems


def _as_choice(override):
    """A plain ``path=value`` override as a one-valued sweep choice."""
    from renderlab.config.overrides import parse_override

    if not isinstance(override, str):
        return override
    _, value = parse_override(override)
    return override.partition("=")[0].strip(), [value]


def _strip(line: str, path) -> str:
    head = f"{path}: "
    return line[len(head):] if line.startswith(head) else line


def _methods(result) -> dict:
    plan = result.plan
    return {"visibility": plan.visibility, "visibility_run": plan.visibility_run,
            "shading": list(plan.shading_methods), "specular": plan.specular,
            "samples": plan.samples}


def _short(ids: list[str], n: int = 3) -> str:
    return ", ".join(ids[:n]) + (f" and {len(ids) - n} more" if len(ids) > n else "")


def run_sweep(path, choices: Iterable = (), out=None, *, compare: bool = False,
              root="references", dry_run: bool = False,
              progress: Optional[Callable[[str, dict], None]] = None,
              repeat: int | None = None) -> dict:
    """Render every point of a scene's sweep.

    Parameters
    ----------
    path : str or Path
        The scene file (YAML or a mesh file).
    choices : iterable of str or (str, list)
        Command-line choices and overrides (:func:`~renderlab.config.sweep.sweep_points`).
    out : str or Path, optional
        The sweep's folder (default ``out/<scene name>``): ``<point-id>/`` per point and
        ``sweep.json``.
    compare : bool
        Also score each point against its Mitsuba reference (made once per reference
        group, in ``root``): ``<point-id>/compare/`` and metrics in ``sweep.json``.
    root : str or Path
        The reference cache folder.
    dry_run : bool
        Validate, group and write nothing: the summary says what would run.
    progress : callable(event, entry), optional
        Called with ``"start"`` (entry: the sweep's ``total`` points) and ``"point"``
        (entry: the point's summary) as the sweep goes.
    repeat : int, optional
        Timed renders per point after an untimed first one (:mod:`renderlab.timing`;
        default :data:`renderlab.timing.DEFAULT_REPEAT`, 0: render once).

    Returns
    -------
    dict
        What ``sweep.json`` holds: ``name``, ``scene``, ``axes``, ``points`` (each: index,
        id, choices, status ``ok`` / ``failed`` / ``planned``, error, out, methods,
        timings_s, total_s, timing (warm, repeated: :meth:`RenderTiming.as_dict`),
        geometry and reference reuse, metrics), ``geometry_builds``,
        ``reference_groups``, ``failed``, ``seconds``.

    Raises
    ------
    RenderlabError
        The scene file as written is invalid, or the sweep itself is (bad choices, too
        many points), or another batch or sweep holds ``out``
        (:class:`renderlab.io.folder_lock.FolderInUse`). Problems of single points are
        reported in their entries instead.
    """
    with contextlib.ExitStack() as held:
        return _run_sweep(held, path, choices, out, compare, root, dry_run, progress, repeat)


def _run_sweep(held, path, choices, out, compare, root, dry_run, progress, repeat) -> dict:
    """:func:`run_sweep`'s work; the sweep's folder is held (``io/folder_lock.py``) in
    ``held`` once it is known, unless nothing is written (``dry_run``)."""
    from renderlab.commands import reference_folder_name
    from renderlab.io.atomic import write_text_atomic
    from renderlab.io.folder_lock import hold_folder
    from renderlab.io.outputs import output_folder_name
    from renderlab.reference import reference_hash
    from renderlab.scene.build import build_geometry, geometry_key

    t_start = time.perf_counter()
    progress = progress or (lambda event, entry: None)
    base, points = _points(path, choices)
    folder = Path(out) if out is not None else Path("out") / output_folder_name(base.name)
    if not dry_run:
        held.enter_context(hold_folder(folder))
    entries, scenes = [], {}
    for p in points:
        entry = {"index": p.index, "id": p.point_id,
                 "choices": {k: v for k, v in p.choices}, "status": "planned",
                 "error": None, "out": str(folder / p.point_id)}
        try:
            scenes[p.index] = _load_point(path, p)
        except RenderlabError as exc:
            entry.update(status="failed", error=" | ".join(
                _strip(line, path) for line in _error_lines(exc)))
        entries.append(entry)
    progress("start", {"total": len(points), "name": base.name, "axes": axes_text(points)})

    keys = {i: geometry_key(sc) for i, sc in scenes.items()}
    groups: dict = {}                       # geometry key -> point indices, in order
    for i, key in keys.items():
        groups.setdefault(key, []).append(i)
    hashes: dict = {}
    as_written: list = []                   # the reference hash of the scene as written

    def group_built(key, geometry):
        """Hash the group's points (same geometry) and, once, the scene as written."""
        for j in groups[key]:
            hashes[j] = reference_hash(scenes[j], geometry)
        if not as_written:
            k0 = geometry_key(base)
            as_written.append(reference_hash(base, geometry if k0 == key else
                                             build_geometry(base, base.base_dir)))

    built: dict = {}                        # geometry key -> (Geometry or None, builder id)
    made_refs: dict = {}
    for p, entry in zip(points, entries):
        i = p.index
        if i not in scenes:
            progress("point", entry)
            continue
        key = keys[i]
        geo, first = built.get(key, (None, None))
        members = groups[key]
        try:
            if dry_run:
                if geo is None and first is None:
                    geo = build_geometry(scenes[i], scenes[i].base_dir)
                    group_built(key, geo)
                    built[key] = (geo, p.point_id)
                result = None
            else:
                result, timing = renderlab_render(scenes[i], geo, first, repeat)
                if first is None:
                    group_built(key, result.geometry)
            h = hashes[i]
            name = reference_folder_name(base.name, h, as_written[0])
            sharing = [points[j].point_id for j in members if hashes.get(j) == h]
            entry["geometry"] = {"built": first is None, "reused_from": first,
                                 "shared_with": [points[j].point_id for j in members
                                                 if j != i]}
            entry["reference"] = {"hash": h, "folder": str(Path(root) / name),
                                  "shared_with": [x for x in sharing if x != p.point_id]}
            if result is not None:
                _finish_point(p, result, timing, entry, folder, h, sharing, name, compare,
                              root, made_refs, len(points), base.name)
            if first is None:
                built[key] = (result.geometry if result is not None else geo, p.point_id)
        except (RenderlabError, OSError) as exc:
            entry.update(status="failed", error=" | ".join(_error_lines(exc)))
        if i == members[-1] and key in built:   # the group is done: free its geometry
            built[key] = (None, built[key][1])
        progress("point", entry)

    ref_groups: dict = {}
    for i, h in hashes.items():
        if entries[i]["status"] != "failed":
            ref_groups.setdefault(h, []).append(points[i].point_id)
    axes: dict = {}
    for pt in points:
        for k, v in pt.choices:
            vals = axes.setdefault(k, [])
            if v not in vals:
                vals.append(v)
    summary = {
        "name": base.name, "scene": str(base.source) if base.source else None,
        "axes": axes, "points": entries, "geometry_builds": len(groups),
        "reference_groups": [
            {"hash": h, "folder": str(Path(root) / reference_folder_name(
                base.name, h, as_written[0])), "points": ids}
            for h, ids in ref_groups.items()],
        "failed": sum(e["status"] == "failed" for e in entries),
        "dry_run": dry_run, "seconds": round(time.perf_counter() - t_start, 6),
    }
    if not dry_run:
        try:
            write_text_atomic(folder / SWEEP_FILE, json.dumps(summary, indent=2) + "\n")
        except OSError as exc:
            raise RenderlabError(f"cannot write {folder / SWEEP_FILE} ({exc.strerror or exc}); "
                                 f"choose another --out folder") from exc
    return summary


def renderlab_render(scene, geometry, first, repeat=None):
    """One point's render, with the group's geometry when an earlier point built it, timed
    warm (:func:`renderlab.pipeline.time_render`): (Result, RenderTiming)."""
    from renderlab.pipeline import time_render
    from renderlab.timing import DEFAULT_REPEAT

    return time_render(scene, DEFAULT_REPEAT if repeat is None else max(0, int(repeat)),
                       geometry=geometry if first else None,
                       geometry_from=f"point {first}" if first else None)


def _finish_point(p, result, timing, entry, folder, digest, sharing, ref_name, compare,
                  root, made_refs, total, name) -> None:
    """Record the reuse in the point's plan, write its files, score it if asked."""
    from renderlab.io.outputs import write_outputs

    others = [s for s in sharing if s != p.point_id]
    note = (f"{ref_name} (hash {digest[:12]}): "
            + (f"shared with {len(others)} other point(s): {_short(others)}" if others
               else "this point's own"))
    plan = replace(result.plan, steps=list(result.plan.steps) + [
        Step("reference", bool(compare), note if compare else f"not compared; {note}")])
    result = replace(result, plan=plan)
    first = entry["geometry"]["reused_from"]
    result.stats["sweep"] = {"name": name, "point_id": p.point_id, "index": p.index,
                             "of": total, "choices": {k: v for k, v in p.choices},
                             "overrides": p.as_dict()["overrides"],
                             "geometry_reused_from": first, "reference_hash": digest,
                             "summary": f"../{SWEEP_FILE}"}
    out_dir = folder / p.point_id
    t0 = time.perf_counter()
    try:
        write_outputs(result, out_dir, timing=timing)
    except OSError as exc:
        raise RenderlabError(f"cannot write into {out_dir}/ ({exc.strerror or exc}); "
                             f"choose another --out folder") from exc
    timings = dict(result.timings, write=time.perf_counter() - t0)
    entry.update(status="ok", methods=_methods(result),
                 warnings=list(result.stats.get("warnings", [])),
                 faces=result.stats["faces"],
                 timings_s={k: round(v, 6) for k, v in timings.items()},
                 total_s=round(sum(timings.values()), 6),
                 timing=timing.with_write(timings["write"]).as_dict())
    if compare:
        from renderlab.commands import check_expectations
        from renderlab.reference import make_reference
        from renderlab.report.compare import compare_result

        if digest not in made_refs:
            made_refs[digest] = make_reference(result.scene, result.geometry, root,
                                               name=ref_name)
        ref = made_refs[digest]
        metrics = compare_result(result, ref.images or ref.path, out_dir / "compare")
        entry["metrics"] = {"rmse": metrics["image"].get("rmse"),
                            "psnr": metrics["image"].get("psnr"),
                            "ssim": metrics["image"].get("ssim"),
                            "visibility_mismatch": metrics["visibility"].get(
                                "mismatch_fraction"),
                            "expect_failed": check_expectations(result.scene, metrics)}
        entry["reference"]["status"] = ref.status
        entry["metrics"]["files"] = str(out_dir / "compare")
