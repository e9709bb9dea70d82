"""``shearopt validate``: a verdict, with numbers, on each claim of the paper."""

from __future__ import annotations

import argparse
from typing import Any

from . import options as o

HELP = "a verdict, with numbers, on each claim of the paper (its parameters are fixed)"


def add(sub: Any) -> None:
    p = sub.add_parser("validate", help=HELP, description=HELP + ".")
    p.add_argument("--quick", action="store_true", help="smaller scans")
    o.add_output(p)
    p.set_defaults(func=run)


def run(ns: argparse.Namespace) -> int:
    from ..validate import claims

    cl = claims(quick=ns.quick)
    if ns.json:
        print(o.dumps([c.to_dict() for c in cl], indent=1))
        return 0
    for c in cl:
        print(f"{c.number}. {c.claim} [{c.where}]")
        print(f"   verdict: {c.verdict.upper()}")
        print(f"   how: {c.how}")
        print(f"   numbers: {c.summary}")
    return 0
