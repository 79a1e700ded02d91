"""Springs files: per joint (or group of joints) a stiffness or compliance block, written and read as TOML.

A springs file goes with a URDF: each ``[[spring]]`` names the URDF joints it acts on, in order, and a
symmetric positive semi-definite block over their coordinates, i.e. in the joint frames (a prismatic
joint's coordinate is the displacement along its axis, a revolute's the rotation about it)::

    # comment lines
    format = 1
    urdf = "spr3_lumped.urdf"            # the URDF whose joints are named (optional)
    pose = [0.0, -0.2, 1.42]             # optional: where pose-dependent blocks were evaluated (m)

    [[spring]]
    name = "lumped/limb1"                # unique
    joints = ["limb1_p", "limb1_y4"]     # 1-DOF joints of the URDF
    kind = "compliance"                  # or "stiffness"
    matrix = [[1.1e-8, 2.0e-10], [2.0e-10, 3.1e-8]]   # SI: m/N, rad/(N m), m/(N m) ... (stiffness: the inverse units)

:func:`springs_text` writes one, :func:`read_springs` reads and checks it (one-line :class:`InputError`
naming the file and the key), :func:`to_springs` maps the blocks onto a Pinocchio model's velocity indices
(:class:`spr3pin.closedloop.statics.Springs`). :func:`principal_springs` splits a coupled block into uncoupled
springs along its principal axes (for tools whose joints carry one scalar spring, e.g. MuJoCo).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["FORMAT", "SpringSpec", "principal_springs", "read_springs", "springs_text", "to_springs"]

#: The version of the file format written by :func:`springs_text`.
FORMAT = 1


@dataclass(frozen=True)
class SpringSpec:
    """One block of a springs file: ``matrix`` (k, k) over the coordinates of the ``joints`` (k names)."""

    name: str
    joints: tuple[str, ...]
    kind: Literal["compliance", "stiffness"]
    matrix: NDArray[np.float64]

    def __post_init__(self) -> None:
        m = np.atleast_2d(np.asarray(self.matrix, dtype=float))
        k = len(self.joints)
        if k == 0 or m.shape != (k, k):
            raise InputError(f"spring {self.name!r}: matrix is {m.shape}, expected ({k}, {k}) for joints {list(self.joints)}")
        if self.kind not in ("compliance", "stiffness"):
            raise InputError(f"spring {self.name!r}: kind must be 'compliance' or 'stiffness', not {self.kind!r}")
        if not np.all(np.isfinite(m)):
            raise InputError(f"spring {self.name!r}: matrix must be finite")
        scale = max(float(np.abs(m).max()), np.finfo(float).tiny)
        if np.abs(m - m.T).max() > 1e-12 * scale:
            raise InputError(f"spring {self.name!r}: matrix is not symmetric")
        if np.linalg.eigvalsh(0.5 * (m + m.T)).min() < -1e-12 * scale:
            raise InputError(f"spring {self.name!r}: matrix is not positive semi-definite")
        if len(set(self.joints)) != k:
            raise InputError(f"spring {self.name!r}: a joint is named twice")
        object.__setattr__(self, "matrix", m)

    @property
    def stiffness(self) -> NDArray[np.float64]:
        """The stiffness block K (the inverse of a compliance block; a compliance block must be regular)."""
        if self.kind == "stiffness":
            return self.matrix
        try:
            return np.asarray(np.linalg.inv(self.matrix), dtype=np.float64)
        except np.linalg.LinAlgError:
            raise InputError(f"spring {self.name!r}: a singular compliance block has no stiffness") from None


def principal_springs(K: ArrayLike, rtol: float = 1e-12) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Principal axes of a symmetric positive semi-definite (n, n) stiffness: K = V diag(k) V^T.

    Returns (k (n,), V (n, n) orthonormal columns); an eigenvalue below ``rtol * max(k)`` is a free
    direction and returned as exactly 0. Uncoupled springs k_m along v_m have the stiffness
    sum_m k_m v_m v_m^T = K exactly (energy 1/2 u^T K u = 1/2 sum_m k_m (v_m . u)^2).
    """
    K = np.asarray(K, dtype=float)
    n = K.shape[0] if K.ndim == 2 else 0
    if n == 0 or K.shape != (n, n) or not np.allclose(K, K.T, rtol=1e-10, atol=1e-12 * float(np.abs(K).max(initial=0.0))):
        raise InputError(f"a spring block is a symmetric square matrix, got {K.tolist()}")
    k, V = np.linalg.eigh(0.5 * (K + K.T))
    top = max(float(np.abs(k).max()), 0.0)
    if top == 0.0:
        return np.zeros(n), V
    if k.min() < -1e-9 * top:
        raise InputError(f"a spring block must be positive semi-definite (eigenvalues {k.tolist()})")
    k = np.where(k <= rtol * top, 0.0, k)
    return k, V


def _num(v: float) -> str:
    return repr(float(v))


def springs_text(specs: Sequence[SpringSpec], *, comments: Sequence[str] = (), urdf: str | None = None,
                 pose: ArrayLike | None = None) -> str:
    """The TOML text of a springs file (module docstring); ``comments`` go first, one ``#`` line each."""
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise InputError("spring names must be unique")
    lines = [f"# {c}" for c in comments]
    lines.append(f"format = {FORMAT}")
    if urdf is not None:
        lines.append(f'urdf = "{urdf}"')
    if pose is not None:
        lines.append("pose = [" + ", ".join(_num(v) for v in np.asarray(pose, float).ravel()) + "]")
    for s in specs:
        rows = ", ".join("[" + ", ".join(_num(v) for v in row) + "]" for row in s.matrix)
        lines += ["", "[[spring]]", f'name = "{s.name}"', "joints = [" + ", ".join(f'"{j}"' for j in s.joints) + "]",
                  f'kind = "{s.kind}"', f"matrix = [{rows}]"]
    return "\n".join(lines) + "\n"


def read_springs(path: str | Path) -> list[SpringSpec]:
    """The blocks of a springs file (module docstring), checked: InputError naming the file and the key."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read springs file {path}: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: not a TOML springs file: {exc}") from None
    if data.get("format") != FORMAT:
        raise InputError(f"{path}: format: expected {FORMAT}, got {data.get('format')!r}")
    blocks = data.get("spring")
    if not isinstance(blocks, list) or not blocks:
        raise InputError(f"{path}: spring: expected at least one [[spring]] table")
    out: list[SpringSpec] = []
    for n, b in enumerate(blocks):
        where = f"{path}: spring[{n}]"
        if not isinstance(b, dict):
            raise InputError(f"{where}: expected a table")
        for key in ("name", "joints", "kind", "matrix"):
            if key not in b:
                raise InputError(f"{where}: missing key {key!r}")
        if not isinstance(b["name"], str) or not b["name"]:
            raise InputError(f"{where}.name: expected a non-empty string")
        if not isinstance(b["joints"], list) or not all(isinstance(j, str) and j for j in b["joints"]):
            raise InputError(f"{where}.joints: expected a list of joint names")
        rows = b["matrix"]
        if not (isinstance(rows, list) and all(isinstance(r, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                                            for v in r) for r in rows)):
            raise InputError(f"{where}.matrix: expected a list of rows of numbers")
        if len({len(r) for r in rows}) > 1 or any(not math.isfinite(v) for r in rows for v in r):
            raise InputError(f"{where}.matrix: rows must have equal lengths and finite numbers")
        try:
            out.append(SpringSpec(b["name"], tuple(b["joints"]), b["kind"], np.array(rows, dtype=float)))
        except InputError as exc:
            raise InputError(f"{where}: {exc}") from None
    names = [s.name for s in out]
    if len(set(names)) != len(names):
        raise InputError(f"{path}: spring names must be unique")
    return out


def to_springs(model: object, specs: Sequence[SpringSpec]):
    """The blocks on a Pinocchio model: :class:`spr3pin.closedloop.statics.Springs` over the velocity indices of the
    named joints (each a 1-DOF joint of ``model``)."""
    from .statics import SpringBlock, Springs

    blocks = []
    for s in specs:
        idx = []
        for j in s.joints:
            if not model.existJointName(j):  # type: ignore[attr-defined]
                raise InputError(f"spring {s.name!r}: no joint named {j!r} in the model")
            jm = model.joints[model.getJointId(j)]  # type: ignore[attr-defined]
            if jm.nv != 1:
                raise InputError(f"spring {s.name!r}: joint {j!r} has {jm.nv} degrees of freedom, not 1")
            idx.append(jm.idx_v)
        blocks.append(SpringBlock(tuple(idx), s.matrix, s.kind, s.name))
    return Springs(tuple(blocks))
