"""Where a render's compile time goes: numba's compile events per function (asserts nothing).

    .venv/bin/python -m benchmarks.compile_time [--visibility zbuffer] [--shading flat]
        [--samples 1] [--top 25]

Renders the warm-up's tiny scene (``renderlab/_tiny_scene.py``) once with the methods named,
in this process, against an empty numba cache (a temporary ``NUMBA_CACHE_DIR``, set before
numba is imported), so every kernel the render reaches is compiled. numba announces each
compile of a jitted function as a ``numba:compile`` event (numba's documented event API,
``numba.core.event``); a listener times them. A function's *total* is from its event's start
to its end; its *self* time leaves out the compiles of the jitted functions it calls,
which numba compiles from inside (a parallel kernel's self time includes its parfor body,
which numba compiles without an event). Prints the functions by self time, how many
signatures each compiled, and the sum of self times against the render's wall time.

Example: the depth buffer with Phong shading, one sample::

    .venv/bin/python -m benchmarks.compile_time --shading phong
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m benchmarks.compile_time",
        description="Compile time per numba function for one tiny render, from an empty "
                    "cache.",
        epilog="example: python -m benchmarks.compile_time --visibility abuffer "
               "--shading gouraud --samples 4",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--visibility", default="zbuffer", help="a visibility method")
    ap.add_argument("--shading", default="flat", help="a shading method")
    ap.add_argument("--samples", type=int, default=1, help="samples per pixel")
    ap.add_argument("--top", type=int, default=25, help="functions listed")
    args = ap.parse_args(argv)

    if "numba" in sys.modules:
        ap.error("numba is already imported: run this as its own process")
    cache = tempfile.TemporaryDirectory(prefix="renderlab-compile-time-")
    os.environ["NUMBA_CACHE_DIR"] = cache.name

    from numba.core import event

    stack: list = []
    rows: dict = {}

    class _Timer(event.Listener):
        def on_start(self, ev):
            f = ev.data["dispatcher"].py_func
            stack.append([f"{f.__module__}.{f.__qualname__}", time.perf_counter(), 0.0])

        def on_end(self, ev):
            name, t0, inner = stack.pop()
            total = time.perf_counter() - t0
            if stack:
                stack[-1][2] += total
            row = rows.setdefault(name, [0, 0.0, 0.0])
            row[0] += 1
            row[1] += total - inner
            row[2] += total

    event.register("numba:compile", _Timer())

    from renderlab._tiny_scene import tiny_scene
    from renderlab.config.loader import scene_from_dict
    from renderlab.pipeline import render

    scene = scene_from_dict(tiny_scene(visibility=args.visibility, shading=args.shading,
                                       samples=args.samples))
    t0 = time.perf_counter()
    render(scene)
    wall = time.perf_counter() - t0
    print(f"{args.visibility} x {args.shading}, samples {args.samples}: render {wall:.1f} s "
          f"from an empty cache; self-time sum {sum(r[1] for r in rows.values()):.1f} s over "
          f"{sum(r[0] for r in rows.values())} compiles of {len(rows)} functions")
    print(f"{'self s':>8} {'total s':>8} {'sigs':>5}  function")
    for name, (count, own, total) in sorted(rows.items(), key=lambda kv: -kv[1][1])[:args.top]:
        print(f"{own:8.1f} {total:8.1f} {count:5d}  {name}")
    cache.cleanup()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
