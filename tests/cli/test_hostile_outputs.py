"""Hostile outputs (issue 25): an output never replaces an input of the same run, and never a device, a FIFO,
a socket or a folder; every output location is checked before anything is computed.

Each case runs through ``cli.main`` and must be refused with one line and exit 2, the input (or the device)
untouched: same bytes, same inode, same file type.
"""

from __future__ import annotations

import os
import socket
import stat
from pathlib import Path

import pytest

from spr3pin import io as sio
from spr3pin.errors import InputError

from .test_hostile import POSE, assert_refused, run_main

PARAMS = "[mass]\nm_P = 100.0\n"
DATA = "x,y,z,dy\n0,-0.2,1.42,-3e-4\n0.05,-0.2,1.42,-3.1e-4\n0,-0.25,1.42,-3.2e-4\n0,-0.2,1.45,-3.3e-4\n"


def _state(p: Path) -> tuple:
    st = os.lstat(p)
    body = p.read_bytes() if stat.S_ISREG(st.st_mode) else b""
    return st.st_ino, stat.S_IFMT(st.st_mode), body


def _refused_untouched(command: str, argv: list[str], *watched: Path) -> str:
    before = [_state(p) for p in watched]
    code, out, err = run_main(argv)
    assert_refused(command, argv, Path("."), code, out, err)
    assert out == ""
    assert [_state(p) for p in watched] == before, f"{argv}: an input or device was changed"
    return err


# ------------------------------------------------------------------------------------- same-path outputs


def _same_path_cases(tmp: Path) -> list[tuple[str, list[str], Path]]:
    p, d, poses = tmp / "p.toml", tmp / "d.csv", tmp / "poses.csv"
    p.write_text(PARAMS)
    d.write_text(DATA)
    poses.write_text("x,y,z\n0,-0.2,1.42\n")
    (tmp / "path.csv").write_text("x,y,z\n0,0,1\n0.01,0,1\n")
    (tmp / "maps").mkdir()
    (tmp / "maps" / "params.toml").write_text(PARAMS)
    link = tmp / "p-link.toml"
    link.symlink_to(p)
    hard = tmp / "p-hard.toml"
    os.link(p, hard)
    return [
        ("identify", ["identify", "--data", str(d), "--out", str(d)], d),
        ("identify", ["identify", "--design", "3", "--params", str(p), "--out", str(p)], p),
        ("identify", ["identify", "--data", str(d), "--params", str(p), "--out", str(p)], p),
        ("identify", ["identify", "--data", str(d), "--predict", str(poses), "--out", str(poses)], poses),
        ("identify", ["identify", "--design", "3", "--params", str(p), "--out", str(link)], p),  # through a link
        ("identify", ["identify", "--design", "3", "--params", str(p), "--out", str(hard)], p),  # a hard link: same inode
        ("identify", ["identify", "--design", "3", "--params", str(p), "--out", str(tmp / "." / "p.toml")], p),
        ("viz", ["viz", *POSE, "--params", str(p), "--html", str(p)], p),
        ("sweep", ["sweep", "--param", "mass.m_P=100:150:2", "--workers", "1", "--params", str(p), "--out", str(tmp / "p")], p)
        if False else ("sweep", ["sweep", "--param", "mass.m_P=100:150:2", "--workers", "1", "--params", str(tmp / "s.csv"),
                                 "--out", str(tmp / "s")], tmp / "s.csv"),
        ("map", ["map", "--grid", "3", "--order", "2", "--no-figures", "--params", str(tmp / "maps" / "params.toml"),
                 "--out", str(tmp / "maps")], tmp / "maps" / "params.toml"),
        ("urdf", ["urdf", "--params", str(tmp / "spr3.urdf"), "--out", str(tmp)], tmp / "spr3.urdf"),  # a name urdf writes
        ("deflect", ["deflect", "--robot", "stewart", "--poses", str(tmp / "path.csv"), "--csv", str(tmp / "path.csv")],
         tmp / "path.csv"),  # refused before the path is computed: nothing on stdout
    ]


def test_an_output_never_replaces_an_input_of_the_same_run(tmp_path):
    (tmp_path / "s.csv").write_text(PARAMS)  # a parameter file named like the sweep's output
    (tmp_path / "spr3.urdf").write_text(PARAMS)  # and one named like urdf's
    for command, argv, watched in _same_path_cases(tmp_path):
        err = _refused_untouched(command, argv, watched)
        assert "input of this run" in err, err


def test_a_different_output_name_still_works(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text(PARAMS)
    code, _, err = run_main(["identify", "--design", "3", "--params", str(p), "--out", str(tmp_path / "plan.csv")])
    assert code == 0, err
    assert p.read_text() == PARAMS and (tmp_path / "plan.csv").is_file()
    code, _, err = run_main(["urdf", "--params", str(p), "--out", str(tmp_path)])  # an input in the output folder
    assert code == 0, err
    assert p.read_text() == PARAMS and (tmp_path / "spr3.urdf").is_file()


def test_the_library_may_rewrite_a_file_it_read(tmp_path):
    """Outside a command run, reading a file does not make it an input: params.save over the file loaded works."""
    from spr3pin.spr3 import params as P

    f = tmp_path / "p.toml"
    f.write_text(PARAMS)
    P.save(P.load(f), f)
    assert P.load(f).mass.m_P == 100.0


# ------------------------------------------------------------------------------- devices, FIFOs, folders


@pytest.fixture
def specials(tmp_path) -> dict[str, Path]:
    out = {}
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    out["fifo"] = fifo
    link = tmp_path / "devnull-link"
    link.symlink_to("/dev/null")
    out["link to /dev/null"] = link
    sock = tmp_path / "sock"
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(sock))
    s.close()
    out["socket"] = sock
    if hasattr(os, "mknod"):
        dev = tmp_path / "chardev"
        try:
            os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the device numbers of /dev/null, in tmp
            out["character device"] = dev
        except PermissionError:
            pass
    return out


OUTPUT_FILE_ARGVS = {
    "identify --design --out": (lambda t: ["identify", "--design", "3", "--out", t]),
    "identify --data --out": (lambda t: ["identify", "--data", "{data}", "--out", t]),
    "viz --html": (lambda t: ["viz", *POSE, "--html", t]),
    "sweep prefix": (lambda t: ["sweep", "--param", "mass.m_P=100:150:2", "--workers", "1", "--out", t[:-4]]),
    "compensate --map prefix": (lambda t: ["compensate", "--map", "--grid", "2", "2", "1", "--out", t[:-4]]),
}


@pytest.mark.parametrize("name", sorted(OUTPUT_FILE_ARGVS))
def test_no_output_replaces_a_device_fifo_or_socket(name, specials, tmp_path):
    data = tmp_path / "d.csv"
    data.write_text(DATA)
    assert "fifo" in specials and "link to /dev/null" in specials
    for kind, path in specials.items():
        target = path.with_name(path.name + ".csv")  # the prefix commands write PREFIX.csv
        os.rename(path, target)
        argv = [a.replace("{data}", str(data)) for a in OUTPUT_FILE_ARGVS[name](str(target))]
        err = _refused_untouched(argv[0], argv, target)
        assert "regular file" in err, (kind, err)
        os.rename(target, path)


def test_the_real_dev_null_is_refused_without_being_touched():
    """Asserted on a check only (the write is never attempted): /dev/null is refused as an output."""
    before = os.stat("/dev/null")
    with pytest.raises(InputError, match="character device"):
        sio.check_output_file("/dev/null", "--out")
    with pytest.raises(InputError, match="character device"):
        sio.write_text_atomic(Path("/dev/null"), "x")  # the atomic rename's own guard
    after = os.stat("/dev/null")
    assert (before.st_ino, before.st_mode, before.st_rdev) == (after.st_ino, after.st_mode, after.st_rdev)


OUTPUT_DIR_ARGVS = {
    "map": ["map", "--grid", "3", "--order", "2", "--orders", "1,2", "--symmetry-order", "2", "--no-figures", "--out"],
    "urdf": ["urdf", "--out"],
    "modes --map": ["modes", "--map", "--grid", "2", "--order", "1", "--no-figures", "--out"],
}


#: A file each command writes into its folder (a late one: the check must come before the first is written).
TAKEN = {"map": "params.toml", "urdf": "spr3.xml", "modes --map": "params.toml"}


@pytest.mark.parametrize("name", sorted(OUTPUT_DIR_ARGVS))
def test_an_output_folder_whose_file_names_are_taken_by_folders_or_fifos_is_refused_first(name, tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    first = TAKEN[name]
    (out / first).mkdir()
    (out / "keep.txt").write_text("mine\n")
    before = sorted(p.name for p in out.iterdir())
    _refused_untouched(name.split()[0], [*OUTPUT_DIR_ARGVS[name], str(out)], out / "keep.txt")
    assert sorted(p.name for p in out.iterdir()) == before
    (out / first).rmdir()
    os.mkfifo(out / first)
    _refused_untouched(name.split()[0], [*OUTPUT_DIR_ARGVS[name], str(out)], out / first)


def test_a_name_too_long_for_the_temporary_file_is_refused_before_computing(tmp_path):
    err = _refused_untouched("identify", ["identify", "--design", "3", "--out", str(tmp_path / ("a" * 249))], tmp_path)
    assert str(sio.MAX_NAME) in err
    code, _, err = run_main(["identify", "--design", "3", "--out", str(tmp_path / ("a" * sio.MAX_NAME))])
    assert code == 0, err


def test_an_existing_folder_in_a_place_without_room_for_the_lock_is_locked_inside(tmp_path, monkeypatch):
    out = tmp_path / "o"
    out.mkdir()
    monkeypatch.setattr(sio, "lock_path", lambda folder: tmp_path / "missing" / ".o.lock")  # cannot be created
    sio.lock_output_dir(out, "--out")
    try:
        assert (out / ".spr3pin.lock").read_text().strip() == str(os.getpid())
    finally:
        sio.unlock_output_dirs()
    assert not (out / ".spr3pin.lock").exists()


def test_a_late_refusal_prints_nothing(tmp_path, monkeypatch, capsys):
    """A run that has printed its result and then fails (here: the --csv output refused only when written,
    with --poses taken out of the declared inputs) prints nothing on stdout, even once the held output is
    garbage-collected (io.IOBase flushes on collection)."""
    import gc

    from spr3pin import cli

    path = tmp_path / "path.csv"
    path.write_text("x,y,z\n0,0,1\n0.01,0,1\n")
    monkeypatch.setattr(cli, "INPUT_OPTIONS", tuple(o for o in cli.INPUT_OPTIONS if o != "poses"))
    assert cli.main(["deflect", "--robot", "stewart", "--poses", str(path), "--csv", str(path)]) == 2
    gc.collect()
    out, err = capsys.readouterr()
    assert out == "" and "is an input of this run" in err and len(err.strip().splitlines()) == 1
    assert path.read_text() == "x,y,z\n0,0,1\n0.01,0,1\n"
