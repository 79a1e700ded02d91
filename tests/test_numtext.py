"""spr3pin.numtext: generated texts compared as numbers. It passes the last-digit noise of another CPU and
fails on a real change of a number, on a change of the text between the numbers and on a line added or lost."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from spr3pin.numtext import assert_same_numbers, difference, entries, split, worst

TOML = """format = "spr3pin-springs/1"
[[spring]]
name = "lumped/limb1"  # S joint, revolute 3: Tables 3-4 in {R_3,1}
point_compliance = [[3.045e-09, 6.150000000000001e-11, 4.72e-11], [6.150000000000001e-11, 2.678e-09, 0.0]]
gravity_rest = [[0.0, 2.6048754672436544e-18], [0.0, -4.581840383988989e-06]]
"""
URDF = '<origin xyz="0.1 -0.2 1.42" rpy="1.57079632679 1.23869687984 3.14159265359"/>\n<mass value="12.5"/>\n'


def test_the_same_text_is_the_same():
    assert difference(TOML, TOML) is None
    assert difference(URDF, URDF, digits=12) is None
    assert_same_numbers(TOML, TOML)


def test_tokens():
    pieces, numbers = split('name = "limb1_p"  xyz="0 -1e-18 2.5" v0.1 3-SPR {R_3,1}')
    assert numbers == [0.0, -1e-18, 2.5, 3.0, 1.0]  # limb1_p, v0.1 and R_3 are text; "-" of 3-SPR too
    assert pieces[0] == 'name = "limb1_p"  xyz="' and pieces[-1] == "}"


def test_last_digits_and_remainders_pass():
    """The differences issue 19 saw: last digits of repr, and a 1e-18 remainder beside 1e-6."""
    other = (TOML.replace("6.150000000000001e-11", "6.15e-11").replace("2.6048754672436544e-18", "3.9e-18")
             .replace("0.0]]\ngravity", "-1.2e-21]]\ngravity"))
    assert other != TOML
    assert difference(other, TOML) is None
    assert 0 < worst(other, TOML) < 1e-12


def test_a_real_change_of_a_number_fails_with_where_and_how_much():
    other = TOML.replace("2.678e-09", "2.679e-09")
    msg = difference(other, TOML, name="x.toml")
    assert msg is not None and msg.startswith("x.toml:4: number 5 is 2.679e-09, expected 2.678e-09")
    assert "1e-12 x the line's scale 3.045e-09" in msg and "expected: point_compliance" in msg
    with pytest.raises(AssertionError, match="rerun the generator"):
        assert_same_numbers(other, TOML, hint="rerun the generator")


def test_a_change_just_beyond_the_tolerance_fails_and_just_within_passes():
    line = "m = [1.0, {}]\n"
    assert difference(line.format(repr(0.5 + 0.9e-12)), line.format("0.5")) is None
    assert difference(line.format(repr(0.5 + 1.1e-12)), line.format("0.5")) is not None
    assert difference(line.format("0.0"), line.format("1.1e-12")) is not None  # 1.1e-12 of the scale 1: not noise


def test_a_remainder_at_its_own_scale_is_a_change():
    """Alone on its line a small number is compared at its own scale: 1e-18 against 0 is then a change."""
    assert difference("a = 1e-18\n", "a = 0.0\n") is not None
    assert difference("a = 0.0\n", "a = 0\n") is None  # both zero: the same number written two ways


def test_the_text_between_the_numbers_must_be_identical():
    for other in (TOML.replace("limb1", "limb2"), TOML.replace("point_compliance", "point_complaince"),
                  TOML.replace("[[3.045e-09, ", "[[3.045e-09, 1.0, "), URDF.replace('rpy="', 'rpy ="')):
        msg = difference(other, TOML if "spring" in other else URDF)
        assert msg is not None and "the text differs" in msg, other


def test_lines_added_or_lost():
    assert "an extra line" in difference(TOML + "x = 1\n", TOML)
    assert "a missing line" in difference(TOML.rsplit("\n", 2)[0] + "\n", TOML)


def test_digits_allow_one_unit_of_the_last_written_digit():
    """Written to 12 significant digits, a value at a rounding boundary comes out one unit of the 12th digit
    apart on two machines; two units is a change."""
    a, one, two = "x = 0.1 1.23869687984\n", "x = 0.1 1.23869687985\n", "x = 0.1 1.23869687986\n"
    assert difference(one, a) is not None  # 1e-11 of the line's scale: beyond rtol alone
    assert difference(one, a, digits=12) is None
    assert difference(two, a, digits=12) is not None


def test_a_key_gets_its_own_tolerance():
    other = TOML.replace("-4.581840383988989e-06", "-4.5818403839e-06")  # 2e-12 of the line's scale
    assert difference(other, TOML) is not None
    assert difference(other, TOML, rtols={"gravity_rest": 1e-9}) is None
    assert difference(other, TOML, rtols={"point_compliance": 1e-9}) is not None


@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False).filter(lambda v: abs(v) > 1e-3), min_size=1, max_size=6),
       st.floats(2e-12, 1.0))
def test_any_relative_change_beyond_rtol_of_the_largest_is_found(values, change):
    """hypothesis: moving the largest entry of a line by more than rtol of itself is always reported, and
    moving any entry by 1e-13 of the largest never is."""
    k = max(range(len(values)), key=lambda i: abs(values[i]))
    line = "v = [" + ", ".join(repr(v) for v in values) + "]\n"
    moved = values.copy()
    moved[k] = values[k] * (1 + change)
    assert difference("v = [" + ", ".join(repr(v) for v in moved) + "]\n", line) is not None
    scale = max(abs(v) for v in values)
    noisy = [v + 1e-13 * scale for v in values]
    assert difference("v = [" + ", ".join(repr(v) for v in noisy) + "]\n", line) is None


def test_toml_entries_join_an_array_written_one_element_per_line():
    text = 'a = [\n    1.0,\n    "x]#",  # ] in a comment\n    [\n        2.0,\n    ],\n]\n[[s]]\nb = 3.0\n'
    assert entries(text, toml=True) == [(1, 'a = [ 1.0, "x]#",  # ] in a comment [ 2.0, ], ]'), (8, "[[s]]"), (9, "b = 3.0")]
    assert len(entries(text)) == 9  # without toml: the physical lines


def test_toml_entry_scale_and_key_rtol_are_the_entries():
    """A remainder beside a large number of the same array is compared at the array's scale, and the key's
    rtol applies to its continuation lines: as if the array were on one line."""
    a, e = "m = [\n    1.0,\n    1e-18,\n]\n", "m = [\n    1.0,\n    2e-18,\n]\n"
    assert difference(a, e, toml=True) is None
    assert difference(a, e) is not None  # line by line 1e-18 against 2e-18 differs
    f, g = "g = [\n    1.0,\n    2.0,\n]\n", "g = [\n    1.0,\n    2.000001,\n]\n"
    assert difference(f, g, toml=True) is not None and difference(f, g, toml=True, rtols={"g": 1e-5}) is None
    assert (difference(f, g, name="t", toml=True) or "").startswith("t:1: number 2")  # the entry's first line
