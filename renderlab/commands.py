"""The ``renderlab reference`` and ``renderlab compare`` commands.

They sit above everything they drive: the pipeline renders, ``reference`` makes or finds
the Mitsuba ground truth, ``report.compare`` scores and writes the files; here is only
what the command line adds (folder names, the ``expect`` gate, what is printed).
"""

from __future__ import annotations

import math
from pathlib import Path

import renderlab
from renderlab.io.outputs import output_folder_name
from renderlab.reference import make_reference, reference_hash
from renderlab.report.compare import compare_result
from renderlab.scene.build import build_geometry

__all__ = ["reference_command", "compare_command", "check_expectations",
           "reference_folder_name"]


def _scene_and_geometry(scene_path, overrides=(), up=None):
    scene = renderlab.load_scene(scene_path, overrides, up=up)
    return scene, build_geometry(scene, scene.base_dir)


def _describe(res) -> str:
    m = res.meta
    if res.status == "cached":
        return (f"{m.get('name')}: up to date in {res.path}/ (hash {str(m.get('hash'))[:12]}); "
                f"nothing rendered")
    seconds = float((m.get("seconds") or {}).get("make_reference", 0))
    return (f"{m.get('name')}: rendered {m.get('kind')} reference, {m.get('spp')} spp, "
            f"variant {m.get('variant')}, {seconds:.1f} s -> {res.path}/")


def reference_folder_name(name: str, digest: str, as_written: str) -> str:
    """The reference folder of a scene variant: ``name`` when its reference hash
    ``digest`` is that of the scene as written (``as_written``), else ``name-<hash10>``,
    so a variant never overwrites the reference of the scene as written."""
    return name if digest == as_written else f"{name}-{digest[:10]}"


def _folder_name(scene, geometry, overrides, up=None):
    """The scene's name; with overrides (or a mesh's ``--up``) that change the reference,
    name + short hash, so a variant never overwrites the reference of the scene as written
    (e.g. a committed one)."""
    if not overrides and up is None:
        return scene.name
    digest = reference_hash(scene, geometry)
    return reference_folder_name(scene.name, digest,
                                 reference_hash(*_scene_and_geometry(scene.source)))


def reference_command(scene_path, overrides, root, force, up=None) -> int:
    """Make (or find cached) the reference of one scene and say which.

    Parameters
    ----------
    scene_path : str or Path
    overrides : list of str
        ``dotted.key=value``.
    root : str or Path
        The reference cache folder.
    force : bool
        Render even when the cached reference is current.
    up : {"x", "y", "z"}, optional
        A mesh file's up axis (``--up``; see :func:`renderlab.load_scene`).

    Returns
    -------
    int
        Exit code (0).
    """
    scene, geometry = _scene_and_geometry(scene_path, overrides, up)
    name = _folder_name(scene, geometry, overrides, up)
    print(_describe(make_reference(scene, geometry, root, name=name, force=force)))
    return 0


def check_expectations(scene, metrics: dict) -> list[str]:
    """Lines for each ``expect`` gate the metrics fail (empty when all pass or none set)."""
    exp = scene.expect
    failed = []
    if exp is None:
        return failed

    def number(section, key):
        """The metric, or None when absent or not a finite number (a gate on it fails)."""
        part = metrics.get(section) if isinstance(metrics, dict) else None
        value = part.get(key) if isinstance(part, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return None
        return value if math.isfinite(value) else None

    def shown(value):
        return "missing (n/a)" if value is None else f"{value:.4g}"

    rmse = number("image", "rmse")
    if exp.max_rmse is not None and (rmse is None or not rmse <= exp.max_rmse):
        failed.append(f"expect.max_rmse: {exp.max_rmse} but RMSE is {shown(rmse)}")
    mis = number("visibility", "mismatch_fraction")
    if exp.max_visibility_mismatch is not None and (
            mis is None or not mis <= exp.max_visibility_mismatch):
        failed.append(f"expect.max_visibility_mismatch: {exp.max_visibility_mismatch} "
                      f"but the mismatch is {shown(mis)}")
    for key in ("p50_abs_error", "p95_abs_error", "p99_abs_error"):
        bound = getattr(exp, key, None)
        if bound is None:
            continue
        value = number("image", key)
        if value is None or not value <= bound:
            failed.append(f"expect.{key}: {bound} but the {key[:3]} absolute error is "
                          f"{shown(value)}")
    return failed


def _table(scene, metrics: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    im, vis, ref = metrics["image"], metrics["visibility"], metrics["reference"]
    t = Table(title=f"{scene.name} vs {ref.get('kind')} reference "
                    f"({ref.get('spp')} spp, {ref.get('variant')})")
    t.add_column("metric")
    t.add_column("value", justify="right")

    def fmt(v, spec=".5g"):
        return "n/a" if v is None else format(v, spec)

    for key in ("rmse", "relmse", "psnr", "ssim", "flip", "max_abs_error"):
        if key in im:
            t.add_row(key, fmt(im[key]))
    t.add_row("reference noise (RMS std. error)", fmt(ref.get("noise_rmse")))
    t.add_row("visible object differs (fraction)", fmt(vis.get("mismatch_fraction")))
    t.add_row("  away from silhouettes", fmt(vis.get("mismatch_fraction_interior")))
    for key in ("depth_rel_error_mean", "depth_rel_error_max"):
        if key in vis:
            t.add_row(key.replace("_", " "), fmt(vis[key]))
    Console().print(t)


def _method_table(metrics: dict) -> None:
    """Print one row for the whole image and one per shading method.

    Parameters
    ----------
    metrics : dict
        ``compare``'s result; nothing is printed without ``by_method``. A method whose row
        has no pixel shows ``n/a`` and its reason (``why``) on a line below the table.
    """
    from rich.console import Console
    from rich.table import Table

    by = metrics.get("by_method") or {}
    if not by:
        return
    cols = [("rmse", "rmse"), ("psnr", "psnr"), ("flip", "flip"),
            ("p95_abs_error", "p95 abs"), ("max_abs_error", "max abs")]
    t = Table(title="by shading method",
              caption="A method's row: the pixels where renderlab and the reference both see "
                      "an object shaded by it (the two object id maps); SSIM is whole-image "
                      "only, relmse and p50 / p99 are in metrics.json. The whole image counts "
                      "every pixel, background included.",
              caption_justify="left")
    t.add_column("pixels of")
    t.add_column("pixels", justify="right")
    for _, head in cols:
        t.add_column(head, justify="right")

    def fmt(v):
        return "n/a" if v is None else format(v, ".4g")

    im = metrics["image"]
    t.add_row("whole image", str(im.get("pixels", "")), *(fmt(im.get(k)) for k, _ in cols))
    reasons = []
    for method, row in by.items():
        objects = row.get("objects") or []
        name = method if objects == [method] else f"{method} ({', '.join(objects)})"
        if row.get("why"):
            name += " *"
            reasons.append(f"* {method}: {row['why']}")
        t.add_row(name, str(row.get("pixels", 0)), *(fmt(row.get(k)) for k, _ in cols))
    Console().print(t)
    for line in reasons:
        print(line)


def compare_command(scene_path, overrides, out, root, up=None) -> int:
    """Render a scene, compare it with its reference, print the table, check ``expect``.

    ``scene_path, overrides, root, up``: as :func:`reference_command` (the reference is
    rendered in ``root`` when missing or stale).

    Parameters
    ----------
    out : str or Path or None
        Report folder (default ``out/<name>/compare``).

    Returns
    -------
    int
        Exit code: 1 when an ``expect`` gate fails, else 0.
    """
    scene = renderlab.load_scene(scene_path, overrides, up=up)
    result = renderlab.render(scene)
    ref = make_reference(scene, result.geometry, root,
                         name=_folder_name(scene, result.geometry, overrides, up))
    print(_describe(ref))
    out = Path(out) if out else Path("out") / output_folder_name(scene.name) / "compare"
    metrics = compare_result(result, ref.images or ref.path, out)
    _table(scene, metrics)
    _method_table(metrics)
    print(f"wrote {out}/metrics.json, error.png, side_by_side.png")
    failed = check_expectations(scene, metrics)
    for line in failed:
        print(f"renderlab: expectation failed: {line}")
    return 1 if failed else 0
