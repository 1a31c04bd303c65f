"""Why a tip contact makes the PUMA wrist's free-link torque loops unstable (issue 31).  Never asserts.

    .venv/bin/python bench/wrist_contact_damping.py [--rate 500]

While the tool tip sticks on a surface (friction below its regularisation speed, mu F_n / v_eps), joints
whose axes cross the tool see extra link damping c_t l^2.  Per joint of ``torque_servo.full_arm`` and
link-damping factor (f_3 = factor x f_l, eq (19) at the nominal link inertia): the largest closed-loop
|z| of the free-link design and of Pfeffer's eq (21) constrained design (< 1: stable).
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from torque_servo import full_arm as fa
from torque_servo.design import closed_loop_poles, discrete_plant

FACTORS = (1.0, 3.0, 10.0, 30.0, 100.0)
"""Link damping over the joint's own f_l [-]: at 10 N on the PUMA wrist the stuck tip adds ~13 x."""


def pole_radii(rate_hz: float, joint: int, which: str) -> list[float]:
    """max |z| of ``which`` ("free" or "constrained", eq (21) targets) for each of FACTORS."""
    d = fa.design_arm(rate_hz)[joint]
    coeffs = d.free.coeffs if which == "free" else fa.design_compensator(
        d.params, "constrained", rate_hz, d.free.delay_s, fa.CONSTRAINED_SPECS[rate_hz]).coeffs
    out = []
    for k in FACTORS:
        p = replace(d.params, f_3=d.params.f_3 * k)
        plant = discrete_plant(p, "free", 1.0 / rate_hz, d.free.delay_s, "full")
        out.append(float(np.max(np.abs(closed_loop_poles(plant, coeffs)))))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rate", type=float, default=500.0)
    a = ap.parse_args(argv)
    print(f"max |z| at link damping x {', '.join(f'{k:g}' for k in FACTORS)} (eq (19), {a.rate:g} Hz)")
    for j in range(fa.N_JOINTS):
        for which in ("free", "constrained"):
            print(f"joint {j + 1}  {which:11s} " + " ".join(f"{r:6.3f}" for r in pole_radii(a.rate, j, which)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
