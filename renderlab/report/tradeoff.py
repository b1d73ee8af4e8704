"""Equal-error and equal-time comparisons against Mitsuba's curve, as rendering papers print
them.

Mitsuba's curve is its error and time at a few sample counts (1, 4, ..., 256 spp), each
time and error a median with its min-max over repeats. Between two curve points, time and
error are interpolated linearly in log-log space (error falls as a power of the sample
count, time grows linearly with it, so both are straight there). For each renderlab point:

- **equal error**: the time Mitsuba needs to reach the point's error, and the speed-up
  (Mitsuba's time over renderlab's);
- **equal time**: Mitsuba's error after renderlab's time, and the ratio of the errors.

Each comes with an interval from the spreads: the curve made of the fastest times and
lowest errors gives one end, the slowest and highest the other, against renderlab's own
min-max time. Where the point lies outside Mitsuba's measured range no number is made up:
the entry gives the bound (``"< 90 ms"``: even 1 spp is more accurate; ``"> 1.2 s"``: more
than 256 spp would be needed). A point whose visible surfaces are wrong (a method that
fails its visibility check) gets no claim at all.
"""

from __future__ import annotations

import math

__all__ = ["equal_error_time", "equal_time_error", "loglog", "tradeoff_rows",
           "TRADE_METRICS"]

#: The error metrics compared at equal error and equal time.
TRADE_METRICS = ("rmse", "relmse", "flip")


def loglog(x0: float, y0: float, x1: float, y1: float, x: float) -> float:
    """y at x on the straight line through (x0, y0) and (x1, y1) in log-log space."""
    f = (math.log(x) - math.log(x0)) / (math.log(x1) - math.log(x0))
    return math.exp(math.log(y0) + f * (math.log(y1) - math.log(y0)))


def _positive(curve):
    return [(float(t), float(e)) for t, e in curve
            if t is not None and e is not None and t > 0 and e > 0]


def equal_error_time(curve, error):
    """Mitsuba's time to reach ``error``.

    Parameters
    ----------
    curve : sequence of (seconds, error)
        In sample-count order.
    error : float

    Returns
    -------
    float or None
        The time, interpolated log-log on the first segment whose errors bracket
        ``error``; None when ``error`` is outside the curve's errors.
    """
    pts = _positive(curve)
    if not pts or not error or error <= 0:
        return None
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if min(e0, e1) <= error <= max(e0, e1):
            return t0 if e0 == e1 else loglog(e0, t0, e1, t1, error)
    if len(pts) == 1 and pts[0][1] == error:
        return pts[0][0]
    return None


def equal_time_error(curve, seconds):
    """Mitsuba's error after ``seconds`` (log-log between the curve points that bracket
    it); None outside the curve's times."""
    pts = sorted(_positive(curve))
    if not pts or not seconds or seconds <= 0:
        return None
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if t0 <= seconds <= t1:
            return e0 if t0 == t1 else loglog(t0, e0, t1, e1, seconds)
    if len(pts) == 1 and pts[0][0] == seconds:
        return pts[0][1]
    return None


def _ms(s: float) -> str:
    return f"{s * 1e3:.3g} ms" if s < 1 else f"{s:.3g} s"


def _curves(curve, metric):
    """(median, optimistic, pessimistic) curves of (seconds, error) for ``metric``."""
    med = [(c["time"]["median_s"], (c.get(metric) or {}).get("median")) for c in curve]
    lo = [(c["time"]["min_s"], (c.get(metric) or {}).get("min")) for c in curve]
    hi = [(c["time"]["max_s"], (c.get(metric) or {}).get("max")) for c in curve]
    return med, lo, hi


def _equal_error(curve, metric, error, t_rl):
    med, lo, hi = _curves(curve, metric)
    pts = _positive(med)
    t_mid = equal_error_time(med, error)
    out = {"mitsuba_s": t_mid, "interval_s": None, "speedup": None,
           "speedup_interval": None, "bound": None}
    if t_mid is None:
        if not pts:
            out["bound"] = "no Mitsuba curve"
        elif error > max(e for _, e in pts):
            first = pts[0]
            out["bound"] = (f"< {_ms(first[0])}: Mitsuba's lowest sample count is already "
                            f"more accurate ({metric} {first[1]:.3g})")
            out["speedup_bound"] = ("<", first[0] / t_rl[0])
        else:
            last = pts[-1]
            out["bound"] = (f"> {_ms(last[0])}: beyond Mitsuba's highest sample count "
                            f"({metric} {last[1]:.3g})")
            out["speedup_bound"] = (">", last[0] / t_rl[0])
        return out
    a, b = equal_error_time(lo, error), equal_error_time(hi, error)
    ends = [v for v in (a, b, t_mid) if v is not None]
    out["interval_s"] = [min(ends), max(ends)]
    out["speedup"] = t_mid / t_rl[0]
    out["speedup_interval"] = [min(ends) / t_rl[2], max(ends) / t_rl[1]]
    return out


def _equal_time(curve, metric, error, t_rl):
    med, lo, hi = _curves(curve, metric)
    pts = sorted(_positive(med))
    e_mid = equal_time_error(med, t_rl[0])
    out = {"mitsuba_error": e_mid, "interval": None, "ratio": None, "bound": None}
    if e_mid is None:
        if not pts:
            out["bound"] = "no Mitsuba curve"
        elif t_rl[0] < pts[0][0]:
            out["bound"] = (f"> {pts[0][1]:.3g}: Mitsuba's lowest sample count takes "
                            f"{_ms(pts[0][0])}, longer than renderlab")
        else:
            out["bound"] = (f"< {pts[-1][1]:.3g}: renderlab took longer than Mitsuba's "
                            f"highest sample count ({_ms(pts[-1][0])})")
        return out
    a, b = equal_time_error(lo, t_rl[0]), equal_time_error(hi, t_rl[0])
    ends = [v for v in (a, b, e_mid) if v is not None]
    out["interval"] = [min(ends), max(ends)]
    out["ratio"] = e_mid / error if error else None
    return out


def tradeoff_rows(points, curve, metrics=TRADE_METRICS, floor=None) -> list[dict]:
    """The equal-error and equal-time table of one sweep.

    Parameters
    ----------
    points : list of dict
        renderlab's points: ``point_id``, ``method``, ``time`` (``median_s``, ``min_s``,
        ``max_s``), ``errors`` ({metric: value} against the curve's reference), ``claim``
        (bool) and ``why`` (when no claim is made).
    curve : list of dict
        Mitsuba's points in spp order: ``spp``, ``time`` (as above) and per metric
        ``{"median", "min", "max"}``.
    metrics : sequence of str
    floor : float, optional
        The reference's own RMSE noise: a renderlab RMSE below it cannot be told apart.

    Returns
    -------
    list of dict
        Per point: ``point_id``, ``method``, ``time``, ``claim``, ``why`` and per metric
        ``{"error", "equal_error": {...}, "equal_time": {...}}`` (see the module).
    """
    rows = []
    for p in points:
        t = p["time"]
        t_rl = (t["median_s"], t["min_s"], t["max_s"])
        row = {"point_id": p["point_id"], "method": p["method"], "time": t,
               "claim": bool(p.get("claim", True)), "why": p.get("why")}
        for m in metrics:
            e = (p.get("errors") or {}).get(m)
            entry = {"error": e}
            if row["claim"] and e is not None and e > 0:
                entry["equal_error"] = _equal_error(curve, m, e, t_rl)
                entry["equal_time"] = _equal_time(curve, m, e, t_rl)
                if m == "rmse" and floor and e < floor:
                    entry["below_floor"] = True
            row[m] = entry
        rows.append(row)
    return rows
