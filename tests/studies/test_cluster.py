"""The long runs on a real Dask cluster started here: a ``dask scheduler`` process and two ``dask worker``
processes on 127.0.0.1 (one process, one thread each, random free ports), torn down at the end. Each result
equals the serial run's bitwise, also when a worker is killed (SIGKILL) while it computes."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed (pip install 'spr3pin[dask]')")

import spr3pin.cli as _cli  # noqa: E402
from spr3pin.cli import main  # noqa: E402
from spr3pin.closedloop.description import load  # noqa: E402
from spr3pin.fe.opensees import fe_available  # noqa: E402
from spr3pin.paper import fast  # noqa: E402
from spr3pin.studies import machine_map as mmap  # noqa: E402
from spr3pin.studies.parallel import Executor  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
HYBRID5 = ROOT / "machines" / "hybrid5"
#: Hang guards (s): generous, the machine may be loaded.
START_TIMEOUT = 120


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Cluster:
    """The scheduler and worker processes; :meth:`start_worker` adds one (after a test killed one)."""

    def __init__(self) -> None:
        self.port = _free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.procs: list[subprocess.Popen] = []
        self.workers: list[subprocess.Popen] = []
        self.procs.append(self._spawn(["scheduler", "--host", "127.0.0.1", "--port", str(self.port), "--no-dashboard"]))
        self.client = None

    def _spawn(self, argv: list[str]) -> subprocess.Popen:
        return subprocess.Popen([sys.executable, "-m", "dask", *argv], env=ENV, cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)

    def start_worker(self) -> subprocess.Popen:
        p = self._spawn(["worker", self.address, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                         "--no-nanny", "--no-dashboard", "--death-timeout", "60"])
        self.procs.append(p)
        self.workers.append(p)
        return p

    def alive_workers(self) -> list[subprocess.Popen]:
        return [p for p in self.workers if p.poll() is None]

    def wait_for_workers(self, n: int) -> None:
        self.client.wait_for_workers(n, timeout=START_TIMEOUT)

    def close(self) -> None:
        if self.client is not None:
            try:
                self.client.shutdown()  # the scheduler and its workers end
            except Exception:  # noqa: BLE001 - whatever state it is in, the processes are ended below
                self.client.close()
        for p in self.procs:
            _end(p)


def _end(p: subprocess.Popen) -> None:
    """Wait for a process that was told to end; kill it if it does not."""
    try:
        p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait(timeout=20)


@pytest.fixture(scope="module")
def cluster():
    c = Cluster()
    try:
        t0 = time.monotonic()
        while True:  # the scheduler's port open
            try:
                socket.create_connection(("127.0.0.1", c.port), timeout=1).close()
                break
            except OSError:
                if time.monotonic() - t0 > START_TIMEOUT or c.procs[0].poll() is not None:
                    pytest.fail("the dask scheduler did not start")
                time.sleep(0.1)
        c.start_worker()
        c.start_worker()
        c.client = distributed.Client(c.address, timeout=START_TIMEOUT, set_as_default=False)
        c.wait_for_workers(2)
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def hybrid5():
    return load(HYBRID5)


def _equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_cli_map_robot_sweep_and_uncertainty_on_the_cluster_equal_the_serial_runs(cluster, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(mmap, "CHUNK", 8)  # the map's 24 grid poses in 3 chunks, its 4 nodes in one
    runs = {}
    for name, extra in (("serial", []), ("cluster", ["--scheduler", cluster.address])):
        out = tmp_path / name
        out.mkdir()
        assert main(["map", "--robot", str(HYBRID5), "--grid", "2", "--order", "1", "--no-figures", "--out",
                     str(out / "map"), *extra]) == 0
        capsys.readouterr()  # the map's text has its run time
        assert main(["sweep", "--param", "mass.m_P=100:150:3", "--workers", "1", "--out", str(out / "sweep"), "--json",
                     *extra]) == 0
        rows = json.loads(capsys.readouterr().out)["rows"]
        assert main(["uncertainty", "--method", "montecarlo", "--samples", "6", "--seed", "3", "--json", *extra]) == 0
        bands = json.loads(capsys.readouterr().out)
        runs[name] = (dict(np.load(out / "map" / "maps.npz")), ((out / "sweep.csv").read_bytes(), rows), bands)
    (ma, sa, ua), (mb, sb, ub) = runs["serial"], runs["cluster"]
    assert _equal(ma, mb)
    assert main(["map", "--robot", str(HYBRID5), "--grid", "2", "--order", "1", "--no-figures", "--out",
                 str(tmp_path / "pool"), "--workers", "2"]) == 0  # and on two local processes
    assert _equal(ma, dict(np.load(tmp_path / "pool" / "maps.npz")))
    assert sa == sb
    assert ua == ub


@pytest.mark.parametrize("model", ["paper", "completed"])
def test_cli_map_of_the_3spr_on_local_workers_and_the_cluster_equals_the_serial_run(model, cluster, tmp_path, capsys, monkeypatch):
    # The parent's threshold lowered: the serial job of 240 poses runs the compiled kernel (where installed) in
    # chunks of 64, which a worker (its own threshold, 1e5) would not choose for a 64-pose chunk by itself.
    monkeypatch.setattr(fast, "KERNEL_MIN_POSES", 100)
    runs = {}
    for name, extra in (("serial", []), ("pool", ["--workers", "2"]), ("cluster", ["--scheduler", cluster.address])):
        out = tmp_path / name
        assert main(["map", "--model", model, "--grid", "5", "--order", "3", "--orders", "1,2,3", "--symmetry-order", "3",
                     "--chunk", "64", "--no-figures", "--out", str(out), *extra]) == 0
        capsys.readouterr()  # the run time
        runs[name] = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.suffix != ".npz"}, dict(np.load(out / "maps.npz"))
    (fa, ma) = runs["serial"]
    assert "indices.json" in fa and len(ma) >= 6
    for name in ("pool", "cluster"):
        assert runs[name][0] == fa, name
        assert _equal(runs[name][1], ma), name


def _map_runs(argv: list[str], tmp_path: Path, capsys, cluster) -> dict[str, tuple[dict, dict]]:
    """``map`` serially, on two local processes and on the cluster: name -> (file -> bytes but maps.npz, its arrays)."""
    runs = {}
    for name, extra in (("serial", []), ("pool", ["--workers", "2"]), ("cluster", ["--scheduler", cluster.address])):
        out = tmp_path / name
        assert main([*argv, "--no-figures", "--out", str(out), *extra]) == 0
        capsys.readouterr()  # the run time
        runs[name] = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.suffix != ".npz"}, dict(np.load(out / "maps.npz"))
    return runs


@pytest.mark.parametrize("model", ["pinocchio", "pinocchio-component"])
def test_cli_map_of_a_pinocchio_model_on_local_workers_and_the_cluster_equals_the_serial_run(model, cluster, tmp_path, capsys):
    # 72 grid poses, 32 + 4 + 32 nodes of the indices and the convergence table, 2 x 2 x 32 of the symmetry
    # check: chunks of 16 poses, so that each step has several tasks on both workers.
    runs = _map_runs(["map", "--model", model, "--grid", "3", "--order", "2", "--orders", "1,2", "--symmetry-order", "2",
                      "--chunk", "16"], tmp_path, capsys, cluster)
    (fa, ma) = runs["serial"]
    assert json.loads(fa["indices.json"])["model"] == model and "gravity_limbs_lumped" in ma
    for name in ("pool", "cluster"):
        assert runs[name][0] == fa, name
        assert _equal(runs[name][1], ma), name


@pytest.mark.skipif(not fe_available(), reason="OpenSeesPy is not installed (pip install 'spr3pin[fe]')")
def test_cli_map_of_the_fe_frame_on_local_workers_and_the_cluster_equals_the_serial_run(cluster, tmp_path, capsys):
    # 24 grid poses and 4 + 4 + 2 x 4 nodes, one OpenSees solve each, in chunks of 4 poses.
    runs = _map_runs(["map", "--model", "fe", "--grid", "2", "--order", "1", "--orders", "1", "--symmetry-order", "1",
                      "--chunk", "4"], tmp_path, capsys, cluster)
    (fa, ma) = runs["serial"]
    assert json.loads(fa["indices.json"])["model"] == "fe" and "gravity_limbs" in ma and "gravity_limbs_lumped" not in ma
    for name in ("pool", "cluster"):
        assert runs[name][0] == fa, name
        assert _equal(runs[name][1], ma), name


def test_cli_sweep_and_uncertainty_of_a_machine_from_files_on_local_workers_and_the_cluster_equal_the_serial_runs(
        cluster, tmp_path, capsys):
    # One task per sweep point (3) and per Monte Carlo scenario (4), the nodes assembled once in the caller.
    runs = {}
    for name, extra in (("serial", ["--workers", "1"]), ("pool", ["--workers", "2"]), ("cluster", ["--scheduler", cluster.address])):
        out = tmp_path / name
        out.mkdir()
        assert main(["sweep", "--robot", str(HYBRID5), "--param", "mass.platform=20:60:3", "--out", str(out / "sweep"), "--json",
                     *extra]) == 0
        rec = json.loads(capsys.readouterr().out)
        assert main(["uncertainty", "--robot", str(HYBRID5), "--tol", "spring.lumped/limb1=20%", "--tol", "mass.platform=10%",
                     "--method", "montecarlo", "--samples", "4", "--seed", "5", "--grid", "2", "4", "1", "--pose", "0", "-0.2",
                     "1.88", "--json", *extra]) == 0
        bands = json.loads(capsys.readouterr().out)
        runs[name] = ((out / "sweep.csv").read_bytes(), rec["rows"], bands)
    assert len(runs["serial"][1]) == 3 and runs["serial"][2]["scenarios"] == 4
    assert runs["pool"] == runs["serial"]
    assert runs["cluster"] == runs["serial"]


def test_cli_identify_with_a_finite_difference_jacobian_on_local_workers_and_the_cluster_equals_the_serial_run(
        cluster, tmp_path, capsys):
    # Central-difference columns, 2 model calls per fitted parameter, spread over the executor: the fit by
    # --model pinocchio (no exact Jacobian), the design (its 96 poses x 6 load cases) with a fitted length that
    # the closed form's exact derivatives do not cover.
    rows = (ROOT / "docs" / "identify_example" / "measurements.csv").read_text().splitlines()[:5]
    (tmp_path / "rows.csv").write_text("\n".join(rows) + "\n")
    fit_names = ["--model", "pinocchio", "--fit", "compliance.c_nut", "compliance.c_motor"]
    design_names = ["--model", "completed", "--fit", "compliance.c_nut", "mass.l_L"]
    runs = {}
    for name, extra in (("serial", []), ("pool", ["--workers", "2"]), ("cluster", ["--scheduler", cluster.address])):
        out = tmp_path / name
        out.mkdir()
        assert main(["identify", "--data", str(tmp_path / "rows.csv"), *fit_names, "--json", "--out", str(out / "f.toml"),
                     *extra]) == 0
        fit_json = json.loads(capsys.readouterr().out)
        fit_json.pop("out")
        assert main(["identify", "--design", "3", *design_names, "--out", str(out / "plan.csv"), *extra]) == 0
        capsys.readouterr()
        runs[name] = (fit_json, (out / "f.toml").read_bytes(), (out / "plan.csv").read_bytes())
    assert runs["serial"][0]["rows"] == 4 and len(runs["serial"][0]["parameters"]) == 2
    assert runs["pool"] == runs["serial"]
    assert runs["cluster"] == runs["serial"]


def test_modes_map_with_sensitivity_on_the_cluster_equals_the_serial_run(cluster, tmp_path, capsys):
    outs = []
    for name, extra in (("serial", []), ("cluster", ["--scheduler", cluster.address])):
        assert main(["modes", "--map", "--sensitivity", "--grid", "2", "--order", "1", "--no-figures", "--json",
                     "--out", str(tmp_path / name), *extra]) == 0
        outs.append((capsys.readouterr().out, dict(np.load(tmp_path / name / "modes.npz"))))
    assert outs[0][0] == outs[1][0] and _equal(outs[0][1], outs[1][1])
    assert "inertia_sensitivity" in json.loads(outs[0][0])


def test_a_worker_killed_mid_run_is_replaced_and_the_map_equals_the_serial_one(cluster, hybrid5, monkeypatch):
    monkeypatch.setattr(mmap, "CHUNK", 2)  # 12 + 2 tasks: both workers busy for a while
    serial = mmap.machine_map(hybrid5, 2, order=1)
    victim = cluster.alive_workers()[0]
    seen: dict[str, object] = {}

    address = next(a for a, pid in cluster.client.run(os.getpid).items() if pid == victim.pid)

    def kill_when_busy() -> None:  # as soon as the victim holds a task of the run
        t0 = time.monotonic()
        while time.monotonic() - t0 < START_TIMEOUT:
            if cluster.client.processing().get(address):
                os.kill(victim.pid, signal.SIGKILL)
                seen["killed_while_processing"] = True
                return
            time.sleep(0.005)

    killer = threading.Thread(target=kill_when_busy, daemon=True)
    killer.start()
    try:
        dist = mmap.machine_map(hybrid5, 2, order=1, executor=Executor(scheduler=cluster.address))
    finally:
        killer.join(timeout=START_TIMEOUT)
    assert seen.get("killed_while_processing"), "the worker was not killed while it had a task"
    assert victim.wait(timeout=20) == -signal.SIGKILL
    assert _equal(serial.twists, dist.twists) and _equal(serial.means, dist.means)
    cluster.start_worker()  # the cluster of two for whatever runs next
    cluster.wait_for_workers(2)



# ------------------------------------------------------------------------------------------------ signals

needs_sigterm_handler = pytest.mark.skipif(
    not hasattr(_cli, "Terminated"), reason="needs the SIGTERM handler of spr3pin.cli.main (branch hostile, issue 25)")
TERMINATED = "spr3pin map: error: terminated by SIGTERM (nothing half-written is left)"
MAP_ROBOT = [sys.executable, "-m", "spr3pin", "map", "--robot", str(HYBRID5), "--grid", "5", "--order", "2", "--no-figures"]


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


def _wait_for(cond, timeout: float = START_TIMEOUT) -> bool:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        time.sleep(0.01)
    return False


def _terminate(p: subprocess.Popen, out: Path) -> None:
    """SIGTERM to a running map: exit 143, one line, nothing half-written in ``out``."""
    p.send_signal(signal.SIGTERM)
    stdout, stderr = p.communicate(timeout=START_TIMEOUT)
    assert p.returncode == 143, stderr
    assert stdout == "" and stderr.splitlines() == [TERMINATED]
    assert not out.exists() or list(out.iterdir()) == []


@needs_sigterm_handler
def test_sigterm_to_map_robot_on_local_workers_ends_them_and_writes_nothing(tmp_path):
    out = tmp_path / "m"
    p = subprocess.Popen([*MAP_ROBOT, "--workers", "2", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=ENV, cwd=ROOT)
    assert _wait_for(lambda: len(_children(p.pid)) >= 2 or p.poll() is not None), "no pool workers started"
    workers = _children(p.pid)
    assert len(workers) >= 2, p.communicate()
    _terminate(p, out)
    assert _wait_for(lambda: not any(_alive(w) for w in workers), timeout=20), [w for w in workers if _alive(w)]


@needs_sigterm_handler
def test_sigterm_to_map_robot_on_the_cluster_cancels_its_tasks(cluster, tmp_path):
    out = tmp_path / "m"
    p = subprocess.Popen([*MAP_ROBOT, "--scheduler", cluster.address, "--out", str(out)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=ENV, cwd=ROOT)
    assert _wait_for(lambda: any(cluster.client.processing().values()) or p.poll() is not None), "no task reached the cluster"
    assert p.poll() is None, p.communicate()
    _terminate(p, out)
    assert _wait_for(lambda: not any(cluster.client.processing().values()), timeout=30), cluster.client.processing()
