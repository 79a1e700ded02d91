"""Design data of the 3-SPR (Tables 1-6 of Wang et al. 2015) in SI units, validated, as TOML.

All lengths in m, forces in N, masses in kg, angles in rad, linear compliances in m/N, angular
compliances in rad/(N m). The paper's tables are in mm, 10^-3 um/N (= nm/N) and degrees; the
conversions are made once, here, in :func:`paper_params`.

Readings of garbled or ambiguous data (see ``shared/paper-notes.md``) are parameters or named options
of :class:`Readings`, never hidden constants:

* ``c_x5a5_rjoint`` = 2.816e-8 rad/(N m): Table 2's 10^-3 factor applies to this column too.
* ``c_y4y4_pjoint`` = 62 nm/N (Table 5 "0.062" read in um/N).
* ``c_nut`` = 0.7 nm/N (further digits lost).
* ``c_motor`` = 2.5e-3 rad/(N m): the mantissa is lost in the OCR; **recovered from Table 7** by a
  least-squares fit of its four dominant components (the external row alone gives 2.3e-3, the gravity
  row alone 2.7e-3).
* Table 2's ranges of the limb-body compliances vary with the limb length q: rule ``lbody_q_rule``.
* The sign of rho'' (Section 3.5), the limb self-weight model and the S-joint body frames: options.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

import numpy as np

from ..errors import ParameterError
from ..io import read_text_file, toml_text

if sys.version_info >= (3, 11):
    pass
else:  # pragma: no cover
    pass

__all__ = ["MM", "NM", "Compliance", "Geometry", "Inertia", "Mass", "Matrix3", "Params", "QRule", "Readings", "Rho2Sign", "SFrames", "SelfWeight", "Vector3", "Workspace", "dumps", "from_dict", "load", "loads", "paper_params", "save", "to_dict", "validate"]

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
Vector3 = tuple[float, float, float]

NM = 1e-9  # nm/N (the paper's "10^-3 um/N") in m/N
MM = 1e-3


@dataclass(frozen=True)
class Geometry:
    """Table 1: dimensions of the mechanism (m, rad).

    a1 = |O'A1|, a2 = |O'A2| = |O'A3|, b1 = |OB1|, b2 = |OB2| = |OB3| (Eq. 4), d and e place P in
    {R'} (r_P0 = (0, -d, e), Eq. 3), phi is the cant inclination of the base (Eq. 8). The limb
    directions in the base plane are gamma = (-pi/2, 0, pi): B1 on -y, B2 on +x, B3 on -x, which is the
    layout that Eqs. (6)-(8) imply (beta's denominator has y + b1).
    """

    a1: float = 0.240
    a2: float = 0.220
    b1: float = 0.570
    b2: float = 0.550
    d: float = 0.020
    e: float = 0.477
    phi: float = math.radians(12.0)
    gamma: Vector3 = (-math.pi / 2, 0.0, math.pi)


@dataclass(frozen=True)
class Workspace:
    """Table 1: the task workspace, a cylinder of radius R and height h, axis along z from z = H,
    centred at (x, y) = (0, -f)."""

    H: float = 1.300
    R: float = 0.750
    h: float = 0.240
    f: float = 0.200


@dataclass(frozen=True)
class Compliance:
    """Tables 2-5: component compliances (m/N, rad/(N m)).

    ``s_joint`` holds the three 3x3 linear compliance matrices of the revolute joints inside the S joint,
    each in its own body frame {R_j,i} at B (Table 3 diagonals, Table 4 couplings; Eqs. 29-31).
    """

    c_y4y4_lbody_min: float = 4.431 * NM
    c_y4y4_lbody_max: float = 7.592 * NM
    c_z4z4_lbody: float = 1.6 * NM
    c_y4z4_lbody_min: float = 0.021 * NM
    c_y4z4_lbody_max: float = 0.024 * NM
    c_y5y5_rjoint: float = 0.862 * NM
    c_z5z5_rjoint: float = 0.508 * NM
    c_x5a5_rjoint: float = 2.816e-8
    s_joint: tuple[Matrix3, Matrix3, Matrix3] = (
        ((3.045 * NM, 0.0615 * NM, 0.0472 * NM), (0.0615 * NM, 2.678 * NM, 0.0251 * NM), (0.0472 * NM, 0.0251 * NM, 0.711 * NM)),
        ((0.897 * NM, 0.0524 * NM, 0.0253 * NM), (0.0524 * NM, 0.470 * NM, 0.0367 * NM), (0.0253 * NM, 0.0367 * NM, 0.426 * NM)),
        ((0.483 * NM, 0.0147 * NM, 0.0738 * NM), (0.0147 * NM, 1.039 * NM, 0.0154 * NM), (0.0738 * NM, 0.0154 * NM, 2.146 * NM)),
    )
    c_bearing: float = 1.191 * NM
    c_nut: float = 0.7 * NM
    L0: float = 0.480
    EA: float = 161e6
    lead: float = 0.012
    c_motor: float = 2.5e-3
    c_y4y4_pjoint: float = 62.0 * NM


@dataclass(frozen=True)
class Mass:
    """Table 6: masses and mass centres. ``r_G0`` is G0 in the platform frame {R'} (m); G_i of the limb
    body lies l_L along -s_4,i and t along n_i from A_i (Eq. 9)."""

    m_P: float = 144.5
    m_L: float = 174.0
    r_G0: Vector3 = (-2.51 * MM, -6.66 * MM, 181.26 * MM)
    l_L: float = 0.9351
    t: float = 0.07243
    g: float = 9.81


@dataclass(frozen=True)
class Inertia:
    """Factors on the bodies' rotational inertias about their mass centres (Table 6 gives masses only;
    the approximations are :mod:`spr3pin.spr3.robot`'s): ``limb`` on the limb body's thin-walled tube of
    radius t and length 2 l_L, ``platform`` on the platform's solid cylinder of radius a1 and height e.
    They matter for the modes only (statics needs no inertia)."""

    limb: float = 1.0
    platform: float = 1.0


Rho2Sign = Literal["minus", "printed"]
SelfWeight = Literal["uniform", "point", "none"]
QRule = Literal["linear", "min", "max"]
SFrames = Literal["settled", "r4"]


@dataclass(frozen=True)
class Readings:
    """Named choices among readings of the paper that its text leaves open.

    * ``rho2_sign``: ``"minus"`` (default): rho'' of Eq. (20) is minus the printed Eq. (34), the sign
      that compatibility at B gives; ``"printed"``: as printed.
    * ``self_weight``: the limb body's own-weight sag at B: ``"uniform"`` (default: cantilever from A
      with the weight spread uniformly over [0, 2 l_L]), ``"point"`` (all of it at G) or ``"none"``.
    * ``lbody_q_rule``: Table 2's ranges in q: ``"linear"`` (default: linear between the smallest and
      the largest limb length over the task workspace), ``"min"`` or ``"max"`` (the end values).
    * ``s_joint_frames``: the body frames {R_j,i} of the S joint: ``"settled"`` (x1 = s1, y1 = s2;
      y2 = s2, z2 = s3; frame 3 = {R4}) or ``"r4"`` (all three taken as {R4}).
    """

    rho2_sign: Rho2Sign = "minus"
    self_weight: SelfWeight = "uniform"
    lbody_q_rule: QRule = "linear"
    s_joint_frames: SFrames = "settled"


@dataclass(frozen=True)
class Params:
    """The whole parameter set: geometry, workspace, compliances, masses and readings."""

    geometry: Geometry = field(default_factory=Geometry)
    workspace: Workspace = field(default_factory=Workspace)
    compliance: Compliance = field(default_factory=Compliance)
    mass: Mass = field(default_factory=Mass)
    readings: Readings = field(default_factory=Readings)
    inertia: Inertia = field(default_factory=Inertia)

    def __post_init__(self) -> None:
        validate(self)

    def replace(self, **changes: Any) -> Params:
        """A copy with fields changed, addressed as ``section__field`` (e.g. ``mass__m_P=100.0``)."""
        sections: dict[str, dict[str, Any]] = {}
        for key, value in changes.items():
            if "__" not in key:
                raise ParameterError(f"replace() takes section__field keys, got {key!r}")
            sec, name = key.split("__", 1)
            sections.setdefault(sec, {})[name] = value
        new = {}
        for sec, vals in sections.items():
            if sec not in _SECTIONS:
                raise ParameterError(f"unknown parameter section {sec!r}")
            cur = getattr(self, sec)
            known = {f.name for f in dataclasses.fields(cur)}
            for name in vals:
                if name not in known:
                    raise ParameterError(f"unknown parameter {sec}.{name}")
            new[sec] = dataclasses.replace(cur, **vals)
        return dataclasses.replace(self, **new)


_SECTIONS: dict[str, type] = {
    "geometry": Geometry,
    "workspace": Workspace,
    "compliance": Compliance,
    "mass": Mass,
    "readings": Readings,
    "inertia": Inertia,
}

# Fields that may be zero or negative (coordinates and angles); every other number must be > 0,
# except the compliances, which must be >= 0 (a rigid component has zero compliance).
_SIGNED = {"geometry.gamma", "mass.r_G0", "compliance.s_joint", "geometry.phi", "compliance.c_y4z4_lbody_min", "compliance.c_y4z4_lbody_max"}
_NONNEG_PREFIX = "c_"

#: The shape of each field's value, by its annotation: a number, 3 numbers, three 3x3 matrices.
_SHAPES: dict[str, tuple[int, ...]] = {"float": (), "Vector3": (3,), "tuple[Matrix3, Matrix3, Matrix3]": (3, 3, 3)}
_SHAPE_NAMES = {(): "a number", (3,): "a list of 3 numbers", (3, 3, 3): "three 3x3 matrices (a list of 3 lists of 3 lists of 3 numbers)"}

#: Magnitudes every number must lie within (SI; zero allowed where the field allows it): beyond them the
#: products of the model (m g c l^2, q^3 / c, ...) overflow or underflow double precision.
MAGNITUDE = (1e-30, 1e12)

#: Largest parameter file read (bytes): a parameter set is a few kB.
MAX_FILE_SIZE = 1 << 20


def paper_params() -> Params:
    """The paper's data (Tables 1-6) with the settled readings: the default parameter set."""
    return Params()


def _check_number(name: str, value: Any, *, signed: bool, nonneg: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(f"parameter {name} must be a number, got {_short(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"parameter {name} must be finite, got {v}")
    if v != 0.0 and not MAGNITUDE[0] <= abs(v) <= MAGNITUDE[1]:
        raise ParameterError(f"parameter {name} = {v:g} is out of range: |value| must be 0 or within "
                             f"[{MAGNITUDE[0]:g}, {MAGNITUDE[1]:g}] (SI units)")
    if not signed:
        if nonneg and v < 0:
            raise ParameterError(f"parameter {name} must be >= 0, got {v}")
        if not nonneg and v <= 0:
            raise ParameterError(f"parameter {name} must be > 0, got {v}")
    return v


def _check_psd(name: str, m: np.ndarray) -> None:
    if not np.allclose(m, m.T, rtol=1e-9, atol=0.0):
        raise ParameterError(f"compliance matrix {name} is not symmetric: {m.tolist()}")
    w = np.linalg.eigvalsh(0.5 * (m + m.T))
    if w.min() < -1e-12 * max(abs(w).max(), 1e-300):
        raise ParameterError(f"compliance matrix {name} is not positive semi-definite (eigenvalues {w.tolist()})")


def validate(p: Params) -> None:
    """Raise :class:`ParameterError` naming the field of the first non-physical value."""
    for sec in _SECTIONS:
        obj = getattr(p, sec)
        for f in dataclasses.fields(obj):
            name = f"{sec}.{f.name}"
            value = getattr(obj, f.name)
            options = _options(f.type)
            if options is not None:
                if value not in options:
                    raise ParameterError(f"parameter {name} must be one of {', '.join(options)}; got {value!r}")
                continue
            shape = _SHAPES[str(f.type)]  # the annotation as text (from __future__ import annotations)
            signed = name in _SIGNED
            nonneg = f.name.startswith(_NONNEG_PREFIX)
            entries = _entries(value, shape)
            if entries is None:
                raise ParameterError(f"parameter {name} must be {_SHAPE_NAMES[shape]}, got {_short(value)}")
            for v in entries:
                _check_number(name, v, signed=signed, nonneg=nonneg)
    c = p.compliance
    for j, m in enumerate(c.s_joint, start=1):
        _check_psd(f"compliance.s_joint[{j}]", np.asarray(m, dtype=float))
    for lo, hi in (("c_y4y4_lbody_min", "c_y4y4_lbody_max"), ("c_y4z4_lbody_min", "c_y4z4_lbody_max")):
        if getattr(c, lo) > getattr(c, hi):
            raise ParameterError(f"compliance.{lo} ({getattr(c, lo)}) exceeds compliance.{hi} ({getattr(c, hi)})")
    for tag in ("min", "max"):
        lumped = np.array(
            [[getattr(c, f"c_y4y4_lbody_{tag}"), getattr(c, f"c_y4z4_lbody_{tag}")], [getattr(c, f"c_y4z4_lbody_{tag}"), c.c_z4z4_lbody]]
        )
        _check_psd(f"compliance limb body (y4, z4) at q_{tag}", lumped)
    g = p.geometry
    if g.d >= g.e:
        raise ParameterError(f"geometry.d ({g.d}) must be smaller than geometry.e ({g.e})")


def _entries(value: Any, shape: tuple[int, ...]) -> list[Any] | None:
    """The entries of ``value`` in order if it is nested lists/tuples of exactly ``shape`` (one entry, not a
    sequence, for ``()``); else None."""
    if not shape:
        seq = isinstance(value, (list, tuple, dict, str)) or (isinstance(value, np.ndarray) and value.ndim > 0)
        return None if seq else [value]
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != shape[0]:
        return None
    out: list[Any] = []
    for v in value:
        sub = _entries(v, shape[1:])
        if sub is None:
            return None
        out += sub
    return out


def _short(value: Any, width: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 5] + " ...)"


def _options(tp: Any) -> tuple[str, ...] | None:
    if isinstance(tp, str):
        tp = {"Rho2Sign": Rho2Sign, "SelfWeight": SelfWeight, "QRule": QRule, "SFrames": SFrames}.get(tp, tp)
    if get_origin(tp) is Literal:
        return tuple(get_args(tp))
    return None


# ---------------------------------------------------------------------------------------------- TOML

_UNITS = {
    "geometry": "m, rad",
    "workspace": "m",
    "compliance": "m/N, rad/(N m); s_joint: three 3x3 matrices in the frames {R_j,i}",
    "mass": "kg, m, m/s^2",
    "readings": "named options",
    "inertia": "factors on the rod/plate approximations of the inertias",
}


def to_dict(p: Params) -> dict[str, dict[str, Any]]:
    """Plain nested dict of the parameters (tuples become lists)."""

    def plain(v: Any) -> Any:
        if isinstance(v, tuple):
            return [plain(x) for x in v]
        return v

    return {sec: {f.name: plain(getattr(getattr(p, sec), f.name)) for f in dataclasses.fields(getattr(p, sec))} for sec in _SECTIONS}


def from_dict(data: dict[str, Any], *, partial: bool = False) -> Params:
    """Parameters from a nested dict; a missing section or key is an error unless ``partial``
    (then it keeps the paper's value). Unknown sections or keys are always errors."""
    if not isinstance(data, dict):
        raise ParameterError("parameters must be a table of sections")
    for sec in data:
        if sec not in _SECTIONS:
            raise ParameterError(f"unknown parameter section [{sec}] (known: {', '.join(_SECTIONS)})")
    kwargs = {}
    for sec, cls in _SECTIONS.items():
        given = data.get(sec)
        if given is None:
            if not partial:
                raise ParameterError(f"missing parameter section [{sec}]")
            given = {}
        if not isinstance(given, dict):
            raise ParameterError(f"parameter section [{sec}] must be a table")
        names = {f.name: f for f in dataclasses.fields(cls)}
        for key in given:
            if key not in names:
                raise ParameterError(f"unknown parameter {sec}.{key} (known: {', '.join(names)})")
        vals = {}
        for name in names.keys():
            if name not in given:
                if not partial:
                    raise ParameterError(f"missing parameter {sec}.{name}")
                continue
            vals[name] = _to_tuple(given[name])
        kwargs[sec] = cls(**vals)  # the names are checked above
    return Params(**kwargs)


def _to_tuple(v: Any) -> Any:
    if isinstance(v, list):
        return tuple(_to_tuple(x) for x in v)
    return v


def _toml_value(v: Any) -> Any:
    """A parameter value as tomli-w writes it: str and bool as themselves, every number a float, sequences lists."""
    if isinstance(v, (str, bool)):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)):
        return float(v)
    if isinstance(v, (list, tuple)):
        return [_toml_value(x) for x in v]
    raise ParameterError(f"cannot write {v!r} to TOML")


def dumps(p: Params) -> str:
    """TOML text of the parameters, SI units, one table per section (written by tomli-w; a Params
    holds finite numbers only, :func:`_check_number`)."""
    header = ["spr3pin parameter set (SI units). Generated by spr3pin.spr3.params.dumps.", "Units per section:",
              *(f"  [{sec}]: {unit}" for sec, unit in _UNITS.items())]
    doc = {sec: {k: _toml_value(v) for k, v in vals.items()} for sec, vals in to_dict(p).items()}
    return toml_text(doc, header, ParameterError)


def loads(text: str, *, partial: bool = False) -> Params:
    """Parameters from TOML text (see :func:`from_dict` for ``partial``)."""
    from ..io import load_toml

    data = load_toml(text, "", ParameterError)  # bounded: depth, 64-bit integers
    return from_dict(data, partial=partial)


def load(path: str | Path, *, partial: bool = True) -> Params:
    """Read a parameter file. By default a file may give only the values it changes (``partial``)."""
    path = Path(path)
    text = read_text_file(path, "parameter file", ParameterError, MAX_FILE_SIZE)
    try:
        return loads(text, partial=partial)
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None


def save(p: Params, path: str | Path) -> None:
    """Write the parameters as TOML, atomically (temporary file, then rename)."""
    from ..io import write_text_atomic

    write_text_atomic(Path(path), dumps(p))
