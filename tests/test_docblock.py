"""scripts/_docblock.py, the one splice of a generated block into a markdown file: what it writes is what it
reads back, it leaves the rest of the file alone, every block of the docs round-trips byte for byte, and the
scripts that use it load (tests/scripts.py) and run from another directory."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from .scripts import SCRIPTS, load_script

ROOT = Path(__file__).resolve().parents[1]
db = load_script("_docblock")
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"^<!-- ([\w-]+):begin -->$", re.MULTILINE)  # a block's marker stands on its own line
#: the scripts that splice a block with _docblock
USERS = ("benchmark", "fe_machines", "identify_coverage", "identify_example", "identify_machine_example", "make_maps",
         "modes", "robot_studies", "table7", "table8")

prose = st.text(st.characters(blacklist_characters="<>", blacklist_categories=("Cs",)), max_size=60)


@given(head=prose, old=prose, new=prose, tail=prose)
def test_replace_then_block_gives_the_body_and_keeps_the_rest(head, old, new, tail):
    begin, end = db.markers("x")
    text = f"{head}{begin}\n{old}\n{end}{tail}"
    assert db.block(text, "x") == old
    out = db.replace(text, "x", new)
    assert db.block(out, "x") == new
    assert out == f"{head}{begin}\n{new}\n{end}{tail}"
    assert db.replace(out, "x", old) == text


def test_only_the_named_block_changes():
    text = "a\n<!-- one:begin -->\n1\n<!-- one:end -->\nb\n<!-- two:begin -->\n2\n<!-- two:end -->\nc\n"
    out = db.replace(text, "two", "22\n222")
    assert out == "a\n<!-- one:begin -->\n1\n<!-- one:end -->\nb\n<!-- two:begin -->\n22\n222\n<!-- two:end -->\nc\n"
    assert db.block(out, "one") == "1"


@pytest.mark.parametrize("text", ["no markers", "<!-- x:begin -->\nbody", "body\n<!-- x:end -->",
                                  "<!-- x:end -->\n<!-- x:begin -->",
                                  "<!-- x:begin -->\n1\n<!-- x:end -->\n<!-- x:begin -->\n2\n<!-- x:end -->"])
def test_a_missing_misordered_or_doubled_block_is_refused(text):
    with pytest.raises(db.NoBlock):
        db.replace(text, "x", "new")
    with pytest.raises(db.NoBlock):
        db.block(text, "x")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_block_of_the_docs_round_trips(doc):
    """What a script writes with its body is the file as it stands: the splice of before, byte for byte."""
    text = doc.read_text(encoding="utf-8")
    for name in MARKER.findall(text):
        assert db.replace(text, name, db.block(text, name)) == text, name


def test_every_block_of_the_docs_has_a_script_that_names_it():
    names = {n for doc in DOCS for n in MARKER.findall(doc.read_text(encoding="utf-8"))}
    source = "\n".join((SCRIPTS / f"{s}.py").read_text(encoding="utf-8") for s in USERS)
    assert names and all(f'"{n}"' in source for n in names), names


def test_write_and_check(tmp_path, capsys):
    md = tmp_path / "doc.md"
    md.write_text("# t\n<!-- t:begin -->\n| a | 1.00 |\n<!-- t:end -->\nend\n", encoding="utf-8")
    assert db.check(md, "t", "| a | 1.00 |") == 0
    assert db.check(md, "t", "| a | 1.0000000000001 |") == 0  # as numbers, to numtext's tolerance
    assert db.check(md, "t", "| a | 1.0000000000001 |", exact=True) == 1
    assert db.check(md, "t", "| a | 1.01 |") == 1
    assert "the t block differs" in capsys.readouterr().err
    db.write(md, "t", "| a | 2.00 |")
    assert md.read_text(encoding="utf-8") == "# t\n<!-- t:begin -->\n| a | 2.00 |\n<!-- t:end -->\nend\n"
    with pytest.raises(SystemExit, match="no single <!-- u:begin -->"):
        db.write(md, "u", "x")


def test_the_scripts_that_use_it_load_through_load_script():
    """In a fresh interpreter (some scripts set environment variables when loaded)."""
    code = ("import sys; sys.path.insert(0, sys.argv[1]); from tests.scripts import load_script\n"
            "for n in sys.argv[2:]: print(n, load_script(n)._docblock.__file__)")
    r = subprocess.run([sys.executable, "-c", code, str(ROOT), *USERS], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split() == [w for n in USERS for w in (n, str(SCRIPTS / "_docblock.py"))]


def test_a_script_finds_it_from_another_directory(tmp_path):
    """``python scripts/table7.py --check`` with the cwd elsewhere and no PYTHONPATH to scripts/."""
    r = subprocess.run([sys.executable, str(SCRIPTS / "table7.py"), "--check"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
