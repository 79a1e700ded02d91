"""The MJCF springs twin of the 3-SPR: the mechanism with the paper's lumped springs in MuJoCo, which settles
under gravity to a static sag (``spr3pin urdf --out DIR --with-springs [--pose X Y Z]`` writes it as
``spr3_lumped.xml`` beside the machine files of :mod:`spr3pin.spr3.machine_files`).

At ``pose`` (default configuration (1)): the actuator and the virtual y_4 joint of each limb are two
translations in the carriage's (y_4, z_4) plane, so the coupled 2x2 block K = C^-1 of Eq. (18) (the sum over
the groups of :func:`spr3pin.spr3.routes.lumped.spring_blocks`, evaluated at the pose) becomes two slide
joints ``limb<i>_k1``, ``limb<i>_k2`` along its principal axes (:func:`spr3pin.closedloop.statics.principal_springs`,
as :mod:`spr3pin.fe` does), each with MuJoCo's joint ``stiffness`` k_m, ``springref`` = the actuator's
commanded length at ``pose`` along that axis, and ``damping`` 2 sqrt(k_m (m_L + m_P / 3)) (about critical
for the mass a limb carries; the statics does not depend on it). No position servos: the springs are the
actuators' stiffness. The keyframe ``pose`` is the assembled mechanism at ``pose`` (closed-form joint
values). The masses are those of the URDF (solid auxiliary parts whose weight does no work,
:func:`spr3pin.spr3.robot.aux_inertials`), plus a point mass ``AUX_MASS`` on each ``limb<i>_k1_link``.

What settling the twin gives (:func:`settle`): the rigid-limb gravity twist of P,
$t,GP + $t,GL' of the lumped route (:func:`spr3pin.spr3.routes.dispatch.pinocchio_deflect` with ``springs="lumped"``),
through MuJoCo's full non-linear dynamics to rest. Its limbs are rigid, so it has no limb self-weight
bending term $t,GL'' (the closed form's rho''): it is compared with $t,GP + $t,GL' only
(:func:`rigid_limb_gravity`), whatever else a route adds.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..closedloop import elements
from ..closedloop.statics import principal_springs
from ..closedloop.writers import mjcf_text
from ..errors import InputError
from ..io import write_text_atomic
from . import robot as urdf
from .kinematics import Kinematics, inverse_kinematics
from .machine_files import STEM
from .params import Params, paper_params

__all__ = [
    "STEM",
    "GravityRun",
    "Settled",
    "files",
    "gravity_run",
    "rigid_limb_gravity",
    "rigid_limb_nonlinear",
    "settle",
    "twin_robot",
    "weld_violation",
    "with_timestep",
    "write",
]

def _kin(params: Params, pose: ArrayLike | None) -> Kinematics:
    """The kinematics of ``pose``; InputError unless its limb lengths lie in the actuators' joint range of
    the URDF, [L0, 2 l_L]."""
    r = urdf.reference_pose(params) if pose is None else np.asarray(pose, float)
    if r.shape != (3,) or not np.all(np.isfinite(r)):
        raise InputError(f"pose must be three finite numbers (x, y, z in m), got {np.asarray(pose).tolist()}")
    kin = inverse_kinematics(params, r)
    lo, hi = params.compliance.L0, 2 * params.mass.l_L
    if np.any(kin.q[0] < lo) or np.any(kin.q[0] > hi):
        raise InputError(f"pose {r.tolist()} m needs limb lengths {np.round(kin.q[0], 4).tolist()} m, outside the "
                         f"actuators' range [{lo:.4f}, {hi:.4f}] m")
    return kin


def _blocks(params: Params, kin: Kinematics) -> NDArray[np.float64]:
    """(3, 2, 2) the lumped compliance of each limb on (p, y4) at the pose of ``kin`` (Eq. 18)."""
    from .routes.lumped import spring_blocks

    blocks = spring_blocks(params, kin)
    return np.sum([b[0] for b in blocks.values()], axis=0)


def twin_robot(params: Params, pose: ArrayLike | None = None) -> tuple[elements.Description, dict[str, float]]:
    """The MJCF springs twin's tree (module docstring) and its keyframe {joint: value} at ``pose``."""
    kin = _kin(params, pose)
    C = _blocks(params, kin)
    robot = copy.deepcopy(urdf.build_robot(params))
    m = params.mass
    carried = m.m_L + m.m_P / 3
    values = {k: float(v[0]) for k, v in urdf.joint_values(params, kin).items()}
    qpos = {k: v for k, v in values.items() if not k.endswith("_p")}
    for i in urdf.LIMBS:
        p = robot.joint(urdf.joint_name(i, "p"))
        k, V = principal_springs(np.linalg.inv(C[i - 1]))  # columns in (p, y4) = (z_4, y_4) coordinates
        dq = values[p.name]  # the commanded length change at the pose
        link = f"limb{i}_k1_link"
        robot.links[link] = elements.Link(link, elements.Inertial.point(elements.AUX_MASS))
        span = 2 * m.l_L
        new = []
        for n, (parent, child, origin) in enumerate(((p.parent, link, p.origin), (link, p.child, np.eye(4)))):
            axis = np.array([0.0, V[1, n], V[0, n]])  # in the carriage's axes {R4,i}
            ref = float(V[0, n] * dq)  # (p, y4) = (dq, 0) in principal coordinates
            new.append(elements.Joint(f"limb{i}_k{n + 1}", "prismatic", parent, child, origin, axis, -span, span, virtual=True,
                                  stiffness=float(k[n]), damping=2 * math.sqrt(float(k[n]) * carried), springref=ref))
            qpos[f"limb{i}_k{n + 1}"] = ref
        at = robot.joints.index(p)
        robot.joints[at:at + 1] = new
    robot.actuated = []
    return robot, qpos


def files(params: Params | None = None, pose: ArrayLike | None = None) -> dict[str, str]:
    """{``spr3_lumped.xml``: the MJCF springs twin at ``pose``} (default configuration (1))."""
    params = params or paper_params()
    twin, qpos = twin_robot(params, pose)
    return {f"{STEM}.xml": mjcf_text(twin, qpos=qpos)}


def write(params: Params | None, out_dir: str | Path, pose: ArrayLike | None = None) -> dict[str, Path]:
    """Write :func:`files` into ``out_dir`` (atomically)."""
    out_dir = Path(out_dir)
    return {name: write_text_atomic(out_dir / name, text) for name, text in files(params, pose).items()}


def rigid_limb_gravity(params: Params, pose: ArrayLike) -> NDArray[np.float64]:
    """(6,) what the springs twin is compared with: the lumped route's gravity twist with rigid limbs,
    $t,GP + $t,GL' (:func:`spr3pin.spr3.routes.dispatch.pinocchio_deflect`, ``springs="lumped"``), without any limb
    self-weight bending term $t,GL''."""
    from .routes.dispatch import pinocchio_deflect

    d = pinocchio_deflect(params, np.asarray(pose, float), None, springs="lumped")
    return d.parts["gravity_platform"][0] + d.parts["gravity_limbs_lumped"][0]


def rigid_limb_nonlinear(params: Params, pose: ArrayLike, steps: int = 10) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(linear, non-linear) gravity twists (6,) of the rigid-limb lumped model at ``pose``: the lumped route's
    URDF model (:func:`spr3pin.spr3.routes.lumped.pose_model`) without the springs' self-weight rest
    deflections, by the linear statics and by load stepping on the full geometry
    (:func:`spr3pin.closedloop.statics.nonlinear_statics`): what the springs twin's rest position is, up
    to MuJoCo's soft welds."""
    from dataclasses import replace

    from ..closedloop import statics as cp
    from .routes.lumped import pose_model

    sm = pose_model(params, _kin(params, pose))
    springs = cp.Springs(tuple(replace(b, gravity_rest=None) for b in sm.springs.blocks))
    lin = cp.prepare(sm.model, sm.q0, sm.constraints, springs, sm.frame).respond(None, 1.0).twist
    nl = cp.nonlinear_statics(sm.model, sm.q0, sm.constraints, springs, sm.frame, gravity=1.0, steps=steps)
    return np.asarray(lin, float), np.asarray(nl.twist, float)


def with_timestep(xml: str, dt: float) -> str:
    """The same MJCF with time step ``dt`` and the welds' time constant 2 ``dt``, as
    :func:`spr3pin.closedloop.writers.mjcf_text` sets them (to study the welds' softness, which falls as dt^2)."""
    import re

    xml = re.sub(r'timestep="[^"]*"', f'timestep="{float(dt)!r}"', xml)
    return re.sub(r'solref="[^" ]* ', f'solref="{2 * float(dt)!r} ', xml)


@dataclass(frozen=True)
class Settled:
    """The springs twin at rest under gravity: twist of the tool frame from the rigid assembly, [dp; dtheta]
    (m, rad; {R}; dtheta = log3(R R0^T)), the simulated time and the largest speed and weld violation left."""

    twist: NDArray[np.float64]
    time: float
    speed: float
    weld_violation: tuple[float, float]  # (m, rad)


def weld_violation(mj_model: object, mj_data: object, robot: elements.Description | None = None) -> tuple[float, float]:
    """(m, rad) the largest distance and rotation angle between the two frames of any loop closure."""
    import mujoco

    pairs = robot.closures if robot is not None else [urdf.closure_frames(i) for i in (2, 3)]
    dp, da = 0.0, 0.0
    for a, b in pairs:
        sa, sb = mj_data.site(a), mj_data.site(b)  # type: ignore[attr-defined]
        dp = max(dp, float(np.linalg.norm(sa.xpos - sb.xpos)))
        R = sa.xmat.reshape(3, 3).T @ sb.xmat.reshape(3, 3)
        quat, vel = np.zeros(4), np.zeros(3)
        mujoco.mju_mat2Quat(quat, R.ravel())
        mujoco.mju_quat2Vel(vel, quat, 1.0)
        da = max(da, float(np.linalg.norm(vel)))
    return dp, da


def paper_axes(mj_model: object, mj_data: object) -> NDArray[np.float64]:
    """(3, 3) the axes of {R} in MuJoCo's (z-up) world: the static body ``paper_R`` (the identity for a twin written
    before it, whose world is {R}); a world vector v is R^T v in {R}."""
    import mujoco

    bid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, urdf.PAPER_FRAME)
    return np.eye(3) if bid < 0 else np.array(mj_data.xmat[bid]).reshape(3, 3)  # type: ignore[attr-defined]


def settle(xml: str, duration: float = 2.0) -> Settled:
    """Run the MJCF springs twin ``xml`` from its keyframe ``pose`` under gravity for ``duration`` s and
    return the tool frame's twist from the keyframe's (rigid) assembly. Needs MuJoCo."""
    import mujoco

    mm = mujoco.MjModel.from_xml_string(xml)
    md = mujoco.MjData(mm)
    mujoco.mj_resetDataKeyframe(mm, md, 0)
    mujoco.mj_forward(mm, md)
    site = md.site(urdf.TOOL_FRAME)
    p0, R0 = site.xpos.copy(), site.xmat.reshape(3, 3).copy()
    steps = round(duration / mm.opt.timestep)
    for _ in range(steps):
        mujoco.mj_step(mm, md)
    R = site.xmat.reshape(3, 3) @ R0.T
    quat, rot = np.zeros(4), np.zeros(3)
    mujoco.mju_mat2Quat(quat, R.ravel())
    mujoco.mju_quat2Vel(rot, quat, 1.0)
    Rw = paper_axes(mm, md)  # the twist in {R}
    return Settled(twist=np.concatenate([Rw.T @ (site.xpos - p0), Rw.T @ rot]), time=steps * mm.opt.timestep,
                   speed=float(np.abs(md.qvel).max()), weld_violation=weld_violation(mm, md))


@dataclass(frozen=True)
class GravityRun:
    """An MJCF twin run under gravity from qpos0: the weld violation (m, rad) after ``at`` steps and the
    largest over the run, the displacement of P (m, {R}) after ``at`` steps and at the end, and the largest joint
    speed at the end."""

    steps: int
    time: float
    at: int
    violation_at: tuple[float, float]
    violation_max: tuple[float, float]
    tool_displacement: NDArray[np.float64]
    speed: float
    tool_displacement_at: NDArray[np.float64]


def gravity_run(xml: str, duration: float = 0.5, at: int = 500) -> GravityRun:
    """Run the MJCF ``xml`` under gravity from qpos0 (``ctrl`` = 0: the PID servos hold configuration (1)) for
    max(``at`` steps, ``duration`` s), tracking the weld violation at every step. Needs MuJoCo."""
    import mujoco

    mm = mujoco.MjModel.from_xml_string(xml)
    md = mujoco.MjData(mm)
    mujoco.mj_forward(mm, md)
    p0 = md.site(urdf.TOOL_FRAME).xpos.copy()
    steps = max(at, round(duration / mm.opt.timestep))
    worst = np.zeros(2)
    at_v, at_p = (0.0, 0.0), np.zeros(3)
    for k in range(steps):
        mujoco.mj_step(mm, md)
        v = weld_violation(mm, md)
        worst = np.maximum(worst, v)
        if k + 1 == at:
            at_v = v
            at_p = md.site(urdf.TOOL_FRAME).xpos - p0
    Rw = paper_axes(mm, md)  # displacements in {R}
    return GravityRun(steps=steps, time=steps * mm.opt.timestep, at=at, violation_at=at_v,
                      violation_max=(float(worst[0]), float(worst[1])), tool_displacement=Rw.T @ (md.site(urdf.TOOL_FRAME).xpos - p0),
                      speed=float(np.abs(md.qvel).max()), tool_displacement_at=Rw.T @ at_p)
