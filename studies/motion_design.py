"""Motion design beyond three gains (issue 10): every method of ``design_motion`` on the
nominal arm, the robust shaped reference over a payload/damping/lag box, the standard
input-shaping sensitivity curve (first-mode frequency error -50 % .. +50 %), the payload
sensitivity, and the nominal-vs-worst settling trade-off with its Pareto front.

    python studies/motion_design.py [--quick] [--out results/motion_design]

Each design is cached as JSON under OUT/cache as soon as it is finished: an
interrupted run loses no finished design. Writes motion_design.md, motion_design.json,
sensitivity_frequency.png, sensitivity_payload.png, tradeoff.png and design_<name>.png.
--quick: the nominal methods only (no filter, no robust box), 11-point curves.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from shearopt._atomic import atomic_write_text
from shearopt.cache import cached_json
from shearopt.design.motion import design_motion
from shearopt.design.result import MotionDesign
from shearopt.design.tradeoff import sensitivity, tradeoff
from shearopt.plotting import plot_sensitivity, plot_tradeoff, save

BOX = {"payload_ratio": (0.0, 1.0), "damping_ratio": (0.0025, 0.02), "motor_lag": (0.0, 0.005)}


def _design(cache: Path, name: str, kwargs: dict[str, object], quick: bool) -> MotionDesign | str:
    """The design, or the reason it does not exist (the spec cannot be met)."""

    def compute() -> dict[str, object]:
        try:
            return {"design": json.loads(design_motion(quick=quick, **kwargs).to_json())}  # type: ignore[arg-type]
        except RuntimeError as exc:
            return {"infeasible": str(exc)}

    res = cached_json(
        cache, f"design-{name}", {"kwargs": repr(kwargs), "quick": quick, "v": 3}, compute
    )
    if "infeasible" in res:
        return str(res["infeasible"])
    return MotionDesign.from_json(json.dumps(res["design"]))


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results/motion_design")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = out / "cache"
    methods = ("gains", "zv", "zvd", "zvdd", "ei", "shaped") + (() if ns.quick else ("filter",))
    runs: dict[str, dict[str, object]] = {m: {"method": m} for m in methods}
    if not ns.quick:
        runs["shaped (robust box)"] = {"method": "shaped", "scenarios": BOX}
        runs["zv (box, own gains)"] = {"method": "zv", "scenarios": BOX}
    designs: dict[str, MotionDesign] = {}
    infeasible: dict[str, str] = {}
    rows = []
    todo = list(runs.items())
    while todo:
        name, kw = todo.pop(0)
        d = _design(cache, name.replace(" ", "_").replace("(", "").replace(")", ""), kw, ns.quick)
        if isinstance(d, str):
            infeasible[name] = d
            rows.append(f"| {name} | - | - | - | - | - | - | infeasible: {d} |")
            continue
        designs[name] = d
        if name == "shaped (robust box)":
            # the industry baseline on the same robust (stable everywhere) loop: shapers
            # for its nominal first mode, gains fixed; the tradeoff below gives their worst case
            todo[:0] = [
                (f"{m} (robust gains)", {"method": m, "gains": d.gains})
                for m in ("zv", "zvd", "ei")
            ]
        d.plot(out / f"design_{name.replace(' ', '_').replace('(', '').replace(')', '')}.png")
        w, nom = d.worst, d.nominal
        n_sc = len(d.metrics) + len(d.check_metrics) + len(d.validation_metrics)
        fem = d.certificate["fem"][0].get("tip_settling_s", float("nan"))
        rows.append(
            f"| {name} | {nom['tip_settling_s']:.4f} | {fem:.4f} | {w['tip_settling_s']:.4f} | {n_sc} | "
            f"{w['tip_overshoot_pct']:.2f} | {w['peak_voltage_V']:.2f} | "
            f"certified: {d.certified}; {d.seconds:.1f} s |"
        )
    n = 11 if ns.quick else 41
    freq = sensitivity(designs, "frequency", np.linspace(-0.5, 0.5, n))
    pay = sensitivity(designs, "payload_ratio", np.linspace(0.0, 1.0, (n + 1) // 2))
    trade = tradeoff(designs, BOX, n_samples=10 if ns.quick else 40)
    save(plot_sensitivity(freq), out / "sensitivity_frequency.png")
    save(plot_sensitivity(pay), out / "sensitivity_payload.png")
    save(plot_tradeoff(trade), out / "tradeoff.png")

    def band(ds, key: str) -> str:  # the range of values where the spec still holds
        out_ = []
        for name in ds["design"].values:
            ok = ds["meets_spec"].sel(design=name).values
            v = ds["value"].values[ok]
            out_.append(f"{name}: {v.min():+.2f} .. {v.max():+.2f}" if v.size else f"{name}: none")
        return "; ".join(out_)

    lines = [
        "# Motion design (studies/motion_design.py" + (" --quick" if ns.quick else "") + ")",
        "",
        "| design | nominal tip settling [s] | in the FEM [s] | worst tip settling [s] | "
        "scenarios checked | worst tip overshoot [%] | worst peak V | notes |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        f"Robust box: {BOX} (tradeoff: center, corners and {trade.attrs['samples'] - 9} random points).",
        "",
        "| design | nominal [s] | worst over the box [s] | worst scenario | Pareto |",
        "|---|---|---|---|---|",
        *[
            f"| {n_} | {a:.4f} | {b:.4f} | {c} | {p} |"
            for n_, a, b, c, p in zip(
                trade["design"].values,
                trade["nominal_settling_s"].values,
                trade["worst_settling_s"].values,
                trade["worst_scenario"].values,
                trade["pareto"].values,
            )
        ],
        "",
        "Frequency errors e where the spec still holds (alpha x (1+e)^2): "
        + band(freq, "frequency"),
        "",
        "Payload ratios where the spec still holds: " + band(pay, "payload_ratio"),
        "",
    ]
    for name in freq["design"].values:
        bad = freq["value"].values[~freq["stable"].sel(design=name).values]
        if bad.size:
            lines.append(
                f"- {name}: the loop is unstable at frequency errors "
                + ", ".join(f"{v:+.3f}" for v in bad)
            )
    atomic_write_text(out / "motion_design.md", "\n".join(lines) + "\n")
    summary = {
        "designs": {
            k: {
                "nominal": v.nominal,
                "worst": v.worst,
                "certified": v.certified,
                "fem": v.certificate["fem"],
                "scenarios_checked": v.certificate["scenarios_checked"],
                "gains": v.gains.as_array(),
                "seconds": v.seconds,
                # a box design: the box met (a sub-box when the requested one is too large)
                "box": v.box,
                "box_scale": v.box_scale,
                "box_note": v.box_note,
            }
            for k, v in designs.items()
        },
        "infeasible": infeasible,
        "tradeoff": trade.to_dataframe().reset_index().to_dict(orient="records"),
        "unstable_frequency_errors": {
            str(n): [float(v) for v in freq["value"].values[~freq["stable"].sel(design=n).values]]
            for n in freq["design"].values
        },
        "unresolved_sensitivity_points": int((~freq["resolved"]).sum()),
    }
    atomic_write_text(out / "motion_design.json", json.dumps(summary, indent=1, default=str))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
