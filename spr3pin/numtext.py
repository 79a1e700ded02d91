"""Two generated texts compared as numbers: the same text between the numbers, and every number equal to the
other to a tolerance relative to the largest magnitude on its line.

A generated file (a URDF, a springs TOML, an MJCF, a docs table) holds floats computed with numpy, Pinocchio
and the BLAS. Their last digits, and remainders such as 1e-18 where a product of rotations means 0, depend on
the CPU and the BLAS kernel (the summation order of a blocked product, fused multiply-adds): the same
generator writes ``6.150000000000001e-11`` on one machine and ``6.15e-11`` on another. A test that compares
such a file as text tests the machine; :func:`difference` compares what the file means.

Tokens: a number is a decimal literal (sign, digits, fraction, exponent) not glued to a letter, digit,
underscore or dot on either side (``limb1_p``, ``spr3pin-springs/1`` and ``v0.1`` stay text, or read the
same number on both sides); everything else, the *skeleton*, must be identical, as must the number of
numbers per line. ``nan``/``inf`` are skeleton.

Tolerance of a number a against b: rtol * s + u, where s = the largest |x| over the numbers of that line in
both texts (a line is one TOML key, one XML element, one table row: related quantities in one unit; s = 0 asks
for equality) and u = one unit in the last significant digit when the writer rounds to ``digits`` (0 for
full-precision ``repr`` text). The default rtol = 1e-12: the files' numbers are a few double-precision
operations away from the data (rotation products, 3x3 to 6x6 matrix products, sums of tens of terms), whose
rounding error is n eps s with eps = 2.2e-16 and n <= ~100, i.e. <= ~2e-14 of the line's scale; the BLAS
kernels measured (SkylakeX, Haswell, Sandybridge, Prescott: ``scripts/numtext_kernels.py``) write the
committed URDF, MJCF, YAML and springs files identically on such lines; the margin is for other CPUs (fused
multiply-adds elsewhere, another summation order). A real change of the data (a parameter, a term, a frame) moves a number by far
more (the inputs carry 2 to 5 significant digits). A remainder (1e-18 beside 1e-6 on the same line) is
compared at its line's scale: that is what makes it a remainder. Numbers written rounded to ``digits``
significant digits may differ by one unit of the last one on two machines (a value at a rounding boundary),
hence u = 10**(floor(log10 max(|a|, |b|)) - digits + 1). A line whose numbers are ill-determined by
construction (a least-squares fit's coefficients: condition number times eps) gets its own rtol by its key
(``rtols={"gravity_rest": ...}``, the TOML key before ``=``), argued where it is used.

TOML texts (``toml=True``): tomli-w writes an array one element per line; a line is then one TOML entry,
its physical lines joined (:func:`entries`), so that the line's scale and the key's rtol are the entry's.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping

KEY = re.compile(r"^\s*([\w.-]+)\s*=")
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])")
RTOL = 1e-12


def split(line: str) -> tuple[list[str], list[float]]:
    """(skeleton pieces, numbers) of one line: ``pieces[k]`` precedes ``numbers[k]``; one more piece ends it."""
    pieces, numbers, at = [], [], 0
    for m in NUMBER.finditer(line):
        pieces.append(line[at:m.start()])
        numbers.append(float(m.group()))
        at = m.end()
    pieces.append(line[at:])
    return pieces, numbers


def entries(text: str, toml: bool = False) -> list[tuple[int, str]]:
    """(first line number, text) of each line of ``text``; with ``toml``, of each TOML entry: a line that
    opens a bracket (outside strings and comments) is joined, with single spaces, to the lines up to the one
    that closes it."""
    out: list[tuple[int, str]] = []
    parts: list[str] = []
    depth = start = 0
    for n, line in enumerate(text.splitlines(), 1):
        if not parts:
            start = n
        parts.append(line.strip() if parts else line)
        if toml:
            depth = _depth_after(line, depth)
        if depth <= 0:
            out.append((start, " ".join(parts)))
            depth, parts = 0, []
    if parts:
        out.append((start, " ".join(parts)))
    return out


def _depth_after(line: str, depth: int) -> int:
    """The bracket depth after a TOML line (basic and literal strings and a comment skipped)."""
    quote = ""
    i = 0
    while i < len(line):
        ch = line[i]
        if quote:
            if ch == "\\" and quote == '"':
                i += 1
            elif ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            break
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        i += 1
    return depth


def _show(line: str, width: int = 160) -> str:
    return line if len(line) <= width else line[:width] + " ..."


def _unit(x: float, y: float, digits: int | None) -> float:
    """One unit in the last of ``digits`` significant digits of the larger of |x|, |y| (0 if digits is None)."""
    m = max(abs(x), abs(y))
    return 0.0 if digits is None or m == 0 else 10.0 ** (math.floor(math.log10(m)) - digits + 1)


def difference(actual: str, expected: str, rtol: float = RTOL, name: str = "text", *, digits: int | None = None,
               rtols: Mapping[str, float] | None = None, toml: bool = False) -> str | None:
    """None if ``actual`` and ``expected`` have the same skeleton and numbers equal to the module's tolerance
    (``rtol`` of their line's scale, plus a unit of the last digit if written to ``digits``; ``rtols``: the rtol
    of the lines with that TOML key; ``toml``: a line is a TOML entry, :func:`entries`); else a message on the
    first difference: the (first) line number, what differs, both lines."""
    a_ent, e_ent = entries(actual, toml), entries(expected, toml)
    a_lines, e_lines = [t for _, t in a_ent], [t for _, t in e_ent]
    for (n, a), (_, e) in zip(a_ent, e_ent):
        if a == e:
            continue
        (ap, an), (ep, en) = split(a), split(e)
        where = f"{name}:{n}"
        both = f"\n  expected: {_show(e)}\n  actual:   {_show(a)}"
        if ap != ep:
            k = next((i for i, (x, y) in enumerate(zip(ap, ep)) if x != y), min(len(ap), len(ep)))
            got, want = (ap[k] if k < len(ap) else "<end>"), (ep[k] if k < len(ep) else "<end>")
            return f"{where}: the text differs (before number {k + 1}: {want!r} expected, {got!r} found){both}"
        scale = max(abs(x) for x in (*an, *en))
        key = KEY.match(e)
        r = (rtols or {}).get(key.group(1), rtol) if key else rtol
        for k, (x, y) in enumerate(zip(an, en)):
            tol = r * scale + _unit(x, y, digits)
            if abs(x - y) > tol:
                return (f"{where}: number {k + 1} is {x!r}, expected {y!r}: |difference| = {abs(x - y):.3g} > {tol:.3g} "
                        f"(= {r:g} x the line's scale {scale:.6g}" + (f" + a unit of digit {digits})" if digits else ")") + both)
    if len(a_lines) != len(e_lines):
        k = min(len(a_lines), len(e_lines))
        n, extra = a_ent[k] if len(a_lines) > len(e_lines) else e_ent[k]
        kind = "an extra line" if len(a_lines) > len(e_lines) else "a missing line"
        return f"{name}:{n}: {kind} ({len(a_lines)} lines, {len(e_lines)} expected): {_show(extra)}"
    return None


def worst(actual: str, expected: str, toml: bool = False) -> float:
    """The largest |a - b| / (line's scale) over the numbers of two texts (0 if none differ; inf if the texts
    differ beyond their numbers): what :func:`difference`'s rtol is measured against (``toml``: as there)."""
    a_lines, e_lines = [t for _, t in entries(actual, toml)], [t for _, t in entries(expected, toml)]
    if len(a_lines) != len(e_lines):
        return float("inf")
    out = 0.0
    for a, e in zip(a_lines, e_lines):
        (ap, an), (ep, en) = split(a), split(e)
        if ap != ep:
            return float("inf")
        scale = max((abs(x) for x in (*an, *en)), default=0.0)
        if scale:
            out = max(out, *(abs(x - y) / scale for x, y in zip(an, en)))
    return out


def assert_same_numbers(actual: str, expected: str, rtol: float = RTOL, name: str = "text", hint: str = "", *,
                        digits: int | None = None, rtols: Mapping[str, float] | None = None, toml: bool = False) -> None:
    """Raise AssertionError with :func:`difference`'s message (and ``hint``, e.g. the command that regenerates
    the file) unless the two texts are the same up to their numbers' last digits."""
    msg = difference(actual, expected, rtol, name, digits=digits, rtols=rtols, toml=toml)
    if msg is not None:
        raise AssertionError(msg + (f"\n{hint}" if hint else ""))
