"""The accuracy report's ``index.html``: self-contained (styles and script inline, images
in ``img/`` beside it, no network request), at most 1400 px wide.

Per scene: a flip view per point (click an image to cycle it render -> reference -> error
heatmap; F or space moves every image to the next view together), the error heatmap's
colour bar (magma, 0 to the largest error, as ``compare`` draws it), a table of accuracy
(the metrics ``renderlab compare`` prints, the error percentiles, the reference's noise,
the visibility mismatch) and a table of time (the warm render's median and min-max over
its repeats, the first render of the job apart, each stage in ms in pipeline order,
writing the files last). Sweeps get their time-against-error plot, Mitsuba's measured
curve and the equal-error / equal-time table (:mod:`renderlab.report.sweeps`). On load, a
small script writes into ``<body>`` ``data-images-loaded`` (images with naturalWidth >
0), ``data-images``, ``data-table-rows`` (JSON: rows per method table) and
``data-width`` (the page's scroll width), for headless checks.

The page is rendered by Jinja2 with autoescape on, from the templates shipped in
``renderlab/report/templates/``: every value read from a file is escaped, and numbers go
through the ``num`` and ``ms`` filters, which print ``n/a`` for anything that is not a
number. Images are copied or made only from inside the report's folders
(:class:`renderlab.report.image_roots.ImageRoots`): any other is withheld, the page says
so in its place and a warning line names the file.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

__all__ = ["write_page", "number_text", "ms_text"]

#: The time table's columns: these four, each stage, then the last.
_TIME_HEAD = ["method", "point", "render ms, warm median (min-max)", "first render ms",
              "plan skips"]
#: A sweep's equal-error / equal-time table's columns.
_TRADEOFF_HEAD = ["point", "method", "renderlab ms (min-max)", "metric", "renderlab error",
                  "equal error: Mitsuba's time, renderlab's speed-up",
                  "equal time: Mitsuba's error"]


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def number_text(v, spec: str = ".4g") -> str:
    """The ``num`` filter: ``v`` formatted by ``spec``; ``n/a`` for anything not a number
    (None, a string, a list: nothing a file holds is printed as it is)."""
    if not _is_number(v):
        return "n/a"
    try:
        return format(v, spec)
    except ValueError:          # "d" of a float
        return format(v, ".4g")


def ms_text(seconds) -> str:
    """The ``ms`` filter: seconds as milliseconds, 3 significant digits; else ``n/a``."""
    return f"{seconds * 1e3:.3g}" if _is_number(seconds) else "n/a"


def _magma_gradient() -> str:
    """The CSS gradient of matplotlib's magma, the error heatmap's colour map."""
    from matplotlib import colormaps

    cmap = colormaps["magma"]
    stops = []
    for k in range(9):
        r, g, b, _ = cmap(k / 8)
        stops.append(f"rgb({r * 255:.0f},{g * 255:.0f},{b * 255:.0f}) {k * 12.5:g}%")
    return "linear-gradient(to right," + ",".join(stops) + ")"


def _reference_png(ref_path, dest: Path) -> bool:
    from matplotlib.image import imsave

    import numpy as np

    from renderlab.color.srgb import linear_to_srgb
    from renderlab.reference.cache import load_reference

    try:
        ref = load_reference(ref_path)
    except Exception:  # noqa: BLE001 - the page shows the others
        return False
    imsave(dest, np.clip(np.asarray(linear_to_srgb(ref.rgb), np.float32), 0, 1), format="png")
    return True


def _images(row, img_dir: Path, roots, warn) -> tuple[list[str], list[str]]:
    """Copy / make render, reference and error PNGs: (their paths relative to the page,
    the names of those withheld, outside ``roots``)."""
    from renderlab.report.image_roots import WITHHELD
    from renderlab.report.records import shown

    stem = _slug(f"{row['scene']}-{row['point_id'] or 'scene'}")
    folder = Path(row["out"])
    ref_path = row["reference"].get("path")
    made, withheld = [], []
    sources = [("render", folder / "image.png", False),
               ("reference", ref_path, True),
               ("error heatmap", folder / "compare" / "error.png", False)]
    for (view, src, is_reference), suffix in zip(sources, ("render", "reference", "error")):
        if not src:
            continue
        dest = img_dir / f"{stem}_{suffix}.png"
        inside = roots.folder_inside(src) if is_reference else roots.inside(src)
        if not inside:
            withheld.append(view)
            where, fix = ((f"{folder}/compare/metrics.json: reference.path",
                           "give --root the reference folder it is in") if is_reference
                          else (str(src), "put the file itself there, not a link to it"))
            warn(f"report: {shown(where)}: {view} {WITHHELD} ({shown(_resolved(src))}); "
                 f"not read, not copied; {fix}")
            continue
        ok = _reference_png(src, dest) if is_reference else Path(src).is_file()
        if ok and not is_reference:
            shutil.copyfile(src, dest)
        if ok:
            made.append(f"img/{dest.name}")
    return made, withheld


def _resolved(path) -> str:
    try:
        return str(Path(path).resolve())
    except (OSError, RuntimeError, ValueError):
        return "a link that does not resolve"


def _views(group, img_dir: Path, roots, warn, first: int) -> list[dict]:
    """Per row of a scene: the row, its images, the values that regressed, its size."""
    views, idx = [], first
    for r in group:
        srcs, withheld = _images(r, img_dir, roots, warn)
        w = (r.get("image") or {}).get("width")
        w = w if isinstance(w, int) and not isinstance(w, bool) and w > 0 else 64
        zoom = max(1, 320 // w)
        if srcs:
            idx += 1
        views.append({"row": r, "srcs": srcs, "withheld": withheld, "idx": idx,
                      "width": w * zoom, "zoom": zoom,
                      "worse": {x["what"] for x in r.get("regressions", [])}})
    return views


def _environment():
    """The Jinja2 environment of the package's templates: autoescape on everywhere, an
    undefined name an error (a template's typo fails the tests, never prints blank)."""
    import jinja2

    from renderlab.report.sweeps import equal_error_text, equal_time_text

    env = jinja2.Environment(loader=jinja2.PackageLoader("renderlab.report", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             keep_trailing_newline=True)
    env.filters.update(num=number_text, ms=ms_text, equal_error=equal_error_text,
                       equal_time=equal_time_text)
    return env


def write_page(results: dict, out, *, roots, warn) -> Path:
    """Write ``out/index.html`` (and ``out/img/``) for ``results`` (see build_report).

    Parameters
    ----------
    results : dict
        ``results.json``'s dict; its ``warnings`` (a list) are listed on the page, with
        those of the images withheld here.
    out : str or Path
    roots : renderlab.report.image_roots.ImageRoots
        The folders images may be read from.
    warn : callable(str)
        Called with one line per image withheld.
    """
    from renderlab.io.atomic import write_text_atomic
    from renderlab.report.image_roots import WITHHELD
    from renderlab.report.results import METRICS
    from renderlab.timing import in_pipeline_order

    out = Path(out)
    img_dir = out / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    rows = results["rows"]
    by_scene: dict = {}
    for r in rows:
        by_scene.setdefault((r["file"], r["scene"]), []).append(r)
    groups, idx = [], 0
    for (file, scene), group in by_scene.items():
        views = _views(group, img_dir, roots, warn, idx)
        idx = max([idx, *(v["idx"] for v in views)])
        stages = in_pipeline_order({s for r in group for s in r["stages_ms"]})
        groups.append({"file": file, "scene": scene, "views": views, "stages": stages,
                       "time_head": _TIME_HEAD[:4] + [f"{s} ms" for s in stages]
                       + _TIME_HEAD[4:],
                       "gates": [(r, g) for r in group for g in r["gates"]]})
    text = _environment().get_template("index.html.j2").render(
        rows=rows, paths=results["paths"], generated=results["generated"],
        gates_failed=results.get("gates_failed", []), baseline=results.get("baseline"),
        warnings=results.get("warnings", []), groups=groups, metrics=METRICS,
        accuracy_head=["method", "point", "status", *METRICS, "ref. noise",
                       "visibility mismatch"],
        tradeoff_head=_TRADEOFF_HEAD, sweeps=results.get("sweeps", []),
        gradient=_magma_gradient(), withheld=WITHHELD)
    page = out / "index.html"
    write_text_atomic(page, text)
    return page
