"""The wrist in contact, with and without its locked-link loops (issue 31; in process).  Never asserts.

    .venv/bin/python bench/contact_wrist.py [--seconds 2.0]

A -10 N press on sim_plant's 1e4 N/m plane through the two-level controller
(``experiments.khatib1987.inprocess.run``, the graph's laws and lockstep timing), with the tool pointing down
(the force experiments' posture) and horizontal (q_home: the press loads joint 5 through the tool's lever),
once with ``constrained_in_contact`` (the default: joints 4, 5 run feed-forward only in the force phase) and
once without.  After 1 s: per joint the share of periods with U at the +-10 V limit and the std of U, the
contact force's mean and std, and whether the contact held.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from experiments.khatib1987 import inprocess
from robot_models import PUMA560_QN, PUMA560_Q_TOOL_DOWN

POSTURES = {"tool down": PUMA560_Q_TOOL_DOWN, "tool horizontal": PUMA560_QN}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=2.0)
    a = ap.parse_args(argv)
    k0 = int(round(1.0 / inprocess.PERIOD))
    print(f"{'posture':16s} {'locked wrist':12s} {'share at +-10 V, joints 1-6':36s} {'U std [V], joints 1-6':36s} "
          "F mean / std [N]  contact held")
    for name, q0 in POSTURES.items():
        for locked in (True, False):
            r = inprocess.run(lambda t: -10.0 if t > 0.1 else 0.0, a.seconds, q0=np.asarray(q0, dtype=float),
                              constrained_in_contact=locked)
            u, late = r.u[k0:], r.t > 1.0
            sat = (np.abs(u) >= 10.0 - 1e-9).mean(axis=0)
            f = r.f_true[late]
            print(f"{name:16s} {str(locked):12s} {' '.join(f'{x:5.2f}' for x in sat):36s} "
                  f"{' '.join(f'{x:5.2f}' for x in u.std(axis=0)):36s} {f.mean():6.2f} / {f.std():5.3f}   "
                  f"{bool(r.in_contact[late].all())}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
