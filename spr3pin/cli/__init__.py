"""The ``spr3pin`` command: argument parsing and printing only; the maths lives in the modules.

Each subcommand is a module in :mod:`spr3pin.cli` with ``add_parser(subparsers)`` and ``run(args)``.
Errors a user can cause are printed as one line on stderr with exit status 2, never as a traceback:
the project's errors, file-system errors and running out of memory. The command's stdout is held until it
returns (and passed on at each explicit flush, for long-running commands), so that a failed run prints
nothing on stdout, and a result with a non-finite number (an overflow) is an error, never printed.
Warnings raised during a run (e.g. numpy's RuntimeWarning) are dropped when the run fails and printed as
``spr3pin CMD: warning: ...`` lines when it succeeds. An unexpected exception is an internal error
(one line, exit 70); set ``SPR3PIN_DEBUG=1`` to see its traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import re
import signal
import sys
import threading
import warnings
from collections.abc import Iterator, Sequence
from typing import NoReturn, TextIO

from .. import __version__
from ..errors import InputError, Spr3pinError

#: A negative number in any float spelling (-1, -2e-1, -.5, -1E+3, -inf, -nan): an option value, not an option.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

#: A non-finite number printed as a word (nan, inf, -inf, Infinity), which no result may contain.
_NONFINITE = re.compile(r"(?<![\w.])[-+]?(nan|inf|infinity)(?![\w.])", re.IGNORECASE)

#: Exit status of an internal error (EX_SOFTWARE of sysexits.h).
EXIT_INTERNAL = 70

#: Exit status after SIGTERM (128 + 15, the shell's convention).
EXIT_TERMINATED = 128 + signal.SIGTERM


class Terminated(BaseException):
    """Raised in the main thread by the SIGTERM handler of :func:`main`: like Ctrl-C, it unwinds the command,
    so that every ``finally`` runs (temporary files removed, pool workers ended) before the process exits."""


def _on_sigterm(signum: int, frame: object) -> None:
    raise Terminated()


@contextlib.contextmanager
def _sigterm_unwinds() -> Iterator[None]:
    """SIGTERM raises :class:`Terminated` for the duration (main thread only; the old handler restored)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)

#: The options that name input files or folders: no output of the run may replace them (:func:`spr3pin.io.declare_inputs`).
INPUT_OPTIONS: tuple[str, ...] = ("params", "data", "predict", "robot", "poses")

#: Subcommand modules, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = ("paper", "deflect", "map", "check", "urdf", "viz", "fe", "compensate", "sensitivity", "uncertainty", "sweep", "identify", "modes", "params")


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER  # accept -2e-1 as a value (argparse: only -2, -.2)

    def error(self, message: str) -> NoReturn:  # one line, exit 2 (argparse's own convention)
        self.exit(2, f"{self.prog}: error: {_one_line(message)}\n")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class _HeldOutput(io.TextIOBase):
    """stdout of a command, held until :meth:`release` (or an explicit ``flush()``), and checked then:
    a non-finite number in the text raises :class:`InputError` and nothing of it is printed."""

    def __init__(self, target: TextIO) -> None:
        self.target = target
        self.buf: list[str] = []

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self.buf.append(text)
        return len(text)

    def isatty(self) -> bool:
        return False

    def flush(self) -> None:
        self.release()

    def release(self) -> None:
        text = "".join(self.buf)
        self.buf.clear()
        m = _NONFINITE.search(text)
        if m:
            line = text[text.rfind("\n", 0, m.start()) + 1:].split("\n", 1)[0].strip()
            raise InputError(f"the result is not finite ({line[:120]!r}): the input is beyond what the model can compute")
        if text:
            self.target.write(text)
            self.target.flush()


#: The one-line help of each subcommand in ``spr3pin --help``, so that it is listed without importing the
#: subcommand's module (which imports Pinocchio, SciPy, Matplotlib); tests/cli/test_startup.py holds it equal
#: to the help each module's ``add_parser`` gives.
COMMAND_HELP: dict[str, str] = {
    "paper": "reproduce the paper's Table 7 and configurations (1), (2)",
    "deflect": "deflection of P at one pose",
    "map": "deflection maps over the task workspace, global indices, symmetry check",
    "check": "Pinocchio route vs closed form over random poses",
    "urdf": "write spr3.urdf, spr3.closures.yaml and the MJCF twin spr3.xml",
    "viz": "Meshcat scene of the deflected pose (HTML page or live server)",
    "fe": "FE frame model (OpenSees) against the closed form at one pose",
    "compensate": "actuator length corrections that cancel the deflection of P",
    "sensitivity": "which part to stiffen or lighten first: ranked sensitivities of the workspace means",
    "uncertainty": "deflection bands under the uncertain readings and tolerances",
    "sweep": "design sweep over one or two parameters",
    "identify": "fit the compliances to measured deflections of P, or design the measurements",
    "modes": "natural frequencies and mode shapes (at a pose, or mapped over the workspace)",
    "params": "list a machine's named parameters (values, units); set some and write the machine back",
}


def build_parser(only: str | None = None, *, lazy: bool = False) -> argparse.ArgumentParser:
    """The ``spr3pin`` parser with every subcommand's own parser; with ``lazy``, only ``only``'s (its module
    imported) and the others listed by name and help (nothing imported: ``--help`` and ``--version`` start quickly)."""
    parser = _Parser(
        prog="spr3pin",
        description="Compliance analysis of the 3-SPR parallel mechanism with gravity (Wang et al. 2015).",
    )
    parser.add_argument("--version", action="version", version=f"spr3pin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        if lazy and name != only:
            sub.add_parser(name, help=COMMAND_HELP[name], add_help=False)
            continue
        mod = importlib.import_module(f".{name}", __package__)
        p = mod.add_parser(sub)
        p.set_defaults(_run=mod.run, _parser=p)
    return parser


def for_the_user(w: warnings.WarningMessage) -> bool:
    """Whether a warning caught during a run is printed as ``spr3pin CMD: warning: ...``: every one but a
    deprecation notice raised outside spr3pin (e.g. pyzmq's on ``viz``), which is for that package's own users."""
    if issubclass(w.category, (DeprecationWarning, PendingDeprecationWarning)):
        return os.path.abspath(w.filename).startswith(_PACKAGE_DIR + os.sep)
    return True


#: spr3pin's folder (the warnings raised in it are the user's)
_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _command(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` names (its first argument that is not an option), if any."""
    first = next((a for a in argv if not a.startswith("-")), None)
    return first if first in COMMANDS else None


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command(argv), lazy=True)
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:  # reported by the subcommand, so that the line names it: "spr3pin CMD: error: ..."
            getattr(args, "_parser", parser).error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:  # argparse has printed its one line; --help and --version exit 0
        if exc.code == 2:
            return 2
        raise
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    name = f"spr3pin {args.command}"
    real_stdout = sys.stdout
    held = _HeldOutput(real_stdout)

    def fail(message: str, status: int = 2) -> int:
        print(f"{name}: error: {_one_line(message)}", file=sys.stderr)
        return status

    from ..io import declare_inputs, unlock_output_dirs

    inputs = [v for k in INPUT_OPTIONS if isinstance(v := getattr(args, k, None), str) and v.strip()]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            sys.stdout = held
            try:
                with _sigterm_unwinds(), declare_inputs(inputs):
                    status = int(args._run(args) or 0)
                    held.release()
            finally:
                sys.stdout = real_stdout
                held.buf.clear()  # a run that failed prints nothing (not even when the holder is collected: IOBase flushes)
                unlock_output_dirs()
        except Spr3pinError as exc:
            return fail(str(exc))
        except KeyboardInterrupt:
            print(f"{name}: interrupted", file=sys.stderr)
            return 130
        except Terminated:
            print(f"{name}: error: terminated by SIGTERM (nothing half-written is left)", file=sys.stderr)
            return EXIT_TERMINATED
        except BrokenPipeError:  # e.g. piped into head
            return 0
        except MemoryError:
            return fail("out of memory: the input asks for more than this machine has (reduce the grid, order or count)")
        except OSError as exc:  # a file that cannot be written or read after the checks passed
            where = f" {exc.filename}" if getattr(exc, "filename", None) else ""
            return fail(f"file system:{where}: {exc.strerror or exc}")
        except Exception as exc:
            if os.environ.get("SPR3PIN_DEBUG"):
                raise
            return fail(f"internal error ({type(exc).__name__}: {exc}); please report it (SPR3PIN_DEBUG=1 shows the traceback)",
                        EXIT_INTERNAL)
    for text in dict.fromkeys(_one_line(str(w.message)) for w in caught if for_the_user(w)):  # each distinct one once
        print(f"{name}: warning: {text}", file=sys.stderr)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
