"""Meshcat scene of the nominal and the (magnified) deflected configuration of any closed-loop Pinocchio
model, with loads and deflection. Generic: knows no machine.

What is drawn (all in the base frame; the scene is turned so that "up", -g, is up on screen):

* the nominal robot (its URDF colours) at the configuration ``q_nominal``;
* the deflected robot, a transparent red ghost (a second ``pinocchio.visualize.MeshcatVisualizer`` on
  copied models, root node ``deflected``), with the deflection magnified by a scale S;
* arrows (cylinder + cone; WebGL lines are 1 px): the external force at the tool frame, the external
  moment there (double head), the weight m g of every heavy body at its centre of mass (read from the
  Pinocchio model's inertias), and the magnified deflection of the tool point;
* optional transparent cylinders (e.g. a task workspace) and a text label (a PNG texture, so that it
  survives in the static HTML page) with the pose, the scale and the deflection in mm and µrad.

The ghost is either the tool twist followed by a prioritized solve (closures exact, position exact,
rotation best effort: :func:`deflected_configuration`) or a joint-space deflection with the loops
re-closed (:func:`joint_deflection_configuration`).
"""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..io import write_text_atomic
from .assembly import Solve, solve_prioritized
from .constraints import frame_displacement, frame_placement

__all__ = ["ANIMATION_REPETITIONS", "CAMERA_DIRECTION", "CAMERA_DISTANCE", "COLORS", "DEFAULT_FRACTION", "FOV", "GHOST_RGBA", "HEAVY_FRACTION", "Arrow", "Cylinder", "MeshcatServer", "Scene", "SceneModel", "achieved_twist", "animate_ghost", "build_scene", "default_camera", "default_scale", "deflected_configuration", "draw", "draw_arrow", "example_robot", "fmt_vec", "geometry_points", "heavy_bodies", "joint_deflection_configuration", "label_png", "largest_displacement", "load_arrows", "nice_floor", "points", "robot_size", "solve", "static_html", "tool_placement", "view_rotation", "write_html"]

#: Colours (0xRRGGBB) of the scene elements.
#: The ghost's RGBA.
GHOST_RGBA = (1.0, 0.1, 0.1, 0.45)
COLORS: dict[str, int] = {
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
class SceneModel:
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


def example_robot(name: str = "ur5") -> SceneModel:
    """A serial robot of ``example-robot-data`` (STL collision meshes used as visuals, so that the ghost
    colour applies), with the tool frame at its last link. Used to test the scene without the 3-SPR."""
    import importlib.metadata

    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise InputError("example-robot-data is not installed (pip install example-robot-data; it is in the test extra)") from None
    urdf = [f for f in files if str(f).endswith(f"ur_description/urdf/{name}_robot.urdf")]
    if not urdf:
        raise InputError(f"example-robot-data has no {name}_robot.urdf")
    path = Path(urdf[0].locate()).resolve()
    share = path.parents[4]  # .../share, parent of example-robot-data/robots/...
    model, collision, _ = pin.buildModelsFromUrdf(str(path), package_dirs=[str(share)])
    return SceneModel(model=model, visual_model=collision, tool_frame="ee_link", name=name)


# ------------------------------------------------------------------------------ configurations


def solve(
    robot: SceneModel, q0: np.ndarray, position: np.ndarray | None = None, rotation: np.ndarray | None = None,
    *, tol: float = 1e-13, max_iter: int = 50,
) -> Solve:
    """:func:`spr3pin.closedloop.assembly.solve_prioritized` on the robot's closures and tool frame, over
    ``robot.free``: (1) closures, (2) tool position = ``position``, (3) tool rotation = ``rotation``."""
    return solve_prioritized(robot.model, robot.constraints, q0, robot.tool_id, position, rotation, robot.free,
                             tol=tol, max_iter=max_iter)


def tool_placement(robot: SceneModel, q: np.ndarray) -> pin.SE3:
    """Placement of the tool frame in {R} at q."""
    return frame_placement(robot.model, q, robot.tool_id)


def points(robot: SceneModel, q: np.ndarray) -> np.ndarray:
    """(K, 3) origins of every joint and frame at q (what the scale and the size are measured on)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([np.array(M.translation) for M in list(data.oMi) + list(data.oMf)])


def robot_size(robot: SceneModel, q: np.ndarray) -> float:
    """Diagonal of the bounding box of the joint and frame origins at q (m)."""
    p = points(robot, q)
    return float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))


def deflected_configuration(robot: SceneModel, q_nominal: np.ndarray, twist: np.ndarray, scale: float) -> Solve:
    """Ghost configuration for the platform twist ``twist`` = [dp; dth] at P in {R}, magnified by
    ``scale``: closures exact, P' = P + S dp exact, R' = exp3(S dth) R best effort (module docstring)."""
    t = np.asarray(twist, float)
    M = tool_placement(robot, q_nominal)
    return solve(robot, q_nominal, M.translation + scale * t[:3], pin.exp3(scale * t[3:]) @ M.rotation)


def joint_deflection_configuration(robot: SceneModel, q_nominal: np.ndarray, dv: np.ndarray, scale: float) -> Solve:
    """Hook for a joint-space deflection ``dv`` (nv,) (e.g. from a compliance model): q = q0 (+) S dv,
    then the loops re-closed (minimum-norm correction; the tool is not targeted)."""
    q = pin.integrate(robot.model, np.asarray(q_nominal, float), scale * np.asarray(dv, float))
    return solve(robot, q)


def achieved_twist(robot: SceneModel, q_nominal: np.ndarray, q: np.ndarray, scale: float) -> np.ndarray:
    """(6,) the tool's [dp; dth] from q_nominal to q, divided by ``scale`` (what the ghost shows)."""
    return frame_displacement(robot.model, q_nominal, q, robot.tool_id) / scale


def largest_displacement(robot: SceneModel, q_nominal: np.ndarray, q: np.ndarray) -> float:
    """Largest displacement of a joint or frame origin between two configurations (m)."""
    return float(np.linalg.norm(points(robot, q) - points(robot, q_nominal), axis=1).max())


def nice_floor(x: float) -> float:
    """The largest of 1, 2, 5 x 10^k not above x > 0."""
    k = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0**k <= x * (1 + 1e-12):
            return m * 10.0**k
    return 10.0**k  # pragma: no cover


def default_scale(robot: SceneModel, q_nominal: np.ndarray, twist: np.ndarray, fraction: float = DEFAULT_FRACTION,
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

    robot: SceneModel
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
    animation: tuple[np.ndarray, ...] = ()  # ghost configurations of one period, played in a loop (e.g. a mode)
    fps: int = 30  # frames per second of the animation


def heavy_bodies(robot: SceneModel, q: np.ndarray, fraction: float = HEAVY_FRACTION) -> list[tuple[str, float, np.ndarray]]:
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
    robot: SceneModel, q: np.ndarray, wrench: np.ndarray | None, size: float, *, force_length: float = 0.2,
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


def fmt_vec(v: np.ndarray, unit_scale: float, fmt: str = "{:+.4g}") -> str:
    return "(" + ", ".join(fmt.format(x * unit_scale) for x in v) + ")"


def build_scene(
    robot: SceneModel, q_nominal: np.ndarray, twist: np.ndarray, *, wrench: np.ndarray | None = None,
    scale: float | None = None, cylinders: Sequence[Cylinder] = (), title: str = "", joint_deflection: np.ndarray | None = None,
    extra_label: Sequence[str] = (), loads: bool = True,
) -> Scene:
    """The scene for the platform ``twist`` (6,) at P (or, through the hook, the joint-space
    ``joint_deflection``) under the external ``wrench`` at P; ``scale`` None: :func:`default_scale`.
    ``loads=False`` (a mode shape, not a deflection under loads): no load arrows and no load labels; the
    orange arrow and the label lines are the shape's motion of P."""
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
    arrows, kf, km = load_arrows(robot, q_nominal, wrench, size) if loads else ([], 0.0, 0.0)
    arrows.append(Arrow("deflection", P, scale * twist[:3], COLORS["deflection"]))
    got = achieved_twist(robot, q_nominal, sol.q, scale)
    disp = largest_displacement(robot, q_nominal, sol.q)
    label = [
        title or robot.name,
        f"P = {fmt_vec(np.round(P, 6) + 0.0, 1.0, '{:.4g}')} m",
        f"{'deflection of P' if loads else 'mode shape at P'}: {fmt_vec(twist[:3], 1e3)} mm, |dP| = {np.linalg.norm(twist[:3]) * 1e3:.4g} mm",
        f"rotation: {fmt_vec(twist[3:], 1e6)} \u00b5rad",
        (f"red ghost magnified x{scale:g}: largest shown displacement {disp * 1e3:.3g} mm"
        f" ({100 * disp / size:.2g} % of {size:.2g} m)"),
        (f"ghost rotation (rigid joints through P'): {fmt_vec(got[3:], 1e6)} \u00b5rad" if joint_deflection is None else
         f"the ghost shows {fmt_vec(got[:3], 1e3, '{:+.3g}')} mm, {fmt_vec(got[3:], 1e6)} \u00b5rad (/ S)"),
        *(("arrows: blue weights, green force, purple moment (2 heads), orange deflection of P (x S)",
           f"arrow scales: 1 kN = {kf * 1e3 * 100:.3g} cm" + (f", 10 N m = {km * 10 * 100:.3g} cm" if km else "")) if loads
          else ("orange arrow: the mode shape's motion of P (x S)",)),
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


def geometry_points(robot: SceneModel, q: np.ndarray) -> np.ndarray:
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
    ghost.loadViewerModel(rootNodeName="deflected", visual_color=list(GHOST_RGBA))
    ghost.display(scene.q_deflected)
    if scene.animation:
        animate_ghost(vis, ghost, scene.animation, scene.fps)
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


#: How many times the HTML page plays an animation (meshcat 0.3 has no endless loop; the GUI replays it).
ANIMATION_REPETITIONS = 10_000


def animate_ghost(vis, ghost, configurations: Sequence[np.ndarray], fps: int) -> None:
    """A meshcat animation (one keyframe per configuration, looped) of the ghost's geometries: their
    placements at each configuration, on the node paths where ``ghost`` (a MeshcatVisualizer) draws them."""
    from meshcat.animation import Animation
    from pinocchio.visualize.meshcat_visualizer import (
        applyScalingOnHomegeneousTransform,
    )

    anim = Animation(default_framerate=int(fps))
    gm, gd = ghost.visual_model, ghost.visual_model.createData()
    data = ghost.model.createData()
    for k, q in enumerate([*configurations, configurations[0]]):  # the last keyframe closes the loop
        pin.forwardKinematics(ghost.model, data, np.asarray(q, float))
        pin.updateGeometryPlacements(ghost.model, data, gm, gd)
        with anim.at_frame(vis, k) as frame:
            for gid, g in enumerate(gm.geometryObjects):
                T = applyScalingOnHomegeneousTransform(gd.oMg[gid].homogeneous, g.meshScale)
                frame[ghost.getViewerNodeName(g, pin.GeometryType.VISUAL)].set_transform(T)
    vis.set_animation(anim, play=True, repetitions=ANIMATION_REPETITIONS)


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

    def shutdown(self) -> None:
        """:meth:`close`, then destroy the zmq context (no socket left to block the interpreter's exit):
        for a process that ends with the server. Later servers in the same process get a new context."""
        self.close()
        window = type(self.vis.window)
        with contextlib.suppress(Exception):
            window.context.destroy(linger=0)
            import zmq

            window.context = zmq.Context()

    def __enter__(self) -> MeshcatServer:  # noqa: PYI034  (typing.Self needs Python 3.11)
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
