"""Deflection models: a pluggable callable that gives the twist of P at a batch of poses.

The studies (compensation, sensitivity, uncertainty, sweeps) take a :data:`DeflectionModel`, so that any
route that predicts the deflection can be plugged in: the paper's closed form (Eqs. 20-22,
:func:`closed_form`, ``"paper"``), the completed closed form (the paper's plus the three terms that the FE
frame shows it leaves out, :mod:`spr3pin.paper.completed`, :func:`completed_form`, ``"completed"``), the
Pinocchio route with the paper's lumped springs on the URDF model (:func:`pinocchio_lumped`,
``"pinocchio"``), with a spring per component (:func:`pinocchio_component`, ``"pinocchio-component"``, the
generic machine path on the 3-SPR's component machine files, the limb beams laid out per pose) and the OpenSees FE frame (:func:`fe_frame`, ``"fe"``).
A model must be a module-level function (picklable) so that sweeps can ship it to worker processes or a Dask
cluster. The closed forms (``paper``, ``completed``) also register their batched ``deflect`` with the
decomposition (:func:`get_decomposed`), which the maps (Figs. 9-12) and the exact sensitivities need; the
other models register their split (:func:`get_split`): the parts and the component groups' shares that
their statics give, which ``spr3pin map`` maps for them (the FE frame: the limbs' weight as one part, no
group shares).

The Pinocchio routes model physics, not the paper's formulas: the lumped route takes the limbs' self-weight
sag from Pinocchio's gravity on a cantilever chain per limb (the y4 springs' rest deflection) and equals the
closed form's total to round-off; the component route gets the self-weight effect from Pinocchio's gravity on
the segmented limb bodies and equals the FE frame.

Signature: ``model(params, poses (N, 3) m, wrench (6,) or (N, 6) or None) -> (N, 6)`` total twist
[dx, dy, dz, dthx, dthy, dthz] (m, rad) at P in {R}, under gravity and the external wrench.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError
from .paper import closedform, completed, fast
from .spr3.params import Params

__all__ = ["LIMBS_WHOLE", "DecomposedModel", "DeflectionModel", "ModelInfo", "PartsModel", "SplitModel", "closed_form", "completed_form", "decomposed_names", "fe_frame", "fe_frame_split", "get_decomposed", "get_model", "get_parts", "get_split", "model_info", "model_names", "pinocchio_component", "pinocchio_component_split", "pinocchio_lumped", "pinocchio_lumped_split", "register", "split_names"]

DeflectionModel = Callable[[Params, np.ndarray, Any], np.ndarray]  # (params, poses (N, 3), wrench or None) -> (N, 6)


def closed_form(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist $t = $t,E + $t,G of the paper's closed form (Eqs. 20-22), by :func:`spr3pin.paper.fast.total`
    (the compiled kernel if numba is installed, else the numpy reference in chunks: the same numbers to 1e-12)."""
    return fast.total(params, poses, wrench, model="paper")


def completed_form(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist of the completed closed form (:func:`spr3pin.paper.completed.deflect`): Eqs. (20-22) plus
    the S joint's x4 row, the axial self-weight sag and the beam/coupling split of docs/fe.md; by
    :func:`spr3pin.paper.fast.total` like :func:`closed_form`."""
    return fast.total(params, poses, wrench, model="completed")


def pinocchio_lumped(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist of the Pinocchio route, lumped springs: the generic machine path on the 3-SPR's machine
    files (:mod:`spr3pin.spr3.routes.generic`)."""
    from .spr3.routes.dispatch import pinocchio_deflect

    return pinocchio_deflect(params, poses, wrench, springs="lumped").total


def pinocchio_component(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist of the Pinocchio route with component springs (20 beam segments per limb)."""
    from .spr3.routes.dispatch import pinocchio_deflect

    return pinocchio_deflect(params, poses, wrench, springs="component").total


def _fe_each(params: Params, poses: np.ndarray, wrench: np.ndarray | None) -> list:
    """:func:`spr3pin.fe.opensees.fe_deflect` at each pose (one OpenSees solve per pose)."""
    from .fe.opensees import fe_deflect
    from .spr3.kinematics import as_poses

    pts, _ = as_poses(poses)
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float)
    w = w if w.ndim == 2 else np.broadcast_to(w, (len(pts),) + w.shape)
    return [fe_deflect(params, r, w[i]) for i, r in enumerate(pts)]


def fe_frame(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None) -> np.ndarray:
    """(N, 6) total twist of the FE frame (:func:`spr3pin.fe.opensees.fe_deflect`, OpenSees, one solve per pose: about
    100 poses/s; needs the extra ``spr3pin[fe]``)."""
    return np.array([d.total for d in _fe_each(params, poses, wrench)]).reshape(-1, 6)


#: The part name of the limbs' weight response of a model that does not split it into $t,GL' and $t,GL''
#: (the FE frame: the limbs' weight is one load case), :func:`get_split`.
LIMBS_WHOLE = "gravity_limbs"


def pinocchio_lumped_split(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None
                           ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
    """The parts (Eqs. 21-22) and the component groups' shares of the ``pinocchio`` model: its result's
    ``parts`` and ``contributions()`` (:class:`spr3pin.spr3.routes.result.PinDeflection`)."""
    from .spr3.routes.dispatch import pinocchio_deflect

    d = pinocchio_deflect(params, poses, wrench, springs="lumped")
    return d.parts, d.contributions()


def pinocchio_component_split(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None
                              ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
    """The parts and the component groups' shares of the ``pinocchio-component`` model, as
    :func:`pinocchio_lumped_split`."""
    from .spr3.routes.dispatch import pinocchio_deflect

    d = pinocchio_deflect(params, poses, wrench, springs="component")
    return d.parts, d.contributions()


def fe_frame_split(params: Params, poses: np.ndarray, wrench: np.ndarray | None = None
                   ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
    """The parts of the FE frame: ``external``, ``gravity_platform`` and the limbs' weight as one part
    (:data:`LIMBS_WHOLE`: one load case, no $t,GL'/$t,GL'' split); no group shares (the frame's springs and
    beams are not grouped)."""
    ds = _fe_each(params, poses, wrench)
    return {k: np.array([d.parts[k] for d in ds]).reshape(-1, 6) for k in ("external", "gravity_platform", LIMBS_WHOLE)}, {}


#: A batched closed form with the decomposition of Eqs. (21)-(22): ``deflect(params, poses, wrench)`` ->
#: :class:`spr3pin.paper.closedform.Deflection` (``parts``, ``contributions()``, ``total``).
DecomposedModel = Callable[..., closedform.Deflection]
#: The twist parts alone of a batched closed form: ``parts(params, poses, wrench)`` -> part -> (N, 6), equal to
#: the decomposed model's ``.parts`` (:func:`spr3pin.paper.fast.parts`: no per-pose matrices, fast).
PartsModel = Callable[..., dict[str, np.ndarray]]
#: The parts and the component groups' shares of a model: ``split(params, poses, wrench)`` -> (part -> (N, 6),
#: group -> part -> (N, 6), empty if the model has no group shares).
SplitModel = Callable[..., tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]]


@dataclass(frozen=True)
class ModelInfo:
    """A registered model: its total twist (:data:`DeflectionModel`), a one-line summary for help texts and,
    for the closed forms, the batched function with the decomposition (maps, Fig. 12, exact sensitivities),
    for the others their parts and group shares if they have them (:data:`SplitModel`, the maps)."""

    total: DeflectionModel
    summary: str = ""
    decomposed: DecomposedModel | None = None
    parts: PartsModel | None = None
    split: SplitModel | None = None


_MODELS: dict[str, ModelInfo] = {}


def register(name: str, model: DeflectionModel, summary: str = "", decomposed: DecomposedModel | None = None,
             parts: PartsModel | None = None, split: SplitModel | None = None) -> None:
    """Make ``model`` available by ``name`` (e.g. for ``--model NAME`` on the command line); ``decomposed``:
    the batched closed form with parts and group contributions, if the model has one; ``parts``: the same
    parts without the decomposition, faster (default: ``decomposed(...).parts``); ``split``: a model without
    the decomposition, its parts and group shares (default: from ``decomposed``)."""
    _MODELS[name] = ModelInfo(total=model, summary=summary, decomposed=decomposed, parts=parts, split=split)


register("paper", closed_form, "the paper's closed form, Eqs. (9)-(34)", closedform.deflect, fast.paper_parts)
register("completed", completed_form, "the closed form plus the three terms the FE shows it leaves out (spr3pin/data/docs/fe.md)",
         completed.deflect, fast.completed_parts)
register("pinocchio", pinocchio_lumped, "Pinocchio statics on the URDF, the paper's lumped springs (rigid limbs)",
         split=pinocchio_lumped_split)
register("pinocchio-component", pinocchio_component, "Pinocchio statics on the URDF, a spring per component (slow)",
         split=pinocchio_component_split)
register("fe", fe_frame, "the OpenSees FE frame of spr3pin.fe (needs spr3pin[fe]; one solve per pose)", split=fe_frame_split)


def get_model(name: str) -> DeflectionModel:
    """The deflection model registered as ``name`` (``"paper"``: the closed form)."""
    return model_info(name).total


def model_info(name: str) -> ModelInfo:
    """The registry entry of ``name``; :class:`InputError` naming the registered models if there is none."""
    try:
        return _MODELS[name]
    except KeyError:
        raise InputError(f"unknown deflection model {name!r} (known: {', '.join(sorted(_MODELS))})") from None


def decomposed_names() -> tuple[str, ...]:
    """The registered models with the closed form's decomposition (:attr:`ModelInfo.decomposed`)."""
    return tuple(sorted(k for k, v in _MODELS.items() if v.decomposed is not None))


def get_decomposed(name: str) -> DecomposedModel:
    """The batched closed form with the decomposition registered as ``name``; :class:`InputError` naming the
    models that have one otherwise."""
    info = model_info(name)
    if info.decomposed is None:
        raise InputError(f"model {name!r} has no closed-form decomposition (parts, group contributions); "
                         f"use one of: {', '.join(decomposed_names())}")
    return info.decomposed


def get_parts(name: str) -> PartsModel:
    """The twist parts of the model registered as ``name``: its ``parts`` function, else its decomposed
    model's ``.parts``, else its split's parts; :class:`InputError` as :func:`get_split` if it has none."""
    info = model_info(name)
    if info.parts is not None:
        return info.parts
    if info.decomposed is None:
        split = get_split(name)
        return lambda params, poses, wrench=None: split(params, poses, wrench)[0]
    deflect = info.decomposed
    return lambda params, poses, wrench=None: deflect(params, poses, wrench).parts


def split_names() -> tuple[str, ...]:
    """The registered models with parts (a decomposition or a split): the ones ``spr3pin map`` maps."""
    return tuple(sorted(k for k, v in _MODELS.items() if v.decomposed is not None or v.split is not None))


def get_split(name: str) -> SplitModel:
    """The parts and group shares of the model registered as ``name`` (:data:`SplitModel`): its ``split``, else
    its decomposed model's ``.parts`` and ``.contributions()``; :class:`InputError` naming the models that have
    one otherwise."""
    info = model_info(name)
    if info.split is not None:
        return info.split
    if info.decomposed is None:
        raise InputError(f"model {name!r} gives its total twist only (no parts, no group shares); "
                         f"use one of: {', '.join(split_names())}")
    deflect = info.decomposed

    def split(params: Params, poses: np.ndarray, wrench: Any = None) -> tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
        d = deflect(params, poses, wrench)
        return d.parts, d.contributions()

    return split


def model_names() -> tuple[str, ...]:
    return tuple(sorted(_MODELS))
