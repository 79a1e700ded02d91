"""The shipped machines by name, in the shape of ``robot_descriptions``::

    import spr3pin
    spr3pin.machines()                       # the names: 'spr3', 'spr3_lumped', 'stewart', ...
    r = spr3pin.load("stewart")              # a pin.RobotWrapper: model, data, collision/visual models, q0
    pin.framesForwardKinematics(r.model, r.data, r.q0)
    m = spr3pin.load_mujoco("spr3")          # mujoco.MjModel of the MJCF twin (the `tools` extra)

``"spr3"`` is the 3-SPR of the paper's parameters (``spr3pin/data/spr3.*``); ``"spr3_lumped"`` the same tree with
the lumped route's virtual y_4 joints and its springs file (``spr3pin urdf --with-springs``); the others are
machines as files only (the 5-axis hybrid robot, the 6-UPS Gough-Stewart platform ``"stewart"``): the package
knows them by their folders. The files of every machine but ``"spr3"`` are in ``spr3pin/data/machines/NAME/`` (``machines/`` of the repository), so ``--robot NAME`` finds them from
any working directory. ``q0`` is the reference configuration (zero joint values), assembled: every loop
closed. The models are in each URDF's world, z up with gravity -9.81 m/s² along z (REP-103; the closures file's
``gravity``, Pinocchio's default); the 3-SPR's files name the paper's {R} (y up) ``paper_R``, the frame in which
``source`` (the package's model) computes and reports.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InputError

if TYPE_CHECKING:
    import mujoco

    from .closedloop.robot import Robot
    from .spr3.params import Params

__all__ = ["data_directory", "load", "load_mujoco", "machine_path", "machines", "robot_path", "srdf_path"]

def machines() -> list[str]:
    """The names :func:`load` accepts, sorted: ``"spr3"`` and every folder ``NAME`` of ``spr3pin/data/machines``
    with its ``NAME.urdf`` (the package knows them only as files)."""
    folder = data_directory() / "machines"
    found = [p.name for p in folder.iterdir() if (p / f"{p.name}.urdf").is_file()] if folder.is_dir() else []
    return sorted({"spr3", *found})


def data_directory() -> Path:
    """``spr3pin/data`` (the 3-SPR's files; ``machines/`` below it holds the others)."""
    return Path(str(resources.files("spr3pin") / "data"))


def _check(name: object) -> str:
    if not isinstance(name, str) or name not in machines():
        raise InputError(f"no machine {name!r}; the shipped machines are {', '.join(machines())}")
    return name


def machine_path(name: str) -> Path:
    """The folder of the machine ``name`` (``spr3pin/data`` for ``"spr3"``)."""
    name = _check(name)
    return data_directory() if name == "spr3" else data_directory() / "machines" / name


def srdf_path(name: str) -> Path:
    """``NAME.srdf`` of the machine (its collision pairs that may touch: adjacent links and contacts by design)."""
    return machine_path(name) / f"{_check(name)}.srdf"


def load(name: str | None = None, *, params: Params | None = None) -> Robot:
    """The machine ``name`` (default ``"spr3"``) in Pinocchio: a :class:`spr3pin.closedloop.robot.Robot`
    (``pin.RobotWrapper``) with ``constraint_models``, ``q0`` (assembled), one persistent ``data``, and the
    collision pairs the SRDF leaves. ``params`` (a :class:`spr3pin.spr3.params.Params`) builds the 3-SPR of
    other parameters in memory (``"spr3"`` only; then every collision pair is kept: the SRDF is of the paper's)."""
    from .spr3.params import Params

    if isinstance(name, Params) and params is None:  # load(params) of the earlier signature
        name, params = None, name
    if params is not None and not isinstance(params, Params):
        raise InputError(f"params must be a spr3pin.spr3.params.Params, not {type(params).__name__}")
    name = _check("spr3" if name is None else name)
    if params is not None and name != "spr3":
        raise InputError(f"params are the 3-SPR's: load('spr3', params=...), not {name!r}")
    if name == "spr3":
        from .spr3 import description

        return description.load(params)
    import pinocchio as pin

    from .closedloop import description as files
    from .closedloop.robot import from_urdf

    m = files.load(machine_path(name))
    model, constraints = files.world_model(m)  # the URDF's z-up world; ``source`` (the Machine) computes in its frame
    srdf = srdf_path(name)
    return from_urdf(name, model, m.files["urdf"], constraints, pin.neutral(model), m,
                     srdf=srdf if srdf.is_file() else None)


def load_mujoco(name: str = "spr3") -> mujoco.MjModel:
    """The MJCF twin of ``name`` as a ``mujoco.MjModel`` (needs the ``tools`` extra): ``"spr3"`` (loops closed by
    welds, position servos on the actuators) or ``"spr3_lumped"`` (the springs twin: settles under gravity)."""
    name = _check(name)
    with_mjcf = [n for n in machines() if (machine_path(n) / f"{n}.xml").is_file()]
    if name not in with_mjcf:
        raise InputError(f"no MJCF twin of {name!r} (there is one of {', '.join(with_mjcf)})")
    try:
        import mujoco
    except ImportError:
        raise InputError("load_mujoco needs MuJoCo: pip install 'spr3pin[tools]'") from None
    return mujoco.MjModel.from_xml_path(str(machine_path(name) / f"{name}.xml"))


def robot_path(robot: str | Path) -> Path:
    """The files of ``--robot``: ``robot`` itself when it is a path that exists, else the shipped machine of that
    name (:func:`machines`, but ``spr3``), else ``robot`` (for the loader to name what is missing)."""
    path = Path(robot)
    if path.exists() or str(robot) not in machines():
        return path
    if str(robot) == "spr3":
        raise InputError("--robot spr3: the built-in 3-SPR is the default (leave --robot out), "
                         "or --robot spr3_lumped for its files with the lumped springs")
    return machine_path(str(robot))
