"""renderlab.timing: warm-up apart, repeats as median and min-max, writing never inside."""

import pytest

from renderlab import timing
from renderlab.pipeline import time_render
from renderlab.timing import RenderTiming, Spread, measure


class _Clock:
    """A perf_counter that advances only when a fake call says how long it took."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    c = _Clock()
    monkeypatch.setattr(timing.time, "perf_counter", c)
    return c


def test_measure_keeps_the_warm_up_apart_and_times_each_repeat(clock):
    costs = iter([5.0, 0.3, 0.1, 0.2])
    calls = []

    def fn():
        calls.append(1)
        clock.now += next(costs)
        return len(calls)

    value, spread, first = measure(fn, repeat=3, warmup=1)
    assert value == 4 and len(calls) == 4
    assert first == pytest.approx(5.0)
    assert spread.samples == pytest.approx((0.3, 0.1, 0.2))
    assert (spread.median, spread.min, spread.max, spread.n) == pytest.approx((0.2, 0.1, 0.3, 3))


def test_measure_calls_between_outside_the_timing(clock):
    def fn():
        clock.now += 0.01

    def between():
        clock.now += 1.0            # an llvmpipe frame, say

    _, spread, first = measure(fn, repeat=2, warmup=0, between=between)
    assert first is None and spread.samples == pytest.approx((0.01, 0.01))


def test_measure_refuses_no_repeat():
    with pytest.raises(ValueError):
        measure(lambda: None, repeat=0)


def test_spread_round_trips_and_ignores_what_is_not_a_time():
    s = Spread((0.004, 0.002, 0.003))
    assert Spread.from_dict(s.as_dict()) == s
    assert Spread.from_dict({"median_s": 0.5}).samples == (0.5,)
    for bad in ("1", None, [], {"samples_s": ["x", -1, float("inf")]}, {"median_s": True}):
        assert Spread.from_dict(bad) is None


class _Result:
    def __init__(self, timings):
        self.timings = timings


def test_time_render_times_the_render_call_only(clock, monkeypatch):
    import renderlab.pipeline

    costs = iter([2.0, 0.03, 0.01, 0.02])

    def fake_render(scene, **kw):
        t = next(costs)
        clock.now += t
        return _Result({"visibility": t / 2, "shading": t / 2})

    monkeypatch.setattr(renderlab.pipeline, "render", fake_render)
    result, t = time_render(object(), repeat=3)
    assert isinstance(t, RenderTiming)
    assert t.first_s == pytest.approx(2.0)                  # never among the samples
    assert t.render.samples == pytest.approx((0.03, 0.01, 0.02))
    assert t.stages["shading"].median == pytest.approx(0.01)
    assert t.write_s is None
    d = t.with_write(0.5).as_dict()
    assert d["write_s"] == 0.5 and d["render"]["median_s"] == pytest.approx(0.02)
    assert d["repeat"] == 3


def test_time_render_with_no_repeat_renders_once(clock, monkeypatch):
    import renderlab.pipeline

    calls = []

    def fake_render(scene, **kw):
        calls.append(kw)
        clock.now += 0.5
        return _Result({"visibility": 0.5})

    monkeypatch.setattr(renderlab.pipeline, "render", fake_render)
    _, t = time_render(object(), repeat=0, geometry="g")
    assert len(calls) == 1 and calls[0] == {"geometry": "g"}
    assert t.render is None and t.first_s == pytest.approx(0.5)
    assert t.as_dict()["repeat"] == 0


def test_stages_come_in_pipeline_order():
    names = ["write", "shading", "plan", "visibility", "composite", "geometry", "custom"]
    assert timing.in_pipeline_order(names) == ["plan", "geometry", "visibility", "shading",
                                               "composite", "write", "custom"]
