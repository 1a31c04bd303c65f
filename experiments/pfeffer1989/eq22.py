"""Pfeffer, Khatib & Hake 1989 eq (22), the ZOH of eqs (20)/(21) at T = 2 ms from Table II, as JSON:
``eq22.json`` (one row per coefficient: case, label, paper, ours, rel_residual) in --out, from
``torque_servo.design.reproduce_eq22`` (the table ``python -m torque_servo.design`` prints first).

    .venv/bin/python -m experiments.pfeffer1989.eq22 [--out DIR]
"""
from __future__ import annotations

import json

from force_graph import progress
from experiments.common.output import out_only
from torque_servo.design import format_eq22_table, reproduce_eq22


def main(argv=None) -> int:
    out = out_only(argv, __doc__, "pfeffer1989", "eq22")
    matches = reproduce_eq22()
    print(format_eq22_table(matches))
    rows = [{"case": r.case, "label": r.label, "paper": r.paper, "ours": r.ours, "rel_residual": r.rel_residual}
            for r in matches]
    f = out / "eq22.json"
    f.write_text(json.dumps({"source": "torque_servo.design.reproduce_eq22()", "rows": rows}, indent=1))
    progress.done([f])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
