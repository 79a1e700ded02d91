"""Finite-element frame model of the 3-SPR: an independent cross-check of the closed form (Section 4, Table 8).

The paper checks its semi-analytic model against ANSYS with the base and the platform rigid and each joint
a bushing with the compliances of Tables 2-5 in its own body frame. This module builds the same kind of
model from a :class:`~spr3pin.spr3.params.Params` and solves it with OpenSees (``openseespy``, optional extra
``[fe]``). It knows the geometry (``spr3pin.spr3.kinematics``) and the component data, not Eqs. (9)-(34): the
joint forces, the compatibility of the loops and the distributed self-weight come out of the FE solution.

The model of one limb i at a pose (all zero-length springs are translational 3x3 or rotational 3x3
blocks; directions not listed are free):

* **S joint** at B_i: three translational springs in series (base -> fork -> block -> ...), spring j with
  the coupled 3x3 compliance C_j of Tables 3-4 in its body frame {R_j,i} (``paper.s_joint_frames``):
  K_j = (F_j C_j F_j^T)^-1. The three rotations are free (the S joint).
* **P joint** at B_i: a translational spring, in {R4} = [n, s5, s4]: c_z4z4,P of Eq. (32) along z4,
  c_y4y4,P along y4 (Table 5). Its rotations carry no moment (the block turns freely on the S joint),
  so they are left free; its x4 compliance is immaterial (x4 at B is a mechanism direction of the limb,
  the rotation about the R joint's axis, Eq. 25's "infinity") and set equal to c_y4y4,P.
* **Limb body**: Euler-Bernoulli beams along the limb axis from A_i (x = 0) through B_i (x = q) to the
  far end x = 2 l_L (the part of the tube beyond the S joint). EI = q^3 / (3 c_y4y4,L_body(q)) and
  EA = q / c_z4z4,L_body, so that its tip compliance at B, clamped at A, is Table 2's (Eq. 27). The
  overhang beyond B has the same section; its own stiffness does not reach P, it only carries its share
  of the weight to B as a shear force and a bending moment, which is how the settled uniform-load model
  treats it. Table 2's coupling c_y4z4,L_body (a straight beam has none) is a translational spring at B
  between the beam and the P joint with compliance [[a, c], [c, b]] in (y4, z4), b = c_z4z4,L_body / 2,
  a = 2 c^2 / b; the beam then gets c_y4y4 - a and c_z4z4 - b, so the sum at B is Table 2's exactly
  (a / c_y4y4 <= 3e-4; ``FEOptions.lbody_coupling = False`` drops the spring and keeps EI exact).
  Torsion of the tube is rigid (penalty).
* **R joint** at A_i, in {R5} = [n, s5, s4] at A: linear y5 and z5 and angular x5 compliances
  (Table 2), rotation about s5 free, the other two directions (x5 linear, z5 angular) rigid (penalty).
* **Platform**: rigid (``rigidLink beam``) from P to A_1..3 and to G0; **base**: fixed.

Loads: the external wrench at P; the platform's weight -m_P g y at G0; each limb's weight -m_L g y spread
uniformly over [0, 2 l_L] from A (``readings.self_weight = "uniform"``, the settled model; ``"point"``
puts it at x = l_L) with the couple of its offset t n_i as a uniformly distributed couple
(work-equivalent nodal loads, exact for Euler-Bernoulli elements). Euler-Bernoulli elements with
work-equivalent loads are nodally exact, so the mesh does not change the answer.

Engine: OpenSees has no fully coupled zero-length element in openseespy 3.7 (no ``LinearElasticSpring``),
so each coupled 3x3 block is written in its principal axes (:func:`principal_springs`): K = V diag(k) V^T
is exactly a ``zeroLength`` element oriented along the eigenvectors V with uniaxial springs k. A rigid
direction is a penalty spring of compliance ``min compliance / FEOptions.rigid_factor``.
"""

from __future__ import annotations

import atexit
import functools
import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..closedloop.statics import principal_springs
from ..errors import InputError, Spr3pinError
from ..io import progress as progress_bar
from ..paper.closedform import Deflection, limb_self_weight_sag, normal_reaction
from ..spr3.components import (
    Y_HAT,
    lbody_compliance,
    lbody_split,
    p_joint_axial,
    s_joint_compliance_r4,
    s_joint_frames,
)
from ..spr3.kinematics import Kinematics, inverse_kinematics
from ..spr3.params import Params
from ..spr3.twists import as_wrench

__all__ = ["COMPARED_PARTS", "COMPLETED_PARTS_CHECKED", "COMPLETED_TOL", "DIFFERENCES", "FE_PARTS", "Beam", "FEDeflection", "FEOptions", "FEUnavailableError", "Frame", "FrameSolution", "LimbNodes", "LoadCase", "SPRModel", "Spring", "beam_axes", "build_model", "compare", "compare_completed", "eigen_frame", "fe_available", "fe_compliance", "fe_deflect", "load_cases", "named_differences", "solve_frame"]

#: Twist parts that :func:`fe_deflect` returns, as in spr3pin.paper (the limb weight is one load case).
FE_PARTS: tuple[str, ...] = ("external", "gravity_platform", "gravity_limbs")


class FEUnavailableError(Spr3pinError, ImportError):
    """OpenSeesPy (the optional extra ``spr3pin[fe]``) is not installed or cannot load."""


def _ops():
    """The OpenSees interpreter module, or :class:`FEUnavailableError` with the fix."""
    try:
        import openseespy.opensees as ops
    except Exception as exc:  # noqa: BLE001  (ImportError, or RuntimeError when the system BLAS is missing)
        raise FEUnavailableError(
            "the FE model needs OpenSeesPy: pip install 'spr3pin[fe]' (on Debian it also needs "
            f"libblas3 and liblapack3: apt-get install libblas3 liblapack3); import failed: {exc}"
        ) from None
    _mute_exit_banner()
    return ops


@functools.lru_cache(maxsize=1)
def _mute_exit_banner() -> None:
    """OpenSees prints "Process 0 Terminating" on stderr from a C++ destructor after Python's own exit
    handlers; send file descriptor 2 to /dev/null at exit (after everything Python prints) to drop it."""

    def mute() -> None:
        sys.stderr.flush()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)

    atexit.register(mute)


def fe_available() -> bool:
    """True when OpenSeesPy imports."""
    try:
        _ops()
    except FEUnavailableError:
        return False
    return True


# ------------------------------------------------------------------------------------- frame description


@dataclass(frozen=True)
class Spring:
    """A zero-length spring between nodes i and j: translational and rotational 3x3 stiffness blocks in
    the base frame {R} (N/m, N m/rad); a zero eigenvalue is a free direction, ``None`` a free block."""

    i: int
    j: int
    lin: np.ndarray | None = None
    ang: np.ndarray | None = None
    name: str = ""


@dataclass(frozen=True)
class Beam:
    """An Euler-Bernoulli beam element i -> j with axial EA (N), bending EI (N m^2, both axes, or about its
    local z only when ``EI2`` gives the bending about its local y) and torsion GJ (N m^2); ``vecxz`` a vector
    in its local x-z plane (not along the beam)."""

    i: int
    j: int
    EA: float
    EI: float
    GJ: float
    vecxz: np.ndarray
    name: str = ""
    EI2: float | None = None


@dataclass(frozen=True)
class Frame:
    """A 3D frame: node coordinates (M, 3) in m; ``fixed`` maps node -> 6 flags (1 = fixed dof);
    ``rigid`` lists (master, slave) rigid links; ``labels`` names nodes."""

    nodes: np.ndarray
    fixed: Mapping[int, tuple[int, int, int, int, int, int]]
    springs: tuple[Spring, ...]
    beams: tuple[Beam, ...]
    rigid: tuple[tuple[int, int], ...] = ()
    labels: Mapping[str, int] = field(default_factory=dict)


@dataclass(frozen=True)
class LoadCase:
    """Nodal loads (node, [F; M]) in {R} (N, N m), uniform beam loads (beam index, force per unit length
    in {R}, N/m) on whole elements, and point loads inside an element (beam index, fraction 0..1 of its
    length from node i, force in {R}, N)."""

    nodal: tuple[tuple[int, np.ndarray], ...] = ()
    beam_uniform: tuple[tuple[int, np.ndarray], ...] = ()
    beam_point: tuple[tuple[int, float, np.ndarray], ...] = ()


@dataclass(frozen=True)
class FrameSolution:
    """Nodal displacements (M, 6) [u; rotation vector] in {R} and the support reactions (M, 6)."""

    disp: np.ndarray
    reaction: np.ndarray


def beam_axes(frame: Frame, beam: Beam) -> np.ndarray:
    """(3, 3) local axes [x y z] (columns) of a beam as OpenSees' Linear transformation defines them:
    x from i to j, y = vecxz x x / |.|, z = x x y."""
    x = frame.nodes[beam.j] - frame.nodes[beam.i]
    x = x / np.linalg.norm(x)
    y = np.cross(np.asarray(beam.vecxz, float), x)
    ny = np.linalg.norm(y)
    if ny < 1e-9:
        raise InputError(f"beam {beam.name or (beam.i, beam.j)}: vecxz is parallel to the beam")
    y = y / ny
    return np.stack([x, y, np.cross(x, y)], axis=-1)


def solve_frame(frame: Frame, cases: Mapping[str, LoadCase]) -> dict[str, FrameSolution]:
    """Linear static solution of ``frame`` for each load case, by OpenSees.

    Exact constraints (``Transformation`` handler) for the rigid links, a dense LU solver (``FullGeneral``),
    one linear step. The model is rebuilt for each case (it is small), so the cases are independent.
    """
    ops = _ops()
    out = {}
    for name, case in cases.items():
        _build(ops, frame)
        ops.timeSeries("Constant", 1)
        ops.pattern("Plain", 1, 1)
        for node, load in case.nodal:
            ops.load(int(node) + 1, *map(float, np.asarray(load, float).reshape(6)))
        for b, w in case.beam_uniform:
            ax = beam_axes(frame, frame.beams[b])
            wl = ax.T @ np.asarray(w, float)  # local (x, y, z) components
            ops.eleLoad("-ele", _beam_tag(frame, b), "-type", "-beamUniform", float(wl[1]), float(wl[2]), float(wl[0]))
        for b, frac, force in case.beam_point:
            ax = beam_axes(frame, frame.beams[b])
            pl = ax.T @ np.asarray(force, float)
            ops.eleLoad("-ele", _beam_tag(frame, b), "-type", "-beamPoint", float(pl[1]), float(pl[2]), float(frac), float(pl[0]))
        ops.constraints("Transformation")
        ops.numberer("Plain")
        ops.system("FullGeneral")
        ops.algorithm("Linear")
        ops.integrator("LoadControl", 1.0)
        ops.analysis("Static")
        if ops.analyze(1) != 0:
            ops.wipe()
            raise Spr3pinError(f"the FE solution failed for load case {name!r} (singular stiffness: a free mechanism?)")
        ops.reactions()
        m = len(frame.nodes)
        disp = np.array([ops.nodeDisp(k + 1) for k in range(m)], dtype=float)
        reac = np.array([ops.nodeReaction(k + 1) for k in range(m)], dtype=float)
        out[name] = FrameSolution(disp=disp, reaction=reac)
    ops.wipe()
    return out


def eigen_frame(frame: Frame, masses: Mapping[int, float], n: int) -> np.ndarray:
    """(n,) the lowest eigenvalues w^2 (rad^2/s^2) of ``frame`` with translational point masses (kg) at
    nodes (``ops.mass``, no rotary inertia: give a rigid body's inertia as masses on rigidly linked nodes),
    by OpenSees ``eigen`` (ARPACK, exact ``Transformation`` constraints for the rigid links)."""
    ops = _ops()
    _build(ops, frame)
    for node, m in masses.items():
        ops.mass(int(node) + 1, float(m), float(m), float(m), 0.0, 0.0, 0.0)
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    try:
        w2 = ops.eigen(int(n))
    except Exception as exc:  # noqa: BLE001  (OpenSees raises a bare Exception: ARPACK or the factorisation failed)
        ops.wipe()
        raise Spr3pinError(f"the FE eigen analysis failed ({exc}): a free mechanism or too few mass degrees of freedom") from None
    ops.wipe()
    return np.asarray(w2, float)


def _beam_tag(frame: Frame, b: int) -> int:
    return 1 + b


def _build(ops, frame: Frame) -> None:
    ops.wipe()
    ops.logFile("/dev/null", "-noEcho")
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for k, xyz in enumerate(np.asarray(frame.nodes, float)):
        ops.node(k + 1, *map(float, xyz))
    for k, mask in frame.fixed.items():
        ops.fix(int(k) + 1, *map(int, mask))
    for master, slave in frame.rigid:
        ops.rigidLink("beam", int(master) + 1, int(slave) + 1)
    tag = 1
    for b, beam in enumerate(frame.beams):
        ax = beam_axes(frame, beam)
        ops.geomTransf("Linear", b + 1, *map(float, ax[:, 2]))  # local z as vecxz: reproduces beam_axes
        # E = 1, G = 1: A = EA, Iz = EI, Iy = EI2 (default EI), J = GJ
        iy = beam.EI if beam.EI2 is None else beam.EI2  # OpenSees: A E G J Iy Iz
        ops.element("elasticBeamColumn", _beam_tag(frame, b), beam.i + 1, beam.j + 1, float(beam.EA), 1.0, 1.0, float(beam.GJ), float(iy), float(beam.EI), b + 1)
        tag = max(tag, _beam_tag(frame, b) + 1)
    mat = 1
    for s in frame.springs:
        for block, dirs in ((s.lin, (1, 2, 3)), (s.ang, (4, 5, 6))):
            if block is None:
                continue
            stiff, V = principal_springs(block)
            use = [m for m in range(3) if stiff[m] > 0.0]
            if not use:
                continue
            mats = []
            for m in use:
                ops.uniaxialMaterial("Elastic", mat, float(stiff[m]))
                mats.append(mat)
                mat += 1
            ops.element("zeroLength", tag, s.i + 1, s.j + 1, "-mat", *mats, "-dir", *[dirs[m] for m in use], "-orient", *map(float, V[:, 0]), *map(float, V[:, 1]))
            tag += 1


# ------------------------------------------------------------------------------------------- 3-SPR model


@dataclass(frozen=True)
class FEOptions:
    """Choices of the FE model that the paper does not fix.

    * ``n_span``, ``n_overhang``: beam elements between A and B and from B to the limb's end (the answer
      does not depend on them: Euler-Bernoulli elements with work-equivalent loads are nodally exact).
    * ``rigid_factor``: a direction the paper takes as rigid (R joint x5 linear and z5 angular, tube
      torsion) is a penalty spring of compliance (smallest component compliance) / ``rigid_factor``.
      None of these directions reaches P at first order (x5 at A, like x4 at B, is taken up by the limb's
      rotation about s5; torsion turns the limb about its own axis through B), so the factor only sets
      the conditioning: the round-off grows in proportion to it (about rigid_factor * 4e-14 in a
      sweep from 1e3 to 1e8), hence 1e3.
    * ``lbody_coupling``: model Table 2's c_y4z4,L_body by a coupled spring at B (see the module doc).
    * ``p_joint_x4``: the P joint's compliance along x4 at B: ``"lateral"`` (default: c_y4y4,P, immaterial to
      the statics under the external wrench) or ``"rigid"`` (a penalty, as the Pinocchio routes have it). It
      is not immaterial to the modes: it carries the limb's swing about the R joint's axis s5.
    * ``lbody_axial``: the limb body's axial compliance c_z4z4,L_body ``"beam"`` (default: EA of the beam, spread
      over A-B) or ``"at_b"`` (a spring at B in series with the P joint's, the beam axially rigid: the
      Pinocchio component route's layout). The same statics under the external wrench (to the penalty
      beam's compliance in series, 2e-5 of C at the default ``rigid_factor``); the modes differ,
      since spreading the compliance lets part of the limb's mass move less. :func:`named_differences`
      assumes ``"beam"``.
    * ``lbody_bending``: the limb body's bending compliance c_y4y4,L_body ``"beam"`` (default: EI of the beam)
      or ``"at_b"`` (a spring along y4 at B in series with the P joint's, the beam rigid: the lumped route's
      rigid limb). The same statics under the external wrench (to the penalty beam, 4e-6 of C);
      :func:`named_differences` assumes ``"beam"``.
    """

    n_span: int = 4
    n_overhang: int = 2
    rigid_factor: float = 1e3
    lbody_coupling: bool = True
    p_joint_x4: str = "lateral"
    lbody_axial: str = "beam"
    lbody_bending: str = "beam"

    def __post_init__(self) -> None:
        if self.n_span < 1 or self.n_overhang < 1:
            raise InputError("FE options: n_span and n_overhang must be >= 1")
        if not self.rigid_factor > 1.0:
            raise InputError("FE options: rigid_factor must be > 1")
        if self.p_joint_x4 not in ("lateral", "rigid"):
            raise InputError(f"FE options: p_joint_x4 is 'lateral' or 'rigid', not {self.p_joint_x4!r}")
        if self.lbody_axial not in ("beam", "at_b"):
            raise InputError(f"FE options: lbody_axial is 'beam' or 'at_b', not {self.lbody_axial!r}")
        if self.lbody_bending not in ("beam", "at_b"):
            raise InputError(f"FE options: lbody_bending is 'beam' or 'at_b', not {self.lbody_bending!r}")


@dataclass(frozen=True)
class LimbNodes:
    """Node indices of one limb in the 3-SPR frame."""

    base: int  # B on the base (fixed)
    chain: tuple[int, ...]  # translational nodes of the spring chain at B (rotations held)
    beam: tuple[int, ...]  # beam nodes from A (x = 0) to the far end (x = 2 l_L)
    x: np.ndarray  # distances of the beam nodes from A along -s4 (m)
    B: int  # beam node at B
    A: int  # beam node at A (limb side of the R joint)
    A_platform: int  # platform side of the R joint
    beams: tuple[int, ...]  # beam element indices


@dataclass(frozen=True)
class SPRModel:
    """The 3-SPR FE frame at one pose, with the section data used (for the named-difference checks)."""

    frame: Frame
    kin: Kinematics
    P: int
    G0: int
    limbs: tuple[LimbNodes, ...]
    c_beam_yy: np.ndarray  # (3,) the beam's own tip compliance along y4 at B (m/N): q^3 / (3 EI)
    c_beam_zz: np.ndarray  # (3,) its axial compliance q / EA (m/N)
    c_rigid_lin: float
    c_rigid_ang: float


def _stiff(F: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Stiffness in {R} of a 3x3 compliance C given in the frame with axes F (columns): (F C F^T)^-1."""
    Cg = F @ C @ F.T
    return np.linalg.inv(0.5 * (Cg + Cg.T))


def build_model(params: Params, pose: ArrayLike, options: FEOptions = FEOptions()) -> SPRModel:
    """The FE frame of the 3-SPR at one pose r = (x, y, z) of P (m). See the module docstring."""
    kin = inverse_kinematics(params, np.asarray(pose, float).reshape(1, 3))
    if params.readings.self_weight == "none":
        raise InputError("the FE model always carries the limbs' own weight on the beams: readings.self_weight "
                         "'none' has no FE counterpart (use 'uniform' or 'point')")
    c, m = params.compliance, params.mass
    q = kin.q[0]
    if np.any(q <= c.L0):
        raise InputError(f"a limb ({q.min():.4f} m) is shorter than L0 = {c.L0} m (Eq. 32)")
    L = 2.0 * m.l_L
    if np.any(q >= L):
        raise InputError(f"a limb ({q.max():.4f} m) is longer than the limb body 2 l_L = {L} m")
    cyy_lb, cyz_lb = lbody_compliance(params, kin.q)
    cyy_lb, cyz_lb = cyy_lb[0], cyz_lb[0]
    split = lbody_split(params, kin.q)[0][0]  # (3, 2, 2) [[a, c], [c, b]] per limb
    czz_p = p_joint_axial(params, kin.q)[0]
    lin_values = [c.c_y5y5_rjoint, c.c_z5z5_rjoint, c.c_y4y4_pjoint, c.c_z4z4_lbody, *cyy_lb, *czz_p,
                  *np.linalg.eigvalsh(np.asarray(c.s_joint)).ravel()]
    pos = [v for v in lin_values if v > 0]
    if not pos:
        raise InputError("all the component compliances are zero: nothing for the FE model to deform")
    c_rigid_lin = min(pos) / options.rigid_factor
    c_rigid_ang = (c.c_x5a5_rjoint if c.c_x5a5_rjoint > 0 else min(pos)) / options.rigid_factor

    def lin_c(v: float) -> float:
        return v if v > 0 else c_rigid_lin

    nodes: list[np.ndarray] = []
    fixed: dict[int, tuple[int, int, int, int, int, int]] = {}
    springs: list[Spring] = []
    beams: list[Beam] = []
    rigid: list[tuple[int, int]] = []
    labels: dict[str, int] = {}

    def add(xyz: np.ndarray, label: str | None = None) -> int:
        nodes.append(np.asarray(xyz, float))
        if label:
            labels[label] = len(nodes) - 1
        return len(nodes) - 1

    r = kin.r[0]
    P = add(r, "P")
    rP0 = np.array([0.0, -params.geometry.d, params.geometry.e])
    G0 = add(r + kin.R[0] @ (np.asarray(m.r_G0) - rP0), "G0")
    rigid.append((P, G0))
    frames = s_joint_frames(params, kin)[0]  # (limb, j, 3, 3)
    CS = np.asarray(c.s_joint)
    limbs = []
    c_beam_yy, c_beam_zz = np.zeros(3), np.zeros(3)
    held = (0, 0, 0, 1, 1, 1)  # a translational chain node: its rotations are dummies
    for i in range(3):
        B, A = kin.b[i], kin.A[0, i]
        s4, s5, n = kin.s4[0, i], kin.s5[0, i], kin.n[0, i]
        F4 = np.stack([n, s5, s4], axis=-1)
        base = add(B, f"B{i + 1}_base")
        fixed[base] = (1, 1, 1, 1, 1, 1)
        chain = []
        prev = base
        # S joint: three revolute joints' linear compliances in series, each in its own body frame
        for j in range(3):
            nxt = add(B, f"B{i + 1}_S{j + 1}")
            fixed[nxt] = held
            springs.append(Spring(prev, nxt, lin=_stiff(frames[i, j], CS[j]), name=f"S joint {i + 1}.{j + 1}"))
            chain.append(nxt)
            prev = nxt
        # P joint (Eq. 32 axially, c_y4y4,P laterally; x4 immaterial)
        a = b = 0.0
        use_coupling = options.lbody_coupling and cyz_lb[i] != 0.0
        if use_coupling:  # the split shared with the component route
            a, b = float(split[i, 0, 0]), float(split[i, 1, 1])
        c_x4 = lin_c(c.c_y4y4_pjoint) if options.p_joint_x4 == "lateral" else c_rigid_lin
        at_b = options.lbody_axial == "at_b"
        bend_b = options.lbody_bending == "at_b"
        Cp = np.diag([c_x4, lin_c(c.c_y4y4_pjoint + (cyy_lb[i] - a if bend_b else 0.0)),
                      lin_c(czz_p[i] + (c.c_z4z4_lbody - b if at_b else 0.0))])
        # beam nodes
        xs = np.unique(np.concatenate([np.linspace(0.0, q[i], options.n_span + 1), np.linspace(q[i], L, options.n_overhang + 1)]))
        xs = xs[np.concatenate([[True], np.diff(xs) > 1e-9])]
        beam_nodes = [add(A - x * s4, f"L{i + 1}_{k}") for k, x in enumerate(xs)]
        kB = int(np.argmin(np.abs(xs - q[i])))
        nB = beam_nodes[kB]
        labels[f"B{i + 1}"] = nB
        labels[f"A{i + 1}"] = beam_nodes[0]
        if use_coupling:
            nP = add(B, f"B{i + 1}_P")
            fixed[nP] = held
            springs.append(Spring(prev, nP, lin=_stiff(F4, Cp), name=f"P joint {i + 1}"))
            chain.append(nP)
            Cc = np.array([[c_x4, 0.0, 0.0], [0.0, a, cyz_lb[i]], [0.0, cyz_lb[i], b]])
            springs.append(Spring(nP, nB, lin=_stiff(F4, Cc), name=f"limb body coupling {i + 1}"))
        else:
            springs.append(Spring(prev, nB, lin=_stiff(F4, Cp), name=f"P joint {i + 1}"))
        c_beam_yy[i] = c_rigid_lin if bend_b else cyy_lb[i] - a
        c_beam_zz[i] = c_rigid_lin if at_b else c.c_z4z4_lbody - b
        if c_beam_yy[i] <= 0 or c_beam_zz[i] <= 0:
            c_beam_yy[i] = max(c_beam_yy[i], c_rigid_lin)
            c_beam_zz[i] = max(c_beam_zz[i], c_rigid_lin)
        EI = q[i] ** 3 / (3.0 * c_beam_yy[i])
        EA = q[i] / c_beam_zz[i]
        GJ = q[i] / c_rigid_ang
        beam_idx = []
        for k in range(len(beam_nodes) - 1):
            beams.append(Beam(beam_nodes[k], beam_nodes[k + 1], EA=EA, EI=EI, GJ=GJ, vecxz=n, name=f"limb {i + 1}.{k + 1}"))
            beam_idx.append(len(beams) - 1)
        # R joint at A, in {R5} = [n, s5, s4]
        AP = add(A, f"A{i + 1}_platform")
        rigid.append((P, AP))
        k_lin = np.diag([1.0 / c_rigid_lin, 1.0 / lin_c(c.c_y5y5_rjoint), 1.0 / lin_c(c.c_z5z5_rjoint)])
        k_ang = np.diag([1.0 / (c.c_x5a5_rjoint if c.c_x5a5_rjoint > 0 else c_rigid_ang), 0.0, 1.0 / c_rigid_ang])
        springs.append(Spring(beam_nodes[0], AP, lin=F4 @ k_lin @ F4.T, ang=F4 @ k_ang @ F4.T, name=f"R joint {i + 1}"))
        limbs.append(LimbNodes(base=base, chain=tuple(chain), beam=tuple(beam_nodes), x=xs, B=nB, A=beam_nodes[0],
                               A_platform=AP, beams=tuple(beam_idx)))
    frame = Frame(nodes=np.array(nodes), fixed=fixed, springs=tuple(springs), beams=tuple(beams), rigid=tuple(rigid), labels=labels)
    return SPRModel(frame=frame, kin=kin, P=P, G0=G0, limbs=tuple(limbs), c_beam_yy=c_beam_yy, c_beam_zz=c_beam_zz,
                    c_rigid_lin=c_rigid_lin, c_rigid_ang=c_rigid_ang)


def load_cases(params: Params, model: SPRModel, wrench: ArrayLike | None = None) -> dict[str, LoadCase]:
    """The three load cases: ``external`` (the wrench at P), ``gravity_platform`` (-m_P g y at G0) and
    ``gravity_limbs`` (each limb's weight, uniform over [0, 2 l_L] from A with its offset couple, or, for
    ``readings.self_weight = "point"``, a point load at x = l_L inside its element (exact fixed-end forces)
    with the couple t n x W at the nearest node: the couple has no component about n, so where it sits
    changes only the bending about s5 and the torsion, neither of which reaches P)."""
    m = params.mass
    wE = as_wrench(wrench, 1)[0]
    cases = {
        "external": LoadCase(nodal=((model.P, wE),)),
        "gravity_platform": LoadCase(nodal=((model.G0, np.concatenate([-m.m_P * m.g * Y_HAT, np.zeros(3)])),)),
    }
    nodal: list[tuple[int, np.ndarray]] = []
    uniform: list[tuple[int, np.ndarray]] = []
    point: list[tuple[int, float, np.ndarray]] = []
    W = -m.m_L * m.g * Y_HAT
    kin = model.kin
    for i, limb in enumerate(model.limbs):
        if params.readings.self_weight == "point":
            k = min(int(np.searchsorted(limb.x, m.l_L, side="right")) - 1, len(limb.beams) - 1)
            frac = (m.l_L - limb.x[k]) / (limb.x[k + 1] - limb.x[k])
            point.append((limb.beams[k], float(frac), W))
            kn = int(np.argmin(np.abs(limb.x - m.l_L)))
            nodal.append((limb.beam[kn], np.concatenate([np.zeros(3), np.cross(m.t * kin.n[0, i], W)])))
            continue
        L = limb.x[-1]
        w = W / L
        couple = np.cross(m.t * kin.n[0, i], w)  # distributed couple of the offset t n (N m / m)
        nodes = model.frame.nodes
        for bidx in limb.beams:
            beam = model.frame.beams[bidx]
            uniform.append((bidx, w))
            e = nodes[beam.j] - nodes[beam.i]
            le = np.linalg.norm(e)
            e = e / le
            mt = (couple @ e) * e  # torsion part: half at each end
            mb = couple - mt  # bending part: the force pair (mb x e) at j, -(mb x e) at i
            f = np.cross(mb, e)
            nodal.append((beam.i, np.concatenate([-f, 0.5 * le * mt])))
            nodal.append((beam.j, np.concatenate([f, 0.5 * le * mt])))
    cases["gravity_limbs"] = LoadCase(nodal=tuple(nodal), beam_uniform=tuple(uniform), beam_point=tuple(point))
    return cases


@dataclass(frozen=True)
class FEDeflection:
    """FE result at one pose: twists of P (6,) [dx, dy, dz, dthx, dthy, dthz] per part, in {R}; the forces
    of each limb on the base at B_i (3, 3) in {R} per part; and the model."""

    model: SPRModel
    parts: dict[str, np.ndarray]
    base_forces: dict[str, np.ndarray]

    @property
    def gravity(self) -> np.ndarray:
        """$t,G = $t,GP + $t,GL (Eq. 22)."""
        return self.parts["gravity_platform"] + self.parts["gravity_limbs"]

    @property
    def gravity_limbs(self) -> np.ndarray:
        return self.parts["gravity_limbs"]

    @property
    def total(self) -> np.ndarray:
        return self.parts["external"] + self.gravity

    def base_forces_r4(self, part: str) -> np.ndarray:
        """(3, 3) forces of the limbs on the base in their frames {R4,i}: [f_x4, f_y4, f_z4] per limb."""
        kin = self.model.kin
        return np.einsum("kab,ka->kb", kin.frame4[0], self.base_forces[part])


def fe_deflect(params: Params, pose: ArrayLike, wrench: ArrayLike | None = None, options: FEOptions = FEOptions()) -> FEDeflection:
    """FE deflection of P at one pose under the external wrench (at P, in {R}) and under gravity."""
    model = build_model(params, pose, options)
    sols = solve_frame(model.frame, load_cases(params, model, wrench))
    parts = {k: sols[k].disp[model.P].copy() for k in FE_PARTS}
    forces = {k: -np.array([sols[k].reaction[limb.base, :3] for limb in model.limbs]) for k in FE_PARTS}
    return FEDeflection(model=model, parts=parts, base_forces=forces)


def fe_compliance(params: Params, pose: ArrayLike, options: FEOptions = FEOptions()) -> np.ndarray:
    """(6, 6) Cartesian compliance at P in {R} of the FE model: column k is the twist under a unit wrench e_k."""
    model = build_model(params, pose, options)
    cases = {str(k): LoadCase(nodal=((model.P, np.eye(6)[k]),)) for k in range(6)}
    sols = solve_frame(model.frame, cases)
    return np.stack([sols[str(k)].disp[model.P] for k in range(6)], axis=-1)



# ------------------------------------------------------------------------ what the closed form leaves out

#: The modelling differences between the FE frame and Eqs. (20)-(34) under the limbs' weight, by name.
DIFFERENCES: dict[str, str] = {
    "s_joint_x4_row": "the S joint's x4 row: C_S[y4/z4, x4] f_x4 (Eq. 25 drops it; f_x4 of Eq. (11) is non-zero "
    "under the limbs' weight)",
    "axial_self_weight": "rho''_ta, the axial sag of B under the limb's own weight (R joint z5 and the tube's axial "
    "compliance; neglected in Section 3.5)",
    "beam_split": "the FE beam's own bending compliance is c_y4y4,L_body - a (the rest, with Table 2's coupling, is a "
    "spring at B that the self-weight does not load): the sag of Eq. (34) with that compliance",
}


def named_differences(params: Params, fe: FEDeflection, closed: Deflection) -> dict[str, np.ndarray]:
    """The twist (6,) that each item of :data:`DIFFERENCES` adds to the closed form's $t,GL, in {R}.

    All three enter as joint-space displacements at B, J $t = delta rho (Eq. 15), so each is
    J^-1 delta rho. With the compatibility sign of ``readings.rho2_sign`` on the self-weight sags:

    * S joint x4 row: delta rho_ta = C_S,zx f_x4, delta rho_tc = C_S,yx f_x4 (C_S in {R4}, Eqs. 29-31 with
      the x4 row kept; f_x4 the force on the base, Eq. 11);
    * rho''_ta = sign W_a (c_z5z5,R + c_beam,zz (L - q/2) / L) for the uniform load over [0, L = 2 l_L]
      (axial force w_a (L - x) integrated over [0, q]); W_a (c_z5z5,R + c_beam,zz min(l_L, q) / q) for the
      point load; W_a = -m_L g s4.y;
    * beam split: sign (sag(c_beam,yy) - sag(c_y4y4,L_body)) along y4 (:func:`spr3pin.paper.limb_self_weight_sag`).

    The FE twist equals ``closed.gravity_limbs + sum(named_differences(...))`` to round-off (tested).
    """
    kin, model = closed.kin, fe.model
    m, c = params.mass, params.compliance
    sign = -1.0 if params.readings.rho2_sign == "minus" else 1.0
    q = kin.q[0]
    Ji = closed.Jinv[0]
    CS = s_joint_compliance_r4(params, kin)[0]
    fx = normal_reaction(params, kin)[0]
    d_s = np.concatenate([CS[:, 2, 0] * fx, CS[:, 1, 0] * fx])
    Wa = -m.m_L * m.g * kin.s4[0, :, 1]
    L = 2.0 * m.l_L
    if params.readings.self_weight == "point":
        share = np.minimum(m.l_L, q) / q
    else:
        share = (L - q / 2.0) / L
    d_a = np.concatenate([sign * Wa * (c.c_z5z5_rjoint + model.c_beam_zz * share), np.zeros(3)])
    load = -m.m_L * m.g * kin.s5[0, :, 1]
    cyy, _ = lbody_compliance(params, kin.q)
    d_b = np.concatenate([np.zeros(3), sign * (limb_self_weight_sag(params, q, load, model.c_beam_yy) - limb_self_weight_sag(params, q, load, cyy[0]))])
    return {"s_joint_x4_row": Ji @ d_s, "axial_self_weight": Ji @ d_a, "beam_split": Ji @ d_b}


#: Parts compared with the closed form: FE part -> how to read it from a :class:`~spr3pin.paper.Deflection`.
COMPARED_PARTS: tuple[str, ...] = ("external", "gravity_platform", "gravity_limbs", "gravity", "total")


def _closed_part(d: Deflection, part: str) -> np.ndarray:
    return {"external": d.parts["external"][0], "gravity_platform": d.parts["gravity_platform"][0],
            "gravity_limbs": d.gravity_limbs[0], "gravity": d.gravity[0], "total": d.total[0]}[part]


def _fe_part(f: FEDeflection, part: str) -> np.ndarray:
    return {"external": f.parts["external"], "gravity_platform": f.parts["gravity_platform"],
            "gravity_limbs": f.gravity_limbs, "gravity": f.gravity, "total": f.total}[part]


def compare(params: Params, pose: ArrayLike, wrench: ArrayLike | None = None, options: FEOptions = FEOptions()) -> dict[str, Any]:
    """FE against the closed form (``spr3pin.paper.deflect``) at one pose: the twists of both routes per part
    (6,), their difference, the named modelling differences under the limbs' weight (:func:`named_differences`)
    and what is left after them (round-off). SI units, {R}, at P."""
    from ..paper.closedform import deflect

    f = fe_deflect(params, pose, wrench, options)
    d = deflect(params, f.model.kin.r[0], wrench, kin=f.model.kin)
    named = named_differences(params, f, d)
    fe_t = {k: _fe_part(f, k) for k in COMPARED_PARTS}
    cf_t = {k: _closed_part(d, k) for k in COMPARED_PARTS}
    explained = sum(named.values())
    residual = {k: fe_t[k] - cf_t[k] - (explained if k in ("gravity_limbs", "gravity", "total") else 0.0) for k in COMPARED_PARTS}
    return {
        "pose": f.model.kin.r[0],
        "limb_lengths": f.model.kin.q[0],
        "in_workspace": bool(f.model.kin.in_workspace[0]),
        "wrench": as_wrench(wrench, 1)[0],
        "fe": fe_t,
        "closed_form": cf_t,
        "difference": {k: fe_t[k] - cf_t[k] for k in COMPARED_PARTS},
        "named_differences": named,
        "residual_after_named": residual,
        "base_forces_r4": {k: f.base_forces_r4(k) for k in FE_PARTS},
        "options": options.__dict__,
        "nodes": len(f.model.frame.nodes),
    }


#: Load cases on which the completed model (spr3pin.completed) is held against the FE frame.
COMPLETED_PARTS_CHECKED: tuple[str, ...] = ("external", "gravity_platform", "gravity_limbs", "total")
#: Bound of that comparison, max |completed - FE| / max |FE| per load case (measured ~2e-10: round-off).
COMPLETED_TOL = 1e-6


def compare_completed(params: Params, poses: ArrayLike, wrench: ArrayLike | None = None, options: FEOptions = FEOptions(),
                      progress: bool = False) -> dict[str, float]:
    """part -> the largest relative difference, max |a - b| / max |b| at each pose, between the completed
    closed form (:func:`spr3pin.completed.deflect`, batched) and the FE frame (one solve per pose) over
    ``poses`` (N, 3), for the load cases of :data:`COMPLETED_PARTS_CHECKED`."""
    from ..paper.completed import deflect as completed_deflect

    pts = np.asarray(poses, float).reshape(-1, 3)
    w = as_wrench(wrench, len(pts))
    d = completed_deflect(params, pts, w)
    ours = {"external": d.parts["external"], "gravity_platform": d.parts["gravity_platform"],
            "gravity_limbs": d.gravity_limbs, "total": d.total}
    worst = dict.fromkeys(COMPLETED_PARTS_CHECKED, 0.0)
    for i in progress_bar(range(len(pts)), desc="FE frame", unit="pose", enabled=progress):
        f = fe_deflect(params, pts[i], w[i], options)
        for k in COMPLETED_PARTS_CHECKED:
            ref = _fe_part(f, k)
            den = float(np.abs(ref).max())
            num = float(np.abs(ours[k][i] - ref).max())
            worst[k] = max(worst[k], num / den if den > 0 else (np.inf if num > 0 else 0.0))
    return worst
