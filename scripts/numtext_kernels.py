"""How far the generated files move with the BLAS kernel: regenerate them under several OPENBLAS_CORETYPE
values (one subprocess each) and print, per file, the largest difference from the committed file relative to
its line's scale (spr3pin.numtext.worst), the fitted ``gravity_rest`` lines apart, and whether the suite's
comparison (tests/generated.py) accepts it.

    python scripts/numtext_kernels.py [--kernels SkylakeX Haswell Sandybridge Prescott]

The numbers quoted in spr3pin/numtext.py and tests/generated.py come from this script.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from spr3pin.numtext import KEY, entries, worst  # noqa: E402
from tests.generated import generated_texts, same_numbers  # noqa: E402

KERNELS = ("SkylakeX", "Haswell", "Sandybridge", "Prescott")


def _child(out: str) -> None:
    Path(out).write_text(json.dumps({str(p.relative_to(ROOT)): t for p, t in generated_texts().items()}), encoding="utf-8")


def _split(text: str, fitted: bool, toml: bool) -> str:
    """The lines (``toml``: the TOML entries, one line each) of ``text`` that are (``fitted``) or are not gravity_rest."""
    return "\n".join(ln for _, ln in entries(text, toml) if bool((m := KEY.match(ln)) and m.group(1) == "gravity_rest") == fitted)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kernels", nargs="+", default=list(KERNELS))
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        _child(args.child)
        return 0
    tmp = Path(tempfile.mkdtemp(prefix="numtext-"))
    print(f"{'kernel':12s} {'file':56s} {'worst/scale':>12s} {'fit lines':>10s}  accepted")
    for kernel in args.kernels:
        out = tmp / f"numtext_{kernel}.json"
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel, "PYTHONPATH": str(ROOT)}
        subprocess.run([sys.executable, __file__, "--child", str(out)], check=True, env=env)
        texts = json.loads(out.read_text(encoding="utf-8"))
        out.unlink()
        for rel, text in texts.items():
            committed = (ROOT / rel).read_text(encoding="utf-8")
            toml = rel.endswith(".toml")
            w, wf = (worst(_split(text, f, toml), _split(committed, f, toml)) for f in (False, True))
            ok = same_numbers(text, committed, ROOT / rel) is None
            print(f"{kernel:12s} {rel:56s} {w:12.2g} {wf:10.2g}  {'yes' if ok else 'NO'}")
    tmp.rmdir()
    return 0


if __name__ == "__main__":
    sys.exit(main())
