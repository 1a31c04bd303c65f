"""Where experiment outputs go: ``--out DIR``, by default under the ignored ``out/`` folder."""
from __future__ import annotations

import argparse
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DEFAULT_ROOT = REPO / "out"
"""Ignored by git (.gitignore): nothing an experiment writes by default is tracked."""


def add_out_argument(parser: argparse.ArgumentParser, paper: str, figure: str = "") -> None:
    """``--out DIR`` with the default ``out/<paper>/<figure>``."""
    default = DEFAULT_ROOT / paper / figure if figure else DEFAULT_ROOT / paper
    parser.add_argument("--out", type=Path, default=default,
                        help=f"output folder (default: {default.relative_to(REPO)})")


def out_dir(path: Path) -> Path:
    """Create and return the output folder."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    return path


def out_only(argv, doc: str, paper: str, figure: str = "") -> Path:
    """A producer whose only option is ``--out``: parse ``argv`` (help from ``doc``'s first paragraph)
    and return the created output folder."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    add_out_argument(ap, paper, figure)
    return out_dir(ap.parse_args(argv).out)
