"""Input shapers against a single-mode plant solved in closed form.

Oracle: the step response of y'' + 2 zeta w y' + w^2 y = w^2 u, u = sum_i A_i H(t - t_i),
is y(t) = sum_i A_i s(t - t_i) with s(tau) = 1 - exp(-zeta w tau) (cos w_d tau +
zeta / sqrt(1 - zeta^2) sin w_d tau) for tau >= 0 (any vibrations text, e.g. Meirovitch,
Elements of Vibration Analysis, 2nd ed., sec. 3.4). After the last impulse
y - 1 = C exp(-zeta w t) cos(w_d t + phi), and the unshaped step has |C| = 1 / sqrt(1 -
zeta^2), so the residual vibration in Singer and Seering's normalisation (the shaped
response's amplitude at the last impulse t_N against the unshaped step's at t = 0) is
V = sqrt(1 - zeta^2) max_t |y(t) - 1| exp(zeta w (t - t_N)) over several periods.
This is independent of ``residual_vibration`` (the Singer-Seering sum of exponentials)
and of the shaper formulas; the closed-form amplitudes of ZV, ZVD and ZVDD (Singer and
Seering 1990) are rederived here from the zero-vibration conditions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from shearopt.design.shapers import V_TOL, grid_shaper, residual_vibration, shaper


def simulated_residual(amplitudes, times, omega, zeta, periods=6, points=20000):
    """V from the closed-form step responses (see the module docstring). [-]"""
    A, ti = np.asarray(amplitudes, float), np.asarray(times, float)
    df = math.sqrt(1 - zeta * zeta)
    wd = omega * df
    t = ti[-1] + np.linspace(0.0, periods * 2 * math.pi / wd, points)
    tau = t[:, None] - ti[None, :]
    s = 1 - np.exp(-zeta * omega * tau) * (np.cos(wd * tau) + zeta / df * np.sin(wd * tau))
    y = (s * A).sum(axis=1)
    return float(df * np.max(np.abs(y - 1.0) * np.exp(zeta * omega * (t - ti[-1]))))


OMEGA = 86.7  # the paper arm's first clamped mode [rad/s]


@pytest.mark.parametrize("zeta", [0.0, 0.016, 0.1])
@pytest.mark.parametrize("name", ["zv", "zvd", "zvdd"])
def test_zero_vibration_continuous(name, zeta):
    sh = shaper(name, OMEGA, zeta)
    assert math.isclose(sum(sh.amplitudes), 1.0, rel_tol=1e-12)
    assert simulated_residual(sh.amplitudes, sh.times, OMEGA, zeta) < 1e-9
    # the library's residual formula agrees with the simulation off the design frequency
    for w in (0.8 * OMEGA, 1.15 * OMEGA):
        v_sim = simulated_residual(sh.amplitudes, sh.times, w, zeta)
        assert residual_vibration(sh.amplitudes, sh.times, w, zeta)[0] == pytest.approx(
            v_sim, rel=1e-4, abs=1e-9
        )


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_closed_form_amplitudes(zeta):
    """ZV: A2/A1 = K = exp(-zeta pi / sqrt(1 - zeta^2)) at half the damped period, the
    unique two-impulse solution of the zero-vibration conditions; ZVD and ZVDD are the
    ZV convolved with itself two and three times (Singer and Seering 1990)."""
    K = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    td = 2 * math.pi / (OMEGA * math.sqrt(1 - zeta**2))
    zv = shaper("zv", OMEGA, zeta)
    np.testing.assert_allclose(zv.amplitudes, [1 / (1 + K), K / (1 + K)], rtol=1e-12)
    np.testing.assert_allclose(zv.times, [0, td / 2], rtol=1e-12)
    a = np.array(zv.amplitudes)
    for name, conv in (("zvd", np.convolve(a, a)), ("zvdd", np.convolve(np.convolve(a, a), a))):
        np.testing.assert_allclose(shaper(name, OMEGA, zeta).amplitudes, conv, rtol=1e-12)


@pytest.mark.parametrize("name,order", [("zv", 1), ("zvd", 2), ("zvdd", 3)])
def test_insensitivity_order(name, order):
    """Zero derivatives: V(w (1 + d)) = O(d^order); the measured order from d and d/2."""
    sh = shaper(name, OMEGA, 0.02)
    d = 0.02
    v1 = simulated_residual(sh.amplitudes, sh.times, OMEGA * (1 + d), 0.02)
    v2 = simulated_residual(sh.amplitudes, sh.times, OMEGA * (1 + d / 2), 0.02)
    assert math.log2(v1 / v2) == pytest.approx(order, abs=0.15)


def test_ei_klipper_fit():
    """EI: the residual at the design frequency is V_tol (the fit's defining property,
    Singhose et al. 1994), and it stays at most V_tol over a band of about +-20 %."""
    for zeta in (0.0, 0.05):
        sh = shaper("ei", OMEGA, zeta)
        v0 = simulated_residual(sh.amplitudes, sh.times, OMEGA, zeta)
        assert v0 == pytest.approx(V_TOL, abs=0.004)
        for f in (0.85, 0.9, 1.1, 1.15):
            assert simulated_residual(sh.amplitudes, sh.times, f * OMEGA, zeta) <= V_TOL * 1.05


def test_rounding_to_the_grid_leaves_residual_vibration():
    """The issue's observation: ZV at the paper's first mode (1 % damping plus the loop's
    little extra), rounded to the 8 ms grid, leaves about 15 % residual vibration."""
    T, zeta = 0.008, 0.016
    sh = shaper("zv", OMEGA, zeta)
    rounded = [round(t / T) * T for t in sh.times]
    v = simulated_residual(sh.amplitudes, rounded, OMEGA, zeta)
    assert 0.10 < v < 0.20


@pytest.mark.slow
@pytest.mark.parametrize("zeta", [0.0, 0.016])
@pytest.mark.parametrize("name", ["zv", "zvd", "zvdd", "ei"])
def test_grid_shapers_meet_their_constraints(name, zeta):
    T = 0.008
    sh = grid_shaper(name, OMEGA, zeta, T)
    t = np.asarray(sh.times)
    np.testing.assert_allclose(t / T, np.round(t / T), atol=1e-9)  # on the grid
    assert min(sh.amplitudes) >= 0.0
    assert math.isclose(sum(sh.amplitudes), 1.0, rel_tol=1e-9)
    if name == "ei":
        cont = shaper("ei", OMEGA, zeta)
        for f in (0.9, 1.0, 1.1):
            assert simulated_residual(sh.amplitudes, sh.times, f * OMEGA, zeta) <= V_TOL * 1.01
            assert cont.duration > 0
        return
    assert simulated_residual(sh.amplitudes, sh.times, OMEGA, zeta) < 1e-7
    order = {"zv": 1, "zvd": 2, "zvdd": 3}[name]
    d = 0.02
    v1 = simulated_residual(sh.amplitudes, sh.times, OMEGA * (1 + d), zeta)
    v2 = simulated_residual(sh.amplitudes, sh.times, OMEGA * (1 + d / 2), zeta)
    assert math.log2(v1 / v2) > order - 0.2


def test_shaped_ramp_reference_is_a_convolution():
    """Shaper.reference(ramp=D) is the shaper's impulse train convolved with a ramp of
    duration D, sampled at t_j = j T (a direct discrete convolution)."""
    T, D, target, n = 0.008, 0.1, 0.1, 60
    sh = grid_shaper("zvd", OMEGA, 0.01, T)
    r = sh.reference(target, T, n, ramp=D)
    tj = np.arange(n) * T
    ramp = target * np.clip(tj / D, 0, 1)
    imp = np.zeros(n)
    for a, ti in zip(sh.amplitudes, sh.times):
        imp[int(round(ti / T))] += a
    np.testing.assert_allclose(r, np.convolve(imp, ramp)[:n], atol=1e-14)
    assert r[-1] == pytest.approx(target)


def test_bad_shaper_input():
    with pytest.raises(ValueError, match="omega"):
        shaper("zv", -1.0, 0.01)
    with pytest.raises(ValueError, match="zeta"):
        shaper("zv", 10.0, 1.5)
    with pytest.raises(ValueError, match="shaper must be"):
        shaper("zvx", 10.0, 0.1)
