"""``renderlab explain``: the chapter's figures drawn from a real run of a scene.

:func:`explain` renders a scene once with recording on (``render(record=True)``: the
visibility method fills ``Result.record``, see ``registry.INPUTS["record"]``), then draws

* back-face detection (always: it is the pre-pass of every method),
* the figures of the chosen visibility method (one module each: :mod:`.zbuffer`,
  :mod:`.scanline`, :mod:`.depth_sort`, :mod:`.area_subdivision`, :mod:`.abuffer`),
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

__all__ = ["explain", "FIGURES", "figures_for"]

#: The figures each visibility method adds to back-face detection and shading (the keys of
#: explain.json's ``figures``). ``backface_only`` is back-face detection itself.
FIGURES = {
    "backface_only": (),
    "zbuffer": ("depth", "depth_complexity"),
    "scanline": ("scanline_row", "scanline_coherence"),
    "depth_sort": ("depth_sort_animation",),
    "area_subdivision": ("quadtree",),
    "abuffer": ("abuffer_fragments", "abuffer_zoom"),
}
_ALWAYS = ("backface", "shading")


def figures_for(method: str) -> tuple:
    """The figure names ``explain`` writes for visibility ``method`` (in writing order)."""
    return ("backface",) + FIGURES.get(method, ()) + ("shading",)


def _modules():
    from renderlab.explain import (
        abuffer,
        area_subdivision,
        backface,
        depth_sort,
        shading,
        zbuffer,
    )
    from renderlab.explain import scanline as scanline_

    return {"backface": backface, "zbuffer": zbuffer, "scanline": scanline_,
            "depth_sort": depth_sort, "area_subdivision": area_subdivision,
            "abuffer": abuffer, "shading": shading}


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
        A bad row, an unwritable folder (``io.outputs.OutputError``), render errors.
    """
    import renderlab
    from renderlab.errors import RenderlabError
    from renderlab.explain._context import Context

    out_dir = Path(out_dir)
    h = scene.image.height
    if row is not None and not 0 <= int(row) < h:
        raise RenderlabError(f"--row {row}: outside the image's rows 0..{h - 1}; pick a row "
                             f"in that range (default the middle, {h // 2})")
    seed = {} if row is None else {"row": int(row)}
    result = renderlab.render(scene, record=seed)
    ctx = Context(scene=scene, result=result, row=h // 2 if row is None else int(row),
                  reference=reference)
    mods = _modules()
    method = result.plan.visibility
    doc = {"scene": scene.name, "source": str(scene.source) if scene.source else None,
           "image": [scene.image.width, h], "samples": result.plan.samples,
           "visibility": method, "visibility_run": result.plan.visibility_run,
           "shading": list(result.plan.shading_methods), "figures": {}}
    files: dict[str, bytes] = {}
    parts = ["backface"] + ([method] if FIGURES.get(method) else []) + ["shading"]
    for part in parts:
        figs, numbers = mods[part].explain_part(ctx)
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
