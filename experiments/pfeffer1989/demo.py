"""``make demo-fig9``: Pfeffer, Khatib & Hake 1989's Fig 9 square-wave torque test through the graph.

Starts sim_plant (the joint-3 rig, link free), torque_servo, a square-wave commander and
``fgraph bag record`` as separate processes in lockstep, once with eq (23) as printed and once with
our redesign; prints paper / in-process / graph side by side.  Everything it writes (bag, plot,
metrics.json) goes to ``--out`` (default ``out/pfeffer1989/fig9_graph/``, ignored by git).
See ``experiments.pfeffer1989.fig9_graph`` for the synchronisation.
"""
from __future__ import annotations

import sys
import time

from experiments.pfeffer1989 import fig9_graph


def main(argv=None) -> int:
    t0 = time.monotonic()
    rc = fig9_graph.main(argv)
    print(f"demo finished in {time.monotonic() - t0:.1f} s wall", file=sys.stderr)  # stdout ends with the outputs
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
