"""Hostile machine files (issue 25): the URDF, closures and springs files of ``--robot`` are held to the promise
of the parameter files. Each mutation of machines/hybrid5 is refused with one line and exit 2, in process
(the matrix) and in real processes (what urdfdom writes straight to fd 2 counts: stderr must still be one line).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from spr3pin.closedloop import urdfload
from spr3pin.errors import InputError

from .test_hostile import assert_refused, run_main

ROOT = Path(__file__).resolve().parents[2]
HYBRID = ROOT / "machines" / "hybrid5"
POSE = ["--pose", "0", "-0.2", "1.42"]
URDF, CLOSURES, SPRINGS = "hybrid5.urdf", "hybrid5.closures.yaml", "hybrid5.springs.toml"


#: the C drive's 1x1 matrix of the hybrid5 springs file (tomli-w writes an array one element a line)
C_DRIVE = r"matrix = \[\s*\[\s*2e-06,\s*\],\s*\]"


def _first(pattern: str, repl: str):
    return lambda text: re.sub(pattern, repl, text, count=1)


def _nth_mass(value: str):
    """The second <mass> (the first link with a real weight) set to ``value``."""
    def edit(text: str) -> str:
        ms = list(re.finditer(r'<mass value="[^"]*"', text))
        m = ms[1]
        return text[:m.start()] + f'<mass value="{value}"' + text[m.end():]
    return edit


def _many_links(n: int):
    def edit(text: str) -> str:
        extra = "".join(f'<link name="x{k}"/><joint name="jx{k}" type="fixed"><parent link="{"x" + str(k - 1) if k else "base"}"/>'
                        f'<child link="x{k}"/></joint>' for k in range(n))
        return text.replace("</robot>", extra + "</robot>")
    return edit


BOMB = "".join(f"l{k}: &l{k} [" + ",".join([f"*l{k - 1}" if k else '"lol"'] * 9) + "]\n" for k in range(9))

#: name -> (file, edit of its text, a word the one-line error must contain)
MUTATIONS = {
    "nan mass": (URDF, _nth_mass("nan"), "mass"),
    "inf mass": (URDF, _nth_mass("inf"), "mass"),
    "negative mass": (URDF, _nth_mass("-2.5"), "mass"),
    "non-numeric mass": (URDF, _nth_mass("heavy"), "mass"),
    "huge mass": (URDF, _nth_mass("1e300"), "mass"),
    "nan inertia": (URDF, _first(r'ixx="[^"]*"', 'ixx="nan"'), "inertia"),
    "indefinite inertia": (URDF, _first(r'ixx="[^"]*"', 'ixx="-5"'), "inertia"),
    "huge inertia": (URDF, _first(r'ixx="[^"]*"', 'ixx="1e30"'), "inertia"),
    "bad visual number": (URDF, _first(r'<box size="[^"]*"', '<box size="0.1 x 0.2"'), "box"),
    "nan origin": (URDF, _first(r'xyz="[^"]*"', 'xyz="0 nan 0"'), "xyz"),
    "huge origin": (URDF, _first(r'xyz="[^"]*"', 'xyz="0 1e300 0"'), "xyz"),
    "not XML": (URDF, lambda t: "<<" + t, "XML"),
    "unknown joint type": (URDF, _first(r'type="revolute"', 'type="bogus"'), "URDF"),
    "unknown parent link": (URDF, _first(r'<parent link="[^"]*"', '<parent link="nolink"'), "URDF"),
    "missing mesh": (URDF, _first(r'<box size="[^"]*" ?/>', '<mesh filename="nothere.stl"/>'), "mesh"),
    "non-mesh mesh": (URDF, _first(r'<box size="[^"]*" ?/>', f'<mesh filename="{CLOSURES}"/>'), "mesh"),
    "5000 links": (URDF, _many_links(5000), "links"),
    "deep XML": (URDF, lambda t: t.replace("</robot>", "<a>" * 100 + "</a>" * 100 + "</robot>"), "deep"),
    "boolean matrix": (SPRINGS, _first(C_DRIVE, "matrix = [[true]]"), "boolean"),
    "400-digit integer": (SPRINGS, _first(C_DRIVE, "matrix = [[1" + "0" * 400 + "]]"), "64 bits"),
    "huge compliance": (SPRINGS, _first(C_DRIVE, "matrix = [[1e300]]"), "at most"),
    "5000-deep array": (SPRINGS, lambda t: t + "\nformat = " + "[" * 5000 + "]" * 5000 + "\n", "deep"),
    "huge gravity": (CLOSURES, _first(r"gravity: \[[^]]*\]", "gravity: [0, -1e300, 0]"), "gravity"),
    "boolean gravity": (CLOSURES, _first(r"gravity: \[[^]]*\]", "gravity: [0, true, 0]"), "boolean"),
    "duplicate key": (CLOSURES, lambda t: t + "\ngravity: [0, 0, -9.81]\n", "twice"),
    "alias bomb": (CLOSURES, lambda t: t + BOMB, "alias"),
    "deep YAML": (CLOSURES, lambda t: t + "\nextra: " + "[" * 100 + "]" * 100 + "\n", "deep"),
}


def _machine(tmp: Path, file: str | None = None, edit=None) -> Path:
    d = tmp / "m"
    d.mkdir()
    for name in (URDF, CLOSURES, SPRINGS):
        shutil.copy(HYBRID / name, d / name)
    if file is not None:
        text = (d / file).read_text()
        new = edit(text)
        assert new != text, "the mutation changed nothing"
        (d / file).write_text(new)
    return d


def test_the_unchanged_machine_runs(tmp_path):
    code, _, err = run_main(["deflect", "--robot", str(_machine(tmp_path)), *POSE])
    assert code == 0 and err == "", err


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_a_bad_machine_file_is_one_line_exit_2(name, tmp_path):
    file, edit, word = MUTATIONS[name]
    d = _machine(tmp_path, file, edit)
    argv = ["deflect", "--robot", str(d), *POSE]
    code, out, err = run_main(argv)
    assert_refused("deflect", argv, d, code, out, err)
    assert word.lower() in err.lower(), err


@pytest.mark.parametrize("kind", ["fifo", "link to /dev/zero", "folder"])
@pytest.mark.parametrize("file", [URDF, CLOSURES, SPRINGS])
def test_a_machine_file_that_is_not_a_regular_file_is_refused_without_hanging(kind, file, tmp_path):
    d = _machine(tmp_path)
    (d / file).unlink()
    if kind == "fifo":
        os.mkfifo(d / file)
    elif kind == "folder":
        (d / file).mkdir()
    else:
        (d / file).symlink_to("/dev/zero")
    for target in (d, d / URDF):
        argv = ["deflect", "--robot", str(target), *POSE]
        code, out, err = run_main(argv)
        assert_refused("deflect", argv, d, code, out, err)


def test_the_largest_accepted_link_count_loads_and_one_more_is_refused(tmp_path):
    text = (HYBRID / URDF).read_text()
    n = len(re.findall(r"<link ", text))
    ok = _many_links(urdfload.MAX_LINKS - n)(text)
    urdfload.check_urdf(ok, "ok.urdf")
    with pytest.raises(InputError, match="links"):
        urdfload.check_urdf(_many_links(urdfload.MAX_LINKS - n + 1)(text), "big.urdf")


def test_the_machine_api_raises_input_errors():
    from spr3pin.closedloop.description import load

    for bad in (None, 3, ["a"], b"machines/hybrid5"):
        with pytest.raises(InputError):
            load(bad)  # type: ignore[arg-type]


# ------------------------------------------------------------------- real processes: fd 2 is one line too

REAL = ["nan mass", "unknown joint type", "unknown parent link", "bad visual number", "5000 links", "alias bomb",
        "non-mesh mesh", "400-digit integer"]


@pytest.mark.parametrize("name", REAL)
def test_a_bad_machine_file_in_a_real_process_writes_one_line_on_fd_2(name, tmp_path):
    file, edit, word = MUTATIONS[name]
    d = _machine(tmp_path, file, edit)
    p = subprocess.run([sys.executable, "-m", "spr3pin", "deflect", "--robot", str(d), *POSE], capture_output=True,
                       text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert p.returncode == 2 and p.stdout == "", p.stderr
    lines = p.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("spr3pin deflect: error: "), p.stderr
    assert word.lower() in p.stderr.lower()
