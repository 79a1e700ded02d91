"""A closed-loop machine from its files: URDF + closures YAML + springs file -> a Pinocchio model with its
closure constraints, its springs and its tool (and, optionally, its workspace). Generic: knows no machine.

Files of a machine (``NAME.urdf`` given, or the one ``NAME.urdf`` of a folder that has a springs file):

* ``NAME.urdf``: the kinematic tree (spring and virtual joints included, as ordinary URDF joints);
* ``NAME.closures.yaml``: the loop closures in the extended-URDF keys ``closed_loop`` (frame pairs),
  ``type`` (``6d``), ``name_mot`` (actuated joints), plus ``name_virtual`` (joints the kinematics holds,
  e.g. spring joints), ``tool_frame`` and ``gravity`` (m/s^2, the URDF's world axes);
* ``NAME.springs.toml`` (or ``.springs.yaml``): the springs, in SI units, in the joint frames:

  ``[[spring]]`` a block over ``joints = [...]`` (the block's coordinates are those joints' values, in
  their URDF frames) with ``kind = "compliance"`` (default) or ``"stiffness"``, and either ``matrix``
  (k x k) or a list of additive ``[[spring.term]]``, each with a ``group`` (a component name, for the
  split of a deflection) and one of
    - ``matrix``: a constant k x k block;
    - ``variable`` (a joint), ``offset`` (m or rad) and ``coefficients`` [M0, M1, ...] (k x k each): the
      block sum_n M_n s^n, s = offset + value of the joint (e.g. a lead screw whose free length is the
      actuator's length); ``powers`` (distinct integers, negative allowed, one per matrix; default 0, 1, ...)
      the n of each M_n (e.g. a beam segment's (L / N) / EI(L) with EI a cubic over a polynomial);
    - ``frame`` and ``point_compliance`` (3 x 3, m/N): a linear compliance given in the axes of a frame of
      the model, seen by the block's prismatic joints: A^T R C R^T A, A = (3, k) their axes in the world
      and R the frame's rotation (the joint-space compliance of a point compliance, as Eqs. 29-31 of the
      3-SPR paper);
    - ``gravity_rest`` [r_0, r_1, ...] (k-vectors, m / (m/s^2)) with ``along`` (a joint), ``powers``
      (integers, default 0, 1, ...), optionally ``variable``/``offset`` and ``load`` (a load group): a rest
      deflection of the block that gravity causes and that scales with it, (g . a) sum_n r_n s^n, a the
      world axis of ``along`` (e.g. the self-weight sag of a body the model keeps rigid;
      :class:`spr3pin.closedloop.statics.SpringBlock` ``gravity_rest``), counted with ``load``'s weight.
  A zero compliance direction is rigid (a constraint row), see :mod:`.statics`.

  ``[[beam]]`` a beam as a chain of equal segments already in the URDF: ``length`` (m), ``bending`` (one
  revolute joint per segment, at its midpoint) with ``EI`` (N m^2), and optionally ``bending2``/``EI2``
  (the other bending plane), ``axial``/``EA`` (prismatic joints, N), ``torsion``/``GJ``: each joint a
  stiffness EI/l (EA/l, GJ/l), l = length / segments (midpoint springs: the tip deflection of a
  cantilever is P L^3 / (3 EI) (1 - 1 / (4 N^2))).

  A ``[[beam]]`` along a joint (:mod:`.beam_layout`): ``along`` (a prismatic joint) and ``offset`` (m) in
  place of ``length``: the beam's length is L = offset + the joint's value, and the loader lays the chain out
  again at every configuration; ``end`` (the joint after the chain, at the beam's end), ``direction`` (the
  beam's axis in the chain's frames, from its root link to ``end``, default [0, 0, 1]); the URDF holds the
  chain for L = offset (hinges at (k - 1/2) offset / N from the end, the bending joint first at each, origins
  without rotation, the chain's joints in ``name_virtual``); optionally ``mass`` (kg) over ``span`` (m): a
  uniform line mass from the end over [0, max(span, L)], at ``mass_offset`` (m) across the axis, shared out as
  point masses on the segments' bodies and the root link (not in the URDF's inertials). Its joint lists
  (``bending``, ``axial``, ...) name the chain; its segments' springs are ``[[spring]]`` blocks (e.g.
  polynomials in ``along``): no section property.

  ``[loads.groups]`` name -> joints whose bodies form a load group (the gravity of each group is
  reported on its own; the rest of the weight as ``other``). A joint's body is its child link and the
  links fixed to it (Pinocchio merges them), not the subtree below it.

  A joint in no block is a free passive joint (actuated joints included: give each its drive's spring or
  a zero compliance); a spherical joint is three revolute joints. docs/machines.md lists these rules.

  ``[tool]`` (optional): ``frame`` (default the closures' ``tool_frame``), ``axis`` (the tool axis in the
  tool frame, default [0, 0, 1]), ``orientation_joints`` (joints that set the tool axis: held at their
  reference value unless a pose gives the axis).

  ``[report]`` (optional): ``frame``, a frame of the URDF fixed in its world, e.g. the 3-SPR's ``paper_R`` (the
  paper's {R} in a z-up world): the frame the machine's numbers are in, both ways: poses, tool axes and the
  workspace are read, and deflections, twists, compliance and gravity torques reported, in its axes about its
  origin (the model is the URDF's tree re-expressed in it, :func:`spr3pin.closedloop.frames.express_in`); the
  closures' ``gravity`` stays in the world's axes. Default (and files without it): the URDF's world.

  ``[workspace]`` (optional): ``shape = "cylinder"``, ``centre`` (m, the cylinder's centre), ``axis``,
  ``radius``, ``height`` (m) and optionally ``tool_axis`` (the world direction of the tool axis over the
  workspace) or ``tool_rpy`` (the tool frame's orientation over it: roll, pitch, yaw in rad, world axes,
  R = Rz(yaw) Ry(pitch) Rx(roll)).

Every error in these files is an :class:`~spr3pin.errors.InputError` of one line naming the file and key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..io import load_toml, load_yaml, read_text_file
from . import beam_layout
from .constraints import frame_anchors
from .frames import WORLD, express_in, fixed_placement, placed
from .urdfload import build_model, read_urdf

__all__ = ["BEAM_PROPERTIES", "CLOSURES_FORMATS", "CLOSURES_SUFFIX", "SPRINGS_SUFFIXES", "BeamProperty", "BeamSpec", "BlockSpec", "Machine", "Source", "Term", "Workspace", "closures_problem", "find_files", "load", "world_model"]

CLOSURES_SUFFIX = ".closures.yaml"
#: The largest gravity (m/s^2) a closures file may give: 100 g.
MAX_GRAVITY = 981.0
#: The largest magnitude of a number of a springs file (SI units: m/N, N/m, m, ...).
MAX_SPRING_NUMBER = 1e12
SPRINGS_SUFFIXES = (".springs.toml", ".springs.yaml", ".springs.yml")


@dataclass(frozen=True)
class Term:
    """One additive part of a spring block's matrix (see the module docstring)."""

    group: str
    coefficients: tuple[np.ndarray, ...] = ()  # constant (one) or polynomial (several) k x k matrices
    variable: int = -1  # q index of the polynomial's joint (-1: constant)
    offset: float = 0.0
    frame: int = -1  # frame id of a point compliance (-1: none)
    point: np.ndarray | None = None  # (3, 3) point compliance in the frame's axes
    rest: tuple[np.ndarray, ...] = ()  # (k,) gravity rest coefficients, one per power
    powers: tuple[int, ...] = ()
    along: int = -1  # joint id whose world axis a projects gravity: rest = (g . a) sum_n r_n s^n
    load: str = ""  # the load group whose weight causes the rest deflection ("" : other)


@dataclass(frozen=True)
class BlockSpec:
    """A spring block of the file: its joints, velocity indices, kind and terms."""

    name: str
    joints: tuple[str, ...]
    idx: tuple[int, ...]
    kind: Literal["compliance", "stiffness"]
    terms: tuple[Term, ...]
    jids: tuple[int, ...] = ()  # Pinocchio joint ids


#: A beam's section properties: (joints key, property key, unit) as in the springs file.
BEAM_PROPERTIES = (("bending", "EI", "N m^2"), ("bending2", "EI2", "N m^2"), ("axial", "EA", "N"), ("torsion", "GJ", "N m^2"))


@dataclass(frozen=True)
class BeamProperty:
    """One section property of a beam (``EI``, ``EI2``, ``EA`` or ``GJ``), its value and the joints (one per
    segment) it acts on; each joint is a stiffness block ``BEAM/JOINT`` of value / segment length."""

    key: str
    joints_key: str
    value: float
    joints: tuple[str, ...]


@dataclass(frozen=True)
class BeamSpec:
    """A ``[[beam]]`` of the file: its name, group, length (m) and section properties."""

    name: str
    group: str
    length: float  # m; a beam along a joint: its length at the joint's zero (``offset``)
    properties: tuple[BeamProperty, ...]
    follow: dict[str, Any] | None = None  # a beam along a joint: its keys as the file gives them (:mod:`.beam_layout`)

    @property
    def segment(self) -> float:
        return self.length / len(self.properties[0].joints)


@dataclass(frozen=True)
class Source:
    """What the files gave, before any parameter was changed (:mod:`.parameters`): the spring blocks (beams'
    included), the beams, the URDF text and the gravity vector (m/s^2)."""

    blocks: tuple[BlockSpec, ...]
    beams: tuple[BeamSpec, ...]
    urdf: str
    gravity: np.ndarray


@dataclass(frozen=True)
class Workspace:
    """A cylindrical workspace: centre (m), unit axis, radius and height (m), optional tool-axis direction or
    tool orientation (a rotation matrix, from ``tool_rpy``)."""

    centre: np.ndarray
    axis: np.ndarray
    radius: float
    height: float
    tool_axis: np.ndarray | None = None
    tool_rotation: np.ndarray | None = None


@dataclass
class Machine:
    """A machine read from its files (see the module docstring); ``q_ref`` = 0 joint values is the URDF's
    reference configuration."""

    name: str
    files: dict[str, Path]
    model: pin.Model
    constraints: list
    actuated: tuple[str, ...]
    act: np.ndarray  # v indices of the actuated joints
    held: np.ndarray  # v indices the kinematics holds (the virtual joints)
    tool_frame: str
    tool_id: int
    tool_axis: np.ndarray  # (3,) the tool axis in the tool frame
    orientation: np.ndarray  # v indices of the orientation joints
    blocks: tuple[BlockSpec, ...]
    load_groups: dict[str, tuple[int, ...]]  # group -> joint ids whose bodies it holds
    workspace: Workspace | None = None
    data: pin.Data = field(default=None, repr=False)
    source: Source | None = field(default=None, repr=False)  # the files' values (None: built in code)
    settings: dict[str, float] = field(default_factory=dict)  # parameters set away from the files (.parameters)
    # the frame of the machine's numbers (``[report] frame``: poses, axes, workspace, gravity and results; the model is
    # the URDF's tree re-expressed in it) and its placement in the URDF's world
    frame: str = WORLD
    world: pin.SE3 = field(default_factory=pin.SE3.Identity, repr=False)
    closures: tuple[tuple[str, str], ...] = ()  # the closures file's frame pairs (6D)
    layouts: tuple[beam_layout.Layout, ...] = ()  # the beams along a joint, laid out again per configuration
    # values computed once per machine by closedloop (orientation mobility, joint limits, the batched statics' data);
    # not copied by replace()
    cache: dict[Any, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.data is None:
            self.data = self.model.createData()

    @property
    def nv(self) -> int:
        return self.model.nv

    def v_index(self, joint: str) -> int:
        return int(self.model.idx_vs[self.model.getJointId(joint)])


# ------------------------------------------------------------------------------------------ reading


class _Where:
    """Builds the one-line messages: ``FILE: key: what is wrong``."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def error(self, key: str, what: str) -> InputError:
        return InputError(f"{self.path}: {key}: {what}" if key else f"{self.path}: {what}")


def _read_mapping(path: Path) -> dict:
    w = _Where(path)
    text = read_text_file(path, "file", InputError)
    doc = load_toml(text, str(path), InputError) if path.suffix == ".toml" else load_yaml(text, str(path), InputError)
    if not isinstance(doc, dict):
        raise w.error("", "expected a mapping of keys at the top level")
    return doc


def _no_bool(w: _Where, key: str, value: Any, what: str) -> None:
    """A boolean where numbers are expected is an error (``matrix = [[true]]`` is not 1 rad/(N m))."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, bool):
            raise w.error(key, f"expected {what}, got the boolean {str(v).lower()}")
        if isinstance(v, (list, tuple)):
            stack.extend(v)


def _bounded(w: _Where, key: str, a: np.ndarray, bound: float = MAX_SPRING_NUMBER) -> np.ndarray:
    if a.size and np.abs(a).max() > bound:
        raise w.error(key, f"|value| must be at most {bound:g} (SI units), got {np.abs(a).max():g}")
    return a


def _matrix(w: _Where, key: str, value: Any, shape: tuple[int, int]) -> np.ndarray:
    _no_bool(w, key, value, f"a {shape[0]} x {shape[1]} matrix of numbers")
    try:
        m = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise w.error(key, f"expected a {shape[0]} x {shape[1]} matrix of numbers") from None
    if m.shape == (1,) and shape == (1, 1):
        m = m.reshape(1, 1)
    if m.shape != shape:
        raise w.error(key, f"expected a {shape[0]} x {shape[1]} matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise w.error(key, "entries must be finite")
    return _bounded(w, key, m)


def _vector(w: _Where, key: str, value: Any, n: int = 3, unit: bool = False, bound: float = MAX_SPRING_NUMBER) -> np.ndarray:
    _no_bool(w, key, value, f"{n} numbers")
    try:
        v = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise w.error(key, f"expected {n} numbers") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise w.error(key, f"expected {n} finite numbers, got {str(value)[:80]}")
    _bounded(w, key, v, bound)
    if unit:
        norm = np.linalg.norm(v)
        if not norm > 0:
            raise w.error(key, "must be a non-zero direction")
        v = v / norm
    return v


def _number(w: _Where, key: str, value: Any, positive: bool = False, bound: float = MAX_SPRING_NUMBER) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= bound:
        raise w.error(key, f"expected a finite number of magnitude at most {bound:g}, got {str(value)[:40]}")
    if positive and not value > 0:
        raise w.error(key, f"must be > 0, got {value!r}")
    return float(value)


def _names(w: _Where, key: str, value: Any) -> list[str]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise w.error(key, f"expected a list of names, got {value!r}")
    return list(value)


def _joint(w: _Where, key: str, model: pin.Model, name: Any) -> int:
    if not isinstance(name, str) or not model.existJointName(name):
        raise w.error(key, f"no joint {name!r} in the URDF")
    j = model.getJointId(name)
    if model.joints[j].nv != 1:
        raise w.error(key, f"joint {name!r} is not a one-degree-of-freedom joint")
    return j


def _unknown(w: _Where, key: str, table: dict, allowed: set[str]) -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise w.error(f"{key}.{extra[0]}" if key else extra[0], f"unknown key (expected one of {', '.join(sorted(allowed))})")


#: the versions of the closures file this reader knows (a file without ``format`` is format 1)
CLOSURES_FORMATS = (1,)


def closures_problem(spec: dict) -> tuple[str, str] | None:
    """(key, what is wrong) when the closures file's ``format`` is not one this reader knows or it asks for
    joint conversions (Gepetto's ``joint_name``/``joint_type``, which spr3pin leaves empty), else None."""
    fmt = spec.get("format", 1)
    if isinstance(fmt, bool) or fmt not in CLOSURES_FORMATS:
        return "format", f"this spr3pin reads closures format {', '.join(map(str, CLOSURES_FORMATS))}, not {fmt!r}"
    for key in ("joint_name", "joint_type"):
        if spec.get(key) not in (None, []):
            return key, ("joint conversions (the Gepetto loader's SPHERICAL, CARDAN, FIXED) are not read by spr3pin: "
                         "write those joints in the URDF and leave the list empty")
    return None


def find_files(path: str | Path) -> dict[str, Path]:
    """{"urdf", "closures", "springs"} paths of the machine at ``path``: a ``NAME.urdf`` file, or a folder
    holding one ``NAME.urdf`` with a springs file (InputError naming what is missing)."""
    path = Path(path)
    if path.suffix == ".urdf":
        if not path.is_file():
            raise InputError(f"{path}: " + ("not a regular file" if path.exists() else "no such file"))
        urdf = path
    else:
        if not path.is_dir():
            raise InputError(f"{path}: no such folder or .urdf file")
        urdfs = sorted(path.glob("*.urdf"))
        with_springs = [u for u in urdfs if any(u.with_name(u.name[:-5] + s).is_file() for s in SPRINGS_SUFFIXES)]
        if len(urdfs) == 1 or len(with_springs) == 1:
            urdf = with_springs[0] if len(with_springs) == 1 else urdfs[0]
        else:
            raise InputError(f"{path}: expected one .urdf file with a springs file, found {len(urdfs)} .urdf and "
                             f"{len(with_springs)} springs files (give the .urdf file itself)")
    stem = urdf.name[: -len(".urdf")]
    closures = urdf.with_name(stem + CLOSURES_SUFFIX)
    if not closures.is_file():
        raise InputError(f"{closures}: no such file (the loop closures of {urdf.name})")
    springs = [urdf.with_name(stem + s) for s in SPRINGS_SUFFIXES if urdf.with_name(stem + s).is_file()]
    if len(springs) != 1:
        raise InputError(f"{urdf.with_name(stem + SPRINGS_SUFFIXES[0])}: " + (
            "no such file (the springs of " + urdf.name + ")" if not springs else "more than one springs file"))
    return {"urdf": urdf, "closures": closures, "springs": springs[0]}


def _term(w: _Where, key: str, t: Any, model: pin.Model, k: int, prismatic: bool) -> Term:
    if not isinstance(t, dict):
        raise w.error(key, "expected a table")
    _unknown(w, key, t, {"group", "matrix", "variable", "offset", "coefficients", "frame", "point_compliance",
                         "gravity_rest", "powers", "along", "load"})
    group = t.get("group", "")
    if not isinstance(group, str):
        raise w.error(f"{key}.group", f"expected a name, got {group!r}")
    kinds = [n for n in ("matrix", "coefficients", "point_compliance", "gravity_rest") if n in t]
    if len(kinds) != 1:
        raise w.error(key, "give exactly one of matrix, coefficients (with variable), point_compliance (with frame), "
                      "gravity_rest (with along)")
    if "gravity_rest" in t:
        return _rest_term(w, key, t, model, k, group)
    if "matrix" in t:
        return Term(group, (_matrix(w, f"{key}.matrix", t["matrix"], (k, k)),))
    if "coefficients" in t:
        if "variable" not in t:
            raise w.error(f"{key}.variable", "missing (the joint the coefficients are a polynomial in)")
        j = _joint(w, f"{key}.variable", model, t["variable"])
        if model.joints[j].nq != 1:
            raise w.error(f"{key}.variable", f"joint {t['variable']!r} has no scalar position (a continuous joint)")
        cs = t["coefficients"]
        if not isinstance(cs, list) or not cs:
            raise w.error(f"{key}.coefficients", "expected a non-empty list of matrices")
        mats = tuple(_matrix(w, f"{key}.coefficients[{n}]", c, (k, k)) for n, c in enumerate(cs))
        powers: tuple[int, ...] = ()
        if "powers" in t:  # files without it: the powers 0, 1, ... (as before)
            powers = _powers(w, f"{key}.powers", t["powers"], len(mats), "coefficients matrix")
        return Term(group, mats, int(model.idx_qs[j]), _number(w, f"{key}.offset", t.get("offset", 0.0)), powers=powers)
    if not prismatic:
        raise w.error(f"{key}.point_compliance", "needs a block of prismatic joints only")
    frame = t.get("frame")
    if not isinstance(frame, str) or not model.existFrame(frame):
        raise w.error(f"{key}.frame", f"no frame {frame!r} in the URDF")
    C = _matrix(w, f"{key}.point_compliance", t["point_compliance"], (3, 3))
    return Term(group, (), frame=int(model.getFrameId(frame)), point=C)


def _powers(w: _Where, key: str, powers: Any, n: int, what: str) -> tuple[int, ...]:
    """``powers``: n distinct integers (negative allowed), one per ``what``."""
    if (not isinstance(powers, list) or len(powers) != n
            or not all(isinstance(p, int) and not isinstance(p, bool) for p in powers)):
        raise w.error(key, f"expected {n} integers, one per {what}")
    if len(set(powers)) != n or any(abs(p) > 32 for p in powers):
        raise w.error(key, f"expected {n} distinct integers of magnitude at most 32, got {powers!r}")
    return tuple(powers)


def _rest_term(w: _Where, key: str, t: dict, model: pin.Model, k: int, group: str) -> Term:
    """A gravity rest term: rest = (g . a) sum_n r_n s^n, a the world axis of joint ``along``, s = offset +
    value of joint ``variable`` (s = 1 without one), powers integers (negative allowed)."""
    if "along" not in t:
        raise w.error(f"{key}.along", "missing (the joint whose world axis gravity is projected on)")
    along = _joint(w, f"{key}.along", model, t["along"])
    rs = t["gravity_rest"]
    if not isinstance(rs, list) or not rs:
        raise w.error(f"{key}.gravity_rest", "expected a non-empty list of vectors, one per power")
    rest = tuple(_vector(w, f"{key}.gravity_rest[{n}]", r, k) for n, r in enumerate(rs))
    powers = _powers(w, f"{key}.powers", t.get("powers", list(range(len(rest)))), len(rest), "gravity_rest vector")
    variable, offset = -1, 0.0
    if "variable" in t:
        j = _joint(w, f"{key}.variable", model, t["variable"])
        if model.joints[j].nq != 1:
            raise w.error(f"{key}.variable", f"joint {t['variable']!r} has no scalar position (a continuous joint)")
        variable, offset = int(model.idx_qs[j]), _number(w, f"{key}.offset", t.get("offset", 0.0))
    elif any(n != 0 for n in powers):
        raise w.error(f"{key}.variable", "missing (the powers need a variable)")
    load = t.get("load", "")
    if not isinstance(load, str):
        raise w.error(f"{key}.load", f"expected a load group name, got {load!r}")
    return Term(group, (), variable, offset, rest=rest, powers=tuple(powers), along=along, load=load)


def _blocks(w: _Where, doc: dict, model: pin.Model) -> tuple[list[BlockSpec], list[BeamSpec], list[beam_layout.Layout]]:
    out: list[BlockSpec] = []
    beam_specs: list[BeamSpec] = []
    layouts: list[beam_layout.Layout] = []
    springs = doc.get("spring", [])
    if not isinstance(springs, list):
        raise w.error("spring", "expected an array of tables ([[spring]])")
    for n, s in enumerate(springs):
        key = f"spring[{n}]"
        if not isinstance(s, dict):
            raise w.error(key, "expected a table")
        _unknown(w, key, s, {"name", "joints", "kind", "matrix", "group", "term"})
        name = s.get("name", key)
        if not isinstance(name, str):
            raise w.error(f"{key}.name", f"expected a name, got {name!r}")
        joints = _names(w, f"{key}.joints", s.get("joints"))
        if not joints:
            raise w.error(f"{key}.joints", "needs at least one joint")
        jids = [_joint(w, f"{key}.joints", model, j) for j in joints]
        kind = s.get("kind", "compliance")
        if kind not in ("compliance", "stiffness"):
            raise w.error(f"{key}.kind", f"is 'compliance' or 'stiffness', not {kind!r}")
        k = len(joints)
        prismatic = all(model.joints[j].shortname().startswith("JointModelP") for j in jids)
        if ("matrix" in s) == ("term" in s):
            raise w.error(key, "give either matrix or [[spring.term]] tables")
        if "matrix" in s:
            terms = [Term(str(s.get("group", name)), (_matrix(w, f"{key}.matrix", s["matrix"], (k, k)),))]
        else:
            ts = s["term"]
            if not isinstance(ts, list) or not ts:
                raise w.error(f"{key}.term", "expected a non-empty array of tables")
            terms = [_term(w, f"{key}.term[{m}]", t, model, k, prismatic) for m, t in enumerate(ts)]
        idx = tuple(int(model.idx_vs[j]) for j in jids)
        out.append(BlockSpec(name, tuple(joints), idx, kind, tuple(terms), tuple(jids)))
    beams = doc.get("beam", [])
    if not isinstance(beams, list):
        raise w.error("beam", "expected an array of tables ([[beam]])")
    for n, b in enumerate(beams):
        key = f"beam[{n}]"
        if not isinstance(b, dict):
            raise w.error(key, "expected a table")
        _unknown(w, key, b, {"name", "group", "length", "bending", "EI", "bending2", "EI2", "axial", "EA", "torsion", "GJ",
                             *FOLLOW_KEYS})
        name = b.get("name", key)
        group = str(b.get("group", name))
        if "bending" not in b:
            raise w.error(f"{key}.bending", "missing (one revolute joint per segment)")
        if "along" in b:
            spec, lay = _follow(w, key, b, model, str(name), group)
            beam_specs.append(spec)
            layouts.append(lay)
            continue
        for fk in FOLLOW_KEYS:
            if fk in b:
                raise w.error(f"{key}.{fk}", "only for a beam along a joint (give along)")
        length = _number(w, f"{key}.length", b.get("length"), positive=True)
        nseg = len(_names(w, f"{key}.bending", b["bending"]))
        if nseg == 0:
            raise w.error(f"{key}.bending", "needs at least one joint")
        seg = length / nseg
        props = []
        for jkey, ekey, _unit in BEAM_PROPERTIES:
            if jkey not in b:
                if ekey in b:
                    raise w.error(f"{key}.{jkey}", f"missing (the joints that {ekey} acts on)")
                continue
            joints = _names(w, f"{key}.{jkey}", b[jkey])
            if len(joints) != nseg:
                raise w.error(f"{key}.{jkey}", f"expected one joint per segment ({nseg}), got {len(joints)}")
            value = _number(w, f"{key}.{ekey}", b.get(ekey), positive=True)
            props.append(BeamProperty(ekey, jkey, value, tuple(joints)))
            stiff = value / seg
            for jn in joints:
                j = _joint(w, f"{key}.{jkey}", model, jn)
                out.append(BlockSpec(f"{name}/{jn}", (jn,), (int(model.idx_vs[j]),), "stiffness",
                                     (Term(group, (np.array([[stiff]]),)),), (j,)))
        beam_specs.append(BeamSpec(name, group, length, tuple(props)))
    seen: dict[int, str] = {}
    for b in out:
        for jname, i in zip(b.joints, b.idx):
            if i in seen:
                raise w.error(f"spring {b.name!r}", f"joint {jname!r} is already in spring {seen[i]!r}")
            seen[i] = b.name
    return out, beam_specs, layouts


#: The keys of a ``[[beam]]`` along a joint (module docstring; :mod:`.beam_layout`).
FOLLOW_KEYS = ("along", "offset", "end", "direction", "mass", "span", "mass_offset")


def _follow(w: _Where, key: str, b: dict, model: pin.Model, name: str, group: str) -> tuple[BeamSpec, beam_layout.Layout]:
    """A ``[[beam]]`` whose length follows a prismatic joint (:mod:`.beam_layout`): its spec and layout, the URDF's
    chain checked to be the midpoint chain of length ``offset`` along ``direction``."""
    if "length" in b:
        raise w.error(f"{key}.length", "a beam along a joint has the length offset + the joint's value: give offset, not length")
    for _jkey, ekey, _unit in BEAM_PROPERTIES:
        if ekey in b:
            raise w.error(f"{key}.{ekey}", "a beam along a joint takes its segments' springs from [[spring]] blocks "
                          "(polynomials in that joint), not from a section property")
    along = _joint(w, f"{key}.along", model, b["along"])
    if not model.joints[along].shortname().startswith("JointModelP"):
        raise w.error(f"{key}.along", f"joint {b['along']!r} is not prismatic")
    offset = _number(w, f"{key}.offset", b.get("offset"), positive=True)
    if "end" not in b:
        raise w.error(f"{key}.end", "missing (the joint after the chain, at the beam's end)")
    if not isinstance(b["end"], str) or not model.existJointName(b["end"]):
        raise w.error(f"{key}.end", f"no joint {b['end']!r} in the URDF")
    end = int(model.getJointId(b["end"]))
    d = _vector(w, f"{key}.direction", b.get("direction", [0.0, 0.0, 1.0]), unit=True)
    mass = _number(w, f"{key}.mass", b.get("mass", 0.0))
    if mass < 0:
        raise w.error(f"{key}.mass", f"must be >= 0, got {mass!r}")
    if mass > 0 and "span" not in b:
        raise w.error(f"{key}.span", "missing (the length over which the mass is spread from the end)")
    span = _number(w, f"{key}.span", b.get("span", offset), positive=True)
    mass_offset = _vector(w, f"{key}.mass_offset", b.get("mass_offset", [0.0, 0.0, 0.0]))
    lists = {jkey: _names(w, f"{key}.{jkey}", b[jkey]) for jkey, _e, _u in BEAM_PROPERTIES if jkey in b}
    nseg = len(lists["bending"])
    if nseg == 0:
        raise w.error(f"{key}.bending", "needs at least one joint")
    listed: dict[int, str] = {}
    for jkey, joints in lists.items():
        if len(joints) != nseg:
            raise w.error(f"{key}.{jkey}", f"expected one joint per segment ({nseg}), got {len(joints)}")
        for jn in joints:
            listed[_joint(w, f"{key}.{jkey}", model, jn)] = jkey
    first = int(model.getJointId(lists["bending"][0]))
    path = beam_layout.chain(model, first, end)
    if path is None or set(path) != set(listed):
        raise w.error(f"{key}.end", f"the joints from {lists['bending'][0]!r} to {b['end']!r} are not the beam's joints "
                      "(the chain must be its segments' joints alone, the first bending joint first)")
    h0 = offset / nseg
    tol = 1e-9 * offset
    steps, across, bodies = [], [], [int(model.parents[first])]
    for j in (*path, end):
        M = model.jointPlacements[j]
        if np.abs(np.asarray(M.rotation) - np.eye(3)).max() > 1e-9:
            raise w.error(f"{key}.end" if j == end else f"{key}.{listed[j]}",
                          f"joint {model.names[j]!r}: a beam's joints along a joint have origins without rotation")
        t = np.asarray(M.translation, float)
        along_d = float(t @ d)
        if j == first:
            want = -(nseg - 0.5)
        elif j == end:
            want = 0.5
        else:
            want = 1.0 if listed[j] == "bending" else 0.0
        if abs(along_d - want * h0) > tol:
            raise w.error(f"{key}.{'end' if j == end else listed[j]}",
                          f"joint {model.names[j]!r} is at {along_d:.9g} m along the direction from the joint before, not "
                          f"{want * h0:.9g} m: the URDF's chain must be the midpoint chain of length offset "
                          f"(hinges at (k - 1/2) offset / N from the end, the bending joint first at each)")
        if j != first and j != end and listed[j] == "bending":
            bodies.append(int(model.parents[j]))
        steps.append(want)
        across.append(t - along_d * d)
    bodies.append(int(model.parents[end]))
    spec = BeamSpec(name, group, offset, (), follow={
        "along": str(b["along"]), "offset": offset, "end": str(b["end"]), "direction": d.tolist(), "mass": mass, "span": span,
        "mass_offset": mass_offset.tolist(), **{k: list(v) for k, v in lists.items()}})
    lay = beam_layout.Layout(name=name, along_q=int(model.idx_qs[along]), offset=offset, segments=nseg, direction=d,
                             joints=(*path, end), steps=tuple(steps), across=np.array(across), bodies=tuple(bodies),
                             base=tuple(model.inertias[j].copy() for j in bodies), mass=mass, span=span, mass_offset=mass_offset)
    return spec, lay


def _workspace(w: _Where, ws: Any) -> Workspace:
    if not isinstance(ws, dict):
        raise w.error("workspace", "expected a table")
    _unknown(w, "workspace", ws, {"shape", "centre", "axis", "radius", "height", "tool_axis", "tool_rpy"})
    if ws.get("shape", "cylinder") != "cylinder":
        raise w.error("workspace.shape", f"only 'cylinder' is supported, not {ws.get('shape')!r}")
    ta, rpy = ws.get("tool_axis"), ws.get("tool_rpy")
    if ta is not None and rpy is not None:
        raise w.error("workspace.tool_rpy", "give tool_axis or tool_rpy, not both (the orientation fixes the axis)")
    return Workspace(
        centre=_vector(w, "workspace.centre", ws.get("centre")),
        axis=_vector(w, "workspace.axis", ws.get("axis", [0.0, 0.0, 1.0]), unit=True),
        radius=_number(w, "workspace.radius", ws.get("radius"), positive=True),
        height=_number(w, "workspace.height", ws.get("height"), positive=True),
        tool_axis=None if ta is None else _vector(w, "workspace.tool_axis", ta, unit=True),
        tool_rotation=None if rpy is None else np.array(pin.rpy.rpyToMatrix(_vector(w, "workspace.tool_rpy", rpy))),
    )


def load(path: str | Path) -> Machine:
    """The :class:`Machine` of the files at ``path`` (a folder or a ``.urdf``; see :func:`find_files`)."""
    if not isinstance(path, (str, Path)):
        raise InputError(f"a machine is a folder or a .urdf path (str or Path), got {type(path).__name__}")
    files = find_files(path)
    wc, ws = (_Where(files[k]) for k in ("closures", "springs"))
    urdf_text = read_urdf(files["urdf"])
    model = build_model(files["urdf"], urdf_text)  # checked, bounded and with urdfdom's fd-2 output captured
    spec = _read_mapping(files["closures"])
    _unknown(wc, "", spec, {"closed_loop", "type", "name_mot", "name_virtual", "tool_frame", "gravity",
                            "reference_pose", "reference_lengths", "format", "joint_name", "joint_type"})
    if (problem := closures_problem(spec)) is not None:
        raise wc.error(*problem)
    pairs = spec.get("closed_loop", [])
    if not isinstance(pairs, list) or not all(isinstance(p, list) and len(p) == 2 for p in pairs):
        raise wc.error("closed_loop", "expected a list of frame pairs [[A, B], ...]")
    for n, p in enumerate(pairs):
        for f in p:
            if not isinstance(f, str) or not model.existFrame(f):
                raise wc.error(f"closed_loop[{n}]", f"no frame {f!r} in {files['urdf'].name}")
    kinds = spec.get("type", ["6d"] * len(pairs))
    if not isinstance(kinds, list) or len(kinds) != len(pairs):
        raise wc.error("type", f"expected one type per closure ({len(pairs)})")
    for n, t in enumerate(kinds):
        if str(t).lower() != "6d":
            raise wc.error(f"type[{n}]", f"only 6d closures are supported, got {t!r}")
    actuated = _names(wc, "name_mot", spec.get("name_mot", []))
    act = np.array([int(model.idx_vs[_joint(wc, "name_mot", model, j)]) for j in actuated], int)
    virtual = _names(wc, "name_virtual", spec.get("name_virtual") or [])
    held = np.array([int(model.idx_vs[_joint(wc, "name_virtual", model, j)]) for j in virtual], int)
    if "gravity" in spec:
        model.gravity = pin.Motion(_vector(wc, "gravity", spec["gravity"], bound=MAX_GRAVITY), np.zeros(3))
    doc = _read_mapping(files["springs"])
    _unknown(ws, "", doc, {"spring", "beam", "loads", "tool", "workspace", "format", "description", "urdf", "pose", "report"})
    frame, world = _report_frame(ws, doc, model, files["urdf"].name)
    if frame != WORLD:  # the machine's numbers in that frame: the model re-expressed in it (gravity included)
        model, world = express_in(model, frame)
    constraints = frame_anchors(model, pairs, kinds)
    tool = doc.get("tool", {})
    if not isinstance(tool, dict):
        raise ws.error("tool", "expected a table")
    _unknown(ws, "tool", tool, {"frame", "axis", "orientation_joints"})
    tool_frame = tool.get("frame", spec.get("tool_frame"))
    if not isinstance(tool_frame, str) or not model.existFrame(tool_frame):
        where, key = (ws, "tool.frame") if "frame" in tool else (wc, "tool_frame")
        raise where.error(key, f"no frame {tool_frame!r} in {files['urdf'].name}")
    tool_axis = _vector(ws, "tool.axis", tool.get("axis", [0.0, 0.0, 1.0]), unit=True)
    orient = _names(ws, "tool.orientation_joints", tool.get("orientation_joints", []))
    orientation = np.array([int(model.idx_vs[_joint(ws, "tool.orientation_joints", model, j)]) for j in orient], int)
    loads = doc.get("loads", {})
    if not isinstance(loads, dict):
        raise ws.error("loads", "expected a table")
    _unknown(ws, "loads", loads, {"groups"})
    groups_doc = loads.get("groups", {})
    if not isinstance(groups_doc, dict):
        raise ws.error("loads.groups", "expected a table of group = [joints]")
    groups = {g: tuple(_joint(ws, f"loads.groups.{g}", model, j) for j in _names(ws, f"loads.groups.{g}", js))
              for g, js in groups_doc.items()}
    blocks, beams, layouts = _blocks(ws, doc, model)
    held_set = set(held.tolist())
    for lay in layouts:
        loose = [str(model.names[j]) for j in lay.joints[:-1] if int(model.idx_vs[j]) not in held_set]
        if loose:
            raise ws.error(f"beam {lay.name!r}", f"joint {loose[0]!r} of a beam along a joint must be held by the kinematics "
                           f"(name_virtual in {files['closures'].name}): its layout follows the joint at the chain's rest")
    if layouts:  # the model laid out at the reference configuration, the beams' masses on their bodies
        beam_layout.place(model, tuple(layouts), pin.neutral(model))
    for b in blocks:
        for n, t in enumerate(b.terms):
            if t.load and t.load not in groups:
                raise ws.error(f"spring {b.name!r} term[{n}].load", f"no load group {t.load!r} in [loads.groups]")
    return Machine(
        name=files["urdf"].name[: -len(".urdf")], files=files, model=model, constraints=constraints,
        actuated=tuple(actuated), act=act, held=held, tool_frame=tool_frame, tool_id=int(model.getFrameId(tool_frame)),
        tool_axis=tool_axis, orientation=orientation, blocks=tuple(blocks), load_groups=groups,
        workspace=_workspace(ws, doc["workspace"]) if "workspace" in doc else None,
        source=Source(tuple(blocks), tuple(beams), urdf_text, np.array(model.gravity.linear, float)),
        frame=frame, world=world, closures=tuple((str(a), str(b)) for a, b in pairs), layouts=tuple(layouts),
    )


def world_model(m: Machine) -> tuple[pin.Model, list]:
    """(the machine's model in the URDF's own world, its closure constraints): the model as a Pinocchio, pybullet or
    MuJoCo user has it (gravity in the world's axes, e.g. -g z); ``m.model`` when the machine's frame is the world."""
    if m.frame == WORLD:
        return m.model, list(m.constraints)
    model = placed(m.model, m.world)
    return model, frame_anchors(model, m.closures, ["6d"] * len(m.closures))


def _report_frame(w: _Where, doc: dict, model: pin.Model, urdf: str) -> tuple[str, pin.SE3]:
    """(``[report] frame``, its placement in the URDF's world): :data:`~.frames.WORLD` and the identity without it."""
    report = doc.get("report", {})
    if not isinstance(report, dict):
        raise w.error("report", "expected a table")
    _unknown(w, "report", report, {"frame"})
    frame = report.get("frame", WORLD)
    if not isinstance(frame, str) or not frame:
        raise w.error("report.frame", f"expected the name of a frame of {urdf}, got {frame!r}")
    if frame == WORLD:
        return frame, pin.SE3.Identity()
    if not model.existFrame(frame):
        raise w.error("report.frame", f"no frame {frame!r} in {urdf}")
    try:
        return frame, fixed_placement(model, frame)
    except InputError as e:
        raise w.error("report.frame", str(e)) from None

