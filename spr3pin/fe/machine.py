"""The OpenSees frame of any machine from files (``spr3pin fe --robot DIR``), held against the generic statics.

Generic: it reads a :class:`~spr3pin.closedloop.description.Machine` (URDF + closures + springs file) at an
assembled configuration q and knows no machine. The frame (``spr3pin.fe.opensees.Frame``, solved by
``solve_frame``: OpenSees, linear, one step):

* **Bodies** (Pinocchio's joints' bodies, fixed links merged): rigid. Each body has one master node at its
  joint's origin; every point on it (the joint nodes of its child joints, its centre of mass, closure
  frames, the tool frame) is a slave of that master by an exact ``rigidLink beam`` (a slave is never a
  master, as OpenSees' ``Transformation`` handler wants). The base (universe) is fixed.
* **Joints** (1-DOF revolute or prismatic, any axis): a zero-length spring between a node on the parent
  and the child's master at the joint's origin, in world axes: along (prismatic) or about (revolute) the
  joint axis the joint's spring (its block's stiffness, or nothing: a free joint), the five other
  directions rigid. A spring block whose matrix is diagonal gives each joint its own term. A **coupled**
  block (off-diagonal terms) is one zero-length element over its joints' chain: its joints must follow
  one another in the tree (each the parent of the next) with massless bodies between them that carry
  nothing else, and be all prismatic (the relative motion of the chain's ends is then the translation
  A dq, A the joints' world axes) or all revolute about one point (the rotation A dq); its stiffness in
  world axes is K3 = (A C A^T)^+ (compliance C; a zero compliance direction and the directions not in A
  rigid) or A^+T K A^+ (stiffness K; the directions not in A rigid). OpenSees has no coupled
  translation-rotation zero-length element in openseespy 3.7 (no ``LinearElasticSpring``), so a block
  that couples translations with rotations, or spans bodies with mass, is refused in one line.
* **Rigid directions** (a joint's five constrained directions, a zero compliance, the closures) are
  penalty springs: k_t = ``rigid_factor`` x the stiffest spring (translational; a rotational one divided
  by L^2, L the machine's size: the largest distance of a joint from their centroid), k_r = k_t L^2. The
  penalty adds a compliance of about 1 / rigid_factor of the springs' to each such direction (the gap
  to the generic statics falls as 1 / rigid_factor: 5.8e-3 at 1e3 on the Stewart platform) and round-off
  grows with it (about rigid_factor x 2e-13 on the 5-axis hybrid machine, whose springs span four decades). So the frame is
  solved at k, k / 10 and k / 100 and the penalty's error removed to second order in 1 / k (Richardson,
  :func:`fe_deflect`): what is left is round-off and the third order. The sweep of
  ``scripts/fe_machines.py`` (docs/fe.md) shows a second order on a coupled revolute block, none on the
  shipped machines; hence k = 1e4 with three levels: gaps of 2e-11 to 8.4e-9.
* **Closures** (6D frame pairs): a rigid zero-length element between the two frames' nodes.
* **Loads**: the wrench w = [F; M about the tool frame's origin] (world axes) at the tool node; gravity
  (the closures file's vector, ``model.gravity``) as m g at each body's centre of mass (the URDF's
  masses); a spring's gravity rest r (``SpringBlock.gravity_rest``, the rest deflection gravity causes)
  as the pair of nodal loads +-K3 A r on its element's nodes (an initial strain).
* **Beams** of the springs file (``[[beam]]``: in the URDF a chain of segment joints at the segment
  midpoints, each a spring EI/l, EA/l, GJ/l) are what the FE adds: the chain becomes Euler-Bernoulli
  ``elasticBeamColumn`` elements from its clamp S = M_1 - (l/2) x through the midpoints M_1..M_N to its end
  E = M_N + (l/2) x (x the beam's axis at q, which must be straight), bending EI about the bending joints'
  axis (the elements' local z), EI2 about the third axis, EA and GJ from the file, a property the file
  does not give rigid (the penalty x l). The URDF's rigid pieces hang on the beam: a body that starts at
  M_s (a segment's joints) on the node M_s, the body after the last segment on E. So under a tip load the
  FE gives the beam's P L^3 / (3 EI), the generic statics the midpoint springs' (1 - 1 / (4 N^2)) of it:
  that is the gap on a machine with beams. Where the files hold no beam, the frame holds exactly the
  generic statics' model and the gap is the two engines' round-off: an independent check (docs/fe.md).

The twist at the tool is the tool node's displacement [u; rotation vector] (world axes), the generic
statics' J_f dq in LOCAL_WORLD_ALIGNED: so the FE compliance and gravity twist are comparable entry by
entry with :func:`spr3pin.closedloop.machine_path.deflect_path` (:func:`compare`). Shared are the files,
the assembled q and the spring blocks evaluated at q (``closedloop.machine.springs_at``); the equilibrium is
not: the FE's is OpenSees' assembly of element stiffnesses over nodes, the generic statics' the null-space
solve in joint coordinates with the closures' Jacobians and Pinocchio's generalised gravity.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..closedloop.description import Machine
from ..closedloop.machine import springs_at
from ..closedloop.machine_path import deflect_path
from ..closedloop.statics import Springs
from ..errors import InputError
from .opensees import Beam, Frame, LoadCase, Spring, solve_frame

__all__ = ["LEVELS", "RIGID_FACTOR", "MachineFE", "MachineFrame", "build", "compare", "fe_deflect", "gaps", "richardson"]

#: The penalty of a rigid direction over the stiffest spring (module docstring; swept in scripts/fe_machines.py).
RIGID_FACTOR = 1e4
#: The penalties solved for the extrapolation (:func:`fe_deflect`): k, k / 10, k / 100.
LEVELS = 3
#: Relative tolerance: a block's off-diagonal entries below it are zero; joint origins within it x L coincide.
RTOL = 1e-12


@dataclass(frozen=True)
class MachineFrame:
    """The FE frame of a machine at q: the frame, its tool node, the nodal gravity loads and what it holds."""

    frame: Frame
    tool: int
    gravity: LoadCase
    k_rigid: tuple[float, float]  # (N/m, N m/rad)
    length: float  # L (m)
    elements: dict[str, int]  # what the frame holds: bodies, joints, coupled blocks, closures, masses


@dataclass(frozen=True)
class MachineFE:
    """The FE's compliance at the tool (6, 6), its twists (external, gravity, total) and the frame's size."""

    compliance: np.ndarray
    parts: dict[str, np.ndarray]
    nodes: int
    elements: dict[str, int]
    rigid_factor: float
    levels: int
    length: float  # L (m), the machine's size: the unit of rotations in :func:`gaps`


def _axes(model: pin.Model, data: pin.Data, q: np.ndarray) -> dict[int, tuple[str, np.ndarray]]:
    """joint id -> ('P' or 'R', its unit axis in world axes) at q: the joint's own column of its Jacobian
    (LOCAL_WORLD_ALIGNED, at its origin: [a; 0] prismatic, [0; a] revolute); InputError for another joint."""
    pin.computeJointJacobians(model, data, q)
    out = {}
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nv != 1:
            raise InputError(f"FE frame: joint {model.names[j]!r} ({jm.shortname()}) is not a 1-DOF revolute or "
                             "prismatic joint; the FE frame models those only (a spherical joint is three revolute joints)")
        s = np.array(pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)).reshape(6, model.nv)[:, jm.idx_v]
        v, w = np.linalg.norm(s[:3]), np.linalg.norm(s[3:])
        if w > 1e-9 and v <= 1e-9 * w:
            out[j] = ("R", s[3:] / w)
        elif v > 1e-9 and w <= 1e-9 * v:
            out[j] = ("P", s[:3] / v)
        else:
            raise InputError(f"FE frame: joint {model.names[j]!r} ({jm.shortname()}) is neither revolute nor prismatic")
    return out


@dataclass(frozen=True)
class _Joints:
    """One zero-length element: joints of one block (or one free joint) from body ``parent`` to ``child``."""

    name: str
    kind: str  # "P" or "R"
    parent: int  # joint id of the parent body
    child: int  # joint id of the child body
    at: np.ndarray  # (3,) the element's point (world)
    A: np.ndarray  # (3, k) the joints' world axes
    matrix: np.ndarray | None  # (k, k) or None: free
    mkind: str  # "compliance" or "stiffness"
    rest: np.ndarray | None  # (k,) gravity rest


def _complement(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(orthonormal basis of span A (3, r), of its complement (3, 3 - r))."""
    U, s, _ = np.linalg.svd(A, full_matrices=True)
    r = int((s > 1e-9 * max(s.max(initial=0.0), 1e-300)).sum())
    return U[:, :r], U[:, r:]


def _flexible(e: _Joints) -> tuple[np.ndarray, np.ndarray]:
    """(K3 (3, 3): the element's stiffness in world axes, the basis (3, r) of its rigid directions)."""
    span, comp = _complement(e.A)
    if e.matrix is None:
        return np.zeros((3, 3)), comp
    if e.mkind == "compliance":
        c, U = np.linalg.eigh(e.A @ e.matrix @ e.A.T)
        pos = c > RTOL * max(c.max(), 0.0) if c.max() > 0 else np.zeros(3, bool)
        return (U[:, pos] / c[pos]) @ U[:, pos].T, U[:, ~pos]
    if span.shape[1] != e.A.shape[1]:
        raise InputError(f"FE frame: spring {e.name!r}: its joints' axes are not independent")
    Ap = np.linalg.pinv(e.A)
    return Ap.T @ e.matrix @ Ap, comp


def _chain(m: Machine, name: str, jids: Sequence[int], axes: dict, data: pin.Data, busy: set[int], length: float) -> tuple[str, int, int, np.ndarray]:
    """(kind, parent body, child body, point) of a coupled block's chain; InputError if the frame cannot hold it."""
    model = m.model
    js = sorted(jids)
    kinds = {axes[j][0] for j in js}
    why = ""
    if any(model.parents[b] != a for a, b in itertools.pairwise(js)):
        why = "its joints do not follow one another in the tree"
    elif any(model.inertias[a].mass > 0 or a in busy or sum(1 for c in range(1, model.njoints) if model.parents[c] == a) != 1
             for a in js[:-1]):
        why = "a body between its joints has a mass or carries something else"
    elif len(kinds) != 1:
        why = "it couples prismatic and revolute joints (translations with rotations)"
    elif kinds == {"R"} and any(np.linalg.norm(data.oMi[j].translation - data.oMi[js[0]].translation) > 1e-9 * length for j in js):
        why = "its revolute joints do not share one point"
    if why:
        raise InputError(f"FE frame: spring {name!r} is coupled and {why}: the FE's zero-length elements cannot "
                         "hold it (openseespy has no coupled 6x6 spring)")
    return kinds.pop(), int(model.parents[js[0]]), js[-1], np.array(data.oMi[js[0]].translation)


@dataclass(frozen=True)
class _BeamLayout:
    """A ``[[beam]]`` of the springs file laid out at q: its nodes' points S, M_1..M_N, E (the clamp, the
    segment midpoints where its joints are, the free end), its axes and section, and which body hangs where."""

    name: str
    joints: frozenset[int]
    parent: int  # the body its first joint hangs on (the clamp)
    points: np.ndarray  # (N + 2, 3): S, M_1..M_N, E
    bend: np.ndarray  # (3,) the bending joints' axis: the elements' local z
    EI: float
    EI2: float | None  # None: rigid
    EA: float | None
    GJ: float | None
    body_at: dict[int, int]  # body (joint id) -> index into points of its master node (1..N + 1)
    segment: float  # l = length / N (m)


def _beams(m: Machine, data: pin.Data, axes: dict, length: float, stiffness: dict[str, float]) -> list[_BeamLayout]:
    """The beams of the springs file at q (InputError where the URDF's segment chain is not a straight beam
    of the file's length). ``stiffness``: block name -> its (1 x 1) stiffness at q (EI / l, ...)."""
    src = m.source
    if src is None or not src.beams:
        return []
    model = m.model
    out = []
    for bm in src.beams:
        segs = [tuple(int(model.getJointId(p.joints[s])) for p in bm.properties) for s in range(len(bm.properties[0].joints))]
        n, seg = len(segs), bm.segment

        def bad(what: str, name: str = bm.name) -> InputError:
            return InputError(f"FE frame: beam {name!r}: {what}")

        ids = sorted(j for g in segs for j in g)
        if any(model.parents[b] != a for a, b in itertools.pairwise(ids)) or any(max(a) > min(b) for a, b in itertools.pairwise(segs)):
            raise bad("its segment joints do not follow one another in the tree, segment by segment")
        mids = np.array([data.oMi[g[0]].translation for g in segs])
        if any(np.linalg.norm(data.oMi[j].translation - mids[s]) > 1e-9 * length for s, g in enumerate(segs) for j in g):
            raise bad("the joints of a segment are not at one point (its midpoint)")
        by_key = {p.key: [segs[s][k] for s in range(n)] for k, p in enumerate(bm.properties)}
        if n > 1:
            x = mids[-1] - mids[0]
            x = x / np.linalg.norm(x)
            off = (mids - mids[0]) - np.outer((mids - mids[0]) @ x, x)
            if np.abs(off).max() > 1e-6 * seg or np.abs(np.diff(mids @ x) - seg).max() > 1e-6 * seg:
                raise bad(f"its segment midpoints are not on a straight line {seg:g} m apart (length / segments) at this "
                          "pose (list its joints in name_virtual to hold them)")
        elif "EA" in by_key or "GJ" in by_key:
            x = axes[(by_key["EA"] if "EA" in by_key else by_key["GJ"])[0]][1]
        else:
            raise bad("a beam of one segment needs its axial or torsion joint to give its direction")
        want = {"EI": ("R", None), "EI2": ("R", None), "EA": ("P", x), "GJ": ("R", x)}
        bend = axes[by_key["EI"][0]][1]
        for key, js in by_key.items():
            kind, along = want[key]
            for j in js:
                a = axes[j]
                if a[0] != kind or (along is not None and abs(abs(a[1] @ along) - 1.0) > 1e-9) or (
                        key in ("EI", "EI2") and abs(a[1] @ x) > 1e-9) or (key == "EI2" and abs(a[1] @ bend) > 1e-9):
                    raise bad(f"joint {model.names[j]!r} ({key}) is not a {'prismatic joint along' if kind == 'P' else 'revolute joint'} "
                              f"{'the beam axis' if along is not None else 'normal to the beam' + (' and to bending' if key == 'EI2' else '')}")
        value = {p.key: stiffness[f"{bm.name}/{p.joints[0]}"] * seg for p in bm.properties}
        points = np.vstack([mids[0] - 0.5 * seg * x, mids, mids[-1] + 0.5 * seg * x])
        body_at = {j: s + 1 for s, g in enumerate(segs) for j in g}
        body_at[ids[-1]] = n + 1
        out.append(_BeamLayout(bm.name, frozenset(ids), int(model.parents[ids[0]]), points, bend, value["EI"],
                               value.get("EI2"), value.get("EA"), value.get("GJ"), body_at, seg))
    return out


def _elements(m: Machine, springs: Springs, data: pin.Data, axes: dict, length: float, skip: set[int]) -> tuple[list[_Joints], set[int]]:
    """The joint elements at q (but the joints in ``skip``: the beams') and the set of bodies merged into a
    coupled block's element (no node)."""
    model = m.model
    busy = {int(model.frames[m.tool_id].parentJoint)}
    for c in m.constraints:
        busy |= {int(c.joint1_id), int(c.joint2_id)}
    jid = {int(model.joints[j].idx_v): j for j in range(1, model.njoints)}
    out, sprung, merged = [], set(), set()
    for b in springs.blocks:
        js = [jid[i] for i in b.idx]
        if set(js) <= skip:
            continue
        M = b.matrix
        scale = max(float(np.abs(M).max()), np.finfo(float).tiny)
        off = M - np.diag(np.diag(M))
        if len(js) == 1 or np.abs(off).max() <= RTOL * scale:
            for a, j in enumerate(js):
                out.append(_Joints(f"{b.name}/{model.names[j]}" if len(js) > 1 else b.name, axes[j][0], int(model.parents[j]), j,
                                   np.array(data.oMi[j].translation), axes[j][1][:, None], M[a:a + 1, a:a + 1], b.kind,
                                   None if b.gravity_rest is None else b.gravity_rest[a:a + 1]))
        else:
            kind, parent, child, at = _chain(m, b.name, js, axes, data, busy, length)
            A = np.stack([axes[j][1] for j in js], axis=1)  # in the block's order, as M and the rest
            out.append(_Joints(b.name, kind, parent, child, at, A, M, b.kind, b.gravity_rest))
            merged |= set(sorted(js)[:-1])
        sprung |= set(js)
    for j in range(1, model.njoints):
        if j not in sprung and j not in skip:
            out.append(_Joints(model.names[j], axes[j][0], int(model.parents[j]), j, np.array(data.oMi[j].translation),
                               axes[j][1][:, None], None, "stiffness", None))
    return out, merged


def build(m: Machine, q: np.ndarray, rigid_factor: float = RIGID_FACTOR) -> MachineFrame:
    """The FE frame of the machine at the assembled configuration q (the module docstring)."""
    if not (np.isfinite(rigid_factor) and rigid_factor >= 1.0):
        raise InputError(f"FE frame: the rigid factor must be a finite number >= 1, got {rigid_factor}")
    if m.layouts:
        raise InputError(f"FE frame: beam {m.layouts[0].name!r} follows a joint (along): the frame of a beam whose "
                         "length changes per pose is not built; compare the machine without it")
    model = m.model
    q = np.asarray(q, float)
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    axes = _axes(model, data, q)
    P = np.array([data.oMi[j].translation for j in range(1, model.njoints)])
    length = max(float(np.linalg.norm(P - P.mean(axis=0), axis=1).max()), 1e-3)
    springs, _ = springs_at(m, q)
    beams = _beams(m, data, axes, length, {b.name: float(b.matrix[0, 0]) for b in springs.blocks if len(b.idx) == 1})
    in_beams = set().union(*(b.joints for b in beams)) if beams else set()
    elements, merged = _elements(m, springs, data, axes, length, in_beams)
    flex = [_flexible(e) for e in elements]
    k_ref = max([float(np.linalg.eigvalsh(K).max()) / (1.0 if e.kind == "P" else length ** 2) for e, (K, _) in zip(elements, flex)]
                + [v / b.segment / (1.0 if key == "EA" else length ** 2) for b in beams
                   for key, v in (("EI", b.EI), ("EI2", b.EI2), ("EA", b.EA), ("GJ", b.GJ)) if v is not None] + [0.0])
    if k_ref <= 0.0:
        raise InputError("FE frame: the springs file gives no spring with a stiffness: nothing holds the machine")
    kt = rigid_factor * k_ref
    kr = kt * length ** 2
    nodes: list[np.ndarray] = []
    fixed: dict[int, tuple[int, int, int, int, int, int]] = {}
    rigid: list[tuple[int, int]] = []
    springs_fe: list[Spring] = []
    master: dict[int, int] = {}

    def node(xyz: np.ndarray) -> int:
        nodes.append(np.asarray(xyz, float))
        return len(nodes) - 1

    for j in range(1, model.njoints):
        if j not in merged and j not in in_beams:
            master[j] = node(data.oMi[j].translation)

    def on_body(j: int, xyz: np.ndarray) -> int:
        n = node(xyz)
        if j == 0:
            fixed[n] = (1, 1, 1, 1, 1, 1)
        else:
            rigid.append((master[j], n))
        return n

    beam_elements: list[Beam] = []
    for b in sorted(beams, key=lambda b: min(b.joints)):
        ids = [on_body(b.parent, b.points[0])] + [node(p) for p in b.points[1:]]
        for j, k in b.body_at.items():
            master[j] = ids[k]
        ln = b.segment
        for k in range(len(ids) - 1):
            beam_elements.append(Beam(ids[k], ids[k + 1], kt * ln if b.EA is None else b.EA, b.EI,
                                      kr * ln if b.GJ is None else b.GJ, b.bend, f"{b.name}[{k}]", kr * ln if b.EI2 is None else b.EI2))

    gravity_loads: list[tuple[int, np.ndarray]] = []
    eye = np.eye(3)
    for e, (K, R) in zip(elements, flex):
        pa = on_body(e.parent, e.at)
        cb = master[e.child] if np.allclose(nodes[master[e.child]], e.at, rtol=0, atol=1e-12 * length) else on_body(e.child, e.at)
        pen = R @ R.T
        if e.kind == "P":
            springs_fe += [Spring(pa, cb, lin=K, name=e.name), Spring(pa, cb, lin=kt * pen, ang=kr * eye, name=e.name + " (rigid)")]
        else:
            springs_fe += [Spring(pa, cb, ang=K, name=e.name), Spring(pa, cb, lin=kt * eye, ang=kr * pen, name=e.name + " (rigid)")]
        if e.rest is not None and np.any(e.rest):
            f = K @ (e.A @ e.rest)
            load = np.concatenate([f, np.zeros(3)]) if e.kind == "P" else np.concatenate([np.zeros(3), f])
            gravity_loads += [(cb, load), (pa, -load)]
    for k, c in enumerate(m.constraints):
        if not isinstance(c, pin.FrameAnchorConstraintModel):
            raise InputError(f"FE frame: closure {k} is not a 6D frame anchor; the FE frame models 6D closures only")
        sides = [on_body(int(j), (data.oMi[int(j)] * M).translation)
                 for j, M in ((c.joint1_id, c.joint1_placement), (c.joint2_id, c.joint2_placement))]
        springs_fe.append(Spring(sides[0], sides[1], lin=kt * eye, ang=kr * eye, name=f"closure {k}"))
    g = np.array(model.gravity.linear, float)
    masses = 0
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        if inertia.mass > 0.0:
            gravity_loads.append((on_body(j, data.oMi[j].act(inertia.lever)), np.concatenate([inertia.mass * g, np.zeros(3)])))
            masses += 1
    tool = on_body(int(model.frames[m.tool_id].parentJoint), data.oMf[m.tool_id].translation)
    frame = Frame(nodes=np.array(nodes), fixed=fixed, springs=tuple(springs_fe), beams=tuple(beam_elements), rigid=tuple(rigid),
                  labels={"tool": tool})
    counts = {"bodies": len(master), "joint elements": len(elements), "beams": len(beams), "beam elements": len(beam_elements),
              "coupled blocks": sum(e.A.shape[1] > 1 for e in elements), "closures": len(m.constraints), "masses": masses}
    return MachineFrame(frame=frame, tool=tool, gravity=LoadCase(nodal=tuple(gravity_loads)), k_rigid=(kt, kr),
                        length=length, elements=counts)


def _solve(m: Machine, q: np.ndarray, w: np.ndarray, gravity: float, rigid_factor: float) -> tuple[np.ndarray, np.ndarray, MachineFrame]:
    """(compliance (6, 6), gravity twist (6,), the frame) at one penalty."""
    mf = build(m, q, rigid_factor)
    cases = {f"e{i}": LoadCase(nodal=((mf.tool, e),)) for i, e in enumerate(np.eye(6))}
    cases["gravity"] = LoadCase(nodal=tuple((n, gravity * f) for n, f in mf.gravity.nodal))
    sol = solve_frame(mf.frame, cases)
    C = np.stack([sol[f"e{i}"].disp[mf.tool] for i in range(6)], axis=1)
    return C, sol["gravity"].disp[mf.tool], mf


def richardson(table: Sequence[np.ndarray]) -> np.ndarray:
    """x* from x(h), x(10 h), x(100 h), ... (h = 1 / k, the penalty's compliance): the penalty's error removed
    to order len(table) - 1, R_m(h) = (10^m R_(m-1)(h) - R_(m-1)(10 h)) / (10^m - 1)."""
    rows = [np.asarray(t, float) for t in table]
    for order in range(1, len(rows)):
        f = 10.0**order
        rows = [(f * a - b) / (f - 1.0) for a, b in itertools.pairwise(rows)]
    return rows[0]


def fe_deflect(m: Machine, q: np.ndarray, wrench: Sequence[float] | None = None, *, gravity: float = 1.0,
               rigid_factor: float = RIGID_FACTOR, levels: int = LEVELS) -> MachineFE:
    """The FE's compliance at the tool (six unit wrenches) and its twists under ``wrench`` and gravity x ``gravity``.

    ``levels``: solve at the penalties k = ``rigid_factor``, k / 10, ... (``levels`` of them) and remove the
    penalty's error up to order levels - 1 in h = 1 / k (Richardson: x(h) = x* + a h + b h^2 + ..., the
    table R_m(h) = (10^m R_(m-1)(h) - R_(m-1)(10 h)) / (10^m - 1)); 1 = the frame at k as it is."""
    if not (isinstance(levels, int) and 1 <= levels <= 4):
        raise InputError(f"FE frame: levels is 1 to 4, got {levels!r}")
    if not (np.isfinite(rigid_factor) and rigid_factor / 10.0 ** (levels - 1) >= 10.0):
        raise InputError(f"FE frame: the rigid factor must be a finite number >= {10.0 ** levels:g} for {levels} "
                         f"penalty levels, got {rigid_factor}")
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float).reshape(6)
    table = []
    for i in range(levels):
        C, grav, mf = _solve(m, q, w, gravity, rigid_factor / 10.0**i)
        if i == 0:
            first = mf
        table.append(np.column_stack([C, grav]))
    x = richardson(table)
    C, grav = x[:, :6], x[:, 6]
    ext = C @ w
    return MachineFE(compliance=C, parts={"external": ext, "gravity": grav, "total": ext + grav},
                     nodes=len(first.frame.nodes), elements=first.elements, rigid_factor=float(rigid_factor), levels=levels,
                     length=first.length)


def _gap(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b| (0 where b is 0 and a equals it)."""
    scale = float(np.abs(b).max())
    d = float(np.abs(a - b).max())
    return d / scale if scale > 0 else d


def gaps(fe: MachineFE, compliance: np.ndarray, parts: dict[str, np.ndarray]) -> dict[str, float]:
    """FE - generic statics, relative, in one unit: a twist as [u; L theta] (m), a compliance as D C D with
    D = diag(1, 1, 1, L, L, L) (the compliance of those twists under [F; M / L]), L the machine's size
    (:class:`MachineFrame`): max |FE - generic| / max |generic| of each, so that a component the load leaves
    near zero (a rotation at a symmetric pose) is not divided by itself."""
    D = np.array([1.0, 1.0, 1.0, fe.length, fe.length, fe.length])
    out = {"compliance": _gap(D[:, None] * fe.compliance * D, D[:, None] * compliance * D)}
    for k in ("external", "gravity", "total"):
        out[k] = _gap(D * fe.parts[k], D * parts[k])
    return out


def compare(m: Machine, pose=None, wrench: Sequence[float] | None = None, *, q: np.ndarray | None = None,
            rigid_factor: float = RIGID_FACTOR, levels: int = LEVELS) -> dict:
    """The FE against the generic statics (``deflect_path``) at one pose (or at the assembled configuration
    ``q``): both records and their gaps (SI)."""
    if q is None:
        d = deflect_path(m, [pose], wrench)[0]
    else:
        d = deflect_path(m, wrench=wrench, qs=np.asarray(q, float)[None])[0]
    fe = fe_deflect(m, d.q, wrench, rigid_factor=rigid_factor, levels=levels)
    generic = {k: d.parts[k] for k in ("external", "gravity", "total")}
    return {"q": d.q, "placement": d.placement, "resolved": d.resolved, "fe": fe, "generic_compliance": d.compliance,
            "generic": generic, "gaps": gaps(fe, d.compliance, generic)}
