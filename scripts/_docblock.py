"""The one splice of a generated block into a markdown file, for the scripts that write part of a doc.

A block is the text between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``, each marker on its own line:
the file holds ``<!-- NAME:begin -->\\nBODY\\n<!-- NAME:end -->`` and a script rewrites BODY (``--write MD``)
or compares it with what it computes (``--check MD``: as numbers with :func:`spr3pin.numtext.difference`, or
exactly). Not a module of the package: scripts import it as ``_docblock``
(``python scripts/X.py`` puts scripts/ first on the path; ``tests/scripts.py`` does the same for the tests).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

from spr3pin.io import write_text_atomic
from spr3pin.numtext import difference


class NoBlock(ValueError):
    """The text has no well-formed NAME block (a marker missing, twice, or the end before the begin)."""


def markers(name: str) -> tuple[str, str]:
    """The begin and end markers of block NAME."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def _span(text: str, name: str) -> tuple[int, int]:
    """Where the body of block NAME starts and ends in text (the markers' framing newlines excluded)."""
    begin, end = markers(name)
    if text.count(begin) != 1 or text.count(end) != 1:
        raise NoBlock(f"no single {begin} ... {end} block")
    i, j = text.index(begin) + len(begin), text.index(end)
    if j < i:
        raise NoBlock(f"{end} comes before {begin}")
    if text.startswith("\n", i):
        i += 1
    if j > i and text[j - 1] == "\n":
        j -= 1
    return i, j


def block(text: str, name: str) -> str:
    """The body of block NAME of text: what :func:`replace` put there."""
    i, j = _span(text, name)
    return text[i:j]


def replace(text: str, name: str, body: str) -> str:
    """text with the body of block NAME replaced by body (the markers kept, each on its own line)."""
    begin, end = markers(name)
    _span(text, name)
    head, rest = text.split(begin, 1)
    return f"{head}{begin}\n{body}\n{end}{rest.split(end, 1)[1]}"


def _read(path: Path, name: str) -> str:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise SystemExit(f"{path}: {err.strerror or err}") from None
    try:
        _span(text, name)
    except NoBlock as err:
        raise SystemExit(f"{path}: {err}") from None
    return text


def write(path: Path | str, name: str, body: str) -> None:
    """Replace the body of block NAME of the markdown file path (atomically; SystemExit if it has no such block)."""
    path = Path(path)
    write_text_atomic(path, replace(_read(path, name), name, body))


def check(path: Path | str, name: str, body: str, *, digits: int | None = None, exact: bool = False,
          normalise: Callable[[str], str] | None = None) -> int:
    """0 if block NAME of path is body, else 1 after a message on stderr saying where they first differ.

    Compared as numbers (spr3pin.numtext.difference: the same text between the numbers, the numbers equal to its
    tolerance, plus a unit of the last digit if they are written to ``digits`` significant digits: a rounding
    boundary may fall either way), or with ``exact`` as text. ``normalise``: applied to both sides first."""
    path = Path(path)
    current = block(_read(path, name), name)
    new, old = (body, current) if normalise is None else (normalise(body), normalise(current))
    if exact:
        msg = None if new == old else _first_difference(new, old)
    else:
        msg = difference(new, old, name=f"{path} {name}", digits=digits)
    if msg is None:
        return 0
    print(f"{path}: the {name} block differs from what {Path(sys.argv[0]).name} computes: {msg}", file=sys.stderr)
    return 1


def _first_difference(new: str, old: str) -> str:
    a, b = new.splitlines(), old.splitlines()
    for k, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return f"line {k + 1} of the block is {y!r}, the script's is {x!r}"
    return f"the block has {len(b)} lines, the script's {len(a)}"


def add_arguments(ap: argparse.ArgumentParser, name: str, also: str = "") -> None:
    """``--write MD`` and ``--check MD`` (one or the other) for block NAME; ``also``: what --write does besides."""
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--write", metavar="MD", help=f"replace the {name} block of this markdown file{also}")
    g.add_argument("--check", metavar="MD", help=f"exit 1 if the {name} block of this markdown file differs")


def finish(args: argparse.Namespace, name: str, body: str, *, digits: int | None = None, exact: bool = False,
           normalise: Callable[[str], str] | None = None) -> int:
    """What :func:`add_arguments`' options ask: check (as :func:`check`), write, or (neither) print body; the
    exit status."""
    if args.check:
        return check(args.check, name, body, digits=digits, exact=exact, normalise=normalise)
    if args.write:
        write(args.write, name, body)
    else:
        print(body)
    return 0
