"""How many numba threads a parallel kernel gets: all of them for real work, one for small.

Starting a parallel region wakes the other threads and waits for the slowest one; on an idle
2-core machine that costs tens of microseconds, on a loaded one a scheduler time slice
(several milliseconds per region). Kernels over fewer than :data:`PARALLEL_MIN` items
(faces, vertices, samples) run on the calling thread instead. No result depends on the
thread count: every parallel loop in renderlab writes disjoint items or adds counts.

Between regions numba's OpenMP threads spin for a while before they sleep, unless the
process starts with ``OMP_WAIT_POLICY=PASSIVE`` in its environment (read when numba starts
its threads); renderlab leaves the environment to its user. On a loaded machine spinning
threads slowed whole renders by 1.5-2x and the llvmpipe frames run beside them.
"""

from __future__ import annotations

from contextlib import contextmanager

import numba

__all__ = ["PARALLEL_MIN", "threads_for"]

#: Below this many items of work a parallel kernel runs on one thread.
PARALLEL_MIN = 50_000


@contextmanager
def threads_for(n: int, minimum: int | None = None):
    """Run the enclosed numba calls on one thread when ``n < minimum``, else on all.

    Parameters
    ----------
    n : int
        Items of work of the enclosed kernels.
    minimum : int, optional
        Default :data:`PARALLEL_MIN` (read at each call, so tests can lower it).
    """
    if n >= (PARALLEL_MIN if minimum is None else minimum):
        yield
        return
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(before)
