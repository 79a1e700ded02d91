"""Deflection models: a pluggable callable that gives the twist of P at a batch of poses.

The studies (compensation, sensitivity, uncertainty, sweeps) take a :data:`DeflectionModel`, so that any
route that predicts the deflection can be plugged in: today the paper's closed form (Eqs. 20-22,
:func:`closed_form`); the Pinocchio compliance route registers itself here under its own name when it
lands (``register("pinocchio", fn)``). A model must be a module-level function (picklable) so that
sweeps can ship it to worker processes or a Dask cluster.

Signature: ``model(params, poses (N, 3) m, wrench (6,) or (N, 6) or None) -> (N, 6)`` total twist
[dx, dy, dz, dthx, dthy, dthz] (m, rad) at P in {R}, under gravity and the external wrench.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .errors import InputError
from .params import Params

DeflectionModel = Callable[[Params, np.ndarray, "np.ndarray | None"], np.ndarray]


def closed_form(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist $t = $t,E + $t,G of the paper's closed form (Eqs. 20-22)."""
    from .paper import deflect

    return deflect(params, poses, wrench).total


_MODELS: dict[str, DeflectionModel] = {"paper": closed_form}


def register(name: str, model: DeflectionModel) -> None:
    """Make ``model`` available by ``name`` (e.g. for ``--model NAME`` on the command line)."""
    _MODELS[name] = model


def get_model(name: str) -> DeflectionModel:
    """The deflection model registered as ``name`` (``"paper"``: the closed form)."""
    try:
        return _MODELS[name]
    except KeyError:
        raise InputError(f"unknown deflection model {name!r} (known: {', '.join(sorted(_MODELS))})") from None


def model_names() -> tuple[str, ...]:
    return tuple(sorted(_MODELS))
