"""One timing discipline for every figure renderlab prints: warm, repeated, median and range.

Every time renderlab reports (``make bench``, ``renderlab report``, sweeps, batches, the lab)
comes from here, measured the same way:

1. the process is warmed: one untimed call first (numba's kernels loaded, the geometry
   built or found in the cache, the heap grown); its time is kept apart as ``first_s``,
   never mixed with the others;
2. then ``repeat`` timed calls (default :data:`DEFAULT_REPEAT`), reported as their median
   with the minimum and maximum (:class:`Spread`);
3. a render's time is the :func:`renderlab.render` call alone (:func:`renderlab.pipeline.time_render`):
   no file is written inside it. Writing the files is its own figure (:func:`time_call` around ``write_outputs``).

The figures are JSON-ready (:meth:`RenderTiming.as_dict`, ``run.json``'s ``timing``) and
read back with :meth:`Spread.from_dict`.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["DEFAULT_REPEAT", "STAGE_ORDER", "Spread", "RenderTiming", "measure", "time_call",
           "threads", "in_pipeline_order"]

#: Timed repeats after the warm-up call, unless told otherwise (``--repeat``).
DEFAULT_REPEAT = 5

#: The pipeline's stages in the order they run (``pipeline.render``), then writing.
STAGE_ORDER = ("plan", "geometry", "camera", "frustum", "backface", "visibility", "lights",
               "shading", "composite", "depth_cue", "write")


def in_pipeline_order(names) -> list:
    """``names`` (stage names) sorted as the pipeline runs them; unknown names last."""
    rank = {n: k for k, n in enumerate(STAGE_ORDER)}
    return sorted(set(names), key=lambda n: (rank.get(n, len(rank)), n))


@dataclass(frozen=True)
class Spread:
    """Repeated timings of one thing, in seconds.

    Attributes
    ----------
    samples : tuple of float
        Each timed call, in order (at least one).
    """

    samples: tuple

    def __post_init__(self):
        if not self.samples:
            raise ValueError("Spread needs at least one sample")

    @property
    def median(self) -> float:
        return float(statistics.median(self.samples))

    @property
    def min(self) -> float:
        return float(min(self.samples))

    @property
    def max(self) -> float:
        return float(max(self.samples))

    @property
    def n(self) -> int:
        return len(self.samples)

    def as_dict(self) -> dict:
        """``{"median_s", "min_s", "max_s", "n", "samples_s"}``."""
        return {"median_s": round(self.median, 9), "min_s": round(self.min, 9),
                "max_s": round(self.max, 9), "n": self.n,
                "samples_s": [round(float(s), 9) for s in self.samples]}

    @classmethod
    def from_dict(cls, d) -> "Spread | None":
        """The Spread of :meth:`as_dict`'s output; None for anything else (a report reads
        files it did not write: a wrong type is no figure, never a crash)."""
        if not isinstance(d, dict):
            return None
        samples = d.get("samples_s")
        if not isinstance(samples, list) or not samples:
            med = d.get("median_s")
            samples = [med] if _is_time(med) else []
        samples = [float(s) for s in samples if _is_time(s)]
        return cls(tuple(samples)) if samples else None


def _is_time(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v < float("inf")


def measure(fn: Callable[[], object], repeat: int = DEFAULT_REPEAT, warmup: int = 1,
            between: Callable[[], None] | None = None) -> tuple[object, Spread, float | None]:
    """Call ``fn`` ``warmup`` times untimed, then ``repeat`` times timed.

    Parameters
    ----------
    fn : callable()
    repeat : int
        Timed calls (at least 1).
    warmup : int
        Untimed calls before them (0: the first timed call is also the first call).
    between : callable(), optional
        Called after each timed call, outside the timing (``make bench`` draws one llvmpipe
        frame there, so both see the same machine load).

    Returns
    -------
    value
        The last call's return value.
    spread : Spread
        The timed calls.
    first_s : float or None
        The first warm-up call's seconds (None without warm-up).
    """
    if repeat < 1:
        raise ValueError(f"repeat must be at least 1, not {repeat}")
    first = None
    value = None
    for k in range(warmup):
        t0 = time.perf_counter()
        value = fn()
        if k == 0:
            first = time.perf_counter() - t0
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        samples.append(time.perf_counter() - t0)
        if between is not None:
            between()
    return value, Spread(tuple(samples)), first


def time_call(fn: Callable[[], object]) -> tuple[object, float]:
    """(``fn()``, its seconds): one call, for what is done once (writing the files)."""
    t0 = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - t0


def threads() -> int:
    """The threads numba's parallel kernels use in this process."""
    try:
        import numba

        return int(numba.get_num_threads())
    except Exception:  # noqa: BLE001 - no numba, no threads to report
        return 1


@dataclass(frozen=True)
class RenderTiming:
    """How long a render took, measured warm.

    Attributes
    ----------
    render : Spread or None
        The whole :func:`renderlab.render` call, files not written; None when the render
        ran once only (``repeat=0``).
    stages : dict of str to Spread
        Each pipeline stage over the same calls, in pipeline order.
    first_s : float
        The first call (the warm-up): kernels loaded, geometry built. Never plotted.
    write_s : float or None
        Writing the image files and ``run.json`` once, when the caller timed it.
    threads : int
        numba's thread count in the process.
    """

    render: Spread | None
    stages: dict = field(default_factory=dict)
    first_s: float = 0.0
    write_s: float | None = None
    threads: int = 1

    def with_write(self, seconds: float) -> "RenderTiming":
        return RenderTiming(self.render, self.stages, self.first_s, seconds, self.threads)

    def as_dict(self) -> dict:
        """``run.json``'s ``timing``: ``render`` and each of ``stages`` as
        :meth:`Spread.as_dict`, ``first_s``, ``write_s``, ``repeat``, ``threads``, and
        ``what``: a sentence saying how it was measured."""
        n = self.render.n if self.render else 0
        return {"what": (f"median, min and max of {n} renderlab.render calls after an "
                         "untimed first one, in one process; files not written (write_s: "
                         "the files, once)") if n else
                        "one renderlab.render call, not repeated (first_s); files not written",
                "render": self.render.as_dict() if self.render else None,
                "stages": {k: v.as_dict() for k, v in self.stages.items()},
                "first_s": round(self.first_s, 9),
                "write_s": None if self.write_s is None else round(self.write_s, 9),
                "repeat": n, "threads": self.threads}
