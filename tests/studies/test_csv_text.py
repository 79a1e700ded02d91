"""studies.plots.csv_text: the csv module writes the tables, so text cells with a comma, a quote or a line break
read back as one cell, and numbers read back to the same float. (A lone carriage return is not quoted: the
files end lines with "\n", the csv module quotes only the line terminator's characters.)"""

from __future__ import annotations

import csv
import io

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from spr3pin.studies.plots import csv_text


def test_plain_table_text() -> None:
    assert csv_text(["a", "b"], np.array([[1.0, 0.1], [2.5, -3e-20]])) == "a,b\n1.0,0.1\n2.5,-3e-20\n"


@given(st.lists(st.text(alphabet=st.characters(codec="utf-8", exclude_characters="\r"), min_size=1), min_size=1, max_size=4),
       st.lists(st.floats(allow_nan=False), min_size=1, max_size=4))
def test_cells_round_trip(names: list[str], values: list[float]) -> None:
    rows = [[*names, *values]]
    text = csv_text([f"c{i}" for i in range(len(rows[0]))], rows)
    back = list(csv.reader(io.StringIO(text)))
    assert back[1][:len(names)] == names
    assert [float(v) for v in back[1][len(names):]] == values
