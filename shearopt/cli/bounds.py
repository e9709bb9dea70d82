"""``shearopt bounds``: the paper's sufficient conditions (17)-(18)."""

from __future__ import annotations

import argparse
from typing import Any

from . import options as o

HELP = "the paper's sufficient conditions (17)-(18) at one gain point"


def add(sub: Any) -> None:
    p = sub.add_parser("bounds", help=HELP, description=HELP + ".")
    o.add_arm(p)
    o.add_gains(p)
    o.add_output(p)
    p.set_defaults(func=run)


def run(ns: argparse.Namespace) -> int:
    from ..bounds import paper_bounds

    params, gains = o.params_of(ns), o.gains_of(ns)
    rep = paper_bounds(params, gains)
    if ns.json:
        print(o.dumps(rep.to_dict(), indent=2))
        return 0
    print(f"paper conditions (17)-(18) at k={gains.k:g}, k1={gains.k1:g}, k2={gains.k2:g}")
    print(
        f"{'lambda1 [rad^2/s^2]':>22} {'k2 < [V/(m s)]':>16} {'k1 > [V/m]':>12} {'k1 < [V/m]':>12} holds"
    )
    for name, chk in (("computed", rep.computed), ("quoted", rep.quoted)):
        print(
            f"{chk.lambda1:14.6g} {name:>8} {chk.k2_max:16.6g} {chk.k1_min:12.4g} {chk.k1_max:12.6g} {chk.holds}"
        )
    print(
        f"computed lambda1 / quoted 246.74 = {rep.lambda1_ratio:.4f} (the quoted value is 25 pi^2)"
    )
    return 0
