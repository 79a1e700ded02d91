"""The MJCF twins in MuJoCo (the numbers of docs/urdf.md, "Simulating the MJCF twins").

    PYTHONPATH=. python scripts/mujoco_twin.py

Prints: for the MJCF twin (urdf/spr3.xml, servos on the actuators) the weld violation after 500 mj_step
and its largest value over 0.5 s under gravity at configuration (1), and how far the servos let P sag;
for the MJCF springs twin (spr3_lumped.xml) at configurations (1) and (2) the settled sag of P against
the lumped Pinocchio route's rigid-limb gravity twist $t,GP + $t,GL' (linear) and against the
geometrically non-linear equilibrium of the same lumped model (springtwin.rigid_limb_nonlinear), and the gap
at half and a quarter of the time step (the welds' softness falls as dt^2).
"""

from __future__ import annotations

import mujoco

from spr3pin.closedloop import writers as W
from spr3pin.paper.reproduce import configurations
from spr3pin.spr3 import robot as U
from spr3pin.spr3 import springtwin as T
from spr3pin.spr3.params import paper_params


def servo_twin(p) -> None:
    r = T.gravity_run(W.mjcf_text(U.build_robot(p)), 0.5, 500)
    dt = r.time / r.steps
    print(f"MJCF twin (timestep {dt:g} s, weld solref {W.WELD_SOLREF}, solimp {W.WELD_SOLIMP[:2]}), "
          f"gravity at configuration (1):")
    print(f"  weld violation after {r.at} mj_step ({r.at * dt:g} s): {r.violation_at[0]:.2e} m, {r.violation_at[1]:.2e} rad")
    print(f"  largest over {r.steps} steps ({r.time:g} s): {r.violation_max[0]:.2e} m, {r.violation_max[1]:.2e} rad")
    print(f"  P held by the PID servos (kp = {W.SERVO_KP:g} N/m, ki = {W.SERVO_KI:g} N/(m s)): moved after {r.at} steps by "
          f"({', '.join(f'{v * 1e3:+.3g}' for v in r.tool_displacement_at)}) mm, at the end by "
          f"({', '.join(f'{v * 1e3:+.3g}' for v in r.tool_displacement)}) mm, largest joint speed left {r.speed:.1e}")


def springs_twin(p) -> None:
    print("MJCF springs twin (spr3_lumped.xml) settled 1 s under gravity vs the lumped route $t,GP + $t,GL'"
          " (no self-weight term in either):")
    for name, pose in configurations(p).items():
        xml = T.files(p, pose)[f"{T.STEM}.xml"]
        s = T.settle(xml, 1.0)
        lin = T.rigid_limb_gravity(p, pose)
        lin2, nl = T.rigid_limb_nonlinear(p, pose)
        assert abs(lin2 - lin).max() < 1e-9 * abs(lin).max(), "the two linear rigid-limb routes disagree"
        def rel(a, b, k):
            return (a[k] - b[k]) / abs(b[k])
        print(f"  configuration ({name}) P = {pose.tolist()} m: MuJoCo dy = {s.twist[1] * 1e3:.5f} mm, "
              f"dthx = {s.twist[3] * 1e4:.5f}e-4 rad (speed left {s.speed:.0e}, welds {s.weld_violation[0]:.1e} m, "
              f"{s.weld_violation[1]:.1e} rad)")
        print(f"    lumped linear    dy = {lin[1] * 1e3:.5f} mm, dthx = {lin[3] * 1e4:.5f}e-4 rad; MuJoCo - linear: "
              f"dy {rel(s.twist, lin, 1):+.3%}, dthx {rel(s.twist, lin, 3):+.3%}")
        print(f"    lumped nonlinear dy = {nl[1] * 1e3:.5f} mm, dthx = {nl[3] * 1e4:.5f}e-4 rad; nonlinear - linear: "
              f"dy {rel(nl, lin, 1):+.4%}, dthx {rel(nl, lin, 3):+.4%}; MuJoCo - nonlinear: dy {rel(s.twist, nl, 1):+.3%}, "
              f"dthx {rel(s.twist, nl, 3):+.3%}")
        for f in (2, 4):
            dt = W.MJCF_TIMESTEP / f
            sf = T.settle(T.with_timestep(xml, dt), 1.0)
            print(f"    timestep {dt:g} s: MuJoCo - nonlinear dy {rel(sf.twist, nl, 1):+.3%}, dthx {rel(sf.twist, nl, 3):+.3%} "
                  f"(welds {sf.weld_violation[1]:.1e} rad)")


def main() -> None:
    p = paper_params()
    print(f"MuJoCo {mujoco.__version__}")
    servo_twin(p)
    springs_twin(p)


if __name__ == "__main__":
    main()
