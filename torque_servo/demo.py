"""``make demo`` for now (force_graph issue 6 item 5): the Fig 9 square-wave test through the graph.

Starts sim_plant (Pfeffer's joint-3 rig, link free), torque_servo, a square-wave commander and
``fgraph bag record`` as separate processes in lockstep, once with eq (23) as printed and once with
our redesign; writes the bag to bags/torque_servo_square_wave/, the plot and metrics.json to
docs/experiments/torque_servo/graph/, and prints paper / in-process / graph side by side.
See ``torque_servo.graph_experiment`` for the synchronisation.
"""
from __future__ import annotations

import time

from torque_servo import graph_experiment


def main() -> int:
    t0 = time.monotonic()
    report = graph_experiment.main()
    ok = all(v for k, v in report["run"].items() if k.startswith("bag_matches"))
    print(f"demo finished in {time.monotonic() - t0:.1f} s wall; plots and metrics.json in "
          f"{graph_experiment.OUT_DIR.relative_to(graph_experiment.ROOT)}/")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
