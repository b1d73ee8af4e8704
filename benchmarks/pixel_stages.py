"""Per-stage times of the 20k sphere against the pixel count, two source trees interleaved.

    python -m benchmarks.pixel_stages [--against /work/main] [--sizes 512 1024 2048 4096]
                                      [--rounds 5] [--threads 1]

Each (tree, size) runs in a fresh process: two untimed renders, then ``--rounds`` timed
ones; per stage the median of the pipeline's own timers (``Result.timings``), the whole
``render`` call (``total``) and the minor page faults per render (``getrusage``: fresh
pages touched). The processes of the two trees alternate size by size, so both see the
same machine load. Prints a table per tree and the log-log slope of each stage against
the pixel count (``np.polyfit`` on the logs; 1.0 is linear), and writes
``bench/pixel_stages.json``. Asserts nothing. Memory: about 100 bytes per pixel at one
sample (the FragmentBuffer, the shading output, the four images), 1.7 GB at 4096^2.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = "configs/bench/sphere-20k.yaml"
STAGES = ("visibility", "shading", "composite", "total")


def child(size: int, rounds: int) -> dict:
    """Runs in the measured tree's process (only ``renderlab`` is imported)."""
    import resource
    import statistics
    import time

    import renderlab

    scene = renderlab.load_scene(SCENE)
    scene = scene.model_copy(update={"image": scene.image.model_copy(
        update={"width": size, "height": size})})
    for _ in range(2):
        renderlab.render(scene)
    stages: dict = {}
    faults = []
    for _ in range(rounds):
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        t0 = time.perf_counter()
        r = renderlab.render(scene)
        stages.setdefault("total", []).append(time.perf_counter() - t0)
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
        for k, v in r.timings.items():
            stages.setdefault(k, []).append(v)
        del r
    out = {k: 1e3 * statistics.median(v) for k, v in stages.items()}
    out["minor_faults"] = statistics.median(faults)
    try:
        with open("/proc/self/status") as fh:
            out["peak_rss_mb"] = next(int(ln.split()[1]) / 1024 for ln in fh
                                      if ln.startswith("VmHWM"))
    except (OSError, StopIteration):
        pass
    return out


def run_child(tree: Path, size: int, rounds: int, threads: int | None) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    if threads:
        env["NUMBA_NUM_THREADS"] = str(threads)
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", str(size),
                           str(rounds)], cwd=tree, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True)
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("@@")), None)
    if proc.returncode or line is None:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"error": tail[:200]}
    return json.loads(line[2:])


def slope(xs, ys):
    """Log-log slope of ys against xs (None with fewer than two points)."""
    import numpy as np

    pts = [(x, y) for x, y in zip(xs, ys) if y and y > 0]
    if len(pts) < 2:
        return None
    return float(np.polyfit(np.log([p[0] for p in pts]), np.log([p[1] for p in pts]), 1)[0])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--child", nargs=2, type=int, help=argparse.SUPPRESS)
    ap.add_argument("--against", type=Path, help="another source tree (main's checkout)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[512, 1024, 2048, 4096])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", type=int, default=None,
                    help="NUMBA_NUM_THREADS of the children (default: numba's)")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "pixel_stages.json")
    args = ap.parse_args(argv)
    if args.child:
        print("@@" + json.dumps(child(*args.child)), flush=True)
        return 0
    trees = {"this": ROOT}
    if args.against:
        trees = {"against": args.against.resolve(), "this": ROOT}
    results = {name: {} for name in trees}
    for size in args.sizes:
        for name, tree in trees.items():
            results[name][size] = run_child(tree, size, args.rounds, args.threads)
            print(f"  {name:8s} {size:5d}^2 " + " ".join(
                f"{k} {results[name][size].get(k, float('nan')):8.1f}" for k in STAGES),
                flush=True)
    doc = {"threads": args.threads, "rounds": args.rounds, "load_avg": os.getloadavg(),
           "trees": {n: str(t) for n, t in trees.items()}, "results": results, "slopes": {}}
    print(f"\nmedian ms of {args.rounds} warm renders (threads: {args.threads or 'default'}); "
          f"slope: log-log against pixels, {args.sizes[0]}..{args.sizes[-1]}")
    for name in trees:
        rows = results[name]
        stages = [s for s in ("visibility", "shading", "composite", "depth_cue", "total")
                  if any(s in r for r in rows.values())]
        print(f"{name} ({trees[name]})")
        print("  size    " + "".join(f"{s:>12s}" for s in stages) + "   faults  peak MB")
        for size, r in rows.items():
            print(f"  {size:5d}^2 " + "".join(f"{r.get(s, float('nan')):12.1f}" for s in stages)
                  + f"   {r.get('minor_faults', float('nan')):6.0f}"
                  + f"  {r.get('peak_rss_mb', float('nan')):7.0f}")
        px = [s * s for s in rows]
        sl = {s: slope(px, [r.get(s) for r in rows.values()]) for s in stages}
        doc["slopes"][name] = sl
        print("  slope   " + "".join(f"{'-' if v is None else f'{v:.2f}':>12s}"
                                     for v in sl.values()))
    args.out.parent.mkdir(exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
