"""Exceptions raised by spr3pin.

Every error a user can cause (bad parameters, an unreachable pose, a file that cannot be read) is a
subclass of :class:`Spr3pinError`, so that the command line can print it as one line and exit 2.
"""

from __future__ import annotations

__all__ = ["InputError", "ParameterError", "ReachError", "Spr3pinError"]


class Spr3pinError(Exception):
    """Base class of the errors that a user's input can cause."""


class ParameterError(Spr3pinError, ValueError):
    """A parameter set is missing a value, has an unknown key or a non-physical value."""


class ReachError(Spr3pinError, ValueError):
    """A platform pose that the mechanism cannot take (no inverse kinematics, or a singular Jacobian)."""


class InputError(Spr3pinError, ValueError):
    """Any other malformed input: a pose or wrench of the wrong shape, a non-finite number."""


class StrokeError(ReachError, InputError):
    """A pose the geometry can take but whose limb lengths leave the actuators' stroke (an input error too)."""
