"""The 3-SPR in Pinocchio: the URDF tree plus its loop closures, assembled poses, Jacobians and statics.

API (stable; the compliance layer builds on it)

* :func:`build` (from the parameters, in memory, optionally with extra joints), :func:`from_robot` (from
  a :class:`spr3pin.closedloop.elements.Description`) or :func:`load` (from ``spr3.urdf`` + ``spr3.closures.yaml``) ->
  :class:`Spr3Model`.
* :func:`closure_residual`, :func:`closure_jacobian`: the stacked 6D residuals r(q) of the closures
  (``log6`` of the relative placement of each frame pair, [linear; angular]) and dr/dv (6k x nv).
* :func:`seed` (joint values of the closed-form IK), :func:`assemble` (from a platform position P,
  Newton on closures + tool position), :func:`forward_kinematics` (from three actuator lengths, Newton
  on the passive joints; :class:`~spr3pin.errors.ReachError` when they cannot be assembled).
* :func:`tool_placement`, :func:`limb_lengths`, :func:`velocity_map` (G, nv x 3, v = G qdot_a),
  :func:`platform_jacobian` (6 x 3, twist of the tool frame at P in {R}: [v_P; omega]).
* :func:`static_equilibrium`: generalized gravity g(q) (and an optional external wrench at P) balanced by
  the held joints (actuators and virtual joints) and the closure wrenches:
  ``g - J_P^T w = S^T tau + Jc^T lam``; :func:`limb_reactions`: the force of each limb on the base at
  B_i from a Pinocchio RNEA with the closure wrenches applied as external forces.

Joint sets: ``act`` (the prismatic actuators, ``name_mot``), ``virtual`` (extra joints, held at their
value by the kinematics, ``name_virtual``) and ``passive`` (the rest: S and R joints). All index arrays
are into the velocity vector v (nv); for the URDF's revolute and prismatic joints, nq = nv and q indices
are the same.

Conventions: the base frame {R} of the paper (y up, gravity -y): the files' world is z-up (REP-103) with {R}
the frame ``paper_R``, and the model is that tree re-expressed in ``paper_R``
(:func:`spr3pin.closedloop.frames.express_in`; ``Spr3Model.world`` its placement in the world, the closure file's
gravity turned into {R}); Pinocchio's ``LOCAL_WORLD_ALIGNED`` frame Jacobians, i.e. twists
[v of the frame origin; omega] in {R} axes, as the closed form's $t at P.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml
from numpy.typing import ArrayLike

from ..closedloop import assembly
from ..closedloop.constraints import (
    calc_closures,
    frame_anchors,
    frame_id,
    frame_placement,
    stacked_jacobian,
    stacked_residual,
)
from ..closedloop.constraints import closure_jacobian as tree_closure_jacobian
from ..closedloop.constraints import closure_residual as tree_closure_residual
from ..closedloop.constraints import frame_jacobian as tree_frame_jacobian
from ..closedloop.elements import Description
from ..closedloop.frames import express_in
from ..closedloop.urdfload import build_model
from ..closedloop.writers import closures_text, urdf_text
from ..errors import InputError, ParameterError, ReachError
from ..io import load_yaml, read_text_file
from . import loadcheck
from . import robot as robot_mod
from .kinematics import Kinematics, as_real_array, inverse_kinematics
from .params import Params, paper_params

__all__ = ["MAX_ITER", "TOL", "Equilibrium", "Spr3Model", "assemble", "assemble_linearised", "build", "closure_jacobian", "closure_residual", "external_forces", "forward_kinematics", "frame_jacobian", "from_robot", "limb_lengths", "limb_reactions", "load", "platform_jacobian", "seed", "seeds", "static_equilibrium", "tool_placement", "velocity_map"]

#: libyaml's safe loader where available (same result as yaml.safe_load, ten times faster)
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
#: Newton stops when the largest residual component is below this (m and rad).
TOL = 1e-12
MAX_ITER = 30


@dataclass
class Spr3Model:
    """Pinocchio model of the tree, its closure constraints and the joint sets (see module docstring)."""

    model: pin.Model
    data: pin.Data
    constraints: list  # pin.FrameAnchorConstraintModel, one per closure
    constraint_data: list
    closures: list[tuple[str, str]]
    params: Params
    actuated: list[str]
    virtual: list[str]
    act: np.ndarray  # v indices of the actuators (limb 1, 2, 3)
    passive: np.ndarray  # v indices of the passive joints
    held: np.ndarray  # v indices of the held joints: act then virtual
    tool_frame: int
    reference_pose: np.ndarray
    reference_lengths: np.ndarray
    b_frames: list[int] = field(default_factory=list)  # frame ids of the forks (origin B_i)
    # the placement of {R} in the files' world (``paper_R``; the identity for files from before it, whose world is {R})
    world: pin.SE3 = field(default_factory=pin.SE3.Identity)
    world_gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))  # the closure file's, in the world's axes

    @property
    def nv(self) -> int:
        return self.model.nv

    def idx_v(self, joint: str) -> int:
        """v index of a 1-dof joint by name."""
        if not self.model.existJointName(joint):
            raise InputError(f"no joint {joint!r} in the model")
        return int(self.model.idx_vs[self.model.getJointId(joint)])


# ------------------------------------------------------------------------------------------ loading


def _from_model(model: pin.Model, spec: dict, params: Params) -> Spr3Model:
    """The model in {R}: the URDF's z-up world re-expressed in its frame ``paper_R`` (files without it: their
    world is {R}, as before); the closures' gravity is in the world's axes."""
    model.gravity = pin.Motion(np.asarray(spec["gravity"], float), np.zeros(3))
    world = pin.SE3.Identity()
    if model.existFrame(robot_mod.PAPER_FRAME):
        model, world = express_in(model, robot_mod.PAPER_FRAME)
    for k, j in enumerate(model.joints[1:], start=1):
        if j.nq != j.nv:
            raise InputError(f"joint {model.names[k]} has nq != nv; the model expects 1-dof joints")
    cms = frame_anchors(model, spec["closed_loop"], spec["type"])
    cds = [cm.createData() for cm in cms]
    actuated = list(spec["name_mot"])
    virtual = list(spec.get("name_virtual") or [])
    m = Spr3Model(
        model=model, data=model.createData(), constraints=cms, constraint_data=cds,
        closures=[tuple(c) for c in spec["closed_loop"]], params=params, actuated=actuated, virtual=virtual,
        act=np.zeros(0, int), passive=np.zeros(0, int), held=np.zeros(0, int),
        tool_frame=model.getFrameId(spec.get("tool_frame", robot_mod.TOOL_FRAME)),
        reference_pose=np.asarray(spec["reference_pose"], float),
        reference_lengths=np.asarray(spec["reference_lengths"], float), world=world,
        world_gravity=np.asarray(spec["gravity"], float),
    )
    m.act = np.array([m.idx_v(n) for n in actuated], int)
    vir = np.array([m.idx_v(n) for n in virtual], int)
    m.held = np.concatenate([m.act, vir]).astype(int)
    m.passive = np.array(sorted(set(range(model.nv)) - set(m.held.tolist())), int)
    m.b_frames = [model.getFrameId(f"limb{i}_fork") for i in robot_mod.LIMBS]
    ref = inverse_kinematics(params, m.reference_pose).q[0]
    if np.abs(ref - m.reference_lengths).max() > 1e-9:
        raise ParameterError(
            f"the URDF was generated with other parameters: reference lengths {m.reference_lengths} m, "
            f"the parameters give {ref} m"
        )
    return m


def build(params: Params | None = None, *, exact: bool = False, **kw) -> Spr3Model:
    """The model generated in memory from the parameters (keywords of :func:`spr3pin.spr3.robot.build_robot`:
    ``aux_mass``, ``aux_inertia``, ``extra``; ``exact`` as :func:`from_robot`'s)."""
    params = params or paper_params()
    return from_robot(robot_mod.build_robot(params, **kw), params, exact=exact)


def from_robot(robot: Description, params: Params, *, exact: bool = False) -> Spr3Model:
    """The model of a :class:`spr3pin.closedloop.elements.Description` (e.g. one whose inertials the caller edited), through its
    URDF text and closure declaration; ``params`` are those it was generated with. ``exact``: that text's
    numbers to the double (:func:`spr3pin.closedloop.writers.urdf_text`), not the 12 digits of the files."""
    model = pin.buildModelFromXML(urdf_text(robot, exact=exact))
    return _from_model(model, yaml.load(closures_text(robot, exact=exact), Loader=_SAFE_LOADER), params)


def load(urdf_path: str | Path, closures_path: str | Path | None = None, params: Params | None = None) -> Spr3Model:
    """The model from ``spr3.urdf`` and its closure file (default: ``spr3.closures.yaml`` next to it).
    ``params`` must be those the files were generated with (default: the paper's)."""
    urdf_path = Path(urdf_path)
    closures_path = Path(closures_path) if closures_path else urdf_path.with_name(robot_mod.CLOSURES_NAME)
    for p in (urdf_path, closures_path):
        if not p.is_file():
            raise InputError(f"cannot read {p}: no such file")
    if params is not None and not isinstance(params, Params):
        raise InputError(f"params must be a Params (spr3pin.spr3.params.load), got {type(params).__name__}")
    params = params or paper_params()
    spec = load_yaml(read_text_file(closures_path, "closure file", InputError), f"cannot load closure file {closures_path}", InputError)
    model = build_model(urdf_path)  # the URDF's numbers and size checked first, urdfdom's fd-2 output captured
    loadcheck.check_closures(spec, model, closures_path)
    reference, ignore = pin.buildModelFromXML(urdf_text(robot_mod.build_robot(params))), set()
    if not model.existFrame(robot_mod.PAPER_FRAME):  # a file from before the z-up world: its world is {R}
        reference = express_in(reference, robot_mod.PAPER_FRAME)[0]
        ignore = {"universe", "world", robot_mod.PAPER_FRAME, f"world_to_{robot_mod.PAPER_FRAME}", f"{robot_mod.PAPER_FRAME}_to_base"}
    loadcheck.check_kinematics(model, reference, urdf_path, ignore)
    return _from_model(model, spec, params)


# --------------------------------------------------------------------------------------- kinematics


def as_configuration(m: Spr3Model, q: object) -> np.ndarray:
    """``q`` as an (nq,) float array of finite numbers; :class:`InputError` naming its length otherwise."""
    arr = as_real_array(q, "a configuration q")
    if arr.shape != (m.model.nq,) or not np.all(np.isfinite(arr)):
        raise InputError(f"a configuration q has nq = {m.model.nq} finite entries; got shape {arr.shape}")
    return arr


def closure_residual(m: Spr3Model, q: np.ndarray) -> np.ndarray:
    """(6k,) closure residuals at q: log6 of the relative placement of each frame pair."""
    return tree_closure_residual(m.model, m.data, as_configuration(m, q), m.constraints, m.constraint_data)


def closure_jacobian(m: Spr3Model, q: np.ndarray) -> np.ndarray:
    """(6k, nv) Jacobian of the closure residuals (Pinocchio's constraint Jacobian)."""
    return tree_closure_jacobian(m.model, m.data, as_configuration(m, q), m.constraints, m.constraint_data)


def tool_placement(m: Spr3Model, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P (3,), R (3, 3)) of the tool frame in {R} at q."""
    M = frame_placement(m.model, as_configuration(m, q), m.tool_frame, m.data)
    return np.array(M.translation), np.array(M.rotation)


def limb_lengths(m: Spr3Model, q: np.ndarray) -> np.ndarray:
    """(3,) limb lengths q_i = reference_lengths + actuator joint values (m)."""
    return m.reference_lengths + as_configuration(m, q)[m.act]


def seed(m: Spr3Model, kin: Kinematics, index: int = 0) -> np.ndarray:
    """Configuration q whose original joints take the closed-form values of pose ``index`` of ``kin``
    (:func:`spr3pin.spr3.robot.joint_values`); virtual joints zero."""
    vals = robot_mod.joint_values(m.params, kin.take(index))
    q = pin.neutral(m.model)
    for name, v in vals.items():
        q[m.model.idx_qs[m.model.getJointId(name)]] = v[0]
    return q


def seeds(m: Spr3Model, kin: Kinematics) -> np.ndarray:
    """(N, nq): :func:`seed` of every pose of ``kin`` (batched)."""
    Q = np.tile(pin.neutral(m.model), (kin.size, 1))
    for name, v in robot_mod.joint_values(m.params, kin).items():
        Q[:, m.model.idx_qs[m.model.getJointId(name)]] = v
    return Q


def _newton(m: Spr3Model, q: np.ndarray, free: np.ndarray, target: np.ndarray | None, tol: float,
            max_iter: int) -> tuple[np.ndarray, float, int]:
    """:func:`spr3pin.closedloop.assembly.newton` on the model (tool position = ``target`` if given)."""
    return assembly.newton(m.model, m.data, q, m.constraints, m.constraint_data, free, tol, max_iter,
                           m.tool_frame, target)


def assemble(m: Spr3Model, pose: ArrayLike, q0: np.ndarray | None = None, *, tol: float = TOL, max_iter: int = MAX_ITER) -> np.ndarray:
    """Configuration with the tool frame at P = ``pose`` and all loops closed: Newton on
    [closure residuals; P(q) - pose] over the actuated and passive joints (virtual joints held), from
    the closed-form IK (:func:`seed`) or from ``q0``."""
    r = as_real_array(pose, "a pose")
    if r.shape != (3,):
        raise InputError(f"a pose is (x, y, z) in metres; got shape {r.shape}")
    if q0 is None:
        q0 = seed(m, inverse_kinematics(m.params, r))
    free = np.concatenate([m.act, m.passive])
    q, err, _ = _newton(m, np.asarray(q0, float), free, r, tol, max_iter)
    if not err < tol:
        raise ReachError(f"pose ({', '.join(f'{v:.6g}' for v in r)}) m cannot be assembled: residual {err:.3g} after {max_iter} Newton steps")
    return q


def assemble_linearised(m: Spr3Model, pose: ArrayLike, q0: np.ndarray | None = None, *,
                        tol: float = TOL) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, Jc (6k, nv), J_tool (6, nv)): :func:`assemble`, then the closure Jacobian and the tool frame's
    Jacobian (LOCAL_WORLD_ALIGNED) at q, read from the forward kinematics of the last Newton iterate (no
    further pass; ``m.data`` is left at q: joint placements, joint Jacobians)."""
    r = np.asarray(pose, float)
    q = q_seed = seed(m, inverse_kinematics(m.params, r)) if q0 is None else np.asarray(q0, float)
    for step in range(2):  # the seed, then at most one Newton step here (the URDF's 12 digits need one)
        cds = calc_closures(m.model, m.data, q, m.constraints, m.constraint_data)
        res = stacked_residual(cds)
        tool = m.data.oMf[m.tool_frame].translation - r
        err = max(np.abs(res).max(initial=0.0), np.abs(tool).max())
        if err < tol:  # assembled: the pass above is the one the Jacobians need
            break
        if step == 1 or not np.isfinite(err):  # not there in one step: :func:`assemble` from the seed (its result, its error)
            q = assemble(m, r, q_seed, tol=tol)
            break
        # the first iteration of :func:`spr3pin.closedloop.assembly.newton`, from the pass above (the same arithmetic)
        J = np.vstack([stacked_jacobian(m.model, m.data, m.constraints, cds),
                       pin.getFrameJacobian(m.model, m.data, m.tool_frame, pin.LOCAL_WORLD_ALIGNED)[:3]])
        free = np.concatenate([m.act, m.passive])
        dv = np.zeros(m.model.nv)
        dv[free] = -assembly.lstsq(J[:, free], np.concatenate([res, tool]))
        q = pin.integrate(m.model, q, dv)
    Jc = stacked_jacobian(m.model, m.data, m.constraints, m.constraint_data)
    return q, Jc, np.array(pin.getFrameJacobian(m.model, m.data, m.tool_frame, pin.LOCAL_WORLD_ALIGNED))


def forward_kinematics(
    m: Spr3Model,
    lengths: Sequence[float],
    q0: np.ndarray | None = None,
    *,
    tol: float = TOL,
    max_iter: int = MAX_ITER,
    max_halvings: int = 6,
) -> np.ndarray:
    """Forward kinematics (the paper does not give it): the configuration with limb lengths ``lengths``
    (m) and all loops closed, by Newton on the passive joints (virtual joints held) from ``q0`` (default:
    the reference configuration). If Newton fails, the lengths are approached in smaller steps from
    ``q0``'s (continuation, up to 2^max_halvings steps). Raises :class:`ReachError` when the lengths
    cannot be assembled."""
    target = np.asarray(lengths, float)
    if target.shape != (3,) or not np.all(np.isfinite(target)):
        raise InputError(f"three finite actuator lengths (m) are needed; got {target.tolist()}")
    if np.any(target <= 0):
        raise ReachError(f"actuator lengths {target.tolist()} m cannot be assembled: lengths must be > 0")
    q_start = pin.neutral(m.model) if q0 is None else np.asarray(q0, float).copy()
    start = limb_lengths(m, q_start)
    err = np.inf
    for halving in range(max_halvings + 1):
        n_steps = 2**halving
        q = q_start.copy()
        ok = True
        for k in range(1, n_steps + 1):
            q[m.act] = start + (target - start) * k / n_steps - m.reference_lengths
            q, err, _ = _newton(m, q, m.passive, None, tol, max_iter)
            if not err < tol:
                ok = False
                break
        if ok:
            _check_branch(m, q, target)
            return q
    raise ReachError(
        f"actuator lengths ({', '.join(f'{v:.6g}' for v in target)}) m cannot be assembled: the loop-closure "
        f"residual stays at {err:.3g} (m, rad) after Newton with up to {2**max_halvings} continuation steps"
    )


def _check_branch(m: Spr3Model, q: np.ndarray, lengths: np.ndarray) -> None:
    """The assembly must be a regular one with the platform in front of the base."""
    p, _ = tool_placement(m, q)
    Jp = closure_jacobian(m, q)[:, m.passive]
    s = np.linalg.svd(Jp, compute_uv=False)
    if not (p[2] > 0 and s[-1] > 1e-8 * s[0]):
        raise ReachError(
            f"actuator lengths ({', '.join(f'{v:.6g}' for v in lengths)}) m assemble only at a singular or "
            f"inverted configuration (P = {np.round(p, 6).tolist()} m)"
        )


# ---------------------------------------------------------------------------------------- Jacobians


def velocity_map(m: Spr3Model, q: np.ndarray) -> np.ndarray:
    """(nv, 3) closed-loop velocity map G: v = G qdot_a with the virtual joints held,
    G[act] = I, G[passive] = -Jc[:, passive]^+ Jc[:, act]."""
    Jc = closure_jacobian(m, q)
    G = np.zeros((m.nv, len(m.act)))
    G[m.act] = np.eye(len(m.act))
    G[m.passive] = -np.linalg.lstsq(Jc[:, m.passive], Jc[:, m.act], rcond=None)[0]
    return G


def frame_jacobian(m: Spr3Model, q: np.ndarray, frame: int | str | None = None) -> np.ndarray:
    """(6, nv) tree Jacobian of a frame (default the tool) in LOCAL_WORLD_ALIGNED: [v origin; omega]."""
    fid = m.tool_frame if frame is None else frame_id(m.model, frame)
    return tree_frame_jacobian(m.model, m.data, as_configuration(m, q), fid)


def platform_jacobian(m: Spr3Model, q: np.ndarray) -> np.ndarray:
    """(6, 3) closed-loop Jacobian of the tool frame: twist [v_P; omega] in {R} per actuator rate."""
    return frame_jacobian(m, q) @ velocity_map(m, q)


# ------------------------------------------------------------------------------------------- statics


@dataclass(frozen=True)
class Equilibrium:
    """Static equilibrium at q: ``g - J_P^T w = S^T tau + Jc^T lam``.

    ``gravity``: generalized gravity g(q) (nv,), the joint torques/forces that hold the tree against
    gravity; ``actuator_forces`` (3,): tau of the actuators (N, along s4: the force the carriage exerts on
    the limb body); ``virtual_forces``: tau of the virtual joints; ``closure_wrenches`` (k, 6): lam per
    closure, in Pinocchio's constraint convention (the generalized force of a closure is Jc^T lam)."""

    q: np.ndarray
    gravity: np.ndarray
    actuator_forces: np.ndarray
    virtual_forces: np.ndarray
    closure_wrenches: np.ndarray
    wrench: np.ndarray


def static_equilibrium(m: Spr3Model, q: np.ndarray, wrench: Sequence[float] | None = None) -> Equilibrium:
    """Actuator forces and closure wrenches that hold the mechanism at q against gravity and an external
    wrench ``w`` = [F; M at P] in {R} on the platform (default zero): solve
    [S_held^T  Jc^T] [tau; lam] = g(q) - J_P(q)^T w (square and regular away from singularities)."""
    q = as_configuration(m, q)
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float)
    if w.shape != (6,):
        raise InputError(f"a wrench is [Fx, Fy, Fz, Mx, My, Mz]; got shape {w.shape}")
    g = np.array(pin.computeGeneralizedGravity(m.model, m.data, q))
    Jc = closure_jacobian(m, q)
    JP = pin.getFrameJacobian(m.model, m.data, m.tool_frame, pin.LOCAL_WORLD_ALIGNED)
    S = np.zeros((len(m.held), m.nv))
    S[np.arange(len(m.held)), m.held] = 1.0
    A = np.hstack([S.T, Jc.T])
    if A.shape[0] != A.shape[1]:
        raise InputError(f"statics system is {A.shape[0]} x {A.shape[1]}, not square: check the held joints")
    x = np.linalg.solve(A, g - JP.T @ w)
    nh, na = len(m.held), len(m.act)
    return Equilibrium(q=q, gravity=g, actuator_forces=x[:na], virtual_forces=x[na:nh],
                       closure_wrenches=x[nh:].reshape(-1, 6), wrench=w)


def external_forces(m: Spr3Model, eq: Equilibrium) -> pin.StdVec_Force:
    """The closure wrenches and the external wrench of ``eq`` as Pinocchio external forces (per joint,
    LOCAL), such that ``pin.rnea(model, data, q, 0, 0, fext)`` = S_held^T tau: the torques of the passive
    joints vanish (checked in the tests)."""
    model, data = m.model, m.data
    calc_closures(model, data, eq.q, m.constraints, m.constraint_data)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for cm, cd, lam in zip(m.constraints, m.constraint_data, eq.closure_wrenches):
        forces = pin.StdVec_Force()
        for _ in range(model.njoints):
            forces.append(pin.Force.Zero())
        cm.mapConstraintForceToJointSpace(model, data, cd, lam, forces, pin.LOCAL)
        for j in range(model.njoints):
            fext[j] = fext[j] + forces[j]
    if np.any(eq.wrench):
        jp = model.frames[m.tool_frame].parentJoint
        P = data.oMf[m.tool_frame].translation
        F, M = eq.wrench[:3], eq.wrench[3:]
        fext[jp] = fext[jp] + data.oMi[jp].actInv(pin.Force(F, M + np.cross(P, F)))  # about O of {R}
    return fext


def limb_reactions(m: Spr3Model, eq: Equilibrium) -> np.ndarray:
    """(3, 6) force of each limb on the base [f; moment about B_i] in {R} (N, N m).

    RNEA at zero velocity with :func:`external_forces` gives the spatial force transmitted through each
    actuated (prismatic) joint, i.e. the force of the limb body on the S joint, which the S joint's
    massless links (their auxiliary masses sit at B_i and are not part of the limb) pass on to the
    base. The paper's rho_w are its components along s4 and s5 (Eq. 12); the moment about B_i vanishes
    (an S joint), which the tests check."""
    model, data = m.model, m.data
    pin.rnea(model, data, eq.q, np.zeros(model.nv), np.zeros(model.nv), external_forces(m, eq))
    pin.updateFramePlacements(model, data)
    out = np.zeros((len(m.act), 6))
    for k, name in enumerate(m.actuated):
        j = model.getJointId(name)
        fw = data.oMi[j].act(data.f[j])  # carriage on limb body, about the origin of {R}
        f, mo = np.array(fw.linear), np.array(fw.angular)
        B = np.array(data.oMf[m.b_frames[k]].translation)
        out[k, :3], out[k, 3:] = -f, -(mo - np.cross(B, f))
    return out
