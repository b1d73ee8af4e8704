"""``make bench``: frame times per method, llvmpipe in the same run, scaling, peak memory.

Every case runs in a fresh process (``benchmarks/bench_child.py``) so that its peak RSS is
its own; a case that takes longer than the timeout is killed and reported as "over N s".
Sections (all at 1024x1024 unless said):

* methods: every visibility method (with Phong) and every shading method (with the
  depth buffer) on the 20k and 1M spheres and on the 100-object scene
  (``benchmarks/bench_scenes.py``), with ratios to the depth buffer + Phong measured in
  the same run on the same scene;
* llvmpipe: every depth buffer + Phong case also draws the same geometry, camera, light
  and Phong model through Mesa's llvmpipe (``benchmarks/llvmpipe.py``: a shader made for
  the scene, into RGBA8 and into RGBA32F), rounds interleaved with renderlab's; both
  targets' times, the ratio to the faster, both covered pixel counts and the ratio to the
  frame's physical limit (``benchmarks/physical_limit.py``, the machine measured in the
  same run) are printed, or "llvmpipe not available (reason)"; no remembered figure, ever;
* scaling: UV spheres of 10k..1M triangles, and the 20k sphere at 256^2..2048^2 (and
  4096^2 with ``--pixels-4096``: about 1.7 GB peak RSS at one sample, a few seconds a
  render), with the log-log slope (``np.polyfit`` on the logs) of time against triangles
  and pixels, per stage (visibility, shading, composite) and of the whole render;
* memory: every case's peak RSS beside its mesh and frame-buffer bytes; and, for the 1M
  spheres (the 20k one with ``--quick``), a probe (``bench_child.memory_probe``) that
  separates what renderlab's runtime holds before the scene (Python, numba, LLVM and the
  loaded kernels) from the peak of the scene's own render;
* cold start: ``benchmarks/cold_start.py`` run as part of ``make bench`` (its JSON is
  embedded).

Writes ``bench/results.json`` (atomically; ``bench/`` is machine output, gitignored) and
prints tables (rich on a terminal, plain lines when piped). Asserts nothing.

    python -m benchmarks.frame_time [--quick] [--rounds N] [--timeout S] [--only SECTION]
                                    [--pixels-4096]

Environment: ``BENCH_QUICK=1`` (methods on the 20k sphere only, short scaling, 1 round,
no cold start: 15 cases, about a minute on an idle machine), ``BENCH_ROUNDS``,
``BENCH_TIMEOUT`` (seconds per case).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "bench" / "results.json"
SECTIONS = ("methods", "scaling", "memory", "cold_start")

TRIANGLES = (10_000, 30_000, 100_000, 300_000, 1_000_000)
PIXELS = (256, 512, 1024, 2048)
#: Added by ``--pixels-4096`` (BENCH_4096=1).
BIG_PIXELS = (4096,)
QUICK_TRIANGLES = (10_000, 30_000, 100_000)
QUICK_PIXELS = (256, 512, 1024)
#: The memory goal: peak RSS of the 1M sphere at most this times mesh + frame buffers.
MEMORY_GOAL = 2.0


def _case(scene, visibility="zbuffer", shading="phong", size=1024, triangles=None, *,
          rounds, section):
    return {"scene": scene, "visibility": visibility, "shading": shading, "width": size,
            "height": size, "triangles": triangles, "rounds": rounds,
            "llvmpipe": visibility == "zbuffer" and shading == "phong", "slow_s": 8.0,
            "section": section}


def _key(case) -> tuple:
    return (case["scene"], case["visibility"], case["shading"], case["width"],
            case["triangles"], case.get("probe"))


def plan_cases(quick: bool, rounds: int, sections, big: bool = False) -> list[dict]:
    """The cases, each once (a case two sections share runs once)."""
    from renderlab.registry import SHADING, VISIBILITY

    cases = []
    if "methods" in sections:
        scenes = ("sphere-20k",) if quick else ("sphere-20k", "sphere-1m", "objects-100")
        for scene in scenes:
            for vis in VISIBILITY.names():
                cases.append(_case(scene, vis, "phong", rounds=rounds, section="methods"))
            for sh in SHADING.names():
                if sh != "phong":
                    cases.append(_case(scene, "zbuffer", sh, rounds=rounds,
                                       section="methods"))
    if "scaling" in sections:
        for t in QUICK_TRIANGLES if quick else TRIANGLES:
            cases.append(_case("uv-sphere", triangles=t, rounds=rounds,
                               section="scaling-triangles"))
        for p in (QUICK_PIXELS if quick else PIXELS) + (BIG_PIXELS if big else ()):
            cases.append(_case("sphere-20k", size=p, rounds=rounds, section="scaling-pixels"))
    if "memory" in sections:
        probes = ((("sphere-20k", None),) if quick
                  else (("sphere-1m", None), ("uv-sphere", 1_002_000)))
        for scene, t in probes:
            c = _case(scene, triangles=t, rounds=1, section="memory")
            c.update(probe="memory", llvmpipe=False)
            cases.append(c)
    seen, unique = {}, []
    for c in cases:
        k = _key(c)
        if k in seen:
            seen[k]["sections"].append(c["section"])
            continue
        c["sections"] = [c.pop("section")]
        seen[k] = c
        unique.append(c)
    return unique


def run_case(case: dict, timeout: float) -> dict:
    """The child's measurements for ``case`` ({"status": "over N s"} on timeout)."""
    spec = {k: v for k, v in case.items() if k != "sections"}
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, "-m", "benchmarks.bench_child", json.dumps(spec)],
                              cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": f"over {timeout:g} s", "wall_s": time.perf_counter() - t0}
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("@@")), None)
    if proc.returncode != 0 or line is None:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"status": f"failed (exit {proc.returncode}: {tail[:200]})",
                "wall_s": time.perf_counter() - t0}
    data = json.loads(line[2:])
    data["status"] = "error: " + data["error"] if "error" in data else "ok"
    data["wall_s"] = time.perf_counter() - t0
    return data


def _ok(r) -> bool:
    return r.get("status") == "ok"


def add_ratios(results: list[dict], limits: dict | None = None) -> None:
    """Ratios to the depth buffer + Phong case of the same scene and size, same run, to
    llvmpipe (its faster target) and, with ``limits`` (:func:`benchmarks.physical_limit.
    machine`, measured in the same run), to the frame's physical limit."""
    for r in results:
        if _ok(r) and r.get("probe") == "memory":
            mem = r["mesh_bytes"] + r["frame_bytes"]
            r["rss_vs_buffers"] = r["rss_peak_mb"] * 2 ** 20 / mem
            r["render_peak_vs_buffers"] = r["render_peak_mb"] * 2 ** 20 / mem
    base = {(r["scene"], r["width"], r["triangles"]): r for r in results
            if r["visibility"] == "zbuffer" and r["shading"] == "phong" and _ok(r)
            and not r.get("probe")}
    for r in results:
        if r.get("probe"):
            continue
        b = base.get((r["scene"], r["width"], r["triangles"]))
        if not _ok(r) or b is None:
            continue
        vis = r.get("direct_visibility_ms", r["stages_ms"].get("visibility"))
        r["visibility_ms"] = vis
        bvis = b["stages_ms"].get("visibility")
        if vis and bvis:
            r["visibility_vs_zbuffer"] = vis / bvis
        sh, bsh = r["stages_ms"].get("shading"), b["stages_ms"].get("shading")
        if sh and bsh:
            r["shading_vs_phong"] = sh / bsh
        r["render_vs_zbuffer"] = r["render_ms"] / b["render_ms"]
        mem = r["mesh_bytes"] + r["frame_bytes"]
        r["rss_vs_buffers"] = r["rss_peak_mb"] * 2 ** 20 / mem
        r["rss_above_import_vs_buffers"] = (r["rss_peak_mb"] - r["rss_import_mb"]) * 2 ** 20 / mem
        if "llvmpipe_ms" in r:
            r["render_vs_llvmpipe"] = r["render_ms"] / r["llvmpipe_ms"]
            r["whole_vs_llvmpipe"] = r["whole_ms"] / r["llvmpipe_ms"]
        if limits and "lit_samples" in r:
            from benchmarks.physical_limit import limit_ms

            r["physical_limit"] = limit_ms(r["frame_bytes"], r["lit_samples"], r["lights"],
                                           limits)
            r["render_vs_limit"] = r["render_ms"] / r["physical_limit"]["limit_ms"]


def slope(xs, ys) -> float | None:
    """Log-log slope of ys against xs (None with fewer than two points)."""
    pts = [(x, y) for x, y in zip(xs, ys) if y and y > 0]
    if len(pts) < 2:
        return None
    lx, ly = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(lx, ly, 1)[0])


def scaling(results: list[dict]) -> dict:
    out = {}
    for name, section, x in (("triangles", "scaling-triangles", "faces"),
                             ("pixels", "scaling-pixels", "pixels")):
        rows = [r for r in results if section in r["sections"] and _ok(r)
                and not r.get("probe")]
        for r in rows:
            r["pixels"] = r["width"] * r["height"]
        rows.sort(key=lambda r: r[x])
        xs = [r[x] for r in rows]
        out[name] = {"points": [{"x": r[x], "render_ms": r["render_ms"],
                                 "whole_ms": r["whole_ms"],
                                 "visibility_ms": r["stages_ms"].get("visibility"),
                                 "shading_ms": r["stages_ms"].get("shading"),
                                 "composite_ms": r["stages_ms"].get("composite")}
                                for r in rows],
                     "slope_render": slope(xs, [r["render_ms"] for r in rows]),
                     "slope_whole": slope(xs, [r["whole_ms"] for r in rows]),
                     "slope_visibility": slope(xs, [r["stages_ms"].get("visibility")
                                                    for r in rows]),
                     "slope_shading": slope(xs, [r["stages_ms"].get("shading")
                                                 for r in rows]),
                     "slope_composite": slope(xs, [r["stages_ms"].get("composite")
                                                   for r in rows])}
    return out


def cold_start(timeout: float) -> dict:
    """Run benchmarks/cold_start.py (it writes bench/cold_start.json) and return that."""
    try:
        proc = subprocess.run([sys.executable, "-m", "benchmarks.cold_start"], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"status": f"over {timeout:g} s"}
    path = ROOT / "bench" / "cold_start.json"
    if proc.returncode != 0 or not path.exists():
        tail = (proc.stdout.strip().splitlines() or ["no output"])[-1]
        return {"status": f"failed (exit {proc.returncode}: {tail[:200]})"}
    data = json.loads(path.read_text())
    data["status"] = "ok"
    data["printed"] = proc.stdout.splitlines()
    return data


def machine() -> dict:
    try:
        import psutil
        mem = psutil.virtual_memory().total
    except ImportError:
        mem = None
    return {"python": sys.version.split()[0], "platform": platform.platform(),
            "cpus": os.cpu_count(), "memory_bytes": mem,
            "load_avg": list(os.getloadavg()), "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                    time.gmtime())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", default=os.environ.get("BENCH_QUICK")
                    not in (None, "", "0"), help="short version (BENCH_QUICK=1)")
    ap.add_argument("--rounds", type=int, default=int(os.environ.get("BENCH_ROUNDS", 0)) or None,
                    help="renders per case after the first (median; default 3, quick 1)")
    ap.add_argument("--timeout", type=float, default=float(os.environ.get("BENCH_TIMEOUT", 0))
                    or None, help="seconds per case (default 150, quick 60)")
    ap.add_argument("--only", choices=SECTIONS, action="append",
                    help="run only these sections (repeatable)")
    ap.add_argument("--pixels-4096", action="store_true",
                    default=os.environ.get("BENCH_4096") not in (None, "", "0"),
                    help="the pixel scaling also at 4096^2 (about 1.7 GB; BENCH_4096=1)")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)
    rounds = args.rounds or (1 if args.quick else 7)
    timeout = args.timeout or (60.0 if args.quick else 150.0)
    sections = tuple(args.only or SECTIONS)

    from benchmarks.bench_report import Printer
    from renderlab.io.atomic import write_text_atomic

    printer = Printer()
    cases = plan_cases(args.quick, rounds, sections, args.pixels_4096)
    printer.note(f"make bench: {len(cases)} cases, each in a fresh process; median of "
                 f"{rounds} round(s) after a first render; timeout {timeout:g} s per case"
                 + (" (BENCH_QUICK)" if args.quick else ""))
    t_start = time.perf_counter()
    results = []
    for i, case in enumerate(cases, 1):
        r = dict(case, **run_case(case, timeout))
        results.append(r)
        printer.progress(i, len(cases), r)
    from benchmarks.physical_limit import machine as measured_limits

    limits = measured_limits()
    add_ratios(results, limits)
    doc = {"machine": dict(machine(), **limits), "quick": args.quick, "rounds": rounds,
           "timeout_s": timeout, "memory_goal": MEMORY_GOAL, "cases": results}
    if any(s.startswith("scaling") for c in cases for s in c["sections"]):
        doc["scaling"] = scaling(results)
    if "cold_start" in sections and not args.quick:
        doc["cold_start"] = cold_start(timeout)
    doc["total_s"] = time.perf_counter() - t_start
    write_text_atomic(args.out, json.dumps(doc, indent=1, default=float) + "\n")
    printer.report(doc)
    try:
        shown = args.out.resolve().relative_to(ROOT)
    except ValueError:
        shown = args.out
    printer.note(f"wrote {shown} in {doc['total_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
