"""The named parameters of a machine from files (:class:`~.description.Machine`): list them, set them. Generic.

Names (every value in SI units; a scale is a pure number, 1 in the files):

* ``spring.NAME`` — the scale s of the spring block NAME (its ``name`` in the springs file). It multiplies
  the block's matrix as the file gives it, every term: a **compliance** block's compliance is s C (and its
  gravity rest, a deflection of that compliance, s r), a **stiffness** block's stiffness s K (its compliance
  C / s, its gravity rest r / s). The twist's derivative in it is exact through the unit-load method
  (:mod:`.derivatives`): d t / d s = share / s for a compliance block, -share / s for a stiffness block.
* ``spring.NAME.GROUP`` — the scale of the terms of block NAME in component group GROUP (listed for a block
  whose terms are in two or more groups; a block with one group has only ``spring.NAME``). A term's factor is
  the block's scale times its group's.
* ``beam.NAME.EI`` (``EI2``, ``EA``, ``GJ``) — a ``[[beam]]``'s section property (N m^2, N m^2, N, N m^2):
  each of its segment joints is a stiffness value / segment length. A beam's joints are not ``spring.*``.
* ``mass.LINK`` — the mass (kg) of a URDF link that has an ``<inertial>`` with a mass > 0 (massless links
  are frames, not bodies). Its rotational inertia scales
  with the mass and its centre of mass stays (a link of zero mass keeps its inertia tensor); the Pinocchio
  model is rebuilt from the URDF with the new inertial, so links merged by fixed joints stay consistent. The
  gravity rest terms of the springs file are the file's data and do not follow the masses.
* ``gravity`` — |g| (m/s^2) along the files' gravity direction (everything gravity causes, rests included,
  is linear in it).

:func:`with_values` returns a new :class:`Machine` (the given one untouched); its ``settings`` hold every
value set away from the files, so :func:`parameters` of it reports them (``file_value`` the files').
:mod:`.export` writes such a machine back as files that read as the same machine.
"""

from __future__ import annotations

import difflib
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from ..errors import InputError
from .description import BEAM_PROPERTIES, BlockSpec, Machine, Source, Term
from .frames import WORLD, express_in

__all__ = ["INERTIA_KEYS", "Parameter", "beam_of_block", "link_masses", "parameter_names", "parameters", "source_of", "spring_groups", "unknown_name", "urdf_with_masses", "values", "with_values"]

INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_UNITS = {key: unit for _, key, unit in BEAM_PROPERTIES}


@dataclass(frozen=True)
class Parameter:
    """A named parameter: its current value, the files' value, its unit and what it is."""

    name: str
    value: float
    unit: str
    description: str
    file_value: float

    @property
    def kind(self) -> str:
        """``spring``, ``beam``, ``mass`` or ``gravity``."""
        return self.name.split(".", 1)[0]


def source_of(m: Machine) -> Source:
    """The files' values of ``m`` (InputError for a machine built in code, which has none)."""
    if m.source is None:
        raise InputError(f"machine {m.name!r} was not read from files: it has no named parameters")
    return m.source


def beam_of_block(src: Source) -> dict[str, tuple[str, str]]:
    """Block name -> (beam name, property key) of every beam segment block."""
    return {f"{b.name}/{j}": (b.name, p.key) for b in src.beams for p in b.properties for j in p.joints}


def spring_groups(block: BlockSpec) -> list[str]:
    """The distinct component groups of a block's terms, in file order."""
    return list(dict.fromkeys(t.group for t in block.terms))


def link_masses(urdf: str) -> dict[str, float]:
    """Link name -> mass (kg) of every link with an ``<inertial>`` in the URDF text."""
    out = {}
    for link in ET.fromstring(urdf).iter("link"):
        mass = link.find("inertial/mass")
        if mass is not None:
            out[str(link.get("name"))] = float(mass.get("value", "0"))
    return out


def urdf_with_masses(urdf: str, masses: Mapping[str, float]) -> str:
    """The URDF text with the links' masses set (module docstring: the inertia tensor scales with the mass,
    the centre of mass stays); unchanged text when ``masses`` is empty."""
    if not masses:
        return urdf
    root = ET.fromstring(urdf)
    for link in root.iter("link"):
        name = str(link.get("name"))
        if name not in masses:
            continue
        mass = link.find("inertial/mass")
        if mass is None:
            raise InputError(f"link {name!r} has no <inertial>")
        m0, m1 = float(mass.get("value", "0")), float(masses[name])
        mass.set("value", repr(m1))
        inertia = link.find("inertial/inertia")
        if inertia is not None and m0 > 0:
            for k in INERTIA_KEYS:
                if k in inertia.attrib:
                    inertia.set(k, repr(float(inertia.get(k, "0")) * m1 / m0))
    return ET.tostring(root, encoding="unicode")


def _describe(src: Source, m: Machine) -> list[tuple[str, float, str, str]]:
    """(name, file value, unit, description) of every parameter, in order."""
    beams = beam_of_block(src)
    out: list[tuple[str, float, str, str]] = []
    for b in src.blocks:
        if b.name in beams:
            continue
        what = "compliance x s" if b.kind == "compliance" else "stiffness x s (compliance / s)"
        out.append((f"spring.{b.name}", 1.0, "1", f"scale of spring block {b.name} ({what}; joints {', '.join(b.joints)})"))
        groups = spring_groups(b)
        if len(groups) > 1:
            for grp in groups:
                n = sum(t.group == grp for t in b.terms)
                out.append((f"spring.{b.name}.{grp}", 1.0, "1", f"scale of the {n} term{'s' if n > 1 else ''} of group {grp} in block {b.name}"))
    for bm in src.beams:
        for p in bm.properties:
            out.append((f"beam.{bm.name}.{p.key}", p.value, _UNITS[p.key],
                        f"beam {bm.name}: {p.key} of its {len(p.joints)} {p.joints_key} segment joints (length {bm.length:g} m)"))
    for link, mass in link_masses(src.urdf).items():
        if not mass > 0:
            continue  # a massless frame link (a placeholder), not a body
        out.append((f"mass.{link}", mass, "kg", f"mass of link {link} (its inertia tensor scales with it, its centre of mass stays)"))
    g = float(np.linalg.norm(src.gravity))
    where = "along (" + ", ".join(f"{v / g:+.3g}" for v in src.gravity) + ")" if g > 0 else "the files give none"
    out.append(("gravity", g, "m/s^2", f"gravitational acceleration, {where}"))
    names = [n for n, *_ in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"machine {m.name!r}: parameter name {dup[0]!r} is given twice (rename a spring block or group)")
    return out


def parameters(m: Machine) -> tuple[Parameter, ...]:
    """Every named parameter of ``m`` with its current value (module docstring)."""
    src = source_of(m)
    return tuple(Parameter(n, float(m.settings.get(n, v)), u, d, v) for n, v, u, d in _describe(src, m))


def parameter_names(m: Machine) -> list[str]:
    return [p.name for p in parameters(m)]


def values(m: Machine) -> dict[str, float]:
    """name -> current value."""
    return {p.name: p.value for p in parameters(m)}


def unknown_name(name: str, known: list[str]) -> InputError:
    """The error of a name that is not a parameter, with the closest known names."""
    close = difflib.get_close_matches(name, known, n=4, cutoff=0.5)
    hint = f"; closest: {', '.join(close)}" if close else f"; known names start with {', '.join(sorted({k.split('.')[0] + '.' for k in known}))}"
    return InputError(f"no parameter {name!r} in this machine{hint} (spr3pin params --robot lists them)")


def _checked(p: Parameter, value: object) -> float:
    if isinstance(value, bool):
        raise InputError(f"{p.name}: expected a number, got {value!r}")
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{p.name}: expected a number, got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{p.name}: must be finite, got {v!r}")
    if p.kind in ("spring", "beam") and not v > 0:
        raise InputError(f"{p.name}: must be > 0 (a {'scale' if p.kind == 'spring' else 'section property'}), got {v!r}")
    if not v >= 0:
        raise InputError(f"{p.name}: must be >= 0 {p.unit}, got {v!r}")
    return v


def _scale_term(t: Term, f: float, kind: str) -> Term:
    if f == 1.0:
        return t
    rest = f if kind == "compliance" else 1.0 / f
    return replace(t, coefficients=tuple(c * f for c in t.coefficients), point=None if t.point is None else t.point * f,
                   rest=tuple(r * rest for r in t.rest))


def _blocks(src: Source, settings: Mapping[str, float]) -> tuple[BlockSpec, ...]:
    beams = beam_of_block(src)
    seg = {bm.name: bm.segment for bm in src.beams}
    out = []
    for b in src.blocks:
        if b.name in beams:
            beam, key = beams[b.name]
            v = settings.get(f"beam.{beam}.{key}")
            out.append(b if v is None else replace(b, terms=(Term(b.terms[0].group, (np.array([[v / seg[beam]]]),)),)))
            continue
        s = settings.get(f"spring.{b.name}", 1.0)
        out.append(replace(b, terms=tuple(_scale_term(t, s * settings.get(f"spring.{b.name}.{t.group}", 1.0), b.kind)
                                          for t in b.terms)))
    return tuple(out)


def _model(m: Machine, src: Source, settings: Mapping[str, float]) -> pin.Model:
    masses = {k[len("mass."):]: v for k, v in settings.items() if k.startswith("mass.")}
    old = {k[len("mass."):]: v for k, v in m.settings.items() if k.startswith("mass.")}
    g = settings.get("gravity")
    g0 = float(np.linalg.norm(src.gravity))
    gvec = src.gravity if g is None else (src.gravity / g0 * g if g0 > 0 else np.zeros(3))
    if g is not None and g > 0 and not g0 > 0:
        raise InputError("gravity: the files give no gravity direction (closures' gravity is zero), so |g| cannot be set")
    if masses == old and np.array_equal(gvec, np.asarray(m.model.gravity.linear)):
        return m.model
    if masses != old:  # the URDF's tree in its world, then in the machine's frame (closedloop.frames)
        model = pin.buildModelFromXML(urdf_with_masses(src.urdf, masses))
        if m.frame != WORLD:
            model = express_in(model, m.frame)[0]
    else:
        model = m.model.copy()
    model.gravity = pin.Motion(np.asarray(gvec, float), np.zeros(3))
    return model


def with_values(m: Machine, new: Mapping[str, object]) -> Machine:
    """A new machine with the named parameters at the given values (module docstring); InputError for an
    unknown name (with the closest ones), a non-finite value, a negative one (or a zero scale or section property)."""
    src = source_of(m)
    table = {p.name: p for p in parameters(m)}
    settings = dict(m.settings)
    for name, value in new.items():
        if name not in table:
            raise unknown_name(name, list(table))
        settings[name] = _checked(table[name], value)
    if settings == m.settings:
        return replace(m, data=None, settings=settings)
    return replace(m, model=_model(m, src, settings), data=None, blocks=_blocks(src, settings), settings=settings)
