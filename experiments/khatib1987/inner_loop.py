"""With and without the joint-torque inner loop (Pfeffer, Khatib & Hake 1989's case for it), under
Khatib 1987 eq. (47): force and tracking errors of the hybrid task (hybrid.py), torque_servo's
closed loop vs the open loop U = gamma_d / (N k_m g_a).

    .venv/bin/python -m experiments.khatib1987.inner_loop [--out DIR]
"""
from __future__ import annotations

import argparse

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.common import write
from experiments.khatib1987.hybrid import run_case

KEYS = ("inner_loop", "force_rms_error_n", "force_max_error_n", "tracking_rms_error_m", "contact_kept")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "inner_loop")
    out = out_dir(ap.parse_args(argv).out)
    rows = [{k: r[k] for k in KEYS} for r in (run_case(True), run_case(False))]
    res = {"task": "press -10 N on base z, x follows 2 cm 1 Hz; 200 Hz servo, 100 Hz coefficients", "rows": rows}
    write(out, "inner_loop", res)
    for r in rows:
        print(r)
    progress.done([out])
    return res


if __name__ == "__main__":
    main()
