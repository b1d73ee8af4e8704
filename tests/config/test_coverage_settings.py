"""``render.sample_pattern`` and ``render.coverage``: a bad value is one located line naming
the choices, exact coverage without the A-buffer one line with the fix, and the plan (so
run.json) records both."""

import pytest

from renderlab.config import load_scene
from renderlab.errors import RenderlabError
from renderlab.plan import make_plan


def test_bogus_sample_pattern_is_one_located_line(write, minimal, problem):
    path = write(minimal + "render:\n  sample_pattern: bogus\n")
    msg = problem(load_scene, path)
    assert msg.startswith(f"{path}:8:3: render.sample_pattern: ")
    assert "'grid'" in msg and "'stratified'" in msg and "'halton'" in msg
    assert "\n" not in msg


def test_bogus_coverage_is_one_located_line(write, minimal, problem):
    path = write(minimal + "render:\n  coverage: area\n")
    msg = problem(load_scene, path)
    assert msg.startswith(f"{path}:8:3: render.coverage: ")
    assert "'samples'" in msg and "'exact'" in msg


@pytest.mark.parametrize("visibility", ["zbuffer", "scanline", "ray_casting"])
def test_exact_coverage_needs_the_abuffer(write, minimal, visibility):
    path = write(minimal + f"render:\n  visibility: {visibility}\n  coverage: exact\n")
    with pytest.raises(RenderlabError) as exc:
        make_plan(load_scene(path))
    msg = str(exc.value)
    assert msg.startswith("render.coverage: exact needs render.visibility: abuffer")
    assert f"(it is {visibility})" in msg and "\n" not in msg


def test_plan_records_pattern_and_coverage_and_keeps_the_abuffer(write, minimal):
    path = write(minimal + "render:\n  visibility: abuffer\n  coverage: exact\n"
                           "  sample_pattern: halton\n")
    plan = make_plan(load_scene(path))
    d = plan.as_dict()
    assert d["sample_pattern"] == "halton" and d["coverage"] == "exact"
    # one sample, opaque: the depth buffer would give the same image only with samples
    assert plan.visibility_run == "abuffer"
    plain = make_plan(load_scene(write(minimal + "render:\n  visibility: abuffer\n")))
    assert plain.visibility_run == "zbuffer" and plain.as_dict()["sample_pattern"] == "grid"
