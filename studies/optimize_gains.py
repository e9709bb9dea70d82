"""Gain design for the 8 ms loop: paper gains vs optimized vs optimized with a shaped
reference, across scenarios (nominal, payload 0.5, damping 0.5 %), re-simulated in
the design model, the finer model (N doubled) and the FEM (continuous) model.

    python studies/optimize_gains.py [--quick] [--out results]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from shearopt import Gains
from shearopt._atomic import atomic_write_text
from shearopt.cache import cached_json
from shearopt.optimize import (
    DEFAULT_PARAMS,
    DesignSpec,
    GainDesign,
    design_metrics,
    optimize_gains,
    shape_reference,
)
from shearopt.references import SetPoint


def compute(quick: bool) -> dict[str, object]:
    n = 12
    # a robust design: nominal, a 20 % payload and a less damped arm (0.75 %), with the tip
    # overshoot bound relaxed to 5 % (2 % is infeasible with the payload within 3 s)
    scen = [{}] if quick else [{}, {"payload_ratio": 0.2}, {"damping_ratio": 0.0075}]
    spec = DesignSpec() if quick else DesignSpec(tip_overshoot=0.05, t_final=3.0)
    des = optimize_gains(
        DEFAULT_PARAMS,
        spec=spec,
        n_modes=n,
        scenarios=scen,
        grid=5,
        starts=2 if quick else 3,
    )
    rows = []
    shaped = shape_reference(DEFAULT_PARAMS, des.gains, n_modes=n, spec=spec, scenarios=scen)
    for i, sc in enumerate(des.scenarios):
        for name, g, ref in (
            ("paper", Gains.paper_set_point(), SetPoint(0.1)),
            ("optimized", des.gains, SetPoint(0.1)),
            ("optimized+shaped", des.gains, shaped["reference"]),
        ):
            for model_n in (n, 2 * n):
                m = design_metrics(sc, g, ref, spec, 0.008, model_n)
                rows.append({"scenario": scen[i], "design": name, "n_modes": model_n, **m})
            n_el = 32 if quick else 48
            m = design_metrics(sc, g, ref, spec, 0.008, n, fem_elements=n_el)
            rows.append({"scenario": scen[i], "design": name, "n_modes": f"FEM {n_el}", **m})
    return {
        "design": json.loads(des.to_json()),
        "rows": rows,
        "shaped_lp_settling_s": shaped["settling_index_time_s"],
        "velocity_limited_bound_s": shaped["velocity_limited_bound_s"],
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    res = cached_json(
        out / "cache", "optimize_gains", {"quick": ns.quick, "v": 1}, lambda: compute(ns.quick)
    )
    out.mkdir(parents=True, exist_ok=True)
    des = GainDesign.from_json(json.dumps(res["design"]))
    atomic_write_text(out / "design.json", des.to_json())
    lines = [
        "| scenario | design | N | tip settling [s] | cart settling [s] | tip os [%] | cart os [%] | peak V | rho |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["rows"]:
        lines.append(
            f"| {r['scenario']} | {r['design']} | {r['n_modes']} | {r['tip_settling_s']:.3f} | "
            f"{r['cart_settling_s']:.3f} | {r['tip_overshoot_pct']:.2f} | {r['cart_overshoot_pct']:.2f} | "
            f"{r['peak_voltage_V']:.2f} | {r['spectral_radius']:.6f} |"
        )
    lines.append(f"\nvelocity-limited minimum move time: {res['velocity_limited_bound_s']:.3f} s")
    atomic_write_text(out / "optimize_gains.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
