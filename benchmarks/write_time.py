"""The write stage of a large render: time, file size and memory (not a test).

    .venv/bin/python -m benchmarks.write_time [--size 4096] [--scene configs/spheres-shading.yaml]
                                              [--repeat 3] [--threads 1 2]

Renders ``--scene`` once at ``size`` x ``size`` and writes its image with each EXR
compression (NONE, ZIP, ZIPS, PIZ, ZSTD, and the lossy DWAA / DWAB / PXR24 for comparison)
and OpenEXR thread counts, and the PNG: the table gives the median seconds, the file size
and whether the float32 planes read back bitwise (lossless). ``before`` rows time the
writers as they were before this benchmark (colour-science's float64 sRGB encoding of the
whole image, per-channel EXR copies, ZIP): the same formulas, kept here for the
comparison. Then the whole command, ``renderlab render`` (render and write, the default
formats) in a fresh process, with its peak RSS (``resource.getrusage``) against the plan's
estimate, the before writers patched in for the before row. Writes
``bench/write_time.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

#: The writers as they were (io/images.py before the large-image work), for "before" rows.
_BEFORE = '''
import numpy as np, OpenEXR
from PIL import Image as PILImage
from renderlab.color.srgb import linear_to_srgb, to_uint8
from renderlab.io.atomic import atomic_path

def before_png(path, rgb):
    data = to_uint8(linear_to_srgb(rgb))
    with atomic_path(path) as tmp:
        PILImage.fromarray(data, mode="RGB").save(tmp, format="PNG")

def before_exr(path, rgb, depth=None, extra=None, **_):
    rgb = np.asarray(rgb, np.float32)
    channels = {c: np.ascontiguousarray(rgb[..., k]) for k, c in enumerate("RGB")}
    if depth is not None:
        channels["Z"] = np.ascontiguousarray(depth, np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        OpenEXR.File(header, channels).write(str(tmp))
'''

#: ``renderlab render`` in a fresh process, printing its peak RSS; ``before`` patches the
#: old writers into io/outputs (they write by path, so they are given the temporary's path).
_COMMAND = '''
import resource, sys, time, json
before = sys.argv[1] == "before"
import renderlab.io.outputs as outputs
if before:
    exec(BEFORE)
    outputs.write_png = lambda fh, rgb: _via(fh, before_png, rgb)
    outputs.write_exr = lambda fh, rgb, depth: _via(fh, before_exr, rgb, depth)
import psutil
base = psutil.Process().memory_info().rss
from renderlab.cli import main
t = time.perf_counter()
rc = main(["render", *sys.argv[2:]])
print(json.dumps({"rc": rc, "seconds": time.perf_counter() - t, "base_rss": base,
                  "peak_rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
'''

_VIA = '''
import os, tempfile
def _via(fh, writer, *args):
    """Run a path writer, then copy its file into the FileSet's temporary ``fh``."""
    d = tempfile.mkdtemp()
    p = os.path.join(d, "x" + (".png" if writer is before_png else ".exr"))
    writer(p, *args)
    with open(p, "rb") as src:
        while True:
            b = src.read(1 << 20)
            if not b:
                break
            fh.write(b)
    os.unlink(p); os.rmdir(d)
'''


def _median(fn, repeat):
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def _lossless(path, rgb, depth) -> bool:
    from renderlab.io.images import read_exr

    back = read_exr(path)
    return bool(np.array_equal(back["RGB"], rgb) and np.array_equal(back["Z"], depth))


def _command(mode, scene, size, out) -> dict:
    code = ("BEFORE = " + repr(_BEFORE + _VIA) + "\n" + _COMMAND)
    r = subprocess.run([sys.executable, "-c", code, mode, str(scene),
                        f"image.width={size}", f"image.height={size}", "--out", str(out)],
                       capture_output=True, text=True, cwd=ROOT, check=False)
    if r.returncode:
        raise SystemExit(f"render ({mode}) failed:\n{r.stderr[-2000:]}")
    data = json.loads(r.stdout.strip().splitlines()[-1])
    record = json.loads((Path(out) / "run.json").read_text())
    data["timings_s"] = record["timings_s"]
    data["estimate"] = record["plan"]["memory"]
    data["files"] = {p.name: p.stat().st_size for p in Path(out).iterdir()}
    return data


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--size", type=int, default=4096)
    ap.add_argument("--scene", default=str(ROOT / "configs" / "spheres-shading.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, nargs="*", default=[1, os.cpu_count() or 1])
    ap.add_argument("--compressions", nargs="*",
                    default=["none", "zip", "zips", "piz", "zstd", "dwaa", "dwab", "pxr24"])
    ap.add_argument("--out", default=str(ROOT / "bench" / "write_time.json"))
    args = ap.parse_args()

    n = args.size
    # First, while this process is small: a child's ru_maxrss starts from its parent's
    # high-water mark at fork (Linux carries it across exec).
    with tempfile.TemporaryDirectory() as d:
        commands = {mode: _command(mode, args.scene, n, Path(d) / mode)
                    for mode in ("before", "after")}

    import renderlab
    from renderlab.io.images import EXR_COMPRESSIONS, EXR_LOSSY, srgb8, write_exr, write_png

    scene = renderlab.load_scene(args.scene, [f"image.width={n}", f"image.height={n}"])
    result = renderlab.render(scene)
    rgb, depth = result.image, result.depth
    del result
    ns = {}
    exec(_BEFORE, ns)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        srgb8(rgb[:4])  # compile / load the kernel
        t_before = _median(lambda: ns["before_png"](d / "b.png", rgb), args.repeat)
        rows.append({"what": "png (before: colour float64 sRGB)", "seconds": t_before,
                     "bytes": (d / "b.png").stat().st_size, "lossless": None})
        t = _median(lambda: write_png(d / "a.png", rgb), args.repeat)
        same = np.array_equal(np.asarray(__import__("PIL.Image").Image.open(d / "a.png")),
                              np.asarray(__import__("PIL.Image").Image.open(d / "b.png")))
        rows.append({"what": "png", "seconds": t, "bytes": (d / "a.png").stat().st_size,
                     "lossless": None, "same_pixels_as_before": bool(same)})
        t_srgb = _median(lambda: srgb8(rgb), args.repeat)
        rows.append({"what": "  of which sRGB 8-bit codes (srgb8)", "seconds": t_srgb,
                     "bytes": None, "lossless": None})
        t = _median(lambda: ns["before_exr"](d / "b.exr", rgb, depth), args.repeat)
        rows.append({"what": "exr zip (before: per-channel copies)", "seconds": t,
                     "bytes": (d / "b.exr").stat().st_size,
                     "lossless": _lossless(d / "b.exr", rgb, depth)})
        for comp in args.compressions:
            if comp not in EXR_COMPRESSIONS:
                continue
            for th in args.threads:
                path = d / f"{comp}-{th}.exr"
                t = _median(lambda p=path, c=comp, k=th: write_exr(p, rgb, depth, compression=c,
                                                                  threads=k), args.repeat)
                rows.append({"what": f"exr {comp}" + (" (lossy)" if comp in EXR_LOSSY else ""),
                             "threads": th, "seconds": t, "bytes": path.stat().st_size,
                             "lossless": _lossless(path, rgb, depth)})
                path.unlink()

    print(f"write stage, {n}x{n} ({Path(args.scene).name}), median of {args.repeat}, "
          f"{os.cpu_count()} CPUs")
    print(f"{'what':40s} {'threads':>7s} {'seconds':>8s} {'MB':>8s}  lossless")
    for r in rows:
        mb = f"{r['bytes'] / 1e6:8.1f}" if r["bytes"] else " " * 8
        ll = {True: "yes", False: "no", None: ""}[r["lossless"]]
        print(f"{r['what']:40s} {r.get('threads', ''):>7} {r['seconds']:8.2f} {mb}  {ll}")
    pixels = n * n
    print(f"\nrenderlab render at {n}x{n} (default formats), fresh process:")
    for mode, c in commands.items():
        extra = c["peak_rss"] - c["base_rss"]
        print(f"  {mode:6s}: {c['seconds']:6.2f} s (write {c['timings_s']['write']:.2f} s), "
              f"peak RSS {c['peak_rss'] / 1e9:.2f} GB: {extra / pixels:.0f} bytes/pixel above "
              f"the {c['base_rss'] / 1e6:.0f} MB of libraries; estimate "
              f"{c['estimate']['bytes_per_pixel']:.0f} bytes/pixel "
              f"+ {c['estimate']['fixed_bytes'] / 1e6:.0f} MB ({c['estimate']['peak_stage']}); "
              f"files {', '.join(f'{k} {v / 1e6:.1f} MB' for k, v in sorted(c['files'].items()))}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"size": n, "scene": Path(args.scene).name,
                               "cpus": os.cpu_count(), "platform": platform.platform(),
                               "rows": rows, "commands": commands}, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
