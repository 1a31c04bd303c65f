"""Impact control at 0.5 m/s through the graph for a range of K_fi (issue 31, Volpe & Khosla Fig 15).

    .venv/bin/python bench/impact_gains.py [--kfi 22.5 15 12 10 5]

Each value runs ``experiments.volpe_khosla1993.graph_comparison``'s "impact -> I" case (every node a
process, lockstep, 1.5 s) with that TaskSpec k_f,i and prints the bounces after the first contact, the
lowest true contact force after its first 50 ms and the mean error after 0.8 s.  Never asserts.
"""
from __future__ import annotations

import argparse
import sys

from experiments.volpe_khosla1993 import graph_comparison as gc
from experiments.volpe_khosla1993.comparison import impact_metrics
from force_graph import dds_config


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kfi", type=float, nargs="+", default=[22.5, 15.0, 12.0, 10.0, 5.0])
    a = ap.parse_args(argv)
    domain = dds_config.free_domain_id(150, 40)
    strategy, ctrl, _, what = gc.CASES["impact -> I"]
    print("K_fi [1/s]  bounces  lowest force after 50 ms [N]  error after 0.8 s [N]")
    for kfi in a.kfi:
        gc.CASES["impact -> I (bench)"] = (strategy, ctrl, {"kf_i": kfi}, what)
        tr = gc.run_case("impact -> I (bench)", "impact", gc.QUICK_IMPACT_S, domain_id=domain)
        m = impact_metrics(tr)
        tc = tr["t"] - tr["first_contact_t"]
        print(f"{kfi:10.1f}  {m['bounces']:7d}  {float(tr['f_true'][tc > 0.05].min()):28.2f}  "
              f"{m['final_error']:21.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
