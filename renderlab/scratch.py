"""Large scratch buffers kept across renders, so a render does not fault in fresh pages.

glibc serves allocations above its mmap threshold (at most 32 MiB) with fresh pages from
the kernel and returns them at ``free``; every render at 2048^2 and above then pays the
first touch (page faults and zeroing) of each full-size temporary again. A buffer leased
from :data:`POOL` comes back warm from an earlier render of the same shape.

Two ways out of the pool:

* :meth:`ScratchPool.lease` for buffers that never leave the render: the lessee's until
  the ``with`` block ends, then back to the pool, to be overwritten by the next render;
* :meth:`ScratchPool.lend` for buffers that are returned to the caller (the Result's
  images, the FragmentBuffer): the memory goes back to the pool only when the last array
  using it is garbage (a view or a ``np.asarray`` of it keeps it), so a Result someone
  holds is never overwritten; a render after the previous Result was dropped reuses its
  pages.
"""

from __future__ import annotations

import ctypes
import threading
import weakref
from collections import OrderedDict
from contextlib import contextmanager

import numpy as np

__all__ = ["ScratchPool", "POOL", "MIN_BYTES"]

#: Smaller buffers are not pooled: malloc's heap reuses them already.
MIN_BYTES = 1 << 20


class ScratchPool:
    """Free buffers keyed by (shape, dtype), at most ``max_bytes`` held between leases.

    Parameters
    ----------
    max_bytes : int
        Held free buffers beyond this are dropped, least recently returned first.
    """

    def __init__(self, max_bytes: int):
        self.max_bytes = int(max_bytes)
        self._free: OrderedDict = OrderedDict()  # (shape, dtype str) -> list of arrays
        self._held = 0
        # re-entrant: a lent buffer can come back from a garbage collection that runs
        # while this thread is inside take or give
        self._lock = threading.RLock()

    @property
    def held_bytes(self) -> int:
        """Bytes of the free buffers the pool holds now."""
        return self._held

    def take(self, shape, dtype) -> np.ndarray:
        """An uninitialized C-contiguous array, the caller's alone until :meth:`give`."""
        shape = tuple(int(n) for n in shape)
        dtype = np.dtype(dtype)
        key = (shape, dtype.str)
        with self._lock:
            free = self._free.get(key)
            if free:
                a = free.pop()
                self._held -= a.nbytes
                if not free:
                    del self._free[key]
                return a
        return np.empty(shape, dtype)

    def give(self, *arrays) -> None:
        """Return buffers from :meth:`take`; the caller must hold no view of them."""
        with self._lock:
            for a in arrays:
                if a.nbytes < MIN_BYTES or a.nbytes > self.max_bytes:
                    continue
                key = (a.shape, a.dtype.str)
                self._free.setdefault(key, []).append(a)
                self._free.move_to_end(key)
                self._held += a.nbytes
            while self._held > self.max_bytes:
                key, free = next(iter(self._free.items()))
                self._held -= free.pop(0).nbytes
                if not free:
                    del self._free[key]

    def lend(self, shape, dtype) -> np.ndarray:
        """An uninitialized C-contiguous array that may leave the render.

        Its memory returns to the pool when no array using it is left: the array is a view
        of a holder object (``np.frombuffer`` over a ctypes view of the pooled buffer) that
        every view of it keeps alive, and the holder's finalizer gives the buffer back.
        """
        storage = self.take(shape, dtype)
        if storage.nbytes < MIN_BYTES or storage.nbytes > self.max_bytes:
            return storage
        holder = (ctypes.c_byte * storage.nbytes).from_buffer(storage.reshape(-1).view(np.uint8))
        weakref.finalize(holder, self.give, storage).atexit = False
        return np.frombuffer(holder, storage.dtype).reshape(storage.shape)

    @contextmanager
    def lease(self, *specs):
        """``with POOL.lease(((h, w), np.int32), ...) as (a, ...)``: buffers for the block.

        Parameters
        ----------
        *specs : (shape, dtype)

        Yields
        ------
        tuple of np.ndarray
            Uninitialized, one per spec; back to the pool when the block ends.
        """
        arrays = tuple(self.take(shape, dtype) for shape, dtype in specs)
        try:
            yield arrays
        finally:
            self.give(*arrays)

    def clear(self) -> None:
        """Drop every free buffer (their memory goes back to the system)."""
        with self._lock:
            self._free.clear()
            self._held = 0


#: The process's pool; 512 MiB covers the A-buffer's per-layer buffers of a few layers at
#: 2048^2 with 4 samples.
POOL = ScratchPool(512 << 20)
