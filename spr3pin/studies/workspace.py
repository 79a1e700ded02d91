"""Deflection over the task workspace: layer maps (the paper's Figs. 9-11), global indices (the second
Eq. (33)) with their per-component split (Fig. 12), and the y-O-z mirror-symmetry check of Fig. 9's text.

Everything is evaluated by a batched closed form with the decomposition of Eqs. (21)-(22), in chunks of poses
(memory bounded, whatever the number of poses): ``model="paper"`` (default, :func:`spr3pin.paper.closedform.deflect`) or
``"completed"`` (:func:`spr3pin.paper.completed.deflect`, whose parts include the three named terms), by their
registry names (:func:`spr3pin.registry.get_decomposed`); or by any registered model with parts (the
Pinocchio routes ``"pinocchio"``, ``"pinocchio-component"`` and the FE frame ``"fe"``), by its split
(:func:`spr3pin.registry.get_split`): its parts and the component groups' shares that its statics give (the
FE frame: the limbs' weight as one part, :data:`spr3pin.registry.LIMBS_WHOLE`, and no group shares). Twists
are in SI units (m, rad), at P, in {R}.

Global indices. The second Eq. (33) is the volume mean Phi(i) = (1/V) int_Wt $_t(i) dV over the cylinder
Wt = {(rho cos th, -f + rho sin th, z): rho <= R, H <= z <= H + h}, V = pi R^2 h. In cylinder coordinates
dV = rho d rho d th dz, so with Gauss-Legendre nodes in rho on [0, R] (weights times rho), the trapezoid
rule in th (spectrally accurate for a smooth periodic integrand) and Gauss-Legendre in z,
Phi ~= sum_k w_k $_t(p_k), sum_k w_k = 1. The integrand is smooth (analytic) inside the workspace, so the
means converge exponentially in the order (see :func:`convergence`).

Mirror symmetry. Reflection in the y-O-z plane, M = diag(-1, 1, 1), maps B2 onto B3 (limbs 2 and 3 swap)
and a pose p onto M p; a twist [v; w] (w an axial vector) maps to [M v; -M w], i.e. its components are
multiplied by :data:`MIRROR_SIGNS` = (-1, 1, 1, 1, -1, -1). If the data are mirror symmetric,
$_t,G(M p) = S $_t,G(p): components 2, 3, 4 are symmetric and 1, 5, 6 antisymmetric (the paper's claim).
Three data break it: r_G0,x != 0; the S-joint couplings c_xy, c_yz in the frames {R_j,i} (the mirror maps
limb 2's frames onto limb 3's with y_j reversed, which flips the sign of those couplings, while all limbs
share one matrix); and the limb-body coupling c_y4z4 (y_4 = s_5 is reversed likewise).
:func:`mirror_symmetric_params` removes them.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from ..io import progress as progress_bar
from ..paper.fast import DEFAULT_CHUNK, FILLS, chosen_kernel, job, part_names
from ..paper.fast import parts as fast_parts
from ..registry import LIMBS_WHOLE, get_parts, get_split
from ..spr3.components import GROUPS
from ..spr3.kinematics import cylinder_points
from ..spr3.params import Params, Workspace
from ..spr3.twists import PARTS, gravity_limbs_of
from .parallel import SERIAL, Executor, chunk_slices

__all__ = ["CLAIMED_PARITY", "COMPONENTS", "DEFAULT_CHUNK", "MIRROR_SIGNS", "PAPER_UNITS", "SYMMETRY_FIELDS", "CylinderQuadrature", "GlobalIndices", "LayerGrid", "Symmetry", "convergence", "cylinder_quadrature", "evaluate", "global_indices", "gravity", "layer_grid", "layers", "limbs", "mirror", "mirror_symmetric_params", "parse_grid", "symmetry"]

#: Twist component names, the paper's $_t(1..6).
COMPONENTS: tuple[str, ...] = ("dx", "dy", "dz", "dthx", "dthy", "dthz")
PAPER_UNITS: tuple[str, ...] = ("mm", "mm", "mm", "1e-4 rad", "1e-4 rad", "1e-4 rad")
#: Twist sign change under reflection in the y-O-z plane: [M v; -M w], M = diag(-1, 1, 1).
MIRROR_SIGNS = np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])
#: The paper's claimed parity of $_t,G(i) about the y-O-z plane (Fig. 9 text): +1 symmetric, -1 antisymmetric.
CLAIMED_PARITY = MIRROR_SIGNS


def limbs(parts: dict[str, np.ndarray]) -> np.ndarray:
    """$t,GL of a model's ``parts``: the limbs' weight part of a model that does not split it
    (:data:`spr3pin.registry.LIMBS_WHOLE`, the FE frame), else $t,GL' + $t,GL'' and any further term (Eq. 22,
    :func:`spr3pin.spr3.twists.gravity_limbs_of`)."""
    if LIMBS_WHOLE in parts and "gravity_limbs_lumped" not in parts:
        return parts[LIMBS_WHOLE]
    return gravity_limbs_of(parts)


def gravity(parts: dict[str, np.ndarray]) -> np.ndarray:
    """$t,G = $t,GP + $t,GL (Eq. 22) of a model's ``parts`` (:func:`limbs`)."""
    return parts["gravity_platform"] + limbs(parts)


def layers(ws: Workspace) -> np.ndarray:
    """The three layers of Fig. 9: z = H, H + h/2, H + h (m)."""
    return np.array([ws.H, ws.H + 0.5 * ws.h, ws.H + ws.h])


@dataclass(frozen=True)
class LayerGrid:
    """A polar grid over the workspace disc on each layer: radii rho (n_rho,) from 0 to R, angles theta
    (n_theta,) about the axis (x, y) = (0, -f), th_j = -pi/2 + 2 pi j / n_theta (a mirror-symmetric set:
    th -> pi - th maps it onto itself), layers z (n_layers,)."""

    ws: Workspace
    rho: np.ndarray
    theta: np.ndarray
    z: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        return len(self.z), len(self.rho), len(self.theta)

    @property
    def xy(self) -> tuple[np.ndarray, np.ndarray]:
        """(n_rho, n_theta) x and y of the grid points (m)."""
        P = cylinder_points(self.ws, self.rho[:, None], self.theta[None, :], np.zeros(1))
        return P[..., 0], P[..., 1]

    @property
    def poses(self) -> np.ndarray:
        """(n_layers * n_rho * n_theta, 3) poses, C order over (layer, rho, theta)."""
        Z, Rh, Th = np.meshgrid(self.z, self.rho, self.theta, indexing="ij")
        return cylinder_points(self.ws, Rh, Th, Z).reshape(-1, 3)

    def unflatten(self, values: np.ndarray) -> np.ndarray:
        """(n_layers * n_rho * n_theta, ...) per-pose values -> (n_layers, n_rho, n_theta, ...)."""
        return values.reshape(self.shape + values.shape[1:])


def layer_grid(ws: Workspace, n_rho: int, n_theta: int | None = None, z: np.ndarray | None = None) -> LayerGrid:
    """Polar map grid with n_rho radii (0 to R) and n_theta angles (default 4 (n_rho - 1)) on the layers
    ``z`` (default :func:`layers`)."""
    n_theta = 4 * (n_rho - 1) if n_theta is None else n_theta
    if n_rho < 2 or n_theta < 4:
        raise InputError(f"a map grid needs n_rho >= 2 and n_theta >= 4, got {n_rho} x {n_theta}")
    rho = np.linspace(0.0, ws.R, n_rho)
    theta = -0.5 * np.pi + 2.0 * np.pi * np.arange(n_theta) / n_theta
    return LayerGrid(ws=ws, rho=rho, theta=theta, z=layers(ws) if z is None else np.asarray(z, float))


def parse_grid(text: str) -> tuple[int, int | None]:
    """``"N"`` (N radii, 4 (N - 1) angles) or ``"NRxNT"`` (e.g. ``31`` or ``31x144``) -> (n_rho, n_theta or None);
    raises :class:`InputError`."""
    msg = "--grid must be N or NRxNT (radii x angles), integers with N >= 2 and NT >= 4 (e.g. 31 or 31x144)"
    parts = text.strip().lower().split("x")
    try:
        vals = [int(v) for v in parts]
    except ValueError:
        raise InputError(f"{msg}, got {text!r}") from None
    if len(vals) not in (1, 2) or vals[0] < 2 or vals[0] > 1001 or (len(vals) == 2 and not 4 <= vals[1] <= 4001):
        raise InputError(f"{msg}, at most 1001 x 4001; got {text!r}")
    return vals[0], (vals[1] if len(vals) == 2 else None)


def _chunks(n: int, chunk: int, progress: bool, desc: str) -> Iterator[slice]:
    if chunk < 1:
        raise InputError(f"chunk size must be >= 1, got {chunk}")
    with progress_bar(total=n, unit="pose", unit_scale=True, desc=desc, enabled=progress) as bar:
        for s in range(0, n, chunk):
            e = min(s + chunk, n)
            yield slice(s, e)
            bar.update(e - s)


def _spread(executor: Executor) -> bool:
    """True if ``executor`` runs elsewhere than in this process (local processes or a Dask cluster)."""
    return executor.scheduler is not None or executor.workers != 1


def _parts(params: Params, pts: np.ndarray, wrench: np.ndarray | None, model: str, kernel: str) -> dict[str, np.ndarray]:
    """The parts of ``model`` at ``pts``; a closed form of :mod:`spr3pin.paper.fast` with the kernel ``kernel``
    chosen by the parent (:func:`spr3pin.paper.fast.chosen_kernel`)."""
    parts_of = get_parts(model)
    name = FILLS.get(parts_of)
    return fast_parts(params, pts, wrench, model=name, kernel=kernel) if name else parts_of(params, pts, wrench)


def _evaluate_task(item: tuple[Params, np.ndarray, np.ndarray | None, str, str]) -> dict[str, np.ndarray]:
    params, pts, wrench, model, kernel = item
    return _parts(params, pts, wrench, model, kernel)


def evaluate(params: Params, poses: np.ndarray, wrench: ArrayLike | None = None, *, chunk: int = DEFAULT_CHUNK,
             progress: bool = False, model: str = "paper", executor: Executor = SERIAL) -> dict[str, np.ndarray]:
    """The twist parts at each pose, part -> (N, 6), computed in chunks: the four of Eqs. (21)-(22) (and the
    completed model's named terms).

    Memory: the outputs (N x 24 floats) plus one chunk's working set; equal to one unchunked
    ``deflect`` call to round-off. The parts come from the model's registered parts function
    (:func:`spr3pin.registry.get_parts`: for the closed forms :func:`spr3pin.paper.fast.parts`, the compiled
    kernel where numba is installed, equal to the numpy reference to 1e-12).

    ``executor``: where the chunks are evaluated (:class:`spr3pin.studies.parallel.Executor`); the chunks are
    the same :func:`spr3pin.studies.parallel.chunk_slices` of ``chunk`` poses whatever the executor, and the
    kernel is chosen once here for the whole job and sent with each chunk, so the result equals the serial
    one bitwise.
    """
    parts_of = get_parts(model)
    poses = np.asarray(poses, float).reshape(-1, 3)
    n = len(poses)
    out: dict[str, np.ndarray] = {}
    w = None if wrench is None else np.asarray(wrench, float)
    per_pose_wrench = w is not None and w.ndim == 2
    if _spread(executor) and n:
        with job(n):
            kernel = chosen_kernel(n)
        slices = chunk_slices(n, chunk)
        items = [(params, poses[sl], w[sl] if (per_pose_wrench and w is not None) else w, model, kernel) for sl in slices]
        for sl, d in zip(slices, executor.map(_evaluate_task, items, progress=progress, desc="deflection map"), strict=True):
            for k, v in d.items():
                out.setdefault(k, np.empty((n, 6)))[sl] = v
        return out
    fills = FILLS.get(parts_of) if n else None  # a closed form of spr3pin.paper.fast writes its chunks into one block
    block = np.empty((n, len(part_names(fills)), 6)) if fills else None
    with job(n):  # a large job: the compiled kernel for every chunk, if installed
        for sl in _chunks(n, chunk, progress, "deflection map"):
            wk = w[sl] if (per_pose_wrench and w is not None) else w
            if block is not None:
                parts_of(params, poses[sl], wk, out=block[sl])
                continue
            for k, v in parts_of(params, poses[sl], wk).items():
                out.setdefault(k, np.empty((n, 6)))[sl] = v
    if block is not None and fills is not None:
        out = {k: block[:, j] for j, k in enumerate(part_names(fills))}
    return out


# ------------------------------------------------------------------------------------ quadrature


@dataclass(frozen=True)
class CylinderQuadrature:
    """Tensor-product rule for volume means over the workspace cylinder (second Eq. 33).

    Nodes rho_i (Gauss-Legendre on [0, R]), th_j (uniform, the trapezoid rule), z_k (Gauss-Legendre on
    [H, H + h]); mean weights w_ijk = wr_i wt_j wz_k, sum = 1, wr_i proportional to the Gauss weight
    times rho_i (the Jacobian of dV = rho d rho d th dz).
    """

    ws: Workspace
    rho: np.ndarray
    w_rho: np.ndarray
    theta: np.ndarray
    w_theta: np.ndarray
    z: np.ndarray
    w_z: np.ndarray

    @property
    def size(self) -> int:
        return len(self.rho) * len(self.theta) * len(self.z)

    @property
    def shape(self) -> tuple[int, int, int]:
        return len(self.rho), len(self.theta), len(self.z)

    def points(self, sl: slice = slice(None)) -> tuple[np.ndarray, np.ndarray]:
        """Poses (n, 3) and mean weights (n,) of the flat node range ``sl`` (C order over rho, th, z),
        built on demand so that a rule of 10^7 nodes needs no 10^7-row array."""
        idx = np.arange(self.size)[sl]
        i, j, k = np.unravel_index(idx, self.shape)
        pts = cylinder_points(self.ws, self.rho[i], self.theta[j], self.z[k])
        return pts, self.w_rho[i] * self.w_theta[j] * self.w_z[k]


def cylinder_quadrature(ws: Workspace, n_rho: int, n_theta: int | None = None, n_z: int | None = None) -> CylinderQuadrature:
    """The rule of order (n_rho, n_theta, n_z); defaults n_theta = 4 n_rho, n_z = n_rho.

    Gauss-Legendre with n nodes is exact for polynomials of degree 2n - 1 (in rho that includes the
    factor rho); the trapezoid rule with m nodes is exact for trigonometric polynomials of degree < m.
    """
    n_theta = 4 * n_rho if n_theta is None else n_theta
    n_z = n_rho if n_z is None else n_z
    if min(n_rho, n_theta, n_z) < 1:
        raise InputError(f"quadrature orders must be >= 1, got ({n_rho}, {n_theta}, {n_z})")
    xr, wr = np.polynomial.legendre.leggauss(n_rho)
    rho = 0.5 * ws.R * (xr + 1.0)
    w_rho = wr * rho / ws.R  # sum(wr * rho) * R / 2 = R^2 / 2 exactly  ->  normalised to 1
    w_rho = w_rho / w_rho.sum()
    # theta_j = -pi/2 + 2 pi j / m: the node set is mirror symmetric (th -> pi - th)
    theta = -0.5 * np.pi + 2.0 * np.pi * np.arange(n_theta) / n_theta
    w_theta = np.full(n_theta, 1.0 / n_theta)
    xz, wz = np.polynomial.legendre.leggauss(n_z)
    z = ws.H + 0.5 * ws.h * (xz + 1.0)
    w_z = 0.5 * wz
    return CylinderQuadrature(ws=ws, rho=rho, w_rho=w_rho, theta=theta, w_theta=w_theta, z=z, w_z=w_z)


@dataclass(frozen=True)
class GlobalIndices:
    """Volume means over the task workspace (second Eq. 33), (6,) twists in m and rad.

    ``parts``: part -> mean; ``contributions``: group -> part -> mean (the exact split of Fig. 12:
    summed over the groups they give ``parts``). ``order``: the quadrature (n_rho, n_theta, n_z).
    """

    parts: dict[str, np.ndarray]
    contributions: dict[str, dict[str, np.ndarray]]
    order: tuple[int, int, int]
    n_points: int

    @property
    def gravity(self) -> np.ndarray:
        """Phi_t,G: the mean of $t,G = $t,GP + $t,GL' + $t,GL'' (:func:`gravity`)."""
        return gravity(self.parts)

    @property
    def external(self) -> np.ndarray:
        return self.parts["external"]

    def group_gravity(self, group: str) -> np.ndarray:
        """The contribution of one component group to Phi_t,G."""
        return gravity(self.contributions[group])


def _indices_task(item: tuple[Params, CylinderQuadrature, slice, ArrayLike | None, str]
                  ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
    """The weighted sums over one chunk of nodes: part -> sum_k w_k $_t(p_k), group -> part -> its share."""
    params, quad, sl, wrench, model = item
    pts, w = quad.points(sl)
    parts, shares = get_split(model)(params, pts, wrench)
    return ({k: w @ v for k, v in parts.items()},
            {g: {k: w @ v for k, v in c.items()} for g, c in shares.items()})


def global_indices(params: Params, quad: CylinderQuadrature, wrench: ArrayLike | None = None, *, chunk: int = DEFAULT_CHUNK,
                   progress: bool = False, model: str = "paper", executor: Executor = SERIAL) -> GlobalIndices:
    """Phi = sum_k w_k $_t(p_k) for every part and every (group, part) the model gives
    (:func:`spr3pin.registry.get_split`; no group for the FE frame), over chunks of nodes (memory independent
    of the number of nodes) evaluated on ``executor``, the chunk sums added here in chunk order (the same bits
    whatever the executor)."""
    parts: dict[str, np.ndarray] = {}
    contr: dict[str, dict[str, np.ndarray]] = {}
    items = [(params, quad, sl, wrench, model) for sl in chunk_slices(quad.size, chunk)]
    for p_sum, c_sum in executor.map(_indices_task, items, progress=progress, desc="global indices"):
        for k, v in p_sum.items():
            parts[k] = parts.get(k, 0.0) + v
        for g, c in c_sum.items():
            for k, v in c.items():
                contr.setdefault(g, {})[k] = contr.get(g, {}).get(k, 0.0) + v
    order = [g for g in GROUPS if g in contr] + [g for g in contr if g not in GROUPS]
    return GlobalIndices(parts=parts, contributions={g: contr[g] for g in order}, order=quad.shape, n_points=quad.size)


def convergence(params: Params, orders: tuple[int, ...], wrench: ArrayLike | None = None, *, chunk: int = DEFAULT_CHUNK,
                progress: bool = False, model: str = "paper", executor: Executor = SERIAL) -> list[GlobalIndices]:
    """The global indices for the rules ``cylinder_quadrature(ws, n)``, n in ``orders``."""
    return [global_indices(params, cylinder_quadrature(params.workspace, n), wrench, chunk=chunk, progress=progress,
                           model=model, executor=executor) for n in orders]


# -------------------------------------------------------------------------------------- symmetry


def mirror(poses: np.ndarray) -> np.ndarray:
    """Reflection of poses in the y-O-z plane: x -> -x."""
    return np.asarray(poses, float) * np.array([-1.0, 1.0, 1.0])


def mirror_symmetric_params(params: Params) -> Params:
    """``params`` with the data that break the y-O-z mirror symmetry removed: r_G0,x = 0, the S-joint
    couplings c_xy and c_yz = 0 (c_xz is kept: it survives the mirror), c_y4z4,L_body = 0."""
    C = np.array(params.compliance.s_joint, dtype=float)
    for a, b in ((0, 1), (1, 2)):
        C[:, a, b] = C[:, b, a] = 0.0
    sj = tuple(tuple(tuple(float(v) for v in row) for row in m) for m in C)
    rG = (0.0,) + tuple(params.mass.r_G0[1:])
    return params.replace(compliance__s_joint=sj, mass__r_G0=rG, compliance__c_y4z4_lbody_min=0.0,
                          compliance__c_y4z4_lbody_max=0.0)


@dataclass(frozen=True)
class Symmetry:
    """Departure of a gravity twist from the claimed parity about the y-O-z plane, per component (6,).

    With t'(p) = S t(M p) (S = :data:`MIRROR_SIGNS`), the part of the wrong parity is (t - t')/2.
    ``rms_fraction``: its volume RMS over the workspace divided by the RMS of the component;
    ``max_abs``: its largest magnitude (m, rad); ``rms``: the component's RMS (m, rad).
    """

    rms_fraction: np.ndarray
    max_abs: np.ndarray
    rms: np.ndarray


#: Gravity fields whose parity :func:`symmetry` measures, and the parts that make them up.
SYMMETRY_FIELDS: dict[str, tuple[str, ...]] = {
    "gravity": PARTS[1:],
    "gravity_platform": ("gravity_platform",),
    "gravity_limbs_lumped": ("gravity_limbs_lumped",),
    "gravity_limbs_distributed": ("gravity_limbs_distributed",),
}


def _symmetry_task(item: tuple[Params, CylinderQuadrature, slice, str, str]
                   ) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Over one chunk of nodes, per field the model has: (sum w bad^2, sum w t^2, max |bad|)."""
    params, quad, sl, model, kernel = item
    pts, w = quad.points(sl)
    a, b = _parts(params, pts, None, model, kernel), _parts(params, mirror(pts), None, model, kernel)
    out = {}
    for f, keys in SYMMETRY_FIELDS.items():
        if f != "gravity" and not all(k in a for k in keys):
            continue  # a part this model does not give (the FE frame's limbs' weight is not split)
        t, tm = (gravity(a), gravity(b)) if f == "gravity" else (sum(a[k] for k in keys), sum(b[k] for k in keys))
        bad = 0.5 * (t - MIRROR_SIGNS * tm)
        out[f] = (w @ bad**2, w @ t**2, np.abs(bad).max(axis=0))
    return out


def symmetry(params: Params, quad: CylinderQuadrature, *, chunk: int = DEFAULT_CHUNK,
             progress: bool = False, model: str = "paper", executor: Executor = SERIAL) -> dict[str, Symmetry]:
    """The mirror parity of each gravity field of :data:`SYMMETRY_FIELDS` that the model gives (``gravity``:
    all of $t,G, the completed model's terms included), measured at the nodes of ``quad`` and their mirror images, volume
    weighted. The external wrench is left out: a general wrench (the cutting wrench, Fx = 215 N) is not
    mirror symmetric. The chunks run on ``executor`` with the kernel of the whole job (chosen here); their
    sums are added in chunk order (the same bits whatever the executor)."""
    num: dict[str, np.ndarray] = {}
    den: dict[str, np.ndarray] = {}
    worst: dict[str, np.ndarray] = {}
    with job(2 * quad.size):
        kernel = chosen_kernel(2 * quad.size)
    items = [(params, quad, sl, model, kernel) for sl in chunk_slices(quad.size, chunk)]
    for r in executor.map(_symmetry_task, items, progress=progress, desc="symmetry"):
        for f, (nm, dn, wr) in r.items():
            num[f] = num.get(f, np.zeros(6)) + nm
            den[f] = den.get(f, np.zeros(6)) + dn
            worst[f] = np.maximum(worst.get(f, np.zeros(6)), wr)
    out = {}
    for f in num:
        with np.errstate(invalid="ignore", divide="ignore"):
            frac = np.sqrt(num[f]) / np.sqrt(den[f])
        out[f] = Symmetry(rms_fraction=frac, max_abs=worst[f], rms=np.sqrt(den[f]))
    return out
