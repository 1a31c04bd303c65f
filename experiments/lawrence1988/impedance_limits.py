"""Lawrence 1988, achievable impedance under the PUMA's actuator limits: ``impedance_limits.cli`` (also
``fgraph impedance-limits``) with the experiments' output folder, out/lawrence1988/impedance_limits.

    .venv/bin/python -m experiments.lawrence1988.impedance_limits --joint 3 --zc k=2000,b=40 \\
        --freq 0.2:50:60 --amplitudes 50,100,200,400
"""
from __future__ import annotations

import sys

from experiments.common.output import DEFAULT_ROOT
from impedance_limits.cli import main as cli_main, parse_freq  # noqa: F401  (parse_freq: design_gear)


def main(argv=None) -> int:
    return cli_main(argv, default_out=DEFAULT_ROOT / "lawrence1988" / "impedance_limits")


if __name__ == "__main__":
    sys.exit(main())
