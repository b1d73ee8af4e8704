// renderlab lab: the page's logic. Plain JS, no library, nothing fetched from elsewhere.
// The form is built from /api/form (the schema's and the registries' controls); each change
// posts the changed values as overrides to /api/render and polls /api/job/N. The plots are
// plot.js's (drawPlots, ms), loaded before this file. Every handler is attached here: the
// page's Content-Security-Policy blocks inline ones.
"use strict";

const $ = (id) => document.getElementById(id);
const lab = { scene: null, controls: [], initial: {}, job: 0, revision: -1, timer: null, poll: null, plot: null, formId: 0, loading: false };

function el(tag, attrs = {}, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v;
    else if (v !== null && v !== undefined) e.setAttribute(k, v);
  }
  for (const k of kids) e.append(k);
  return e;
}

function setState(text, cls = "") { const s = $("state"); s.textContent = text; s.className = "state " + cls; }

async function getJSON(url, opts) {
  const r = await fetch(url, opts);
  let body = null;
  try { body = await r.json(); } catch (e) { body = { error: r.statusText }; }
  return { status: r.status, body };
}

// ------------------------------------------------------------------ the form
function splitVec(text) {
  const t = (text || "").trim().replace(/^\[/, "").replace(/\]$/, "");
  const parts = t === "" ? ["", "", ""] : t.split(",").map((s) => s.trim());
  while (parts.length < 3) parts.push("");
  return parts.slice(0, 3);
}

function swatchColour(parts) {
  const c = parts.map((p) => Math.max(0, Math.min(1, parseFloat(p) || 0)) ** (1 / 2.2) * 255);
  return `rgb(${c.map(Math.round).join(",")})`;
}

function controlValue(c) {
  const box = document.querySelector(`.control[data-path="${CSS.escape(c.path)}"]`);
  if (!box) return c.value;
  if (c.kind === "bool") return box.querySelector("input").checked ? "true" : "false";
  if (c.kind === "choice") return box.querySelector("select").value;
  if (c.kind === "vec3" || c.kind === "color") {
    const v = [...box.querySelectorAll("input")].map((i) => i.value.trim());
    return v.every((x) => x === "") ? "" : `[${v.join(", ")}]`;
  }
  return box.querySelector("input").value.trim();
}

function buildControl(c) {
  const box = el("div", { class: "control", "data-path": c.path, "data-kind": c.kind });
  if (c.method) box.dataset.method = c.method;
  const id = "c-" + c.path.replace(/[^A-Za-z0-9_-]/g, "_");
  box.append(el("label", { for: id, text: c.label, title: c.description || c.path }));
  if (c.kind === "choice") {
    const sel = el("select", { id, name: c.path });
    for (const ch of c.choices) {
      const o = el("option", { value: ch.value, title: ch.summary, text: ch.value === "" ? "(unset)" : ch.value });
      if (ch.value === c.value) o.selected = true;
      sel.append(o);
    }
    box.append(sel);
    const sum = el("span", { class: "summary" });
    const showSummary = () => { const ch = c.choices.find((x) => x.value === sel.value); sum.textContent = ch ? ch.summary : ""; };
    sel.addEventListener("change", showSummary); showSummary();
    box.append(sum);
  } else if (c.kind === "bool") {
    const cb = el("input", { id, type: "checkbox", name: c.path });
    cb.checked = c.value === "true";
    box.append(cb);
  } else if (c.kind === "vec3" || c.kind === "color") {
    const parts = splitVec(c.value);
    parts.forEach((p, k) => box.append(el("input", { type: "text", id: k ? null : id, name: `${c.path}[${k}]`, value: p, inputmode: "decimal", size: 5 })));
    if (c.kind === "color") {
      const sw = el("span", { class: "swatch" });
      const paint = () => { sw.style.background = swatchColour(splitVec(controlValue(c))); };
      box.addEventListener("input", paint); paint();
      box.append(sw);
    }
  } else {
    box.append(el("input", { id, type: "text", name: c.path, value: c.value, inputmode: c.kind === "int" ? "numeric" : "decimal" }));
  }
  if (c.limits) box.append(el("span", { class: "hint", text: c.limits }));
  box.append(el("div", { class: "error", "data-for": c.path }));
  return box;
}

function showMethodOptions() {
  const chosen = new Set(lab.controls.filter((c) => c.path === "render.visibility" || c.path === "render.shading").map(controlValue));
  for (const fs of document.querySelectorAll("fieldset[data-method]")) fs.hidden = !chosen.has(fs.dataset.method);
}

function buildForm(form) {
  lab.formId += 1;
  lab.controls = form.controls;
  lab.initial = Object.fromEntries(form.controls.map((c) => [c.path, c.value]));
  const f = $("form");
  f.replaceChildren();
  const groups = new Map();
  for (const c of form.controls) {
    if (!groups.has(c.group)) {
      const fs = el("fieldset", { "data-group": c.group }, el("legend", { text: c.group }));
      if (c.method) fs.dataset.method = c.method;
      groups.set(c.group, fs);
      f.append(fs);
    }
    groups.get(c.group).append(buildControl(c));
  }
  $("notes").replaceChildren(...(form.notes || []).map((n) => el("div", { text: n })));
  showMethodOptions();
}

function changedValues() {
  const out = {};
  for (const c of lab.controls) {
    const v = controlValue(c);
    if (v !== lab.initial[c.path]) out[c.path] = v;
  }
  return out;
}

function clearErrors() {
  $("errors").replaceChildren();
  for (const e of document.querySelectorAll(".control .error")) e.textContent = "";
  for (const e of document.querySelectorAll(".control.invalid")) e.classList.remove("invalid");
}

function showErrors(errors) {
  clearErrors();
  for (const err of errors) {
    const line = "renderlab: error: " + err.line;
    const slot = err.control && document.querySelector(`.error[data-for="${CSS.escape(err.control)}"]`);
    if (slot) {
      slot.textContent = (slot.textContent ? slot.textContent + "\n" : "") + line;
      slot.parentElement.classList.add("invalid");
    } else {
      $("errors").append(el("div", { text: line }));
    }
  }
}

// ------------------------------------------------------------------ requests
async function loadScene(sceneId) {
  clearTimeout(lab.timer);
  lab.loading = true;
  lab.scene = sceneId;
  clearErrors();
  const { status, body } = await getJSON("/api/form?scene=" + encodeURIComponent(sceneId));
  lab.loading = false;
  if (status !== 200) {
    $("form").replaceChildren();
    lab.formId += 1;
    lab.controls = [];
    if (body.errors) showErrors(body.errors); else showErrors([{ line: body.error, control: null }]);
    setState("scene invalid", "invalid");
    return;
  }
  buildForm(body);
  if (lab.plot) drawPlots(lab.plot, sceneId);
  requestRender("render");
}

// A change renders after a short pause, unless the form it came from has been replaced
// meanwhile: a field edited before switching scenes fires its change on blur, and its
// values are not the new scene's.
function scheduleRender() {
  clearTimeout(lab.timer);
  const form = lab.formId;
  lab.timer = setTimeout(() => { if (form === lab.formId && !lab.loading) requestRender("render"); }, 250);
}

async function requestRender(kind) {
  clearTimeout(lab.timer);
  showMethodOptions();
  const { status, body } = await getJSON("/api/" + (kind === "reference" ? "reference" : "render"), {
    method: "POST", headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ scene: lab.scene, values: changedValues() }),
  });
  if (status === 422) { showErrors(body.errors || []); setState("invalid value: nothing rendered", "invalid"); return; }
  if (status !== 202) { showErrors([{ line: body.error || `HTTP ${status}`, control: null }]); setState("refused", "failed"); return; }
  clearErrors();
  lab.job = body.job;
  lab.revision = -1;
  setState(`job ${body.job}: queued`);
  clearInterval(lab.poll);
  lab.poll = setInterval(() => pollJob(body.job), 150);
}

async function pollJob(jobId) {
  if (jobId !== lab.job) return;
  const { status, body } = await getJSON("/api/job/" + jobId);
  if (jobId !== lab.job || status !== 200) return;
  const secs = body.seconds.toFixed(1);
  setState(`job ${jobId}: ${body.status}${body.stage && body.status === "running" ? " (" + body.stage + ")" : ""} ${secs} s`, body.status);
  if (body.result && body.revision !== lab.revision) {
    lab.revision = body.revision;
    showResult(jobId, body.result);
  }
  if (["done", "failed", "superseded"].includes(body.status)) {
    clearInterval(lab.poll);
    if (body.status === "failed") showErrors((body.error || []).map((l) => ({ line: l, control: null })));
    drawHistory();
  }
}

// ------------------------------------------------------------------ results
function showImage(img, url, jobId, extra = {}) {
  img.hidden = false;
  img.dataset.complete = "0";
  img.onload = () => { img.dataset.job = String(jobId); Object.assign(img.dataset, extra); img.dataset.complete = "1"; };
  img.src = url + "?job=" + jobId;
}

function fmt(v) {
  if (v === null || v === undefined) return "n/a";
  if (typeof v !== "number") return String(v);
  return Math.abs(v) >= 1e4 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(3) : v.toPrecision(4);
}

function showResult(jobId, r) {
  if (r.image) {
    showImage($("render-img"), r.image, jobId, { visibility: r.plan.visibility_run, shading: r.plan.shading.join("/") });
    const t = r.timing && r.timing.render;
    $("render-cap").textContent = `render: ${r.plan.visibility_run} + ${r.plan.shading.join("/")}, ${r.width}x${r.height}, ${r.plan.samples} sample(s), ` +
      `${ms(r.seconds)} ms (median of ${t ? t.n : "?"} warm renders, ${t ? ms(t.min_s) + "\u2013" + ms(t.max_s) : ""}); first render (cold): ${ms(r.first_seconds)} ms`;
  }
  if (r.reference) {
    if (r.reference.status === "cached") {
      showImage($("reference-img"), r.reference.image, jobId);
      $("reference-cap").textContent = `reference: ${r.reference.kind}, ${r.reference.spp} spp`;
      showImage($("error-img"), r.error_map, jobId);
      $("error-cap").textContent = `error heatmap: mean |render - reference|, 0 to ${fmt(r.heatmap_vmax)}`;
    } else {
      $("reference-img").hidden = true; $("error-img").hidden = true;
      $("reference-cap").textContent = "reference: " + r.reference.message;
      $("error-cap").textContent = "error heatmap: needs the reference";
    }
  }
  if (r.metrics !== undefined) {
    const rows = (r.metrics || [["no reference: press render reference", null]]).map(([k, v]) =>
      el("tr", {}, el("td", { text: k }), el("td", { class: "num", text: v === null && !r.metrics ? "" : fmt(v) })));
    const n = r.timing && r.timing.render ? r.timing.render.n : "?";
    rows.unshift(el("tr", {}, el("td", { text: `render time (ms), median of ${n} warm renders` }), el("td", { class: "num", text: ms(r.seconds) })),
      el("tr", {}, el("td", { text: "first render (cold: kernels, geometry; not plotted) (ms)" }), el("td", { class: "num", text: ms(r.first_seconds) })));
    $("metrics").replaceChildren(el("tbody", {}, ...rows));
  }
  if (r.plan) $("explain-method").textContent = `(${r.plan.visibility_run} + ${r.plan.shading.join("/")})`;
  const fig = $("figures");
  if (!r.explain) { fig.textContent = "figures: being drawn from this run"; }
  else if (r.explain.status === "done") {
    const items = Object.entries(r.explain.figures);
    fig.replaceChildren(...(items.length ? items.map(([name, url]) =>
      el("figure", {}, el("img", { src: url + "?job=" + jobId, alt: name }), el("figcaption", { text: name }))) : [el("div", { text: "no figures for this method" })]));
    if (r.explain.note) fig.prepend(el("div", { text: r.explain.note }));
  } else {
    fig.textContent = r.explain.status === "not available" ? "figures not available" : "figures: " + r.explain.message;
  }
}

async function drawHistory() {
  const { status, body } = await getJSON("/api/history");
  if (status !== 200 || !body.plot) return;
  lab.plot = body.plot;
  drawPlots(lab.plot, lab.scene);
}

// ------------------------------------------------------------------ start
async function start() {
  const { body } = await getJSON("/api/scenes");
  const sel = $("scene");
  for (const id of body.scenes) sel.append(el("option", { value: id, text: id }));
  const wanted = new URLSearchParams(location.search).get("scene");
  if (wanted && body.scenes.includes(wanted)) sel.value = wanted;
  sel.addEventListener("change", () => loadScene(sel.value));
  $("form").addEventListener("change", scheduleRender);
  // Enter in a field submits the form, which the CSP's form-action 'none' refuses (a
  // console error); the change event has already asked for the render.
  $("form").addEventListener("submit", (e) => e.preventDefault());
  $("render-btn").addEventListener("click", () => requestRender("render"));
  $("reference-btn").addEventListener("click", () => requestRender("reference"));
  $("reset-btn").addEventListener("click", () => loadScene(lab.scene));
  drawHistory();
  if (sel.value) loadScene(sel.value); else setState("no scenes");
}

start();
