"""Run independent evaluations serially, on all local cores (ProcessPoolExecutor) or on a Dask cluster.

The function and its items must be picklable (module-level functions, frozen dataclasses). Results come
back in the order of the items whatever the executor, so a parallel run equals the serial one.
"""

from __future__ import annotations

import os
import re
import signal
import socket
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from ..errors import InputError
from ..io import progress as progress_bar

__all__ = ["dask_client", "default_workers", "map_tasks"]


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


def map_tasks(
    fn: Callable[[Any], Any], items: Sequence[Any], *, workers: int | None = None, scheduler: Any = None,
    progress: bool = False, desc: str = "",
) -> list[Any]:
    """``[fn(x) for x in items]``: on the Dask cluster ``scheduler`` (an address or a Client) if given, else
    on ``workers`` local processes (default: all cores; 1 = serial, in this process)."""
    items = list(items)
    if scheduler is not None:
        from distributed import as_completed

        client, owned = dask_client(scheduler)
        try:
            futures = client.map(fn, items, pure=False)
            with _bar(len(items), desc, progress) as bar:
                for _ in as_completed(futures):
                    bar.update(1)
            return client.gather(futures)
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
        ex = ProcessPoolExecutor(max_workers=min(n, len(items)), initializer=_worker_signals)
        try:
            out = []
            for r in ex.map(fn, items, chunksize=max(1, len(items) // (4 * n))):
                out.append(r)
                bar.update(1)
        except BaseException:  # an error, Ctrl-C or SIGTERM (spr3pin.cli.main's handler): end the workers now
            _end_workers(ex)
            raise
        ex.shutdown(wait=True)
        return out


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
