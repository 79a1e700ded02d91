"""Run independent evaluations serially, on all local cores (ProcessPoolExecutor) or on a Dask cluster.

The function and its items must be picklable (module-level functions, frozen dataclasses). Results come
back in the order of the items whatever the executor, so a parallel run equals the serial one bitwise
when the work is cut into items independently of the executor: :func:`chunk_slices` cuts N poses into
chunks of a fixed size (never "one chunk per worker"), each item carries whatever it draws at random
(its own seed), and whatever is reduced over the items is reduced by the caller in item order. On a Dask
cluster a task whose worker dies is run again elsewhere (the scheduler's own rescheduling, and
:data:`RETRIES` further tries of a task that raised), so a killed worker changes no result.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..io import progress as progress_bar

__all__ = ["RETRIES", "SERIAL", "Executor", "chunk_slices", "dask_client", "default_workers", "map_tasks"]

#: Further tries of a Dask task that failed (a lost worker is rescheduled by the scheduler in any case).
RETRIES = 2


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _bar(total: int, desc: str, enabled: bool):
    return progress_bar(total=total, desc=desc, enabled=enabled)


#: A Dask scheduler address: [PROTOCOL://]HOST:PORT (the protocols of dask.distributed's comms).
_ADDRESS = re.compile(r"^(?:(?P<proto>tcp|tls|ws|wss|ucx)://)?(?P<host>\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+):(?P<port>\d{1,5})/?$")

#: Seconds to wait for a scheduler's TCP port before giving up.
CONNECT_TIMEOUT = 5.0


def parse_scheduler(address: str) -> tuple[str, str, int]:
    """(protocol, host, port) of a scheduler address ``[tcp://]HOST:PORT``; :class:`InputError` if malformed."""
    m = _ADDRESS.match(str(address).strip())
    port = int(m["port"]) if m else 0
    if not m or not 1 <= port <= 65535:
        raise InputError(f"a Dask scheduler address is [tcp://]HOST:PORT (e.g. tcp://10.0.0.5:8786), got {str(address)!r}")
    return m["proto"] or "tcp", m["host"].strip("[]"), port


def dask_client(scheduler: Any):
    """A ``distributed.Client`` for an address (``tcp://host:8786``), or the client itself if given one.

    The address is parsed and its port tried first (at most :data:`CONNECT_TIMEOUT` s), so that a wrong
    address is one clear error and no half-made client is left behind."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError("a Dask scheduler needs dask.distributed: pip install 'spr3pin[dask]'") from None
    if isinstance(scheduler, Client):
        return scheduler, False
    proto, host, port = parse_scheduler(scheduler)
    try:
        socket.create_connection((host, port), timeout=CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {scheduler}: {exc.strerror or exc}") from None
    try:
        return Client(f"{proto}://{host}:{port}", timeout=10, set_as_default=False), True
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None


def chunk_slices(n: int, size: int) -> list[slice]:
    """[0, n) cut into consecutive slices of ``size`` items (the last one shorter): the same cut for any
    number of workers, so that a parallel run evaluates exactly the arrays of the serial run."""
    if size < 1:
        raise InputError(f"chunk size must be >= 1, got {size}")
    return [slice(s, min(s + size, n)) for s in range(0, n, size)]


@dataclass(frozen=True)
class Executor:
    """Where :func:`map_tasks` runs: ``workers`` local processes (1 = serial, in this process; None = all
    cores) or the Dask cluster ``scheduler`` (an address ``tcp://HOST:PORT`` or a ``distributed.Client``);
    ``pool``: the local processes of a :meth:`connected` block."""

    workers: int | None = 1
    scheduler: Any = None
    pool: ProcessPoolExecutor | None = field(default=None, compare=False, repr=False)

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any], *, progress: bool = False, desc: str = "") -> list[Any]:
        return map_tasks(fn, items, workers=self.workers, scheduler=self.scheduler, progress=progress, desc=desc,
                         pool=self.pool)

    @contextmanager
    def connected(self) -> Iterator[Executor]:
        """This executor with one ``distributed.Client`` for the whole block if it names a scheduler by its
        address (a run of several :meth:`map` calls connects once), closed at the end; with local processes,
        one pool of them for the whole block (its workers keep what they built between the :meth:`map` calls:
        a route's models, a machine loaded from its files, as a Dask worker does), ended at the end (at once
        on an error, Ctrl-C or SIGTERM); else itself."""
        if self.scheduler is None:
            n = default_workers() if self.workers is None else int(self.workers)
            if n <= 1 or self.pool is not None:
                yield self
                return
            pool = ProcessPoolExecutor(max_workers=n, initializer=_worker_signals)
            try:
                yield Executor(workers=self.workers, pool=pool)
            except BaseException:
                _end_workers(pool)
                raise
            pool.shutdown(wait=True)
            return
        client, owned = dask_client(self.scheduler)
        try:
            yield Executor(workers=self.workers, scheduler=client)
        finally:
            if owned:
                client.close()


#: The serial executor (the default of every study).
SERIAL = Executor()


def map_tasks(
    fn: Callable[[Any], Any], items: Sequence[Any], *, workers: int | None = None, scheduler: Any = None,
    progress: bool = False, desc: str = "", pool: ProcessPoolExecutor | None = None,
) -> list[Any]:
    """``[fn(x) for x in items]``: on the Dask cluster ``scheduler`` (an address or a Client) if given, else
    on ``workers`` local processes (default: all cores; 1 = serial, in this process): those of ``pool`` if
    given (left running for the caller's next call), else a pool made and ended here."""
    items = list(items)
    if scheduler is not None:
        from distributed import as_completed

        client, owned = dask_client(scheduler)
        try:
            futures = client.map(fn, items, pure=False, retries=RETRIES)
            try:
                with _bar(len(items), desc, progress) as bar:
                    for _ in as_completed(futures, loop=client.loop):
                        bar.update(1)
                return client.gather(futures)
            except BaseException:  # an error, Ctrl-C or SIGTERM: the cluster stops computing this run
                client.cancel(futures)
                raise
        finally:
            if owned:
                client.close()
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise InputError(f"the number of workers must be >= 1, got {n}")
    with _bar(len(items), desc, progress) as bar:
        if n == 1 or len(items) <= 1:
            out = []
            for x in items:
                out.append(fn(x))
                bar.update(1)
            return out
        ex = pool if pool is not None else ProcessPoolExecutor(max_workers=min(n, len(items)), initializer=_worker_signals)
        try:
            with _sigterm_held():  # the workers are forked and the items queued whole (see _sigterm_held)
                results = ex.map(fn, items, chunksize=max(1, len(items) // (4 * n)))
            out = []
            for r in results:
                out.append(r)
                bar.update(1)
        except BaseException:  # an error, Ctrl-C or SIGTERM (spr3pin.cli.main's handler): end the workers now
            _end_workers(ex)
            raise
        if pool is None:
            ex.shutdown(wait=True)
        return out


@contextmanager
def _sigterm_held() -> Iterator[None]:
    """SIGTERM noted for the duration, then handled as it would have been: a SIGTERM that arrives while the
    pool forks its workers would make the handler raise in whatever Python runs then (an at-fork hook of
    :mod:`logging`, which only prints the exception) and be lost; noted, it is raised after the fork, in the
    caller's ``try``, which ends the workers. (Blocking the signal would not do: another thread may take it.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = signal.signal(signal.SIGTERM, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
        if got:
            if callable(old):
                old(signal.SIGTERM, None)
            elif old == signal.SIG_DFL:
                os.kill(os.getpid(), signal.SIGTERM)


def _worker_signals() -> None:
    """In a pool worker: SIGTERM ends it at once (the default action), SIGINT is left to the parent."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _end_workers(ex: ProcessPoolExecutor) -> None:
    """Terminate the worker processes of ``ex`` and wait for them: none outlives the pool."""
    procs = list((getattr(ex, "_processes", None) or {}).values())  # the stdlib keeps them by pid
    for proc in procs:
        proc.terminate()
    ex.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.join(timeout=5)
        if proc.is_alive():  # pragma: no cover - a worker that ignores SIGTERM
            proc.kill()
            proc.join(timeout=5)
