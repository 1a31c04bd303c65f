"""Khatib 1987 two-level architecture: servo / coefficient rates 200/100 (COSMOS), 1000/100 and 1000/500 Hz,
force and tracking errors of the hybrid task (hybrid.py), joint-torque servo closed (500 Hz / 1 kHz).

    .venv/bin/python -m experiments.khatib1987.rates [--out DIR]
"""
from __future__ import annotations

import argparse

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.khatib1987.common import write
from experiments.khatib1987.hybrid import run_case

CASES = ((200.0, 100.0), (1000.0, 100.0), (1000.0, 500.0))
KEYS = ("servo_rate_hz", "coefficient_rate_hz", "plant_period_s", "force_rms_error_n", "force_max_error_n",
        "tracking_rms_error_m", "contact_kept")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_out_argument(ap, "khatib1987", "rates")
    out = out_dir(ap.parse_args(argv).out)
    rows = [{k: r[k] for k in KEYS} for r in (run_case(True, s, c) for s, c in CASES)]
    res = {"task": "press -10 N on base z, x follows 2 cm 1 Hz", "paper": "COSMOS: 200 Hz servo, 100 Hz dynamics",
           "rows": rows}
    write(out, "rates", res)
    for r in rows:
        print(r)
    progress.done([out])
    return res


if __name__ == "__main__":
    main()
