"""Exact sensitivities of the workspace-mean deflection of a machine from files to its named parameters.

The total twist at the tool under gravity and a wrench w is t = C w + t_g (:mod:`spr3pin.closedloop.machine`);
its derivative in a named parameter p (:mod:`spr3pin.closedloop.parameters`) is d t / d p = (d C / d p) w +
d t_g / d p, both exact through the linear structure of the statics (:func:`spr3pin.closedloop.derivatives.derivatives`:
a spring block's scale gives its unit-load share over the scale, with the sign of its kind; a beam property the
sum over its segments; a link mass the response to a unit mass at its centre of mass; |g| the gravity twist
over |g|). The poses are assembled once (:mod:`.machine_nodes`: the parameters do not move the kinematics);
the volume mean over the workspace cylinder commutes with d / d p:

    Phi = (1/V) int t dV,   d Phi / d p = (1/V) int d t / d p dV,   e_p = (p / Phi) d Phi / d p.

Nothing here knows the machine: the names, values and units are the machine's (:func:`spr3pin.closedloop.parameters.parameters`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..closedloop.derivatives import derivatives
from ..closedloop.description import Machine
from ..closedloop.parameters import parameters, unknown_name
from .machine_map import workspace_of
from .machine_nodes import Nodes, nodes
from .roundoff import ZERO, significant

__all__ = ["KINDS", "ZERO", "MachineSensitivity", "machine_sensitivity"]

#: The kinds of named parameter, in report order.
KINDS = ("spring", "beam", "mass", "gravity")


@dataclass(frozen=True)
class MachineSensitivity:
    """Workspace-mean sensitivities of a machine: ``mean`` (6,) = Phi of the total twist, ``derivative[name]``
    (6,) = d Phi / d p, ``value``/``unit``/``description`` per name, the quadrature ``sizes``."""

    machine: str
    mean: np.ndarray
    derivative: dict[str, np.ndarray]
    value: dict[str, float]
    unit: dict[str, str]
    description: dict[str, str]
    sizes: tuple[int, int, int]
    length: float = 1.0  # m: rotations x length compare with translations (round-off test)

    @property
    def significant(self) -> np.ndarray:
        """(6,) the mean components above round-off: |Phi_i| > ``ZERO`` x the largest (rotations times ``length``,
        the workspace radius); an elasticity of a zero component (e.g. by symmetry) is not defined (NaN)."""
        return significant(self.mean, self.length)

    @property
    def elasticity(self) -> dict[str, np.ndarray]:
        """name -> (6,) (p / Phi) d Phi / d p (d ln|Phi| / d ln p); NaN where the mean is not :attr:`significant`."""
        ok = self.significant
        safe = np.where(ok, self.mean, 1.0)
        return {k: np.where(ok, self.value[k] * v / safe, np.nan) for k, v in self.derivative.items()}

    def kind_elasticity(self) -> dict[str, np.ndarray]:
        """kind -> (6,) the sum of its parameters' elasticities (all of a kind scaled by 1 + x together; a
        group scale ``spring.NAME.GROUP`` is left out, its block's scale holds it)."""
        out: dict[str, np.ndarray] = {}
        for k, e in self.elasticity.items():
            kind = k.split(".", 1)[0]
            if kind == "spring" and k.count(".") > 1 and k.rsplit(".", 1)[0] in self.derivative:
                continue
            out[kind] = out.get(kind, np.zeros(6)) + e
        return {k: out[k] for k in KINDS if k in out}

    def has_elasticity(self, component: int) -> bool:
        """Whether the mean ``component`` has elasticities (it is :attr:`significant`, not zero to round-off)."""
        return bool(self.significant[component])

    def ranked(self, component: int) -> list[str]:
        """Names by decreasing |elasticity| of the mean ``component``; where that mean is zero to round-off (no
        elasticity: e.g. dy of a machine symmetric about it), by decreasing |p d mean / d p| instead. Values
        equal to 9 digits (symmetric parts) keep the parameters' order, whatever the round-off."""
        if self.has_elasticity(component):
            el = self.elasticity
            return sorted(el, key=lambda k: -_digits(abs(np.nan_to_num(el[k][component]))))
        return sorted(self.derivative, key=lambda k: -_digits(abs(self.value[k] * self.derivative[k][component])))


def _digits(x: float) -> float:
    """x to 9 significant digits (the ranking's tie rule)."""
    return float(f"{x:.9g}")


def machine_sensitivity(m: Machine, names: Sequence[str] | None = None, wrench: Sequence[float] | None = None,
                        sizes: Sequence[int] = (4, 8, 2), *, nd: Nodes | None = None, progress: bool = False) -> MachineSensitivity:
    """d Phi / d p of the workspace mean of the total twist for ``names`` (default: every named parameter)."""
    table = {p.name: p for p in parameters(m)}
    names = list(table) if names is None else list(names)
    for n in names:
        if n not in table:
            raise unknown_name(n, list(table))
    if nd is None:
        nd = nodes(m, sizes, progress=progress)
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float)
    rows = [derivatives(m, q, names) for q in nd.q[nd.quadrature]]
    mean = nd.mean(np.array([r.compliance @ w + r.gravity for r in rows]))
    der = {n: nd.mean(np.array([r.d_compliance[n] @ w + r.d_gravity[n] for r in rows])) for n in names}
    return MachineSensitivity(machine=m.name, mean=mean, derivative=der, value={n: table[n].value for n in names},
                              unit={n: table[n].unit for n in names}, description={n: table[n].description for n in names},
                              sizes=nd.sizes, length=workspace_of(m).radius)
