"""Equal-error and equal-time comparisons: log-log interpolation, intervals, bounds, claims."""

import math

import pytest

from renderlab.report.tradeoff import equal_error_time, equal_time_error, tradeoff_rows


def test_equal_error_time_interpolates_log_log_not_linearly():
    curve = [(1.0, 0.1), (4.0, 0.05)]
    t = equal_error_time(curve, 0.075)
    # time ~ error^(-2) between the points: 4 ** (log(0.75) / log(0.5)) = 1.78 s
    assert t == pytest.approx(4 ** (math.log(0.75) / math.log(0.5)), rel=1e-12)
    assert t == pytest.approx(1.78, abs=0.005)
    assert abs(t - 2.5) > 0.5            # what linear interpolation would give


def test_equal_error_time_on_and_outside_the_curve():
    curve = [(1.0, 0.1), (4.0, 0.05), (16.0, 0.025)]
    assert equal_error_time(curve, 0.05) == pytest.approx(4.0)
    assert equal_error_time(curve, 0.001) is None       # below the curve's lowest error
    assert equal_error_time(curve, 0.5) is None         # above its highest


def test_equal_time_error_interpolates_log_log():
    curve = [(1.0, 0.1), (4.0, 0.05)]
    assert equal_time_error(curve, 2.0) == pytest.approx(0.1 * 0.5 ** 0.5)
    assert equal_time_error(curve, 0.5) is None
    assert equal_time_error(curve, 8.0) is None


def _curve(spread: float = 0.0):
    """A curve of error 0.1 / sqrt(spp) and time 0.01 s x spp, with a relative spread."""
    out = []
    for spp in (1, 4, 16, 64):
        t, e = 0.01 * spp, 0.1 / math.sqrt(spp)
        out.append({"spp": spp,
                    "time": {"median_s": t, "min_s": t * (1 - spread),
                             "max_s": t * (1 + spread)},
                    "rmse": {"median": e, "min": e * (1 - spread), "max": e * (1 + spread)}})
    return out


def _point(error, seconds, spread=0.0, claim=True):
    return {"point_id": "p", "method": "zbuffer + phong",
            "time": {"median_s": seconds, "min_s": seconds * (1 - spread),
                     "max_s": seconds * (1 + spread)},
            "errors": {"rmse": error}, "claim": claim, "why": None if claim else "wrong"}


def test_speedup_and_its_interval_from_both_spreads():
    (row,) = tradeoff_rows([_point(0.025, 0.004, spread=0.1)], _curve(spread=0.1),
                           metrics=("rmse",))
    ee = row["rmse"]["equal_error"]
    assert ee["mitsuba_s"] == pytest.approx(0.16)          # error 0.025 is 16 spp
    assert ee["speedup"] == pytest.approx(40.0)
    lo, hi = ee["speedup_interval"]
    assert lo < 40.0 < hi
    et = row["rmse"]["equal_time"]                         # 4 ms: before 1 spp ends
    assert et["mitsuba_error"] is None and et["bound"].startswith("> 0.1")


def test_outside_the_measured_range_gives_a_bound_not_a_number():
    curve = _curve()
    (worse,) = tradeoff_rows([_point(0.5, 0.02)], curve, metrics=("rmse",))
    ee = worse["rmse"]["equal_error"]
    assert ee["speedup"] is None and ee["bound"].startswith("< 10 ms")
    (better,) = tradeoff_rows([_point(0.001, 0.02)], curve, metrics=("rmse",))
    ee = better["rmse"]["equal_error"]
    assert ee["speedup"] is None and ee["bound"].startswith("> 640 ms")
    assert ee["speedup_bound"] == (">", pytest.approx(0.64 / 0.02))


def test_no_claim_for_a_point_that_fails_its_visibility_check():
    (row,) = tradeoff_rows([_point(0.05, 0.001, claim=False)], _curve(), metrics=("rmse",))
    assert not row["claim"] and "equal_error" not in row["rmse"]


def test_below_the_reference_noise_is_marked():
    (row,) = tradeoff_rows([_point(0.02, 0.01)], _curve(), metrics=("rmse",), floor=0.03)
    assert row["rmse"]["below_floor"]
