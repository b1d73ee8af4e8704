"""The scratch pool never hands one buffer to two holders, reuses what comes back, and
keeps no more than its limit."""

import numpy as np

from renderlab.scratch import MIN_BYTES, ScratchPool


def test_leased_buffers_are_distinct_and_come_back():
    pool = ScratchPool(64 * MIN_BYTES)
    shape = (MIN_BYTES // 4,)
    with pool.lease((shape, np.float32), (shape, np.float32)) as (a, b):
        assert not np.shares_memory(a, b)
        c = pool.take(shape, np.float32)          # a third holder while both are out
        assert not np.shares_memory(c, a) and not np.shares_memory(c, b)
        pool.give(c)
    assert pool.held_bytes == 3 * a.nbytes
    again = pool.take(shape, np.float32)
    assert any(again is x for x in (a, b, c))
    other = pool.take(shape, np.int32)            # another dtype: not one of those
    assert not any(np.shares_memory(other, x) for x in (a, b, c))


def test_limit_drops_the_least_recently_returned():
    pool = ScratchPool(2 * MIN_BYTES)
    first = pool.take((MIN_BYTES,), np.uint8)
    second = pool.take((MIN_BYTES,), np.uint8)
    third = pool.take((MIN_BYTES // 2, 2), np.uint8)
    pool.give(first)
    pool.give(second)
    pool.give(third)
    assert pool.held_bytes <= 2 * MIN_BYTES
    kept = [pool.take((MIN_BYTES,), np.uint8), pool.take((MIN_BYTES // 2, 2), np.uint8)]
    assert kept[0] is second and kept[1] is third
    small = pool.take((16,), np.uint8)
    pool.give(small)                                # below MIN_BYTES: not kept
    assert pool.held_bytes == 0


def test_a_lent_buffer_comes_back_only_when_no_array_uses_it():
    pool = ScratchPool(64 * MIN_BYTES)
    a = pool.lend((512, 1024), np.float32)
    a[:] = 1.0
    view = a[3:9, 5]
    del a
    assert pool.held_bytes == 0                  # the view still uses the memory
    again = pool.lend((512, 1024), np.float32)   # so this is other memory
    assert not np.shares_memory(again, view)
    again[:] = 2.0
    np.testing.assert_array_equal(view, 1.0)
    nbytes = again.nbytes
    del view
    assert pool.held_bytes == nbytes
