"""Output: atomic files (write to a temporary file in the target folder, then rename over the target,
so that an interrupted run never leaves a half-written result), the checks of an output location made
before any computation (so that a bad location fails at once, with nothing written), and JSON-ready
plain data."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError

#: Prefix and suffix of the temporary files of :func:`_atomic` (``.NAME.XXXXXXXX.tmp[.SUFFIX]``).
TMP_SUFFIX = ".tmp"


def _probe(folder: Path, what: str) -> None:
    """Raise :class:`InputError` unless a file can be created in ``folder`` (tried, then removed)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".spr3pin-probe.", dir=folder)
    except OSError as exc:
        raise InputError(f"{what}: cannot write into {folder}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(tmp)


def check_output_file(path: str | os.PathLike, what: str = "output") -> Path:
    """An output file's path, checked before anything is computed: not empty, not a folder, in an
    existing folder that accepts new files. An existing file is replaced (atomically) at the end."""
    text = os.fspath(path)
    if not text.strip():
        raise InputError(f"{what}: the path is empty")
    p = Path(text)
    if p.is_dir():
        raise InputError(f"{what}: {p} is a folder, not a file")
    folder = p.parent
    if not folder.is_dir():
        raise InputError(f"{what}: the folder {folder} does not exist" if not folder.exists()
                         else f"{what}: {folder} is not a folder")
    _probe(folder, what)
    return p


def check_output_dir(path: str | os.PathLike, what: str = "output folder") -> Path:
    """An output folder's path, checked before anything is computed: not empty, not a file, either an
    existing writable folder or a new one whose parent exists (it is created when the results are written)."""
    text = os.fspath(path)
    if not text.strip():
        raise InputError(f"{what}: the path is empty")
    p = Path(text)
    if p.exists():
        if not p.is_dir():
            raise InputError(f"{what}: {p} exists and is not a folder")
        _probe(p, what)
        return p
    parent = p.parent
    if not parent.is_dir():
        raise InputError(f"{what}: the folder {parent} does not exist" if not parent.exists() else f"{what}: {parent} is not a folder")
    _probe(parent, what)
    return p


def remove_stale_temporaries(folder: Path, names: Iterable[str]) -> list[Path]:
    """Delete the temporary files an interrupted (killed) atomic write of one of ``names`` left in ``folder``."""
    removed: list[Path] = []
    if not Path(folder).is_dir():
        return removed
    for name in names:
        for tmp in Path(folder).glob(f".{name}.*{TMP_SUFFIX}*"):
            if tmp.is_file():
                tmp.unlink(missing_ok=True)
                removed.append(tmp)
    return removed


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _atomic(path: Path, write: Callable[[Path], object]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TMP_SUFFIX, dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the result the usual permissions
    try:
        write(tmp_path)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    return _atomic(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def write_bytes_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return _atomic(path, lambda tmp: tmp.write_bytes(data))


def write_json_atomic(path: Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    return write_text_atomic(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def write_with_atomic(path: Path, writer: Callable[[Path], object]) -> Path:
    """Call ``writer(tmp_path)`` (e.g. ``np.savez`` or ``fig.savefig``), then rename to ``path``.

    The temporary file keeps the target's suffix, so that writers that choose a format by suffix work.
    """
    path = Path(path)

    def write(tmp: Path) -> None:
        real = tmp.with_name(tmp.name + path.suffix)
        try:
            writer(real)
            os.replace(real, tmp)
        finally:
            real.unlink(missing_ok=True)

    return _atomic(path, write)


def jsonable(obj: Any) -> Any:
    """``obj`` with numpy arrays and scalars turned into lists, floats, ints and bools (dict keys str)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


#: The largest input text file read (parameters, closures, springs, measurements, poses): 64 MiB.
MAX_TEXT_FILE = 64 * 1024 * 1024


def read_text_file(path: str | Path, what: str, error: type[Exception], max_bytes: int = MAX_TEXT_FILE) -> str:
    """The UTF-8 text of the regular file ``path``, at most ``max_bytes``; anything else raises ``error``
    with one line naming the file (``what``: e.g. "parameter file"). Never reads a device or a FIFO."""
    path = Path(path)
    try:
        if not path.is_file():
            raise error(f"cannot read {what} {path}: " + ("no such file" if not path.exists() else "not a regular file"))
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(raw) > max_bytes:
        size = f"{max_bytes // 1024} KiB" if max_bytes < 1024 * 1024 else f"{max_bytes // (1024 * 1024)} MiB"
        raise error(f"{what} {path} is larger than {size}")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path} is not UTF-8 text (byte {exc.start}: {raw[exc.start:exc.start + 1]!r})") from None


def progress(iterable: Iterable[Any] | None = None, *, enabled: bool = True, **kwargs: Any) -> Any:
    """The one progress bar of the package (tqdm, ``leave=False``) on stderr, drawn only when ``enabled`` and
    stderr is a terminal: a redirected stderr (a log, a pipe, a test) gets no bar. ``kwargs`` go to tqdm
    (``desc``, ``unit``, ``total``, ...); usable as an iterable and as a context manager (``bar.update``)."""
    from tqdm import tqdm

    return tqdm(iterable, file=sys.stderr, disable=not (enabled and sys.stderr.isatty()), leave=False, **kwargs)
