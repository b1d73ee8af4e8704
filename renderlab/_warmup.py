"""Compile every numba kernel once, so that later processes only load them from the cache.

``make venv`` (and so ``make render`` and ``make test``) runs ``python -m renderlab._warmup``
once after installing. It renders a tiny scene (16x12 pixels: a sphere, a cube, a
transparent quad, point, directional, area and ambient light) through every registered
visibility method x every shading method, with 1 and 4 samples per pixel, with and without
transparency (A-buffer), with depth cueing, near-plane clipping, shadow rays, shadow maps,
ambient occlusion and emission, writes PNG, EXR and CMYK TIFF, and calls the few kernels
such a scene never reaches (chosen by mesh size) through the functions that choose them;
then it runs the project's own commands: every scene of ``configs/``, every sweep of
``configs/experiments/`` and explain with every visibility method. Every kernel is so
compiled for the argument types real renders pass it and its machine code lands in numba's
cache (``cache=True``: ``__pycache__`` beside each module, or ``NUMBA_CACHE_DIR`` when set;
keyed on the sources each module imports, see ``renderlab/_jit.py``).

The work runs in one process per core (``--jobs``), in groups that compile disjoint
kernels where they can (the depth buffer with flat and Phong shading first, one visibility
method each, fast Phong, shadows, then the project's commands), side by side. Each
step prints a line as it ends. At the end :func:`record_path` records when it finished and
a hash of the sources it compiled (``tests/test_warm_after_venv.py`` checks that the
project's work then compiles nothing).

Exits 1 with a one-line message when any step fails.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from renderlab._tiny_scene import BOX_OBJ, tiny_scene

__all__ = ["main", "record_path", "sources_digest"]


def _render_case(kw: dict) -> None:
    from renderlab.config.loader import scene_from_dict
    from renderlab.pipeline import render

    render(scene_from_dict(tiny_scene(**kw)))


def _outputs() -> None:
    from renderlab.config.loader import scene_from_dict
    from renderlab.io.outputs import write_outputs
    from renderlab.pipeline import render

    result = render(scene_from_dict(tiny_scene(outputs={
        "formats": ["png", "exr", "tiff_cmyk"], "color_model": "cmyk"})))
    with tempfile.TemporaryDirectory(prefix="renderlab-warmup-") as tmp:
        write_outputs(result, tmp)


def _shape_builders() -> None:
    """Compiled builders and kernels the tiny scene does not reach: the UV sphere's merged
    mesh (int32 faces), the split of corners against their face (meshes wound both ways),
    fragments from ids in both set-ups (chosen by triangles per sample)."""
    import numpy as np

    from renderlab.config.loader import scene_from_dict
    from renderlab.raster.triangles import _warm_kernels
    from renderlab.scene.build import build_geometry
    from renderlab.scene.normals import split_against_face, vertex_normals
    from renderlab.scene.shapes import uv_sphere

    uv_sphere(3, 4)
    balls = tiny_scene()
    balls["objects"] = [{"shape": {"type": "uv_sphere", "stacks": 3, "slices": 4},
                         "material": "red", "smooth": smooth} for smooth in (True, False)]
    build_geometry(scene_from_dict(balls))
    sheet_v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    sheet_f = np.array([[0, 1, 2], [0, 2, 1]])
    split_against_face(sheet_v, sheet_f, vertex_normals(sheet_v, sheet_f))
    _warm_kernels()


def _depth_sort_ties() -> None:
    """Depth sort's tie groups: only coplanar overlapping faces reach them."""
    from renderlab.config.loader import scene_from_dict
    from renderlab.pipeline import render

    decal = tiny_scene("depth_sort")
    decal["objects"].append({"name": "decal", "shape": {"type": "plane", "size": [2, 2]},
                             "material": "blue",
                             "transform": {"rotate": {"axis": [0, 1, 0], "angle": 30}}})
    render(scene_from_dict(decal))


def _mesh_polygons() -> None:
    """A mesh file's polygons: coplanar faces out of face order, as mesh files have them."""
    import os

    from renderlab.config.loader import scene_from_dict
    from renderlab.scene.build import build_geometry_report

    with tempfile.TemporaryDirectory(prefix="renderlab-warmup-") as tmp:
        with open(os.path.join(tmp, "box.obj"), "w") as fh:
            fh.write(BOX_OBJ)
        boxed = tiny_scene()
        boxed["objects"] = [{"shape": {"type": "mesh", "path": "box.obj"},
                             "material": "red"}]
        build_geometry_report(scene_from_dict(boxed), tmp, cache=False)


def _near_plane(vis: str) -> None:
    """Near-plane clipping: only faces that cross the near plane are clipped."""
    from renderlab.config.loader import scene_from_dict
    from renderlab.pipeline import render

    low = tiny_scene(vis)
    low["camera"].update(origin=[0, 0.3, 1.2], target=[0, 0.3, -2])
    render(scene_from_dict(low))


def _command(argv: list) -> None:
    """One renderlab command as a user types it, its output in a temporary folder."""
    import contextlib
    import io

    from renderlab.cli import main as cli_main

    with tempfile.TemporaryDirectory(prefix="renderlab-warmup-") as tmp:
        with contextlib.redirect_stdout(io.StringIO()):
            rc = cli_main([*argv, "--out", tmp])
    if rc:
        raise RuntimeError(f"`renderlab {' '.join(argv)}` exited {rc}")


def _project_commands(root: Path) -> list:
    """The renders the project's own commands make: every scene of ``configs/`` (``make
    render``), the teapot mesh file, every sweep of ``configs/experiments/`` (``make
    experiments``), and explain with every visibility method (its figures' kernels)."""
    from renderlab.registry import VISIBILITY

    tasks = [(f"render {p.relative_to(root)}", "command", ["render", str(p)])
             for p in sorted((root / "configs").glob("*.yaml"))]
    teapot = root / "configs" / "meshes" / "teapot.ply"   # the README's mesh-file example
    if teapot.exists():
        tasks.append((f"render {teapot.relative_to(root)}", "command", ["render", str(teapot)]))
    tasks += [(f"sweep {p.relative_to(root)}", "command", ["sweep", str(p)])
              for p in sorted((root / "configs" / "experiments").glob("*.yaml"))]
    scene = root / "configs" / "coloured-lights.yaml"
    if scene.exists():
        small = ["image.width=64", "image.height=48"]
        tasks += [(f"explain, {vis}", "command",
                   ["explain", str(scene), f"render.visibility={vis}", *small])
                  for vis in VISIBILITY.names()]
        tasks.append(("explain, abuffer, samples 4", "command",
                      ["explain", str(scene), "render.visibility=abuffer", "render.samples=4",
                       *small]))
    return tasks


#: The order the groups are handed out in after the first: longest compile first
#: (measured with numba's compile events on 2 cores), so that the last group to end is a
#: short one. The area subdivision's group starts beside the first: it shares the least
#: with it (not the depth buffer's rasterizer).
_ORDER = ("area_subdivision", "fast_phong", "abuffer", "depth_sort", "ray", "scanline",
          "bsp_tree", "ray_casting", "shading", "shadow_map", "backface_only", "zbuffer")


def _groups(root: Path | None) -> tuple[list, list]:
    """The warm-up's work: a first group most later ones build on (scene building,
    projection, the depth buffer's rasterizer, flat and Phong shading, resolve), then groups
    that compile disjoint kernels where they can (one per visibility method, per costly
    shading method and per shadow mode, longest first), then the project's commands, which
    mostly load what those compiled. Two processes that compile one kernel at once compile
    it for the same arguments (the same tiny scene) and write the same cache entry.

    Returns
    -------
    first : list of (label, kind, payload)
    groups : list of list of (label, kind, payload)
    """
    from renderlab.registry import SHADING, VISIBILITY

    first = [(f"zbuffer x {sh}, samples 1", "case", dict(shading=sh)) for sh in ("flat", "phong")]
    first.append(("zbuffer, near-plane clipping", "step", ("_near_plane", "zbuffer")))
    # Fast Phong's kernels take longest of the shading methods': its own group compiles
    # them while the visibility methods' groups use the others; every method with fast
    # Phong comes last, when they are cached.
    shadings = ["flat"] + [sh for sh in SHADING.names() if sh not in ("flat", "fast_phong")]
    named = {}
    last = []
    for vis in VISIBILITY.names():
        # the group beside the first leaves Phong, which the first is compiling, to the end
        now = [sh for sh in shadings if vis != _ORDER[0] or sh != "phong"]
        group = [(f"{vis} x {sh}, samples {s}", "case",
                  dict(visibility=vis, shading=sh, samples=s))
                 for sh in now for s in (1, 4) if vis != "zbuffer"]
        if vis != "zbuffer":
            group.append((f"{vis}, near-plane clipping", "step", ("_near_plane", vis)))
            last += [(f"{vis} x {sh}, samples {s}", "case",
                      dict(visibility=vis, shading=sh, samples=s))
                     for sh in ("fast_phong", "phong") if sh not in now for s in (1, 4)]
        if vis == "abuffer":
            group += [(f"abuffer x {sh}, transparent, samples {s}", "case",
                       dict(visibility="abuffer", shading=sh, samples=s, transparent=True))
                      for sh in shadings for s in (1, 4)]
            last += [(f"abuffer x fast_phong, transparent, samples {s}", "case",
                      dict(visibility="abuffer", shading="fast_phong", samples=s,
                           transparent=True)) for s in (1, 4)]
            group.append(("abuffer x phong, transparent, depth cue", "case",
                          dict(visibility="abuffer", transparent=True, depth_cue=True)))
        if vis == "depth_sort":
            group.append(("depth sort tie groups", "step", ("_depth_sort_ties",)))
        named[vis] = group
    named["fast_phong"] = [(f"zbuffer x fast_phong, samples {s}", "case",
                            dict(shading="fast_phong", samples=s)) for s in (1, 4)]
    named["shading"] = [(f"zbuffer x {sh}, samples {s}", "case", dict(shading=sh, samples=s))
                        for sh in shadings for s in (1, 4)
                        if (sh, s) not in (("flat", 1), ("phong", 1))]
    named["shading"].append(("zbuffer x phong, depth cue", "case", dict(depth_cue=True)))
    for mode in ("ray", "shadow_map"):
        named[mode] = [(f"zbuffer x phong, {mode} shadows, ambient occlusion, samples {s}",
                        "case", dict(shadows=mode, occlusion=True, emission=True, samples=s))
                       for s in (1, 4)]
        named[mode].append((f"abuffer x phong, transparent, {mode} shadows", "case",
                            dict(visibility="abuffer", transparent=True, shadows=mode,
                                 samples=4)))
    order = [k for k in _ORDER if k in named] + [k for k in named if k not in _ORDER]
    groups = [named[k] for k in order if named[k]]
    groups.append([("outputs (png, exr, tiff_cmyk)", "step", ("_outputs",)),
                   ("shape builders and mesh kernels", "step", ("_shape_builders",)),
                   ("a mesh file's polygons", "step", ("_mesh_polygons",))])
    groups.append(last)
    if root is not None:
        groups += [[task] for task in _project_commands(root)]
    return first, groups


def _run(task) -> float:
    label, kind, payload = task
    t = time.perf_counter()
    if kind == "case":
        _render_case(payload)
    elif kind == "command":
        _command(payload)
    else:
        globals()[payload[0]](*payload[1:])
    return time.perf_counter() - t


_progress: dict = {}   # the counter of steps done, the total and the start, per process


def _say_done(label: str, seconds: float) -> None:
    counter, total, start = _progress["counter"], _progress["total"], _progress["start"]
    with counter.get_lock():
        counter.value += 1
        k = counter.value
    # one write a line: the processes' lines do not interleave
    print(f"  [{k}/{total}] {label}: {seconds:.1f} s ({time.time() - start:.0f} s so far)",
          flush=True)


def _run_group(group) -> str | None:
    """Run one group's steps in order, a line each as it ends; the first failure, in one
    line, or None."""
    for task in group:
        try:
            _say_done(task[0], _run(task))
        except BaseException as exc:  # noqa: BLE001  reported by the parent in one line
            if isinstance(exc, KeyboardInterrupt):
                raise
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
            return f"{task[0]}: {type(exc).__name__}: {msg}"
    return None


def _worker_init(counter, total: int, start: float) -> None:
    import os

    # Compiling is single-threaded; the tiny renders need no thread pool of their own.
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    _progress.update(counter=counter, total=total, start=start)


def record_path() -> Path:
    """Where the warm-up records that it finished: beside numba's cache of the package
    (``NUMBA_CACHE_DIR`` when set, else ``renderlab/__pycache__``)."""
    import os

    import renderlab

    base = os.environ.get("NUMBA_CACHE_DIR")
    folder = Path(base) if base else Path(renderlab.__file__).parent / "__pycache__"
    return folder / "renderlab-warmup.json"


def sources_digest() -> str:
    """A hash of every source file of the package (what the kernels' cache keys read)."""
    import hashlib

    import renderlab

    pkg = Path(renderlab.__file__).parent
    h = hashlib.sha256()
    for path in sorted(pkg.rglob("*.py")):
        h.update(str(path.relative_to(pkg)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _write_record(tasks: int, seconds: float, jobs: int) -> None:
    import json
    import os

    path = record_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"finished": time.time(), "seconds": round(seconds, 1),
                               "tasks": tasks, "processes": jobs,
                               "sources": sources_digest()}, indent=1))
    os.replace(tmp, path)


def _project_root() -> Path | None:
    import renderlab

    root = Path(renderlab.__file__).resolve().parent.parent
    return root if (root / "configs").is_dir() else None


def main(argv=None) -> int:
    import argparse
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    from renderlab._environment import max_threads

    ap = argparse.ArgumentParser(
        prog="python -m renderlab._warmup",
        description="Compile every numba kernel renderlab's renders reach into numba's cache.",
        epilog="example:\n  python -m renderlab._warmup --jobs 2",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--jobs", type=int, default=max_threads(),
                    help="processes compiling side by side (default: the cores, %(default)s)")
    ap.add_argument("--no-project", action="store_true",
                    help="skip the project's own scenes, sweeps and explain figures")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs {args.jobs}: give 1 or more processes")
    jobs = args.jobs
    t0 = time.perf_counter()
    first, groups = _groups(None if args.no_project else _project_root())
    n = len(first) + sum(len(g) for g in groups)
    print(f"renderlab: compiling the numba kernels into numba's cache, once: {n} renders in "
          f"{jobs} process{'es' if jobs > 1 else ''} (about 5 minutes on 2 cores, "
          f"measured; each line below is one step done)", flush=True)
    ctx = get_context("spawn")
    init = (ctx.Value("i", 0), n, time.time())
    failed = None
    try:
        with ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_worker_init,
                                 initargs=init) as pool:
            futures = [pool.submit(_run_group, g) for g in [first, *groups]]
            for fut in as_completed(futures):
                failed = fut.result()
                if failed is not None:
                    for other in futures:
                        other.cancel()
                    break
    except KeyboardInterrupt:
        print("renderlab: warm-up interrupted; what it compiled is cached, the rest compiles "
              "on first use (or run `python -m renderlab._warmup` again)", file=sys.stderr,
              flush=True)
        return 130
    if failed is not None:
        print(f"renderlab: warm-up failed at {failed}", file=sys.stderr, flush=True)
        return 1
    seconds = time.perf_counter() - t0
    _write_record(n, seconds, jobs)
    print(f"renderlab: {n} warm-up renders done in {seconds:.0f} s, numba kernels compiled "
          f"and cached", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
