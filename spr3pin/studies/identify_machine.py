"""Elastostatic identification of a machine from files (``identify --robot``): fit named parameters
(:mod:`spr3pin.closedloop.parameters`; by default every spring block's scale) to measured deflections.

The same fit and report as the 3-SPR's (:mod:`spr3pin.studies.identify`: theta_k = ln p_k, Gaussian prior
N(ln p_k,0, s_k^2), the maximum a posteriori estimate, the Gauss-Newton posterior), on the machine's forward
model. A row has the tool pose (position, optional tool-axis direction or orientation; assembled once, the kinematics do not
depend on the fitted parameters) and the wrench w at the tool frame; its prediction is the loaded-minus-
unloaded twist of the linear statics,

    h_i(theta) = C(q_i; p(theta)) w_i,

so the machine's weight cancels. The Jacobian is exact: d h_i / d theta_k = p_k (d C / d p_k) w_i with
d C / d p_k from the unit-load shares (:func:`spr3pin.closedloop.derivatives.derivatives`), one statics
factorisation per pose and evaluation, no finite difference. Predictions: the gravity twist t_g at other poses
with one-sigma bands sqrt(diag(G Sigma G^T)), G = p d t_g / d p. The design (``--design N``): the greedy choice
of :func:`spr3pin.studies.experiment.design_from` over a grid of the machine's workspace times load cases, for
the workspace means of the gravity dy and dthx.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..closedloop.derivatives import derivatives
from ..closedloop.description import Machine
from ..closedloop.machine import Pose, as_pose, assemble
from ..closedloop.parameters import beam_of_block, parameters, source_of, unknown_name, with_values
from ..errors import InputError, ReachError
from .experiment import DEFAULT_LOADS, Design, LoadCase, design_from
from .identify import DEFAULT_PRIOR_REL, Fit, FloatArray, Prediction, Prior, band, map_fit
from .machine_map import along_gravity, local_cylinder, to_world, workspace_of
from .measurements import DEFAULT_SIGMA, TWIST_COLUMNS, Measurements, default_sd
from .quadrature import cylinder_grid, cylinder_rule

__all__ = ["DESIGN_GRID", "DESIGN_RULE", "MachineModel", "block_scale_names", "check_rows", "fit_machine", "machine_candidates",
           "machine_design", "machine_prior", "machine_targets", "poses_of", "predict_machine_gravity", "workspace_axis"]

#: The design's candidate grid (n_rho, n_theta, n_z) over the workspace and the targets' quadrature rule.
DESIGN_GRID = (3, 8, 2)
DESIGN_RULE = (3, 8, 2)


def block_scale_names(m: Machine) -> list[str]:
    """``spring.NAME`` of every spring block (the default fitted set; beams' segments are not spring blocks)."""
    beams = beam_of_block(source_of(m))
    return [f"spring.{b.name}" for b in source_of(m).blocks if b.name not in beams]


def machine_prior(m: Machine, names: Sequence[str], widths: Mapping[str, float] | None = None,
                  default: float = DEFAULT_PRIOR_REL) -> Prior:
    """The prior of the fitted ``names``: nominal values the machine's current ones, one-sigma of ln p
    ``widths[name]`` or ``default``."""
    table = {p.name: p for p in parameters(m)}
    names = list(dict.fromkeys(names))
    if not names:
        raise InputError("no parameter to fit")
    for n in names:
        if n not in table:
            raise unknown_name(n, list(table))
        if not table[n].value > 0:
            raise InputError(f"{n} is 0: a parameter is fitted in ln p, so its nominal value must be > 0")
    widths = dict(widths or {})
    for n in widths:
        if n not in names:
            raise InputError(f"a prior is given for {n}, which is not fitted (add it to --fit)")
    return Prior(tuple(names), np.array([table[n].value for n in names]), np.array([widths.get(n, default) for n in names], float))


def check_rows(meas: Measurements) -> None:
    """The loads of a machine's rows are wrenches at the tool: an added limb mass (``dm_L``) is the 3-SPR's."""
    if np.any(meas.added_mass != 0):
        raise InputError("dm_L (a mass added to each limb) is a load case of the built-in 3-SPR; a machine's rows load "
                         "the tool frame with the wrench columns only")


def poses_of(positions: FloatArray, axes: FloatArray | None, rpy: FloatArray | None = None) -> list[Pose]:
    """Poses of (M, 3) positions with (M, 3) tool axes or (M, 3) (roll, pitch, yaw) in rad (both None: the
    orientation joints at their reference values)."""
    return [as_pose(p, None if axes is None else axes[i], None if rpy is None else rpy[i]) for i, p in enumerate(positions)]


def workspace_axis(m: Machine) -> np.ndarray | None:
    """The world tool axis over the workspace: ``tool_axis``, or the tool axis of ``tool_rpy``'s orientation (the
    rows of a plan carry an axis, ``ax, ay, az``; the spin about it is set by the machine's rule), or None."""
    ws = workspace_of(m)
    if ws.tool_rotation is not None:
        return np.asarray(ws.tool_rotation, float) @ m.tool_axis
    return ws.tool_axis


def _key(pose: Pose) -> bytes:
    return (pose.position.tobytes() + (b"" if pose.axis is None else b"a" + pose.axis.tobytes())
            + (b"" if pose.rotation is None else b"R" + pose.rotation.tobytes()))


def _assembled(m: Machine, pose: Pose, line: int | None) -> np.ndarray:
    try:
        return assemble(m, pose)
    except ReachError as exc:
        raise InputError(f"line {line}: {exc}" if line is not None else str(exc)) from None


class MachineModel:
    """The forward model of the module docstring for the rows' poses: the distinct poses assembled once on the
    base machine, C and its derivatives per pose, cached for the last theta."""

    def __init__(self, base: Machine, prior: Prior, poses: Sequence[Pose], lines: Sequence[int] | None = None) -> None:
        self.base, self.prior = base, prior
        keys = [_key(p) for p in poses]
        first = {k: i for i, k in reversed(list(enumerate(keys)))}
        self.unique = sorted(first.values())
        self.row_pose = np.array([self.unique.index(first[k]) for k in keys], int)
        self.q = [_assembled(base, poses[i], None if lines is None else lines[i]) for i in self.unique]
        self._theta: bytes | None = None
        self._cache: tuple[Machine, list] = (base, [])

    def at(self, theta: FloatArray) -> Machine:
        return self._evaluate(theta)[0]

    def _evaluate(self, theta: FloatArray) -> tuple[Machine, list]:
        key = np.asarray(theta, float).tobytes()
        if key != self._theta:
            m = with_values(self.base, dict(zip(self.prior.names, (float(v) for v in self.prior.values(theta)))))
            self._cache = (m, [derivatives(m, q, self.prior.names) for q in self.q])
            self._theta = key
        return self._cache

    def _stacked(self, theta: FloatArray, value: str, derivative: str) -> tuple[FloatArray, FloatArray]:
        _, ds = self._evaluate(theta)
        p = self.prior.values(theta)
        x = np.array([getattr(d, value) for d in ds])
        dx = np.array([np.stack([getattr(d, derivative)[n] * v for n, v in zip(self.prior.names, p)], axis=-1) for d in ds])
        return x, dx  # d / d theta = p d / d p

    def compliance(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(P, 6, 6) C per distinct pose and (P, 6, 6, p) d C / d theta."""
        return self._stacked(theta, "compliance", "d_compliance")

    def gravity(self, theta: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(P, 6) t_g per distinct pose and (P, 6, p) d t_g / d theta."""
        return self._stacked(theta, "gravity", "d_gravity")

    def predict(self, theta: FloatArray, wrenches: FloatArray) -> FloatArray:
        """(N, 6) h = C w of the rows."""
        C, _ = self.compliance(theta)
        return np.einsum("nij,nj->ni", C[self.row_pose], wrenches)

    def jacobian(self, theta: FloatArray, wrenches: FloatArray) -> FloatArray:
        """(N, 6, p) d h / d theta of the rows."""
        _, dC = self.compliance(theta)
        return np.einsum("nijk,nj->nik", dC[self.row_pose], wrenches)


def fit_machine(m: Machine, prior: Prior, meas: Measurements, model: MachineModel | None = None) -> Fit:
    """The fit of the module docstring; :attr:`Fit.params` is the fitted machine (:func:`with_values`).
    ``model``: the forward model of these rows' poses, if already built (e.g. for repeated fits)."""
    check_rows(meas)
    model = model or MachineModel(m, prior, poses_of(meas.poses, meas.axes, meas.rpy), meas.lines)
    return map_fit(prior, meas, lambda th: model.predict(th, meas.wrenches), lambda th: model.jacobian(th, meas.wrenches),
                   model.at)


def predict_machine_gravity(m: Machine, f: Fit, poses: Sequence[Pose]) -> Prediction:
    """The gravity twist of the fitted machine at ``poses`` with the posterior and prior one-sigma bands."""
    model = MachineModel(m, f.prior, poses)
    g, G = model.gravity(f.theta)
    g, G = g[model.row_pose], G[model.row_pose]
    return Prediction(poses=np.array([p.position for p in poses]), gravity=g, sd=band(G, f.covariance),
                      prior_sd=band(G, np.diag(f.prior.sd**2)), jacobian=G)


def machine_candidates(m: Machine, loads: Sequence[LoadCase] = DEFAULT_LOADS, sigma: Sequence[float] = DEFAULT_SIGMA,
                       grid: tuple[int, int, int] = DESIGN_GRID) -> Measurements:
    """Every pose of a grid over the machine's workspace (with its tool axis, if the file gives one) times every
    load case (wrenches at the tool), with empty values."""
    if not loads:
        raise InputError("no load case")
    if any(c.added_mass for c in loads):
        raise InputError("dm_L (a mass added to each limb) is a load case of the built-in 3-SPR, not of a machine from files")
    ws = workspace_of(m)
    r = to_world(ws, cylinder_grid(local_cylinder(ws), *grid))
    n = len(r) * len(loads)
    axis = workspace_axis(m)
    axes = None if axis is None else np.tile(axis, (n, 1))
    return Measurements(np.repeat(r, len(loads), axis=0), np.array([c.wrench for c in loads] * len(r), float), np.zeros(n),
                        np.full((n, 6), np.nan), np.tile(default_sd(sigma), (n, 1)), tuple(range(2, n + 2)), axes)


def machine_targets(m: Machine, mean: FloatArray, length: float) -> list[int]:
    """The design targets of a machine, indices into the twist (dx dy dz dthx dthy dthz): the workspace-mean
    gravity translation along gravity in the machine's axes (dy for the paper's {R}, dz for a z-up world),
    and the largest mean gravity rotation if it is above round-off
    (:func:`spr3pin.studies.roundoff.significant` of ``mean`` (6,), rotations times ``length``):
    a symmetric platform's mean rotation is zero, and its band would say nothing."""
    from .roundoff import significant

    t = along_gravity(m)
    r = 3 + int(np.argmax(np.abs(mean[3:])))
    return [t, r] if significant(mean, length)[r] else [t]


def _target_gradients(m: Machine, prior: Prior, rule: tuple[int, int, int]) -> tuple[list[str], FloatArray]:
    """The targets' names and (t, p) d Phi_c / d theta, Phi_c the workspace means of the gravity twist's
    components of :func:`machine_targets` (the quadrature of :func:`spr3pin.studies.quadrature.cylinder_rule`
    on the machine's cylinder)."""
    ws = workspace_of(m)
    q = cylinder_rule(local_cylinder(ws), *rule)
    axis = workspace_axis(m)
    poses = poses_of(to_world(ws, q.points), None if axis is None else np.tile(axis, (len(q.points), 1)))
    model = MachineModel(m, prior, poses)
    g, G = model.gravity(prior.theta0)
    rows = machine_targets(m, q.mean(g[model.row_pose]), ws.radius)
    mean = q.mean(G[model.row_pose])  # (6, p)
    return [f"mean gravity {TWIST_COLUMNS[i]}" for i in rows], mean[rows]


def machine_design(m: Machine, prior: Prior, cands: Measurements, n: int, *, measured: Sequence[str] = TWIST_COLUMNS,
                   criterion: str = "variance", rule: tuple[int, int, int] = DESIGN_RULE) -> Design:
    """The greedy design (:func:`spr3pin.studies.experiment.design_from`) of ``n`` of the candidates for the machine."""
    model = MachineModel(m, prior, poses_of(cands.poses, cands.axes, cands.rpy), cands.lines)
    H = model.jacobian(prior.theta0, cands.wrenches)
    names, gradients = _target_gradients(m, prior, rule)
    return design_from(H, gradients, prior, cands, n, measured=measured, criterion=criterion, targets=names)
