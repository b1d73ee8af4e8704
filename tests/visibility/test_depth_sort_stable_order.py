"""Sorting by decreasing depth (``kernel._stable_argsort_desc``) is stable: the order of
``np.argsort(-a, kind="mergesort")``, ties kept in index order, ``-0.0`` equal to ``0.0``,
infinities at the ends."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from renderlab.visibility.depth_sort.kernel import _stable_argsort_desc
from tests.helpers import examples_in_suite

# few distinct values (many ties), both zeros, infinities, tiny and huge magnitudes
_VALUES = st.one_of(st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, np.inf, -np.inf, 5e-324,
                                     -5e-324, 1e308, -1e308]),
                    st.floats(allow_nan=False, allow_infinity=False))


@settings(max_examples=examples_in_suite(300), deadline=None)
@given(st.lists(_VALUES, max_size=300))
def test_decreasing_order_keeps_ties_in_index_order(values):
    a = np.array(values, np.float64)
    got = _stable_argsort_desc(a)
    assert got.dtype == np.int64
    assert np.array_equal(got, np.argsort(-a, kind="mergesort"))


def test_decreasing_order_of_many_depths():
    rng = np.random.default_rng(7)
    a = np.concatenate([rng.random(50_000), np.round(rng.random(50_000), 3)])  # ties
    rng.shuffle(a)
    assert np.array_equal(_stable_argsort_desc(a), np.argsort(-a, kind="mergesort"))
