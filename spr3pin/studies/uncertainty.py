"""Deflection bands under the uncertain readings of the paper and user tolerances.

Uncertain readings (``shared/paper-notes.md``): c_motor in [2.3e-3, 2.7e-3] rad/(N m) (the Table 7 rows
alone give the ends), the limb self-weight model (none / point / uniform), the S-joint body frames
(settled / r4) and the sign of rho'' (minus / printed). User tolerances: any scalar parameter
(:mod:`spr3pin.spr3.paramspace`) over [lo, hi].

Two methods, both giving per output component the band [lo, hi] (plus mean, std and the 2.5/97.5 %
percentiles of the scenarios):

* ``interval``: every combination of the options and of the range ends (vertex enumeration). For fixed
  options the twist is affine in each compliance coefficient (in 1/EA for EA, in lead^2 for the lead)
  and in each mass separately (:mod:`spr3pin.studies.sensitivity`), hence multi-affine in them, and a
  multi-affine function takes its extremes over a box at the vertices: the band is then **exact**. With
  a tolerance on any other parameter (geometry, mass centres, workspace) it is the vertex band, not a
  guaranteed bound (``exact = False``).
* ``montecarlo``: ``n`` scenarios, continuous parameters uniform over their ranges, options uniform,
  from ``numpy.random.default_rng(seed)``.

Outputs: the twist at ``pose`` (if given) and the workspace means (second Eq. 33) of the six components.

A machine from files (:func:`machine_uncertainty`): the ranges are over its named parameters
(:mod:`spr3pin.closedloop.parameters`), the poses (the quadrature nodes of its workspace cylinder and the
pose) assembled once (:mod:`.machine_nodes`: the parameters do not move the kinematics) and the statics
solved per scenario. The interval band is exact when every range is a link mass or |g| (the twist
C w + t_g is multi-affine in them: t_g = |g| (sum_l m_l a_l + b)); with a spring scale or a beam property
it is the vertex band (the twist is not affine in a compliance where the machine is statically
indeterminate), ``exact = False``.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..registry import DeflectionModel, closed_form
from ..spr3.params import Params
from ..spr3.paramspace import get_value, with_values
from .parallel import SERIAL, Executor, map_tasks
from .quadrature import cylinder_rule

if TYPE_CHECKING:
    from ..closedloop.description import Machine
    from ..closedloop.machine import Pose

__all__ = ["COMPONENTS", "MAX_VERTICES", "READING_RANGES", "Bands", "Range", "is_exact", "machine_uncertainty", "machine_value", "parse_tolerance",
           "scenarios", "uncertainty"]


@dataclass(frozen=True)
class Range:
    """An uncertain parameter: a continuous range (lo, hi) or a tuple of options."""

    name: str
    lo: float | None = None
    hi: float | None = None
    options: tuple[str, ...] | None = None

    @property
    def vertices(self) -> tuple:
        return self.options if self.options is not None else ((self.lo,) if self.lo == self.hi else (self.lo, self.hi))


#: The readings the paper leaves open (paper-notes.md).
READING_RANGES: tuple[Range, ...] = (
    Range("compliance.c_motor", 2.3e-3, 2.7e-3),
    Range("readings.self_weight", options=("none", "point", "uniform")),
    Range("readings.s_joint_frames", options=("settled", "r4")),
    Range("readings.rho2_sign", options=("minus", "printed")),
)
#: Continuous parameters in which the outputs are multi-affine (after a monotone change of variable).
_MULTI_AFFINE_PREFIX = ("compliance.",)
_MULTI_AFFINE = ("mass.m_P", "mass.m_L", "mass.g")
MAX_VERTICES = 4096


def machine_value(m: Machine) -> Callable[[str], float]:
    """name -> current value of a machine's named parameter (InputError naming the closest for another name)."""
    from ..closedloop.parameters import unknown_name  # Pinocchio only for a machine (the CLI's parser reads READING_RANGES)
    from ..closedloop.parameters import values as machine_values

    vals = machine_values(m)

    def get(name: str) -> float:
        if name not in vals:
            raise unknown_name(name, list(vals))
        return vals[name]

    return get


def parse_tolerance(text: str, params: Params | Callable[[str], float | str]) -> Range:
    """``NAME=LO:HI`` (absolute, SI), ``NAME=5%`` (nominal +- 5 %), ``NAME=+-X`` (nominal +- X), or
    ``NAME=A,B,...`` (options of a reading); ``params``: the 3-SPR's parameters, or a lookup name -> value
    (:func:`machine_value`)."""
    if "=" not in text:
        raise InputError(f"a tolerance is NAME=LO:HI, NAME=P%, NAME=+-X or NAME=A,B; got {text!r}")
    name, spec = (s.strip() for s in text.split("=", 1))
    cur = get_value(params, name) if isinstance(params, Params) else params(name)
    if isinstance(cur, str):
        return Range(name, options=tuple(v.strip() for v in spec.split(",")))
    body = spec[2:] if spec.startswith("+-") else spec.removeprefix("±")
    if ":" not in spec and body[:1] in ("+", "-"):  # '-5%' or '+5': one-sided? a lone sign is not a band
        raise InputError(f"tolerance {name}={spec}: a band about the nominal is written P%, +-P% or +-X (no lone sign); "
                         "a one-sided range is LO:HI")
    try:
        if ":" in spec:
            lo, hi = (float(v) for v in spec.split(":"))
        else:
            d = float(body[:-1]) / 100 * abs(cur) if body.endswith("%") else float(body)
            lo, hi = cur - d, cur + d
    except ValueError:
        raise InputError(f"bad tolerance for {name}: {spec!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise InputError(f"bad tolerance for {name}: {spec!r} (the bounds must be finite numbers)")
    if not lo <= hi:
        raise InputError(f"tolerance {name}: lo ({lo}) > hi ({hi})")
    return Range(name, lo, hi)


def scenarios(params: Params | None, ranges: tuple[Range, ...], method: str, n: int = 200, seed: int = 0) -> list[tuple]:
    """The scenario values (one tuple per scenario, in the order of ``ranges``)."""
    if method == "interval":
        count = int(np.prod([len(r.vertices) for r in ranges])) if ranges else 1
        if count > MAX_VERTICES:
            raise InputError(f"{count} vertices exceed {MAX_VERTICES}: use --method montecarlo")
        return list(itertools.product(*(r.vertices for r in ranges)))
    if method == "montecarlo":
        if n < 1:
            raise InputError("the number of Monte Carlo samples must be >= 1")
        rng = np.random.default_rng(seed)
        cols = []
        for r in ranges:
            if r.options is not None:
                cols.append([r.options[i] for i in rng.integers(0, len(r.options), n)])
            elif r.lo is not None and r.hi is not None:
                cols.append([float(v) for v in rng.uniform(r.lo, r.hi, n)])
            else:  # pragma: no cover - a range is either options or an interval (checked where it is made)
                raise InputError(f"the uncertain value {r.name} has neither options nor an interval")
        return list(zip(*cols)) if cols else [()] * n
    raise InputError(f"unknown method {method!r} (interval or montecarlo)")


def is_exact(ranges: tuple[Range, ...]) -> bool:
    """True when the interval band is exact (every continuous range enters multi-affinely)."""
    return all(r.options is not None or r.name.startswith(_MULTI_AFFINE_PREFIX) or r.name in _MULTI_AFFINE for r in ranges)


def _task(item: tuple) -> np.ndarray:
    params, pose, wrench, model, sizes = item
    rule = cylinder_rule(params.workspace, *sizes)
    pts = rule.points if pose is None else np.concatenate([np.asarray(pose, float)[None], rule.points])
    tw = np.asarray(model(params, pts, wrench), dtype=float)
    mean = rule.mean(tw[-len(rule.weights):])
    return mean if pose is None else np.concatenate([tw[0], mean])


@dataclass(frozen=True)
class Bands:
    """Bands of the outputs: ``keys`` names them; ``nominal``, ``samples`` (S, K) and the statistics."""

    keys: tuple[str, ...]
    nominal: np.ndarray
    samples: np.ndarray
    scenarios: list[tuple]
    ranges: tuple[Range, ...]
    method: str
    exact: bool

    @property
    def lo(self) -> np.ndarray:
        return self.samples.min(axis=0)

    @property
    def hi(self) -> np.ndarray:
        return self.samples.max(axis=0)

    @property
    def mean(self) -> np.ndarray:
        return self.samples.mean(axis=0)

    @property
    def std(self) -> np.ndarray:
        return self.samples.std(axis=0, ddof=1) if len(self.samples) > 1 else np.zeros(len(self.keys))

    def percentile(self, q: float) -> np.ndarray:
        return np.percentile(self.samples, q, axis=0)


COMPONENTS = ("dx", "dy", "dz", "dthx", "dthy", "dthz")


def uncertainty(
    params: Params, ranges: tuple[Range, ...] = READING_RANGES, *, pose: ArrayLike | None = None, wrench: ArrayLike | None = None,
    method: str = "interval", n: int = 200, seed: int = 0, model: DeflectionModel = closed_form,
    rule_sizes: tuple[int, int, int] = (8, 16, 4), workers: int | None = 1, scheduler: object = None, progress: bool = False,
) -> Bands:
    """Bands of the twist at ``pose`` and of the workspace means over the scenarios of ``ranges``."""
    names = [r.name for r in ranges]
    if len(set(names)) != len(names):
        raise InputError("a parameter is given two ranges")
    vals = scenarios(params, ranges, method, n, seed)
    sets = [with_values(params, [r.name for r in ranges], v, what="scenario") for v in vals]
    w = None if wrench is None else np.asarray(wrench, float)
    pz = None if pose is None else np.asarray(pose, float)
    rows = map_tasks(_task, [(p, pz, w, model, tuple(rule_sizes)) for p in sets], workers=workers, scheduler=scheduler,
                     progress=progress, desc="scenarios")
    nominal = _task((params, pz, w, model, tuple(rule_sizes)))
    keys = tuple(([f"pose_{c}" for c in COMPONENTS] if pose is not None else []) + [f"mean_{c}" for c in COMPONENTS])
    return Bands(keys=keys, nominal=nominal, samples=np.array(rows), scenarios=vals, ranges=tuple(ranges), method=method,
                 exact=method == "interval" and is_exact(tuple(ranges)))


def machine_uncertainty(
    m: Machine, ranges: tuple[Range, ...], *, pose: Pose | None = None, wrench: ArrayLike | None = None,
    method: str = "interval", n: int = 200, seed: int = 0, sizes: tuple[int, int, int] = (4, 8, 2), progress: bool = False,
    executor: Executor = SERIAL,
) -> Bands:
    """Bands of the twist at ``pose`` and of the workspace means of a machine from files over the scenarios of
    ``ranges`` (its named parameters; module docstring): the scenarios drawn and the nodes assembled once here,
    the statics of each scenario one task on ``executor`` (:func:`spr3pin.studies.machine_nodes.twists_over`:
    the same bits whatever the executor)."""
    from ..closedloop.parameters import with_values as machine_with_values
    from .machine_nodes import nodes, twists, twists_over

    names = [r.name for r in ranges]
    if not ranges:
        raise InputError("give at least one range of a named parameter (NAME=LO:HI, NAME=P% or NAME=+-X)")
    if len(set(names)) != len(names):
        raise InputError("a parameter is given two ranges")
    if any(r.options is not None for r in ranges):
        raise InputError("a machine's named parameters are numbers: give LO:HI, P% or +-X, not options")
    vals = scenarios(None, ranges, method, n, seed)
    sets = [machine_with_values(m, dict(zip(names, v))) for v in vals]  # every scenario checked before computing
    w = None if wrench is None else np.asarray(wrench, float)
    nd = nodes(m, sizes, pose=pose, progress=progress)

    def row(tw: np.ndarray) -> np.ndarray:
        mean = nd.mean(tw)
        return mean if pose is None else np.concatenate([tw[0], mean])

    with executor.connected() as ex:
        rows = [row(tw) for tw in twists_over(m, sets, nd, w, executor=ex, progress=progress, desc="scenarios")]
    keys = tuple(([f"pose_{c}" for c in COMPONENTS] if pose is not None else []) + [f"mean_{c}" for c in COMPONENTS])
    exact = method == "interval" and all(r.name.startswith("mass.") or r.name == "gravity" for r in ranges)
    return Bands(keys=keys, nominal=row(twists(m, nd, w)), samples=np.array(rows), scenarios=vals, ranges=tuple(ranges), method=method, exact=exact)
