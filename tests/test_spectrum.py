"""Trustworthy spectra (shearopt.spectrum): completeness of the exact spectrum against
brute force, the asymptotic laws of the high modes against roots of F, and the
resolution flags of the modal model and the FEM against the exact spectrum."""

import json
import math

import numpy as np
import pytest

from shearopt import ArmParams, Gains, ModalModel, exact_spectrum
from shearopt.fem import FEMModel
from shearopt.spectrum.asymptotics import chain, far_field_radius
from shearopt.spectrum.characteristic import F_scaled, Loop
from shearopt.spectrum.discrete import fem_spectrum, modal_spectrum
from shearopt.spectrum.exact import _newton

PAPER = ArmParams.paper()
G = Gains.paper_set_point()

CASES = {
    "paper": (PAPER, G),
    "negative_k": (PAPER, G.replace(k=-0.85)),
    "gauges": (PAPER.replace(sensor="gauges"), G),
    "gauges_k3": (PAPER.replace(sensor="gauges"), G.replace(k=3.0)),
    "strain": (PAPER.replace(controller="strain"), G.replace(k=0.5)),
    "lag": (PAPER.replace(motor_lag=0.002), G),
    "torque_rate": (
        PAPER.replace(motor="torque", motor_lag=0.01, controller="shear_rate"),
        G.replace(k=0.02),
    ),
    "payload": (PAPER.replace(payload_ratio=2.0), G),
    "viscous": (PAPER.replace(viscous_damping=3.0), G),
    "delay": (PAPER.replace(input_delay=1e-4, motor_lag=0.002), G),
    "other_arm": (ArmParams(alpha=20.0, length=1.1, servo_gain=0.3), Gains(4.0, 20.0, 2.0)),
}


def _sign_changes(loop, x):
    g, _ = F_scaled(loop, x.astype(complex))
    f = np.sign(g.real)
    return x[:-1][(f[1:] != f[:-1]) & (f[1:] != 0) & (f[:-1] != 0)]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_real_roots_equal_brute_force_scan(name):
    """exact_spectrum's real roots are exactly the sign changes of F along the real axis,
    scanned densely out to 100 times the proven radius (where the asymptotics say there
    is nothing); nothing lies beyond the radius."""
    p, g = CASES[name]
    sp = exact_spectrum(p, g, omega_max=5000.0)
    loop = Loop.of(p, g)
    R = sp.info["far_field"]["radius"]
    x = np.geomspace(1e-7, 100 * R, 200_000)
    scan = np.sort(np.concatenate([_sign_changes(loop, -x[::-1]), _sign_changes(loop, x)]))
    real = sp.real()
    real = real[real != 0]
    assert scan.size == real.size, (scan, real)
    # each sign change brackets a reported root (grid ratio 1 + 1.3e-4)
    assert np.allclose(scan, real, rtol=3e-4)
    assert np.all(np.abs(scan) < R)


def test_negative_gain_is_unstable_with_the_fast_positive_root():
    """k < 0: the dominant eigenvalue is a large positive real root, far right of the
    0.1.0 default window (0.1 omega_max + 10 = 1010 1/s), at the semi-infinite arm's
    asymptote alpha^1.5 / (2 c^2 k^2) (root impedance |U'''/U| = sqrt(2) beta^3)."""
    p, g = CASES["negative_k"]
    sp = exact_spectrum(p, g, omega_max=1e4)
    assert sp.verdict == "unstable"
    top = sp.values[np.argmax(sp.values.real)]
    assert top.imag == 0 and top.real > 1010
    asym = p.alpha**1.5 / (2 * (p.servo_gain * g.k) ** 2)
    assert top.real == pytest.approx(asym, rel=0.02)
    assert sp.abscissa == top.real


def test_gauge_roots_beyond_the_old_window():
    """With the gauges, real roots lie left of 0.1.0's default real_min (-1e5 at
    omega_max = 1e4); they are found, and F vanishes there."""
    p, g = CASES["gauges"]
    sp = exact_spectrum(p, g, omega_max=1e4)
    far = sp.real()[sp.real() < -1e5]
    assert far.size >= 1
    loop = Loop.of(p, g)
    gv, _ = F_scaled(loop, far.astype(complex))
    gn, _ = F_scaled(loop, (far * (1 + 1e-6)).astype(complex))
    assert np.all(np.abs(gv) < 1e-3 * np.abs(gn))


def _chain_roots(p, g, ns):
    """Roots of F itself near the chain predictions (Newton on the exact F)."""
    loop = Loop.of(p, g)
    roots, last = _newton(loop, chain(loop, ns), 1e-13)
    assert np.all(last < 1e-9 * np.abs(roots))
    return roots


def test_chain_predicts_the_roots_of_F():
    """The leading-order chain equation is exact up to terms of order e^{-beta_n l}
    (beta_n l ~ (n - 1/2) pi): measured against roots of F for n = 4..30."""
    ns = np.arange(4, 31)
    for name in ("paper", "gauges", "lag", "payload", "viscous"):
        p, g = CASES[name]
        pred = chain(Loop.of(p, g), ns)
        roots = _chain_roots(p, g, ns)
        err = np.abs(pred - roots) / np.abs(roots)
        bound = 10 * np.exp(-(ns - 0.5) * np.pi) + 1e-12
        assert np.all(err < bound), name


def test_ideal_servo_high_modes_level_off_at_minus_alpha_over_ckl():
    """Perturbation around the sliding-root modes (tan beta l = -1): Re lambda_n ->
    -alpha / (c k l) (derived in shearopt.spectrum.asymptotics.tail_law)."""
    limit = -PAPER.alpha / (PAPER.servo_gain * G.k * PAPER.length)
    roots = _chain_roots(PAPER, G, np.array([50, 100, 200, 400]))
    err = np.abs(roots.real - limit)
    assert err[-1] < 0.01 * abs(limit)
    assert np.all(np.diff(err) < 0)  # approaching the limit
    sp = exact_spectrum(PAPER, G, omega_max=2000.0)
    assert sp.tail.form == "constant" and sp.tail.limit == pytest.approx(limit, rel=1e-12)
    assert sp.decay_rate == pytest.approx(0.5 / 79.2, rel=0.01)  # the PI root decides
    assert sp.decay_rate == pytest.approx(0.0063186, rel=1e-4)


def test_lag_drive_high_modes_lose_their_damping():
    """tau s^2 + s + c k Z = 0 near the clamped modes: Re lambda_n =
    -2 c k / (sqrt(alpha) tau^2 l omega_n) -> 0, so sup Re = 0: every mode decays but
    the PDE loop is not exponentially stable. Checked on roots of F up to n = 200."""
    p, g = CASES["lag"]
    ns = np.array([20, 50, 100, 200])
    roots = _chain_roots(p, g, ns)
    pred = -2 * p.servo_gain * g.k / (math.sqrt(p.alpha) * p.motor_lag**2 * p.length * roots.imag)
    np.testing.assert_allclose(roots.real, pred, rtol=0.05)
    sp = exact_spectrum(p, g, omega_max=2000.0)
    assert sp.abscissa < 0  # every resolved mode decays
    assert sp.decay_rate == 0.0 and not sp.exponentially_stable
    assert sp.verdict == "not exponentially stable"
    ms = modal_spectrum(ModalModel(p, 16), g)
    assert ms.verdict == "not exponentially stable"  # not the truncation's rate


@pytest.mark.slow
def test_modal_resolved_values_are_exact_roots():
    """Every value the modal model (N = 32) calls resolved is within 1e-6 of an exact
    root (inside the exact search window); the residual mode's spurious fast real
    value of the strain controller is not resolved."""
    for name in ("paper", "gauges", "strain", "lag", "payload", "viscous"):
        p, g = CASES[name]
        ex = exact_spectrum(p, g, omega_max=3e4)
        sp = modal_spectrum(ModalModel(p, 32), g)
        inside = (np.abs(sp.values.imag) < 2.9e4) & (np.abs(sp.values.real) < 0.9 * ex.region[1])
        vals = sp.values[sp.resolved & inside]
        d = np.array([np.min(np.abs(ex.values - v)) / max(abs(v), 1e-9) for v in vals])
        assert d.max() < 1e-6, name
        assert sp.verdict == ex.verdict, name
        # every exact root inside the resolved modal range is reproduced
        top = np.abs(vals.imag).max()
        for r in ex.values[(np.abs(ex.values.imag) < top) & (np.abs(ex.values) < 1e4)]:
            assert np.min(np.abs(sp.values[sp.resolved] - r)) < 1e-6 * max(abs(r), 1), (name, r)
    # The paper's loop at N = 32: the residual mode's spurious real value lies beyond the
    # proven far-field radius (no PDE eigenvalue there), the fast real root is off by
    # about 1e-4; neither may be reported resolved.
    sp = modal_spectrum(ModalModel(PAPER, 32), G)
    ex = exact_spectrum(PAPER, G, omega_max=3e4)
    strip = np.abs(sp.values.imag) < 3e4
    beyond = strip & (np.abs(sp.values.real) > ex.info["far_field"]["radius"])
    near = np.array([np.min(np.abs(ex.values - v)) <= 1e-6 * abs(v) for v in sp.values])
    wrong = strip & ~beyond & ~near
    assert beyond.any() and wrong.any()
    assert not sp.resolved[beyond].any() and not sp.resolved[wrong].any()


@pytest.mark.slow
def test_fem_top_modes_unresolved_low_modes_exact():
    """FEM 64 elements: the top mesh pairs (Re ~ 0 at Im ~ 6e6, round-off signs) are
    not resolved; the resolved values are exact roots to 1e-6; the verdict is exact."""
    for name in ("paper", "lag", "viscous"):
        p, g = CASES[name]
        sp = fem_spectrum(FEMModel(p, 64), g)
        top = np.argsort(-np.abs(sp.values.imag))[:4]
        assert not np.any(sp.resolved[top])
        ex = exact_spectrum(p, g, omega_max=3e4)
        vals = sp.values[sp.resolved & (np.abs(sp.values.imag) < 2.9e4)]
        d = np.array([np.min(np.abs(ex.values - v)) / max(abs(v), 1e-9) for v in vals])
        assert vals.size >= 6 and d.max() < 1e-6, name
        assert sp.verdict == ex.verdict, name


@pytest.mark.slow
def test_slow_roots_to_1e11():
    """The slow PI roots (-0.0063 and -7.35 1/s) from matrices of norm 1e10-1e14, to 1e-11
    relative against the exact spectrum: modal N = 32 and FEM 64."""
    ex = exact_spectrum(PAPER, G, omega_max=600.0).real()
    slow = ex[(ex > -10) & (ex < 0)]
    assert slow.size == 2
    for sp in (modal_spectrum(ModalModel(PAPER, 32), G), fem_spectrum(FEMModel(PAPER, 64), G)):
        got = np.sort(sp.values[sp.resolved & (np.abs(sp.values) < 10)].real)
        np.testing.assert_allclose(got, slow, rtol=1e-11)


@pytest.mark.slow
@pytest.mark.parametrize("damping", [{"viscous_damping": 2.0}, {"kelvin_voigt": 2e-5}])
def test_damped_exact_modal_fem_agree(damping):
    """Both exact damping models: modal N = 32 and FEM 64 with the equivalent damping
    agree with the exact spectrum to 1e-6 on the low modes."""
    p = PAPER.replace(**damping)
    ex = exact_spectrum(p, G, omega_max=6000.0).oscillatory(4)
    for got in (modal_spectrum(ModalModel(p, 32), G), fem_spectrum(FEMModel(p, 64), G)):
        got = got.oscillatory(4)
        np.testing.assert_allclose(got, ex, rtol=1e-6)


@pytest.mark.slow
def test_kelvin_voigt_accumulation_point():
    """Kelvin-Voigt: s = -1/eta is an accumulation point of the spectrum; the decay rate
    is at most 1/eta and the tail says so."""
    p = PAPER.replace(kelvin_voigt=1e-3)
    sp = exact_spectrum(p, G, omega_max=2000.0)
    assert sp.tail.extra["accumulation_point"] == pytest.approx(-1000.0)
    assert sp.decay_rate <= 1000.0
    assert sp.region[0] == pytest.approx(-999.0)  # the default window stops right of it
    # asked further left: a band around -1/eta is excluded, and the overdamped modes'
    # real roots left of the accumulation point are found
    far = exact_spectrum(p, G, omega_max=2000.0, real_min=-3000.0)
    assert far.info["excluded_band"][0] == pytest.approx(-1000.0)
    assert np.any(far.real() < -1000.0)
    common = far.values[far.values.real > sp.region[0]]
    np.testing.assert_allclose(np.sort_complex(common), np.sort_complex(sp.values), rtol=1e-12)


def test_far_field_radius_bounds_the_asymptotic_roots():
    """The proven radius lies beyond the fast real root's asymptote for both signs of k."""
    for k in (0.85, -0.85, 0.1):
        loop = Loop.of(PAPER, G.replace(k=k))
        R = far_field_radius(loop, 1e4).radius
        assert R > PAPER.alpha**1.5 / (2 * (PAPER.servo_gain * k) ** 2)


def test_spectrum_export_and_verdicts():
    sp = exact_spectrum(PAPER, G, omega_max=1000.0)
    d = json.loads(sp.to_json())
    assert d["verdict"] == "exponentially stable" and d["method"] == "exact"
    assert d["decay_rate"] == pytest.approx(sp.decay_rate)
    assert "verdict: exponentially stable" in sp.verdict_line()
    assert len(sp) == sp.values.size and sp.counted == len(sp)


@pytest.mark.parametrize(
    "call,word",
    [
        (lambda: exact_spectrum(PAPER, G, omega_max="x"), "omega_max"),
        (lambda: exact_spectrum(PAPER, G, omega_max=-1.0), "omega_max"),
        (lambda: exact_spectrum(PAPER, G, real_min=1.0), "real_min"),
        (lambda: exact_spectrum(PAPER.replace(damping_ratio=0.01), G), "damping_ratio"),
        (lambda: exact_spectrum(PAPER, [1.0, 2.0]), "gains"),
        (lambda: exact_spectrum("paper", G), "params"),
        (lambda: modal_spectrum(ModalModel(PAPER, 4), [1.0, np.nan, 0.0]), "gains"),
    ],
)
def test_bad_input(call, word):
    with pytest.raises(ValueError, match=word):
        call()


@pytest.mark.slow
@pytest.mark.parametrize("bench_case", [165, 865])
def test_kelvin_voigt_real_chains_equal_brute_force_scan(bench_case):
    """Kelvin-Voigt damping with a window reaching past -1/eta: the real roots of the
    window (two chains left of -1/eta, s1 ~ -eta omega_n^2 to -infinity and s2
    accumulating at -1/eta, outside the excluded band) are exactly the sign changes of
    F in a dense scan (log-spaced in the distance to -1/eta on the left, log-spaced
    from 0 on the right). Random loops of benchmarks/bench_agreement.py (seed
    20261214) that refused before the chains were seeded (count 199 vs 181 found)."""
    from shearopt.spectrum.exact import far_field

    from .agreement import random_case

    p, g = random_case(np.random.default_rng([20261214, bench_case]))
    omega_max = 1.2 * math.sqrt(p.alpha) / p.length**2 * (4.5 * math.pi) ** 2
    R = far_field(p, g, omega_max).radius
    sp = exact_spectrum(p, g, omega_max=omega_max, real_min=-R)
    assert sp.counted == len(sp)
    loop = Loop.of(p, g)
    acc, (_, rad) = -1.0 / p.kelvin_voigt, sp.info["excluded_band"]
    left = acc - np.geomspace(rad, R + acc, 400_000)[::-1]  # -R .. acc - rad
    mid = np.linspace(acc + rad, -1e-7, 400_000)  # right of the disc: nothing real near acc
    right = np.geomspace(1e-7, sp.region[1], 100_000)
    brackets = []
    for x in (left, mid, right):
        gx, _ = F_scaled(loop, x.astype(complex))
        f = np.sign(gx.real)
        idx = np.flatnonzero((f[1:] != f[:-1]) & (f[1:] != 0) & (f[:-1] != 0))
        brackets += list(zip(x[idx], x[idx + 1]))
    real = sp.real()
    real = real[real != 0]
    assert len(brackets) == real.size, (len(brackets), real.size)
    # every sign change brackets exactly one reported root
    for a, b in brackets:
        inside = (real >= a - 1e-9 * abs(a)) & (real <= b + 1e-9 * abs(b))
        assert inside.sum() == 1, (a, b, real[inside])


def test_doubtful_values_make_the_verdict_undecided():
    """An unconfirmed value that would change the verdict is neither trusted nor
    ignored: inside the band the discretization answers for, it makes the verdict
    'undecided'; beyond the band the tail law of the PDE answers, so a top mesh pair
    at Re ~ 1e-10, |s| ~ 6e6 (the FEM's, spurious) or the delay generator's spurious
    pair at Re +228, |s| ~ 3.1e5 (tests/test_delay.py's case) does not."""
    from shearopt import Spectrum

    ok = np.array([-0.0063 + 0j, -1.37 + 86.7j, -1.37 - 86.7j])

    def sp(extra, band=1e4):
        v = np.concatenate([ok, np.array(extra, complex)])
        res = np.r_[np.ones(ok.size, bool), np.zeros(len(extra), bool)]
        return Spectrum(v, res, "fem", np.zeros(v.size), band=band)

    assert sp([]).verdict == "exponentially stable"
    assert sp([1.5e-10 + 6.05e6j, 1.5e-10 - 6.05e6j]).verdict == "exponentially stable"
    assert sp([0.885 + 1855j, 0.885 - 1855j]).verdict == "undecided"  # bench case 987's FEM
    assert not sp([0.885 + 1855j]).exponentially_stable
    assert sp([-0.5 + 1855j]).verdict == "exponentially stable"  # would not change it
    assert sp([228.0 + 3.1e5j, 228.0 - 3.1e5j]).verdict == "exponentially stable"
    assert sp([0.885 + 1855j], band=None).verdict == "undecided"


@pytest.mark.parametrize(
    "eta, omega_max, real_min",
    [(1e-5, 1.0, -2e5), (1e-6, 1.0, -2e6), (1e-2, 600.0, -100.5), (1e-2, 600.0, -104.0)],
)
def test_kelvin_voigt_windows_past_the_accumulation_point(eta, omega_max, real_min):
    """Windows reaching past -1/eta keep the band |Re s + 1/eta| <= 0.05/eta out, however
    thin the strip: a disc of radius 0.5 omega_max (0.2.0) let hundreds of roots closer
    together than the merge tolerance in (a review found 'counts 403 but 451 found' and
    a 128 s refusal for the first two), and a real_min inside the disc never subtracted it.
    The count closes, and the roots right of the band are those of the default window
    (outside the band)."""
    p = PAPER.replace(kelvin_voigt=eta)
    sp = exact_spectrum(p, G, omega_max=omega_max, real_min=real_min)
    assert sp.counted == len(sp)
    c, r = sp.info["excluded_band"]
    assert c == pytest.approx(-1.0 / eta) and r == pytest.approx(0.05 / eta)
    assert np.all(np.abs(sp.values.real - c) > r)
    ref = exact_spectrum(p, G, omega_max=omega_max)
    right = sp.values[sp.values.real > c + r]
    ref_out = ref.values[ref.values.real > c + r]
    np.testing.assert_allclose(np.sort_complex(right), np.sort_complex(ref_out), rtol=1e-10)
    assert sp.decay_rate == pytest.approx(ref.decay_rate, rel=1e-9)


VERDICT_CASES = {
    "paper, set point": (ArmParams.paper(), Gains(0.85, 79.2, 0.5)),
    "paper, k < 0": (ArmParams.paper(), Gains(-0.5, 100.0, 0.5)),
    "paper, k1 < 0": (ArmParams.paper(), Gains(1.0, -20.0, 0.5)),
    "paper, k2 above the line": (ArmParams.paper(), Gains(0.2, 1.0, 50.0)),
    "gauges": (ArmParams.paper().replace(sensor="gauges"), Gains(2.0, 300.0, 0.5)),
    "lag 2 ms (tail -> 0)": (ArmParams.paper().replace(motor_lag=0.002), Gains(0.85, 79.2, 0.5)),
    "lag + viscous": (
        ArmParams.paper().replace(motor_lag=0.002, viscous_damping=40.0),
        Gains(0.85, 79.2, 0.5),
    ),
    "Kelvin-Voigt": (ArmParams.paper().replace(kelvin_voigt=1e-4), Gains(0.34, 79.2, 0.5)),
    "input delay 0.2 ms": (ArmParams.paper().replace(input_delay=2e-4), Gains(0.85, 79.2, 0.5)),
    "lag + viscous, delay 0.1 ms (stable)": (
        ArmParams.paper().replace(motor_lag=0.002, viscous_damping=40.0, input_delay=1e-4),
        Gains(0.85, 79.2, 0.5),
    ),
    "strip below the third mode": (ArmParams.paper(), Gains(0.2, -1.0, 50.0)),
    "payload": (ArmParams.paper().replace(payload_ratio=0.3), Gains(0.85, 79.2, 0.5)),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(VERDICT_CASES))
def test_counted_verdict_equals_the_spectrum_verdict(name):
    """exact_verdict decides stable and unstable loops by argument-principle counts alone;
    oracle: the verdict of the full exact spectrum (roots found, count closed)."""
    from shearopt.spectrum.verdict import exact_verdict

    p, g = VERDICT_CASES[name]
    assert exact_verdict(p, g, omega_max=3000.0) == exact_spectrum(p, g, omega_max=3000.0).verdict


def test_counted_verdict_raises_a_strip_below_the_third_mode():
    """The tail law starts at mode 3: with omega_max = 1 rad/s the unstable pair at
    0.0466 +- 2.15i (found with omega_max = 50) lies in neither; exact_verdict raises
    the strip above mode 3 and sees it (a hostile review's case)."""
    from shearopt.spectrum.verdict import exact_verdict

    p, g = VERDICT_CASES["strip below the third mode"]
    assert exact_spectrum(p, g, omega_max=50.0).verdict == "unstable"
    assert exact_verdict(p, g, omega_max=1.0) == "unstable"


def test_counted_verdict_needs_no_spectrum_for_clear_cases(monkeypatch):
    """The shortcut answers a stable and an unstable loop without any root finding, and
    hands a loop without exponential stability (lag drive: tail -> 0) to the spectrum."""
    import shearopt.spectrum.verdict as V

    def no_spectrum(*a, **k):
        raise AssertionError("full spectrum called")

    monkeypatch.setattr(V, "exact_spectrum", no_spectrum)
    for name, want in (("paper, set point", "exponentially stable"), ("paper, k < 0", "unstable")):
        p, g = VERDICT_CASES[name]
        assert V.exact_verdict(p, g, omega_max=3000.0) == want
    p, g = VERDICT_CASES["lag 2 ms (tail -> 0)"]
    with pytest.raises(AssertionError, match="full spectrum"):
        V.exact_verdict(p, g, omega_max=3000.0)


@pytest.mark.slow
def test_counted_verdict_on_random_loops():
    """The randomized agreement harness's loops (every drive, sensor, damping model,
    payload; tests/agreement.py, which draws no input delay: VERDICT_CASES has those):
    exact_verdict equals the spectrum's verdict.
    (60 further cases, seed 5, agreed when this was written.)"""
    from shearopt.spectrum.verdict import exact_verdict
    from tests.agreement import random_case

    rng = np.random.default_rng(20261214)
    seen = set()
    for _ in range(12):
        p, g = random_case(rng)
        want = exact_spectrum(p, g, omega_max=3000.0).verdict
        assert exact_verdict(p, g, omega_max=3000.0) == want, (p, g)
        seen.add(want)
    assert len(seen) >= 2
