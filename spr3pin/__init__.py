"""spr3pin: compliance analysis of the 3-SPR parallel mechanism with gravity.

The closed form of Wang, Liu, Huang & Chetwynd, "Compliance analysis of a 3-SPR parallel mechanism with
consideration of gravity", Mechanism and Machine Theory 84 (2015), and (in later modules) an independent
Pinocchio route built on the mechanism's URDF.

SI units throughout: m, N, rad, kg. Twists are [dx, dy, dz, dthx, dthy, dthz] in the base frame {R};
wrenches are [F; M at P] in the base frame.

The shipped machines by name (:mod:`spr3pin.robots`): ``spr3pin.machines()``, ``spr3pin.load(name)`` (a
``pin.RobotWrapper``), ``spr3pin.load_mujoco(name)``. They are imported on first use (they import Pinocchio),
so that ``import spr3pin`` stays quick.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from . import robots
    from .closedloop.robot import Robot
    from .robots import load, load_mujoco, machines
    from .spr3 import description

try:
    __version__ = version("spr3pin")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"

__all__ = ["Robot", "__version__", "description", "load", "load_mujoco", "machines", "robots"]

#: lazy attribute -> (module, attribute or "" for the module itself)
_LAZY: dict[str, tuple[str, str]] = {
    "load": ("robots", "load"), "load_mujoco": ("robots", "load_mujoco"), "machines": ("robots", "machines"),
    "robots": ("robots", ""), "Robot": ("closedloop.robot", "Robot"), "description": ("spr3.description", ""),
}


def __getattr__(name: str) -> object:
    """The lazy names of ``__all__`` (PEP 562): imported on first access."""
    if name in _LAZY:
        import importlib

        module_name, attr = _LAZY[name]
        module = importlib.import_module(f"{__name__}.{module_name}")
        return getattr(module, attr) if attr else module
    raise AttributeError(f"module 'spr3pin' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
