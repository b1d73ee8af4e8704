"""The ``renderlab`` command."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from renderlab.errors import RenderlabError

__all__ = ["main"]

_EPILOG = """examples:
  renderlab render configs/spheres-shading.yaml
  renderlab render configs/spheres-shading.yaml render.shading=gouraud image.width=320 --out out/try
  renderlab validate configs/*.yaml
  renderlab reference configs/spheres-shading.yaml
  renderlab compare configs/spheres-shading.yaml
"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="renderlab", epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Render YAML scenes with the course's visible-surface, illumination and "
                    "shading methods, and measure them against Mitsuba 3.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    r = sub.add_parser("render", help="render scenes to PNG / EXR and run.json",
                       description="Render each SCENE into DIR (default out/<name>/): "
                                   "image.png (sRGB), image.exr (linear RGB + Z) and run.json. "
                                   "Arguments containing '=' are overrides applied to every "
                                   "scene. A failing scene is reported; the others still render.")
    r.add_argument("targets", nargs="+", metavar="SCENE.yaml | dotted.key=value",
                   help="scene files, and overrides such as render.shading=gouraud")
    r.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: out/<scene name>; with several scenes, "
                        "DIR/<scene name>)")

    v = sub.add_parser("validate", help="check scene files; explain every error",
                       description="Validate each scene file; print every problem as "
                                   "file:line:col: field: message. Exit 1 if any.")
    v.add_argument("scenes", type=Path, nargs="+", help="scene YAML files")

    ref = sub.add_parser("reference", help="render the Mitsuba ground truth for a scene",
                         description="Render the scene's Mitsuba reference into "
                                     "references/<name>/ unless an up-to-date one is there.")
    ref.add_argument("scene", type=Path)
    ref.add_argument("overrides", nargs="*", metavar="dotted.key=value")
    ref.add_argument("--root", type=Path, default=Path("references"), metavar="DIR",
                     help="reference cache folder (default: references)")
    ref.add_argument("--force", action="store_true", help="re-render even when cached")

    c = sub.add_parser("compare", help="render, load or make the reference, print metrics",
                       description="Render SCENE with renderlab, compare it with its Mitsuba "
                                   "reference; write metrics.json, error heatmap and "
                                   "side-by-side PNGs into DIR (default out/<name>/compare).")
    c.add_argument("scene", type=Path)
    c.add_argument("overrides", nargs="*", metavar="dotted.key=value")
    c.add_argument("--out", type=Path, default=None, metavar="DIR")
    c.add_argument("--root", type=Path, default=Path("references"), metavar="DIR",
                   help="reference cache folder (default: references)")
    return p


def _split_targets(targets):
    """Scene files and overrides: an argument is an override when it has '=' and is not an
    existing file (so a folder named ``a=b`` still works)."""
    def is_override(t):
        return "=" in t and not Path(t).is_file()

    scenes = [Path(t) for t in targets if not is_override(t)]
    overrides = [t for t in targets if is_override(t)]
    return scenes, overrides


def _render_one(path: Path, overrides, out: Path | None, many: bool) -> None:
    import renderlab
    from renderlab.io.outputs import write_outputs

    scene = renderlab.load_scene(path, overrides)
    result = renderlab.render(scene)
    if out is None:
        out = Path("out") / scene.name
    elif many:
        out = out / scene.name
    for warning in result.stats.get("warnings", []):
        print(f"renderlab: warning: {scene.name}: {warning}", file=sys.stderr)
    try:
        written = write_outputs(result, out)
    except OSError as exc:
        raise RenderlabError(f"cannot write into {out}/ ({exc.strerror or exc}); "
                             f"choose another --out folder") from exc
    total = sum(result.timings.values())
    print(f"{scene.name}: {scene.image.width}x{scene.image.height}, "
          f"{result.plan.visibility} + {'/'.join(result.plan.shading_methods)}, "
          f"{result.stats['faces']} triangles, {total * 1e3:.1f} ms incl. writing -> {out}/ "
          f"({', '.join(Path(p).name for p in written.values())})")


def _cmd_render(args) -> int:
    scenes, overrides = _split_targets(args.targets)
    if not scenes:
        raise RenderlabError("no scene file given (arguments with '=' are overrides)")
    failed = []
    for path in scenes:
        try:
            _render_one(path, overrides, args.out, len(scenes) > 1)
        except RenderlabError as exc:
            failed.append(path)
            for line in str(exc).splitlines():
                # schema errors already start with the file; name it for the others too
                where = "" if line.startswith(str(path)) else f"{path}: "
                print(f"renderlab: error: {where}{line}", file=sys.stderr)
    if failed and len(scenes) > 1:
        print(f"renderlab: {len(failed)} of {len(scenes)} scene(s) failed: "
              f"{', '.join(map(str, failed))}", file=sys.stderr)
    return 1 if failed else 0


def _cmd_validate(args) -> int:
    from renderlab.config.loader import load_scene, validate_files
    from renderlab.plan import make_plan

    problems = validate_files(args.scenes)
    if not problems:  # the schema is fine: also ask the plan (unavailable or unsupported)
        for path in args.scenes:
            try:
                make_plan(load_scene(path))
            except RenderlabError as exc:
                problems.append(f"{path}: {exc}")
    for line in problems:
        print(line, file=sys.stderr)
    if not problems:
        print(f"{len(args.scenes)} scene file(s) valid")
    return 1 if problems else 0


def _cmd_reference(args) -> int:
    from renderlab.reference.commands import reference_command

    return reference_command(args.scene, args.overrides, args.root, args.force)


def _cmd_compare(args) -> int:
    from renderlab.reference.commands import compare_command

    return compare_command(args.scene, args.overrides, args.out, args.root)


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    handler = {"render": _cmd_render, "validate": _cmd_validate,
               "reference": _cmd_reference, "compare": _cmd_compare}[args.command]
    try:
        return handler(args)
    except RenderlabError as exc:
        for line in str(exc).splitlines():
            print(f"renderlab: error: {line}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
