"""spr3pin.io.toml_string, the one TOML basic-string writer of the springs and parameter files: any text reads back
as itself through tomllib (quotes, backslashes, control characters, DEL, non-ASCII), and a plain name is written as
the quoted name (the generated files keep their text)."""

from __future__ import annotations

import tomllib
from hypothesis import given
from hypothesis import strategies as st

from spr3pin.io import toml_string


@given(st.text(alphabet=st.characters(codec="utf-8")))
def test_any_text_round_trips(text: str) -> None:
    assert tomllib.loads(f"k = {toml_string(text)}\n")["k"] == text
    assert tomllib.loads(f"{toml_string(text)} = 1\n") == {text: 1}  # as a quoted key too


def test_escapes() -> None:
    assert toml_string("limb1_p") == '"limb1_p"'
    assert toml_string('a"b\\c') == '"a\\"b\\\\c"'
    assert toml_string("\t\n\x00\x7f é") == '"\\t\\n\\u0000\\u007F é"'
