"""Meshcat scene of the nominal and the (magnified) deflected mechanism, with loads and deflection.

What is drawn (all in the base frame {R}; the scene is turned so that "up", -g, is up on screen):

* the nominal robot (its URDF colours) at the configuration ``q_nominal``;
* the deflected robot, a transparent red ghost (a second ``pinocchio.visualize.MeshcatVisualizer`` on
  copied models, root node ``deflected``), with the deflection magnified by a scale S;
* arrows (cylinder + cone; WebGL lines are 1 px): the external force at P, the external moment at P
  (double head), the weight m g of every heavy body at its centre of mass (read from the Pinocchio
  model's inertias: the platform's G0 and the limb bodies' G_i for the 3-SPR), and the magnified
  deflection of P;
* an optional transparent cylinder (the task workspace) and a text label (a PNG texture, so that it
  survives in the static HTML page) with the pose, the scale and the deflection in mm and µrad.

Magnified deflected pose. Two ghosts (``spr3_scene(..., ghost=...)``):

* ``"compliant"`` (default): the URDF with the lumped route's virtual prismatic joints along y_4 at B_i
  (:func:`spr3pin.lumped.y4_joints`). The platform twist $t (closed form, Eq. 21) gives the joint-space
  deflection rho_t = J $t (Eqs. 14-15): along z_4 on the actuators, along y_4 on the virtual joints
  (:func:`spring_deflection`); magnified by S and set on those joints, the passive S and R joints then
  re-close the loops (:func:`joint_deflection_configuration`). To first order the ghost shows the whole
  twist, rotation included (tested at S = 1 to 2e-4); at a large S the magnified motion is no longer
  small, and the label prints what the ghost shows next to the twist (at configuration (1), x200: 132.7
  against 130.4 urad about x).
* ``"rigid"``: the rigid URDF, by a prioritized Gauss-Newton solve from the nominal configuration:
  (1) the loop closures exactly, (2) the tool position P' = P + S dp exactly, (3) the orientation
  exp(S [dth]x) R as well as the remaining freedom allows; the rigid 3-SPR has three freedoms, all used by
  P', so its orientation is the rigid mechanism's at P' (218 against 130 urad at configuration (1)).
"""

from __future__ import annotations

import contextlib
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import pinocchio as pin

from .errors import InputError
from .io import write_text_atomic
from .params import Params, paper_params

#: Colours (0xRRGGBB) of the scene elements.
COLORS = {
    "ghost": (1.0, 0.1, 0.1, 0.45),
    "force": 0x1B7837,  # external force at P
    "moment": 0x762A83,  # external moment at P (double head)
    "weight": 0x2166AC,  # weights at the centres of mass
    "deflection": 0xD6604D,  # magnified deflection of P
    "workspace": 0x4393C3,
}
#: Default magnification: the largest displacement of the ghost is this fraction of the robot's size.
DEFAULT_FRACTION = 0.04
#: Vertical field of view of the camera (degrees).
FOV = 40.0
#: Bodies lighter than this fraction of the total mass get no weight arrow.
HEAVY_FRACTION = 0.02


@dataclass(frozen=True)
class Robot:
    """What the scene needs from a robot: its Pinocchio model and visual geometry, the loop closures
    (``pin.FrameAnchorConstraintModel``s, residual r(q) = 0 when closed), the tool frame at P and the v
    indices the solver may move (None: all)."""

    model: pin.Model
    visual_model: pin.GeometryModel
    tool_frame: str
    constraints: tuple = ()
    free: np.ndarray | None = None
    name: str = "robot"

    @property
    def tool_id(self) -> int:
        return self.model.getFrameId(self.tool_frame)

    @property
    def up(self) -> np.ndarray:
        """Unit vector against gravity in the base frame."""
        g = np.asarray(self.model.gravity.linear, float)
        n = np.linalg.norm(g)
        return -g / n if n > 0 else np.array([0.0, 0.0, 1.0])


def example_robot(name: str = "ur5") -> Robot:
    """A serial robot of ``example-robot-data`` (STL collision meshes used as visuals, so that the ghost
    colour applies), with the tool frame at its last link. Used to test the scene without the 3-SPR."""
    import importlib.metadata

    files = importlib.metadata.files("example-robot-data") or []
    urdf = [f for f in files if str(f).endswith(f"ur_description/urdf/{name}_robot.urdf")]
    if not urdf:
        raise InputError(f"example-robot-data has no {name}_robot.urdf")
    path = Path(urdf[0].locate()).resolve()
    share = path.parents[4]  # .../share, parent of example-robot-data/robots/...
    model, collision, _ = pin.buildModelsFromUrdf(str(path), package_dirs=[str(share)])
    return Robot(model=model, visual_model=collision, tool_frame="ee_link", name=name)


# ------------------------------------------------------------------------------ configurations


@dataclass(frozen=True)
class Solve:
    """Result of :func:`solve`: q, the final residual norm of each task (in task order), iterations."""

    q: np.ndarray
    residuals: tuple[float, ...]
    iterations: int


def _closure_task(robot: Robot, data: pin.Data, cds: list) -> tuple[np.ndarray, np.ndarray]:
    if not robot.constraints:
        return np.zeros((0, robot.model.nv)), np.zeros(0)
    J, r = [], []
    for cm, cd in zip(robot.constraints, cds):
        cm.calc(robot.model, data, cd)
        r.append(np.asarray(cd.constraint_position_error))
        J.append(cm.jacobian(robot.model, data, cd))
    return np.vstack(J), -np.concatenate(r)


def _prioritized(tasks: Sequence[tuple[np.ndarray, np.ndarray]], n: int, rcond: float = 1e-10) -> np.ndarray:
    """dx solving J_1 dx = e_1, then J_2 dx = e_2 in the null space of J_1, ... in the least-squares
    sense at each level (hierarchical least squares by successive null-space projection)."""
    dx = np.zeros(n)
    N = np.eye(n)
    for J, e in tasks:
        if N.shape[1] == 0 or J.shape[0] == 0:
            continue
        A = J @ N
        U, s, Vt = np.linalg.svd(A, full_matrices=True)
        rank = int(np.sum(s > rcond * max(s[0], 1e-300))) if s.size else 0
        z = Vt[:rank].T @ ((U[:, :rank].T @ (e - J @ dx)) / s[:rank])
        dx = dx + N @ z
        N = N @ Vt[rank:].T
    return dx


def solve(
    robot: Robot, q0: np.ndarray, position: np.ndarray | None = None, rotation: np.ndarray | None = None,
    *, tol: float = 1e-13, max_iter: int = 50,
) -> Solve:
    """Prioritized Gauss-Newton from ``q0`` over ``robot.free``: (1) closures r(q) = 0, (2) tool position
    = ``position``, (3) tool rotation = ``rotation`` (errors in {R}: p* - p, log3(R* R^T); Jacobians
    LOCAL_WORLD_ALIGNED). Stops when a step is below ``tol``."""
    model, data = robot.model, robot.model.createData()
    cds = [cm.createData() for cm in robot.constraints]
    free = np.arange(model.nv) if robot.free is None else np.asarray(robot.free)
    fid = robot.tool_id
    q = np.array(q0, float)
    it = 0

    def tasks(q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        out = [_closure_task(robot, data, cds)]
        Jf = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        M = data.oMf[fid]
        if position is not None:
            out.append((Jf[:3], np.asarray(position) - M.translation))
        if rotation is not None:
            out.append((Jf[3:], pin.log3(np.asarray(rotation) @ M.rotation.T)))
        return out

    for it in range(1, max_iter + 1):
        ts = tasks(q)
        dx = _prioritized([(J[:, free], e) for J, e in ts], free.size)
        dv = np.zeros(model.nv)
        dv[free] = dx
        q = pin.integrate(model, q, dv)
        if np.linalg.norm(dx) < tol:
            break
    ts = tasks(q)
    return Solve(q=q, residuals=tuple(float(np.linalg.norm(e)) for _, e in ts), iterations=it)


def tool_placement(robot: Robot, q: np.ndarray) -> pin.SE3:
    """Placement of the tool frame in {R} at q."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return pin.SE3(data.oMf[robot.tool_id])


def points(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(K, 3) origins of every joint and frame at q (what the scale and the size are measured on)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([np.array(M.translation) for M in list(data.oMi) + list(data.oMf)])


def robot_size(robot: Robot, q: np.ndarray) -> float:
    """Diagonal of the bounding box of the joint and frame origins at q (m)."""
    p = points(robot, q)
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def deflected_configuration(robot: Robot, q_nominal: np.ndarray, twist: np.ndarray, scale: float) -> Solve:
    """Ghost configuration for the platform twist ``twist`` = [dp; dth] at P in {R}, magnified by
    ``scale``: closures exact, P' = P + S dp exact, R' = exp3(S dth) R best effort (module docstring)."""
    t = np.asarray(twist, float)
    M = tool_placement(robot, q_nominal)
    return solve(robot, q_nominal, M.translation + scale * t[:3], pin.exp3(scale * t[3:]) @ M.rotation)


def joint_deflection_configuration(robot: Robot, q_nominal: np.ndarray, dv: np.ndarray, scale: float) -> Solve:
    """Hook for a joint-space deflection ``dv`` (nv,) (e.g. from a compliance model): q = q0 (+) S dv,
    then the loops re-closed (minimum-norm correction; the tool is not targeted)."""
    q = pin.integrate(robot.model, np.asarray(q_nominal, float), scale * np.asarray(dv, float))
    return solve(robot, q)


def achieved_twist(robot: Robot, q_nominal: np.ndarray, q: np.ndarray, scale: float) -> np.ndarray:
    """(6,) the tool's [dp; dth] from q_nominal to q, divided by ``scale`` (what the ghost shows)."""
    M0, M1 = tool_placement(robot, q_nominal), tool_placement(robot, q)
    return np.concatenate([M1.translation - M0.translation, pin.log3(M1.rotation @ M0.rotation.T)]) / scale


def largest_displacement(robot: Robot, q_nominal: np.ndarray, q: np.ndarray) -> float:
    """Largest displacement of a joint or frame origin between two configurations (m)."""
    return float(np.linalg.norm(points(robot, q) - points(robot, q_nominal), axis=1).max())


def nice_floor(x: float) -> float:
    """The largest of 1, 2, 5 x 10^k not above x > 0."""
    k = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0**k <= x * (1 + 1e-12):
            return m * 10.0**k
    return 10.0**k  # pragma: no cover


def default_scale(robot: Robot, q_nominal: np.ndarray, twist: np.ndarray, fraction: float = DEFAULT_FRACTION,
                  unit_ghost: np.ndarray | None = None) -> float:
    """S, a round number (1, 2, 5 x 10^k), such that the largest displacement of the ghost (measured on
    the unmagnified deflected configuration ``unit_ghost``; default: the one of ``twist``) is at most
    ``fraction`` of the robot's size."""
    q1 = deflected_configuration(robot, q_nominal, twist, 1.0).q if unit_ghost is None else unit_ghost
    d = largest_displacement(robot, q_nominal, q1)
    if not d > 0:
        return 1.0
    return nice_floor(fraction * robot_size(robot, q_nominal) / d)


# ------------------------------------------------------------------------------------- the scene


@dataclass(frozen=True)
class Arrow:
    """An arrow from ``origin`` along ``vector`` (m, in the scene); ``double``: a moment (two heads)."""

    name: str
    origin: np.ndarray
    vector: np.ndarray
    color: int
    double: bool = False


@dataclass(frozen=True)
class Cylinder:
    """A transparent cylinder: centre, unit axis, radius and height (m)."""

    name: str
    centre: np.ndarray
    axis: np.ndarray
    radius: float
    height: float
    color: int = COLORS["workspace"]
    opacity: float = 0.12


@dataclass(frozen=True)
class Scene:
    """Everything drawn: the two configurations, arrows, cylinders, label lines; the numbers behind them."""

    robot: Robot
    q_nominal: np.ndarray
    q_deflected: np.ndarray
    scale: float
    twist: np.ndarray  # (6,) the (unmagnified) twist at P
    achieved_twist: np.ndarray  # (6,) what the ghost shows, divided by the scale
    arrows: tuple[Arrow, ...]
    cylinders: tuple[Cylinder, ...]
    label: tuple[str, ...]
    size: float
    solve: Solve
    camera: tuple[np.ndarray, np.ndarray] | None = None  # (target, position) in {R}


def heavy_bodies(robot: Robot, q: np.ndarray, fraction: float = HEAVY_FRACTION) -> list[tuple[str, float, np.ndarray]]:
    """[(body name, mass, centre of mass in {R})] of the bodies heavier than ``fraction`` of the total."""
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    masses = np.array([model.inertias[j].mass for j in range(1, model.njoints)])
    total = masses.sum()
    out = []
    for j in range(1, model.njoints):
        m = model.inertias[j].mass
        if total > 0 and m >= fraction * total:
            out.append((model.names[j], float(m), np.array(data.oMi[j].act(model.inertias[j].lever))))
    return out


def load_arrows(
    robot: Robot, q: np.ndarray, wrench: np.ndarray | None, size: float, *, force_length: float = 0.2,
    moment_length: float = 0.12,
) -> tuple[list[Arrow], float, float]:
    """Arrows of the external force and moment at P and of the weights m g at the heavy bodies' centres
    of mass. One force scale (m/N) for all forces: the largest force is ``force_length`` x size; the
    moment's own scale makes it ``moment_length`` x size. Returns (arrows, m/N, m/(N m))."""
    P = tool_placement(robot, q).translation
    g = np.asarray(robot.model.gravity.linear, float)
    bodies = heavy_bodies(robot, q)
    w = np.zeros(6) if wrench is None else np.asarray(wrench, float)
    fmax = max([np.linalg.norm(w[:3])] + [m * np.linalg.norm(g) for _, m, _ in bodies])
    kf = force_length * size / fmax if fmax > 0 else 0.0
    mmax = np.linalg.norm(w[3:])
    km = moment_length * size / mmax if mmax > 0 else 0.0
    arrows = [Arrow(f"weight_{name}", c, kf * m * g, COLORS["weight"]) for name, m, c in bodies]
    if np.linalg.norm(w[:3]) > 0:
        arrows.append(Arrow("force", P - kf * w[:3], kf * w[:3], COLORS["force"]))  # the force pushes on P
    if mmax > 0:
        arrows.append(Arrow("moment", P, km * w[3:], COLORS["moment"], double=True))
    return arrows, kf, km


def _fmt_vec(v: np.ndarray, unit_scale: float, fmt: str = "{:+.4g}") -> str:
    return "(" + ", ".join(fmt.format(x * unit_scale) for x in v) + ")"


def build_scene(
    robot: Robot, q_nominal: np.ndarray, twist: np.ndarray, *, wrench: np.ndarray | None = None,
    scale: float | None = None, cylinders: Sequence[Cylinder] = (), title: str = "", joint_deflection: np.ndarray | None = None,
    extra_label: Sequence[str] = (),
) -> Scene:
    """The scene for the platform ``twist`` (6,) at P (or, through the hook, the joint-space
    ``joint_deflection``) under the external ``wrench`` at P; ``scale`` None: :func:`default_scale`."""
    twist = np.asarray(twist, float)
    if twist.shape != (6,) or not np.all(np.isfinite(twist)):
        raise InputError(f"a twist is [dx, dy, dz, dthx, dthy, dthz]; got {twist!r}")
    def ghost(S: float) -> Solve:
        if joint_deflection is None:
            return deflected_configuration(robot, q_nominal, twist, S)
        return joint_deflection_configuration(robot, q_nominal, joint_deflection, S)

    if scale is None:
        scale = default_scale(robot, q_nominal, twist, unit_ghost=None if joint_deflection is None else ghost(1.0).q)
    if not (scale > 0 and math.isfinite(scale)):
        raise InputError(f"the magnification must be a positive number, got {scale}")
    sol = ghost(scale)
    size = robot_size(robot, q_nominal)
    P = tool_placement(robot, q_nominal).translation
    arrows, kf, km = load_arrows(robot, q_nominal, wrench, size)
    arrows.append(Arrow("deflection", P, scale * twist[:3], COLORS["deflection"]))
    got = achieved_twist(robot, q_nominal, sol.q, scale)
    disp = largest_displacement(robot, q_nominal, sol.q)
    label = [
        title or robot.name,
        f"P = {_fmt_vec(np.round(P, 6) + 0.0, 1.0, '{:.4g}')} m",
        f"deflection of P: {_fmt_vec(twist[:3], 1e3)} mm, |dP| = {np.linalg.norm(twist[:3]) * 1e3:.4g} mm",
        f"rotation: {_fmt_vec(twist[3:], 1e6)} \u00b5rad",
        f"red ghost magnified x{scale:g}: largest shown displacement {disp * 1e3:.3g} mm"
        f" ({100 * disp / size:.2g} % of {size:.2g} m)",
        (f"ghost rotation (rigid joints through P'): {_fmt_vec(got[3:], 1e6)} \u00b5rad" if joint_deflection is None else
         f"the ghost shows {_fmt_vec(got[:3], 1e3, '{:+.3g}')} mm, {_fmt_vec(got[3:], 1e6)} \u00b5rad (/ S)"),
        "arrows: blue weights, green force, purple moment (2 heads), orange deflection of P (x S)",
        f"arrow scales: 1 kN = {kf * 1e3 * 100:.3g} cm" + (f", 10 N m = {km * 10 * 100:.3g} cm" if km else ""),
        *extra_label,
    ]
    return Scene(
        robot=robot, q_nominal=np.asarray(q_nominal, float), q_deflected=sol.q, scale=float(scale), twist=twist,
        achieved_twist=got, arrows=tuple(arrows), cylinders=tuple(cylinders), label=tuple(label), size=size, solve=sol,
    )


# ----------------------------------------------------------------------------------- meshcat side


def view_rotation(up: np.ndarray) -> np.ndarray:
    """Rotation taking the robot's "up" to meshcat's +z (minimal rotation)."""
    return np.array(pin.Quaternion.FromTwoVectors(np.asarray(up, float), np.array([0.0, 0.0, 1.0])).matrix())


def _homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def _along(u: np.ndarray) -> np.ndarray:
    """Rotation taking three.js's cylinder axis (+y) to the unit vector u."""
    return np.array(pin.Quaternion.FromTwoVectors(np.array([0.0, 1.0, 0.0]), u).matrix())


def draw_arrow(node, arrow: Arrow, radius: float) -> None:
    """A cylinder shaft and a cone head (two heads for a moment) under ``node`` (a meshcat path)."""
    import meshcat.geometry as mg

    length = float(np.linalg.norm(arrow.vector))
    if length <= 0:
        return
    u = arrow.vector / length
    R = _along(u)
    heads = 2 if arrow.double else 1
    head = min(6.0 * radius, 0.45 * length / heads)
    shaft = length - heads * head
    mat = mg.MeshLambertMaterial(color=arrow.color)
    o = np.asarray(arrow.origin, float)
    node["shaft"].set_object(mg.Cylinder(shaft, radius), mat)
    node["shaft"].set_transform(_homogeneous(R, o + 0.5 * shaft * u))
    for k in range(heads):
        cone = mg.Cylinder(head, radiusTop=0.0, radiusBottom=2.5 * radius)
        node[f"head{k}"].set_object(cone, mat)
        node[f"head{k}"].set_transform(_homogeneous(R, o + (shaft + (k + 0.5) * head) * u))


def label_png(lines: Sequence[str], width_px: int = 1400, line_px: int = 46) -> tuple[bytes, float]:
    """The label as a PNG (dark text on a translucent white panel); returns (bytes, height / width)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    dpi = 100
    h = line_px * (len(lines) + 0.8)
    fig = Figure(figsize=(width_px / dpi, h / dpi), dpi=dpi)
    fig.patch.set_alpha(0.0)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    ax.add_patch(matplotlib.patches.FancyBboxPatch((0.005, 0.01), 0.99, 0.98, boxstyle="round,pad=0,rounding_size=0.02",
                                                  transform=ax.transAxes, facecolor=(1, 1, 1, 0.82), edgecolor=(0.3, 0.3, 0.3, 0.8)))
    for k, line in enumerate(lines):
        ax.text(0.015, 1 - (k + 0.9) * line_px / h, line, transform=ax.transAxes, fontsize=0.58 * line_px * 72 / dpi,
                family="DejaVu Sans", weight="bold" if k == 0 else "normal", color=(0.1, 0.1, 0.1), va="baseline")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, transparent=True)
    return buf.getvalue(), h / width_px


def geometry_points(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(K, 3) origins of the joints, frames and visual geometries at q."""
    data, gdata = robot.model.createData(), robot.visual_model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, robot.visual_model, gdata)
    return np.vstack([points(robot, q), np.array([np.array(M.translation) for M in gdata.oMg]).reshape(-1, 3)])


#: Direction from the target to the camera in {R} of the 3-SPR (x, y up, z towards the workspace),
#: and the distance in robot sizes.
CAMERA_DIRECTION = np.array([1.0, 0.5, 0.8])
CAMERA_DISTANCE = 2.0


def default_camera(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """(target, camera position) in {R}: the centre of the robot's joints, frames and visual geometries,
    seen from :data:`CAMERA_DIRECTION` (turned with the robot's "up") at :data:`CAMERA_DISTANCE` sizes."""
    p = geometry_points(scene.robot, scene.q_nominal)
    target = 0.5 * (p.max(axis=0) + p.min(axis=0)) + 0.08 * scene.size * scene.robot.up  # room for the label
    R = view_rotation(scene.robot.up).T @ view_rotation(np.array([0.0, 1.0, 0.0]))
    d = R @ CAMERA_DIRECTION
    return target, target + CAMERA_DISTANCE * scene.size * d / np.linalg.norm(d)


def draw(vis, scene: Scene, *, label_width: float | None = None) -> None:
    """Draw ``scene`` into the meshcat visualizer ``vis`` (everything under its root path)."""
    import meshcat.geometry as mg
    from pinocchio.visualize import MeshcatVisualizer

    robot = scene.robot
    Rv = view_rotation(robot.up)
    target, eye = scene.camera or default_camera(scene)
    # meshcat 0.3.2 cannot move the orbit target (world origin): move the scene so that the target is there
    shift = -Rv @ target
    vis.set_transform(_homogeneous(Rv, shift))
    nominal = MeshcatVisualizer(robot.model, pin.GeometryModel(), robot.visual_model, copy_models=True)
    nominal.initViewer(viewer=vis)
    nominal.loadViewerModel(rootNodeName="nominal")
    nominal.display(scene.q_nominal)
    moving = pin.GeometryModel()  # the ghost of the parts that move (base-fixed ones coincide with the nominal)
    for g in robot.visual_model.geometryObjects:
        if g.parentJoint != 0:
            moving.addGeometryObject(g)
    ghost = MeshcatVisualizer(robot.model, pin.GeometryModel(), moving, copy_models=True)
    ghost.initViewer(viewer=vis)
    ghost.loadViewerModel(rootNodeName="deflected", visual_color=list(COLORS["ghost"]))
    ghost.display(scene.q_deflected)
    radius = 0.004 * scene.size
    for a in scene.arrows:
        draw_arrow(vis["arrows"][a.name], a, radius)
    for c in scene.cylinders:
        node = vis["cylinders"][c.name]
        node.set_object(mg.Cylinder(c.height, c.radius), mg.MeshLambertMaterial(color=c.color, opacity=c.opacity, transparent=True, depthWrite=False))
        node.set_transform(_homogeneous(_along(np.asarray(c.axis, float)), np.asarray(c.centre, float)))
    # background, grid at the foot of the robot, camera
    vis["/Background"].set_property("top_color", [0.97, 0.97, 0.98])
    vis["/Background"].set_property("bottom_color", [0.78, 0.81, 0.86])
    vis["/Grid"].set_property("visible", False)  # the base plane is vertical: a floor grid would mislead
    vis["/Axes"].set_property("visible", False)
    off = Rv @ (eye - target)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [float(off[0]), float(off[2]), float(-off[1])])
    vis["/Cameras/default/rotated/<object>"].set_property("fov", FOV)
    # the label: a textured plane fixed to the camera (a head-up display), at the top of the view
    png, aspect = label_png(scene.label)
    half = math.tan(math.radians(FOV / 2))  # half height of the view at distance 1
    wlab = 1.7 * half
    tex = mg.ImageTexture(image=mg.PngImage(png))
    node = vis["/Cameras/default/rotated/<object>/label"]
    node.set_object(mg.Box([wlab, wlab * aspect, 1e-4]), mg.MeshBasicMaterial(map=tex, side=0, transparent=True, depthTest=False, depthWrite=False))
    node.set_transform(_homogeneous(np.eye(3), np.array([0.0, half - 0.5 * wlab * aspect - 0.03 * half, -1.0])))
    node.set_property("renderOrder", 999)


# ------------------------------------------------------------------------------------- the 3-SPR


def spr3_robot(params: Params | None = None, *, compliant: bool = False) -> tuple[Robot, object]:
    """The 3-SPR of :mod:`spr3pin.urdf` / :mod:`spr3pin.model` as a :class:`Robot`, and its ``Spr3Model``.

    ``compliant=False``: the rigid URDF; the solver moves the actuated and passive joints.
    ``compliant=True``: the URDF with the lumped route's virtual prismatic joints along y_4 at B_i
    (:func:`spr3pin.lumped.y4_joints`); the solver moves the passive joints only, so that a joint-space
    deflection set on the actuators and the y_4 joints is kept while the loops are re-closed."""
    from . import lumped
    from . import model as model_mod
    from . import urdf as urdf_mod

    params = params or paper_params()
    extra = lumped.y4_joints(params) if compliant else ()
    m = model_mod.build(params, extra=extra)
    visual = pin.buildGeomFromUrdfString(m.model, urdf_mod.urdf_text(urdf_mod.build_robot(params, extra=extra)), pin.GeometryType.VISUAL)
    free = np.sort(m.passive) if compliant else np.sort(np.concatenate([m.act, m.passive]))
    robot = Robot(model=m.model, visual_model=visual, tool_frame=urdf_mod.TOOL_FRAME, constraints=tuple(m.constraints), free=free, name="3-SPR")
    return robot, m


def spring_deflection(robot_model: object, kin_twist: np.ndarray, J: np.ndarray) -> np.ndarray:
    """(nv,) the joint-space deflection of the compliant 3-SPR model for the platform twist ``kin_twist``
    at P: rho_t = J $t (Eqs. 14-15), the displacements at B_i along z_4 (on the actuators ``limb<i>_p``)
    and y_4 (on the virtual joints ``limb<i>_y4``); the passive joints are left to the loop closure."""
    model = robot_model.model
    rho = np.asarray(J, float) @ np.asarray(kin_twist, float)
    dv = np.zeros(model.nv)
    for i in range(3):
        dv[model.joints[model.getJointId(f"limb{i + 1}_p")].idx_v] = rho[i]
        dv[model.joints[model.getJointId(f"limb{i + 1}_y4")].idx_v] = rho[3 + i]
    return dv


def workspace_cylinder(params: Params) -> Cylinder:
    """The task workspace (Table 1): radius R, height h, axis z from z = H, centred at (0, -f)."""
    w = params.workspace
    return Cylinder("workspace", np.array([0.0, -w.f, w.H + w.h / 2]), np.array([0.0, 0.0, 1.0]), w.R, w.h)


def spr3_scene(
    params: Params | None, pose: Sequence[float], wrench: Sequence[float] | None = None, *, scale: float | None = None,
    title: str | None = None, ghost: str = "compliant", model: str = "paper",
) -> Scene:
    """The 3-SPR at P = ``pose`` under gravity and the external ``wrench`` at P: the nominal assembly
    (:func:`spr3pin.model.assemble`) and the ghost for the total twist of the registered deflection
    ``model`` (default ``"paper"``: ``spr3pin.paper.deflect(params, pose, wrench).total``, Eq. 21), magnified.

    ``ghost="compliant"`` (default): the joint-space deflection rho_t = J $t on the actuators and on
    virtual y_4 joints at B_i (:func:`spring_deflection`), magnified, loops re-closed by the passive
    joints: the ghost shows the whole twist, rotation included (to first order in the magnified
    deflection; the label prints what it shows). ``ghost="rigid"``: the rigid URDF through P + S dp."""
    from . import model as model_mod
    from .kinematics import inverse_kinematics, jacobian
    from .models import get_model

    if ghost not in ("compliant", "rigid"):
        raise InputError(f"ghost must be 'compliant' or 'rigid', not {ghost!r}")
    fun = get_model(model)
    params = params or paper_params()
    pose = np.asarray(pose, float)
    total = np.asarray(fun(params, pose.reshape(1, 3), wrench), float)[0]
    robot, m = spr3_robot(params, compliant=ghost == "compliant")
    q0 = model_mod.assemble(m, pose)
    dv = spring_deflection(robot, total, jacobian(inverse_kinematics(params, pose))[0]) if ghost == "compliant" else None
    w = None if wrench is None else np.asarray(wrench, float)
    wtxt = "no external wrench" if w is None or not np.any(w) else (
        f"wrench at P: F = {_fmt_vec(w[:3], 1.0, '{:.4g}')} N, M = {_fmt_vec(w[3:], 1.0, '{:.4g}')} N m")
    what = "closed form, Eq. 21" if model == "paper" else f"model {model}"
    return build_scene(
        robot, q0, total, wrench=w, scale=scale, cylinders=(workspace_cylinder(params),),
        title=title or f"3-SPR under gravity + external wrench ({what})", extra_label=(wtxt,),
        joint_deflection=dv,
    )


# ---------------------------------------------------------------------------------- the server


class MeshcatServer:
    """A meshcat server as a context manager: started quietly (meshcat prints its URL on stdout), killed
    and reaped on exit. ``vis`` the visualizer, ``url`` the page, ``pid`` the server process."""

    def __init__(self) -> None:
        import meshcat

        with contextlib.redirect_stdout(io.StringIO()):
            self.vis = meshcat.Visualizer()
        self.proc = self.vis.window.server_proc

    @property
    def url(self) -> str:
        return self.vis.url()

    @property
    def pid(self) -> int:
        return int(self.proc.pid)

    def static_html(self) -> str:
        """The whole scene as one self-contained HTML page (three.js inlined, meshes and textures in base64)."""
        return self.vis.static_html()

    def close(self) -> None:
        """Kill the server process and wait for it (meshcat's own ``close()`` raises in 0.3.2)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        for f in (self.proc.stdout, self.proc.stderr):
            with contextlib.suppress(Exception):
                f.close()

    def __enter__(self) -> "MeshcatServer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def static_html(scene: Scene) -> str:
    """A self-contained HTML page of ``scene`` (a meshcat server is started and stopped for it)."""
    with MeshcatServer() as server:
        draw(server.vis, scene)
        return server.static_html()


def write_html(scene: Scene, path: str | Path) -> Path:
    """Write the page of ``scene`` to ``path`` atomically."""
    return write_text_atomic(Path(path), static_html(scene))
