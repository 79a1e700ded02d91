"""The 3-SPR's natural frequencies by OpenSees ``eigen`` on the FE frame (:mod:`spr3pin.fe.opensees`), with
the masses of the Pinocchio component model: an independent check of :func:`spr3pin.spr3.modes.component_modes`.

Stiffness: the FE frame of :func:`spr3pin.fe.opensees.build_model` with ``n_span`` = the Pinocchio beam's
segments (so that its nodes are the Pinocchio pieces' mass centres along the limb; the limb-body coupling
spring is split as the component route splits it) and the P joint rigid along x4, as the Pinocchio routes
have it (``FEOptions.p_joint_x4``; the default ``"lateral"`` gives the limbs a swing about s5 that the
static routes do not have). For the lumped route (:data:`LAYOUTS`) the limb body's compliance moves to B
as well (``lbody_axial``, ``lbody_bending`` = ``"at_b"``: a rigid limb). What still differs from the
component route: the FE beam also bends about s5; its torsion, the R joint's x5 and its z5 rotation are
penalties instead of rigid; the beam is Euler-Bernoulli instead of rigid pieces on hinges.

Masses: every body of the Pinocchio model with mass (:func:`spr3pin.closedloop.modes.rigid_bodies`: the
platform, the limb-body pieces) as six point masses m/6 at c +- d_k e_k on nodes rigidly linked to its FE
node (the platform: P; a limb piece: the beam node nearest its centre), e_k the principal axes of its
inertia I about c and d_k = sqrt(3 J_k / m), J_k = tr(I)/2 - I_k: the same mass, centre and inertia
tensor. Dropped: the S-joint links' 1e-6 kg m^2 (massless links; OpenSees node masses need a mass).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..closedloop.modes import rigid_bodies
from ..errors import InputError
from ..spr3.kinematics import inverse_kinematics
from ..spr3.params import Params
from ..spr3.routes import component, lumped
from .opensees import FEOptions, build_model, eigen_frame


def inertia_points(mass: float, com: np.ndarray, inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(6, 3) points and (6,) masses with the given mass, centre and inertia tensor about it (module doc)."""
    I, E = np.linalg.eigh(0.5 * (inertia + inertia.T))
    J = np.maximum(0.5 * I.sum() - I, 0.0)
    d = np.sqrt(3.0 * J / mass)
    pts = np.concatenate([com + d[k] * E[:, k] * s for k in range(3) for s in (1.0, -1.0)]).reshape(6, 3)
    return pts, np.full(6, mass / 6.0)


@dataclass(frozen=True)
class FEModes:
    """OpenSees' lowest w^2 (rad^2/s^2) at one pose, the FE model and the mass it carries (kg)."""

    omega2: np.ndarray
    nodes: int
    mass: float

    @property
    def frequency(self) -> np.ndarray:
        return np.sqrt(self.omega2) / (2 * np.pi)


#: FEOptions that put the FE frame in each Pinocchio route's layout (module doc).
LAYOUTS: dict[str, dict[str, object]] = {
    "component": {"lbody_coupling": True, "p_joint_x4": "rigid"},
    "lumped": {"lbody_coupling": True, "p_joint_x4": "rigid", "lbody_axial": "at_b", "lbody_bending": "at_b"},
}


def fe_modes(params: Params, pose: object, n: int = 6, segments: int = 20, options: FEOptions | None = None,
             springs: str = "component") -> FEModes:
    """The lowest ``n`` natural frequencies of the FE frame with the masses of the Pinocchio model of
    ``springs`` (``"component"``: the beam pieces; ``"lumped"``: the rigid limbs with their tube inertia),
    in that route's layout (:data:`LAYOUTS`) unless ``options`` are given (module doc)."""
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise InputError(f"the number of modes must be a whole number >= 1, not {n}")
    if springs not in LAYOUTS:
        raise InputError(f"springs are one of {', '.join(LAYOUTS)}, not {springs!r}")
    kin = inverse_kinematics(params, np.asarray(pose, float).reshape(1, 3))
    options = options or FEOptions(n_span=segments, n_overhang=2, **LAYOUTS[springs])
    fe = build_model(params, kin.r[0], options)
    if springs == "component":
        sm = component.pose_model(params, kin, 0, segments)
        model, q0 = sm.model, sm.q0
    else:
        lm = lumped.lumped_model(params)
        model, q0 = lm.robot.model, lumped.linearise(lm, kin).q[0]
    nodes = list(fe.frame.nodes)
    rigid = list(fe.frame.rigid)
    masses: dict[int, float] = {}
    total = 0.0
    for name, m, c, I in rigid_bodies(model, model.createData(), q0):
        if name.split("_")[1] in ("s1", "s2", "s3"):
            continue  # the lumped model's S-joint links: centre at B, which does not move
        limb = int(name[4]) - 1
        if name.endswith("_r"):  # the platform and the tips welded to it
            master = fe.P
        else:
            beam = np.array(fe.limbs[limb].beam)
            master = int(beam[np.argmin(np.linalg.norm(fe.frame.nodes[beam] - c, axis=1))])
        pts, ms = inertia_points(m, c, I)
        for p, mk in zip(pts, ms):
            nodes.append(p)
            rigid.append((master, len(nodes) - 1))
            masses[len(nodes) - 1] = float(mk)
        total += m
    frame = replace(fe.frame, nodes=np.array(nodes), rigid=tuple(rigid))
    w2 = eigen_frame(frame, masses, int(n))
    return FEModes(omega2=w2, nodes=len(nodes), mass=total)
