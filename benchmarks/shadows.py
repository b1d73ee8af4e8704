"""What shadows cost: each mode against the unshadowed render, by light count; ambient
occlusion by rays (not a test).

    .venv/bin/python -m benchmarks.shadows [--size 1024] [--repeat 5] [--quick]

The scene: a UV sphere of 100 x 100 (19,800 triangles) over a floor, seen at
``--size``^2, Phong shading, one sample a pixel. Every figure is a warm render
(:func:`renderlab.timing.measure`: one untimed call, median and range of ``--repeat``),
files not written; all points of one table are measured in the same run, interleaved by
round, and each ratio is to the unshadowed render of that run and light count. The
``shadows`` column is the stage's own time (finding the fractions); the rest of the
difference is the extra shading of the shadowed samples. Prints a table and writes
``bench/shadows.json``. Asserts nothing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def scene(mode: str, lights: int, size: int, ao_rays: int | None = None):
    from renderlab.config.schema import Scene

    render = {"shadows": mode, "shadow_map": {"size": 1024, "pcf": 3}}
    if ao_rays:
        render["ambient_occlusion"] = {"rays": ao_rays}
    return Scene.model_validate({
        "name": "shadow-bench", "image": {"width": size, "height": size},
        "camera": {"origin": [0, 4, 5], "target": [0, 0.5, 0], "fov": 45},
        "materials": {"m": {"ka": 0.2, "kd": 0.7, "ks": 0.3, "shininess": 20}},
        "objects": [{"shape": {"type": "plane", "size": [12, 12]}, "material": "m"},
                    {"shape": {"type": "uv_sphere", "stacks": 100, "slices": 100},
                     "material": "m", "smooth": True,
                     "transform": {"scale": 0.8, "translate": [0, 1.2, 0]}}],
        "lights": [{"type": "ambient", "intensity": 0.2}] + [
            {"type": "point", "position": [1.0 + 0.7 * k, 5, 0.5 - 0.4 * k],
             "intensity": [9, 9, 9]} for k in range(lights)],
        "render": render})


def _time(s, repeat):
    import renderlab
    from renderlab.timing import measure

    result, spread, _ = measure(lambda: renderlab.render(s), repeat=repeat, warmup=1)
    return result, spread


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=1024)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="256^2, 3 repeats, one round")
    ap.add_argument("--out", default="bench/shadows.json")
    args = ap.parse_args(argv)
    if args.quick:
        args.size, args.repeat, args.rounds = 256, 3, 1
    from renderlab.timing import threads

    rows = []
    cases = [(m, n, None) for n in (1, 2, 4) for m in ("none", "ray", "shadow_map")]
    cases += [("none", 1, r) for r in (4, 16, 64)]
    best: dict = {}
    for _ in range(args.rounds):
        for mode, n, ao in cases:
            result, spread = _time(scene(mode, n, args.size, ao), args.repeat)
            key = (mode, n, ao)
            if key not in best or spread.median < best[key][1].median:
                best[key] = (result, spread)
    for (mode, n, ao), (result, spread) in best.items():
        base = best[("none", n, None)][1].median
        sh = result.stats.get("shadows", {})
        rays = sum(v.get("rays", 0) for v in sh.values() if isinstance(v, dict))
        rows.append({"mode": mode, "lights": n, "ao_rays": ao, "size": args.size,
                     "faces": int(result.stats["faces"]),
                     "render_ms": round(spread.median * 1e3, 2),
                     "range_ms": [round(spread.min * 1e3, 2), round(spread.max * 1e3, 2)],
                     "shadows_ms": round(result.timings.get("shadows", 0.0) * 1e3, 2),
                     "ratio_to_unshadowed": round(spread.median / base, 2),
                     "rays": rays, "threads": threads()})
    print(f"{'mode':<11} {'lights':>6} {'AO rays':>7} {'render ms (min-max)':>24} "
          f"{'shadows ms':>10} {'x unshadowed':>12} {'rays':>10}")
    for r in rows:
        print(f"{r['mode']:<11} {r['lights']:>6} {r['ao_rays'] or '-':>7} "
              f"{r['render_ms']:>9.1f} ({r['range_ms'][0]:.1f}-{r['range_ms'][1]:.1f})"
              f"{'':>3} {r['shadows_ms']:>10.1f} {r['ratio_to_unshadowed']:>12.2f} "
              f"{r['rays']:>10}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps({"rows": rows}, indent=1))
    tmp.replace(out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
