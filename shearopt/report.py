"""``shearopt reproduce``: run the paper's figures and the key studies, write
``report.md`` and ``index.html`` (figures embedded) in one folder.

Each section is a function returning a :class:`Section` (spectrum, bounds, maps,
sampled-data, figures, optimization, FEM validation and claims). ``quick`` shrinks
every study to a smoke-test size.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import json
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__, validate
from ._atomic import atomic_path, atomic_write_text
from ._pool import explain_broken_pool, is_broken, process_pool, shutdown_pool
from .boundary import stability_boundary
from .bounds import bounds_hold, paper_bounds
from .convergence import modal_convergence
from .delay import delay_margin_map, high_frequency_gain
from .design import DEFAULT_PARAMS, DesignSpec, design_metrics, motion
from .design.metrics import radii
from .experiments import EXPERIMENT, IDEAL
from .figures import FIGURES
from .maps import MapConfig, compute_chunk, stability_map
from .model import ModalModel
from .modes import first_eigenvalue
from .params import ArmParams, Gains
from .plotting import map_caption, plot_map_slice, save
from .references import SetPoint
from .sampled import critical_damping, sampled_loop, scan_shear_gain
from .spectrum.exact import exact_spectrum

__all__ = ["reproduce", "Section"]

TITLE = "shearopt report: Luo, Kitamura and Guo, shear force feedback of flexible robot arms, reproduced"


@dataclass
class Section:
    title: str
    text: list[str] = field(default_factory=list)
    tables: list[tuple[list[str], list[list[str]]]] = field(default_factory=list)
    images: list[tuple[str, str]] = field(default_factory=list)  # (file name, caption)
    numbers: dict[str, Any] = field(default_factory=dict)


def _settle(x: Any, fmt: str = ".3f") -> str:
    """A settling time [s], or 'not settled' when the response did not settle within the
    simulated horizon (inf)."""
    if x is None or not np.isfinite(float(x)):
        return "not settled within the horizon"
    return format(float(x), fmt)


def _f(x: Any, fmt: str = ".4g") -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not np.isfinite(x):
        return str(x)  # 'inf', '-inf' or 'nan'
    return format(x, fmt)


def section_spectrum(out: Path, quick: bool) -> Section:

    p, g = ArmParams.paper(), Gains.paper_set_point()
    sp = exact_spectrum(p, g, omega_max=1e4)
    modal = ModalModel(p, 16).eigenvalues(g)
    rows = []
    for lam in sp.eigenvalues[sp.eigenvalues.imag >= 0]:
        near = modal[np.argmin(np.abs(modal - lam))]
        zeta = -lam.real / abs(lam)
        rows.append(
            [
                _f(lam.real, ".8g"),
                _f(lam.imag, ".8g"),
                _f(zeta, ".4f"),
                _f(abs(near - lam) / abs(lam), ".2e"),
            ]
        )
    s = Section("Closed-loop spectrum at the paper's gains (k = 0.85, k1 = 79.2, k2 = 0.5)")
    s.text.append(
        f"Exact eigenvalues of the PDE (16) with |Im| <= 1e4 rad/s from the characteristic "
        f"function; the argument principle counts {sp.counted} zeros in the search rectangle and "
        f"{sp.eigenvalues.size} were found. The last column compares the N = 16 modal model "
        "(residual form). The real eigenvalue near -5.7e4 1/s is the fast real root "
        "(asymptote -alpha^1.5 / (2 c^2 k^2)); the one at -0.0063 is the slow PI pole."
    )
    s.tables.append((["Re [1/s]", "Im [rad/s]", "zeta [-]", "N=16 rel. error"], rows))
    ns = (4, 8, 16) if quick else (4, 8, 16, 32, 64)
    for k in (0.85, 9.19):
        ct = modal_convergence(p, g.replace(k=k), ns=ns)
        s.tables.append(
            (
                [f"N (k = {k})", "plain series: max rel. error", "residual form: max rel. error"],
                ct.rows(),
            )
        )
        s.text.append(
            f"k = {k}: fitted order of the three lowest oscillatory eigenvalues: plain "
            f"{ct.order_plain:.2f}, residual form {ct.order_residual:.2f} (until round-off)."
        )
        s.numbers[f"order_k{k}"] = {"plain": ct.order_plain, "residual": ct.order_residual}
    s.numbers["fast_real"] = float(sp.real()[0])
    return s


def section_bounds(out: Path, quick: bool) -> Section:

    p = ArmParams.paper()
    rep = paper_bounds(p, Gains.paper_set_point())
    s = Section("The paper's sufficient conditions (17)-(18)")
    rows = []
    for name, chk in (("computed", rep.computed), ("quoted (paper)", rep.quoted)):
        rows.append(
            [
                name,
                _f(chk.lambda1, ".6g"),
                _f(chk.k2_max, ".6g"),
                _f(chk.k1_min, ".4g"),
                _f(chk.k1_max, ".6g"),
                str(chk.holds),
            ]
        )
    s.tables.append(
        (
            [
                "lambda1",
                "value [rad^2/s^2]",
                "k2 < [V/(m s)]",
                "k1 > [V/m]",
                "k1 < [V/m]",
                "paper gains inside",
            ],
            rows,
        )
    )
    s.text.append(
        f"lambda1 = alpha beta_1^4 = {rep.computed.lambda1:.2f} rad^2/s^2 for this arm; the "
        f"paper's 246.74 is 25 pi^2 and {rep.lambda1_ratio:.1f} times smaller."
    )
    rng = np.random.default_rng(0)
    n = 400 if quick else 4000
    k = 10 ** rng.uniform(-3, 1.7, n)
    if quick:
        # k rounded to the nearest of 64 log-spaced values: the tail law of the high
        # modes is then evaluated 64 times instead of at some 350 bin edges (0.33 s
        # instead of 1.2 s)
        k = np.logspace(-3, 1.7, 64)[np.rint((np.log10(k) + 3) / 4.7 * 63).astype(int)]
    k1 = 10 ** rng.uniform(-4, 4, n)
    k2 = 10 ** rng.uniform(-3, 5, n)
    g = np.stack([k, k1, k2], 1)
    st = compute_chunk(MapConfig(p, 16, True, None, False), g)["stable"]
    lines = []
    for name, lam in (("computed", first_eigenvalue(p)), ("quoted", 246.74)):
        inside = bounds_hold(p, k, k1, k2, lam)
        lines.append(
            [
                name,
                str(int(inside.sum())),
                _f(100 * st[inside].mean() if inside.any() else float("nan"), ".1f"),
                str(int((~inside).sum())),
                _f(100 * st[~inside].mean(), ".1f"),
            ]
        )
        s.numbers[f"share_stable_outside_{name}"] = float(st[~inside].mean())
    s.tables.append(
        (
            ["lambda1", "points inside", "% stable inside", "points outside", "% stable outside"],
            lines,
        )
    )
    s.text.append(
        f"{n} random gains, log-uniform: k in [1e-3, 50]"
        + (" (rounded to 64 log-spaced values)" if quick else "")
        + ", k1 in [1e-4, 1e4], k2 in [1e-3, 1e5]; "
        "continuous loop, N = 16. The exact boundary for k, k2 > 0 is k1 = c l k2 k / alpha "
        "(a quarter of (18)'s lower bound) until sqrt(c k2) nears the first mode; (18)'s upper "
        "bound is no boundary."
    )
    return s


def section_maps(out: Path, quick: bool) -> Section:

    p = ArmParams.paper()
    n = 21 if quick else 61
    s = Section("Stability maps")
    bd = stability_boundary(p, {"k2": 0.5}, ("k", "k1"), omega_max=2e3, n_omega=2000)
    ds = stability_map(
        p,
        k=np.linspace(-0.5, 20, n),
        k1=np.linspace(0, 0.08, n),
        k2=0.5,
        n_modes=16,
        progress=False,
        executor="serial",
    )
    g = Gains.paper_set_point()
    fig = plot_map_slice(
        ds, "k", "k1", var="zeta_min", boundary=bd, mark=g, mark_label="paper's gains"
    )
    cap = map_caption(
        fig,
        "Continuous loop near the exact boundary k1 = c l k2 k / alpha (the paper's gains lie "
        "above this window, k1 = 79.2 V/m: see the next map); colour: damping ratio of the least "
        "damped mode",
    )
    save(fig, out / "map_continuous.png")
    s.images.append(("map_continuous.png", cap))
    ds_op = stability_map(
        p,
        k=np.linspace(0.0, 2 * g.k, n),
        k1=np.linspace(0.0, 2 * g.k1, n),
        k2=g.k2,
        n_modes=16,
        progress=False,
        executor="serial",
    )
    fig = plot_map_slice(
        ds_op, "k", "k1", var="zeta_min", boundary=bd, mark=g, mark_label="paper's gains"
    )
    cap = map_caption(
        fig,
        "Continuous loop around the paper's gains (k and k1 from 0 to twice their values); "
        "colour: damping ratio of the least damped mode",
    )
    save(fig, out / "map_operating.png")
    s.images.append(("map_operating.png", cap))
    ds2 = stability_map(
        p.replace(damping_ratio=0.01),
        k=np.linspace(0, 3, n),
        k1=np.linspace(0, 400, n),
        k2=0.5,
        sample_time=0.008,
        n_modes=16,
        progress=False,
        executor="serial",
    )
    fig = plot_map_slice(ds2, "k", "k1", var="zeta_min", mark=g, mark_label="paper's gains")
    cap = map_caption(
        fig,
        "The 8 ms digital loop with 1 % modal damping (grey: not exponentially stable): stable "
        f"only below a critical shear gain; stable at {100 * float(ds2.stable.mean()):.0f} % of "
        "the points; colour: damping ratio of the least damped mode",
    )
    save(fig, out / "map_sampled.png")
    s.images.append(("map_sampled.png", cap))
    for data, name in ((ds, "map_continuous.nc"), (ds2, "map_sampled.nc")):
        with atomic_path(out / name) as tmp:
            data.to_netcdf(tmp)
    s.numbers["sampled_stable_share"] = float(ds2.stable.mean())
    return s


def section_sampled(out: Path, quick: bool) -> Section:

    base = ArmParams.paper()
    ns = (8, 16) if quick else (16, 32, 64)
    cases = [("point", 0.0, z) for z in ((0.0, 0.01) if quick else (0.0, 0.005, 0.01, 0.02))]
    if not quick:
        cases += [("gauges", 0.0, 0.01), ("point", 0.002, 0.01), ("point", 0.005, 0.01)]
    rows = []
    s = Section("The 8 ms digital controller: critical shear gain k*")
    for sensor, lag, zeta in cases:
        p = base.replace(sensor=sensor, motor_lag=lag, damping_ratio=zeta)
        row = [sensor, _f(1e3 * lag, "g"), _f(zeta, "g")]
        for n in ns:
            sc = scan_shear_gain(p, n_modes=n, k_max=6.0, n_grid=81 if quick else 241)
            row.append(
                "unstable for all k" if sc.critical_gain is None else _f(sc.critical_gain, ".4f")
            )

        rho, rho_v = radii(sampled_loop(p, n_modes=ns[-1]), Gains.paper_set_point(), None)
        row += [_f(rho, ".6f"), _f(rho_v, ".6f")]
        rows.append(row)
        s.numbers[f"{sensor}/{lag}/{zeta}"] = row[3:]
    s.tables.append(
        (
            ["sensor", "lag [ms]", "zeta"]
            + [f"k* N={n}" for n in ns]
            + [f"rho at k=0.85, N={ns[-1]} (all; the slow PI root)", "rho of the vibration modes"],
            rows,
        )
    )

    zrows = []
    for k in (0.85, 0.34):
        row = [f"{k:g}"]
        for n in ns:
            z = critical_damping(base, Gains(k, 79.2, 0.5), n_modes=n, tol=1e-5)
            row.append("-" if z is None else f"{100 * z:.3f} %")
            s.numbers[f"critical_damping_k{k}_N{n}"] = z
        zrows.append(row)
    s.tables.append((["k [V m^2]"] + [f"least damping for stability, N={n}" for n in ns], zrows))
    s.text.append(
        "Exact zero-order hold at T = 8 ms (measure at t_j, hold V), paper's PI gains. Without "
        "modal damping no k > 0 is stable and the spectral radius does not converge in N: the "
        "held voltage steps the cart velocity, and the undamped modes above the Nyquist "
        "frequency (392.7 rad/s; the second mode is at 544 rad/s) alias. With damping, k* "
        "converges in N; the paper's k = 0.85 needs about 0.7 % damping or more."
    )
    return s


def section_figures(out: Path, quick: bool) -> Section:

    s = Section("The paper's experiments (Figures 6-10)")
    s.text.append(f"Experiment model: {EXPERIMENT.description}. Ideal model: {IDEAL.description}.")
    cache: dict[str, Any] = {}
    captions = {
        "fig6": "Fig. 6: shear sensor output, set point 100 mm (X; the model's Y axis is identical).",
        "fig7": "Fig. 7: moving distance of the cart: shear feedback leaves it almost unchanged.",
        "fig8": "Fig. 8: reference voltage.",
        "fig9": "Fig. 9: circle traces without (a) and with (b) shear feedback.",
        "fig10": "Fig. 10: trigonometric path with corners (astroid).",
    }
    rows = []
    for name, fn in FIGURES.items():
        nums = fn(out, cache)
        s.images.append((f"{name}.png", captions[name]))
        s.numbers[name] = nums
    sp = s.numbers["fig7"]
    for key in ("experiment/shear", "experiment/pi", "ideal/shear", "ideal/pi"):
        v = sp[key]
        rows.append(
            [
                key,
                _settle(v["cart_settling_s"]),
                _f(v["cart_overshoot_pct"], ".3f"),
                _settle(v["tip_settling_s"]),
                _f(1e3 * v["residual_tip_vibration_max_m"], ".3f"),
                _f(v["peak_voltage_V"], ".3f"),
            ]
        )
    s.tables.append(
        (
            [
                "set point run",
                "cart settling [s]",
                "cart overshoot [%]",
                "tip settling (2 %) [s]",
                "tip vibration after 1.5 s [mm]",
                "peak V [V]",
            ],
            rows,
        )
    )
    rows9 = []
    for key, v in s.numbers["fig9"].items():
        rows9.append(
            [
                key,
                _f(1e3 * v["tracking_after_3s_max_m"], ".3f"),
                _f(1e3 * v["tracking_after_3s_rms_m"], ".3f"),
            ]
        )
    s.tables.append((["circle run", "max tip error after 3 s [mm]", "RMS [mm]"], rows9))
    return s


def section_optimization(out: Path, quick: bool) -> Section:

    s = Section("Motion design for the 8 ms loop: gains, input shapers, shaped reference")
    spec = DesignSpec()
    p = DEFAULT_PARAMS
    methods = (
        ("gains", "zv", "shaped")
        if quick
        else ("gains", "zv", "zvd", "zvdd", "ei", "shaped", "filter")
    )
    paper = design_metrics(p, Gains.paper_set_point(), SetPoint(0.1), spec, 0.008, 12)
    rows = [
        [
            "paper gains (step)",
            "0.850, 79.2, 0.50",
            _settle(paper["tip_settling_s"], ".4f"),
            f"{paper['tip_overshoot_pct']:.2f}",
            f"{paper['peak_voltage_V']:.2f}",
            "-",
            "-",
        ]
    ]
    s.numbers["paper"] = paper
    designs: dict[str, Any] = {}
    for m in methods:
        fixed = (
            designs["gains"].gains if m not in ("gains", "filter") and "gains" in designs else None
        )
        # through the module: a caller (the tests) may replace it
        d = motion.design_motion(p, method=m, quick=quick, gains=fixed)
        designs[m] = d
        fem = d.certificate["fem"][0]
        g = d.gains
        rows.append(
            [
                m,
                f"{g.k:.3f}, {g.k1:.1f}, {g.k2:.2f}",
                _settle(d.nominal["tip_settling_s"], ".4f"),
                f"{d.nominal['tip_overshoot_pct']:.2f}",
                f"{d.nominal['peak_voltage_V']:.2f}",
                _settle(fem["tip_settling_s"], ".4f"),
                f"{d.certified} ({d.seconds:.1f} s)",
            ]
        )
        s.numbers[m] = {
            "nominal": d.nominal,
            "certificate_reasons": d.certificate["reasons"],
            "gains": g.as_array(),
            "seconds": d.seconds,
        }
    s.tables.append(
        (
            [
                "design",
                "k, k1, k2",
                "tip settling [s]",
                "tip overshoot [%]",
                "peak V [V]",
                "FEM tip settling [s]",
                "certified (design time)",
            ],
            rows,
        )
    )
    designs["shaped"].plot(out / "design_shaped.png")
    s.images.append(
        ("design_shaped.png", "The shaped reference on the optimized gains: tip, cart and voltage.")
    )
    vel = 0.1 / (p.servo_gain * spec.voltage_limit)
    s.text.append(
        f"Assumptions (not in the paper): {p.sensor} sensor, {100 * p.damping_ratio:g} % modal damping, "
        f"|V| <= {spec.voltage_limit:g} V, 2 % band, cart overshoot <= {100 * spec.cart_overshoot:g} %, "
        f"tip overshoot <= {100 * spec.tip_overshoot:g} %, spectral radius <= {spec.rho_max}; design "
        "model N = 12 modes, metrics re-derived at 2N and in the Hermite FEM (32 elements); "
        "certified = LMI at N and 2N, radius at 2N and the FEM loop meeting the spec. The shapers are "
        "designed on the 8 ms grid for the loop's dominant mode. The velocity-limited minimum move "
        f"time is {vel:.4f} s. Robust designs over a payload/damping/lag box: "
        "studies/motion_design.py."
    )
    return s


def section_delay(out: Path, quick: bool) -> Section:
    """Input delay: the small-delay verdict per drive and damping model (the
    high-frequency loop gain, Logemann-Rebarber-Weiss 1996) and the delay margin over a
    gain slice of the Kelvin-Voigt damped arm."""

    s = Section("Input delay: does stability survive a small delay? Delay margins")
    g = Gains.paper_set_point()
    base = ArmParams.paper()
    cases = [
        ("ideal servo", base),
        ("ideal servo, gauges", base.replace(sensor="gauges")),
        ("lag 2 ms", base.replace(motor_lag=0.002)),
        ("lag 2 ms, viscous 5 1/s", base.replace(motor_lag=0.002, viscous_damping=5.0)),
        ("Kelvin-Voigt 1e-4 s", base.replace(kelvin_voigt=1e-4)),
        (
            "torque drive 2 ms, Kelvin-Voigt 1e-4 s",
            base.replace(motor="torque", motor_lag=0.002, kelvin_voigt=1e-4),
        ),
    ]
    rows = []
    for name, p in cases:
        try:
            hf = high_frequency_gain(p, g)
        except ValueError as exc:
            rows.append([name, "-", "-", f"not supported: {exc}"])
            continue
        lim = hf["limsup"]
        robust = bool(np.isfinite(lim) and lim < 1.0)
        rows.append(
            [
                name,
                _f(float(lim), ".4g"),
                _f(float(hf["trend"]), ".3g"),
                "survives every small delay" if robust else "destroyed by arbitrarily small delays",
            ]
        )
        s.numbers[name] = {"limsup": float(lim), "trend": float(hf["trend"]), "robust": robust}
    s.tables.append(
        (
            [
                "loop (k = 0.85, k1 = 79.2, k2 = 0.5)",
                "limsup |L(i w)|",
                "trend of the peaks [-]",
                "small-delay verdict",
            ],
            rows,
        )
    )
    s.text.append(
        "'trend of the peaks' is the slope of log |L(i omega)| at its resonance peaks against "
        "log omega over the last decade evaluated: > 0.05 means the peaks grow (limsup = inf), "
        "< -0.3 that they decay like a power of omega (limsup = 0), in between they level off "
        "(limsup = the largest peak of that decade)."
    )
    s.text.append(
        "Criterion: a stable loop keeps its stability under every small enough input delay iff "
        "the high-frequency loop gain stays below 1 (Logemann, Rebarber and Weiss, SIAM J. Control "
        "Optim. 34(2), 1996; Datko, Lagnese and Polis 1986 for boundary-damped beams). Root tracking "
        "as tau_d -> 0 confirms each verdict in tests/test_delay.py; the root paths are drawn by "
        "studies/small_delay.py."
    )
    n = 4 if quick else 10
    q = base.replace(kelvin_voigt=1e-4)
    dm = delay_margin_map(q, np.linspace(0.05, 2.0, n), np.linspace(10.0, 200.0, n), 0.5)
    with np.errstate(divide="ignore"):
        shown = dm.assign(
            log10_delay_margin=np.log10(1e3 * dm["delay_margin"]), stable=dm["delay_margin"] > 0
        )
    shown["log10_delay_margin"].attrs["units"] = "log10 ms"
    for name, unit in (("k", "V m^2"), ("k1", "V/m"), ("k2", "V/(m s)")):
        shown[name].attrs["units"] = unit
    fig = plot_map_slice(
        shown,
        var="log10_delay_margin",
        mark=g,
        title="delay margin, Kelvin-Voigt eta = 1e-4 s, k2 = 0.5 (grey: tau* = 0)",
    )
    save(fig, out / "delay_margin.png")
    s.images.append(
        (
            "delay_margin.png",
            "Delay margin tau* (log10 of ms) over (k, k1) at k2 = 0.5, Kelvin-Voigt eta = 1e-4 s.",
        )
    )
    s.numbers["delay_margin_ms"] = {
        "min": float(dm["delay_margin"].min()) * 1e3,
        "max": float(dm["delay_margin"].max()) * 1e3,
    }
    return s


def section_validation(out: Path, quick: bool) -> Section:

    s = Section("Validation: the Hermite FEM and a verdict on every claim")
    fv = validate.fem_validation((8, 16, 32) if quick else (8, 16, 32, 64))
    rows = [
        [str(n), *[f"{e:.2e}" for e in errs]] for n, errs in zip(fv["n_elements"], fv["rel_errors"])
    ]
    s.tables.append((["elements", "mode 1 rel. error", "mode 2", "mode 3"], rows))
    s.text.append(
        f"FEM (cubic Hermite, no mode shapes) against the exact spectrum at the paper's gains: "
        f"fitted order {fv['order_mode3']:.2f} for mode 3; the FEM set-point response differs from "
        f"the modal one (N = 32) by at most {fv['max_tip_difference_m']:.2e} m at the tip."
    )
    cl = validate.claims(quick)  # through the module, as design_motion above
    s.tables.append(
        (
            ["#", "claim", "where", "how shearopt tests it", "verdict", "numbers"],
            validate.table_rows(cl),
        )
    )
    s.numbers = {"fem": fv, "claims": [c.to_dict() for c in cl]}
    return s


SECTIONS: list[tuple[str, Callable[[Path, bool], Section]]] = [
    ("spectrum", section_spectrum),
    ("bounds", section_bounds),
    ("maps", section_maps),
    ("sampled", section_sampled),
    ("figures", section_figures),
    ("optimization", section_optimization),
    ("delay", section_delay),
    ("validation", section_validation),
]


def _md(sections: list[Section], meta: dict[str, Any]) -> str:
    lines = [f"# {TITLE}", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items()]
    for s in sections:
        lines += ["", f"## {s.title}", ""]
        for t in s.text:
            lines += [t, ""]
        for head, rows in s.tables:
            lines.append("| " + " | ".join(head) + " |")
            lines.append("|" + "---|" * len(head))
            lines += ["| " + " | ".join(r) + " |" for r in rows]
            lines.append("")
        for img, cap in s.images:
            lines += [f"![{cap}]({img})", "", f"*{cap}*", ""]
    return "\n".join(lines) + "\n"


def _html(sections: list[Section], meta: dict[str, Any], out: Path) -> str:
    e = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>shearopt report</title>",
        "<style>body{font-family:sans-serif;max-width:1000px;margin:auto;padding:1em}"
        "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:2px 6px;"
        "font-size:0.9em}img{max-width:100%}figcaption{font-size:0.85em;color:#444}</style></head><body>",
        f"<h1>{e(TITLE)}</h1><ul>",
    ]
    parts += [f"<li><b>{e(str(k))}</b>: {e(str(v))}</li>" for k, v in meta.items()]
    parts.append("</ul>")
    for s in sections:
        parts.append(f"<h2>{e(s.title)}</h2>")
        parts += [f"<p>{e(t)}</p>" for t in s.text]
        for head, rows in s.tables:
            parts.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>")
            parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows]
            parts.append("</table>")
        for img, cap in s.images:
            data = base64.b64encode((out / img).read_bytes()).decode()
            parts.append(
                f"<figure><img src='data:image/png;base64,{data}' alt='{e(cap)}'>"
                f"<figcaption>{e(cap)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts)


def _run_section(name: str, out: Path, quick: bool) -> Section:
    """One section, timed (module level, so that a worker process can run it)."""
    fn = dict(SECTIONS)[name]
    ts = time.perf_counter()
    sec = fn(out, quick)
    sec.numbers["seconds"] = time.perf_counter() - ts
    return sec


#: The costliest sections first, so that two processes finish together (measured order,
#: full and quick runs; the first goes to the worker, which starts about 1 s late).
_COST_ORDER = ("optimization", "sampled", "validation", "maps", "delay", "figures", "bounds")
_COST_ORDER_QUICK = (
    "validation",
    "optimization",
    "figures",
    "maps",
    "delay",
    "bounds",
    "spectrum",
    "sampled",
)


def reproduce(
    out: str | Path = "shearopt-report",
    quick: bool = False,
    progress: bool = True,
    workers: int | None = None,
) -> Path:
    """Run every section, write report.md, index.html and numbers.json in ``out``.

    The sections are independent; with ``workers`` > 1 (default: up to 2, one per core)
    they run on that many processes: this one and ``workers - 1`` worker processes
    (which die with this process), the costliest first, each free process taking the
    next. The numbers are those of a serial run (``workers=1``, in this process)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    names = [name for name, _ in SECTIONS]
    import os

    n_work = min(2, os.cpu_count() or 1) if workers is None else int(workers)
    if n_work < 1:
        raise ValueError(f"workers must be >= 1 [-], got {workers!r}")
    from tqdm.auto import tqdm

    bar = tqdm(total=len(names), desc="reproduce", unit="section", disable=not progress)
    done: dict[str, Section] = {}
    if n_work == 1:
        for name in names:
            bar.set_postfix_str(name)
            done[name] = _run_section(name, out, quick)
            bar.update()
    else:
        import concurrent.futures as cf
        import threading

        from threadpoolctl import threadpool_limits

        # this process computes too (its imports and caches are warm): n_work - 1
        # workers; whichever process is free takes the costliest section still pending
        # (a worker's next section is submitted from its done-callback)
        order = _COST_ORDER_QUICK if quick else _COST_ORDER
        pending = sorted(names, key=lambda n: order.index(n) if n in order else 99)
        n_pool = n_work - 1
        pool = process_pool(n_pool, sharing=n_work)
        lock = threading.Lock()
        running: dict[cf.Future[Section], str] = {}

        def submit_next(_f: Any = None) -> None:
            with lock:
                if not pending or len([f for f in running if not f.done()]) >= n_pool:
                    return
                name = pending.pop(0)
                fut = pool.submit(_run_section, name, out, quick)
                running[fut] = name
            fut.add_done_callback(submit_next)

        def take() -> str | None:
            with lock:
                return pending.pop(0) if pending else None

        try:
            for _ in range(n_pool):
                submit_next()
            while (mine := take()) is not None:
                # the cores are shared with the workers: this process's share of BLAS
                with threadpool_limits(limits=max(1, (os.cpu_count() or 1) // n_work)):
                    done[mine] = _run_section(mine, out, quick)
                bar.set_postfix_str(mine)
                bar.update()
            while True:
                with lock:
                    waiting = [f for f in running if running[f] not in done]
                if not waiting:
                    break
                for f in cf.as_completed(waiting):
                    try:
                        done[running[f]] = f.result()
                    except Exception as exc:
                        if is_broken(exc):
                            raise explain_broken_pool(exc) from exc
                        raise
                    bar.set_postfix_str(running[f])
                    bar.update()
        finally:
            shutdown_pool(pool)
    bar.close()
    sections = [done[name] for name in names]
    meta = {
        "shearopt version": __version__,
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "mode": "quick" if quick else "full (paper defaults)",
        "run time [s]": f"{time.perf_counter() - t0:.1f}",
        "python": platform.python_version(),
        "paper parameters": json.dumps(ArmParams.paper().to_dict()),
    }
    atomic_write_text(out / "report.md", _md(sections, meta))
    atomic_write_text(out / "index.html", _html(sections, meta, out))
    atomic_write_text(
        out / "numbers.json",
        json.dumps({s.title: s.numbers for s in sections}, indent=1, default=str),
    )
    return out
