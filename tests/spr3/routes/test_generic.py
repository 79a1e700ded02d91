"""The lumped route, the ``pinocchio`` model, on the generic machine path (spr3pin.spr3.routes.generic, issue 21
item 6) against the in-code route (spr3pin.spr3.routes.oracle: the same springs on models built in code, one
per pose; it was the test oracle of the URDF route the generic path replaced): every field of the result the
registry and the CLI report (compliance, the four parts and the total, the limbs' equivalent wrench, the
shares per spring block and per component group of every part) to 1e-10, on a tool path (each pose from the
closed form, corrected by its neighbour's correction), on scattered poses and on the other readings of the
paper that change the springs files (the S joint's frames, the sign of rho'')."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from spr3pin.paper.closedform import CUTTING_WRENCH
from spr3pin.registry import get_model
from spr3pin.spr3.params import paper_params
from spr3pin.spr3.routes import generic, oracle, selfweight
from spr3pin.spr3.twists import PARTS

from .test_dispatch import random_poses

TOL = 1e-10


def tool_path(n: int) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([0.3 * np.cos(t), -0.2 + 0.3 * np.sin(t), 1.35 + 0.05 * np.sin(2 * t)], axis=1)


def close(a: np.ndarray, b: np.ndarray, scale: float, what: str) -> None:
    """|a - b| <= TOL x scale (the scale of the quantity over the record: a share is compared at the scale of its
    part's twist, so that a share that is round-off in the route is not compared with its own noise)."""
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, what
    assert np.abs(a - b).max() <= TOL * scale, (what, np.abs(a - b).max(), scale)


def assert_same(g, ref) -> None:
    close(g.compliance, ref.compliance, np.abs(ref.compliance).max(), "compliance")
    close(g.wrench_limbs, ref.wrench_limbs, np.abs(ref.wrench_limbs).max(), "wrench_limbs")
    assert tuple(g.parts) == tuple(ref.parts) == PARTS
    assert sorted(g.group_parts) == sorted(ref.group_parts) and sorted(g.spring_parts) == sorted(ref.spring_parts)
    for p in PARTS:
        scale = np.abs(ref.parts[p]).max()
        close(g.parts[p], ref.parts[p], scale, p)
        for grp in ref.group_parts:
            close(g.group_parts[grp][p], ref.group_parts[grp][p], scale, f"group {grp} {p}")
        for b in ref.spring_parts:
            close(g.spring_parts[b][p], ref.spring_parts[b][p], scale, f"block {b} {p}")
    for f in ("total", "gravity", "gravity_limbs"):
        close(getattr(g, f), getattr(ref, f), np.abs(getattr(ref, f)).max(), f)
    assert g.left_out == dict(selfweight.LEFT_OUT)  # what the route says it leaves out (the oracle says nothing)


@pytest.mark.parametrize("where", ["tool path", "scattered"])
def test_generic_path_is_the_lumped_route(where):
    p = paper_params()
    poses = tool_path(24) if where == "tool path" else np.vstack([[0.0, -0.2, 1.42], random_poses(8, seed=3)])
    w = np.random.default_rng(5).normal(size=(len(poses), 6)) * np.array([200, 200, 200, 20, 20, 20])
    for wrench in (CUTTING_WRENCH, w):
        assert_same(generic.deflect(p, poses, wrench), oracle.in_code_deflect(p, poses, wrench, springs="lumped"))


@pytest.mark.parametrize("readings", [{"s_joint_frames": "r4"}, {"rho2_sign": "printed"}])
def test_generic_path_is_the_lumped_route_on_other_readings(readings):
    p = paper_params()
    p = dataclasses.replace(p, readings=dataclasses.replace(p.readings, **readings))
    poses = tool_path(6)
    assert_same(generic.deflect(p, poses, CUTTING_WRENCH), oracle.in_code_deflect(p, poses, CUTTING_WRENCH, springs="lumped"))


def test_registry_pinocchio_total_is_the_generic_path():
    """What ``--model pinocchio`` reports (the registry's total twist) is the generic path's total."""
    p, poses = paper_params(), tool_path(10)
    ref = get_model("pinocchio")(p, poses, CUTTING_WRENCH)
    close(generic.deflect(p, poses, CUTTING_WRENCH).total, ref, np.abs(ref).max(), "total")

