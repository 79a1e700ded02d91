"""Measure how closely the URDF/Pinocchio route matches the closed form (the numbers of docs/urdf.md).

    PYTHONPATH=. python scripts/urdf_crosscheck.py [--poses 200] [--fk 1000]

Prints: residuals and pose errors at configuration (1) in Pinocchio (URDF and MJCF twin) and MuJoCo;
over random workspace poses the largest assembly errors, FK round-trip error and Newton iterations;
the largest relative difference of the limb forces rho_w (Eq. 12) between Pinocchio and the closed form,
with and without the auxiliary masses; and the conditioning of the mass matrix at configuration (1).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin

from spr3pin.paper.closedform import gravity_wrenches
from spr3pin.spr3 import model as M
from spr3pin.spr3 import robot as robot_mod
from spr3pin.spr3.kinematics import inverse_kinematics, jacobian, random_workspace_poses
from spr3pin.spr3.params import paper_params

ROOT = Path(__file__).resolve().parents[1]


def poses(n: int, seed: int) -> np.ndarray:
    return random_workspace_poses(paper_params().workspace, n, seed)


def rho_pin(m: M.Spr3Model, q: np.ndarray) -> np.ndarray:
    f = M.limb_reactions(m, M.static_equilibrium(m, q))
    pin.forwardKinematics(m.model, m.data, q)
    ax = [m.data.oMi[m.model.getJointId(robot_mod.joint_name(i, "s3"))].rotation for i in robot_mod.LIMBS]
    return np.array([f[k, :3] @ ax[k][:, 2] for k in range(3)] + [f[k, :3] @ ax[k][:, 1] for k in range(3)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=200)
    ap.add_argument("--fk", type=int, default=1000)
    args = ap.parse_args()
    p = paper_params()
    ref = inverse_kinematics(p, robot_mod.reference_pose(p))
    m = M.load(ROOT / "urdf" / robot_mod.URDF_NAME, params=p)
    q0 = pin.neutral(m.model)
    P, R = M.tool_placement(m, q0)
    print(f"configuration (1), URDF in Pinocchio: |P - P_cf| = {np.abs(P - ref.r[0]).max():.2e} m, "
          f"|R - R_cf| = {np.abs(R - ref.R[0]).max():.2e}, closure residual {np.abs(M.closure_residual(m, q0)).max():.2e}")
    model, _, fcms = pin.buildModelAndConstraintsFromMJCF(str(ROOT / "urdf" / robot_mod.MJCF_NAME))
    data = model.createData()
    pin.computeJointJacobians(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    res = 0.0
    for cm in fcms:
        cd = cm.createData()
        cm.calc(model, data, cd)
        res = max(res, np.abs(np.asarray(cd.constraint_position_error)).max())
    T = data.oMf[model.getFrameId(robot_mod.PAPER_FRAME)].actInv(data.oMf[model.getFrameId(robot_mod.TOOL_FRAME)])  # in {R}
    print(f"configuration (1), MJCF twin in Pinocchio: |P - P_cf| = {np.abs(T.translation - ref.r[0]).max():.2e} m, closure residual {res:.2e}")
    try:
        import mujoco

        mm = mujoco.MjModel.from_xml_path(str(ROOT / "urdf" / robot_mod.MJCF_NAME))
        md = mujoco.MjData(mm)
        mujoco.mj_forward(mm, md)
        rows = md.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        paper = md.body(robot_mod.PAPER_FRAME)  # the tool in {R}: relative to the body paper_R of the z-up world
        tool = paper.xmat.reshape(3, 3).T @ (md.site(robot_mod.TOOL_FRAME).xpos - paper.xpos)
        print(f"configuration (1), MJCF twin in MuJoCo {mujoco.__version__}: |P - P_cf| = "
              f"{np.abs(tool - ref.r[0]).max():.2e} m, weld residual {np.abs(md.efc_pos[rows]).max():.2e}")
    except ImportError:
        print("MuJoCo not installed: skipped")

    X = poses(args.poses, seed=3)
    kin = inverse_kinematics(p, X)
    J = jacobian(kin)
    wGP, wGL = gravity_wrenches(p, kin)
    m0 = M.build(p, aux_mass=0.0, aux_inertia=0.0)
    e_pos = e_rot = e_q = e_rho = e_rho0 = 0.0
    for k, r in enumerate(X):
        q = M.assemble(m, r)
        P, R = M.tool_placement(m, q)
        e_pos, e_rot = max(e_pos, np.abs(P - r).max()), max(e_rot, np.abs(R - kin.R[k]).max())
        e_q = max(e_q, np.abs(M.limb_lengths(m, q) - kin.q[k]).max())
        rho_cf = np.linalg.solve(J[k].T, wGP[k] + wGL[k])
        sc = np.abs(rho_cf).max()
        e_rho = max(e_rho, np.abs(rho_pin(m, q) - rho_cf).max() / sc)
        e_rho0 = max(e_rho0, np.abs(rho_pin(m0, q) - rho_cf).max() / sc)
    print(f"{args.poses} workspace poses, assembly: max |P - P_cf| = {e_pos:.2e} m, max |R - R_cf| = {e_rot:.2e}, max |q - q_cf| = {e_q:.2e} m")
    print(f"{args.poses} workspace poses, gravity: max |rho_w - rho_w,cf| / max|rho_w,cf| = {e_rho:.2e} "
          f"(solid auxiliary parts, robot.aux_inertials), {e_rho0:.2e} (aux_mass = 0)")

    Y = poses(args.fk, seed=11)
    kq = inverse_kinematics(p, Y).q
    worst, iters = 0.0, []
    for k in range(len(Y)):
        q = M.forward_kinematics(m, kq[k])
        worst = max(worst, np.abs(M.tool_placement(m, q)[0] - Y[k]).max())
        qs = pin.neutral(m.model)
        qs[m.act] = kq[k] - m.reference_lengths
        iters.append(M._newton(m, qs, m.passive, None, M.TOL, M.MAX_ITER)[2])
    print(f"{args.fk} workspace poses, forward kinematics from configuration (1): max |P - P_cf| = {worst:.2e} m, "
          f"Newton iterations {min(iters)}-{max(iters)} (median {int(np.median(iters))})")
    Mq = pin.crba(m.model, m.data, q0)
    Mq = np.triu(Mq) + np.triu(Mq, 1).T
    w = np.linalg.eigvalsh(Mq)
    print(f"mass matrix of the tree at configuration (1): eigenvalues {w.min():.2e} .. {w.max():.2e} (solid auxiliary parts, robot.aux_inertials)")
    aux = robot_mod.aux_inertials(p)
    print("solid auxiliary parts: " + ", ".join(f"{part} {aux[f'limb2_{part}'].mass:.2f} kg" for part in ("fork", "block", "carriage", "tip")))


if __name__ == "__main__":
    main()
