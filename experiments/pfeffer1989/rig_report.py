"""All rig experiments of Pfeffer, Khatib & Hake 1989 (Fig 9, Fig 10, rate/delay) in one report:
``results.txt``, ``metrics.json`` and the two plots.  ``make docs`` writes the committed reference
copy with ``--out docs/experiments/torque_servo``.

    .venv/bin/python -m experiments.pfeffer1989.rig_report [--out DIR]
"""
from __future__ import annotations

import argparse
import json

from force_graph import progress
from experiments.common.output import add_out_argument, out_dir
from experiments.pfeffer1989 import fig9, fig10, rate_delay


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_out_argument(ap, "pfeffer1989", "rig")
    out = out_dir(ap.parse_args(argv).out)
    f9, f10, rd = fig9.run_fig9(), fig10.run_fig10(), rate_delay.run_rate_delay()
    fig9.plot(f9, out / "fig9_square_wave.png")
    fig10.plot(f10, out / "fig10_tracking.png")
    text = "\n\n".join([fig9.text(f9), fig10.text(f10), rate_delay.text(rd)])
    print(text)
    (out / "results.txt").write_text(text + "\n")
    report = {"fig9": {k: v for k, v in f9.items() if k != "traces"},
              "fig10": {k: v for k, v in f10.items() if k != "traces"}, "rate_delay": rd}
    (out / "metrics.json").write_text(json.dumps(report, indent=2, default=float))
    progress.done([out])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
