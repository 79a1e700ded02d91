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
from ..io import check_output_dir, read_text_file, toml_text, write_text_atomic
from .description import CLOSURES_SUFFIX, SPRINGS_SUFFIXES, Machine, Term
from .frames import WORLD
from .parameters import beam_of_block, parameters, source_of, urdf_with_masses

__all__ = ["SPRINGS_FORMAT", "check_machine_out", "closures_yaml", "springs_toml", "write_machine"]

SPRINGS_FORMAT = "spr3pin-springs/1"


def _arr(a: np.ndarray) -> list:
    """A float array as nested lists of floats (what tomli-w writes)."""
    return np.asarray(a, float).tolist()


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


def _term(m: Machine, t: Term) -> dict:
    out: dict = {"group": t.group}
    if t.rest:
        if t.load:
            out["load"] = t.load
        out["along"] = str(m.model.names[t.along])
        if t.variable >= 0:
            out.update(variable=_q_joint(m, t.variable), offset=float(t.offset))
        out.update(powers=[int(n) for n in t.powers], gravity_rest=[_arr(r) for r in t.rest])
    elif t.point is not None:
        out.update(frame=str(m.model.frames[t.frame].name), point_compliance=_arr(t.point))
    elif t.variable >= 0:
        out.update(variable=_q_joint(m, t.variable), offset=float(t.offset), coefficients=[_arr(c) for c in t.coefficients])
        if t.powers:
            out["powers"] = [int(n) for n in t.powers]
    else:
        out["matrix"] = _arr(t.coefficients[0])
    return out


def springs_toml(m: Machine) -> str:
    """The complete springs file of ``m`` at its current parameter values (TOML through tomli-w; the
    parameters changed listed in its header); InputError (one line) if a value is not finite."""
    src = source_of(m)
    changed = [p for p in parameters(m) if p.value != p.file_value]
    header = [f"Springs of {m.name}.urdf, written by spr3pin from {m.files.get('springs', '(code)')}"
              + (" with:" if changed else " (no parameter changed).")]
    header += [f"  {p.name} = {p.value!r} {p.unit} (file: {p.file_value!r})" for p in changed]
    doc: dict = {"format": SPRINGS_FORMAT}
    if m.frame != WORLD:
        doc["report"] = {"frame": m.frame}
    doc["tool"] = {"frame": m.tool_frame, "axis": _arr(m.tool_axis),
                   "orientation_joints": [_v_joint(m, int(i)) for i in m.orientation]}
    if m.workspace is not None:
        ws = m.workspace
        w: dict = {"shape": "cylinder", "centre": _arr(ws.centre), "axis": _arr(ws.axis), "radius": float(ws.radius),
                   "height": float(ws.height)}
        if ws.tool_axis is not None:
            w["tool_axis"] = _arr(ws.tool_axis)
        if ws.tool_rotation is not None:
            w["tool_rpy"] = _arr(pin.rpy.matrixToRpy(np.asarray(ws.tool_rotation, float)))
        doc["workspace"] = w
    if m.load_groups:
        doc["loads"] = {"groups": {g: [str(m.model.names[j]) for j in js] for g, js in m.load_groups.items()}}
    beams = beam_of_block(src)
    springs = [{"name": b.name, "joints": list(b.joints), "kind": b.kind} | ({"term": [_term(m, t) for t in b.terms]} if b.terms else {})
               for b in m.blocks if b.name not in beams]
    if springs:
        doc["spring"] = springs
    current = {p.name: p.value for p in parameters(m)}
    beam_tables = []
    for bm in src.beams:
        t: dict = {"name": bm.name, "group": bm.group}
        if bm.follow is not None:  # a beam along a joint: its keys as read (it has no section property)
            beam_tables.append(t | dict(bm.follow))
            continue
        t["length"] = float(bm.length)
        for p in bm.properties:
            t[p.joints_key] = list(p.joints)
            t[p.key] = float(current[f"beam.{bm.name}.{p.key}"])
        beam_tables.append(t)
    if beam_tables:
        doc["beam"] = beam_tables
    return toml_text(doc, header)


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
