// renderlab lab: the time-against-error plots, drawn from /api/history's "plot".
// One figure per scene (scenes are never mixed in one plot), the viewed scene's first.
// Log-log: x the render time in ms (the warm median of renderlab.timing's repeated renders,
// its bar their min to max; the cold first render is never plotted), y the RMSE against
// the reference. One colour and marker per method (visibility + shading), the same in
// every scene's plot; each point has a <title> and a row in the table below its plot.
"use strict";

const SVGNS = "http://www.w3.org/2000/svg";
const COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"];
const MARKERS = ["circle", "square", "triangle", "diamond", "triangle-down", "cross"];
const PLOT_W = 560, PLOT_H = 330, L = 66, B = 44, T = 12, R = 14;

function node(tag, attrs = {}, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  e.append(...kids);
  return e;
}

function svgEl(tag, attrs = {}, text) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function ms(v) { return v === null || v === undefined ? "n/a" : (v * 1e3 < 10 ? (v * 1e3).toFixed(3) : (v * 1e3).toFixed(1)); }

function num(v) {
  if (typeof v !== "number") return "n/a";
  return Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(3) : v.toPrecision(4);
}

function marker(shape, cx, cy, r, colour) {
  const f = { fill: colour, stroke: "#222", "stroke-width": 0.8, class: "marker", "data-marker": shape };
  const poly = (pts) => svgEl("polygon", { ...f, points: pts.map(([a, b]) => `${(cx + a * r).toFixed(2)},${(cy + b * r).toFixed(2)}`).join(" ") });
  if (shape === "circle") return svgEl("circle", { ...f, cx, cy, r });
  if (shape === "square") return svgEl("rect", { ...f, x: cx - r * 0.9, y: cy - r * 0.9, width: r * 1.8, height: r * 1.8 });
  // each shape centred on its bounding box, so the box's centre is the point
  if (shape === "triangle") return poly([[0, -1.05], [1.2, 1.05], [-1.2, 1.05]]);
  if (shape === "triangle-down") return poly([[0, 1.05], [1.2, -1.05], [-1.2, -1.05]]);
  if (shape === "diamond") return poly([[0, -1.3], [1.1, 0], [0, 1.3], [-1.1, 0]]);
  const t = 0.35;   // a plus sign
  return poly([[-t, -1.1], [t, -1.1], [t, -t], [1.1, -t], [1.1, t], [t, t], [t, 1.1], [-t, 1.1], [-t, t], [-1.1, t], [-1.1, -t], [-t, -t]]);
}

function swatch(style) {
  const sv = svgEl("svg", { width: 14, height: 14, class: "swatch-marker" });
  sv.append(marker(style.marker, 7, 7, 5, style.colour));
  return sv;
}

// Ticks of a log axis on [lo, hi]: the decades, with 2 and 5 when fewer than two decades
// show, every digit when that still gives fewer than three; the domain is widened to the
// nearest ticks outside when fewer than two fall inside, so an axis always has two.
function logDomain(lo, hi) {
  if (!(lo > 0)) lo = hi > 0 ? hi / 10 : 1;
  if (!(hi > 0)) hi = lo * 10;
  lo /= 1.25; hi *= 1.25;
  if (hi / lo < 4) { const m = Math.sqrt(lo * hi); lo = m / 2; hi = m * 2; }
  const make = (steps) => {
    const out = [];
    for (let d = Math.floor(Math.log10(lo)) - 1; d <= Math.ceil(Math.log10(hi)) + 1; d++)
      for (const k of steps) out.push(+(k * 10 ** d).toPrecision(12));
    return out;
  };
  const within = (ts) => ts.filter((t) => t >= lo * 0.9999 && t <= hi * 1.0001);
  let ticks = make(Math.log10(hi / lo) < 2.2 ? [1, 2, 5] : [1]);
  if (within(ticks).length < 3) ticks = make([1, 2, 3, 4, 5, 6, 7, 8, 9]);
  let inside = within(ticks);
  if (inside.length < 2) {
    lo = Math.max(...ticks.filter((t) => t <= lo)); hi = Math.min(...ticks.filter((t) => t >= hi));
    inside = within(ticks);
  }
  return { lo, hi, ticks: inside, major: (t) => Math.abs(Math.log10(t) - Math.round(Math.log10(t))) < 1e-9 };
}

function tickText(v) {
  if (v >= 1e4 || v < 1e-3) return v.toExponential(0).replace("e+", "e");
  return String(+v.toPrecision(3));
}

// A method's colour and marker, by its first render in the session (any scene), so a
// method looks the same in every scene's plot.
function methodStyles(plot) {
  const all = plot.scenes.flatMap((g) => g.methods.flatMap((m) => m.points.map((p) => [p.job, m.method])));
  all.sort((a, b) => a[0] - b[0]);
  const styles = new Map();
  for (const [, name] of all) if (!styles.has(name)) {
    const k = styles.size;
    styles.set(name, { colour: COLOURS[k % COLOURS.length], marker: MARKERS[k % MARKERS.length] });
  }
  return styles;
}

function pointTitle(p) {
  const choices = p.choices.length ? ` (${p.choices.join(", ")})` : "";
  return `job ${p.job}: ${p.method}${choices}: ${ms(p.seconds)} ms median of ${p.n} warm renders ` +
    `(min ${ms(p.min_seconds)}, max ${ms(p.max_seconds)}; first render, cold, not plotted: ${ms(p.timing.first_s)}), ` +
    `RMSE ${p.rmse === null ? "n/a (no reference)" : num(p.rmse)}`;
}

function hoverLinks(fig, target, job) {
  const on = (v) => () => { for (const e of fig.querySelectorAll(`[data-job="${job}"]`)) e.classList.toggle("hot", v); };
  target.addEventListener("mouseenter", on(true));
  target.addEventListener("mouseleave", on(false));
}

function drawAxes(svg, xd, yd, plot) {
  const lx = (v) => L + (PLOT_W - L - R) * Math.log(v / xd.lo) / Math.log(xd.hi / xd.lo);
  const ly = (v) => PLOT_H - B - (PLOT_H - B - T) * Math.log(v / yd.lo) / Math.log(yd.hi / yd.lo);
  svg.append(svgEl("rect", { x: L, y: T, width: PLOT_W - L - R, height: PLOT_H - B - T, fill: "#fff", stroke: "#333" }));
  for (const t of xd.ticks) {
    const X = lx(t).toFixed(1);
    svg.append(svgEl("line", { x1: X, x2: X, y1: T, y2: PLOT_H - B, class: "grid grid-x" + (xd.major(t) ? " major" : ""), "data-value": t }));
    svg.append(svgEl("text", { x: X, y: PLOT_H - B + 14, "text-anchor": "middle", class: "tick tick-x", "data-value": t }, tickText(t)));
  }
  for (const t of yd.ticks) {
    const Y = ly(t).toFixed(1);
    svg.append(svgEl("line", { x1: L, x2: PLOT_W - R, y1: Y, y2: Y, class: "grid grid-y" + (yd.major(t) ? " major" : ""), "data-value": t }));
    svg.append(svgEl("text", { x: L - 5, y: +Y + 3.5, "text-anchor": "end", class: "tick tick-y", "data-value": t }, tickText(t)));
  }
  svg.append(svgEl("text", { x: (L + PLOT_W - R) / 2, y: PLOT_H - 8, "text-anchor": "middle", class: "axis-label x-label" },
    plot.x + ", log scale"));
  const yc = (T + PLOT_H - B) / 2;
  svg.append(svgEl("text", { x: 14, y: yc, transform: `rotate(-90 14 ${yc})`, "text-anchor": "middle", class: "axis-label y-label" },
    plot.y + ", log scale"));
  return { lx, ly, yc };
}

// One scene's figure: the svg plot and its legend, a note, and the table of its renders.
function scenePlot(plot, group, styles, current) {
  const points = group.methods.flatMap((m) => m.points).sort((a, b) => a.job - b.job);
  const shown = points.filter((p) => typeof p.rmse === "number" && p.rmse > 0 && p.seconds > 0);
  const svg = svgEl("svg", { width: PLOT_W, height: PLOT_H, class: "plot-svg", role: "img", "data-scene": group.scene,
    "data-points": shown.length, "data-xscale": "log", "data-yscale": "log",
    "aria-label": `${group.scene}: render time against RMSE, log-log` });
  const xd = shown.length ? logDomain(Math.min(...shown.map((p) => p.min_seconds * 1e3)), Math.max(...shown.map((p) => p.max_seconds * 1e3))) : logDomain(1, 100);
  const yd = shown.length ? logDomain(Math.min(...shown.map((p) => p.rmse)), Math.max(...shown.map((p) => p.rmse))) : logDomain(1e-3, 1e-1);
  const { lx, ly, yc } = drawAxes(svg, xd, yd, plot);
  if (!shown.length) {
    svg.append(svgEl("text", { x: (L + PLOT_W - R) / 2, y: yc, "text-anchor": "middle", class: "empty" },
      "no point yet: its renders have no reference (press render reference)"));
  }
  const fig = node("figure", { class: "plot" + (current ? " current" : ""), "data-scene": group.scene });
  const last = points[points.length - 1].job;
  for (const p of shown) {
    const st = styles.get(p.method);
    const g = svgEl("g", { class: "point" + (p.job === last ? " latest" : ""), "data-job": p.job, "data-method": p.method });
    const Y = ly(p.rmse);
    g.append(svgEl("line", { x1: lx(p.min_seconds * 1e3), x2: lx(p.max_seconds * 1e3), y1: Y, y2: Y, stroke: st.colour, "stroke-width": 1.5, class: "range" }));
    g.append(marker(st.marker, lx(p.seconds * 1e3), Y, p.job === last ? 6.5 : 5, st.colour));
    g.append(svgEl("title", {}, pointTitle(p)));
    hoverLinks(fig, g, p.job);
    svg.append(g);
  }
  const legend = node("ul", { class: "legend", "aria-label": "methods" }, ...[...styles.keys()]
    .map((n) => group.methods.find((m) => m.method === n)).filter(Boolean).map((m) => {
      const k = m.points.filter((p) => typeof p.rmse === "number" && p.rmse > 0).length;
      return node("li", { "data-method": m.method, title: `visibility ${m.visibility}, shading ${m.shading.join("/")}` },
        swatch(styles.get(m.method)), node("span", { class: "legend-name", text: m.method }),
        node("span", { class: "legend-count", text: ` (${k} of ${m.points.length} plotted)` }));
    }));
  const rows = points.map((p) => {
    const tr = node("tr", { "data-job": p.job, "data-method": p.method, title: pointTitle(p) },
      node("td", { class: "num", text: String(p.job) }),
      node("td", {}, swatch(styles.get(p.method)), node("span", { text: " " + p.method })),
      node("td", { text: p.choices.length ? p.choices.join(", ") : "(as the scene file)" }),
      node("td", { class: "num", text: `${ms(p.seconds)} (${ms(p.min_seconds)}\u2013${ms(p.max_seconds)})` }),
      node("td", { class: "num", text: ms(p.timing.first_s) }),
      node("td", { class: "num", text: p.rmse === null ? "no reference" : num(p.rmse) }));
    hoverLinks(fig, tr, p.job);
    return tr;
  });
  const without = points.length - shown.length;
  fig.append(node("figcaption", { class: "plot-title", text: group.scene + (current ? " (the scene shown above)" : "") }),
    node("div", { class: "plot-box" }, svg, legend),
    node("div", { class: "plot-note", text: `${shown.length} point(s)` + (without ? `; ${without} render(s) without a reference are not plotted (listed below)` : "") }),
    node("table", { class: "points" },
      node("thead", {}, node("tr", {}, ...["job", "method", "choices (besides the method)", "time (ms): warm median (min\u2013max)",
        "first render (ms, cold, not plotted)", "RMSE"].map((h) => node("th", { text: h })))),
      node("tbody", {}, ...rows)));
  return fig;
}

// Every scene's plot into #plots, the viewed scene's first.
function drawPlots(plot, sceneId) {
  const styles = methodStyles(plot);
  const groups = [...plot.scenes].sort((a, b) => (b.scene === sceneId) - (a.scene === sceneId));
  document.getElementById("plot-what").textContent = plot.what;
  document.getElementById("plots").replaceChildren(...(groups.length
    ? groups.map((g) => scenePlot(plot, g, styles, g.scene === sceneId))
    : [node("p", { class: "empty", text: "no render yet" })]));
}
