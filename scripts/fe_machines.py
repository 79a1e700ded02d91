"""The FE frame of a machine from files (spr3pin.fe.machine, ``spr3pin fe --robot``) against the generic statics
(spr3pin.closedloop.machine_path.deflect_path) on the shipped machines and on a cantilever beam: the gaps of
docs/fe.md, "Any machine from files".

    python scripts/fe_machines.py                    # print the markdown
    python scripts/fe_machines.py --write docs/fe.md # replace the block between the fe_machines markers
    python scripts/fe_machines.py --check docs/fe.md # exit 1 if that block differs (gaps below 1e-5: round-off, as a bound)
"""

from __future__ import annotations

import argparse
import re
import shutil
import tempfile
from dataclasses import replace
from pathlib import Path

import _docblock
import numpy as np

from spr3pin.closedloop import description as cd
from spr3pin.closedloop.machine import as_pose
from spr3pin.fe import machine as fm
from spr3pin.io import toml_text

ROOT = Path(__file__).resolve().parents[1]
WRENCH = [200.0, -150.0, -400.0, 30.0, 20.0, -10.0]
#: the poses of tests/fe/test_machine.py: (position, tool axis or None)
POSES = {
    "stewart": [([0.03, 0.02, 0.97], None), ([-0.05, 0.04, 0.93], None)],
    "hybrid5": [([0.0, -0.2226, 1.8786], [0.0, 0.0, 1.0]), ([0.2, -0.3, 1.85], [0.1, 0.0, 1.0])],
    "spr3_lumped": [([0.0, -0.2, 1.42], None), ([0.3, -0.4, 1.35], None)],
    # hybrid5 on the 3-SPR's component springs (20-piece limb bodies as joint springs), valid at configuration (1) only
    "hybrid5/component_conf1": [([0.0, -0.2226, 1.8786], [0.0, 0.0, 1.0])],
}
#: the machines of the penalty sweep
SWEPT = ("stewart", "hybrid5", "spr3_lumped")
FACTORS = (1e2, 1e3, 1e4, 1e5, 1e6)  # above 1e6 the gaps are round-off near or above ROUNDOFF: not reproducible
#: a gap below this is the engines' round-off: --check compares it as this bound (it depends on the CPU)
ROUNDOFF = 1e-5
#: a coupled compliance over two revolute joints of the Stewart platform's first S joint (as tests/fe/test_machine.py)
COUPLED_S = '\n[[spring]]\nname = "leg1/s"\njoints = ["leg1_s1", "leg1_s2"]\nkind = "compliance"\ngroup = "s"\nmatrix = [[2e-6, 5e-7], [5e-7, 1e-6]]\n'

CANTILEVER = """<robot name="beam">
  <link name="base"/>
{links}
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="s{n}"/><child link="tip"/><origin xyz="{half} 0 0"/></joint>
</robot>
"""


def cantilever(folder: Path, n: int, length: float, EI: float, EA: float, mass: float) -> cd.Machine:
    """A beam along x of n segments clamped at the base (a [[beam]] with bending about y and axial joints at
    the segment midpoints), its mass in n pieces at the segment midpoints, gravity -z, the tool frame at its tip."""
    seg = length / n
    parts = []
    for k in range(1, n + 1):
        parent = "base" if k == 1 else f"s{k - 1}"
        x = seg / 2 if k == 1 else seg
        parts.append(f'  <link name="a{k}"/>')
        parts.append(f'  <link name="s{k}"><inertial><mass value="{mass / n}"/>'
                     '<inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>')
        parts.append(f'  <joint name="b{k}" type="revolute"><parent link="{parent}"/><child link="a{k}"/><origin xyz="{x} 0 0"/>'
                     '<axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
        parts.append(f'  <joint name="x{k}" type="prismatic"><parent link="a{k}"/><child link="s{k}"/>'
                     '<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>')
    (folder / "beam.urdf").write_text(CANTILEVER.format(links="\n".join(parts), n=n, half=seg / 2))
    names = ", ".join(f'"b{k}", "x{k}"' for k in range(1, n + 1))
    (folder / "beam.closures.yaml").write_text(f"closed_loop: []\ntype: []\nname_mot: []\nname_virtual: [{names}]\n"
                                               "tool_frame: tip\ngravity: [0, 0, -9.81]\n")
    beam = {"name": "beam", "length": float(length), "bending": [f"b{k}" for k in range(1, n + 1)], "EI": float(EI),
            "axial": [f"x{k}" for k in range(1, n + 1)], "EA": float(EA)}
    (folder / "beam.springs.toml").write_text(toml_text({"beam": [beam]}))
    return cd.load(folder)


def _g(x: float) -> str:
    return f"{x:.1e}"


def markdown() -> str:
    L = [("Made by `python scripts/fe_machines.py --write docs/fe.md`. Gap = max |FE − generic| / max |generic|, "
          "of the twists [u; L θ] and of D C D, D = diag(1, 1, 1, L, L, L), L the machine's size (`fe.machine.gaps`); the wrench (200, −150, −400) N, (30, 20, −10) N m at the tool "
          f"frame; the default rigid factor {fm.RIGID_FACTOR:g} with {fm.LEVELS} penalty levels."),
         "",
         "| machine | tool position (m) | tool axis | FE frame | gravity twist dz (mm), dthx (1e-4 rad): FE | generic | gap C | gap external | gap gravity |",
         "| --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    machines = {name: cd.load(ROOT / "machines" / name) for name in POSES}
    for name, poses in POSES.items():
        for position, axis in poses:
            rec = fm.compare(machines[name], as_pose(position, axis), WRENCH)
            fe, gen, gap, el = rec["fe"].parts["gravity"], rec["generic"]["gravity"], rec["gaps"], rec["fe"].elements
            frame = (f"{rec['fe'].nodes} nodes, {el['joint elements']} joints ({el['coupled blocks']} coupled), "
                     f"{el['closures']} closures")
            L.append(f"| {name} | ({', '.join(f'{v:g}' for v in position)}) | {'—' if axis is None else tuple(axis)} | {frame} "
                     f"| {fe[2] * 1e3:.5g}, {fe[3] * 1e4:.5g} | {gen[2] * 1e3:.5g}, {gen[3] * 1e4:.5g} "
                     f"| {_g(gap['compliance'])} | {_g(gap['external'])} | {_g(gap['gravity'])} |")
    L += ["", ("The penalty: the compliance gap at the first pose of each machine against the rigid factor k, with 1, 2 "
          "and 3 penalty levels (the frame at k; at k and k/10 with the first order in 1/k removed; at k, k/10 and "
          "k/100 with the second order removed too). `stewart + coupled S` is the Stewart platform with a coupled "
          "compliance over two revolute joints of one S joint (tests/fe/test_machine.py), whose penalty error has "
          "a second order:"), "",
          "| machine | levels | " + " | ".join(f"{k:.0e}" for k in FACTORS) + " |", "| --- | ---: |" + " ---: |" * len(FACTORS)]
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp) / "stewart"
        shutil.copytree(ROOT / "machines" / "stewart", d)
        springs = d / "stewart.springs.toml"
        springs.write_text(springs.read_text(encoding="utf-8") + COUPLED_S, encoding="utf-8")
        rows = [*((name, machines[name], as_pose(*POSES[name][0])) for name in SWEPT),
                ("stewart + coupled S", cd.load(d), as_pose(*POSES["stewart"][0]))]
        for name, m, pose in rows:
            # the frame at each factor once (one level); the levels from the factors a decade and two below
            recs = [fm.compare(m, pose, WRENCH, rigid_factor=k, levels=1) for k in FACTORS]
            generic = recs[0]["generic_compliance"]
            for levels in (1, 2, 3):
                gaps = [_g(fm.gaps(replace(r["fe"], compliance=fm.richardson([recs[i - j]["fe"].compliance for j in range(levels)])),
                                   generic, r["generic"])["compliance"]) if i >= levels - 1 else "—" for i, r in enumerate(recs)]
                L.append(f"| {name} | {levels} | " + " | ".join(gaps) + " |")
    L += ["", ("A cantilever beam (`[[beam]]`, L = 1.2 m, EI = 3e4 N m², EA = 2e8 N, 12 kg at the segment midpoints, "
               "gravity −z): the FE's beam-columns against the file's N midpoint springs; tip load Fz = −100 N."), "",
          "| N | tip dz FE (mm) | generic (mm) | generic / FE | 1 − 1/(4N²) | gravity dz FE (mm) | generic (mm) | uniform beam w L⁴/(8 EI) (mm) |",
          "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for n in (1, 3, 8, 20):
        with tempfile.TemporaryDirectory() as tmp:
            m = cantilever(Path(tmp), n, 1.2, 3.0e4, 2.0e8, 12.0)
            rec = fm.compare(m, wrench=[0.0, 0.0, -100.0, 0.0, 0.0, 0.0], q=np.zeros(m.model.nq))
        fe, gen = rec["fe"].parts, rec["generic"]
        L.append(f"| {n} | {fe['external'][2] * 1e3:.6g} | {gen['external'][2] * 1e3:.6g} | {gen['external'][2] / fe['external'][2]:.6f} "
                 f"| {1 - 1 / (4 * n * n):.6f} | {fe['gravity'][2] * 1e3:.6g} | {gen['gravity'][2] * 1e3:.6g} "
                 f"| {-12.0 * 9.81 / 1.2 * 1.2**4 / (8 * 3.0e4) * 1e3:.6g} |")
    return "\n".join(L)


def _checked(text: str) -> str:
    """The text with every gap below ROUNDOFF written as the bound (round-off depends on the CPU and BLAS)."""
    return re.sub(r"\b\d\.\de-(\d\d)\b", lambda mt: f"<{ROUNDOFF:.0e}" if float(mt.group(0)) < ROUNDOFF else mt.group(0), text)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    _docblock.add_arguments(ap, "fe_machines")
    args = ap.parse_args()
    return _docblock.finish(args, "fe_machines", markdown(), digits=5, normalise=_checked)


if __name__ == "__main__":
    raise SystemExit(main())
