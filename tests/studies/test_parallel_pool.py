"""Executor.connected() with local processes: one pool for the whole block (the same worker processes serve every
map call, so what they built stays built), the results in item order as the serial run's, the processes ended
at the end of the block, and at once when the block raises."""

from __future__ import annotations

import os
import time

import pytest

from spr3pin.studies.parallel import Executor


def _pid(x: int) -> tuple[int, int]:
    time.sleep(0.01)  # both workers get items
    return x * x, os.getpid()


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def _gone(pids: set[int]) -> bool:
    """True once none of ``pids`` runs (waited for up to 5 s)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < 5:
        if not any(_alive(p) for p in pids):
            return True
        time.sleep(0.01)
    return False


def test_one_pool_serves_every_map_of_the_block_and_ends_with_it():
    serial = Executor().map(_pid, range(12))
    with Executor(workers=2).connected() as ex:
        assert ex.pool is not None
        first = ex.map(_pid, range(12))
        second = ex.map(_pid, range(12))
    assert [r for r, _ in first] == [r for r, _ in second] == [r for r, _ in serial]
    pids = {p for _, p in first}
    assert os.getpid() not in pids and {p for _, p in second} <= pids  # the same processes, not a new pool
    assert _gone(pids)


def test_a_block_that_raises_ends_its_workers():
    with pytest.raises(RuntimeError, match="stop"):
        with Executor(workers=2).connected() as ex:
            pids = {p for _, p in ex.map(_pid, range(8))}
            raise RuntimeError("stop")
    assert _gone(pids)


def test_serial_and_a_single_worker_need_no_pool():
    for ex in (Executor(), Executor(workers=1)):
        with ex.connected() as got:
            assert got is ex and got.pool is None
