"""--baseline: a time regresses only beyond both runs' spread, by 20 % and 1 ms."""

from renderlab.report.results import time_regression
from renderlab.timing import Spread


def _s(*ms):
    return Spread(tuple(m / 1e3 for m in ms)).as_dict()


def test_slower_beyond_both_spreads_by_20_percent_and_1_ms_regresses():
    why = time_regression(_s(30, 31, 33), _s(20, 21, 22))
    assert why is not None and "slower" in why


def test_overlapping_spreads_do_not_regress():
    assert time_regression(_s(24, 30, 40), _s(20, 21, 25)) is None


def test_sub_millisecond_changes_do_not_regress():
    # 0.48 ms -> 0.9 ms is 88 % slower and beyond both spreads, but under 1 ms
    assert time_regression(_s(0.85, 0.9, 0.95), _s(0.46, 0.48, 0.5)) is None


def test_less_than_20_percent_does_not_regress():
    assert time_regression(_s(111, 112, 113), _s(100, 101, 102)) is None


def test_plain_seconds_and_bad_values():
    assert time_regression(0.05, 0.02) is not None
    assert time_regression("fast", _s(1, 2)) is None
    assert time_regression({"samples_s": ["x"]}, _s(1, 2)) is None
