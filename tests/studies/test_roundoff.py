"""studies.roundoff: the round-off tests of the reports."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from spr3pin.studies.roundoff import ZERO, negligible, significant


def test_significant_compares_rotations_times_the_length():
    t = np.array([1e-3, 1e-15, 0.0, 1e-6, 1e-20, 0.0])
    assert significant(t, 1.0).tolist() == [True, False, False, True, False, False]
    assert significant(t, 1e-6).tolist() == [True, False, False, False, False, False]  # 1e-12 m against 1e-3 m


def test_negligible_is_against_the_whole_table():
    table = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [1e-15, 2e-15, -1e-3, 1e-14, 0.0, 3e-4], [1e-19] * 6])
    z = negligible(table, 0.1)
    assert not z[0].any()  # exact zeros print as zeros
    assert z[1].tolist() == [True, True, False, True, False, False] and z[2].all()
    assert not negligible(np.zeros((2, 6)), 1.0).any()


@given(scale=st.floats(1e-12, 1e12), length=st.floats(1e-3, 1e3))
def test_the_tests_are_invariant_to_units(scale, length):
    """Scaling every component by one factor changes nothing (round-off is relative)."""
    t = np.array([1.0, 0.5 * ZERO, -2.0, 1e-3, 0.1 * ZERO, 3.0])
    assert np.array_equal(significant(t, length), significant(scale * t, length))
    assert np.array_equal(negligible(t[None], length), negligible(scale * t[None], length))


def test_cells_formats_and_marks():
    from spr3pin.studies.roundoff import cells

    assert cells([1.5, -2e-15, 0.0], [False, True, False]) == f"{1.5:>12.5g}{'~0':>12s}{0.0:>12.5g}"
    assert cells(np.array([[3.14159]]), np.array([[False]]), 11, ".4g") == f"{3.14159:>11.4g}"
