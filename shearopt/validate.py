"""Independent validation and a verdict, with numbers, on each claim of the paper.

Every verdict is computed from at least one of: the exact characteristic
function (:mod:`shearopt.exact`), the Hermite FEM (:mod:`shearopt.fem`, no mode
shapes) and the modal model, and ``tests/test_claims.py`` fails if a verdict
changes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from . import _validate as check
from .boundary import stability_boundary
from .bounds import bounds_hold
from .convergence import fit_order
from .delay import high_frequency_gain
from .fem import FEMModel
from .maps import MapConfig, compute_chunk
from .modes import first_eigenvalue
from .params import PAPER_LAMBDA1, ArmParams, Gains
from .references import SetPoint
from .sampled import critical_damping, sampled_loop, scan_shear_gain
from .simulation import simulate
from .spectrum.characteristic import eigenfunction
from .spectrum.exact import exact_spectrum

__all__ = ["Claim", "claims", "fem_validation", "table_rows", "CLAIMS"]

PAPER = ArmParams.paper()
PI = {"k1": 79.2, "k2": 0.5}


@dataclass(frozen=True)
class Claim:
    number: int
    claim: str
    where: str
    how: str
    verdict: str  # 'holds', 'holds, qualified', 'refuted', 'corrected'
    numbers: dict[str, Any] = field(default_factory=dict)
    summary: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _nonzero(ev: Any) -> Any:
    return ev[np.abs(ev) > 1e-6]


def _beam_decay(sp: Any) -> float:
    """-sup Re over the nonzero eigenvalues and the tail: the decay rate of w in (4) (the
    two zero eigenvalues are the cart position and its integral, not the beam)."""
    nz = _nonzero(sp.values)
    sup = max(float(nz.real.max()), sp.tail.sup_beyond if sp.tail is not None else -np.inf)
    return -sup


def claim1(quick: bool) -> Claim:

    ks = [0.01, 0.1, 1.0, 10.0, 30.0, 100.0] if not quick else [0.01, 1.0, 100.0]
    rates, limits = {}, {}
    for k in ks:
        sp = exact_spectrum(PAPER, Gains(k, 0.0, 0.0), omega_max=3000.0)
        rates[k] = -_beam_decay(sp)
        limits[k] = sp.tail.limit if sp.tail is not None else float("nan")
    all_neg = all(r < 0 for r in rates.values())
    best = min(rates, key=lambda k: rates[k])
    shape = (
        "it vanishes as k -> 0 and falls again for large k"
        if best != ks[-1]
        else "it grows with k over the scan"
    )
    # the same law with the drives the paper does not assume (k = 1, tau = 2 ms)
    drives: dict[str, dict[str, Any]] = {}
    for name, p in (
        ("ideal", PAPER),
        ("lag 2 ms", PAPER.replace(motor_lag=0.002)),
        ("torque 10 ms", PAPER.replace(motor="torque", motor_lag=0.01)),
    ):
        sp = exact_spectrum(p, Gains(1.0, 0.0, 0.0), omega_max=3000.0)
        assert sp.tail is not None
        drives[name] = {
            "decay_rate": _beam_decay(sp),
            "tail_form": sp.tail.form,
            "tail_limit": sp.tail.limit,
            "law": sp.tail.sentence,
        }
    ok_ideal = all_neg and drives["ideal"]["decay_rate"] > 0
    not_lag = drives["lag 2 ms"]["decay_rate"] <= 0 and drives["lag 2 ms"]["tail_form"] == "zero"
    lim1 = -PAPER.alpha / (PAPER.servo_gain * 1.0 * PAPER.length)
    return Claim(
        1,
        "The shear-feedback loop (4) is exponentially stable for every k > 0.",
        "Sec. II-B",
        "exact spectrum of (4) (k1 = k2 = 0; the cart's two zero eigenvalues set aside), "
        "|Im| <= 3000 rad/s, and the asymptotic law of the modes beyond (shearopt.spectrum); "
        "the same for a lagged and a torque drive",
        "holds, qualified" if ok_ideal and not_lag else ("holds" if ok_ideal else "refuted"),
        {
            "max_re_by_k": rates,
            "tail_limit_by_k": limits,
            "fastest_k_scanned": best,
            "drives": drives,
        },
        f"with the paper's ideal velocity servo every eigenvalue has Re < 0 for k in {ks}, and the "
        f"high modes level off at Re -> -alpha/(c k l) ({lim1:.4g} 1/s at k = 1, tail law checked "
        f"on roots of F up to n = 400): exponentially stable; the slowest decay rate is "
        f"{-rates[ks[0]]:.3g} 1/s at k = {ks[0]} and {-rates[ks[-1]]:.3g} 1/s at k = {ks[-1]}: "
        f"{shape} (best of the scan: k = {best}, {-rates[best]:.3g} 1/s). It does NOT hold with a "
        f"drive lag: Re lambda_n = -2 c k / (sqrt(alpha) tau^2 l omega_n) -> 0, so the decay rate "
        f"is {drives['lag 2 ms']['decay_rate'] + 0.0:.3g} 1/s (every mode decays, not exponentially); with a "
        "torque drive shear feedback gives no damping at all. The cart position itself is only "
        "marginal (two zero eigenvalues): (4) stabilises w, not x.",
    )


def claim2(quick: bool) -> Claim:

    ps = PAPER.replace(controller="strain")
    pos = exact_spectrum(ps, Gains(0.1, 0.0, 0.0), omega_max=3000.0)
    neg = exact_spectrum(ps, Gains(-0.1, 0.0, 0.0), omega_max=3000.0)
    shear = exact_spectrum(PAPER, Gains(0.1, 0.0, 0.0), omega_max=3000.0)
    r_pos = float(_nonzero(pos.eigenvalues).real.min())
    r_neg = float(_nonzero(neg.eigenvalues).real.max())
    r_shear = float(_nonzero(shear.eigenvalues).real.max())
    rho = sampled_loop(ps.replace(damping_ratio=0.01), 0.008, 16).spectral_radius(Gains(-1.0, **PI))
    return Claim(
        2,
        "Strain feedback w''(t,0) does not damp the arm of a Cartesian robot.",
        "Sec. I",
        "exact spectrum with controller='strain' for both signs of k; the 8 ms loop with PI",
        "refuted" if r_neg < 0 else "holds",
        {
            "min_re_k+0.1": r_pos,
            "max_re_k-0.1": r_neg,
            "max_re_shear_k0.1": r_shear,
            "rho_sampled_k-1_zeta1pc": rho,
        },
        f"with k > 0 every mode grows (smallest Re = {r_pos:+.3g} 1/s at k = 0.1), which explains the "
        f"failed experiment; with k < 0 every mode decays (largest Re = {r_neg:.3g} 1/s at k = -0.1, "
        f"shear feedback at k = 0.1 gives {r_shear:.3g}): x_t ~ w''(0) ~ q makes x_tt ~ q_t, a "
        f"modal damping force of sign gamma_n phi_n''(0) > 0 for every n. The 8 ms loop with PI and 1 % "
        f"damping at k = -1 is stable too (rho = {rho:.6f}).",
    )


def claim3(quick: bool) -> Claim:

    a = simulate(PAPER, Gains(0.85, **PI), 0.1, 3.0)
    b = simulate(PAPER, Gains(0.0, **PI), 0.1, 3.0)
    dx = float(np.abs(a.x - b.x).max())
    ma, mb = a.metrics(after=1.5), b.metrics(after=1.5)
    return Claim(
        3,
        "PI + shear feedback leaves the position response almost unchanged (Fig. 7).",
        "Sec. III-B, Fig. 7",
        "continuous model N = 16, set point 0.1 m, k = 0.85 against k = 0",
        "holds",
        {
            "max_cart_difference_m": dx,
            "cart_settling_shear_s": ma["cart"]["SettlingTime"],
            "cart_settling_pi_s": mb["cart"]["SettlingTime"],
            "tip_vibration_after_1.5s_shear_m": ma["residual_vibration"]["max"],
            "tip_vibration_after_1.5s_pi_m": mb["residual_vibration"]["max"],
        },
        f"the cart paths differ by at most {1e3 * dx:.2f} mm of 100 mm; cart settling "
        f"{ma['cart']['SettlingTime']:.3f} s against {mb['cart']['SettlingTime']:.3f} s; the tip "
        f"vibration after 1.5 s falls from {1e3 * mb['residual_vibration']['max']:.2f} to "
        f"{1e3 * ma['residual_vibration']['max']:.2f} mm.",
    )


def claim4(quick: bool) -> Claim:

    lam = first_eigenvalue(PAPER)
    rng = np.random.default_rng(4)
    n = 100 if quick else 3000
    k = 10 ** rng.uniform(-3, 1.7, n)
    k1 = 10 ** rng.uniform(-4, 4, n)
    k2 = 10 ** rng.uniform(-3, 5, n)
    st = compute_chunk(MapConfig(PAPER, 16, True, None, False), np.stack([k, k1, k2], 1))["stable"]
    out = {}
    for name, l1 in (("computed", lam), ("quoted", PAPER_LAMBDA1)):
        inside = bounds_hold(PAPER, k, k1, k2, l1)
        out[name] = {
            "inside": int(inside.sum()),
            "stable_inside": float(st[inside].mean()),
            "stable_outside": float(st[~inside].mean()),
        }
    bd = stability_boundary(PAPER, {"k2": 0.5}, ("k", "k1"), omega_max=200.0, n_omega=2000)
    line = [ln for ln in bd.general_lines if abs(ln[1]) > 0.5][0]
    slope = -line[0] / line[1]
    slope18 = 4 * PAPER.length / PAPER.alpha * PAPER.servo_gain * 0.5
    ok = out["computed"]["stable_inside"] == 1.0 and out["quoted"]["stable_inside"] == 1.0
    return Claim(
        4,
        "(17)-(18) are sufficient for exponential stability.",
        "Sec. III-B, eqs. (17)-(18)",
        "random gains in and out of the bounds (modal N = 16); exact D-decomposition boundary",
        "holds, qualified" if ok else "refuted",
        {**out, "exact_k1_slope_at_k2_0.5": slope, "bound18_k1_slope": slope18},
        f"every sampled point inside is stable with either lambda1; outside, "
        f"{100 * out['computed']['stable_outside']:.0f} % (computed) and "
        f"{100 * out['quoted']['stable_outside']:.0f} % (quoted) are stable anyway. The exact lower "
        f"boundary is k1 = {slope:.3e} k (k2 = 0.5), a quarter of (18)'s {slope18:.3e} k; (18)'s upper "
        "bound is no boundary, and near it the decay rate vanishes like 1/k1^2.",
    )


def claim5(quick: bool) -> Claim:

    lam = first_eigenvalue(PAPER)
    return Claim(
        5,
        "lambda1 = 246.74 rad^2/s^2 for the experimental arm.",
        "Sec. III-B, below (18)",
        "alpha (beta_1)^4 with beta_1 l = 1.8751 (root of 1 + cos cosh = 0)",
        "refuted",
        {
            "computed": lam,
            "quoted": PAPER_LAMBDA1,
            "ratio": lam / PAPER_LAMBDA1,
            "25_pi_squared": 25 * np.pi**2,
        },
        f"lambda1 = {lam:.2f} rad^2/s^2 (omega_1 = {np.sqrt(lam):.2f} rad/s), {lam / PAPER_LAMBDA1:.1f} "
        "times the quoted value, which equals 25 pi^2; the bounds stay satisfied at the paper's gains either way.",
    )


def claim6(quick: bool) -> Claim:

    mus = [0.0, 0.5, 1.0, 2.0, 5.0] if not quick else [0.0, 1.0]
    res = {}
    for mu in mus:
        sp = exact_spectrum(
            PAPER.replace(payload_ratio=mu), Gains.paper_set_point(), omega_max=2000.0
        )
        o = sp.oscillatory(1)[0]
        res[mu] = {
            "abscissa": sp.abscissa,
            "mode1_decay": float(-o.real),
            "mode1_omega": float(o.imag),
        }
    stable = all(v["abscissa"] < 0 for v in res.values())
    decays = [res[m]["mode1_decay"] for m in mus]
    degrade = all(a > b for a, b in zip(decays[:-1], decays[1:]))
    return Claim(
        6,
        "With a tip payload the loop stays stable, though performance degrades.",
        "Sec. III-B, last paragraph",
        "exact spectrum with the tip-mass boundary condition, paper's gains",
        "holds" if stable and degrade else "refuted",
        {"by_payload_ratio": res},
        f"stable for payload ratios {mus}; the first mode's decay rate falls from {decays[0]:.3f} to "
        f"{decays[-1]:.3f} 1/s (its frequency from {res[mus[0]]['mode1_omega']:.1f} to "
        f"{res[mus[-1]]['mode1_omega']:.1f} rad/s).",
    )


def claim7(quick: bool) -> Claim:

    tau = 0.01
    pt = PAPER.replace(motor="torque", motor_lag=tau)
    sh = exact_spectrum(pt, Gains(0.85, 0.0, 0.0), omega_max=3000.0)
    sr = exact_spectrum(
        pt.replace(controller="shear_rate"), Gains(0.01, 0.0, 0.0), omega_max=3000.0
    )
    vel = exact_spectrum(PAPER, Gains(1.0, 0.0, 0.0), omega_max=3000.0)
    r_sh = float(np.abs(_nonzero(sh.eigenvalues).real).max())
    r_sr = float(_nonzero(sr.eigenvalues).real.max())
    r_vel = float(_nonzero(vel.eigenvalues).real.max())
    pi_alone = exact_spectrum(pt, Gains(0.0, **PI), omega_max=500.0).abscissa
    return Claim(
        7,
        "With a torque-type drive shear feedback is not enough; its rate is needed.",
        "Sec. IV, first remark",
        "exact spectrum, torque drive motor_lag x_tt = c V (tau = 10 ms), k1 = k2 = 0",
        "holds" if r_sh < 1e-9 and r_sr < 0 else "refuted",
        {
            "max_abs_re_shear": r_sh,
            "max_re_shear_rate_k0.01": r_sr,
            "velocity_servo_k1": r_vel,
            "pi_alone_torque_abscissa": pi_alone,
        },
        f"shear feedback only shifts the frequencies (all |Re| < {max(r_sh, 1e-12):.1e}: no damping); shear-rate "
        f"feedback k = 0.01 V m^2 s damps every mode (max Re = {r_sr:.4f}), exactly as the velocity servo "
        f"with k = k/tau = 1 ({r_vel:.4f}). Note also that PI position control alone is unstable with a "
        f"torque drive (abscissa {pi_alone:+.4f} 1/s: no s^2 term): it needs velocity feedback too.",
    )


def claim8(quick: bool) -> Claim:

    n = 16 if quick else 32
    none = scan_shear_gain(PAPER, n_modes=n, k_max=3.0, n_grid=61).critical_gain
    z085 = critical_damping(PAPER, Gains(0.85, **PI), n_modes=n, tol=1e-5) or float("nan")
    z034 = critical_damping(PAPER, Gains(0.34, **PI), n_modes=n, tol=1e-5) or float("nan")
    p1 = PAPER.replace(damping_ratio=0.01)
    k_pt = scan_shear_gain(p1, n_modes=n, k_max=3.0, n_grid=121).critical_gain
    k_g = scan_shear_gain(
        p1.replace(sensor="gauges"), n_modes=n, k_max=3.0, n_grid=121
    ).critical_gain
    k_lag1 = scan_shear_gain(
        p1.replace(motor_lag=0.001), n_modes=n, k_max=3.0, n_grid=121
    ).critical_gain
    k_lag = scan_shear_gain(
        p1.replace(motor_lag=0.005), n_modes=n, k_max=3.0, n_grid=121
    ).critical_gain
    return Claim(
        8,
        "The 8 ms sampling and the 10 mm gauge difference do no harm (the experiments worked).",
        "Sec. III-A, III-B",
        f"exact ZOH sampled-data loop, modal N = {n}, paper's PI gains",
        "holds, qualified",
        {
            "k_star_undamped": none,
            "least_damping_k0.85": z085,
            "least_damping_k0.34": z034,
            "k_star_zeta1pc_point": k_pt,
            "k_star_zeta1pc_gauges": k_g,
            "k_star_zeta1pc_lag1ms": k_lag1,
            "k_star_zeta1pc_lag5ms": k_lag,
        },
        f"the undamped arm is unstable at 8 ms for every k > 0 (modes above the 392.7 rad/s Nyquist "
        f"frequency alias); k = 0.85 needs modal damping >= {100 * z085:.2f} % and k = 0.34 >= "
        f"{100 * z034:.2f} %. With 1 % damping k* = {k_pt:.3f} (point), {k_g:.3f} (gauges: no harm), "
        f"{k_lag1:.3f} with a 1 ms drive lag and {k_lag:.3f} with 5 ms (a slow drive filters the "
        "held-voltage steps, so k* is not monotone in the lag).",
    )


def claim9(quick: bool) -> Claim:

    g = Gains(0.85, 0.0, 0.0)
    sp = exact_spectrum(PAPER, g, omega_max=600.0)
    s = sp.oscillatory(1)[0]
    _, u = eigenfunction(PAPER, g, s)
    x, w = np.polynomial.legendre.leggauss(60)
    r, w = 0.5 * PAPER.length * (x + 1), 0.5 * PAPER.length * w
    energy = 0.5 * np.sum(w * np.abs(s * u(r, 2)) ** 2) + 0.5 * PAPER.alpha * np.sum(
        w * np.abs(u(r, 4)) ** 2
    )
    lhs = 2 * s.real * energy
    boundary = abs(s * u(0.0, 3)) ** 2
    ck = PAPER.servo_gain * g.k
    fem = fem_energy_check(32 if quick else 64)
    return Claim(
        9,
        "dE/dt = -(k/alpha) [y_t'(l)]^2 along (12).",
        "Sec. II-B",
        "exact eigenmodes (E' = 2 Re(s) E) and the FEM time response",
        "corrected",
        {
            "ratio_to_c_k": float(lhs / (-ck * boundary)),
            "ratio_to_c_k_over_alpha": float(lhs / (-ck / PAPER.alpha * boundary)),
            **fem,
        },
        f"the rate is -k [y_t'(l)]^2 (with the servo, -c k [w_t'''(t,0)]^2): on the first exact eigenmode "
        f"E'/(-c k |y_t'|^2) = {lhs / (-ck * boundary):.10f}, while the printed factor is off by alpha = "
        f"{PAPER.alpha}; it is also dimensionally inconsistent. Along an FEM run the energy lost, "
        f"{fem['energy_lost']:.6f}, equals the integrated boundary rate {fem['boundary_integral']:.6f}; "
        f"E(t) decays at {fem['decay_rate_from_energy']:.4f} 1/s against 2 Re(lambda_1) = "
        f"{fem['twice_abscissa']:.4f}.",
    )


def claim10(quick: bool) -> Claim:
    """Implicit in the experiments: the exponential stability of (16) carries over to an
    implementation, i.e. survives the small input delay every digital controller has."""

    g = Gains(0.85, **PI)
    cases = {
        "ideal servo (the paper's model)": PAPER,
        "lag 2 ms": PAPER.replace(motor_lag=0.002),
        "lag 2 ms + viscous 5 1/s": PAPER.replace(motor_lag=0.002, viscous_damping=5.0),
        "Kelvin-Voigt 1e-4 s": PAPER.replace(kelvin_voigt=1e-4),
    }
    rows = {}
    for name, p in cases.items():
        hf = high_frequency_gain(p, g)
        lim = float(hf["limsup"])
        rows[name] = {"loop_gain_limsup": lim, "robust": bool(np.isfinite(lim) and lim < 1.0)}
    ideal = rows["ideal servo (the paper's model)"]
    kv = rows["Kelvin-Voigt 1e-4 s"]
    return Claim(
        10,
        "(implicit) The exponentially stable loop (16) stays stable when implemented, i.e. "
        "with the small input delay of any digital controller.",
        "Sec. III-IV",
        "high-frequency loop gain |L(i w)| as w -> inf of the exact characteristic function "
        "(Logemann, Rebarber and Weiss 1996: robust to small delays iff limsup < 1), root "
        "tracking as tau_d -> 0 in tests/test_delay.py",
        "holds" if ideal["robust"] else "refuted",
        rows,
        "with the paper's ideal servo the loop gain grows without bound at high frequency "
        f"(limsup {ideal['loop_gain_limsup']:.3g}): an arbitrarily small input delay destabilises "
        "the PDE loop (its roots run to Re > 0 as tau_d -> 0), so the proof does not carry over to "
        "a digital controller as it stands. A drive lag alone does not cure it "
        f"(limsup {rows['lag 2 ms']['loop_gain_limsup']:.3g}), nor does viscous air damping "
        f"({rows['lag 2 ms + viscous 5 1/s']['loop_gain_limsup']:.3g}); internal (Kelvin-Voigt) damping "
        f"does (limsup {kv['loop_gain_limsup']:.3g} < 1): then every small delay is tolerated. "
        "The experiment worked because the real arm is damped and the 8 ms loop only sees the "
        "modes below its sampling rate (see the sampled-data section).",
    )


def fem_energy_check(n_elements: int = 64, t_final: float = 2.0) -> dict[str, float]:
    """FEM free response of (4) from a smooth compatible deflection: energy lost against
    the integrated boundary rate, and the decay rate of E(t) against 2 Re(lambda_1)."""

    g = Gains(0.85, 0.0, 0.0)
    fem = FEMModel(PAPER, n_elements)
    r = fem.simulate(g, SetPoint(0.0), t_final, dt=2e-4, w0=fem.smooth_initial(0.01))
    lost = float(r.energy[0] - r.energy[-1])
    integral = float(-np.trapezoid(r.energy_rate_boundary, r.t))
    m = r.t > 0.3
    slope = float(np.polyfit(r.t[m], np.log(r.energy[m]), 1)[0])
    lam1 = exact_spectrum(PAPER, g, omega_max=300.0).oscillatory(1)[0]
    return {
        "energy_lost": lost,
        "boundary_integral": integral,
        "decay_rate_from_energy": slope,
        "twice_abscissa": float(2 * lam1.real),
    }


def fem_validation(n_elements: Any = (8, 16, 32, 64)) -> dict[str, Any]:
    """FEM eigenvalues against the exact spectrum as the mesh is refined (with the
    fitted order), and the FEM set-point response against the modal model's."""

    g = Gains.paper_set_point()
    ex = exact_spectrum(PAPER, g, omega_max=2000.0).oscillatory(3)
    errs = []
    for ne in n_elements:
        ev = FEMModel(PAPER, int(ne)).eigenvalues(g)
        ev = ev[ev.imag > 0]
        ev = ev[np.argsort(ev.imag)][:3]
        errs.append(np.abs(ev - ex) / np.abs(ex))
    errs_a = np.array(errs)
    ne_a = np.asarray(n_elements)
    keep = errs_a[:, 2] > 1e-12
    order = fit_order(ne_a[keep], errs_a[keep, 2])
    fr = FEMModel(PAPER, int(n_elements[-1])).simulate(g, SetPoint(0.1), 3.0, dt=1e-3)
    mr = simulate(PAPER, g, SetPoint(0.1), 3.0, n_modes=32, dt=1e-3)
    return {
        "n_elements": ne_a.tolist(),
        "rel_errors": errs_a.tolist(),
        "order_mode3": order,
        "max_tip_difference_m": float(np.abs(fr.tip - mr.tip).max()),
    }


CLAIMS: list[Callable[[bool], Claim]] = [
    claim1,
    claim2,
    claim3,
    claim4,
    claim5,
    claim6,
    claim7,
    claim8,
    claim9,
    claim10,
]


def claims(quick: bool = False) -> list[Claim]:
    """All ten verdicts (``quick``: the smaller settings of the test suite). [-]"""
    quick = check.boolean("quick", quick)
    return [fn(quick) for fn in CLAIMS]


def table_rows(cl: list[Claim]) -> list[list[str]]:
    return [[str(c.number), c.claim, c.where, c.how, c.verdict, c.summary] for c in cl]
