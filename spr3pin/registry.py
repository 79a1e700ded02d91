"""Deflection models: a pluggable callable that gives the twist of P at a batch of poses.

The studies (compensation, sensitivity, uncertainty, sweeps) take a :data:`DeflectionModel`, so that any
route that predicts the deflection can be plugged in: the paper's closed form (Eqs. 20-22,
:func:`closed_form`, ``"paper"``), the Pinocchio route with the paper's lumped springs on the URDF model
(:func:`pinocchio_lumped`, ``"pinocchio"``) and with a spring per component (:func:`pinocchio_component`,
``"pinocchio-component"``, a model per pose: about 10 poses/s). A model must be a module-level function
(picklable) so that sweeps can ship it to worker processes or a Dask cluster.

The Pinocchio routes model physics, not the paper's formulas: the lumped route has rigid limbs, so its
total has no $t,GL'' (the paper's rho'' self-weight formula, Eq. 22); it equals the closed form's
``total - parts["gravity_limbs_distributed"]`` to round-off. The component route gets the self-weight
effect from Pinocchio's gravity on the segmented limb bodies.

Signature: ``model(params, poses (N, 3) m, wrench (6,) or (N, 6) or None) -> (N, 6)`` total twist
[dx, dy, dz, dthx, dthy, dthz] (m, rad) at P in {R}, under gravity and the external wrench.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .errors import InputError
from .spr3.params import Params

DeflectionModel = Callable[[Params, np.ndarray, "np.ndarray | None"], np.ndarray]


def closed_form(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist $t = $t,E + $t,G of the paper's closed form (Eqs. 20-22)."""
    from .paper.closedform import deflect

    return deflect(params, poses, wrench).total


def pinocchio_lumped(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist of the Pinocchio route, lumped springs on the URDF model (:mod:`spr3pin.spr3.routes.lumped`)."""
    from .spr3.routes.dispatch import pinocchio_deflect

    return pinocchio_deflect(params, poses, wrench, springs="lumped").total


def pinocchio_component(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist of the Pinocchio route with component springs (20 beam segments per limb)."""
    from .spr3.routes.dispatch import pinocchio_deflect

    return pinocchio_deflect(params, poses, wrench, springs="component").total


_MODELS: dict[str, DeflectionModel] = {"paper": closed_form}


def register(name: str, model: DeflectionModel) -> None:
    """Make ``model`` available by ``name`` (e.g. for ``--model NAME`` on the command line)."""
    _MODELS[name] = model


register("pinocchio", pinocchio_lumped)
register("pinocchio-component", pinocchio_component)


def get_model(name: str) -> DeflectionModel:
    """The deflection model registered as ``name`` (``"paper"``: the closed form)."""
    try:
        return _MODELS[name]
    except KeyError:
        raise InputError(f"unknown deflection model {name!r} (known: {', '.join(sorted(_MODELS))})") from None


def model_names() -> tuple[str, ...]:
    return tuple(sorted(_MODELS))
