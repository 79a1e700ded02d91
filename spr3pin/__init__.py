"""spr3pin: compliance analysis of the 3-SPR parallel mechanism with gravity.

The closed form of Wang, Liu, Huang & Chetwynd, "Compliance analysis of a 3-SPR parallel mechanism with
consideration of gravity", Mechanism and Machine Theory 84 (2015), and (in later modules) an independent
Pinocchio route built on the mechanism's URDF.

SI units throughout: m, N, rad, kg. Twists are [dx, dy, dz, dthx, dthy, dthz] in the base frame {R};
wrenches are [F; M at P] in the base frame.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("spr3pin")
except PackageNotFoundError:  # pragma: no cover - running from a source tree without install
    __version__ = "0+unknown"


def __getattr__(name: str):
    """Lazy ``spr3pin.load`` and ``spr3pin.description`` (they import Pinocchio)."""
    if name in ("load", "description"):
        import importlib

        module = importlib.import_module(f"{__name__}.spr3.description")
        return module.load if name == "load" else module
    raise AttributeError(f"module 'spr3pin' has no attribute {name!r}")
