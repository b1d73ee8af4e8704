"""The report's time-against-error figure (renderlab.report.figures.draw_time_error).

The truths come from the drawn Figure itself, measured with its own renderer after the PNG
is saved (the layout is fixed by then, so the boxes are where the PNG shows them): every
visible text's window extent, the legend's entries and handles, the axes' scales, limits
and lines, and the PNG read back with matplotlib.image.imread.
"""

import math
import os

import pytest

matplotlib = pytest.importorskip("matplotlib")

from matplotlib.image import imread  # noqa: E402
from matplotlib.text import Annotation, Text  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from renderlab.report.figures import ERROR_LABELS, draw_time_error  # noqa: E402

W, H = 880, 560          # the figure's size in pixels (8.8 x 5.6 in at 100 dpi)
VIS = ["zbuffer", "scanline", "depth_sort", "area_subdivision", "abuffer"]
Y_LABEL = "RMSE (linear RGB) against the 4096-spp reference"   # what sweeps.py passes
LONG_TITLE = ("visibility-methods: time against error of every visible-surface method on a "
              "concave ring around an interpenetrating box and ball over a floor, 320x240, "
              "Phong shading, warm medians of nine renders each, files not written")
WIDE_TITLE = ("WAREHOUSE-MEZZANINE-WALLS: MAXIMUM-WEIGHT MULTI-WALL MOMENTUM WITH WIDE "
              "MARGINS, WWW MMM QQQ WWW MMM QQQ WWW MMM QQQ WWW MMM QQQ: TIME AGAINST ERROR")


# ------------------------------------------------------------------------------- inputs

def _pt(method, t_ms, err, label="", *, pareto=False, claim=True, spread=0.08):
    t = t_ms / 1e3
    return {"method": method, "label": label, "time": (t, t * (1 - spread), t * (1 + spread)),
            "error": err, "pareto": pareto, "claim": claim}


def _curve(spps=(1, 4, 16, 64, 256), t1_ms=6.0, e1=0.08):
    """Mitsuba-like: time grows with spp, error falls as 1/sqrt(spp)."""
    out = []
    for spp in spps:
        t = (t1_ms + 0.9 * t1_ms * (spp - 1) / 4) / 1e3
        e = e1 / math.sqrt(spp)
        out.append({"spp": spp, "time": (t, 0.95 * t, 1.07 * t),
                    "error": (e, 0.93 * e, 1.08 * e)})
    return out


def _agree():
    """A visibility sweep where every method agrees: five points at one (time, error),
    each labelled; backface_only fails its visibility check (faster, wrong)."""
    pts = [_pt(m, 12.0, 0.0123, f"{m},res=320x240", pareto=(i == 0))
           for i, m in enumerate(VIS)]
    pts.append(_pt("backface_only", 7.5, 0.21, "res=320x240", claim=False))
    return dict(title="visibility-methods: time against error", points=pts,
                curve=_curve(), floor=0.0021, error_label=Y_LABEL)


def _agree_unlabelled():
    """The same as sweeps.py gives it: a visibility sweep's points carry no label."""
    pts = [_pt(m, 12.0, 0.0123, "") for m in VIS]
    return dict(title="visibility-methods: time against error", points=pts,
                curve=_curve(), floor=0.0021, error_label=Y_LABEL)


def _samples():
    """Two methods at samples 1/4/16 with close times (the A-buffer runs the depth buffer
    at 1 sample, so those two coincide)."""
    pts = []
    for m, scale in (("zbuffer", 1.0), ("abuffer", 1.04)):
        for s, t, e in ((1, 8.0, 0.05), (4, 9.0, 0.026), (16, 10.5, 0.013)):
            pts.append(_pt(m, t * (1.0 if s == 1 else scale), e / (1.0 if s == 1 else scale),
                           f"samples={s}", pareto=(s != 1 and m == "abuffer")))
    return dict(title="samples: time against error", points=pts,
                curve=_curve(spps=(1, 2, 4, 8, 16, 32), t1_ms=7.0, e1=0.06), floor=0.004,
                error_label=Y_LABEL)


def _corners():
    """Points at the four corners of the data (the limits hug them) with long labels, the
    curve's ends at corners too."""
    long = "samples=16,width=640,height=480"
    pts = [_pt("zbuffer", 1.0, 0.2, long), _pt("zbuffer", 2000.0, 0.2, long),
           _pt("scanline", 1.0, 0.0005, long), _pt("scanline", 2000.0, 0.0005, long),
           _pt("depth_sort", 1.1, 0.19, "samples=1"), _pt("depth_sort", 1900.0, 0.00052,
                                                           "samples=64")]
    curve = [{"spp": 1, "time": (0.001, 0.0009, 0.0011), "error": (0.2, 0.18, 0.22)},
             {"spp": 16, "time": (0.05, 0.045, 0.055), "error": (0.05, 0.045, 0.055)},
             {"spp": 4096, "time": (2.0, 1.9, 2.1), "error": (0.0005, 0.00045, 0.00055)}]
    return dict(title="corners: time against error", points=pts, curve=curve, floor=0.0005,
                metric="relmse")


def _long_title():
    case = _agree()
    case["title"] = LONG_TITLE
    return case


def _wide_title():
    case = _samples()
    case["title"] = WIDE_TITLE
    return case


def _many_methods():
    """A visibility x shading sweep: twelve methods, spread out."""
    pts = [_pt(f"method{k:02d}", 5.0 * 1.3 ** k, 0.1 / 1.25 ** k, f"k={k}") for k in range(12)]
    return dict(title="many methods: time against error", points=pts, curve=_curve(),
                floor=0.002, metric="flip")


def _crowded():
    """A visibility x shading sweep: 28 methods (results.py names them ``zbuffer + phong``),
    backface_only's four failing their visibility check: a long legend, a short axes."""
    vis = ["zbuffer", "scanline", "depth_sort", "area_subdivision", "abuffer", "backface",
           "backface_only"]
    pts = []
    for k, (v, s) in enumerate((v, s) for v in vis
                               for s in ("flat", "gouraud", "phong", "fast_phong")):
        pts.append(_pt(f"{v} + {s}", 5.0 * 1.1 ** k, 0.1 / 1.1 ** k,
                       claim=(v != "backface_only")))
    return dict(title="visibility x shading: time against error", points=pts,
                curve=_curve(), floor=0.002, error_label=Y_LABEL)


CASES = {"agree": _agree, "agree_unlabelled": _agree_unlabelled, "samples": _samples,
         "corners": _corners, "long_title": _long_title, "wide_title": _wide_title,
         "many_methods": _many_methods, "crowded": _crowded}


# ------------------------------------------------------------------------------ helpers

def _draw(tmp_path, case):
    path = tmp_path / "fig.png"
    out = draw_time_error(path, keep_figure=True, **case)
    return out, out["figure"]


def _shown_ticklabels(axis):
    """The tick labels matplotlib draws: non-empty, at a tick inside the view interval."""
    lo, hi = sorted(axis.get_view_interval())
    tol = 1e-9 * (math.log10(hi) - math.log10(lo))
    out = []
    for tick in axis.get_major_ticks() + axis.get_minor_ticks():
        loc = tick.get_loc()
        if loc is None or loc <= 0:
            continue
        inside = math.log10(lo) - tol <= math.log10(loc) <= math.log10(hi) + tol
        for lab in (tick.label1, tick.label2):
            if inside and lab.get_visible() and lab.get_text():
                out.append(lab)
    return out


def _texts(fig):
    """Every drawn text as (kind, text, Bbox in px), kinds: title, xlabel, ylabel, legend,
    point (renderlab's labels and Mitsuba's spp labels), xtick, ytick, other."""
    renderer = fig.canvas.get_renderer()
    (ax,) = fig.axes
    kinds = {id(ax.title): "title", id(ax.xaxis.label): "xlabel",
             id(ax.yaxis.label): "ylabel"}
    for leg in fig.legends + ([ax.get_legend()] if ax.get_legend() else []):
        kinds.update({id(t): "legend" for t in leg.get_texts()})
    for t in ax.texts:
        kinds[id(t)] = "point"
    all_ticklabels = set()
    for axis in (ax.xaxis, ax.yaxis):
        for tick in axis.get_major_ticks() + axis.get_minor_ticks():
            all_ticklabels.update((id(tick.label1), id(tick.label2)))
    shown = {id(t): "xtick" for t in _shown_ticklabels(ax.xaxis)}
    shown.update({id(t): "ytick" for t in _shown_ticklabels(ax.yaxis)})
    out = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        if id(t) in all_ticklabels:
            if id(t) not in shown:
                continue
            kind = shown[id(t)]
        else:
            kind = kinds.get(id(t), "other")
        # The text's own box (an annotation's leader line left out).
        box = Text.get_window_extent(t, renderer)
        out.append((kind, t.get_text(), Bbox(box.get_points().copy())))
    return out


def _intersect(a, b):
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > 0) and (min(a.y1, b.y1) - max(a.y0, b.y0) > 0)


def _must_be_disjoint(ka, kb):
    """Which pairs must not touch: everything but two tick labels (of one or both axes)."""
    return not (ka.endswith("tick") and kb.endswith("tick"))


def _overlaps(texts):
    bad = []
    for i, (ka, ta, a) in enumerate(texts):
        for kb, tb, b in texts[i + 1:]:
            if _must_be_disjoint(ka, kb) and _intersect(a, b):
                bad.append(f"{ka} {ta!r} {list(a.extents)} x {kb} {tb!r} {list(b.extents)}")
    return bad


def _legend(fig):
    (leg,) = fig.legends
    return leg, [t.get_text() for t in leg.get_texts()]


def _method_lines(ax):
    """The axes' marker lines (renderlab's points), one per (method, claim) group."""
    return [ln for ln in ax.get_lines()
            if ln.get_linestyle() in ("None", "none", "") and ln.get_marker() not in
            (None, "None", "none", "", "|", "_")]        # not the error bars' caps


# -------------------------------------------------------------------------------- tests

@pytest.mark.parametrize("name", list(CASES))
def test_no_two_text_boxes_intersect(tmp_path, name):
    case = CASES[name]()
    out, fig = _draw(tmp_path, case)
    texts = _texts(fig)
    kinds = {k for k, _, _ in texts}
    assert {"title", "xlabel", "ylabel", "legend", "point", "xtick", "ytick"} <= kinds
    n_labels = sum(bool(p["label"]) for p in case["points"]) + len(case.get("curve") or [])
    assert sum(k == "point" for k, _, _ in texts) == n_labels
    assert not _overlaps(texts), "\n".join(_overlaps(texts))
    assert out["unplaced"] == []


@pytest.mark.parametrize("name", list(CASES))
def test_every_text_lies_inside_the_figure(tmp_path, name):
    """Nothing is cut off: the y label and the title above all, but every text."""
    out, fig = _draw(tmp_path, CASES[name]())
    assert out["size_px"] == [W, H]
    assert (fig.bbox.width, fig.bbox.height) == (pytest.approx(W), pytest.approx(H))
    texts = _texts(fig)
    for kind in ("ylabel", "title"):
        (box,) = [b for k, _, b in texts if k == kind]
        assert 0 <= box.x0 and box.x1 <= W and 0 <= box.y0 and box.y1 <= H, (kind, box)
    outside = [(k, t, list(b.extents)) for k, t, b in texts
               if not (0 <= b.x0 and b.x1 <= W and 0 <= b.y0 and b.y1 <= H)]
    assert not outside


@pytest.mark.parametrize("name", list(CASES))
def test_point_labels_stay_inside_the_axes(tmp_path, name):
    """A label outside the axes would sit on the ticks or be clipped at the figure's edge."""
    _, fig = _draw(tmp_path, CASES[name]())
    (ax,) = fig.axes
    area = ax.get_window_extent(fig.canvas.get_renderer())
    for kind, text, b in _texts(fig):
        if kind == "point":
            assert area.x0 <= b.x0 and b.x1 <= area.x1 and area.y0 <= b.y0 and \
                b.y1 <= area.y1, (text, list(b.extents), list(area.extents))


def test_returned_texts_are_the_drawn_ones(tmp_path):
    out, fig = _draw(tmp_path, _samples())
    drawn = [(t, b) for k, t, b in _texts(fig) if not k.endswith("tick")]
    assert len(out["texts"]) == len(drawn)
    for entry in out["texts"]:
        assert any(entry["text"] == t and all(abs(u - v) < 0.5 for u, v in
                                              zip(entry["bbox"], b.extents))
                   for t, b in drawn), entry


def test_returned_boxes_are_disjoint(tmp_path):
    """The returned boxes (what the report uses) are disjoint as well."""
    for name in ("agree", "samples"):
        out, _ = _draw(tmp_path, CASES[name]())
        boxes = [(e["text"], Bbox.from_extents(*e["bbox"])) for e in out["texts"]]
        for i, (ta, a) in enumerate(boxes):
            for tb, b in boxes[i + 1:]:
                assert not _intersect(a, b), (name, ta, tb)


def test_legend_has_one_entry_per_method_the_curve_and_the_floor(tmp_path):
    case = _samples()
    out, fig = _draw(tmp_path, case)
    leg, names = _legend(fig)
    assert names == out["legend"]
    assert names == ["zbuffer", "abuffer", "Pareto front", "Mitsuba 3, 1-32 spp",
                     "reference noise: errors below cannot be read"]
    assert len(leg.legend_handles) == len(names)


def test_legend_without_curve_or_floor_or_front(tmp_path):
    pts = [_pt(m, 10.0 + k, 0.02 - 0.001 * k) for k, m in enumerate(VIS[:3])]
    _, fig = _draw(tmp_path, dict(title="t", points=pts))
    _, names = _legend(fig)
    assert names == VIS[:3]
    (ax,) = fig.axes
    assert not ax.texts          # no labels, no spp labels


def test_legend_uses_the_given_curve_and_floor_labels(tmp_path):
    case = _agree()
    case.update(curve_label="Mitsuba 3 (llvm_ad_rgb, 16 threads)", floor_label="noise")
    out, fig = _draw(tmp_path, case)
    _, names = _legend(fig)
    assert "Mitsuba 3 (llvm_ad_rgb, 16 threads), 1-256 spp" in names
    assert "noise" in names
    assert names[:len(VIS)] == VIS


@pytest.mark.parametrize("name", ["agree", "samples", "many_methods", "crowded"])
def test_each_method_has_its_own_colour_and_marker(tmp_path, name):
    case = CASES[name]()
    _, fig = _draw(tmp_path, case)
    leg, names = _legend(fig)
    methods = list(dict.fromkeys(p["method"] for p in case["points"] if p["claim"]))
    styles = {}
    for text, handle in zip(names, leg.legend_handles):
        if text in methods:
            styles[text] = (matplotlib.colors.to_hex(handle.get_color()), handle.get_marker())
    assert set(styles) == set(methods)
    assert len(set(styles.values())) == len(methods), styles
    # and the axes' markers carry the legend's style, one line per method
    (ax,) = fig.axes
    drawn = {(matplotlib.colors.to_hex(ln.get_color()), ln.get_marker())
             for ln in _method_lines(ax)}
    assert set(styles.values()) <= drawn
    # Mitsuba's curve (its line with markers) is apart from every method
    assert any(t.startswith("Mitsuba 3") for t in names)
    (curve,) = [ln for ln in ax.get_lines() if ln.get_linestyle() not in ("None", "none", "")
                and ln.get_marker() not in (None, "None", "none", "")]
    c = (matplotlib.colors.to_hex(curve.get_color()), curve.get_marker())
    assert c not in styles.values()
    assert matplotlib.colors.to_hex(curve.get_color()) not in {col for col, _ in
                                                                styles.values()}


@pytest.mark.parametrize("metric", sorted(ERROR_LABELS))
def test_axes_are_log_log_and_labelled_with_units(tmp_path, metric):
    case = _samples()
    case.pop("error_label")
    case["metric"] = metric
    _, fig = _draw(tmp_path, case)
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert "(ms)" in ax.get_xlabel()
    assert ax.get_ylabel() == ERROR_LABELS[metric]
    unit = {"rmse": "(linear RGB)", "relmse": "(linear RGB)", "flip": "(perceptual)"}[metric]
    assert unit in ax.get_ylabel()
    # times are drawn in milliseconds: the points sit at 8-11 on x, not 0.008-0.011
    xs = sorted(x for ln in _method_lines(ax) for x in ln.get_xdata())
    assert xs[0] == pytest.approx(8.0) and xs[-1] == pytest.approx(10.5 * 1.04)
    lo, hi = ax.get_xlim()
    assert lo < 8.0 and hi > 7.0 * (1 + 0.9 * 31 / 4)
    ylo, yhi = ax.get_ylim()
    assert ylo < 0.004 < 0.06 < yhi               # the floor and the curve's top are shown
    # the tick labels are numbers in those units
    ticks = [float(t.get_text()) for t in _shown_ticklabels(ax.xaxis)]
    assert ticks and all(lo <= v <= hi for v in ticks)


def test_tick_labels_are_plain_numbers(tmp_path):
    """0.0005 and 1000 rather than 5e-04 and 1e+03 (the corners case spans 1-2000 ms)."""
    _, fig = _draw(tmp_path, _corners())
    (ax,) = fig.axes
    for axis in (ax.xaxis, ax.yaxis):
        labels = [t.get_text() for t in _shown_ticklabels(axis)]
        assert len(labels) >= 3
        assert all("e" not in t and float(t) > 0 for t in labels), labels
    assert "1000" in [t.get_text() for t in _shown_ticklabels(ax.xaxis)]


def test_a_long_y_label_is_wrapped_not_cut_off(tmp_path):
    case = _crowded()
    case["error_label"] = ("RMSE (linear RGB) against the 4096-spp reference, over every pixel "
                           "where both images show a surface")
    _, fig = _draw(tmp_path, case)
    (box,) = [b for k, _, b in _texts(fig) if k == "ylabel"]
    assert 0 <= box.y0 and box.y1 <= H and 0 <= box.x0
    assert " ".join(fig.axes[0].get_ylabel().split()) == case["error_label"]


def test_the_given_y_label_replaces_the_metric_s(tmp_path):
    _, fig = _draw(tmp_path, _samples())
    assert fig.axes[0].get_ylabel() == Y_LABEL


def test_mitsuba_points_are_labelled_with_their_spp(tmp_path):
    case = _agree()
    _, fig = _draw(tmp_path, case)
    (ax,) = fig.axes
    anns = {a.get_text(): a for a in ax.texts if isinstance(a, Annotation)}
    for c in case["curve"]:
        ann = anns[f"{c['spp']} spp"]
        x, y = ann.xy
        assert x == pytest.approx(c["time"][0] * 1e3) and y == pytest.approx(c["error"][0])
    # the curve's line runs through those points
    curve_lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == len(case["curve"])
                   and ln.get_linestyle() not in ("None", "none", "")]
    assert any(list(ln.get_xdata()) == pytest.approx([c["time"][0] * 1e3 for c in
                                                      case["curve"]]) for ln in curve_lines)


def test_point_labels_are_written_beside_their_points(tmp_path):
    case = _samples()
    _, fig = _draw(tmp_path, case)
    (ax,) = fig.axes
    got = sorted((a.get_text(), round(a.xy[0], 6), round(a.xy[1], 9)) for a in ax.texts
                 if not a.get_text().endswith(" spp"))
    want = sorted((p["label"], round(p["time"][0] * 1e3, 6), round(p["error"], 9))
                  for p in case["points"])
    assert got == want


def test_png_is_written_atomically_with_the_figure_size(tmp_path):
    folder = tmp_path / "img"                        # does not exist yet
    path = folder / "sweep_samples.png"
    out = draw_time_error(path, **_samples())
    assert out["path"] == str(path)
    assert sorted(os.listdir(folder)) == ["sweep_samples.png"]
    img = imread(path)
    assert img.shape[:2] == (H, W)
    assert [img.shape[1], img.shape[0]] == out["size_px"]
    assert img[..., :3].min() < 0.2 and img[..., :3].max() > 0.9     # drawn, not blank
    # drawn again over the old file: replaced, still no temporary beside it
    before = path.stat().st_mtime_ns
    draw_time_error(path, **_agree())
    assert sorted(os.listdir(folder)) == ["sweep_samples.png"]
    assert imread(path).shape[:2] == (H, W)
    assert path.stat().st_mtime_ns >= before
    assert "figure" not in out


def test_a_failing_save_leaves_no_file_and_no_temporary(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    def boom(self, *a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Figure, "savefig", boom)
    with pytest.raises(OSError):
        draw_time_error(tmp_path / "f.png", **_samples())
    assert os.listdir(tmp_path) == []


def test_a_point_failing_its_visibility_check_is_drawn_apart_with_its_own_entry(tmp_path):
    case = _agree()
    # a method with a claimed and an unclaimed point: two entries, one style, two fills
    case["points"].append(_pt("depth_sort", 9.0, 0.09, "split=off", claim=False))
    _, fig = _draw(tmp_path, case)
    leg, names = _legend(fig)
    for m in ("backface_only", "depth_sort"):
        assert f"{m} (visibility check failed)" in names
    assert "backface_only" not in names               # it has no claimed point
    assert names.count("depth_sort") == 1
    handles = dict(zip(names, leg.legend_handles))

    def look(h):
        return (matplotlib.colors.to_hex(h.get_color()), h.get_marker(),
                str(h.get_markerfacecolor()), h.get_alpha())

    failed = look(handles["depth_sort (visibility check failed)"])
    ok = look(handles["depth_sort"])
    assert failed != ok
    assert failed[:2] == ok[:2]                       # same method: same colour and marker
    assert failed[2] == "none"                        # hollow
    assert ok[2] != "none"
    claimed = [look(handles[m]) for m in VIS]
    assert look(handles["backface_only (visibility check failed)"]) not in claimed
    # on the axes: the failed points are hollow and faded
    (ax,) = fig.axes
    hollow = [ln for ln in _method_lines(ax) if str(ln.get_markerfacecolor()) == "none"]
    xs = sorted(x for ln in hollow for x in ln.get_xdata())
    assert xs == pytest.approx([7.5, 9.0])
    assert all((ln.get_alpha() or 1) < 1 for ln in hollow)
    filled = [ln for ln in _method_lines(ax) if str(ln.get_markerfacecolor()) != "none"]
    assert all((ln.get_alpha() or 1) == 1 for ln in filled)


def test_figure_is_returned_only_when_asked_and_not_registered_with_pyplot(tmp_path):
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    out = draw_time_error(tmp_path / "a.png", **_samples())
    assert "figure" not in out
    out = draw_time_error(tmp_path / "b.png", keep_figure=True, **_samples())
    assert isinstance(out["figure"], matplotlib.figure.Figure)
    assert plt.get_fignums() == before
