"""The examples of the repository's ``examples/`` from the installed package (they ship as package data in
``spr3pin/data/examples``, a link to ``examples/``; the identification example's files in
``spr3pin/data/docs/identify_example``)::

    python -m spr3pin.examples                          # the examples: name and what each demonstrates
    python -m spr3pin.examples NAME [ARGS...]           # run one (a script with its arguments) in this folder
    python -m spr3pin.examples --print NAME             # its source
    python -m spr3pin.examples --copy DIR               # the examples and the identification files into DIR

A script runs as ``python examples/NAME.py ARGS`` would: its outputs go into the current folder. The notebook
``quickstart`` runs with nbclient (the ``notebook`` extra) and is written, executed, as ``quickstart.ipynb`` in
the current folder. Bad input: one line ``spr3pin examples: error: ...`` on stderr, exit 2.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import runpy
import sys
from importlib import resources
from pathlib import Path
from typing import NoReturn

from . import io
from .errors import InputError

PROG = "spr3pin examples"
#: the kinds of example files: scripts and notebooks
SUFFIXES = (".py", ".ipynb")


def examples_directory() -> Path:
    """``spr3pin/data/examples`` (the repository's ``examples/``)."""
    return Path(str(resources.files("spr3pin") / "data" / "examples"))


def identify_example_directory() -> Path:
    """``spr3pin/data/docs/identify_example``: the plan, measurements and fitted files of ``identify.md``."""
    return Path(str(resources.files("spr3pin") / "data" / "docs" / "identify_example"))


def names() -> list[str]:
    """The examples' names, sorted (the file names without ``.py`` / ``.ipynb``)."""
    folder = examples_directory()
    return sorted(p.stem for p in folder.iterdir() if p.suffix in SUFFIXES and not p.name.startswith("."))


def path(name: str) -> Path:
    """The file of the example ``name``; an unknown name raises :class:`~spr3pin.errors.InputError`."""
    if not isinstance(name, str) or name not in names():
        raise InputError(f"no example {name!r}; the examples are {', '.join(names())}")
    return next(examples_directory() / f"{name}{s}" for s in SUFFIXES if (examples_directory() / f"{name}{s}").is_file())


def summary(name: str) -> str:
    """The first sentence of the example: a script's docstring, the notebook's first markdown cell's title."""
    p = path(name)
    if p.suffix == ".py":
        doc = ast.get_docstring(ast.parse(p.read_text(encoding="utf-8"))) or ""
        first = " ".join(doc.split("\n\n")[0].split())
    else:
        cells = json.loads(p.read_text(encoding="utf-8"))["cells"]
        text = next(("".join(c["source"]) for c in cells if c["cell_type"] == "markdown"), "")
        paragraphs = [q for q in text.split("\n\n") if q.strip() and not q.lstrip().startswith("#")]  # past the title
        first = " ".join((paragraphs[0] if paragraphs else text.lstrip("# ")).split())
        first = first.split(". ")[0].rstrip(".") + "."
    return first


def run(name: str, args: list[str]) -> None:
    """Run the example ``name`` in the current folder: a script with ``args`` as its command line, the notebook
    executed (nbclient) and written as ``NAME.ipynb`` here."""
    p = path(name)
    if p.suffix == ".ipynb":
        _run_notebook(p, args)
        return
    old = sys.argv
    sys.argv = [str(p), *args]
    try:
        runpy.run_path(str(p), run_name="__main__")
    finally:
        sys.argv = old


def _run_notebook(p: Path, args: list[str]) -> None:
    if args:
        raise InputError(f"the notebook {p.stem} takes no arguments (got {' '.join(args)})")
    out = Path.cwd() / p.name
    io.declare_input(p)
    io.check_output_file(out, "the executed notebook")
    try:
        import nbclient
        import nbformat
    except ImportError as exc:
        raise InputError(f"running the notebook needs nbclient, nbformat and ipykernel: pip install \"spr3pin[notebook]\" ({exc})") from None
    nb = nbformat.read(p, as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(Path.cwd())}}).execute()
    io.write_text_atomic(out, nbformat.writes(nb))
    print(f"wrote {out} (executed)")


def copy(folder: str | os.PathLike) -> list[Path]:
    """Write the examples and ``identify_example/`` (the identification files) into ``folder``; the paths written."""
    files = {f"{n}{path(n).suffix}": path(n) for n in names()}
    src = identify_example_directory()
    data = {f"identify_example/{p.name}": p for p in sorted(src.iterdir()) if p.is_file()} if src.is_dir() else {}
    readme = examples_directory() / "README.md"
    if readme.is_file():
        files["README.md"] = readme
    target = io.check_output_dir(folder, "--copy", names=list(files), lock=False)
    if data and target.is_dir():  # a new folder: its identify_example/ is new too
        io.check_output_dir(target / "identify_example", "--copy", names=[Path(k).name for k in data], lock=False)
    written = []
    for rel, source in {**files, **data}.items():
        written.append(io.write_bytes_atomic(target / rel, source.read_bytes()))
    return written


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # the package's one-line error, exit 2
        _fail(message)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description=__doc__.split("\n\n")[0] if __doc__ else None,
                                 usage=f"{PROG} [NAME [ARGS...] | --print NAME | --copy DIR]")
    ap.add_argument("--print", metavar="NAME", dest="show", help="print the source of the example NAME")
    ap.add_argument("--copy", metavar="DIR", help="write the examples and the identification example's files into DIR")
    return ap


def main(argv: list[str] | None = None) -> int:
    """The command line (``python -m spr3pin.examples``); the exit status."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        if argv and not argv[0].startswith("-"):  # NAME ARGS...: the rest is the example's command line
            run(argv[0], argv[1:])
            return 0
        ap = _parser()
        opts = ap.parse_args(argv)
        if opts.show is not None and opts.copy is not None:
            raise InputError("--print and --copy: one at a time")
        if opts.show is not None:
            sys.stdout.write(path(opts.show).read_text(encoding="utf-8"))
        elif opts.copy is not None:
            written = copy(opts.copy)
            print(f"wrote {len(written)} files into {opts.copy}")
        else:
            width = max(len(n) for n in names())
            for n in names():
                print(f"{n:<{width}}  {summary(n)}")
            print("\nrun one: python -m spr3pin.examples NAME [ARGS...]; its source: --print NAME")
    except InputError as exc:
        _fail(str(exc))
    return 0


def _fail(message: str) -> NoReturn:
    print(f"{PROG}: error: {' '.join(message.split())}", file=sys.stderr)
    raise SystemExit(2)


if __name__ == "__main__":
    raise SystemExit(main())
