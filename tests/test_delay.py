"""Input delay: the modal delay spectrum (pseudospectral generator) and the sampled loop
against the exact delayed characteristic function, delay margins against the zero
crossing of the exact spectral abscissa in tau_d, and the small-delay verdicts against
closed forms and root tracking."""

import math

import numpy as np
import pytest

from shearopt import ArmParams, Gains, ModalModel, exact_spectrum
from shearopt.delay import delay_margin, delay_margin_map, high_frequency_gain, small_delay_analysis
from shearopt.sampled import sampled_loop
from shearopt.spectrum.discrete import modal_spectrum

PAPER = ArmParams.paper()
G = Gains.paper_set_point()
LAG_VISC = PAPER.replace(motor_lag=0.002, viscous_damping=40.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [dict(motor_lag=0.002, viscous_damping=40.0, input_delay=1e-3), dict(input_delay=1e-4)],
)
def test_modal_delay_spectrum_matches_exact(changes):
    """Chebyshev pseudospectral generator of the modal DDE (N = 24), polished on the modal
    characteristic function, against the zeros of the exact delayed F (an entire function
    again, counted by the argument principle)."""
    p = PAPER.replace(**changes)
    ex = exact_spectrum(p, G, omega_max=5000.0)
    sp = modal_spectrum(ModalModel(p, 24), G)
    win = (np.abs(sp.values.imag) < 4900) & (np.abs(sp.values.real) < 0.9 * ex.region[1])
    vals = sp.values[sp.resolved & win]
    assert vals.size >= 8
    d = np.array([np.min(np.abs(ex.values - v)) / abs(v) for v in vals])
    assert d.max() < 1e-6
    for r in ex.values[np.abs(ex.values.imag) < 4000]:  # nothing missed
        assert np.min(np.abs(vals - r)) < 1e-6 * abs(r)
    assert sp.verdict == ex.verdict


@pytest.mark.slow
def test_zero_delay_is_todays_loop():
    ex0 = exact_spectrum(PAPER, G, omega_max=2000.0)
    ex1 = exact_spectrum(PAPER.replace(input_delay=0.0), G, omega_max=2000.0)
    np.testing.assert_array_equal(ex0.values, ex1.values)
    a = sampled_loop(PAPER.replace(damping_ratio=0.01), 0.008, 8)
    b = sampled_loop(PAPER.replace(damping_ratio=0.01, input_delay=0.0), 0.008, 8)
    np.testing.assert_array_equal(a.closed_loop(G), b.closed_loop(G))
    c = sampled_loop(PAPER.replace(damping_ratio=0.01), 0.008, 8, delay=True)
    d = sampled_loop(PAPER.replace(damping_ratio=0.01, input_delay=0.008), 0.008, 8)
    np.testing.assert_array_equal(c.closed_loop(G), d.closed_loop(G))


def test_sampled_fractional_delay_converges_to_the_continuous_delay():
    """The digital loop with a computation delay tau_d (any fraction of T) tends to the
    continuous loop with input delay tau_d as T -> 0, at first order in T (ZOH)."""
    p = LAG_VISC.replace(input_delay=1e-3)
    ex = exact_spectrum(p, G, omega_max=3000.0).oscillatory(3)
    Ts = np.array([4e-4, 2e-4, 1e-4])
    errs = []
    for T in Ts:
        z = np.linalg.eigvals(sampled_loop(p, T, 16).closed_loop(G))
        s = np.log(z.astype(complex)) / T
        errs.append(max(np.min(np.abs(s - e)) / abs(e) for e in ex))
    order = np.polyfit(np.log(Ts), np.log(errs), 1)[0]
    assert order == pytest.approx(1.0, abs=0.15)
    assert errs[-1] < 1e-3


def _abscissa(p, tau, omega_max):
    """The exact spectral abscissa at input delay tau (argument-principle count, no loop
    gain). The window stops at Re s = -50 1/s: only the roots near the axis decide, and
    the argument principle still counts every root right of that line below omega_max."""
    sp = exact_spectrum(
        p.replace(input_delay=tau), G, omega_max=omega_max, real_min=-50.0, tail=False
    )
    return sp.abscissa


@pytest.mark.slow
@pytest.mark.parametrize(
    "params,omega_max",
    [(LAG_VISC, 60.0), (PAPER.replace(kelvin_voigt=1e-4), 1500.0)],
)
def test_delay_margin_equals_root_tracking(params, omega_max):
    """tau* from the crossing frequencies of the loop gain against the delay at which the
    exact spectral abscissa (argument-principle count, no loop gain) crosses zero: it is
    negative at 0.5 tau* and at (1 - 1e-6) tau*, positive at (1 + 1e-6) tau*, so (the
    abscissa being continuous in the delay) the roots cross the axis within 1e-6 of tau*.
    (Measured: +-3.3e-6 and +-1.8e-5 1/s at +-1e-6, against round-off near 1e-12.)"""
    dm = delay_margin(params, G, omega_max=1e5)
    assert 0 < dm.margin < 1.0 and dm.crossing_frequency < omega_max
    m = dm.margin
    assert _abscissa(params, 0.5 * m, omega_max) < 0
    assert (
        _abscissa(params, (1 - 1e-6) * m, omega_max)
        < 0
        < _abscissa(params, (1 + 1e-6) * m, omega_max)
    )


def test_high_frequency_loop_gain_closed_form():
    """Lag drive with viscous damping: at the n-th resonance |L| -> 4 c k / (l d tau
    sqrt(alpha)) (the residue of Z at the clamped mode over its half-width d/2); robust iff
    below 1 (here 0.738 with d = 40 1/s, 2.95 with d = 10 1/s)."""
    for d in (40.0, 10.0):
        p = PAPER.replace(motor_lag=0.002, viscous_damping=d)
        lim = 4 * p.servo_gain * G.k / (p.length * d * p.motor_lag * math.sqrt(p.alpha))
        assert high_frequency_gain(p, G)["limsup"] == pytest.approx(lim, rel=2e-3)


# The small-delay table: each verdict backed by the high-frequency loop gain and by the
# roots tracked as tau_d -> 0 (see shearopt.delay.small_delay_analysis).
SMALL = {
    "ideal, point, undamped": (PAPER, False),
    "ideal, point, Kelvin-Voigt 1e-4 s": (PAPER.replace(kelvin_voigt=1e-4), True),
    "lag 2 ms, point, undamped": (PAPER.replace(motor_lag=0.002), False),
    "lag 2 ms, point, viscous 40 1/s": (LAG_VISC, True),
    "lag 2 ms, point, viscous 10 1/s": (
        PAPER.replace(motor_lag=0.002, viscous_damping=10.0),
        False,
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SMALL))
def test_small_delay_verdicts(name):
    params, robust = SMALL[name]
    out = small_delay_analysis(params, G, taus=(1e-3, 3e-4))
    assert out["robust"] is robust
    assert out["confirmed_by_root_tracking"], out["tracking"]


@pytest.mark.slow
def test_delay_margin_map_matches_points():
    ks, k1s = np.array([0.3, 0.85]), np.array([40.0, 79.2])
    ds = delay_margin_map(LAG_VISC, ks, k1s, [0.5], omega_max=1e5)
    for k in ks:
        for k1 in k1s:
            dm = delay_margin(LAG_VISC, Gains(k, k1, 0.5), omega_max=1e5)
            got = float(ds.delay_margin.sel(k=k, k1=k1, k2=0.5))
            assert got == pytest.approx(dm.margin, rel=1e-9)


@pytest.mark.slow
def test_not_robust_loops_have_zero_margin():
    assert delay_margin(PAPER, G).margin == 0.0  # ideal servo: |L| -> infinity
    assert delay_margin(PAPER.replace(motor_lag=0.002), G).margin == 0.0  # not exp. stable


@pytest.mark.parametrize(
    "call,word",
    [
        (lambda: PAPER.replace(input_delay=-1e-3), "input_delay"),
        (lambda: PAPER.replace(input_delay="x"), "input_delay"),
        (lambda: exact_spectrum(PAPER.replace(input_delay=0.1), G, omega_max=1e4), "input_delay"),
        (lambda: delay_margin(PAPER, G, omega_max=-1.0), "omega_max"),
        (lambda: sampled_loop(PAPER.replace(input_delay=0.01), 0.008, 4, delay=True), "delay"),
    ],
)
def test_bad_input(call, word):
    with pytest.raises(ValueError, match=word):
        call()


def test_fem_refuses_delay():
    from shearopt.fem import FEMModel

    with pytest.raises(ValueError, match="input_delay"):
        FEMModel(PAPER.replace(input_delay=1e-3), 8)
