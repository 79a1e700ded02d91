"""Output: atomic files (write to a temporary file in the target folder, then rename over the target,
so that an interrupted run never leaves a half-written result), the checks of an output location made
before any computation (so that a bad location fails at once, with nothing written), and JSON-ready
plain data.

The promises an output keeps, each held here in one place:

* it never replaces an input of the same run: the inputs are declared (:func:`declare_inputs`, by the
  command line for its file arguments) and every file :func:`read_text_file` reads is one; an output that
  is the same file (same inode, or the same resolved path) is refused by :func:`check_output_file` before
  anything is computed, and again by the atomic rename itself;
* it never replaces a device, a FIFO, a socket or a folder: only a regular file (or a new name) is an
  output; a symbolic link is followed for the check (a link to /dev/null is refused);
* its temporary name fits the file system (NAME_MAX);
* an output folder is written by one run at a time (:func:`lock_output_dir`, an ``fcntl.flock`` on a lock
  file beside it, held until the process ends);
* the bytes and SHA-256 of each file written are those of the temporary file this run wrote
  (:func:`written_digest`), never read back from the target, which another process could have replaced.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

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


#: The longest file name the temporary names of :func:`_atomic` leave room for (NAME_MAX 255 less
#: ``.`` + ``.XXXXXXXX.tmp`` + the suffix kept for writers that choose a format by it).
MAX_NAME = 255 - 40

#: The files this run reads or was given as inputs: (device, inode) and resolved paths (:func:`declare_inputs`).
_INPUTS: dict[tuple[int, int] | str, str] = {}
#: Depth of :func:`declare_inputs` contexts: files read count as inputs only inside a run.
_RUNS = [0]


def _identity(p: Path) -> tuple[tuple[int, int] | None, str]:
    try:
        st = os.stat(p)
        ino: tuple[int, int] | None = (st.st_dev, st.st_ino)
    except OSError:
        ino = None
    try:
        real = os.path.realpath(p)
    except (OSError, ValueError):
        real = os.path.abspath(p)
    return ino, real


def declare_input(path: str | os.PathLike) -> None:
    """Record ``path`` as an input of this run: no output of the run may replace it."""
    try:
        ino, real = _identity(Path(path))
    except (TypeError, ValueError):
        return
    if ino is not None:
        _INPUTS[ino] = os.fspath(path)
    _INPUTS[real] = os.fspath(path)


@contextlib.contextmanager
def declare_inputs(paths: Iterable[str | os.PathLike]) -> Iterator[None]:
    """The inputs of one run (the command line's file arguments), declared for its duration: every output
    check refuses them, as it refuses every file :func:`read_text_file` reads during the run."""
    saved = dict(_INPUTS)
    for p in paths:
        declare_input(p)
    _RUNS[0] += 1
    try:
        yield
    finally:
        _RUNS[0] -= 1
        _INPUTS.clear()
        _INPUTS.update(saved)


def _input_named(p: Path) -> str | None:
    """The input this output path would replace (its spelling as given), or None."""
    ino, real = _identity(p)
    if ino is not None and ino in _INPUTS:
        return _INPUTS[ino]
    return _INPUTS.get(real)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _refuse_replacing(p: Path, what: str) -> None:
    """InputError unless ``p`` is a new name or an existing regular file that is not an input of this run."""
    try:
        st = os.stat(p)  # follows a symbolic link: a link to /dev/null is a device
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise InputError(f"{what}: cannot use {p}: {exc.strerror or exc}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InputError(f"{what}: {p} is {_kind(st.st_mode)}; an output is written as a regular file only")
    src = _input_named(p)
    if src is not None:
        same = "" if os.fspath(src) == os.fspath(p) else f" ({src})"
        raise InputError(f"{what}: {p} is an input of this run{same}; an output never replaces an input: choose another name")


def check_output_file(path: str | os.PathLike, what: str = "output") -> Path:
    """An output file's path, checked before anything is computed: not empty, a new name or a regular file
    (never a folder, a device, a FIFO or a socket), not an input of this run, a name that leaves room for the
    temporary name, in an existing folder that accepts new files. An existing file is replaced (atomically)
    at the end."""
    text = os.fspath(path)
    if not text.strip():
        raise InputError(f"{what}: the path is empty")
    p = Path(text)
    if p.is_dir():
        raise InputError(f"{what}: {p} is a folder, not a file")
    if len(p.name.encode("utf-8", "surrogateescape")) > MAX_NAME:
        raise InputError(f"{what}: the file name is {len(p.name.encode('utf-8', 'surrogateescape'))} bytes long; "
                         f"the limit is {MAX_NAME} (room for the temporary name)")
    _refuse_replacing(p, what)
    folder = p.parent
    if not folder.is_dir():
        raise InputError(f"{what}: the folder {folder} does not exist" if not folder.exists()
                         else f"{what}: {folder} is not a folder")
    _probe(folder, what)
    return p


def check_output_dir(path: str | os.PathLike, what: str = "output folder", names: Iterable[str] = (),
                     lock: bool = True) -> Path:
    """An output folder's path, checked before anything is computed: not empty, not a file, either an
    existing writable folder or a new one whose parent exists (it is created when the results are written);
    none of ``names`` (the files the run writes) is an input of the run, a folder, a device or a FIFO in it. ``lock``: the folder is locked against a second run (:func:`lock_output_dir`)."""
    text = os.fspath(path)
    if not text.strip():
        raise InputError(f"{what}: the path is empty")
    p = Path(text)
    if len(p.name.encode("utf-8", "surrogateescape")) > MAX_NAME:
        raise InputError(f"{what}: the folder name is longer than {MAX_NAME} bytes")
    if p.exists():
        if not p.is_dir():
            raise InputError(f"{what}: {p} exists and is not a folder")
        for name in names:
            child = p / name
            if child.is_dir():
                raise InputError(f"{what}: {child} is a folder; the run writes a file of that name")
            _refuse_replacing(child, what)
        _probe(p, what)
        if lock:
            lock_output_dir(p, what)
        return p
    parent = p.parent
    if not parent.is_dir():
        raise InputError(f"{what}: the folder {parent} does not exist" if not parent.exists() else f"{what}: {parent} is not a folder")
    _probe(parent, what)
    if lock:
        lock_output_dir(p, what)
    return p


#: Output folders locked by this process: resolved path -> (open lock file, its path), held until the run ends.
_LOCKS: dict[str, tuple[Any, Path]] = {}


def lock_path(folder: Path) -> Path:
    """The lock file of an output folder: ``.NAME.lock`` beside it (so that it exists before the folder does)."""
    folder = Path(os.path.abspath(folder))
    return folder.with_name(f".{folder.name}.lock")


def lock_output_dir(folder: str | os.PathLike, what: str = "output folder") -> None:
    """Lock ``folder`` against a second run writing into it (``fcntl.flock`` on :func:`lock_path`, released when
    this process ends): :class:`InputError` naming the other run's pid if it holds the lock. Where the parent
    folder accepts no new file (an existing folder in a read-only place), the lock file is ``.spr3pin.lock``
    inside the folder, for every run alike."""
    import fcntl

    real = os.path.realpath(folder)
    if real in _LOCKS:
        return
    lp = lock_path(Path(real))
    for _ in range(10):
        try:
            fh = open(lp, "a+")
        except OSError as exc:
            inside = Path(real) / ".spr3pin.lock"
            if lp.parent != Path(real) and Path(real).is_dir():
                lp = inside
                continue
            raise InputError(f"{what}: cannot lock {folder} ({lp}: {exc.strerror or exc})") from None
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            pid = fh.read().strip() or "?"
            fh.close()
            raise InputError(f"{what}: {folder} is being written by another run (pid {pid}); wait for it to end") from None
        try:  # the file may have been removed by a run that ended between our open and our lock: try again
            same = os.fstat(fh.fileno()).st_ino == os.stat(lp).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        fh.close()
    else:  # pragma: no cover - ten races in a row
        raise InputError(f"{what}: cannot lock {folder}: its lock file {lp} keeps changing")
    fh.seek(0)
    fh.truncate()
    fh.write(f"{os.getpid()}\n")
    fh.flush()
    _LOCKS[real] = (fh, lp)


def unlock_output_dirs() -> None:
    """Release this process's output-folder locks (their lock files removed)."""
    for real, (fh, lp) in list(_LOCKS.items()):
        with contextlib.suppress(OSError):
            os.unlink(lp)
        fh.close()
        del _LOCKS[real]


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


#: Bytes and SHA-256 of each file this process wrote, from its temporary file (resolved path -> record).
_DIGESTS: dict[str, dict[str, Any]] = {}


def written_digest(path: str | os.PathLike) -> dict[str, Any]:
    """``{"bytes": n, "sha256": hex}`` of what this process last wrote to ``path`` (:func:`_atomic`), taken
    from its own temporary file before the rename: never read back from the target."""
    return dict(_DIGESTS[os.path.realpath(path)])


def _digest(p: Path) -> dict[str, Any]:
    h = hashlib.sha256()
    n = 0
    with open(p, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
            n += len(block)
    return {"bytes": n, "sha256": h.hexdigest()}


def _atomic(path: Path, write: Callable[[Path], object]) -> Path:
    path = Path(path)
    _refuse_replacing(path, "output")  # the last guard: never a device, a FIFO or an input of the run
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TMP_SUFFIX, dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the result the usual permissions
    try:
        write(tmp_path)
        digest = _digest(tmp_path)
        _refuse_replacing(path, "output")
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    _DIGESTS[os.path.realpath(path)] = digest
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


#: Written last into an output folder (:func:`write_manifest`): the files of the run that completed.
MANIFEST = "manifest.json"


def write_manifest(folder: Path, written: Iterable[Path], version: str) -> Path:
    """Write :data:`MANIFEST` into ``folder``: each file's bytes and SHA-256 as this run wrote it
    (:func:`written_digest`), ``"complete": true``. Written last, so that a folder without it is incomplete."""
    files = {Path(p).name: written_digest(p) for p in written}
    return write_json_atomic(Path(folder) / MANIFEST, {"spr3pin_version": version, "complete": True, "files": files})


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
    if _RUNS[0]:
        declare_input(path)  # no output of this run may replace a file it read
    try:
        if not path.is_file():
            raise error(f"cannot read {what} {path}: " + ("no such file" if not path.exists() else "not a regular file"))
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO swapped in after the check: no hang
        with open(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise error(f"cannot read {what} {path}: not a regular file")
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


# ------------------------------------------------------------------------------------- reading formats

class Captured:
    """What :func:`captured_fd2` caught (``text``, filled when the block ends)."""

    text: str = ""


@contextlib.contextmanager
def captured_fd2(max_bytes: int = 65536) -> Iterator[Captured]:
    """Capture what C and C++ libraries (urdfdom, assimp) write straight to file descriptor 2 during the block:
    fd 2 is pointed at a temporary file and restored after; the text (at most ``max_bytes``) is in ``.text``."""
    import sys

    cap = Captured()
    try:
        sys.stderr.flush()
    except (AttributeError, ValueError, OSError):
        pass
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield cap
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            cap.text = tmp.read(max_bytes).decode("utf-8", "replace")


#: Nesting limit of a TOML or YAML document read as input (tables, arrays, mappings, sequences).
MAX_DEPTH = 32
#: TOML integers are 64-bit (TOML 1.0): a larger one is an error, never an overflow later.
_INT64 = 2**63


def _pre(where: str) -> str:
    """``"WHERE: "``, or nothing for an empty ``where``."""
    return f"{where}: " if where else ""


def _check_tree(obj: Any, where: str, error: type[Exception], depth: int = 0) -> None:
    if depth > MAX_DEPTH:
        raise error(f"{_pre(where)}nested more than {MAX_DEPTH} deep")
    if isinstance(obj, dict):
        for v in obj.values():
            _check_tree(v, where, error, depth + 1)
    elif isinstance(obj, list):
        for v in obj:
            _check_tree(v, where, error, depth + 1)
    elif isinstance(obj, int) and not isinstance(obj, bool) and not -_INT64 <= obj < _INT64:
        raise error(f"{_pre(where)}the integer {str(obj)[:20]}... ({len(str(abs(obj)))} digits) is beyond 64 bits")


def _bracket_depth(text: str) -> int:
    """An upper bound of the nesting of a TOML text (brackets and braces, strings and comments counted too)."""
    depth = top = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            top = max(top, depth)
        elif ch in "]}":
            depth = max(0, depth - 1)
    return top


def _key_part(key: object) -> str:
    """A key of a dotted path as TOML shows it: bare, or quoted with every non-ASCII character escaped (one line)."""
    text = str(key)
    return text if text and all(c.isascii() and (c.isalnum() or c in "_-") for c in text) else json.dumps(text)


def _non_finite(value: object, where: str) -> str | None:
    """The dotted key of the first non-finite float in ``value`` (nested dicts and lists), else None."""
    if isinstance(value, float):
        return None if math.isfinite(value) else where
    if isinstance(value, dict):
        return next((w for k, v in value.items() if (w := _non_finite(v, f"{where}.{_key_part(k)}" if where else _key_part(k)))), None)
    if isinstance(value, (list, tuple)):
        return next((w for i, v in enumerate(value) if (w := _non_finite(v, f"{where}[{i}]"))), None)
    return None


def toml_text(doc: dict, header: Sequence[str] = (), error: type[Exception] = InputError) -> str:
    """``doc`` (plain dicts, lists, str, int, float, bool) as TOML text through ``tomli_w.dumps``, after the
    ``header`` lines as ``#`` comments and a blank line. TOML 1.0 has nan and inf, but no file of the package holds one: a
    non-finite float is ``error`` naming its key (one line). ``tomllib.loads(toml_text(d)) == d``."""
    bad = _non_finite(doc, "")
    if bad is not None:
        raise error(f"cannot write a non-finite number to TOML ({bad})")
    head = "".join(f"# {line}\n" if line else "#\n" for line in header)
    return head + ("\n" if head else "") + tomli_w.dumps(doc)


def load_toml(text: str, where: str, error: type[Exception]) -> dict:
    """The TOML ``text`` (of ``where``, e.g. a file name), bounded: nested at most :data:`MAX_DEPTH` deep, 64-bit
    integers; any failure ``error`` with one line."""
    import sys

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    if _bracket_depth(text) > 4 * MAX_DEPTH:  # before the recursive parser (a 5000-deep array overflows its stack)
        raise error(f"{_pre(where)}nested more than {MAX_DEPTH} deep")
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{_pre(where)}not valid TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:
        raise error(f"{_pre(where)}nested more than {MAX_DEPTH} deep") from None
    _check_tree(doc, where, error)
    return doc


def load_yaml(text: str, where: str, error: type[Exception]) -> Any:
    """The YAML ``text`` (of ``where``), bounded: the safe loader without anchors or aliases (no alias bomb), no
    duplicated key (never silently the last value), nested at most :data:`MAX_DEPTH` deep; ``error`` otherwise."""
    import yaml

    class Loader(yaml.SafeLoader):  # the pure-Python composer, whose nodes can be checked one by one
        def compose_node(self, parent, index):
            if self.check_event(yaml.AliasEvent):
                ev = self.peek_event()
                raise yaml.YAMLError(f"an alias (*{ev.anchor}) at line {ev.start_mark.line + 1}: anchors and aliases "
                                     "are not accepted")
            self._depth = getattr(self, "_depth", 0) + 1
            try:
                if self._depth > MAX_DEPTH:
                    raise yaml.YAMLError(f"nested more than {MAX_DEPTH} deep")
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

        def construct_mapping(self, node, deep=False):
            seen: set = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    dup = key in seen
                except TypeError:
                    raise yaml.YAMLError(f"a key that is not a scalar at line {key_node.start_mark.line + 1}") from None
                if dup:
                    raise yaml.YAMLError(f"the key {str(key)[:40]!r} appears twice (line {key_node.start_mark.line + 1})")
                seen.add(key)
            return super().construct_mapping(node, deep=deep)

    Loader.add_constructor("tag:yaml.org,2002:map", Loader.construct_yaml_map)
    try:
        return yaml.load(text, Loader=Loader)
    except yaml.YAMLError as exc:
        raise error(f"{_pre(where)}not valid YAML: {' '.join(str(exc).split())[:300]}") from None
    except RecursionError:
        raise error(f"{_pre(where)}nested more than {MAX_DEPTH} deep") from None


def progress(iterable: Iterable[Any] | None = None, *, enabled: bool = True, **kwargs: Any) -> Any:
    """The one progress bar of the package (tqdm, ``leave=False``) on stderr, drawn only when ``enabled`` and
    stderr is a terminal: a redirected stderr (a log, a pipe, a test) gets no bar. ``kwargs`` go to tqdm
    (``desc``, ``unit``, ``total``, ...); usable as an iterable and as a context manager (``bar.update``)."""
    from tqdm import tqdm

    return tqdm(iterable, file=sys.stderr, disable=not (enabled and sys.stderr.isatty()), leave=False, **kwargs)
