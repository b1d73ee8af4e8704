"""The ``renderlab`` command."""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from renderlab._environment import check_environment
from renderlab.errors import RenderlabError

__all__ = ["main"]

_EPILOG = """examples:
  renderlab render configs/spheres-shading.yaml
  renderlab render configs/spheres-shading.yaml render.shading=gouraud image.width=320 --out out/try
  renderlab render configs/meshes/house.obj
  renderlab validate configs/*.yaml
  renderlab reference configs/spheres-shading.yaml
  renderlab compare configs/spheres-shading.yaml
  renderlab sweep configs/coloured-lights.yaml render.shading=flat,gouraud render.visibility=all
  renderlab batch configs/ image.width=160 --jobs 2
  renderlab report configs/ --out reports/ --check
  renderlab color rgb 0 0 255
  renderlab lab configs/ --port 8765
  renderlab explain configs/coloured-lights.yaml render.visibility=area_subdivision

Options and overrides may come in any order: renderlab render SCENE --out DIR key=value.
"""

#: Each subcommand's examples (its --help epilog).
_EXAMPLES = {
    "render": """examples:
  renderlab render configs/spheres-shading.yaml
  renderlab render configs/spheres-shading.yaml render.shading=gouraud image.width=320 --out out/try
  renderlab render --out out/try configs/spheres-shading.yaml render.samples=4   (any order)
  renderlab render configs/*.yaml image.width=160 image.height=120
  renderlab render configs/meshes/house.obj                 a mesh file: its default scene
  renderlab render configs/meshes/house.obj --print-scene > house.yaml   start a scene file
  renderlab render configs/meshes/teapot.ply --up z         z is up in the file: stand it upright
  renderlab render --up z teapot.ply render.shading=gouraud --out out/t       (any order)

A mesh file's default scene says why it is smooth or flat and which axis is up (--up, else
the file's word, else a base at the bottom of an axis, else y): one line each when it
renders, comments in --print-scene, and run.json's stats.mesh_scene.
""",
    "validate": """examples:
  renderlab validate configs/*.yaml
  renderlab validate configs/coloured-lights.yaml render.visibility=abuffer   with overrides
  renderlab validate configs/experiments/visibility-methods.yaml   every point of a sweep
  renderlab validate configs/meshes/teapot.ply --up z        a mesh file's default scene
""",
    "reference": """examples:
  renderlab reference configs/spheres-shading.yaml
  renderlab reference configs/spheres-shading.yaml reference.spp=64 --root /tmp/refs
  renderlab reference --root /tmp/refs configs/spheres-shading.yaml reference.spp=64   (any order)
  renderlab reference --force configs/spheres-shading.yaml      re-render even when current
""",
    "compare": """examples:
  renderlab compare configs/spheres-shading.yaml
  renderlab compare configs/coloured-lights.yaml render.shading=gouraud --out out/cmp
  renderlab compare --out out/cmp configs/coloured-lights.yaml render.shading=gouraud   (any order)
""",
    "sweep": """examples:
  renderlab sweep configs/experiments/visibility-methods.yaml        the scene's sweep: block
  renderlab sweep configs/coloured-lights.yaml render.shading=flat,gouraud,phong \\
      render.visibility=zbuffer,scanline                      3 x 2 = 6 points
  renderlab sweep configs/coloured-lights.yaml render.visibility=all image.width=160 --out out/vis
  renderlab sweep --out out/vis configs/coloured-lights.yaml render.visibility=all   (any order)
  renderlab sweep configs/coloured-lights.yaml render.shading=all --compare   score each point
  renderlab sweep configs/coloured-lights.yaml render.samples=1,4,16 --dry-run  list the points

A choice is path=v1,v2,... (values split at commas outside brackets); 'all' is every method
of render.visibility, render.shading or objects[i].shading (or every choice of a fixed set,
render.specular=all). A single value on another path is a plain override for every point.
Each point renders into OUT/<point-id>/ (e.g. shading=gouraud,visibility=scanline) with
its run.json; OUT/sweep.json lists the points, methods, times and errors. Points that
differ only in methods, samples, lights or camera share one geometry build, and those
that differ only in renderlab's choices one reference.
""",
    "report": """examples:
  renderlab report configs/ configs/experiments/ --out reports/     index.html, results.json/csv
  renderlab report configs/ --check --out reports/check        exit 1 if an expect: gate fails
  renderlab report configs/ --baseline old/results.json         mark regressions
  renderlab report --check configs/ image.width=160                         (any order)
  renderlab report out/samples/ --out reports/samples   a sweep's results: nothing rendered
  renderlab report configs/experiments/samples.yaml --repeat 9   9 timed renders per point

Times are warm: each job renders once untimed, then --repeat times (default 5), reported
as the median and min-max, files not written (writing is its own figure). For each sweep,
Mitsuba is timed the same way at 1, 4, 16, 64 and 256 spp in one process, every error is
scored against one 4096-spp reference, and an equal-error / equal-time table is printed.
""",
    "batch": """examples:
  renderlab batch configs/                                   every scene of a folder
  renderlab batch configs/experiments/visibility-methods.yaml configs/spheres-shading.yaml
  renderlab batch configs/ image.width=160 image.height=120 --jobs 2 --out out/batch
  renderlab batch --jobs 2 configs/ image.width=160                        (any order)
  renderlab batch configs/ --executor dask --jobs 2           a dask LocalCluster
  renderlab batch configs/ --executor dask --scheduler tcp://host:8786   a running scheduler

Each job (a scene, or one point of a sweep) renders into OUT/<name>/ (a sweep point into
OUT/<name>/<point-id>/), makes its reference when missing (--root) and compares; job.json,
written last, records its inputs. A job whose inputs are unchanged and whose outputs are
complete is skipped. A failing job prints its error and the others finish; exit 1 if any
failed. With --jobs above 1 each worker runs numba on one thread (NUMBA_NUM_THREADS=1).

Stopping: the first Ctrl-C (or SIGTERM) starts no more jobs, cancels the queued ones and
lets the running ones finish; a second Ctrl-C kills them (a killed job leaves no job.json,
so it is never taken as done). The summary then names the jobs not run and the command
exits 130 (143 after SIGTERM); the same command again runs only what is left. Workers die
with the batch: after kill -9 of it nothing it started writes on.
""",
    "lab": """examples:
  renderlab lab                                  the scenes of configs/, on port 8765
  renderlab lab configs/ configs/experiments/ --port 8800
  renderlab lab configs/spheres-shading.yaml image.width=160 image.height=120   (any order)
  renderlab lab --port 0 configs/              any free port (the URL is printed)

Open the printed URL (http://127.0.0.1:PORT/): pick a scene, change methods, samples,
lights and materials; each change renders off the request thread (a newer change
supersedes one still running) and shows the render, the cached Mitsuba reference (or a
button to render one), the error heatmap, the metrics, the explain figures and a
time-against-error plot. Listens on 127.0.0.1 only; serves only the folders given;
writes only into --out. Ctrl-C stops it.
""",
}


def _methods_help() -> str:
    """The methods of every stage, from the registries (what a scene may name)."""
    from renderlab.registry import SHADING, VISIBILITY

    return (f"render.visibility methods:\n{VISIBILITY.help_text()}\n"
            f"render.shading methods (also objects[i].shading):\n{SHADING.help_text()}\n")


class _LazyEpilogParser(argparse.ArgumentParser):
    """A subcommand's parser whose ``epilog`` may be a callable, called when its help is
    printed: ``render``'s and ``explain``'s list the registered methods, and reading the
    registries imports every method's module, which no other command and no parse needs."""

    def format_help(self) -> str:
        if callable(self.epilog):
            self.epilog = self.epilog()
        return super().format_help()

    def error(self, message: str):
        """One line, as for an unknown option: the problem and where the help is."""
        self.exit(2, f"{self.prog}: error: {message} ({self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="renderlab", epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Render YAML scenes with the course's visible-surface, illumination and "
                    "shading methods, and measure them against Mitsuba 3.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND",
                           parser_class=_LazyEpilogParser)

    raw = argparse.RawDescriptionHelpFormatter
    r = sub.add_parser("render", help="render scenes to PNG / EXR and run.json",
                       formatter_class=raw,
                       epilog=lambda: _methods_help() + "\n" + _EXAMPLES["render"],
                       description="Render each SCENE into DIR (default out/<name>/): "
                                   "image.png (sRGB), image.exr (linear RGB + Z) and run.json. "
                                   "Arguments containing '=' are overrides applied to every "
                                   "scene. A failing scene is reported; the others still render. "
                                   "A mesh file (OBJ, PLY, STL, glTF) is a scene too: the "
                                   "mesh framed, with a key light and ambient. Options and "
                                   "overrides may come in any order.")
    r.add_argument("targets", nargs="+", metavar="SCENE.yaml | MESH | dotted.key=value",
                   help="scene files or mesh files, and overrides such as "
                        "render.shading=gouraud")
    r.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: out/<scene name>; with several scenes, "
                        "DIR/<scene name>)")
    r.add_argument("--print-scene", action="store_true",
                   help="print the scene (a mesh's default scene, overrides applied) as YAML "
                        "and exit without rendering")
    _up_option(r)

    v = _command(sub, "validate", "check scene files; explain every error",
                 "Validate each scene file (with the overrides given, and every point of a "
                 "sweep); print every problem as file:line:col: field: message. Exit 1 if any.")
    v.add_argument("targets", nargs="+", metavar="SCENE.yaml | MESH | dotted.key=value",
                   help="scene files or mesh files, and overrides applied to each")
    _up_option(v)

    ref = _command(sub, "reference", "render the Mitsuba ground truth for a scene",
                   "Render the scene's Mitsuba reference into references/<name>/ unless an "
                   "up-to-date one is there.")
    _one_scene_argument(ref)
    _root_option(ref)
    ref.add_argument("--force", action="store_true", help="re-render even when cached")
    _up_option(ref)

    c = _command(sub, "compare", "render, load or make the reference, print metrics",
                 "Render SCENE with renderlab, compare it with its Mitsuba reference; write "
                 "metrics.json, error heatmap and side-by-side PNGs into DIR (default "
                 "out/<name>/compare).")
    _one_scene_argument(c)
    c.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="report folder (default: out/<scene name>/compare); gets "
                        "metrics.json (the metrics, also per shading method), error.png "
                        "(per-pixel error heatmap) and side_by_side.png (renderlab | "
                        "reference | error, titled, with a colour bar), each written "
                        "atomically over an earlier one")
    _root_option(c)
    _up_option(c)

    sw = _command(sub, "sweep", "render every point of a sweep (cross product of choices)",
                  "Render every point of SCENE's sweep: block, with the choices given "
                  "(path=v1,v2,... adds or replaces an axis). A failing point is reported in one "
                  "line; the others still render; exit 1 if any failed.")
    sw.add_argument("targets", nargs="+", metavar="SCENE.yaml | path=v1,v2,... | key=value",
                    help="one scene file, sweep choices and overrides")
    sw.add_argument("--out", type=Path, default=None, metavar="DIR",
                    help="sweep folder (default: out/<scene name>): DIR/<point-id>/ per "
                         "point and DIR/sweep.json")
    sw.add_argument("--compare", action="store_true",
                    help="score each point against its Mitsuba reference (made once per "
                         "reference shared by points; see --root)")
    _root_option(sw)
    sw.add_argument("--dry-run", action="store_true",
                    help="list the points and what they share; render nothing")
    _repeat_option(sw)

    b = _command(sub, "batch", "render, reference and compare many scenes and sweeps as "
                 "independent jobs, in parallel",
                 "Run every job of the scenes, folders of scenes (their *.yaml) and sweeps "
                 "given: render, reference when missing, compare. Arguments with '=' apply to "
                 "every scene (path=v1,v2 makes a sweep axis). Unchanged jobs are skipped; a "
                 "failing job is reported, the others finish; exit 1 if any failed.")
    b.add_argument("targets", nargs="+", metavar="SCENE.yaml | FOLDER | key=value",
                   help="scene files, folders of scenes, sweeps, and overrides / choices")
    _jobs_option(b)
    b.add_argument("--executor", choices=["local", "dask"], default="local",
                   help="local: worker processes here; dask: dask.distributed (default local)")
    b.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786); default a LocalCluster")
    b.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                   help="batch folder (default: out): DIR/<name>/ per scene")
    _root_option(b)
    _repeat_option(b)

    rp = _command(sub, "report", "run scenes and sweeps, write the accuracy report (index.html, "
                  "results.json, results.csv)",
                  "Run the scenes, folders and sweeps given as a batch (into DIR/runs/; current "
                  "jobs are skipped), read folders of results (run.json records a render, sweep "
                  "or batch wrote) as they are, then write DIR/index.html (self-contained), "
                  "results.json and results.csv. Arguments with '=' apply to every scene.")
    rp.add_argument("targets", nargs="+", metavar="SCENE.yaml | FOLDER | key=value",
                    help="scene files, folders of scenes, sweeps, and overrides")
    rp.add_argument("--out", type=Path, default=Path("reports"), metavar="DIR",
                    help="report folder (default: reports)")
    rp.add_argument("--check", action="store_true",
                    help="exit 1 when any expect: gate fails (or a job fails)")
    rp.add_argument("--baseline", type=Path, default=None, metavar="RESULTS.json",
                    help="an earlier results.json: mark metrics worse beyond the "
                         "reference's noise and times slower beyond both runs' min-max, by "
                         "20%% and 1 ms")
    _jobs_option(rp)
    rp.add_argument("--no-mitsuba-curve", action="store_true",
                    help="do not measure Mitsuba's 1-256 spp time-error curve for sweeps "
                         "(points are scored against their own reference)")
    _root_option(rp)
    _repeat_option(rp)

    from renderlab.explain.command import DESCRIPTION as _EX_DESC, examples as _ex_examples

    ex = sub.add_parser("explain", help="draw the chapter's figures from a real run: back-face, "
                                        "the visibility method at work, shading vs reference",
                        formatter_class=raw, epilog=_ex_examples, description=_EX_DESC)
    _one_scene_argument(ex)
    ex.add_argument("--out", type=Path, default=None, metavar="DIR",
                    help="output folder (default: out/<scene name>/explain)")
    ex.add_argument("--row", type=int, default=None, metavar="N",
                    help="the scan-line figure's pixel row (default: the middle row)")
    ex.add_argument("--root", type=Path, default=None, metavar="DIR",
                    help="reference cache folder: render the Mitsuba reference there when "
                         "missing (default: a cached one under references/, else a stand-in)")
    _up_option(ex)

    lab = _command(sub, "lab", "a local web page to change a scene's methods, lights and "
                   "materials and see render, reference, error and figures",
                   "Serve the lab page on http://127.0.0.1:PORT/ for the scene files of the "
                   "folders and files given (default configs/). Arguments with '=' are overrides "
                   "applied to every render before the page's own.")
    lab.add_argument("targets", nargs="*", metavar="SCENE.yaml | FOLDER | key=value",
                     help="scene files and folders of scenes (default configs/), overrides")
    lab.add_argument("--port", type=int, default=8765, metavar="N",
                     help="port on 127.0.0.1 (default 8765; 0: any free port)")
    lab.add_argument("--out", type=Path, default=Path("out/lab"), metavar="DIR",
                     help="the only folder the lab writes into (default out/lab)")
    lab.add_argument("--root", type=Path, default=Path("references"), metavar="DIR",
                     help="reference cache it reads, never writes (default references); "
                          "references it renders go into --out's references/")

    col = sub.add_parser(
        "color", help="convert one colour between RGB, CMY and CMYK (the chapter's models)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Convert one sRGB-encoded (display) colour with colour-science:\n"
                    "RGB <-> CMY <-> CMYK (colour.RGB_to_CMY, CMY_to_CMYK and back).\n"
                    "Give every value on one scale: 0-1, or 0-255 (a value > 1 means 0-255,\n"
                    "and then all must be whole numbers); a value ending in % is a\n"
                    "percentage. RGB may be one hex colour (#ff8000, ff8000, #f80).\n"
                    "Prints RGB (0-255, 0-1, hex), CMY and CMYK (percent and 0-1).",
        epilog="examples:\n"
               "  renderlab color rgb 0 0 255              the chapter's pure blue: C = M = 100 %\n"
               "  renderlab color rgb 0 0 1                the same, on the 0-1 scale\n"
               "  renderlab color cmyk 0.2 0 1 0           back to RGB\n"
               "  renderlab color cmyk 20% 0 100% 0        the same, in percent\n"
               "  renderlab color rgb '#ff8000' --to cmyk  hex (quote it: # starts a shell "
               "comment)\n")
    col.add_argument("model", choices=["rgb", "cmy", "cmyk"], help="the model of VALUES")
    col.add_argument("values", nargs="*", metavar="VALUE",
                     help="3 values (rgb, cmy), 4 (cmyk), or one hex colour (rgb)")
    col.add_argument("--to", choices=["rgb", "cmy", "cmyk"], default=None,
                     help="print only this model")
    return p


#: A dotted scene path written without '=' (``image.width``), not a file name (``a.yaml``).
_KEY_LIKE = re.compile(r"(?![^.]*\.ya?ml$)[A-Za-z_]\w*(?:\.\w+|\[-?\d+\])+")


def _is(test) -> bool:
    """A path test that is False, not an error, for names the system refuses (too long)."""
    try:
        return test()
    except (OSError, ValueError):
        return False


def _split_targets(targets):
    """Scene files and overrides: an argument is an override when it has '=' and is not an
    existing file (so a folder named ``a=b`` still works)."""
    def is_override(t):
        return "=" in t and not _is(Path(t).is_file)

    scenes = [Path(t) for t in targets if not is_override(t)]
    overrides = [t for t in targets if is_override(t)]
    return scenes, overrides


def _render_one(path: Path, overrides, out: Path | None, many: bool,
                claimed: dict | None = None, up: str | None = None) -> None:
    """Render one scene file into ``out`` (with ``many``, or without ``out``, into a folder
    named after the scene inside it). ``claimed`` maps the output folders already used in
    this run to their scene files: a second scene aiming at one is refused, naming both.
    ``up``: a mesh file's up axis (``--up``). A mesh file's default scene prints its
    choices first, one line each."""
    import os

    import renderlab
    from renderlab.io.folder_lock import hold_folder
    from renderlab.io.outputs import output_folder_name, write_error_message, write_outputs

    scene = renderlab.load_scene(path, overrides, up=up)
    if scene.mesh_scene is not None:
        from renderlab.config.mesh_scene import note_lines

        for line in note_lines(scene.mesh_scene):
            print(f"{scene.name}: {line}")
    if out is None or many:  # the name becomes one folder inside out/ (or --out), never above
        out = (Path("out") if out is None else out) / output_folder_name(
            scene.name or path.stem, fallback=path.stem)
    if claimed is not None:
        key = os.path.normcase(os.path.abspath(out))
        first = claimed.get(key)
        if first is not None:
            same = os.path.samefile(first, path) if first.exists() and path.exists() else False
            raise RenderlabError(
                f"{out}/: {path} is given twice; each scene file is rendered once" if same else
                f"{out}/: output folder already used by {first} in this run (both scenes are "
                f"named {scene.name!r}); give one a distinct name: in its file (or name=...), "
                f"or render them with separate --out folders")
        claimed[key] = path
    try:
        result = renderlab.render(scene)
    except MemoryError as exc:  # past the plan's estimate (renderlab.plan.check_memory)
        what = str(exc).split(" for an array")[0] or "out of memory"
        raise RenderlabError(
            f"image.width x image.height x render.samples: out of memory during the render "
            f"({what}; {scene.image.width}x{scene.image.height}, {scene.render.samples} "
            f"sample(s)); nothing was written: lower render.samples or the image size") from None
    for warning in result.stats.get("warnings", []):
        print(f"renderlab: warning: {scene.name}: {warning}", file=sys.stderr)
    t0 = time.perf_counter()
    try:
        with hold_folder(out):  # one writer per folder: not into one a batch or sweep holds
            written = write_outputs(result, out)
    except OSError as exc:  # write_outputs reports its own; this is a last resort
        raise RenderlabError(write_error_message(out, exc)) from None
    except MemoryError:     # write_outputs has removed its temporaries
        raise RenderlabError(f"cannot write into {out}/: out of memory while encoding the "
                             f"images; nothing was written: lower the image size") from None
    total = sum(result.timings.values()) + time.perf_counter() - t0
    print(f"{scene.name}: {scene.image.width}x{scene.image.height}, "
          f"{result.plan.visibility} + {'/'.join(result.plan.shading_methods)}, "
          f"{result.stats['faces']} triangles, {total * 1e3:.1f} ms incl. writing -> {out}/ "
          f"({', '.join(Path(p).name for p in written.values())})")


def _cmd_render(args) -> int:
    from renderlab.scene.shapes.meshfile import MESH_SUFFIXES

    scenes, overrides = _split_targets(args.targets)
    if not scenes:
        raise RenderlabError("no scene file given (arguments with '=' are overrides)")
    unknown = [p for p in scenes if not _is(p.exists)]
    if unknown:  # a typo'd override or a missing file: render nothing rather than half
        raise RenderlabError("\n".join(
            f"{p}: no such scene file; overrides are key=value"
            + (f" (did you mean {p}=VALUE?)" if _KEY_LIKE.fullmatch(str(p))
               and p.suffix.lower() not in MESH_SUFFIXES else "")
            for p in unknown))
    _check_up(args.up, scenes)
    failed = []
    claimed: dict = {}  # output folder -> the scene file rendered into it in this run
    for path in scenes:
        try:
            _render_one(path, overrides, args.out, len(scenes) > 1, claimed, args.up)
        except RenderlabError as exc:
            failed.append(path)
            for line in str(exc).splitlines():
                # schema errors already start with the file; name it for the others too
                where = "" if line.startswith(str(path)) else f"{path}: "
                print(f"renderlab: error: {where}{line}", file=sys.stderr)
    return _exit_status(failed, len(scenes), "scene(s)", quiet=len(scenes) == 1)


def _check_up(up, scenes) -> None:
    """``--up`` is for mesh files: refuse it, before any render, with a scene file."""
    from renderlab.config.mesh_scene import is_mesh_path

    if up is None:
        return
    files = [p for p in scenes if not is_mesh_path(p)]
    if files:
        raise RenderlabError(
            f"--up {up}: stands a mesh file's default scene upright, but {files[0]} is a "
            f"scene file: rotate its objects there (objects[i].transform.rotate), or give "
            f"--up with mesh files only")


def _exit_status(failed: list, total: int, what: str, quiet: bool = False) -> int:
    """Name the failures on stderr (unless ``quiet``: one item said so already); 1 if any."""
    if failed and not quiet:
        print(f"renderlab: {len(failed)} of {total} {what} failed: "
              f"{', '.join(map(str, failed))}", file=sys.stderr)
    return 1 if failed else 0


def _cmd_validate(args) -> int:
    from renderlab.config.loader import load_scene
    from renderlab.errors import SceneError
    from renderlab.sweep import check_sweep

    scenes, overrides = _split_targets(args.targets)
    if not scenes:
        raise RenderlabError("no scene file given (arguments with '=' are overrides)")
    problems = []
    _check_up(args.up, scenes)
    for path in scenes:
        try:
            load_scene(path, overrides, up=args.up)
        except SceneError as exc:
            problems += exc.problems
    if not problems:  # the schema is fine: also ask the plan (of every point of a sweep)
        for path in scenes:
            try:
                problems += check_sweep(path, overrides)
            except RenderlabError as exc:
                problems.append(f"{path}: {exc}")
    for line in problems:
        print(line, file=sys.stderr)
    if not problems:
        print(f"{len(scenes)} scene file(s) valid")
    return 1 if problems else 0


def _one_scene(targets, command: str):
    """The one scene file and the overrides of ``reference`` / ``compare`` / ``sweep``."""
    scenes, overrides = _split_targets(targets)
    if len(scenes) != 1:
        raise RenderlabError(
            f"{command} takes one scene file, found {len(scenes)}"
            + (f" ({', '.join(map(str, scenes))})" if scenes else "")
            + "; arguments with '=' are overrides")
    if not scenes[0].exists():
        raise RenderlabError(f"{scenes[0]}: no such scene file; overrides are key=value")
    return scenes[0], overrides


def _cmd_reference(args) -> int:
    from renderlab.commands import reference_command

    scene, overrides = _one_scene(args.targets, "reference")
    _check_up(args.up, [scene])
    return reference_command(scene, overrides, args.root, args.force, up=args.up)


def _cmd_compare(args) -> int:
    from renderlab.commands import compare_command

    scene, overrides = _one_scene(args.targets, "compare")
    _check_up(args.up, [scene])
    return compare_command(scene, overrides, args.out, args.root, up=args.up)


def _cmd_print_scene(args) -> int:
    """``render --print-scene``: each scene as YAML on stdout (a mesh's default scene);
    validated first, so what is printed loads back."""
    import renderlab
    from renderlab.config._yaml import read_yaml
    from renderlab.config.mesh_scene import default_scene, is_mesh_path, scene_yaml
    from renderlab.config.overrides import apply_overrides

    scenes, overrides = _split_targets(args.targets)
    if not scenes:
        raise RenderlabError("no scene file given (arguments with '=' are overrides)")
    _check_up(args.up, scenes)
    for k, path in enumerate(scenes):
        scene = renderlab.load_scene(path, overrides, up=args.up)   # every problem, located
        if is_mesh_path(path):
            data = default_scene(path, relative_to=Path.cwd(), up=args.up)[0]
        else:
            data = read_yaml(path, str(path))[0]
        data = apply_overrides(data, overrides)
        if k:
            print("---")
        print(scene_yaml(data, mesh=path if is_mesh_path(path) else None,
                         note=scene.mesh_scene), end="")
    return 0


def _cmd_sweep(args) -> int:
    from renderlab.sweep import run_sweep

    scene, choices = _one_scene(args.targets, "sweep")
    report = _SweepReport(dry_run=args.dry_run)
    with report:
        summary = run_sweep(scene, choices, args.out, compare=args.compare, root=args.root,
                            dry_run=args.dry_run, progress=report,
                            repeat=_repeat_count(args))
    failed, total = summary["failed"], len(summary["points"])
    folder = args.out if args.out is not None else Path("out") / summary["name"]
    if args.dry_run:
        print(f"{summary['name']}: {total} point(s), {summary['geometry_builds']} geometry "
              f"build(s), {len(summary['reference_groups'])} reference(s); nothing rendered")
    else:
        print(f"{summary['name']}: {total - failed} of {total} point(s) rendered, "
              f"{summary['geometry_builds']} geometry build(s), "
              f"{len(summary['reference_groups'])} reference(s), {summary['seconds']:.2f} s "
              f"-> {folder}/ (sweep.json)")
    if failed:
        print(f"renderlab: {failed} of {total} point(s) failed", file=sys.stderr)
    return 1 if failed else 0


class _SweepReport:
    """Progress of a sweep: a rich progress bar on a terminal, one plain line per point
    when stdout is piped; errors and warnings on stderr."""

    def __init__(self, dry_run: bool = False):
        self.dry_run = dry_run
        self.bar = None
        self.task = None

    def __enter__(self):
        if sys.stdout.isatty():
            from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                                       TimeElapsedColumn)

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                MofNCompleteColumn(), TimeElapsedColumn())
            self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False

    def _out(self, text: str) -> None:
        if self.bar is not None:
            self.bar.console.print(text, markup=False, highlight=False)
        else:
            print(text, flush=True)

    def __call__(self, event: str, entry: dict) -> None:
        if event == "start":
            if self.bar is not None:
                self.task = self.bar.add_task(f"{entry['name']}: {entry['axes']}",
                                              total=entry["total"])
            else:
                print(f"{entry['name']}: {entry['total']} point(s): {entry['axes']}",
                      flush=True)
            return
        pid = entry["id"]
        if entry["status"] == "failed":
            print(f"renderlab: error: point {pid}: {entry['error']}", file=sys.stderr,
                  flush=True)
        else:
            for w in entry.get("warnings", []):
                print(f"renderlab: warning: point {pid}: {w}", file=sys.stderr)
            geo = entry.get("geometry", {})
            reuse = f", geometry from {geo['reused_from']}" if geo.get("reused_from") else ""
            ref = entry.get("reference", {})
            if self.dry_run:
                shares = ref.get("shared_with", [])
                self._out(f"{pid}: would render{reuse or ', builds geometry'}; reference "
                          f"{Path(ref.get('folder', '')).name}"
                          + (f" (shared with {len(shares)})" if shares else ""))
            else:
                m = entry.get("methods", {})
                score = entry.get("metrics")
                extra = (f", RMSE {score['rmse']:.4g}" if score and score.get("rmse")
                         is not None else "")
                self._out(f"{pid}: {m.get('visibility_run')} + {'/'.join(m.get('shading', []))}, "
                          f"{_timing_text(entry.get('timing'))}{reuse}{extra} -> "
                          f"{entry['out']}/")
        if self.bar is not None and self.task is not None:
            self.bar.advance(self.task)


def _command(sub, name, help, description):
    """A subcommand's parser: its one-line help, its description and ``_EXAMPLES[name]``
    (kept as written) after the options."""
    return sub.add_parser(name, help=help, epilog=_EXAMPLES[name], description=description,
                          formatter_class=argparse.RawDescriptionHelpFormatter)


def _up_option(parser) -> None:
    parser.add_argument("--up", choices=["x", "y", "z"], default=None,
                        help="a mesh file's up axis, turned to +y in its default scene "
                             "(default: the file's word - glTF is y-up - else the axis with a "
                             "base at its bottom, else y; the choice is printed)")


def _root_option(parser) -> None:
    parser.add_argument("--root", type=Path, default=Path("references"), metavar="DIR",
                        help="reference cache folder (default: references)")


def _jobs_option(parser) -> None:
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="worker processes (default 1)")


def _one_scene_argument(parser) -> None:
    parser.add_argument("targets", nargs="+", metavar="SCENE.yaml | dotted.key=value",
                        help="one scene file, and overrides")


def _repeat_option(parser) -> None:
    from renderlab.timing import DEFAULT_REPEAT

    parser.add_argument("--repeat", type=int, default=None, metavar="N",
                        help=f"timed renders after an untimed first one, reported as median "
                             f"and min-max (default {DEFAULT_REPEAT}; 0: render once)")


def _repeat_count(args):
    if args.repeat is not None and args.repeat < 0:
        raise RenderlabError(f"--repeat {args.repeat}: expected 0 or more")
    return args.repeat


def _timing_text(timing) -> str:
    """``render 4.1 ms (3.9-4.6, 5 warm), write 12.0 ms`` from run.json's ``timing``."""
    from renderlab.timing import Spread

    timing = timing if isinstance(timing, dict) else {}
    spread = Spread.from_dict(timing.get("render"))
    if spread is None:
        first = timing.get("first_s")
        text = f"render {first * 1e3:.1f} ms (once)" if isinstance(first, float) else "render"
    else:
        text = (f"render {spread.median * 1e3:.1f} ms ({spread.min * 1e3:.1f}-"
                f"{spread.max * 1e3:.1f}, {spread.n} warm)")
    write = timing.get("write_s")
    return text + (f", write {write * 1e3:.1f} ms" if isinstance(write, float) else "")


def _batch_targets(args):
    """Scene paths and choices of ``batch`` / ``report``, with ``--jobs`` checked."""
    paths, choices = _split_targets(args.targets)
    if not paths:
        raise RenderlabError("no scene file or folder given (arguments with '=' are overrides)")
    if args.jobs < 1:
        raise RenderlabError(f"--jobs {args.jobs}: expected 1 or more")
    return paths, choices


def _cmd_batch(args) -> int:
    from renderlab.batch import BatchInterrupted, run_batch
    from renderlab.batch.progress import BatchProgress

    paths, choices = _batch_targets(args)
    try:
        with BatchProgress(0, 0, args.jobs) as report:
            summary = run_batch(paths, choices, args.out, jobs=args.jobs,
                                executor=args.executor, scheduler=args.scheduler,
                                root=args.root, progress=report, repeat=_repeat_count(args))
    except BatchInterrupted as stop:    # what was done and what was not, then 128 + signal
        summary = stop.summary
        not_run = len(summary["cancelled"]) + len(summary["killed"])
        print(f"batch: interrupted: {summary['total']} job(s): {summary['done']} rendered, "
              f"{summary['skipped']} skipped, {len(summary['failed'])} failed, {not_run} not "
              f"run ({len(summary['killed'])} killed), {summary['seconds']:.2f} s -> "
              f"{summary['out']}/; the same command again runs the rest")
        return 128 + stop.signum
    failed = summary["failed"]
    print(f"batch: {summary['total']} job(s): {summary['done']} rendered, "
          f"{summary['skipped']} skipped, {len(failed)} failed, {summary['seconds']:.2f} s "
          f"-> {summary['out']}/")
    return _exit_status(failed, summary["total"], "job(s)")


def _cmd_report(args) -> int:
    import renderlab.batch as batch
    from renderlab.commands import check_expectations
    from renderlab.report.records import BaselineError
    from renderlab.report.results import build_report

    paths, choices = _batch_targets(args)
    try:
        res = build_report(paths, args.out, batch=batch, check_expectations=check_expectations,
                           choices=choices, root=args.root, jobs=args.jobs,
                           baseline=args.baseline, mitsuba_curve=not args.no_mitsuba_curve,
                           repeat=_repeat_count(args))
    except BaselineError as exc:    # bad input on the command line: a usage error's code
        print(f"renderlab: error: {exc}", file=sys.stderr)
        return 2
    except batch.BatchInterrupted as stop:      # its batch stopped: no page written
        s = stop.summary
        print(f"report: interrupted: {s['done']} of {s['total']} job(s) rendered into "
              f"{s['out']}/, no page written; the same command again runs the rest",
              file=sys.stderr)
        return 128 + stop.signum
    rows, gates = res["rows"], [g for r in res["rows"] for g in r["gates"]]
    print(f"report: {len(rows)} job(s), {len(res['failed_jobs'])} failed; "
          f"{len(gates)} gate(s), {len(res['gates_failed'])} failed; {res['seconds']:.2f} s "
          f"-> {args.out}/index.html")
    if "baseline" in res:
        for r in res["baseline"]["regressions"]:
            print(f"report: regression: {r['scene']}[{r['point_id'] or ''}] {r['what']}: "
                  f"{r['before']:.4g} -> {r['now']:.4g} ({r['why']})")
    for line in res["gates_failed"]:
        print(f"report: gate failed: {line}", file=sys.stderr)
    for label in res["failed_jobs"]:
        print(f"report: job failed: {label}", file=sys.stderr)
    if args.check and (res["gates_failed"] or res["failed_jobs"]):
        return 1
    return 0


def _cmd_lab(args) -> int:
    from renderlab.lab.command import lab_command

    paths, overrides = _split_targets(args.targets)
    return lab_command(paths or [Path("configs")], overrides, args.port, args.out, args.root)


def _cmd_explain(args) -> int:
    from renderlab.explain.command import explain_command

    scene, overrides = _one_scene(args.targets, "explain")
    _check_up(args.up, [scene])
    return explain_command(scene, overrides, args.out, args.row, args.root, up=args.up)


def _cmd_color(args) -> int:
    from renderlab.color.command import color_command

    return color_command(args.model, args.values, args.to)


#: The positional list each subcommand's leftover arguments join: options and overrides
#: may come in any order (argparse stops a positional list at the first option).
_REST = {"render": "targets", "validate": "targets", "reference": "targets",
         "compare": "targets", "sweep": "targets", "batch": "targets", "report": "targets",
         "lab": "targets", "explain": "targets", "color": "values"}
_NUMBER = re.compile(r"^-\d|^-\.\d")


def _parse(argv):
    """Parse ``argv`` with options and positionals in any order; (args, None) or
    (None, exit code) after printing a one-line error for an unknown option."""
    import difflib

    parser = _parser()
    args, extra = parser.parse_known_args(argv)
    if not extra:
        return args, None
    rest = [a for a in extra if a != "--"]
    unknown = [a for a in rest if a.startswith("-") and a != "-" and not _NUMBER.match(a)]
    if unknown:
        sub = parser._subparsers._group_actions[0].choices[args.command]  # noqa: SLF001
        known = sorted({o for a in sub._actions for o in a.option_strings})  # noqa: SLF001
        bad = unknown[0].split("=", 1)[0]
        close = difflib.get_close_matches(bad, known, n=1)
        hint = f" (did you mean {close[0]}?)" if close else ""
        print(f"renderlab {args.command}: error: unrecognized option {bad!r}{hint}; its "
              f"options are {', '.join(known)} (renderlab {args.command} --help)",
              file=sys.stderr)
        return None, 2
    getattr(args, _REST[args.command]).extend(rest)
    return args, None


def main(argv=None) -> int:
    check_environment()         # NUMBA_NUM_THREADS, NUMBA_THREADING_LAYER: exit 2 if bad
    args, code = _parse(argv)
    if args is None:
        return code
    handler = {"render": _cmd_render, "validate": _cmd_validate,
               "reference": _cmd_reference, "compare": _cmd_compare,
               "sweep": _cmd_sweep, "batch": _cmd_batch, "report": _cmd_report,
               "lab": _cmd_lab, "explain": _cmd_explain, "color": _cmd_color}[args.command]
    if args.command == "render" and args.print_scene:
        handler = _cmd_print_scene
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
