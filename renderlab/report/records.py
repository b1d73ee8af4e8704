"""The files the report reads, as pydantic models: a render's ``run.json``
(:func:`renderlab.io.record.run_record`), its comparison's ``compare/metrics.json``
(:func:`renderlab.report.compare.compare`) and a ``--baseline`` ``results.json`` (an earlier
report's, :func:`renderlab.report.results.build_report`).

Each model holds the fields the report reads, typed as their writer writes them; keys
it does not know are allowed and ignored, and a field that is absent is None (an older
record; a render not compared), as is a time that is NaN (run.json's writer may write
one; metrics.json's never does). A field of another type (a string for a number, a list
for a mapping, a negative time) is the whole file's fault: :func:`read_record` names the
file, the field and the fix in one line, and the report leaves that run out (a warning),
or, for a baseline, refuses it (:class:`BaselineError`). No value of a file is echoed
back: a message says what type it found, never the value.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from renderlab.errors import RenderlabError

__all__ = ["RunRecord", "MetricsRecord", "Baseline", "BaselineRow", "SpreadRecord",
           "BaselineError", "read_record", "read_baseline", "problem_text", "RUN_FIX",
           "METRICS_FIX", "BASELINE_FIX", "MAX_RECORD_BYTES", "check_baseline", "shown"]

#: The largest record read (a run.json of an inline-polygon scene is well below this).
MAX_RECORD_BYTES = 64 << 20
#: The fix each file's message ends with.
RUN_FIX = "render it again (renderlab render, sweep or batch) or remove the folder"
METRICS_FIX = "compare it again (renderlab compare, or batch --compare) or remove compare/"
BASELINE_FIX = "give --baseline the results.json of an earlier renderlab report"


def _no_figure(value):
    """NaN and inf as None: run.json's and results.json's writer (``json.dumps``' default)
    may write them, and a time that is not finite is no figure."""
    return None if isinstance(value, float) and not math.isfinite(value) else value


#: Seconds as run.json and results.json hold them: a number at least 0, or null (NaN and
#: inf count as null).
Seconds = Annotated[Annotated[float, Field(ge=0)] | None, BeforeValidator(_no_figure)]
#: A metric: a finite number, or null where the writer found none (non-finite).
Metric = float | None

M = TypeVar("M", bound=BaseModel)


class BaselineError(RenderlabError):
    """A ``--baseline`` file that is not an earlier report's results.json (exit 2)."""


class _Record(BaseModel):
    # strict: "1.5" is not a number and true is not 1; allow_inf_nan: NaN is refused where
    # a finite number is due (metrics.json's writer writes null; a time's NaN is made null
    # first, see Seconds)
    model_config = ConfigDict(strict=True, extra="ignore", allow_inf_nan=False, frozen=True)


# --------------------------------------------------------------------------- run.json
class SpreadRecord(_Record):
    """Repeated timings of one thing (:meth:`renderlab.timing.Spread.as_dict`)."""

    #: Median of the timed calls, seconds.
    median_s: Seconds = None
    #: Fastest timed call, seconds.
    min_s: Seconds = None
    #: Slowest timed call, seconds.
    max_s: Seconds = None
    #: Timed calls.
    n: Annotated[int, Field(ge=1)] | None = None
    #: Each timed call in order, seconds.
    samples_s: list[Seconds] | None = None

    def spread(self):
        """The :class:`renderlab.timing.Spread` (None when it holds no time)."""
        from renderlab.timing import Spread

        return Spread.from_dict(self.model_dump())


class TimingRecord(_Record):
    """``timing``: the render measured warm (:meth:`renderlab.timing.RenderTiming.as_dict`)."""

    #: How it was measured, a sentence.
    what: str | None = None
    #: The whole render call over the repeats; null when rendered once.
    render: SpreadRecord | None = None
    #: Each pipeline stage over the same calls.
    stages: dict[str, SpreadRecord] = {}
    #: The first (untimed) call, seconds.
    first_s: Seconds = None
    #: Writing the files once, seconds.
    write_s: Seconds = None
    #: Timed calls (0: rendered once).
    repeat: Annotated[int, Field(ge=0)] | None = None
    #: numba's thread count.
    threads: Annotated[int, Field(ge=1)] | None = None


class MethodsRecord(_Record):
    """``methods``: what rendered it."""

    #: The visibility method asked for.
    visibility: str | None = None
    #: Every shading method the objects use.
    shading: list[str] | None = None
    #: The specular model.
    specular: str | None = None
    #: ``render.backface_culling`` (auto / on / off).
    backface_culling: str | None = None
    #: Samples per pixel.
    samples: Annotated[int, Field(ge=1)] | None = None


class StepRecord(_Record):
    """One of ``plan.steps``: a stage, whether it ran, why."""

    stage: str | None = None
    ran: bool = True
    why: str = ""


class PlanRecord(_Record):
    """``plan``: only its ``steps`` are read."""

    steps: list[StepRecord] = []


class ImageRecord(_Record):
    """``scene.image``: the picture's size (and background, cap)."""

    width: Annotated[int, Field(gt=0)] | None = None
    height: Annotated[int, Field(gt=0)] | None = None
    #: Linear RGB behind every object.
    background: list[float] | None = None
    max_side: Annotated[int, Field(gt=0)] | None = None


class SceneRecord(_Record):
    """``scene``: the validated scene as dumped; only ``image`` is read."""

    image: ImageRecord | None = None


class SweepRecord(_Record):
    """``stats.sweep``: the sweep point the render was (written by ``renderlab sweep``)."""

    point_id: str | None = None
    #: ``path=value`` strings, command-line form.
    overrides: list[str] | None = None
    #: ``{path: value}``.
    choices: dict[str, Any] | None = None


class StatsRecord(_Record):
    """``stats``: the pipeline's counters; only ``sweep`` is read."""

    sweep: SweepRecord | None = None


class FileReadRecord(_Record):
    """One of ``files_read``: a file the render read and the scene field that named it."""

    path: str | None = None
    field: str | None = None


class RunRecord(_Record):
    """``run.json``: a render's record (:func:`renderlab.io.record.run_record`)."""

    #: The scene's name.
    name: str | None = None
    methods: MethodsRecord | None = None
    plan: PlanRecord | None = None
    #: Each stage of the last render call, seconds (with ``write``).
    timings_s: dict[str, Seconds] = {}
    #: Their sum, seconds.
    total_s: Seconds = None
    timing: TimingRecord | None = None
    stats: StatsRecord | None = None
    scene: SceneRecord | None = None
    files_read: list[FileReadRecord] = []


# --------------------------------------------------------------------------- metrics.json
class ImageMetrics(_Record):
    """``image`` (all pixels) and ``image_no_terminator``: the image's error metrics."""

    rmse: Metric = None
    relmse: Metric = None
    psnr: Metric = None
    ssim: Metric = None
    flip: Metric = None
    max_abs_error: Metric = None
    p50_abs_error: Metric = None
    p95_abs_error: Metric = None
    p99_abs_error: Metric = None
    #: Pixels scored.
    pixels: Annotated[int, Field(ge=0)] | None = None


class VisibilityMetrics(_Record):
    """``visibility``: the visible object per pixel against the reference's."""

    #: Fraction of pixels whose visible object differs.
    mismatch_fraction: Metric = None
    #: The same away from the reference's silhouettes.
    mismatch_fraction_interior: Metric = None
    pixels: Annotated[int, Field(ge=0)] | None = None
    mismatch_pixels: Annotated[int, Field(ge=0)] | None = None
    silhouette_pixels: Annotated[int, Field(ge=0)] | None = None


class ReferenceInfo(_Record):
    """``reference``: the reference compared against."""

    hash: str | None = None
    kind: str | None = None
    variant: str | None = None
    spp: Annotated[int, Field(ge=1)] | None = None
    name: str | None = None
    #: RMS of the reference's standard error: the floor below which an RMSE means nothing.
    noise_rmse: Annotated[float, Field(ge=0)] | None = None
    #: The reference folder (read for the page's reference image, only inside the report
    #: and reference folders).
    path: str | None = None


class MetricsRecord(_Record):
    """``compare/metrics.json`` (:func:`renderlab.report.compare.compare`)."""

    image: ImageMetrics | None = None
    image_no_terminator: ImageMetrics | None = None
    visibility: VisibilityMetrics | None = None
    reference: ReferenceInfo | None = None
    #: The error at the top of ``error.png``'s colour map.
    heatmap_vmax: Annotated[float, Field(ge=0)] | None = None

    def gate_input(self) -> dict:
        """What ``check_expectations`` reads: the sections as plain mappings."""
        return self.model_dump(exclude_none=True)


# --------------------------------------------------------------------------- baseline
class BaselineRow(_Record):
    """One of ``results.json``'s ``rows``: what a regression is measured against."""

    scene: str
    point_id: str | None
    #: The reference's noise then.
    noise_rmse: Annotated[float, Field(ge=0)] | None = None
    #: ``{metric: value or null}``.
    metrics: dict[str, Metric] = {}
    #: The warm render's timings.
    render_s: SpreadRecord | None = None
    #: Each stage's timings.
    stages_s: dict[str, SpreadRecord] = {}


class Baseline(_Record):
    """``--baseline``: an earlier report's ``results.json``; only ``rows`` are read."""

    rows: list[BaselineRow]


# --------------------------------------------------------------------------- messages
_PLAIN = re.compile(r"[A-Za-z0-9_.-]{1,60}")


def _where(loc) -> str:
    """``timing.stages.render.median_s``, ``rows[3].scene``; keys that are not plain are
    quoted with their control characters escaped (a key is the file's text too)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
            continue
        part = str(part)
        text = part if _PLAIN.fullmatch(part) else json.dumps(part[:60])
        out += ("." if out else "") + text
    return out or "the file"


def shown(text) -> str:
    """``text`` as it is when printable, else JSON-quoted (a path or key from a file may
    hold terminal control characters)."""
    text = str(text)
    return text if text.isprintable() else json.dumps(text)


#: What a JSON value of each Python type is called in a message.
_KINDS = {type(None): "null", str: "a string", list: "a list", dict: "an object"}


def _found(value) -> str:
    """What kind of JSON value ``value`` is (never the value itself)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (int, float)):
        finite = value == value and abs(value) != float("inf")
        return "a number" if finite else "NaN or inf"
    return _KINDS.get(type(value), type(value).__name__)


_EXPECTED = {"float_type": "a number", "finite_number": "a finite number",
             "int_type": "a whole number", "int_from_float": "a whole number",
             "string_type": "a string", "bool_type": "true or false",
             "list_type": "a list", "dict_type": "an object", "model_type": "an object",
             "model_attributes_type": "an object"}


def _one(err: dict) -> str:
    kind = err.get("type", "")
    where = _where(err.get("loc", ()))
    if kind == "missing":
        return f"{where}: missing"
    if kind in _EXPECTED:
        return f"{where}: expected {_EXPECTED[kind]}, found {_found(err.get('input'))}"
    limits = {"greater_than_equal": "at least", "greater_than": "more than"}
    if kind in limits:
        bound = (err.get("ctx") or {}).get("ge", (err.get("ctx") or {}).get("gt"))
        return f"{where}: expected {limits[kind]} {bound}"
    return f"{where}: {err.get('msg', 'not valid')}"


def problem_text(exc: ValidationError, most: int = 3) -> str:
    """The wrong fields of ``exc`` in words (the first ``most``, and how many more)."""
    errors = exc.errors(include_url=False)
    more = len(errors) - most
    return "; ".join(_one(e) for e in errors[:most]) + (
        f" (and {more} more field(s))" if more > 0 else "")


def _parse(path: Path):
    """``path``'s JSON value, or raise ValueError saying in words why there is none."""
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_RECORD_BYTES + 1)
    except OSError as exc:
        raise ValueError(f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_RECORD_BYTES:
        raise ValueError(f"larger than {MAX_RECORD_BYTES >> 20} MB, more than renderlab "
                         f"writes")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError("not UTF-8 text") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not JSON (line {exc.lineno}, column {exc.colno}: {exc.msg}; "
                         f"truncated or not renderlab's)") from None
    except ValueError:          # an integer of more digits than Python converts
        raise ValueError("not JSON renderlab writes (a number too long)") from None
    except RecursionError:
        raise ValueError("not JSON renderlab writes (nested too deeply)") from None


def read_record(path, model: type[M]) -> tuple[M | None, str | None]:
    """Read and check ``path`` against ``model``.

    Parameters
    ----------
    path : str or Path
        A ``run.json`` or ``metrics.json``.
    model : type
        :class:`RunRecord` or :class:`MetricsRecord`.

    Returns
    -------
    record : model or None
        None when the file is absent or wrong.
    problem : str or None
        When it is there but wrong: one line, ``<file>: <field>: <what is wrong>``,
        without the fix (the caller knows it).
    """
    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return None, None
    name = shown(path)
    if not path.is_file():
        return None, f"{name}: not a regular file"
    try:
        value = _parse(path)
    except ValueError as exc:
        return None, f"{name}: {exc}"
    if not isinstance(value, dict):
        return None, f"{name}: expected a JSON object, found {_found(value)}"
    try:
        return model.model_validate(value), None
    except ValidationError as exc:
        return None, f"{name}: {problem_text(exc)}"


def read_baseline(path) -> Baseline:
    """The ``--baseline`` file checked as :class:`Baseline`.

    Raises
    ------
    BaselineError
        Absent, unreadable, not JSON, or a field of the wrong type: one line naming the
        file and the field.
    """
    path = Path(path)
    if not path.is_file():
        what = "not a file" if path.exists() else "no such file"
        raise BaselineError(f"--baseline {shown(path)}: {what}; {BASELINE_FIX}")
    record, problem = read_record(path, Baseline)
    if record is None:
        raise BaselineError(f"--baseline {problem}; {BASELINE_FIX}")
    return record


def check_baseline(value, name: str = "baseline") -> Baseline:
    """``value`` (a results.json's dict, or a :class:`Baseline`) as a :class:`Baseline`;
    :class:`BaselineError` naming ``name`` and the field when it is not one."""
    if isinstance(value, Baseline):
        return value
    if not isinstance(value, dict):
        raise BaselineError(f"{name}: expected a JSON object, found {_found(value)}; "
                            f"{BASELINE_FIX}")
    try:
        return Baseline.model_validate(value)
    except ValidationError as exc:
        raise BaselineError(f"{name}: {problem_text(exc)}; {BASELINE_FIX}") from None
