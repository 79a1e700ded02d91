"""Print the reproduced Table 7 as the markdown table that README.md quotes.

    python scripts/table7.py            # print
    python scripts/table7.py --check    # exit 1 if README.md's table differs (as numbers: spr3pin.numtext)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import _docblock

from spr3pin.paper.reproduce import reproduce
from spr3pin.spr3.params import paper_params


def markdown() -> str:
    res = reproduce(paper_params())
    lines = ["| row | component | paper | spr3pin | difference | completed | difference |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for r in res["table7"]:
        name = f"**{r['component']}**" if r["dominant"] else r["component"]
        lines.append(f"| {r['row']} | {name} | {r['paper']:.5g} | {r['computed']:.5g} | {r['relative_error']:+.1%} "
                     f"| {r['completed']:.5g} | {r['completed_relative_error']:+.1%} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the table in README.md")
    args = ap.parse_args()
    table = markdown()
    if not args.check:
        print(table)
        return 0
    # as numbers (spr3pin.numtext), 5 significant digits written: a rounding boundary may fall either way
    return _docblock.check(Path(__file__).resolve().parents[1] / "README.md", "table7", table, digits=5)


if __name__ == "__main__":
    sys.exit(main())
