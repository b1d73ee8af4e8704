"""The physical limit of a frame: what the memory and the arithmetic units must do at least.

A frame of the depth buffer + Phong must at least write its frame buffers once (the bytes
``frame_bytes`` counts: the fragment buffer and the image, alpha, depth and object id) and
evaluate the lighting model once per lit sample. At this machine's measured memory
bandwidth (:func:`machine`: a large array copy, read + write) and its measured arithmetic
peak on every core (a float32 matrix product through numpy's BLAS, the best the cores do),
the frame cannot take less than the larger of the two times (:func:`limit_ms`).

Flops per lit sample, counted from the shader in ``benchmarks/llvmpipe.py`` (an add, a
multiply, a compare, a reciprocal or square root each 1; ``pow`` as 4):
normalize N (9), the view vector (12), the output (12): :data:`FLOPS_PER_SAMPLE`; for each
light: L and N.L (17), attenuation (5), the diffuse sum (6), R, R.V and the power (17), the
specular sum (6): :data:`FLOPS_PER_LIGHT`.

    python -m benchmarks.physical_limit      # prints this machine's figures
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["FLOPS_PER_SAMPLE", "FLOPS_PER_LIGHT", "machine", "limit_ms"]

FLOPS_PER_SAMPLE = 9 + 12 + 12
FLOPS_PER_LIGHT = 17 + 5 + 6 + 17 + 6


def _best(fn, repeat: int) -> float:
    """The shortest of ``repeat`` timed calls, in seconds (after one untimed)."""
    from renderlab.timing import measure

    return measure(fn, repeat=repeat)[1].min


def machine(repeat: int = 5) -> dict:
    """This machine's memory bandwidth and float32 peak, measured now.

    Returns
    -------
    dict
        ``bandwidth_gbs`` (bytes read + written per second by a 256 MiB copy, / 1e9),
        ``gflops`` (a 2048^2 float32 matrix product, 2 n^3 flops, / 1e9), ``cores``.
        The best of ``repeat`` runs each: a limit is what the machine can do.
    """
    n = 64 * 2 ** 20                       # float32: 256 MiB
    src = np.ones(n, np.float32)
    dst = np.empty_like(src)
    copy = _best(lambda: np.copyto(dst, src), repeat)
    a = np.random.default_rng(0).random((2048, 2048), dtype=np.float32)
    mm = _best(lambda: a @ a, repeat)
    return {"bandwidth_gbs": 2 * src.nbytes / copy / 1e9, "gflops": 2 * 2048 ** 3 / mm / 1e9,
            "cores": os.cpu_count()}


def limit_ms(frame_bytes: int, lit_samples: int, lights: int, mach: dict) -> dict:
    """The frame's physical limit: ``{"memory_ms", "compute_ms", "limit_ms"}``.

    Parameters
    ----------
    frame_bytes : int
        Bytes the frame buffers hold (each written once at least).
    lit_samples : int
        Samples the lighting model is evaluated at (covered samples).
    lights : int
        Point and parallel lights.
    mach : dict
        :func:`machine`.
    """
    memory = frame_bytes / (mach["bandwidth_gbs"] * 1e9) * 1e3
    flops = lit_samples * (FLOPS_PER_SAMPLE + FLOPS_PER_LIGHT * lights)
    compute = flops / (mach["gflops"] * 1e9) * 1e3
    return {"memory_ms": memory, "compute_ms": compute, "limit_ms": max(memory, compute)}


if __name__ == "__main__":
    m = machine()
    print(f"memory {m['bandwidth_gbs']:.1f} GB/s (copy, read + write), float32 "
          f"{m['gflops']:.1f} GFLOP/s (matrix product), {m['cores']} cores")
