"""Scalar parameters addressed by name: ``section.field`` (``mass.m_P``), the S-joint compliance entries
``compliance.s_joint.J.AB`` (J = 1..3 the revolute joint, AB in xx, yy, zz, xy, xz, yz; setting an
off-diagonal entry sets both symmetric entries) and ``mass.r_G0.x|y|z``. Used by sweeps, tolerances
and finite differences; changes go through :meth:`Params.replace` (so they are validated)."""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

from ..errors import InputError, ParameterError, Spr3pinError
from .params import Params

_AX = {"x": 0, "y": 1, "z": 2, "1": 0, "2": 1, "3": 2}
SJ_ENTRIES = ("xx", "yy", "zz", "xy", "xz", "yz")


def _split(name: str) -> list[str]:
    parts = name.split(".")
    if len(parts) < 2:
        raise ParameterError(f"a parameter is addressed as section.field (e.g. mass.m_P); got {name!r}")
    return parts


def _sj_index(parts: list[str], name: str) -> tuple[int, int, int]:
    if len(parts) != 4 or parts[2] not in ("1", "2", "3") or parts[3] not in SJ_ENTRIES:
        raise ParameterError(f"S-joint entries are compliance.s_joint.J.AB with J in 1..3, AB in {', '.join(SJ_ENTRIES)}; got {name!r}")
    return int(parts[2]) - 1, _AX[parts[3][0]], _AX[parts[3][1]]


def get_value(p: Params, name: str) -> Any:
    """The value of the scalar parameter ``name`` (a float, or a string for a reading)."""
    parts = _split(name)
    sec, fld = parts[0], parts[1]
    obj = getattr(p, sec, None)
    if obj is None or not dataclasses.is_dataclass(obj) or fld not in {f.name for f in dataclasses.fields(obj)}:
        raise ParameterError(f"unknown parameter {name!r}")
    val = getattr(obj, fld)
    if sec == "compliance" and fld == "s_joint":
        j, a, b = _sj_index(parts, name)
        return float(val[j][a][b])
    if isinstance(val, tuple):
        if len(parts) != 3 or parts[2] not in _AX:
            raise ParameterError(f"{sec}.{fld} is a vector: address an entry as {sec}.{fld}.x|y|z (or .1|2|3)")
        return float(val[_AX[parts[2]]])
    if len(parts) != 2:
        raise ParameterError(f"unknown parameter {name!r}")
    return val


def _field_update(p: Params, pending: dict[str, Any], name: str, value: Any) -> None:
    """Record in ``pending`` (``section__field`` -> new field value) the change of the scalar ``name``."""
    get_value(p, name)  # checks the address
    parts = _split(name)
    sec, fld = parts[0], parts[1]
    key = f"{sec}__{fld}"
    cur = pending.get(key, getattr(getattr(p, sec), fld))
    if sec == "compliance" and fld == "s_joint":
        j, a, b = _sj_index(parts, name)
        mats = [[list(row) for row in m] for m in cur]
        mats[j][a][b] = float(value)
        mats[j][b][a] = float(value)
        new: Any = tuple(tuple(tuple(r) for r in m) for m in mats)
    elif isinstance(cur, tuple):
        lst = list(cur)
        lst[_AX[parts[2]]] = float(value)
        new = tuple(lst)
    else:
        new = value if isinstance(value, str) else float(value)
    pending[key] = new


def with_value(p: Params, name: str, value: Any) -> Params:
    """A copy of ``p`` with the scalar parameter ``name`` set to ``value`` (validated)."""
    pending: dict[str, Any] = {}
    _field_update(p, pending, name, value)
    return p.replace(**pending)


def with_values(p: Params, names: Sequence[str], values: Sequence[Any], *, what: str = "point") -> Params:
    """A copy of ``p`` with each ``names[k]`` set to ``values[k]`` (validated once, as a whole); a bad value
    raises an :class:`~spr3pin.errors.InputError` naming the whole ``what`` (e.g. the sweep point) it belongs to."""
    pending: dict[str, Any] = {}
    try:
        for name, v in zip(names, values):
            _field_update(p, pending, name, v)
        return p.replace(**pending) if pending else p
    except Spr3pinError as exc:
        raise InputError(f"{what} {dict(zip(names, values))}: {exc}") from None


def scalar_names(p: Params, sections: tuple[str, ...] = ("geometry", "workspace", "compliance", "mass")) -> list[str]:
    """Every numeric scalar address of the parameter set, in declaration order."""
    out = []
    for sec in sections:
        obj = getattr(p, sec)
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if sec == "compliance" and f.name == "s_joint":
                out += [f"compliance.s_joint.{j}.{ab}" for j in (1, 2, 3) for ab in SJ_ENTRIES]
            elif isinstance(v, tuple):
                out += [f"{sec}.{f.name}.{ax}" for ax in ("x", "y", "z")]
            elif not isinstance(v, str):
                out.append(f"{sec}.{f.name}")
    return out
