"""Hostile conditions that need real processes (issue 25): two runs into one output folder, SIGTERM during a
map and during a parallel sweep. Each check looks at what is left on disk and in the process table."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from spr3pin import io as sio

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}
MAP = [sys.executable, "-m", "spr3pin", "map", "--no-figures", "--orders", "1,2", "--symmetry-order", "2", "--order", "4"]


def _start(argv: list[str]) -> subprocess.Popen:
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)


def _wait_for(cond, proc: subprocess.Popen | None = None, timeout: float = 120.0) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        if proc is not None and proc.poll() is not None:
            return False
        time.sleep(0.005)
    return False


def _manifest_matches(folder: Path) -> None:
    import hashlib

    man = json.loads((folder / sio.MANIFEST).read_text())
    assert man["complete"] is True
    for name, rec in man["files"].items():
        data = (folder / name).read_bytes()
        assert rec == {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}, name


# ------------------------------------------------------------------------------------------- concurrency


def test_a_second_run_into_a_locked_folder_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "maps"
    holder = _start([sys.executable, "-c", ("import sys, time; from spr3pin.io import lock_output_dir; "
                     f"lock_output_dir({str(out)!r}); print('locked', flush=True); time.sleep(60)")])
    try:
        assert holder.stdout.readline().strip() == "locked"
        p = subprocess.run([*MAP, "--grid", "3", "--out", str(out)], capture_output=True, text=True, env=ENV, timeout=120)
        assert p.returncode == 2 and p.stdout == ""
        assert p.stderr.splitlines() == [(f"spr3pin map: error: --out: {out} is being written by another run "
                                         f"(pid {holder.pid}); wait for it to end")]
        assert not out.exists()
    finally:
        holder.kill()
        holder.wait()
    p = subprocess.run([*MAP, "--grid", "3", "--out", str(out)], capture_output=True, text=True, env=ENV, timeout=120)
    assert p.returncode == 0, p.stderr  # the lock of a run that ended (even killed) does not stay
    _manifest_matches(out)
    assert not sio.lock_path(out).exists()


def test_two_maps_into_one_folder_never_leave_a_mixed_folder_called_complete(tmp_path):
    out = tmp_path / "maps"
    a = _start([*MAP, "--grid", "61", "--out", str(out)])  # long enough (10-40 s) for b to start while a runs
    assert _wait_for(sio.lock_path(out).exists, a), a.communicate()
    b = _start([*MAP, "--grid", "5", "--wrench", "1", "0", "0", "0", "0", "0", "--out", str(out)])
    (_, err_a), (_, err_b) = a.communicate(timeout=600), b.communicate(timeout=600)
    assert a.returncode == 0, err_a
    assert b.returncode == 2 and len(err_b.splitlines()) == 1 and "being written by another run" in err_b, err_b
    _manifest_matches(out)
    assert json.loads((out / "indices.json").read_text()) is not None


# ------------------------------------------------------------------------------------------------ signals


def test_sigterm_during_map_leaves_no_temporary_file(tmp_path):
    out = tmp_path / "maps"
    p = _start([*MAP, "--grid", "61", "--out", str(out)])
    caught = _wait_for(lambda: out.is_dir() and any(sio.TMP_SUFFIX in f.name for f in out.iterdir()), p)
    assert caught, f"the run ended before it wrote a temporary file: {p.communicate()}"
    p.send_signal(signal.SIGTERM)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 143, stderr
    assert stdout == "" and stderr.splitlines() == ["spr3pin map: error: terminated by SIGTERM (nothing half-written is left)"]
    assert [f.name for f in out.iterdir() if sio.TMP_SUFFIX in f.name] == []
    assert not (out / sio.MANIFEST).exists()  # an incomplete folder is never called complete
    assert not sio.lock_path(out).exists()


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def test_sigterm_to_a_parallel_sweep_ends_its_workers(tmp_path):
    p = _start([sys.executable, "-m", "spr3pin", "sweep", "--param", "mass.m_P=100:150:200", "--workers", "2",
                "--out", str(tmp_path / "s")])
    assert _wait_for(lambda: len(_children(p.pid)) >= 2, p), p.communicate()
    workers = _children(p.pid)
    time.sleep(0.5)
    p.send_signal(signal.SIGTERM)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 143, stderr
    assert stdout == "" and stderr.splitlines() == ["spr3pin sweep: error: terminated by SIGTERM (nothing half-written is left)"]
    assert _wait_for(lambda: not any(_alive(w) for w in workers), timeout=10), [w for w in workers if _alive(w)]
    assert list(tmp_path.iterdir()) == []
