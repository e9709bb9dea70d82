"""Critical shear gain k* of the 8 ms digital loop, at the paper's PI gains.

k*(T, damping_ratio, sensor, motor_lag): the upper edge of the stable interval
of k that starts at small k > 0, from the exact ZOH discretization of the
modal model, for N = 16, 32, 64 to show convergence in N (or its absence).

    python studies/sampled_critical_gain.py [--quick] [--out results]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from shearopt import ArmParams, Gains
from shearopt._atomic import atomic_write_text
from shearopt.cache import cached_json
from shearopt.sampled import sampled_loop, scan_shear_gain

PAPER_K = 0.85


def compute(quick: bool) -> list[dict[str, object]]:
    base = ArmParams.paper()
    ns = (8, 16) if quick else (16, 32, 64)
    zetas = (0.0, 0.01) if quick else (0.0, 0.005, 0.01, 0.02)
    cases = [("point", 0.0), ("gauges", 0.0)] + (
        [] if quick else [("point", 0.002), ("point", 0.005)]
    )
    rows = []
    for sensor, lag in cases:
        for zeta in zetas:
            p = base.replace(sensor=sensor, motor_lag=lag, damping_ratio=zeta)
            row: dict[str, object] = {"sensor": sensor, "motor_lag": lag, "damping_ratio": zeta}
            for n in ns:
                scan = scan_shear_gain(
                    p, 79.2, 0.5, n_modes=n, k_max=6.0, n_grid=121 if quick else 241
                )
                rho = sampled_loop(p, n_modes=n).spectral_radius(Gains(PAPER_K, 79.2, 0.5))
                row[f"k_star_N{n}"] = scan.critical_gain
                row[f"rho_paper_N{n}"] = rho
            rows.append(row)
    return rows


def to_markdown(rows: list[dict[str, object]]) -> str:
    ns = sorted({int(k.split("N")[1]) for r in rows for k in r if k.startswith("k_star_N")})
    head = "| sensor | motor lag [ms] | zeta | " + " | ".join(f"k* N={n}" for n in ns)
    head += " | " + " | ".join(f"rho(k=0.85) N={n}" for n in ns) + " |"
    lines = [head, "|" + "---|" * (3 + 2 * len(ns))]
    for r in rows:
        ks = [r[f"k_star_N{n}"] for n in ns]
        rhos = [r[f"rho_paper_N{n}"] for n in ns]
        cells = ["unstable" if k is None else f"{k:.4f}" for k in ks]
        lines.append(
            f"| {r['sensor']} | {1e3 * float(r['motor_lag']):g} | {float(r['damping_ratio']):g} | "
            + " | ".join(cells)
            + " | "
            + " | ".join(f"{float(x):.6f}" for x in rhos)
            + " |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    rows = cached_json(
        out / "cache",
        "sampled_critical_gain",
        {"quick": ns.quick, "v": 1},
        lambda: compute(ns.quick),
    )
    md = to_markdown(rows)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "sampled_critical_gain.md", md + "\n")
    atomic_write_text(out / "sampled_critical_gain.json", json.dumps(rows, indent=1))
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
