"""The generic closed-loop layer: any Pinocchio tree with loop closures and springs. Imports no machine.

``constraints`` closure residuals and Jacobians, frame Jacobians and placements; ``assembly`` Newton
assembly and prioritized solves; ``statics`` springs and the linear / non-linear constrained statics;
``elements`` the robot description as dataclasses and joint insertion; ``writers`` URDF / closures / MJCF
text; ``scene`` the Meshcat scene of a deflected closed-loop model.
"""
