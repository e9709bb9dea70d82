"""``shearopt reproduce``: the paper's figures and the key studies -> report.md, index.html."""

from __future__ import annotations

import argparse
import os
from typing import Any

from . import options as o

HELP = "the paper's figures and key studies on its parameters -> report.md, index.html"


def add(sub: Any) -> None:
    p = sub.add_parser("reproduce", help=HELP, description=HELP + ".")
    p.add_argument("--quick", action="store_true", help="small settings (a smoke test)")
    p.add_argument(
        "--workers",
        type=o.integer("--workers", 1, 64),
        default=min(2, os.cpu_count() or 1),
        help="worker processes for the sections, at most 2 by default (1: serial)",
    )
    o.add_output(p, json_=False, out="shearopt-report", progress=True)
    p.set_defaults(func=run)


def run(ns: argparse.Namespace) -> int:
    from ..report import reproduce

    out = o.out_dir(ns.out)
    path = reproduce(out, quick=ns.quick, progress=not ns.no_progress, workers=ns.workers)
    print(
        f"wrote {path / 'report.md'}, {path / 'index.html'}, {path / 'numbers.json'} and the figures"
    )
    return 0
