"""A machine (its parameters possibly changed, :mod:`.parameters`) written back as the three files every
``--robot`` command reads: ``NAME.urdf`` (the masses set), ``NAME.closures.yaml`` (the gravity set) and a
complete ``NAME.springs.toml`` (every block with its current terms, every beam with its current section
properties, the load groups, tool and workspace). Reading the folder back (:func:`.description.load`) gives
the same machine: the same springs, masses and gravity, with every parameter at its file value. Generic.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from ..errors import InputError
from ..io import check_output_dir, read_text_file, toml_string, write_text_atomic
from .description import CLOSURES_SUFFIX, SPRINGS_SUFFIXES, Machine, Term
from .frames import WORLD
from .parameters import beam_of_block, parameters, source_of, urdf_with_masses

__all__ = ["SPRINGS_FORMAT", "check_machine_out", "closures_yaml", "springs_toml", "write_machine"]

SPRINGS_FORMAT = "spr3pin-springs/1"


def _s(text: str) -> str:
    return toml_string(text)


def _num(v: float) -> str:
    return repr(float(v))


def _arr(a: np.ndarray) -> str:
    a = np.asarray(a, float)
    if a.ndim == 1:
        return "[" + ", ".join(_num(x) for x in a) + "]"
    return "[" + ", ".join(_arr(r) for r in a) + "]"


def _names(xs: list[str] | tuple[str, ...]) -> str:
    return "[" + ", ".join(_s(x) for x in xs) + "]"


def _q_joint(m: Machine, iq: int) -> str:
    """The name of the one-dof joint whose position index is ``iq``."""
    for j in range(1, m.model.njoints):
        if m.model.joints[j].nq == 1 and m.model.idx_qs[j] == iq:
            return str(m.model.names[j])
    raise InputError(f"no joint at position index {iq}")  # pragma: no cover (the reader checked it)


def _v_joint(m: Machine, iv: int) -> str:
    for j in range(1, m.model.njoints):
        if m.model.joints[j].nv == 1 and m.model.idx_vs[j] == iv:
            return str(m.model.names[j])
    raise InputError(f"no joint at velocity index {iv}")  # pragma: no cover


def _term(m: Machine, t: Term) -> list[str]:
    out = ["", "  [[spring.term]]", f"  group = {_s(t.group)}"]
    if t.rest:
        if t.load:
            out.append(f"  load = {_s(t.load)}")
        out.append(f"  along = {_s(str(m.model.names[t.along]))}")
        if t.variable >= 0:
            out += [f"  variable = {_s(_q_joint(m, t.variable))}", f"  offset = {_num(t.offset)}"]
        out += [f"  powers = [{', '.join(str(int(n)) for n in t.powers)}]",
                f"  gravity_rest = [{', '.join(_arr(r) for r in t.rest)}]"]
    elif t.point is not None:
        out += [f"  frame = {_s(str(m.model.frames[t.frame].name))}", f"  point_compliance = {_arr(t.point)}"]
    elif t.variable >= 0:
        out += [f"  variable = {_s(_q_joint(m, t.variable))}", f"  offset = {_num(t.offset)}",
                f"  coefficients = [{', '.join(_arr(c) for c in t.coefficients)}]"]
    else:
        out.append(f"  matrix = {_arr(t.coefficients[0])}")
    return out


def springs_toml(m: Machine) -> str:
    """The complete springs file of ``m`` at its current parameter values."""
    src = source_of(m)
    changed = [p for p in parameters(m) if p.value != p.file_value]
    lines = [f"# Springs of {m.name}.urdf, written by spr3pin from {m.files.get('springs', '(code)')}"
             + (" with:" if changed else " (no parameter changed).")]
    lines += [f"#   {p.name} = {p.value!r} {p.unit} (file: {p.file_value!r})" for p in changed]
    lines += [f"format = {_s(SPRINGS_FORMAT)}"]
    if m.frame != WORLD:
        lines += ["", "[report]", f"frame = {_s(m.frame)}"]
    lines += ["", "[tool]", f"frame = {_s(m.tool_frame)}", f"axis = {_arr(m.tool_axis)}",
              f"orientation_joints = {_names([_v_joint(m, int(i)) for i in m.orientation])}"]
    if m.workspace is not None:
        ws = m.workspace
        lines += ["", "[workspace]", 'shape = "cylinder"', f"centre = {_arr(ws.centre)}", f"axis = {_arr(ws.axis)}",
                  f"radius = {_num(ws.radius)}", f"height = {_num(ws.height)}"]
        if ws.tool_axis is not None:
            lines.append(f"tool_axis = {_arr(ws.tool_axis)}")
        if ws.tool_rotation is not None:
            lines.append(f"tool_rpy = {_arr(pin.rpy.matrixToRpy(np.asarray(ws.tool_rotation, float)))}")
    if m.load_groups:
        lines += ["", "[loads.groups]"]
        lines += [f"{_s(g)} = {_names([str(m.model.names[j]) for j in js])}" for g, js in m.load_groups.items()]
    beams = beam_of_block(src)
    for b in m.blocks:
        if b.name in beams:
            continue
        lines += ["", "[[spring]]", f"name = {_s(b.name)}", f"joints = {_names(b.joints)}", f"kind = {_s(b.kind)}"]
        for t in b.terms:
            lines += _term(m, t)
    current = {p.name: p.value for p in parameters(m)}
    for bm in src.beams:
        lines += ["", "[[beam]]", f"name = {_s(bm.name)}", f"group = {_s(bm.group)}", f"length = {_num(bm.length)}"]
        for p in bm.properties:
            lines += [f"{p.joints_key} = {_names(p.joints)}", f"{p.key} = {_num(current[f'beam.{bm.name}.{p.key}'])}"]
    return "\n".join(lines) + "\n"


def closures_yaml(m: Machine) -> str:
    """The machine's closures file with its current gravity."""
    path = m.files["closures"]
    doc = yaml.safe_load(read_text_file(path, "file", InputError))
    g = m.world.rotation @ np.asarray(m.model.gravity.linear)  # in the world's axes; the turn's round-off -> 0 (as the writers)
    doc["gravity"] = [0.0 if abs(v) < 1e-13 else float(v) for v in g]
    return f"# Loop closures of {m.name}.urdf, written by spr3pin from {path}.\n" + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)


def check_machine_out(m: Machine, out_dir: str | Path, name: str | None = None) -> Path:
    """The output folder of :func:`write_machine`, checked before anything is computed: a writable folder (or a
    new one), not the machine's own, holding no other machine's files. Not locked here: a library call leaves no
    lock behind; the commands that write a machine lock their ``--out`` first (``spr3pin.cli``)."""
    out = check_output_dir(out_dir, "the machine's output folder", lock=False)
    name = name or m.name
    own = {Path(p).resolve().parent for p in m.files.values()}
    if out.exists() and out.resolve() in own:
        raise InputError(f"{out}: is the folder of the machine's own files; write the changed machine to another folder")
    if out.exists():
        others = [p.name for p in out.iterdir() if (p.suffix == ".urdf" and p.name != f"{name}.urdf")
                  or any(p.name.endswith(s) and p.name != f"{name}{SPRINGS_SUFFIXES[0]}" for s in SPRINGS_SUFFIXES)]
        if others:
            raise InputError(f"{out}: holds other machine files ({', '.join(sorted(others))}); choose an empty folder")
    return out


def write_machine(m: Machine, out_dir: str | Path, name: str | None = None) -> dict[str, Path]:
    """Write ``NAME.urdf``, ``NAME.closures.yaml`` and ``NAME.springs.toml`` of ``m`` into ``out_dir`` (module
    docstring); InputError if the folder is the machine's own or holds another machine's files."""
    out = check_machine_out(m, out_dir, name)
    name = name or m.name
    src = source_of(m)
    masses = {p.name[len("mass."):]: p.value for p in parameters(m) if p.kind == "mass" and p.value != p.file_value}
    texts = {"urdf": urdf_with_masses(src.urdf, masses), "closures": closures_yaml(m), "springs": springs_toml(m)}
    out.mkdir(exist_ok=True)
    suffix = {"urdf": ".urdf", "closures": CLOSURES_SUFFIX, "springs": SPRINGS_SUFFIXES[0]}
    return {k: write_text_atomic(out / f"{name}{suffix[k]}", t) for k, t in texts.items()}
