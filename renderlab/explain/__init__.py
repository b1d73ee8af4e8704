"""``renderlab explain``: the chapter's figures drawn from a real run of a scene.

:func:`explain` renders a scene once with recording on (``render(record=True)``: the
visibility method fills ``Result.record``, see ``registry.INPUTS["record"]``), then draws

* back-face detection (always: it is the pre-pass of every method),
* the figures of the chosen visibility method, drawn by the module its registry entry
  names (``Method.figures`` and ``Method.explain``: the ``explain.py`` of the method's
  package, e.g. :mod:`renderlab.visibility.scanline.explain`),
* shading: flat, Gouraud and Phong side by side against the reference (:mod:`.shading`),

and writes the figures and ``explain.json`` (the numbers behind them) into one folder, all
or nothing (:class:`renderlab.io.atomic.FileSet`, ``explain.json`` last).

Examples
--------
>>> import renderlab, renderlab.explain                                 # doctest: +SKIP
>>> scene = renderlab.load_scene("configs/coloured-lights.yaml",
...                              ["render.visibility=area_subdivision"])
>>> doc = renderlab.explain.explain(scene, "out/coloured-lights/explain")
>>> doc["figures"]["quadtree"]
'area_subdivision_quadtree.png'
"""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["explain", "FIGURES", "figures_for", "part_modules"]

#: The figures drawn for every method: back-face detection (the pre-pass of them all) and
#: shading, by these modules of this package.
_ALWAYS = {"backface": ("backface",), "shading": ("shading",)}


def method_figures() -> dict:
    """{visibility method: the figures it adds} from the registry (``Method.figures``);
    ``backface_only`` adds none: it is back-face detection itself."""
    from renderlab.registry import VISIBILITY

    return {name: tuple(m.figures) for name, m in VISIBILITY.items()}


def __getattr__(name):
    if name == "FIGURES":  # read from the registry each time: a method registered later counts
        return method_figures()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def figures_for(method: str) -> tuple:
    """The figure names ``explain`` writes for visibility ``method`` (in writing order)."""
    from renderlab.registry import VISIBILITY

    own = tuple(VISIBILITY[method].figures) if method in VISIBILITY else ()
    return _ALWAYS["backface"] + own + _ALWAYS["shading"]


def part_modules(method: str) -> dict:
    """{part: module} for the parts ``explain`` draws for ``method``, in order: back-face
    detection, the method's own module (``Method.explain``) when it has figures, shading.
    Each module has ``explain_part(ctx)`` and may have ``describe(numbers, name)``."""
    import importlib

    from renderlab.registry import VISIBILITY

    parts = {"backface": importlib.import_module(f"{__name__}.backface")}
    m = VISIBILITY[method] if method in VISIBILITY else None
    if m is not None and m.figures:
        parts[method] = importlib.import_module(m.explain)
    parts["shading"] = importlib.import_module(f"{__name__}.shading")
    return parts


def explain(scene, out_dir, *, row: int | None = None, reference=None) -> dict:
    """Render ``scene`` with recording on and write its figures and explain.json.

    Parameters
    ----------
    scene : renderlab.config.schema.Scene
        From :func:`renderlab.load_scene`; its ``render.visibility`` picks the figures.
    out_dir : str or Path
        Folder for the figures and ``explain.json`` (created; files of the same names are
        replaced together, or none is on error).
    row : int, optional
        The scan-line figure's pixel row; default the middle row.
    reference : None, False, str or Path
        The shading figure's reference. None: the scene's Mitsuba reference when a current
        one is cached under ``references/``, else a stand-in (Phong at 16 samples per
        pixel, said so in the figure and explain.json). A folder: the reference cache
        root, the reference rendered there with Mitsuba when missing or stale. False:
        always the stand-in.

    Returns
    -------
    dict
        The contents of explain.json: ``scene``, ``visibility`` (chosen), ``visibility_run``
        (what the plan ran), ``figures`` ({name: file name}) and one block of numbers per
        figure module (``backface``, the method's name, ``shading``), plus ``run_stats``
        (the render's counters, as run.json has them).

    Raises
    ------
    renderlab.errors.RenderlabError
        A bad row, an unwritable folder (``io.outputs.OutputError``), render errors, a
        scene whose render and figures would not fit in memory (one line, before any work).
    """
    import renderlab
    from renderlab.errors import RenderlabError
    from renderlab.explain._context import Context

    out_dir = Path(out_dir)
    h = scene.image.height
    if row is not None and not 0 <= int(row) < h:
        raise RenderlabError(f"--row {row}: outside the image's rows 0..{h - 1}; pick a row "
                             f"in that range (default the middle, {h // 2})")
    from renderlab.plan import check_memory, explain_memory, make_plan

    # the figures' peak comes after the render's: refuse up front what would not fit
    check_memory(make_plan(scene).memory.with_stage("explain", explain_memory(scene)))
    seed = {} if row is None else {"row": int(row)}
    result = renderlab.render(scene, record=seed)
    ctx = Context(scene=scene, result=result, row=h // 2 if row is None else int(row),
                  reference=reference)
    method = result.plan.visibility
    doc = {"scene": scene.name, "source": str(scene.source) if scene.source else None,
           "image": [scene.image.width, h], "samples": result.plan.samples,
           "visibility": method, "visibility_run": result.plan.visibility_run,
           "shading": list(result.plan.shading_methods), "figures": {}}
    files: dict[str, bytes] = {}
    for part, module in part_modules(method).items():
        figs, numbers = module.explain_part(ctx)
        for name, (filename, data) in figs.items():
            doc["figures"][name] = filename
            files[filename] = data
        doc[part] = numbers
    doc["run_stats"] = _jsonable({k: v for k, v in result.stats.items() if k != "warnings"})
    _write(out_dir, files, doc)
    return doc


def _jsonable(obj):
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _write(out_dir: Path, files: dict, doc: dict) -> None:
    """Every figure, then explain.json, as one FileSet (all or none)."""
    from renderlab.io.atomic import FileSet
    from renderlab.io.outputs import OutputError, write_error_message

    text = json.dumps(_jsonable(doc), indent=2, allow_nan=False) + "\n"
    try:
        with FileSet(out_dir) as fs:
            for name, data in files.items():
                with fs.open(name) as fh:
                    fh.write(data)
            with fs.open("explain.json") as fh:
                fh.write(text.encode("utf-8"))
            fs.commit()
    except OSError as exc:
        raise OutputError(write_error_message(out_dir, exc)) from None
