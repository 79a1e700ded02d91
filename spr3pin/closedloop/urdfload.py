"""A URDF read as the loader trusts nothing: a regular file of bounded size, checked with ElementTree
before Pinocchio parses it, and parsed with urdfdom's own messages (written straight to fd 2) captured.

Checked before Pinocchio sees the text (each failure one :class:`~spr3pin.errors.InputError` naming the
file and the element):

* at most :data:`MAX_ELEMENTS` elements, nested at most :data:`MAX_DEPTH` deep, at most :data:`MAX_LINKS`
  links and joints (Pinocchio 4 crashes, a segmentation fault, on a 5000-link URDF; 2000 load);
* every inertial: a finite mass in [0, :data:`MAX_MASS`] kg (0 only with a zero inertia: a massless
  frame link), a finite positive semi-definite inertia with entries of at most :data:`MAX_INERTIA`
  kg m^2 (urdfdom drops the weight of a ``<mass value="nan">`` and goes on: 36 % of a machine's weight);
* every number Pinocchio or urdfdom reads (origins, axes, limits, dynamics, geometry sizes, colours):
  finite, of magnitude at most :data:`MAX_NUMBER`, with the right count;
* every mesh a local file (a path relative to the URDF, an absolute path or ``file://``) exists, is a regular
  file with a mesh suffix (``package://`` URIs are left to the geometry loader).

What urdfdom still writes to fd 2 while Pinocchio parses is captured (:func:`spr3pin.io.captured_fd2`):
with a parse error it becomes part of the error's one line, after a successful parse one warning.
"""

from __future__ import annotations

import math
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..io import captured_fd2, read_text_file

__all__ = ["MAX_DEPTH", "MAX_ELEMENTS", "MAX_INERTIA", "MAX_LINKS", "MAX_MASS", "MAX_NUMBER", "MAX_URDF_BYTES",
           "MESH_SUFFIXES", "build_geometry", "build_model", "check_urdf", "read_urdf"]

T = TypeVar("T")

#: Limits of a URDF (docs/limits.md): bytes, elements, nesting depth, links (and joints).
MAX_URDF_BYTES = 16 * 1024 * 1024
MAX_ELEMENTS = 200_000
MAX_DEPTH = 32
MAX_LINKS = 1000
#: The largest mass (kg) and inertia entry (kg m^2) of one link, and the largest other number (m, rad, N, ...).
MAX_MASS = 1e6
MAX_INERTIA = 1e6
MAX_NUMBER = 1e6
#: Mesh files the geometry loader (hpp-fcl/assimp) reads.
MESH_SUFFIXES = (".stl", ".dae", ".obj", ".ply", ".3ds", ".fbx", ".glb", ".gltf")

#: Numeric attributes: element tag -> {attribute: count of numbers (0: one or more)}.
_NUMERIC = {
    "origin": {"xyz": 3, "rpy": 3}, "axis": {"xyz": 3}, "limit": {"lower": 1, "upper": 1, "effort": 1, "velocity": 1},
    "dynamics": {"damping": 1, "friction": 1}, "box": {"size": 3}, "cylinder": {"radius": 1, "length": 1},
    "sphere": {"radius": 1}, "mesh": {"scale": 3}, "color": {"rgba": 4}, "mimic": {"multiplier": 1, "offset": 1},
    "safety_controller": {"soft_lower_limit": 1, "soft_upper_limit": 1, "k_position": 1, "k_velocity": 1},
}
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _where(path: Path | str) -> str:
    return f"URDF {path}"


def read_urdf(path: str | Path) -> str:
    """The text of the URDF ``path``: a regular file of at most :data:`MAX_URDF_BYTES` (never a FIFO or a device)."""
    return read_text_file(path, "URDF", InputError, MAX_URDF_BYTES)


def _finite(text: str | None) -> float | None:
    try:
        v = float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _numbers(w: str, el: ET.Element, attr: str, count: int, bound: float) -> list[float]:
    text = el.get(attr)
    parts = [] if text is None else text.split()
    vals = [_finite(t) for t in parts]
    if (count and len(parts) != count) or not parts or any(v is None for v in vals):
        n = {1: "one finite number", 3: "three finite numbers", 4: "four finite numbers"}.get(count, "finite numbers")
        raise InputError(f"{w}: <{el.tag} {attr}={text!r}>: {n} needed")
    if any(abs(v) > bound for v in vals):  # type: ignore[arg-type]
        raise InputError(f"{w}: <{el.tag} {attr}={text!r}>: |value| must be at most {bound:g} (SI units)")
    return vals  # type: ignore[return-value]


def check_urdf(text: str, path: str | Path, base: Path | None = None) -> ET.Element:
    """The root element of the URDF ``text`` (read from ``path``; meshes relative to ``base``), checked as the
    module docstring says; :class:`InputError` naming the file and element otherwise."""
    w = _where(path)
    parser: ET.XMLPullParser = ET.XMLPullParser(events=("start", "end"))
    depth = count = 0
    try:
        parser.feed(text)
        parser.close()
        for event in parser.read_events():
            if event[0] == "start":
                depth += 1
                count += 1
                if depth > MAX_DEPTH:
                    raise InputError(f"{w}: elements nested more than {MAX_DEPTH} deep")
                if count > MAX_ELEMENTS:
                    raise InputError(f"{w}: more than {MAX_ELEMENTS:,} elements")
            else:
                depth -= 1
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputError(f"{w}: not a valid URDF: not valid XML ({exc})") from None
    if root.tag != "robot":
        raise InputError(f"{w}: the root element is <{root.tag}>, not <robot>")
    links, joints = root.findall("link"), root.findall("joint")
    if len(links) > MAX_LINKS or len(joints) > MAX_LINKS:
        raise InputError(f"{w}: {len(links):,} links and {len(joints):,} joints; the limit is {MAX_LINKS:,} each "
                         "(Pinocchio crashes on much larger trees)")
    for link in links:
        name = link.get("name", "?")
        for inertial in link.iter("inertial"):
            mass = inertial.find("mass")
            m = _finite(mass.get("value") if mass is not None else None)
            inertia = inertial.find("inertia")
            vals = [_finite(inertia.get(k)) if inertia is not None else None for k in _INERTIA_KEYS]
            massless = m == 0 and all(v == 0 for v in vals)
            if m is None or not (m > 0 or massless) or m > MAX_MASS:
                raise InputError(f"{w}: link {name}: the mass must be a finite number > 0 and at most {MAX_MASS:g} kg (or 0 "
                                 f"with a zero inertia: a massless link), got {None if mass is None else mass.get('value')!r}")
            if any(v is None for v in vals):
                raise InputError(f"{w}: link {name}: the inertia needs six finite numbers {', '.join(_INERTIA_KEYS)}")
            if any(abs(v) > MAX_INERTIA for v in vals):  # type: ignore[arg-type]
                raise InputError(f"{w}: link {name}: an inertia entry exceeds {MAX_INERTIA:g} kg m^2")
            ixx, ixy, ixz, iyy, iyz, izz = vals
            ev = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float))
            if ev.min() < -1e-12 * max(abs(ev).max(), 1e-300):
                raise InputError(f"{w}: link {name}: the inertia is not positive semi-definite (eigenvalues {ev.tolist()})")
    for tag, attrs in _NUMERIC.items():
        for el in root.iter(tag):
            for attr, n in attrs.items():
                if el.get(attr) is not None:
                    _numbers(w, el, attr, n, MAX_NUMBER)
    for el in root.iter("mesh"):
        _check_mesh(w, el.get("filename"), base)
    return root


def _check_mesh(w: str, filename: str | None, base: Path | None) -> None:
    if not filename:
        raise InputError(f"{w}: a <mesh> has no filename")
    if filename.startswith("package://") or ("://" in filename and not filename.startswith("file://")):
        return
    p = Path(filename.removeprefix("file://"))
    if not p.is_absolute() and base is not None:
        p = base / p
    if not p.is_file():
        raise InputError(f"{w}: mesh {filename!r}: " + ("no such file" if not p.exists() else "not a regular file"))
    if p.suffix.lower() not in MESH_SUFFIXES:
        raise InputError(f"{w}: mesh {filename!r}: not a mesh file (expected one of {', '.join(MESH_SUFFIXES)})")


def _one_line(text: str, limit: int = 300) -> str:
    s = " | ".join(line.strip() for line in text.splitlines() if line.strip())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def build_model(path: str | Path, text: str | None = None) -> pin.Model:
    """The Pinocchio model of the URDF ``path`` (or of its ``text``), checked first (:func:`check_urdf`), urdfdom's
    fd-2 output captured: a parse error is one :class:`InputError` line, messages after a successful parse one
    warning."""
    path = Path(path)
    text = read_urdf(path) if text is None else text
    check_urdf(text, path, path.parent)
    return _quietly(lambda: pin.buildModelFromXML(text), path, "not a valid URDF", "urdfdom")


def build_geometry(model: pin.Model, path: str | Path, kind: pin.GeometryType) -> pin.GeometryModel:
    """The geometry model (visual or collision) of the URDF ``path``, urdfdom's and the mesh loader's fd-2 output
    captured, any failure one :class:`InputError` line."""
    path = Path(path)
    return _quietly(lambda: pin.buildGeomFromUrdf(model, str(path), kind, package_dirs=[str(path.parent)]), path,
                    "cannot load its geometry", "geometry")


def _quietly(build: Callable[[], T], path: Path, failed: str, source: str) -> T:
    """``build()`` with fd 2 captured: its exception (and what it wrote) one InputError line, what it wrote after
    a success one warning."""
    with captured_fd2() as cap:
        try:
            result = build()
        except (ValueError, RuntimeError, OSError) as exc:
            error: str | None = " ".join(str(exc).split())
        else:
            error = None
    said = _one_line(cap.text)
    if error is not None:
        raise InputError(f"{_where(path)}: {failed}: {error}" + (f" ({source}: {said})" if said else ""))
    if said:
        warnings.warn(f"{_where(path)}: {source}: {said}", stacklevel=3)
    return result
