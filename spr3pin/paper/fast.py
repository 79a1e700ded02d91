"""The closed forms' twist parts at speed: one entry for the registry, the maps and the CLI.

:func:`parts` gives what :func:`spr3pin.paper.closedform.deflect` (``model="paper"``) or
:func:`spr3pin.paper.completed.deflect` (``"completed"``) give in ``.parts``, part -> (N, 6), without the
per-pose matrices (J, J^-1, Cbar per group) that only the decomposition needs. Two means, the same numbers:

* the compiled kernel :mod:`spr3pin.paper.kernel` (numba, the optional extra ``pip install spr3pin[fast]``): one
  loop over the poses in scalars, the output written in place: memory is the output only, whatever N;
* without numba (or with ``SPR3PIN_KERNEL=numpy``): the numpy reference, the ``deflect`` functions above, in
  chunks of :data:`DEFAULT_CHUNK` poses (cache-sized working set; one unchunked call of 10^5 poses is ~3x slower).

Why a compiled kernel and not restructured numpy: the closed form is ~2,000 flops per pose spread over a few
hundred small steps (kinematics, a 6 x 6 inverse, four 2 x 2 compliance blocks per limb, seven right-hand
sides); numpy pays a call and a pass over memory per step, which bounds it near 2-3e5 poses/s per core
however the steps are fused (scripts/benchmark.py), while the kernel keeps a pose in registers and runs at
the flop rate. The reference stays the definition: the kernel is tested equal to it to 1e-12
(tests/paper/test_fast.py), and every pose it flags (unreachable, singular or near-singular, a limb shorter
than L0, a limb-body coupling too large for the beam split) is recomputed by the reference, which then raises
its own error or gives its own numbers. Both paths are chunked the same way by the callers that stream
(``studies.workspace.evaluate``, progress bars).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from functools import lru_cache
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..spr3.kinematics import MAX_JACOBIAN_CONDITION, as_params, as_poses, base_points, limb_length_range, platform_points
from ..spr3.params import Params
from ..spr3.twists import PARTS, TwistSums, as_wrench
from . import closedform, completed

__all__ = ["DEFAULT_CHUNK", "FILLS", "KERNELS", "KERNEL_MIN_POSES", "Kernel", "chosen_kernel", "completed_parts", "job", "kernel_available", "pack", "paper_parts", "part_names", "parts", "total"]

#: Poses per call of the numpy reference (the fastest size measured: 4096-8192; ~50 MB working set).
DEFAULT_CHUNK = 8192
#: ``kernel="auto"`` uses the compiled kernel for a call, or a job (:func:`job`), of at least this many poses
#: (numba's import and the cached kernel cost ~0.5 s of CPU once per process, what the numpy reference needs for
#: ~10^5 poses). The choice depends on the call alone, never on what ran before in the process, so that the same
#: call gives the same numbers in a fresh process, after other work, or on a cluster's worker.
KERNEL_MIN_POSES = 100_000
Kernel = Literal["auto", "numba", "numpy"]
KERNELS: tuple[str, ...] = ("auto", "numba", "numpy")
Model = Literal["paper", "completed"]
_REFERENCE: dict[str, Callable[..., closedform.Deflection]] = {"paper": closedform.deflect, "completed": completed.deflect}
_NAMES: dict[str, tuple[str, ...]] = {"paper": PARTS, "completed": completed.COMPLETED_PARTS}


@lru_cache(maxsize=1)
def _kernel_module() -> Any:
    try:
        from . import kernel
    except ImportError:  # numba not installed: the numpy reference
        return None
    return kernel


_JOB: ContextVar[int] = ContextVar("spr3pin_kernel_job", default=0)


@contextmanager
def job(n_poses: int) -> Iterator[None]:
    """Within the block, ``kernel="auto"`` calls choose as for one call of ``n_poses`` poses: the chunks of a large
    job (``studies.workspace.evaluate``) use the kernel that the whole job would, and nothing outlives the block."""
    token = _JOB.set(int(n_poses))
    try:
        yield
    finally:
        _JOB.reset(token)


def chosen_kernel(n_poses: int, kernel: str = "auto") -> str:
    """"numba" or "numpy": what a ``kernel`` call of ``n_poses`` poses (within the current :func:`job`) runs. A run
    spread over processes decides once in the parent and sends the choice with each chunk, so that every chunk
    runs the kernel of the serial run (whatever the worker's environment or chunk size): the same bits."""
    return _choose(kernel, int(n_poses))


def kernel_available() -> bool:
    """True if the compiled kernel can be used (numba importable)."""
    return _kernel_module() is not None


def _choose(kernel: str, n: int) -> str:
    if kernel not in KERNELS:
        raise InputError(f"kernel must be one of {', '.join(KERNELS)}, got {kernel!r}")
    if kernel == "auto":
        kernel = os.environ.get("SPR3PIN_KERNEL", "auto").strip().lower() or "auto"
        if kernel not in KERNELS:
            raise InputError(f"SPR3PIN_KERNEL must be one of {', '.join(KERNELS)}, got {kernel!r}")
    if kernel == "auto":  # the kernel for a large call or job, if installed
        return "numba" if (max(n, _JOB.get()) >= KERNEL_MIN_POSES and kernel_available()) else "numpy"
    if kernel == "numba" and not kernel_available():
        raise InputError("the compiled kernel needs numba: pip install spr3pin[fast]")
    return kernel


@lru_cache(maxsize=64)
def pack(params: Params, model: str) -> tuple[np.ndarray, ...]:
    """The kernel's arguments that depend on ``params`` only: (pv, Cj, B_i, a_0i, s_1,i, codes, sign)."""
    from . import kernel as kn

    g, c, m, rd = params.geometry, params.compliance, params.mass, params.readings
    qmin, qmax = limb_length_range(params) if rd.lbody_q_rule == "linear" else (0.0, 1.0)
    pv = np.zeros(kn.N_PARAMS)
    pv[[kn.D, kn.E, kn.B1, kn.M_P, kn.M_L, kn.G, kn.L_L, kn.T]] = g.d, g.e, g.b1, m.m_P, m.m_L, m.g, m.l_L, m.t
    pv[kn.RG0:kn.RG0 + 3] = m.r_G0
    pv[[kn.L0, kn.EA, kn.C_NUT, kn.C_BEARING, kn.C_MOTOR_LEAD, kn.C_YY_PJ]] = (
        c.L0, c.EA, c.c_nut, c.c_bearing, (c.lead / (2 * np.pi)) ** 2 * c.c_motor, c.c_y4y4_pjoint)
    pv[[kn.C_ZZ_LB, kn.CYY_MIN, kn.CYY_MAX, kn.CYZ_MIN, kn.CYZ_MAX, kn.C_YY_R, kn.C_ZZ_R, kn.C_XA_R, kn.Q_MIN, kn.Q_MAX]] = (
        c.c_z4z4_lbody, c.c_y4y4_lbody_min, c.c_y4y4_lbody_max, c.c_y4z4_lbody_min, c.c_y4z4_lbody_max,
        c.c_y5y5_rjoint, c.c_z5z5_rjoint, c.c_x5a5_rjoint, qmin, qmax)
    gam = np.asarray(g.gamma)
    s1 = np.stack([np.cos(g.phi) * np.cos(gam), np.cos(g.phi) * np.sin(gam), np.full(3, np.sin(g.phi))], axis=-1)
    codes = np.zeros(6, np.int64)
    codes[kn.FRAMES_R4] = rd.s_joint_frames == "r4"
    codes[kn.Q_RULE] = {"linear": kn.RULE_LINEAR, "min": kn.RULE_MIN, "max": kn.RULE_MAX}[rd.lbody_q_rule]
    codes[kn.SELF_WEIGHT] = {"uniform": kn.WEIGHT_UNIFORM, "point": kn.WEIGHT_POINT, "none": kn.WEIGHT_NONE}[rd.self_weight]
    codes[kn.COMPLETED] = model == "completed"
    Cj = np.ascontiguousarray(c.s_joint, dtype=float)
    codes[kn.SYMMETRIC] = np.array_equal(Cj, np.swapaxes(Cj, 1, 2))
    sign = np.array(-1.0 if rd.rho2_sign == "minus" else 1.0)
    return (pv, Cj, base_points(g), platform_points(g), s1, codes, sign)


def _reference(params: Params, poses: np.ndarray, wrench: np.ndarray | None, model: str, chunk: int,
               out: np.ndarray | None = None) -> np.ndarray:
    """(N, P, 6) the parts of the numpy reference, in chunks (into ``out`` if given)."""
    deflect = _REFERENCE[model]
    names = _NAMES[model]
    n = len(poses)
    out = np.empty((n, len(names), 6)) if out is None else out
    per_pose = wrench is not None and wrench.ndim == 2
    for s in range(0, n, chunk):
        sl = slice(s, min(s + chunk, n))
        d = deflect(params, poses[sl], wrench[sl] if (per_pose and wrench is not None) else wrench)
        for k, name in enumerate(names):
            out[sl, k] = d.parts[name]
    return out


def _array(params: Params, poses: ArrayLike, wrench: ArrayLike | None, model: str, chunk: int, kernel: str,
           total: bool = False, out: np.ndarray | None = None) -> np.ndarray:
    """(N, P, 6) the parts, or with ``total`` (N, 6) their sum in the order of :class:`spr3pin.spr3.twists.TwistSums`."""
    if model not in _REFERENCE:
        raise InputError(f"no fast closed form for model {model!r} (known: {', '.join(_REFERENCE)})")
    if chunk < 1:
        raise InputError(f"chunk size must be >= 1, got {chunk}")
    as_params(params)
    pts, _ = as_poses(poses)
    n = len(pts)
    w = None if wrench is None else np.asarray(as_wrench(wrench, n if np.ndim(wrench) == 2 else 1))
    shape = (n, len(_NAMES[model]), 6)
    if out is not None and (out.shape != shape or out.dtype != np.float64 or not out.flags.c_contiguous or total):
        raise InputError(f"out must be a C-contiguous float array of shape {shape} (the parts, not the total)")
    if _choose(kernel, n) == "numpy":
        ref = _reference(params, pts, w if (w is None or w.shape[0] == n) else w[0], model, chunk, out)
        return _sum(ref, model) if total else ref
    kn = _kernel_module()
    pv, Cj, b, a0, s1, codes, sign = pack(params, model)
    assert kn.MAX_CONDITION == MAX_JACOBIAN_CONDITION
    if total:
        codes = codes.copy()
        codes[kn.TOTAL] = 1
    out = np.empty((n, 1 if total else len(_NAMES[model]), 6)) if out is None else out
    flags = np.empty(n, np.int8)
    kn.parts(np.ascontiguousarray(pts), np.zeros((1, 6)) if w is None else np.ascontiguousarray(w), pv, Cj, b, a0, s1,
             codes, float(sign), out, flags)
    if np.any(flags):  # the reference decides: its error, or its numbers (e.g. a near-singular pose)
        ref = _reference(params, pts, w if (w is None or w.shape[0] == n) else w[0], model, max(chunk, n),
                         None if total else out)
        return _sum(ref, model) if total else ref
    return out[:, 0] if total else out


def _sum(arr: np.ndarray, model: str) -> np.ndarray:
    """(N, 6) the total twist of (N, P, 6) parts, summed as :class:`spr3pin.spr3.twists.TwistSums` sums them."""
    return _Parts({name: arr[:, k] for k, name in enumerate(_NAMES[model])}).total


class _Parts(TwistSums):
    """A bare parts dict with the sums of Eqs. (21)-(22)."""

    def __init__(self, parts: dict[str, np.ndarray]) -> None:
        self.parts = parts


def parts(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, model: str = "paper",
          chunk: int = DEFAULT_CHUNK, kernel: str = "auto", out: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """part -> (N, 6): the twist parts of the closed form ``model`` ("paper": Eqs. 21-22; "completed": and the
    three named terms) at one pose (3,) or a batch (N, 3) under gravity and ``wrench`` (6,) or (N, 6) at P in {R}.

    ``kernel``: "auto" (the compiled kernel if numba is installed and the call, or the :func:`job` it is part of, has
    at least :data:`KERNEL_MIN_POSES` poses, unless ``SPR3PIN_KERNEL=numpy``), "numba" or "numpy" (the reference, in chunks
    of ``chunk`` poses). Equal to ``deflect(...).parts`` to 1e-12. ``out``: an (N, P, 6) array (P parts in the
    order of :func:`part_names`) to write into; the values are then its views ``out[:, k]``."""
    arr = _array(params, poses, wrench, model, chunk, kernel, out=out)
    return {name: arr[:, k] for k, name in enumerate(_NAMES[model])}


def total(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, model: str = "paper",
          chunk: int = DEFAULT_CHUNK, kernel: str = "auto") -> np.ndarray:
    """(N, 6) total twist $t = $t,E + $t,G (Eq. 21) of :func:`parts` (the sum over the parts)."""
    return _array(params, poses, wrench, model, chunk, kernel, total=True)


def part_names(model: str) -> tuple[str, ...]:
    """The parts of ``model`` ("paper": PARTS; "completed": and TERMS), in the order of ``out``."""
    return _NAMES[model]


def paper_parts(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, chunk: int = DEFAULT_CHUNK,
                out: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """:func:`parts` of the paper's closed form (module-level: picklable, for the registry)."""
    return parts(params, poses, wrench, model="paper", chunk=chunk, out=out)


def completed_parts(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, *, chunk: int = DEFAULT_CHUNK,
                    out: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """:func:`parts` of the completed closed form (module-level: picklable, for the registry)."""
    return parts(params, poses, wrench, model="completed", chunk=chunk, out=out)


#: The registry's parts functions that write into an ``out`` block, and their models.
FILLS: dict[Callable[..., dict[str, np.ndarray]], str] = {paper_parts: "paper", completed_parts: "completed"}
