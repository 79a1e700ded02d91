"""identify on a machine from files (studies.identify_machine): the exact Jacobian against central
differences, recovery of a machine whose spring data differ from its files, predictions, the design."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spr3pin.closedloop import description as cd
from spr3pin.closedloop import parameters as cp
from spr3pin.closedloop.machine import as_pose
from spr3pin.errors import InputError
from spr3pin.studies import identify_machine as im
from spr3pin.studies.experiment import LoadCase
from spr3pin.studies.measurements import Measurements, measurements_csv, parse_measurements

HYBRID5 = Path(__file__).resolve().parents[2] / "machines" / "hybrid5"
LOADS = np.array([[1000.0, 0, 0, 0, 0, 0], [0, 1000.0, 0, 0, 0, 0], [0, 0, 1000.0, 0, 0, 0], [0, 0, 0, 100.0, 100.0, 100.0]])


@pytest.fixture(scope="module")
def h5():
    return cd.load(HYBRID5)


def _poses(m):
    c = m.workspace.centre
    return [as_pose(c + d, a) for d, a in (([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]), ([0.3, -0.2, 0.05], [0.1, 0.0, 1.0]),
                                              ([-0.25, 0.3, -0.08], [0.0, -0.1, 1.0]), ([0.1, 0.4, 0.1], [0.08, 0.08, 1.0]))]


def test_default_set_is_every_spring_block(h5):
    assert im.block_scale_names(h5) == [f"spring.{b.name}" for b in h5.blocks]


def test_jacobian_against_central_differences(h5):
    """d h / d theta (exact, unit-load shares) against central differences in theta of the whole forward model,
    including a group's scale and a mass (whose d h is zero: loads at the tool do not see masses)."""
    names = [*im.block_scale_names(h5)[:2], "spring.lumped/limb1", "spring.lumped/limb2.s_joint", "mass.platform"]
    prior = im.machine_prior(h5, names)
    poses = _poses(h5)[:2]
    rows = [p for p in poses for _ in LOADS]
    W = np.tile(LOADS, (len(poses), 1))
    model = im.MachineModel(h5, prior, rows)
    theta = np.log([0.9, 1.2, 1.3, 0.8, 1.0]) + prior.theta0
    H = model.jacobian(theta, W)
    for k in range(len(names)):
        e = np.zeros(len(names))
        e[k] = 1e-5
        fd = (model.predict(theta + e, W) - model.predict(theta - e, W)) / 2e-5
        scale = np.abs(H[..., k]).max()
        if names[k].startswith("mass."):
            assert scale == 0 and np.abs(fd).max() == 0
        else:
            assert np.abs(H[..., k] - fd).max() <= 1e-6 * scale, names[k]


def _synthetic(m, prior, true_theta, rng, noise=(0.5e-6, 1e-6)):
    rows = [p for p in _poses(m) for _ in LOADS]
    W = np.tile(LOADS, (4, 1))
    sd = np.tile([noise[0]] * 3 + [noise[1]] * 3, (len(rows), 1))
    y = im.MachineModel(m, prior, rows).predict(true_theta, W) + rng.normal(size=sd.shape) * sd
    axes = np.array([p.axis for p in rows])
    return Measurements(np.array([p.position for p in rows]), W, np.zeros(len(rows)), y, sd, tuple(range(2, len(rows) + 2)), axes)


def test_recovers_a_machine_whose_springs_differ_from_its_files(h5):
    """Truth: the seven block scales at 0.8 ... 1.4; 4 poses x 4 loads, noise 0.5 um / 1 urad. Every fitted
    scale within 3 posterior sigmas of the truth (seeded), chi2 near its dof, the fitted machine carries the fit."""
    names = im.block_scale_names(h5)
    prior = im.machine_prior(h5, names)
    true = np.array([0.8, 1.2, 0.9, 1.3, 1.1, 1.4, 1.0])
    meas = _synthetic(h5, prior, np.log(true), np.random.default_rng(3))
    f = im.fit_machine(h5, prior, meas)
    z = (f.theta - np.log(true)) / f.sd
    assert np.all(np.abs(z) < 3), z
    assert 0.5 < f.chi2 / f.dof < 1.6
    assert cp.values(f.params)["spring.lumped/limb2"] == pytest.approx(f.values[5], rel=1e-15)
    # predictions at other poses: bands shrink from the prior, the truth within 3 sigma
    other = [as_pose(h5.workspace.centre + [0.2, 0.2, 0.0]), as_pose(h5.workspace.centre + [-0.3, -0.1, -0.1], [0, 0.1, 1])]
    pred = im.predict_machine_gravity(h5, f, other)
    g_true, _ = im.MachineModel(h5, prior, other).gravity(np.log(true))
    assert np.all(pred.sd < pred.prior_sd)
    assert np.all(np.abs(pred.gravity - g_true) <= 3 * pred.sd)


def test_design_and_candidates(h5):
    names = im.block_scale_names(h5)
    prior = im.machine_prior(h5, names)
    cands = im.machine_candidates(h5, (LoadCase((1000.0, 0, 0, 0, 0, 0)), LoadCase((0, 0, 0, 0, 100.0, 0))), grid=(2, 3, 1))
    assert cands.size == 2 * (1 + 3) and np.allclose(cands.axes, h5.workspace.tool_axis)
    d = im.machine_design(h5, prior, cands, 3, rule=(2, 3, 1))
    assert d.plan.size == 3 and np.all(d.posterior_sd < d.prior_sd) and d.names == prior.names
    again = parse_measurements(measurements_csv(d.plan, with_values=False, with_sd=False), require_values=False)
    assert np.array_equal(again.axes, d.plan.axes) and np.array_equal(again.poses, d.plan.poses)


def test_refusals(h5):
    with pytest.raises(InputError, match="closest"):
        im.machine_prior(h5, ["spring.lumped/limbX"])
    with pytest.raises(InputError, match="not fitted"):
        im.machine_prior(h5, ["spring.lumped/limb1"], {"spring.lumped/limb2": 0.1})
    meas = parse_measurements("x,y,z,fx,fy,fz,mx,my,mz,dx,dy,dz,dthx,dthy,dthz,dm_L\n"
                              "0,-0.2,1.88,1000,0,0,0,0,0,1e-6,,,,,,5\n0,-0.2,1.88,0,1000,0,0,0,0,1e-6,,,,,,0\n")
    with pytest.raises(InputError, match="dm_L"):
        im.fit_machine(h5, im.machine_prior(h5, ["spring.lumped/limb1"]), meas)
    with pytest.raises(InputError, match="dm_L"):
        im.machine_candidates(h5, (LoadCase((0, 0, 0, 0, 0, 0), 5.0),))


@pytest.mark.parametrize("text, match", [
    ("x,y,z,ax,ay\n0,0,1,0,0\n", "give all three or none"),
    ("x,y,z,ax,ay,az\n0,0,1,0,0,0\n", "non-zero direction"),
    ("x,y,z,ax,ay,az\n0,0,1,0,,1\n", "column ay"),
    ("x,y,z,ax,ay,az\n0,0,1,nan,0,1\n", "column ax"),
])
def test_axis_columns_are_checked(text, match):
    from spr3pin.studies.measurements import parse_pose_rows

    with pytest.raises(InputError, match=match):
        parse_pose_rows(text)
