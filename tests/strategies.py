"""Random poses in the task workspace, for tests: plain numpy and hypothesis strategies."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from spr3pin.spr3.kinematics import cylinder_points
from spr3pin.spr3.params import paper_params

#: The paper's task workspace, for ``spr3pin.spr3.kinematics.random_workspace_poses(WORKSPACE, n, seed)``.
WORKSPACE = paper_params().workspace


@st.composite
def workspace_pose(draw):
    w = paper_params().workspace
    rho = draw(st.floats(0.0, 1.0)) ** 0.5 * w.R
    th = draw(st.floats(-np.pi, np.pi))
    z = draw(st.floats(w.H, w.H + w.h))
    return cylinder_points(w, np.array(rho), np.array(th), np.array(z))
