"""Drawing of the report's time-against-error figure; nothing here renders or reads files.

One log-log figure per sweep: renderlab's points (one marker and colour per method, the
time spread as horizontal bars), their Pareto front, Mitsuba's spp curve with its time and
error spreads, and the reference's own noise floor. Point labels are placed by a small
greedy placer that measures every text with the figure's renderer, so no label overlaps
another label, a marker, the legend, the axis labels or the title.
"""

from __future__ import annotations

import math
import textwrap

__all__ = ["draw_time_error", "ERROR_LABELS"]

#: y-axis label per metric name (``error_label`` overrides it).
ERROR_LABELS = {
    "rmse": "RMSE (linear RGB) against the reference",
    "relmse": "relative MSE (linear RGB) against the reference",
    "flip": "mean FLIP (perceptual) against the reference",
}

# Okabe-Ito colours (distinguishable with the common colour-vision deficiencies), each with
# its own marker so methods stay apart in greyscale too. Green is kept for Mitsuba.
_STYLES = [("#0072B2", "o"), ("#D55E00", "s"), ("#CC79A7", "^"), ("#E69F00", "D"),
           ("#56B4E9", "v"), ("#000000", "P"), ("#999999", "X"), ("#F0E442", "<")]
_CURVE_COLOUR = "#009E73"
_FAILED = " (visibility check failed)"

_WIDTH_IN, _HEIGHT_IN, _DPI = 8.8, 5.6, 100   # 880 x 560 px: fits a 1400 px page
_MARKER_PT = 6.5
_LABEL_PT = 7.5
# Label search: 8 directions (east first, as text reads) at growing distances in points;
# from _LEADER_PT on, the label gets a thin leader line back to its point.
_DIRECTIONS = [(1, 0), (1, 1), (1, -1), (-1, 0), (-1, 1), (-1, -1), (0, 1), (0, -1)]
_DISTANCES_PT = (3, 6, 10, 15, 22, 30, 40, 52, 66, 82, 100, 120, 145)
_LEADER_PT = 15
_GAP_PX = 2.0
_MIN_WRAP = 12          # the narrowest a title or axis label is wrapped to (characters)
_LEGEND_PT = 8


def draw_time_error(path, *, title, points, curve=None, floor=None, metric="rmse",
                    time_label="render time (ms): median of warm renders, files not written",
                    error_label=None, curve_label="Mitsuba 3", floor_label=None,
                    keep_figure=False) -> dict:
    """Draw a log-log figure of render time against error and save it as a PNG.

    Parameters
    ----------
    path : str or os.PathLike
        Where the PNG goes; written to a temporary beside it, then renamed onto it.
    title : str
        The figure's title (wrapped when long).
    points : list of dict
        renderlab's points, each ``{"method": str, "label": str, "time": (median_s, min_s,
        max_s), "error": float, "pareto": bool, "claim": bool}``. ``label`` (may be empty)
        is written beside the point; ``claim=False`` (the method fails its visibility check)
        draws the point hollow and faded, with its own legend entry saying so.
    curve : list of dict, optional
        Mitsuba's curve, ``{"spp": int, "time": (median_s, min_s, max_s), "error":
        (median, min, max)}`` sorted by spp. Each point is labelled with its spp.
    floor : float, optional
        The reference's own noise level in the metric's unit, drawn as a dashed line over a
        shaded band: errors below it cannot be told apart.
    metric : str
        ``"rmse"``, ``"relmse"`` or ``"flip"``: picks the y label.
    time_label : str
        The x label; times are given in seconds and drawn in milliseconds.
    error_label : str, optional
        The y label, instead of the metric's.
    curve_label : str
        The curve's legend entry, followed by its spp range (``"Mitsuba 3, 1-256 spp"``).
    floor_label : str, optional
        The floor's legend entry; default ``"reference noise: errors below cannot be
        read"``.
    keep_figure : bool
        Also return the drawn :class:`matplotlib.figure.Figure` under ``"figure"`` (it is
        not registered with pyplot, so dropping it frees it).

    Returns
    -------
    dict
        ``{"path": str, "texts": [{"text": str, "bbox": [x0, y0, x1, y1]}], "legend":
        [str], "size_px": [w, h], "unplaced": [str]}``. ``texts`` holds the title, axis
        labels, legend texts and point labels (not tick labels) as drawn in the PNG, in
        pixels with the origin at the bottom left. ``unplaced`` names the labels no free
        spot was found for (left at their least crowded spot); normally empty.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from renderlab.io.atomic import atomic_path

    # A bare Figure on an Agg canvas: no pyplot, so no global backend switch and nothing
    # left open in pyplot's registry.
    fig = Figure(figsize=(_WIDTH_IN, _HEIGHT_IN), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    handles, names, markers = [], [], []

    styles = {}
    for p in points:
        styles.setdefault(p["method"], _style(len(styles)))
    groups = {}
    for p in points:
        groups.setdefault((p["method"], bool(p.get("claim", True))), []).append(p)
    for (method, claim), group in sorted(groups.items(), key=lambda kv: (
            list(styles).index(kv[0][0]), not kv[0][1])):
        colour, marker = styles[method]
        xs = [p["time"][0] * 1e3 for p in group]
        ys = [p["error"] for p in group]
        ax.errorbar(xs, ys, xerr=_spread([p["time"] for p in group], 1e3), fmt="none",
                    ecolor=colour, elinewidth=0.8, capsize=2, alpha=1 if claim else 0.45,
                    zorder=2)
        (h,) = ax.plot(xs, ys, linestyle="none", marker=marker, ms=_MARKER_PT, color=colour,
                       mfc=colour if claim else "none", mew=1.2, alpha=1 if claim else 0.6,
                       zorder=4)
        handles.append(h)
        names.append(method if claim else method + _FAILED)
        markers += list(zip(xs, ys))

    front = sorted((p["time"][0] * 1e3, p["error"]) for p in points if p.get("pareto"))
    if front:
        (h,) = ax.plot(*zip(*front), color="0.25", lw=0.8, zorder=3)
        handles.append(h)
        names.append("Pareto front")

    if curve:
        xs = [c["time"][0] * 1e3 for c in curve]
        ys = [c["error"][0] for c in curve]
        cont = ax.errorbar(xs, ys, xerr=_spread([c["time"] for c in curve], 1e3),
                           yerr=_spread([c["error"] for c in curve], 1), fmt="-h",
                           color=_CURVE_COLOUR, ms=_MARKER_PT, lw=1.2, elinewidth=0.8,
                           capsize=2, zorder=3)
        handles.append(cont)
        names.append(f"{curve_label}, {curve[0]['spp']}-{curve[-1]['spp']} spp")
        markers += list(zip(xs, ys))

    ax.set_xscale("log")
    ax.set_yscale("log")
    _set_limits(ax, markers, floor)
    if floor is not None:
        ax.axhspan(ax.get_ylim()[0], floor, color="0.5", alpha=0.12, lw=0, zorder=0)
        h = ax.axhline(floor, color="0.35", ls="--", lw=1, zorder=1)
        handles.append(h)
        names.append(floor_label or "reference noise: errors below cannot be read")
    _log_ticks(ax)
    ax.grid(True, which="major", alpha=0.3)
    ax.grid(True, which="minor", alpha=0.1)
    y_label = error_label or ERROR_LABELS.get(metric, metric)
    ax.set_xlabel(time_label)
    ax.set_ylabel(y_label)
    ax.set_title(textwrap.fill(title, 90), fontsize=11)
    legend = fig.legend(handles, names, loc="outside lower center",
                        ncols=_legend_columns(fig, names), fontsize=_LEGEND_PT, frameon=False)

    # The title and the axis labels are centred on the axes, not on the figure: one too
    # long for its side is wrapped narrower (and the layout redone) until it fits inside.
    fitted = [(ax.title, title, False), (ax.xaxis.label, time_label, False),
              (ax.yaxis.label, y_label, True)]
    for _ in range(8):
        fig.canvas.draw()
        if not [t for t, source, vertical in fitted if _rewrap(fig, t, source, vertical)]:
            break
    else:
        fig.canvas.draw()
    # Fix the layout before measuring: from here on nothing may move the axes, or the
    # measured label boxes would no longer be where they are drawn.
    fig.set_layout_engine("none")
    items = [(p["time"][0] * 1e3, p["error"], p["label"]) for p in points if p.get("label")]
    if curve:
        items += [(c["time"][0] * 1e3, c["error"][0], f"{c['spp']} spp") for c in curve]
    labels, unplaced = _place_labels(fig, ax, items, markers, legend)

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=_DPI)

    renderer = fig.canvas.get_renderer()
    texts = [ax.title, ax.xaxis.label, ax.yaxis.label, *legend.get_texts(), *labels]
    out = {"path": str(path),
           "texts": [{"text": t.get_text(), "bbox": list(_text_box(t, renderer).extents)}
                     for t in texts if t.get_text()],
           "legend": names,
           "size_px": [round(_WIDTH_IN * _DPI), round(_HEIGHT_IN * _DPI)],
           "unplaced": unplaced}
    if keep_figure:
        out["figure"] = fig
    return out


def _style(k):
    """The k-th method's (colour, marker): the listed pairs first, then every colour with
    each other marker in turn, so no two of the first 64 methods look alike."""
    n = len(_STYLES)
    return _STYLES[k % n][0], _STYLES[(k + k // n) % n][1]


def _legend_columns(fig, names):
    """Two columns; more (up to four) for a long legend when they fit across the figure,
    one when two would not."""
    from matplotlib.text import Text

    renderer = fig.canvas.get_renderer()
    probe = Text(0, 0, "", fontsize=_LEGEND_PT)
    probe.set_figure(fig)
    widest = 0.0
    for name in names:
        probe.set_text(name)
        widest = max(widest, probe.get_window_extent(renderer).width)
    # handle (2 em), handle-to-text pad (0.8 em) and column spacing (2 em)
    column = widest + 4.8 * _LEGEND_PT * fig.dpi / 72
    room = fig.bbox.width - 2 * _GAP_PX
    cols = 2 if 2 * column <= room else 1
    while cols < 4 and math.ceil(len(names) / cols) > 5 and (cols + 1) * column <= room:
        cols += 1
    return cols


def _rewrap(fig, text, source, vertical) -> bool:
    """Wrap ``source`` narrower when ``text`` (centred on the axes) sticks out of the
    figure; whether it did."""
    box = text.get_window_extent(fig.canvas.get_renderer())
    lo, hi, size = ((box.y0, box.y1, fig.bbox.height) if vertical
                    else (box.x0, box.x1, fig.bbox.width))
    centre = (lo + hi) / 2
    room = 2 * min(centre, size - centre) - 2 * _GAP_PX
    longest = max((len(line) for line in text.get_text().splitlines()), default=0)
    if hi - lo <= room or longest <= _MIN_WRAP:
        return False
    width = max(_MIN_WRAP, min(longest - 1, int(longest * max(room, 0) / (hi - lo))))
    text.set_text(textwrap.fill(source, width))
    return True


def _spread(triples, scale):
    """Error-bar extents ``[[below], [above]]`` from (median, min, max) triples."""
    return [[max(m - lo, 0) * scale for m, lo, _ in triples],
            [max(hi - m, 0) * scale for m, _, hi in triples]]


def _set_limits(ax, xy, floor):
    """Log limits around every point (and the floor), padded so labels have room."""
    xs = [x for x, _ in xy if x > 0] or [1.0]
    ys = [y for _, y in xy if y > 0] + ([floor] if floor and floor > 0 else []) or [1.0]
    for set_lim, vals, pad in ((ax.set_xlim, xs, 0.12), (ax.set_ylim, ys, 0.1)):
        lo, hi = math.log10(min(vals)), math.log10(max(vals))
        span = max(hi - lo, 0.5)
        mid = (lo + hi) / 2
        lo, hi = min(lo, mid - span / 2), max(hi, mid + span / 2)
        set_lim(10 ** (lo - pad * span), 10 ** (hi + pad * span))


def _log_ticks(ax):
    """Plain-number tick labels (10, 20, 50 rather than 10^1), denser on narrow axes."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        decades = math.log10(hi / lo)
        subs = (1.0, 2.0, 5.0) if decades < 2.5 else (1.0,)
        axis.set_major_locator(LogLocator(base=10, subs=subs))
        axis.set_major_formatter(FuncFormatter(lambda v, _: _plain(v)))
        axis.set_minor_locator(LogLocator(base=10, subs="auto"))
        axis.set_minor_formatter(NullFormatter())


def _plain(v) -> str:
    """A tick value as a plain number of up to three digits: 0.005, 20, 1000 (not 1e+03)."""
    import numpy as np

    return np.format_float_positional(float(v), precision=3, unique=False, fractional=False,
                                      trim="-")


def _text_box(text, renderer):
    """The text's own box (an annotation's leader line left out)."""
    from matplotlib.text import Text

    return Text.get_window_extent(text, renderer)


def _place_labels(fig, ax, items, markers, legend):
    """Write each ``(x, y, text)`` near its point where it overlaps nothing placed so far.

    Candidates are tried nearest first; a label further off than ``_LEADER_PT`` gets a thin
    leader line, itself kept off the other labels. Labels stay inside the axes, which keeps
    them off the ticks, the axis labels, the title and the legend outside. Returns the
    annotations and the texts that had to be left overlapping.
    """
    from matplotlib.transforms import Bbox

    renderer = fig.canvas.get_renderer()
    scale = fig.dpi / 72
    area = ax.get_window_extent(renderer).padded(-_GAP_PX)
    half = _MARKER_PT * scale / 2 + 1
    blocked = [Bbox.from_extents(px - half, py - half, px + half, py + half)
               for px, py in ax.transData.transform(markers)] if markers else []
    blocked += [t.get_window_extent(renderer) for t in
                (ax.title, ax.xaxis.label, ax.yaxis.label, legend) if t.get_visible()]
    placed, labels, unplaced = [], [], []
    for x, y, text in items:
        anchor = ax.transData.transform((x, y))
        probe = ax.annotate(text, (x, y), xytext=(0, 0), textcoords="offset points",
                            fontsize=_LABEL_PT,
                            annotation_clip=False)
        best = None
        for dist in _DISTANCES_PT:
            for dx, dy in _DIRECTIONS:
                offset = (dx * dist, dy * dist)
                _align(probe, dx, dy, offset)
                box = probe.get_window_extent(renderer).padded(_GAP_PX)
                cost = _overlap(box, blocked + placed) + _outside(box, area)
                if dist >= _LEADER_PT:
                    cost += _crossings(anchor, box, placed)
                if best is None or cost < best[0]:
                    best = (cost, dx, dy, offset, box)
                if cost == 0:
                    break
            if best[0] == 0:
                break
        probe.remove()
        cost, dx, dy, offset, box = best
        far = max(abs(offset[0]), abs(offset[1])) >= _LEADER_PT
        ann = ax.annotate(text, (x, y), xytext=(0, 0), textcoords="offset points",
                          fontsize=_LABEL_PT,
                          annotation_clip=False, zorder=6,
                          bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none",
                                    alpha=0.8),
                          arrowprops=dict(arrowstyle="-", lw=0.6, color="0.4",
                                          shrinkA=1, shrinkB=4) if far else None)
        _align(ann, dx, dy, offset)
        placed.append(box)
        labels.append(ann)
        if cost:
            unplaced.append(text)
    return labels, unplaced


def _align(ann, dx, dy, offset):
    """Put the label on the (dx, dy) side of its point, ``offset`` points away."""
    ann.set_position(offset)
    ann.set_horizontalalignment({1: "left", 0: "center", -1: "right"}[dx])
    ann.set_verticalalignment({1: "bottom", 0: "center", -1: "top"}[dy])


def _overlap(box, others):
    """Area (px^2) ``box`` shares with the other boxes."""
    total = 0.0
    for o in others:
        w = min(box.x1, o.x1) - max(box.x0, o.x0)
        h = min(box.y1, o.y1) - max(box.y0, o.y0)
        if w > 0 and h > 0:
            total += w * h
    return total


def _outside(box, area):
    """Area (px^2, weighted up) of ``box`` outside ``area``: a clipped label is worst."""
    inside = max(min(box.x1, area.x1) - max(box.x0, area.x0), 0) * \
        max(min(box.y1, area.y1) - max(box.y0, area.y0), 0)
    return 10 * (box.width * box.height - inside)


def _crossings(anchor, box, others, steps=24):
    """How many sample points of the leader line (point to label centre) fall in others."""
    (ax_, ay), (bx, by) = anchor, ((box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2)
    hits = 0
    for i in range(1, steps):
        f = i / steps
        px, py = ax_ + f * (bx - ax_), ay + f * (by - ay)
        hits += sum(o.x0 <= px <= o.x1 and o.y0 <= py <= o.y1 for o in others)
    return hits * 50
