"""The accuracy report's ``index.html``: self-contained (styles and script inline, images
in ``img/`` beside it, no network request), at most 1400 px wide.

Per scene: a flip view per point (click an image to cycle it render -> reference -> error
heatmap; F or space moves every image to the next view together), the error heatmap's
colour bar (magma, 0 to the largest error, as ``compare`` draws it), a table of accuracy
(the metrics ``renderlab compare`` prints, the error percentiles, the reference's noise,
the visibility mismatch) and a table of time (the warm render's median and min-max over
its repeats, the first render of the job apart, each stage in ms in pipeline order,
writing the files last). Sweeps get their time-against-error plot, Mitsuba's measured
curve and the equal-error / equal-time table (:mod:`renderlab.report.sweeps`). On load, a
small script writes into ``<body>`` ``data-images-loaded`` (images with naturalWidth >
0), ``data-images``, ``data-table-rows`` (JSON: rows per method table) and
``data-width`` (the page's scroll width), for headless checks.
"""

from __future__ import annotations

import html
import re
import shutil
from pathlib import Path

__all__ = ["write_page"]

_CSS = """
body{font-family:sans-serif;margin:1.5em;color:#222;max-width:1340px}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:12px}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}
td.l,th.l{text-align:left}
.wide{max-width:100%;overflow-x:auto}
.fail{background:#f8c8c8}.pass{background:#c8f0c8}.worse{background:#ffe08a}
.noclaim{color:#888}
.flip{image-rendering:pixelated;image-rendering:crisp-edges;cursor:pointer;border:1px solid #888;
max-width:100%}
img.plot{max-width:100%;height:auto}
figure{display:inline-block;margin:0 1em 1em 0;vertical-align:top}
figcaption{font-size:12px}
.bar{display:flex;align-items:center;gap:4px;font-size:11px;margin-top:2px}
.bar span.g{display:inline-block;width:160px;height:10px;border:1px solid #888}
"""

_JS = """
(function(){
  var names=['render','reference','error heatmap'], shown=0;
  function show(img,i){
    var s=img.getAttribute('data-srcs').split('|'); i=i%s.length;
    img.setAttribute('data-i',i); img.src=s[i];
    var c=document.getElementById(img.id+'-cap'); if(c){c.textContent=names[i];}
  }
  document.addEventListener('click',function(e){
    var t=e.target;
    if(t.classList&&t.classList.contains('flip')){show(t,parseInt(t.getAttribute('data-i')||'0')+1);}});
  document.addEventListener('keydown',function(e){
    if(e.key==='f'||e.key==='F'||e.key===' '){
      shown=(shown+1)%names.length;
      var all=document.querySelectorAll('img.flip');
      for(var k=0;k<all.length;k++){show(all[k],shown);} e.preventDefault();}});
  window.addEventListener('load',function(){
    var imgs=document.images, ok=0;
    for(var k=0;k<imgs.length;k++){if(imgs[k].complete&&imgs[k].naturalWidth>0){ok++;}}
    var rows=[], t=document.querySelectorAll('table.methods');
    for(var k=0;k<t.length;k++){rows.push(t[k].querySelectorAll('tbody tr').length);}
    document.body.setAttribute('data-images-loaded',ok);
    document.body.setAttribute('data-images',imgs.length);
    document.body.setAttribute('data-table-rows',JSON.stringify(rows));
    document.body.setAttribute('data-width',document.documentElement.scrollWidth);
  });
})();
"""


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"


def _fmt(v, spec=".4g"):
    """A number for a cell; anything else (a file renderlab did not write) escaped."""
    if v is None:
        return "n/a"
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return format(v, spec)
    return html.escape(str(v))


def _ms(seconds) -> str:
    return "n/a" if not isinstance(seconds, (int, float)) else f"{seconds * 1e3:.3g}"


def _magma_gradient() -> str:
    """The CSS gradient of matplotlib's magma, the error heatmap's colour map."""
    from matplotlib import colormaps

    cmap = colormaps["magma"]
    stops = []
    for k in range(9):
        r, g, b, _ = cmap(k / 8)
        stops.append(f"rgb({r * 255:.0f},{g * 255:.0f},{b * 255:.0f}) {k * 12.5:g}%")
    return "linear-gradient(to right," + ",".join(stops) + ")"


def _reference_png(ref_path, dest: Path) -> bool:
    from matplotlib.image import imsave

    import numpy as np

    from renderlab.color.srgb import linear_to_srgb
    from renderlab.reference.cache import load_reference

    try:
        ref = load_reference(ref_path)
    except Exception:  # noqa: BLE001 - the page shows the others
        return False
    imsave(dest, np.clip(np.asarray(linear_to_srgb(ref.rgb), np.float32), 0, 1), format="png")
    return True


def _images(row, img_dir: Path) -> list[str]:
    """Copy / make render, reference and error PNGs; their paths relative to the page."""
    stem = _slug(f"{row['scene']}-{row['point_id'] or 'scene'}")
    folder = Path(row["out"])
    made = []
    pairs = [(folder / "image.png", f"{stem}_render.png"),
             (None, f"{stem}_reference.png"),
             (folder / "compare" / "error.png", f"{stem}_error.png")]
    for src, name in pairs:
        dest = img_dir / name
        if src is None:
            ok = bool(row["reference"].get("path")) and _reference_png(row["reference"]["path"],
                                                                        dest)
        else:
            ok = src.is_file()
            if ok:
                shutil.copyfile(src, dest)
        if ok:
            made.append(f"img/{name}")
    return made


def _accuracy_row(row) -> str:
    worse = {r["what"] for r in row.get("regressions", [])}
    cells = [f'<td class="l">{html.escape(str(row["method"]))}</td>',
             f'<td class="l">{html.escape(str(row["point_id"] or ""))}</td>',
             f'<td class="l">{html.escape(str(row["status"]))}</td>']
    from renderlab.report.results import METRICS

    for k in METRICS:
        cls = ' class="worse"' if k in worse else ""
        cells.append(f"<td{cls}>{_fmt(row['metrics'].get(k), '.3g')}</td>")
    cells.append(f"<td>{_fmt(row['noise_rmse'], '.2g')}</td>")
    cells.append(f"<td>{_fmt(row['mismatch_fraction'], '.3g')}</td>")
    return "<tr>" + "".join(cells) + "</tr>"


def _time_row(row, stages) -> str:
    worse = {r["what"] for r in row.get("regressions", [])}
    sp = row.get("render_s") or {}
    cls = ' class="worse"' if "render" in worse else ""
    warm = (f"{_ms(sp.get('median_s'))} ({_ms(sp.get('min_s'))}-{_ms(sp.get('max_s'))}, "
            f"n={sp.get('n')})" if sp else "n/a (rendered once)")
    cells = [f'<td class="l">{html.escape(str(row["method"]))}</td>',
             f'<td class="l">{html.escape(str(row["point_id"] or ""))}</td>',
             f"<td{cls}>{warm}</td>", f"<td>{_ms(row.get('first_s'))}</td>"]
    for s in stages:
        cls = ' class="worse"' if f"{s}_ms" in worse else ""
        cells.append(f"<td{cls}>{_fmt(row['stages_ms'].get(s), '.3g')}</td>")
    cells.append(f'<td class="l">{html.escape("; ".join(row["skips"]))}</td>')
    return "<tr>" + "".join(cells) + "</tr>"


def _table(cls, head, body) -> str:
    return (f"<div class='wide'><table class='{cls}'><thead><tr>"
            + "".join(f"<th>{html.escape(h)}</th>" for h in head)
            + "</tr></thead><tbody>" + "".join(body) + "</tbody></table></div>")


def _sweep_html(sw) -> list[str]:
    from renderlab.report.sweeps import equal_error_text, equal_time_text

    parts = [f"<h2>sweep {html.escape(sw['scene'])}: time against error</h2>"]
    ref = sw.get("reference") or {}
    parts.append(f"<p>Each renderlab point: the median and min-max of warm renders (files "
                 f"not written). Every error, renderlab's and Mitsuba's, is against one "
                 f"reference of {_fmt(ref.get('spp'))} spp ({html.escape(str(ref.get('kind')))}"
                 f"; its own noise, RMSE {_fmt(ref.get('noise_rmse'), '.2g')}, is the floor "
                 f"below which no error can be read).</p>")
    if sw.get("plot"):
        parts.append(f"<img class='plot' src='{html.escape(sw['plot'])}' "
                     f"alt='time against error'>")
    if sw.get("note"):
        parts.append(f"<p class='fail'>{html.escape(sw['note'])}</p>")
    info = sw.get("mitsuba_info") or {}
    if sw.get("mitsuba"):
        parts.append(f"<p>Mitsuba 3, variant {html.escape(str(info.get('variant')))}, "
                     f"{_fmt(info.get('threads'))} threads: the scene loaded once, a warm-up "
                     f"render per sample count, then the render call alone repeated.</p>")
        body = []
        for c in sw["mitsuba"]:
            t = c["time"]
            body.append(f"<tr><td>{c['spp']}</td><td>{_ms(t['median_s'])} "
                        f"({_ms(t['min_s'])}-{_ms(t['max_s'])}, n={t['n']})</td>"
                        f"<td>{_ms(c.get('first_s'))}</td>"
                        + "".join(f"<td>{_fmt((c.get(m) or {}).get('median'), '.3g')}</td>"
                                  for m in ("rmse", "relmse", "flip")) + "</tr>")
        parts.append(_table("curve", ["spp", "render ms (min-max)", "first render ms", "RMSE",
                                      "relMSE", "FLIP"], body))
    body = []
    for row in sw.get("table", []):
        t = row["time"]
        when = f"{_ms(t['median_s'])} ({_ms(t['min_s'])}-{_ms(t['max_s'])})"
        lead = (f"<td class='l'>{html.escape(str(row['point_id']))}</td>"
                f"<td class='l'>{html.escape(str(row['method']))}</td><td>{when}</td>")
        if not row["claim"]:
            body.append(f"<tr class='noclaim'>{lead}<td class='l' colspan='4'>no claim: "
                        f"{html.escape(str(row['why']))}</td></tr>")
            continue
        for m in ("rmse", "relmse", "flip"):
            entry = row.get(m) or {}
            floor = " (below the reference's noise)" if entry.get("below_floor") else ""
            body.append(f"<tr>{lead}<td class='l'>{m}</td><td>{_fmt(entry.get('error'), '.3g')}"
                        f"{floor}</td><td class='l'>{html.escape(equal_error_text(entry))}</td>"
                        f"<td class='l'>{html.escape(equal_time_text(entry))}</td></tr>")
    if body:
        parts.append(_table("tradeoff", ["point", "method", "renderlab ms (min-max)",
                                         "metric", "renderlab error",
                                         "equal error: Mitsuba's time, renderlab's speed-up",
                                         "equal time: Mitsuba's error"], body))
    if sw.get("skipped"):
        parts.append("<ul>" + "".join(f"<li>not plotted: {html.escape(x)}</li>"
                                      for x in sw["skipped"]) + "</ul>")
    return parts


def write_page(results: dict, out) -> Path:
    """Write ``out/index.html`` (and ``out/img/``) for ``results`` (see build_report)."""
    from renderlab.io.atomic import write_text_atomic
    from renderlab.report.results import METRICS
    from renderlab.timing import in_pipeline_order

    out = Path(out)
    img_dir = out / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    rows = results["rows"]
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["file"], r["scene"]), []).append(r)
    gradient = _magma_gradient()
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             "<title>renderlab accuracy report</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>renderlab accuracy report</h1>",
             f"<p>{len(rows)} job(s) from {html.escape(', '.join(results['paths']))}; "
             f"generated {html.escape(results['generated'])}. Click an image to flip it "
             "render / reference / error heatmap; F or space flips them all together.</p>"]
    failed = results.get("gates_failed", [])
    parts.append(f"<p class='{'fail' if failed else 'pass'}'>expect gates: "
                 f"{len(failed)} failed</p>")
    if "baseline" in results:
        b = results["baseline"]
        parts.append(f"<p>Baseline {html.escape(b['path'])}: {len(b['regressions'])} "
                     f"regression(s) ({html.escape(b['noise'])}); marked "
                     "<span class='worse'>like this</span>.</p>")
    idx = 0
    for (file, scene), group in groups.items():
        parts.append(f"<h2>{html.escape(str(scene))}</h2><p>{html.escape(str(file))}</p><div>")
        for r in group:
            srcs = _images(r, img_dir)
            w = (r.get("image") or {}).get("width")
            w = w if isinstance(w, int) and w > 0 else 64
            zoom = max(1, 320 // w)
            if srcs:
                idx += 1
                vmax = r.get("heatmap_vmax")
                bar = (f"<div class='bar'>error 0<span class='g' style='background:"
                       f"{gradient}'></span>{_fmt(vmax, '.3g')} (mean |R, G, B| difference)"
                       f"</div>" if vmax is not None and len(srcs) == 3 else "")
                parts.append(
                    f"<figure><img id='flip{idx}' class='flip' src='{srcs[0]}' "
                    f"data-srcs='{'|'.join(srcs)}' width='{w * zoom}' "
                    f"alt='{html.escape(r['label'])}'><figcaption>"
                    f"{html.escape(str(r['method']))} {html.escape(str(r['point_id'] or ''))}"
                    f": <span id='flip{idx}-cap'>render</span> (x{zoom}){bar}</figcaption>"
                    f"</figure>")
        parts.append("</div>")
        parts.append(_table("methods", ["method", "point", "status", *METRICS, "ref. noise",
                                        "visibility mismatch"],
                            [_accuracy_row(r) for r in group]))
        stages = in_pipeline_order({s for r in group for s in r["stages_ms"]})
        parts.append(_table("times", ["method", "point", "render ms, warm median (min-max)",
                                      "first render ms", *[f"{s} ms" for s in stages],
                                      "plan skips"],
                            [_time_row(r, stages) for r in group]))
        gates = [(r, g) for r in group for g in r["gates"]]
        if gates:
            body = []
            for r, g in gates:
                cls = "pass" if g["passed"] else "fail"
                body.append(f"<tr class='{cls}'><td class='l'>{html.escape(str(r['method']))}"
                            f"</td><td class='l'>{html.escape(str(g['gate']))}</td>"
                            f"<td>{_fmt(g['bound'])}</td><td class='l'>"
                            f"{'pass' if g['passed'] else 'FAIL: ' + html.escape(str(g['message']))}"
                            "</td></tr>")
            parts.append(_table("gates", ["method", "gate", "bound", "result"], body))
        for r in group:
            if r.get("error"):
                parts.append(f"<p class='fail'>{html.escape(str(r['label']))}: "
                             f"{html.escape(str(r['error']))}</p>")
    for sw in results.get("sweeps", []):
        parts += _sweep_html(sw)
    parts.append(f"<script>{_JS}</script></body></html>")
    page = out / "index.html"
    write_text_atomic(page, "\n".join(parts) + "\n")
    return page
