"""The tables ``make bench`` prints from its results (rich on a terminal, plain lines when
piped). Column meanings are in README's "Benchmarks" section."""

from __future__ import annotations

import sys


def _f(x, fmt="{:.1f}", none="-"):
    return none if x is None else fmt.format(x)


def _ratio(x):
    return _f(x, "{:.2f}x")


def _mb(b):
    return None if b is None else b / 2 ** 20


def _method(r):
    run = r.get("visibility_run")
    vis = r["visibility"] + (f" (plan runs {run})" if run and run != r["visibility"] else "")
    return f"{vis} + {r['shading']}"


class Printer:
    """Prints progress lines and the final tables."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stdout
        self.rich = self.stream.isatty()
        if self.rich:
            try:
                from rich.console import Console
                self.console = Console(file=self.stream)
                # wide tables: never squeeze cells into "…"; a narrow terminal wraps lines
                self.console = Console(file=self.stream, width=max(self.console.width, 240))
            except ImportError:
                self.rich = False

    def note(self, text: str) -> None:
        print(text, file=self.stream, flush=True)

    def progress(self, i, n, r) -> None:
        size = f"{r['width']}x{r['height']}"
        what = r["scene"] + (f" {r['triangles']:,}" if r.get("triangles") else "")
        status = (r["status"] if r["status"] != "ok" else
                  f"peak {r['rss_peak_mb']:.0f} MB" if r.get("probe") else
                  f"{r['whole_ms']:.0f} ms")
        probe = " memory probe" if r.get("probe") else ""
        self.note(f"  [{i}/{n}] {what} {size} {r['visibility']}+{r['shading']}{probe}: {status} "
                  f"({r['wall_s']:.1f} s)")

    # ------------------------------------------------------------------ tables
    def table(self, title, header, rows, footer=()):
        if self.rich:
            from rich.table import Table

            t = Table(title=title, title_justify="left", header_style="bold")
            for i, h in enumerate(header):
                t.add_column(h, justify="left" if i == 0 else "right", no_wrap=True)
            for row in rows:
                t.add_row(*[str(c) for c in row])
            self.console.print(t)
            for line in footer:
                self.console.print(line)
            return
        self.note(f"\n{title}")
        widths = [max(len(str(h)), *(len(str(row[i])) for row in rows)) if rows else len(h)
                  for i, h in enumerate(header)]
        fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
        self.note("  " + fmt.format(*header))
        for row in rows:
            self.note("  " + fmt.format(*[str(c) for c in row]))
        for line in footer:
            self.note("  " + line)

    def report(self, doc) -> None:
        cases = doc["cases"]
        self._methods(cases)
        self._llvmpipe(cases)
        if "scaling" in doc:
            self._scaling(doc["scaling"])
        self._memory(cases, doc["memory_goal"])
        cold = doc.get("cold_start")
        if cold:
            lines = cold.get("printed") or [cold.get("status", "")]
            self.note("\nCold start (benchmarks/cold_start.py, bench/cold_start.json)")
            for ln in lines:
                if ln.strip():
                    self.note("  " + ln)

    def _methods(self, cases):
        header = ["method", "faces", "whole ms", "render ms", "vis ms", "vis/zbuf",
                  "shade ms", "shade/phong", "render/zbuf", "peak RSS MB", "mesh+frame MB",
                  "RSS/buffers", "rounds"]
        by_scene = {}
        for r in cases:
            if "methods" in r["sections"]:
                by_scene.setdefault(r["scene"], []).append(r)
        for scene, rows in by_scene.items():
            out = []
            for r in rows:
                if r["status"] != "ok":
                    out.append([_method(r)] + [r["status"]] + [""] * (len(header) - 2))
                    continue
                st = r["stages_ms"]
                out.append([_method(r), f"{r['faces']:,}", _f(r["whole_ms"]),
                            _f(r["render_ms"]), _f(r.get("visibility_ms")),
                            _ratio(r.get("visibility_vs_zbuffer")), _f(st.get("shading")),
                            _ratio(r.get("shading_vs_phong")),
                            _ratio(r.get("render_vs_zbuffer")), _f(r["rss_peak_mb"], "{:.0f}"),
                            _f(_mb(r["mesh_bytes"] + r["frame_bytes"]), "{:.0f}"),
                            _ratio(r.get("rss_vs_buffers")), r["rounds"]])
            w, h = rows[0]["width"], rows[0]["height"]
            self.table(f"Frame time per method: {scene}, {w}x{h} (ratios to zbuffer + phong, "
                       f"same run)", header, out)

    def _llvmpipe(self, cases):
        rows, reasons = [], set()
        for r in cases:
            if not r.get("llvmpipe") or r["status"] != "ok":
                continue
            if "llvmpipe_ms" not in r:
                reasons.add(r.get("llvmpipe_unavailable", "not measured"))
                continue
            st = r["stages_ms"]
            split = ", ".join(f"{k} {st[k]:.1f}" for k in ("backface", "visibility", "shading",
                                                           "composite") if k in st)
            targets = r.get("llvmpipe_targets", {})
            by = "  ".join(f"{t} {_f(v['ms'])}" for t, v in targets.items())
            lim = r.get("physical_limit")
            rows.append([f"{r['scene']} {r['width']}x{r['height']}", f"{r['faces']:,}",
                         f"{r['render_ms']:.1f} ({split})", _f(r["whole_ms"]),
                         by or _f(r["llvmpipe_ms"]), _ratio(r["render_vs_llvmpipe"]),
                         _ratio(r["whole_vs_llvmpipe"]),
                         (f"{lim['limit_ms']:.2f} (memory {lim['memory_ms']:.2f}, "
                          f"compute {lim['compute_ms']:.2f})") if lim else "n/a",
                         _ratio(r["render_vs_limit"]) if lim else "n/a",
                         f"{r['covered']:,}", f"{r['llvmpipe_covered']:,}"])
        footer = [f"llvmpipe not available ({why})" for why in sorted(reasons)]
        if rows or footer:
            self.table("Depth buffer + Phong against llvmpipe at its best (a shader made for "
                       "the scene; ratios to the faster target; same scene, same run, rounds "
                       "interleaved) and against the frame's physical limit",
                       ["scene", "faces", "renderlab render ms (stages)", "whole ms",
                        "llvmpipe ms by target", "render/llvmpipe", "whole/llvmpipe",
                        "physical limit ms", "render/limit", "covered renderlab",
                        "covered llvmpipe"], rows, footer)

    def _scaling(self, sc):
        for name, label in (("triangles", "triangles"), ("pixels", "pixels")):
            s = sc.get(name)
            if not s or not s["points"]:
                continue
            rows = [[f"{p['x']:,}", _f(p["render_ms"]), _f(p["whole_ms"]),
                     _f(p["visibility_ms"]), _f(p["shading_ms"]), _f(p.get("composite_ms"))]
                    for p in s["points"]]
            footer = [f"log-log slope: render {_f(s['slope_render'], '{:.2f}')}, whole "
                      f"{_f(s['slope_whole'], '{:.2f}')}, visibility "
                      f"{_f(s['slope_visibility'], '{:.2f}')}, shading "
                      f"{_f(s['slope_shading'], '{:.2f}')}, composite "
                      f"{_f(s.get('slope_composite'), '{:.2f}')} (1.0 = linear in {label})"]
            self.table(f"Scaling with {label} (depth buffer + Phong)",
                       [label, "render ms", "whole ms", "vis ms", "shade ms", "composite ms"],
                       rows, footer)

    def _memory(self, cases, goal):
        rows = []
        for r in cases:
            if (r["status"] != "ok" or r["visibility"] != "zbuffer" or r["shading"] != "phong"
                    or r.get("probe")):
                continue
            rows.append([f"{r['scene']}" + (f" {r['triangles']:,}" if r.get("triangles") else "")
                         + f" {r['width']}x{r['height']}", f"{r['faces']:,}",
                         _f(r["rss_import_mb"], "{:.0f}"), _f(r["rss_peak_mb"], "{:.0f}"),
                         _f(_mb(r["mesh_bytes"]), "{:.0f}"), _f(_mb(r["frame_bytes"]), "{:.0f}"),
                         _ratio(r["rss_vs_buffers"]), _ratio(r["rss_above_import_vs_buffers"])])
        if rows:
            self.table("Peak memory (fresh process per case; depth buffer + Phong)",
                       ["case", "faces", "RSS after import MB", "peak RSS MB", "mesh MB",
                        "frame MB", "peak/buffers", "(peak-import)/buffers"], rows)
        probes = [r for r in cases if r.get("probe") == "memory"]
        rows, footer = [], []
        for r in probes:
            what = (f"{r['scene']}" + (f" {r['triangles']:,}" if r.get("triangles") else "")
                    + f" {r['width']}x{r['height']}")
            if r["status"] != "ok":
                rows.append([what] + ["-"] * 8 + [r["status"]])
                continue
            rows.append([what, f"{r['faces']:,}", _f(r["rss_import_mb"], "{:.0f}"),
                         _f(r["rss_runtime_mb"], "{:.0f}"), _f(r["shared_mb"], "{:.0f}"),
                         _f(r["rss_peak_mb"], "{:.0f}"),
                         _f(_mb(r["mesh_bytes"] + r["frame_bytes"]), "{:.0f}"),
                         _ratio(r["rss_vs_buffers"]), _ratio(r["render_peak_vs_buffers"]),
                         r.get("geometry_source") or "-"])
            ok = r["rss_vs_buffers"] <= goal
            footer.append(
                ("" if r["faces"] > 900_000 else "(the goal is for the 1M spheres) ") +
                f"goal: peak RSS of the {r['scene']} ({r['faces']:,} faces) at "
                f"{r['width']}x{r['height']} <= {goal:g}x mesh + frame buffers: "
                f"{r['rss_vs_buffers']:.2f}x ({'met' if ok else 'not met'}); the render's "
                f"own peak over the {r['rss_runtime_mb']:.0f} MB runtime: "
                f"{r['render_peak_vs_buffers']:.2f}x")
        if probes:
            self.table("Memory probe (kernels loaded by a tiny scene first, then peak RSS "
                       "reset and the scene rendered once; depth buffer + Phong)",
                       ["case", "faces", "import MB", "runtime MB", "of it shared MB",
                        "peak RSS MB", "mesh+frame MB", "peak/buffers",
                        "(peak-runtime)/buffers", "geometry"], rows, footer)
