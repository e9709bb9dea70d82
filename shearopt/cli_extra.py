"""Sub-commands of the later pipeline stages: map (and those registered by other modules)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np


def parse_axis(text: str, name: str, unit: str) -> np.ndarray:
    """'start:stop:num' (linspace) or a comma list or one number."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            num = int(n)
            if num < 1:
                raise ValueError
            return np.linspace(float(a), float(b), num)
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(
            f"--{name} must be 'start:stop:num' or a comma list of numbers [{unit}], got {text!r}"
        ) from None


def _cmd_map(ns: argparse.Namespace, params_of: Any) -> int:
    from .boundary import stability_boundary
    from .maps import stability_map
    from .plotting import plot_map_slice, save

    params, _ = params_of(ns)
    k = parse_axis(ns.k_axis, "k", "V m^2")
    k1 = parse_axis(ns.k1_axis, "k1", "V m^-1")
    k2 = parse_axis(ns.k2_axis, "k2", "V m^-1 s^-1")
    t = None if ns.sampled is None else float(ns.sampled)
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    ds = stability_map(
        params,
        k=k,
        k1=k1,
        k2=k2,
        sample_time=t,
        n_modes=ns.n_modes,
        delay=ns.delay,
        store=ns.store,
        progress=not ns.no_progress,
        executor="serial" if ns.serial else None,
    )
    nc = out / "map.nc"
    ds.to_netcdf(nc)
    free = [d for d in ("k", "k1", "k2") if ds.sizes[d] > 1]
    png = None
    if len(free) >= 2:
        x, y = free[0], free[1]
        fixed = [d for d in ("k", "k1", "k2") if d not in (x, y)][0]
        bd = None
        if t is None and params.damping_ratio == 0 and ds.sizes[fixed] == 1:
            bd = stability_boundary(
                params, {fixed: float(ds[fixed].values[0])}, (x, y), omega_max=5e3, n_omega=4000
            )
        png = out / "map.png"
        save(plot_map_slice(ds, x, y, var=ns.var, boundary=bd), png)
    n_st = int(ds.stable.sum())
    print(f"{n_st} of {ds.stable.size} points stable; wrote {nc}" + (f" and {png}" if png else ""))
    return 0


def _cmd_reproduce(ns: argparse.Namespace) -> int:
    from .report import reproduce

    out = reproduce(ns.out, quick=ns.quick, progress=not ns.no_progress)
    print(f"wrote {out / 'report.md'} and {out / 'index.html'}")
    return 0


def _cmd_validate(ns: argparse.Namespace) -> int:
    import json

    from .validate import claims

    cl = claims(quick=ns.quick)
    if ns.json:
        print(json.dumps([c.to_dict() for c in cl], indent=1, default=float))
        return 0
    for c in cl:
        print(f"{c.number}. {c.claim} [{c.where}]")
        print(f"   verdict: {c.verdict.upper()}")
        print(f"   how: {c.how}")
        print(f"   numbers: {c.summary}")
    return 0


def _cmd_optimize(ns: argparse.Namespace) -> int:
    from .optimize import DEFAULT_PARAMS, DesignSpec, optimize_gains

    scen: list[dict[str, float]] = [{}]
    for mu in ns.payload or []:
        scen.append({"payload_ratio": float(mu)})
    for z in ns.damping or []:
        scen.append({"damping_ratio": float(z)})
    spec = DesignSpec(voltage_limit=ns.voltage_limit, rho_max=ns.rho_max)
    des = optimize_gains(
        DEFAULT_PARAMS,
        spec=spec,
        n_modes=ns.n_modes,
        scenarios=scen,
        grid=3 if ns.quick else 5,
        starts=2 if ns.quick else 3,
    )
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "design.json").write_text(des.to_json())
    from .plotting import plot_responses, save
    from .references import SetPoint
    from .simulate import simulate

    series = []
    for name, g in (("paper gains", None), ("optimized", des.gains)):
        from .params import Gains

        gg = g or Gains.paper_set_point()
        r = simulate(
            des.scenarios[0],
            gg,
            SetPoint(0.1),
            spec.t_final,
            sample_time=des.sample_time,
            n_modes=des.n_modes,
        )
        series.append({"t": r.t, "y": 1e3 * r.tip, "label": f"tip, {name}"})
    save(plot_responses(series, "tip [mm]", "set point 100 mm, 8 ms loop"), out / "design.png")
    g = des.gains
    print(
        f"k = {g.k:.4f} V m^2, k1 = {g.k1:.3f} V/m, k2 = {g.k2:.4f} V/(m s); worst tip settling "
        f"{des.tip_settling:.3f} s; certified: {all(c['certified'] for c in des.certificate)}; "
        f"wrote {out / 'design.json'} and {out / 'design.png'}"
    )
    return 0


def register(sub: Any, add_params: Any, params_of: Any) -> None:
    op = sub.add_parser("optimize", help="gains for the shortest tip settling at 8 ms, certified")
    op.add_argument("--n-modes", type=int, default=12)
    op.add_argument("--voltage-limit", type=float, default=10.0, help="|V| bound [V]")
    op.add_argument("--rho-max", type=float, default=0.9999, help="spectral radius bound [-]")
    op.add_argument("--payload", type=float, nargs="*", help="extra scenarios: payload ratios [-]")
    op.add_argument("--damping", type=float, nargs="*", help="extra scenarios: damping ratios [-]")
    op.add_argument("--out", default="shearopt-design")
    op.add_argument("--quick", action="store_true")
    op.set_defaults(func=_cmd_optimize)
    vp = sub.add_parser("validate", help="a verdict, with numbers, on each claim of the paper")
    vp.add_argument("--quick", action="store_true", help="smaller scans")
    vp.add_argument("--json", action="store_true")
    vp.set_defaults(func=_cmd_validate)
    rp = sub.add_parser(
        "reproduce", help="the paper's figures and key studies -> report.md, index.html"
    )
    rp.add_argument("--out", default="shearopt-report", help="output folder")
    rp.add_argument("--quick", action="store_true", help="small settings (under a minute)")
    rp.add_argument("--no-progress", action="store_true")
    rp.set_defaults(func=_cmd_reproduce)
    mp = sub.add_parser("map", help="stability map over (k, k1, k2), netCDF + PNG")
    add_params(mp)
    mp.add_argument("--k-axis", default="0:10:41", help="k axis 'start:stop:num' [V m^2]")
    mp.add_argument("--k1-axis", default="0:400:41", help="k1 axis [V/m]")
    mp.add_argument("--k2-axis", default="0.5", help="k2 axis [V/(m s)]")
    mp.add_argument(
        "--sampled",
        default=None,
        metavar="T",
        help="sample time [s] for the digital loop (default: continuous)",
    )
    mp.add_argument("--delay", action="store_true", help="one-sample computation delay")
    mp.add_argument("--n-modes", type=int, default=16)
    mp.add_argument("--var", default="zeta_min", help="colour: zeta_min | rate | omega_least")
    mp.add_argument("--store", default=None, help="zarr store for a resumable sweep")
    mp.add_argument("--out", default="shearopt-map", help="output folder")
    mp.add_argument("--serial", action="store_true", help="no worker processes")
    mp.add_argument("--no-progress", action="store_true")
    mp.set_defaults(func=lambda ns: _cmd_map(ns, params_of))
