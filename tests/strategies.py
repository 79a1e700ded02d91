"""Random poses in the task workspace, for tests: plain numpy and hypothesis strategies."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from spr3pin import kinematics
from spr3pin.kinematics import cylinder_points
from spr3pin.params import paper_params


def random_workspace_poses(n: int, seed: int = 0, params=None) -> np.ndarray:
    """n poses uniformly distributed in the task workspace cylinder."""
    return kinematics.random_workspace_poses((params or paper_params()).workspace, n, seed)


@st.composite
def workspace_pose(draw):
    w = paper_params().workspace
    rho = draw(st.floats(0.0, 1.0)) ** 0.5 * w.R
    th = draw(st.floats(-np.pi, np.pi))
    z = draw(st.floats(w.H, w.H + w.h))
    return cylinder_points(w, np.array(rho), np.array(th), np.array(z))
