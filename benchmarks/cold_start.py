"""Cold start: import time, the first render of each method in a fresh process, later renders.

Runs a fresh subprocess (``sys.executable -c ...``) that measures (a) ``import renderlab``,
(b) the first render of the warm-up's tiny scene (16x12, renderlab._warmup.tiny_scene) for
each visibility method (with Phong) and then each shading method (with the depth buffer),
each the first call of that method in the process, so it includes loading (or, without the
warm-up, compiling) its kernels, and (c) the median of later tiny renders in the same
process. Prints a table, writes bench/cold_start.json. Goal: no first render above 0.5 s
after ``make venv``; every later tiny render under 50 ms (the line counts those over). Asserts nothing.

    python -m benchmarks.cold_start [--repeat N]

``NUMBA_DEBUG_CACHE=1`` in the environment makes numba print cache hits and misses (the
child's output is passed through to stderr) to find a kernel that still compiles.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAUSE_S = 0.5
LATER_MS = 50.0

CHILD = r"""
import json, statistics, sys, time
t0 = time.perf_counter()
import renderlab
import_s = time.perf_counter() - t0
from renderlab._tiny_scene import tiny_scene
from renderlab.config.loader import scene_from_dict
from renderlab.pipeline import render
from renderlab.registry import SHADING, VISIBILITY
repeat = int(sys.argv[1])
LATER_MS = float(sys.argv[2])

def timed(**kw):
    scene = scene_from_dict(tiny_scene(**kw))
    t = time.perf_counter()
    render(scene)
    return time.perf_counter() - t

first = []
for vis in VISIBILITY.names():
    first.append(("visibility", vis, timed(visibility=vis, shading="phong")))
for sh in SHADING.names():
    first.append(("shading", sh, timed(visibility="zbuffer", shading=sh)))
first.append(("visibility", "abuffer transparent, 4 samples",
              timed(visibility="abuffer", shading="phong", transparent=True, samples=4)))
later = [timed(visibility=v, shading=s) for _ in range(repeat)
         for v in VISIBILITY.names() for s in SHADING.names()]
print("@@" + json.dumps({"import_s": import_s, "first": first,
                         "later_median_s": statistics.median(later),
                         "later_max_s": max(later), "later_n": len(later),
                         "later_over": sum(t * 1e3 >= LATER_MS for t in later)}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3,
                    help="rounds of later renders (every method pair each round)")
    args = ap.parse_args(argv)
    env = dict(os.environ)
    proc = subprocess.run([sys.executable, "-c", CHILD, str(args.repeat), str(LATER_MS)],
                          cwd=ROOT, env=env,
                          stdout=subprocess.PIPE, text=True)
    line = None
    for ln in proc.stdout.splitlines():  # numba's [cache] lines go to stdout: pass them on
        if ln.startswith("@@"):
            line = ln
        else:
            print(ln, file=sys.stderr)
    if proc.returncode != 0 or line is None:
        print(f"cold_start: the child process failed (exit {proc.returncode})", file=sys.stderr)
        return 1
    data = json.loads(line[2:])
    print(f"import renderlab: {data['import_s'] * 1e3:8.1f} ms")
    print(f"{'first render in the process':<44} {'ms':>9}")
    pauses = []
    for stage, name, s in data["first"]:
        flag = "  <- compile pause?" if s > PAUSE_S else ""
        if s > PAUSE_S:
            pauses.append(f"{stage} {name}")
        print(f"  {stage + ' ' + name:<42} {s * 1e3:9.1f}{flag}")
    med = data["later_median_s"] * 1e3
    over = data["later_over"]
    print(f"later tiny renders: median {med:.1f} ms, max {data['later_max_s'] * 1e3:.1f} ms "
          f"over {data['later_n']}; " + (f"every one under {LATER_MS:.0f} ms" if not over else
                                          f"{over} at or over {LATER_MS:.0f} ms"))
    print("compile pauses (> 0.5 s): " + (", ".join(pauses) if pauses else "none"))
    from renderlab.io.atomic import write_text_atomic

    out = ROOT / "bench" / "cold_start.json"
    out.parent.mkdir(exist_ok=True)
    data.update(pause_threshold_s=PAUSE_S, pauses=pauses, python=sys.version.split()[0])
    write_text_atomic(out, json.dumps(data, indent=2) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
