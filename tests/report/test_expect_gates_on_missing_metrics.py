"""An ``expect:`` gate on a metric that is missing, null or not a number fails with a line
saying so; it never raises (a TypeError comparing None) and never passes silently."""

import pytest

import renderlab
from renderlab.commands import check_expectations
from tests.helpers import ROOT

GATES = ["expect.max_rmse=0.5", "expect.max_visibility_mismatch=0.5",
         "expect.p95_abs_error=0.5"]


@pytest.fixture(scope="module")
def scene():
    return renderlab.load_scene(ROOT / "configs" / "coloured-lights.yaml", GATES)


GOOD = {"image": {"rmse": 0.01, "p95_abs_error": 0.02},
        "visibility": {"mismatch_fraction": 0.001}}


def test_finite_metrics_within_the_gates_pass(scene):
    assert check_expectations(scene, GOOD) == []


@pytest.mark.parametrize("metrics,gate", [
    ({"image": {"rmse": None, "p95_abs_error": 0.02},
      "visibility": {"mismatch_fraction": 0.0}}, "expect.max_rmse"),
    ({"image": {"rmse": "0.01", "p95_abs_error": 0.02},
      "visibility": {"mismatch_fraction": 0.0}}, "expect.max_rmse"),
    ({"image": {"rmse": float("nan"), "p95_abs_error": 0.02},
      "visibility": {"mismatch_fraction": 0.0}}, "expect.max_rmse"),
    ({"image": {"rmse": 0.01, "p95_abs_error": 0.02}, "visibility": {}},
     "expect.max_visibility_mismatch"),
    ({"image": {"rmse": 0.01}, "visibility": {"mismatch_fraction": 0.0}},
     "expect.p95_abs_error"),
])
def test_a_missing_metric_fails_its_gate_in_one_line(scene, metrics, gate):
    failed = check_expectations(scene, metrics)
    assert len(failed) == 1 and failed[0].startswith(gate) and "missing (n/a)" in failed[0]


def test_no_metrics_at_all_fail_every_gate(scene):
    assert len(check_expectations(scene, {})) == 3
