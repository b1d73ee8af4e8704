"""The ``renderlab explain`` command: load a scene, run :func:`renderlab.explain.explain`,
print one line per figure written."""

from __future__ import annotations

from pathlib import Path

__all__ = ["explain_command", "DESCRIPTION", "examples"]

DESCRIPTION = (
    "Render SCENE with its chosen methods, recording what the visibility method did, and "
    "write the chapter's figures (PNG; an animated PNG for the depth sort) and explain.json "
    "(the numbers behind them) into DIR (default out/<name>/explain/): back-face "
    "detection, the chosen visibility method's figures, and flat / Gouraud / Phong against "
    "the reference. Arguments containing '=' are overrides. Options and overrides may come "
    "in any order.")

_EXAMPLES = """examples:
  renderlab explain configs/coloured-lights.yaml render.visibility=area_subdivision
  renderlab explain configs/coloured-lights.yaml render.visibility=scanline --row 60
  renderlab explain --out out/ds configs/concave-torus.yaml render.visibility=depth_sort   (any order)
  renderlab explain configs/spheres-shading.yaml render.visibility=abuffer render.samples=4
  renderlab explain configs/spheres-shading.yaml --root references   make the Mitsuba reference

Figures per render.visibility (besides backface and shading):
{figures}
The shading figure's reference is the scene's Mitsuba reference when a current one is
cached under references/ (with --root DIR: there, rendered when missing), otherwise a
stand-in, renderlab Phong at 16 samples per pixel, labelled as such.
"""


def examples() -> str:
    """The command's ``--help`` epilog, its figure list read from the registry."""
    from renderlab.explain import method_figures

    rows = [f"  {name:<18}{', '.join(figs)}" for name, figs in method_figures().items()
            if figs]
    return _EXAMPLES.format(figures="\n".join(rows))


def explain_command(scene_path, overrides, out, row, root, up=None) -> int:
    """Run ``explain`` on one scene file and print what was written.

    Parameters
    ----------
    scene_path : Path
    overrides : list of str
    out : Path or None
        Default ``out/<scene name>/explain``.
    row : int or None
    root : Path or None
        Reference cache folder to render the Mitsuba reference into when missing; None:
        use a cached one under ``references/`` or the stand-in.
    up : {"x", "y", "z"}, optional
        A mesh file's up axis (``--up``; see :func:`renderlab.load_scene`).

    Returns
    -------
    int
        0.
    """
    import renderlab
    from renderlab.explain import explain
    from renderlab.io.outputs import output_folder_name

    scene = renderlab.load_scene(scene_path, overrides, up=up)
    if scene.sweep:  # explain draws one run: name the point, in this command's words
        from renderlab.errors import RenderlabError

        axis, values = next(iter(scene.sweep.items()))
        raise RenderlabError(
            f"sweep: {scene_path} is a sweep ({' x '.join(scene.sweep)}); explain one point "
            f"of it with overrides, e.g. `renderlab explain {scene_path} sweep=null "
            f"{axis}={values[0]}`")
    if out is None:
        out = Path("out") / output_folder_name(scene.name or Path(scene_path).stem,
                                               fallback=Path(scene_path).stem) / "explain"
    doc = explain(scene, out, row=row, reference=root)
    for name, filename in doc["figures"].items():
        print(f"{out}/{filename}: {name}{_what(doc, name)}")
    print(f"{out}/explain.json: the numbers ({doc['visibility']}"
          + (f", run as {doc['visibility_run']}" if doc["visibility_run"] != doc["visibility"]
             else "") + ")")
    return 0


def _what(doc, name) -> str:
    """A few words on a figure for its printed line, from the ``describe`` of the module that
    drew it (:func:`renderlab.explain.part_modules`); empty when it has none."""
    from renderlab.explain import part_modules

    for part, module in part_modules(doc["visibility"]).items():
        describe = getattr(module, "describe", None)
        if describe is not None and isinstance(doc.get(part), dict):
            text = describe(doc[part], name)
            if text:
                return f" ({text})"
    return ""
