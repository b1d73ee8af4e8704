"""The accuracy report's ``index.html``: self-contained (styles and script inline, images
in ``img/`` beside it, no network request).

Per scene: a flip view (click the image, or press F / space, to cycle render ->
reference -> error heatmap in place; zoomed with nearest-neighbour scaling) per point,
and a table with one row per method: the metrics ``renderlab compare`` prints, the error
percentiles, time per stage, the plan's skips, and the ``expect:`` gates as pass/fail.
Sweeps get their time-against-error plot. On load, a small script writes into
``<body>`` ``data-images-loaded`` (images with naturalWidth > 0), ``data-images`` and
``data-table-rows`` (JSON: rows per table), for headless checks.
"""

from __future__ import annotations

import html
import json
import re
import shutil
from pathlib import Path

__all__ = ["write_page"]

_CSS = """
body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:12px}
td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}
td.l,th.l{text-align:left}
.fail{background:#f8c8c8}.pass{background:#c8f0c8}.worse{background:#ffe08a}
.flip{image-rendering:pixelated;image-rendering:crisp-edges;cursor:pointer;border:1px solid #888}
figure{display:inline-block;margin:0 1em 1em 0;vertical-align:top}
figcaption{font-size:12px}
"""

_JS = """
(function(){
  var names=['render','reference','error'];
  function flip(img){
    var s=img.getAttribute('data-srcs').split('|');
    var i=(parseInt(img.getAttribute('data-i')||'0')+1)%s.length;
    img.setAttribute('data-i',i); img.src=s[i];
    var c=document.getElementById(img.id+'-cap'); if(c){c.textContent=names[i];}
  }
  document.addEventListener('click',function(e){
    if(e.target.classList&&e.target.classList.contains('flip')){flip(e.target);}});
  document.addEventListener('keydown',function(e){
    if(e.key==='f'||e.key==='F'||e.key===' '){
      var all=document.querySelectorAll('img.flip');
      for(var k=0;k<all.length;k++){flip(all[k]);} e.preventDefault();}});
  window.addEventListener('load',function(){
    var imgs=document.images, ok=0;
    for(var k=0;k<imgs.length;k++){if(imgs[k].complete&&imgs[k].naturalWidth>0){ok++;}}
    var rows=[], t=document.querySelectorAll('table.methods');
    for(var k=0;k<t.length;k++){rows.push(t[k].querySelectorAll('tbody tr').length);}
    document.body.setAttribute('data-images-loaded',ok);
    document.body.setAttribute('data-images',imgs.length);
    document.body.setAttribute('data-table-rows',JSON.stringify(rows));
  });
})();
"""


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "x"


def _fmt(v, spec=".4g"):
    if v is None:
        return "n/a"
    if isinstance(v, (int, float)):
        return format(v, spec)
    return str(v)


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


def _row_html(row, stages, regress) -> str:
    worse = {r["what"] for r in row.get("regressions", [])}
    cells = [f'<td class="l">{html.escape(str(row["method"]))}</td>',
             f'<td class="l">{html.escape(row["status"])}</td>']
    for k in regress["metrics"]:
        cls = ' class="worse"' if k in worse else ""
        cells.append(f"<td{cls}>{_fmt(row['metrics'].get(k))}</td>")
    cells.append(f"<td>{_fmt(row['noise_rmse'])}</td>")
    cells.append(f"<td>{_fmt(row['mismatch_fraction'])}</td>")
    cls = ' class="worse"' if "total_s" in worse else ""
    cells.append(f"<td{cls}>{_fmt(row['total_s'], '.3f')}</td>")
    for s in stages:
        cls = ' class="worse"' if f"time_{s}" in worse else ""
        cells.append(f"<td{cls}>{_fmt(row['times'].get(s), '.3f')}</td>")
    cells.append(f'<td class="l">{html.escape("; ".join(row["skips"]))}</td>')
    return "<tr>" + "".join(cells) + "</tr>"


def write_page(results: dict, out) -> Path:
    """Write ``out/index.html`` (and ``out/img/``) for ``results`` (see build_report)."""
    from renderlab.io.atomic import write_text_atomic
    from renderlab.report.results import METRICS

    out = Path(out)
    img_dir = out / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    rows = results["rows"]
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["file"], r["scene"]), []).append(r)
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             "<title>renderlab accuracy report</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>renderlab accuracy report</h1>",
             f"<p>{len(rows)} job(s) from {html.escape(', '.join(results['paths']))}; "
             f"generated {html.escape(results['generated'])}. Click an image, or press F or "
             "space, to flip render / reference / error heatmap.</p>"]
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
        parts.append(f"<h2>{html.escape(scene)}</h2><p>{html.escape(file)}</p><div>")
        for r in group:
            srcs = _images(r, img_dir)
            w = (r.get("image") or {}).get("width") or 64
            zoom = max(1, 320 // max(int(w), 1))
            if srcs:
                idx += 1
                parts.append(
                    f"<figure><img id='flip{idx}' class='flip' src='{srcs[0]}' "
                    f"data-srcs='{'|'.join(srcs)}' width='{int(w) * zoom}' "
                    f"alt='{html.escape(r['label'])}'><figcaption>"
                    f"{html.escape(str(r['method']))}: <span id='flip{idx}-cap'>render"
                    f"</span> (x{zoom})</figcaption></figure>")
        parts.append("</div>")
        stages = sorted({s for r in group for s in r["times"]})
        head = (["method", "status", *METRICS, "ref. noise", "visibility mismatch",
                 "total s", *[f"{s} s" for s in stages], "plan skips"])
        parts.append("<table class='methods'><thead><tr>"
                     + "".join(f"<th>{html.escape(h)}</th>" for h in head)
                     + "</tr></thead><tbody>")
        parts += [_row_html(r, stages, {"metrics": METRICS}) for r in group]
        parts.append("</tbody></table>")
        gates = [(r, g) for r in group for g in r["gates"]]
        if gates:
            parts.append("<table class='gates'><thead><tr><th>method</th><th>gate</th>"
                         "<th>bound</th><th>result</th></tr></thead><tbody>")
            for r, g in gates:
                cls = "pass" if g["passed"] else "fail"
                parts.append(f"<tr class='{cls}'><td class='l'>{html.escape(str(r['method']))}"
                             f"</td><td class='l'>{html.escape(g['gate'])}</td>"
                             f"<td>{_fmt(g['bound'])}</td><td class='l'>"
                             f"{'pass' if g['passed'] else 'FAIL: ' + html.escape(g['message'])}"
                             "</td></tr>")
            parts.append("</tbody></table>")
        for r in group:
            if r.get("error"):
                parts.append(f"<p class='fail'>{html.escape(r['label'])}: "
                             f"{html.escape(r['error'])}</p>")
    for sw in results.get("sweeps", []):
        parts.append(f"<h2>sweep {html.escape(sw['scene'])}: time against error</h2>")
        if sw.get("plot"):
            parts.append(f"<img class='plot' src='{sw['plot']}' alt='time against error'>")
        if sw.get("crossings"):
            parts.append("<ul>" + "".join(f"<li>{html.escape(c)}</li>"
                                          for c in sw["crossings"]) + "</ul>")
    parts.append(f"<script>{_JS}</script></body></html>")
    page = out / "index.html"
    write_text_atomic(page, "\n".join(parts) + "\n")
    # Keep the machine-readable copy next to the page minimal: the gathered results.
    json.dumps(results, default=str)
    return page
