"""The exact spectrum of the closed-loop PDE."""

import numpy as np
import pytest
from scipy.optimize import brentq

from shearopt import ArmParams, Gains, characteristic_function, eigenfunction, exact_spectrum
from shearopt.spectrum.characteristic import F_exponential as _F_exponential
from shearopt.spectrum.characteristic import F_krylov as _F_krylov
from shearopt.spectrum.characteristic import Loop as _Loop


def test_open_loop_is_the_cantilever(paper):
    """k = k1 = k2 = 0 with the cart held by the zero gains: the oscillatory zeros are
    i omega_n, with beta_n l from Blevins' table (1.87510407, 4.69409113, ...)."""
    sp = exact_spectrum(paper, Gains(0.0, 0.0, 0.0), omega_max=3000.0)
    om = np.sqrt(paper.alpha) * (np.array([1.87510407, 4.69409113, 7.85475744]) / paper.length) ** 2
    np.testing.assert_allclose(sp.oscillatory(3).imag, om, rtol=1e-8)
    np.testing.assert_allclose(sp.oscillatory(3).real, 0, atol=1e-9)


def test_tip_mass_condition_reproduces_classical_equation():
    """With k = 0 the exact function's zeros solve Blevins' tip-mass equation."""
    mu = 0.8
    p = ArmParams.paper().replace(payload_ratio=mu)
    sp = exact_spectrum(p, Gains(0.0, 0.0, 0.0), omega_max=1500.0)

    def f(b):
        return (
            1 + np.cos(b) * np.cosh(b) + mu * b * (np.cos(b) * np.sinh(b) - np.sin(b) * np.cosh(b))
        )

    b1 = brentq(f, 0.5, np.pi)
    w1 = np.sqrt(p.alpha) * (b1 / p.length) ** 2
    assert sp.oscillatory(1)[0].imag == pytest.approx(w1, rel=1e-9)


def test_two_evaluations_agree(paper, paper_gains):
    loop = _Loop.of(paper, paper_gains)
    s = np.array([80j, -5 + 100j, 500j, 30 + 2000j, -3000.0 + 0j])
    g, m = _F_exponential(loop, s)
    np.testing.assert_allclose(_F_krylov(loop, s), g * np.exp(m), rtol=1e-9)


@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"sensor": "gauges"},
        {"controller": "strain"},
        {"kelvin_voigt": 1e-4, "payload_ratio": 0.3},
    ],
)
def test_exponential_form_determinant_is_the_lu_determinant(changes):
    """F_exponential expands the 5 x 5 determinant along its cart column (one 4 x 4 by
    Laplace); oracle: LAPACK's LU determinant of the assembled 5 x 5 system, on the strip
    and far out on the real axis (there, against 40-digit mpmath, the expansion was the
    more accurate of the two: 4.7e-12 against 1.5e-11 at the worst point)."""
    from shearopt.spectrum.characteristic import exponential_system

    loop = _Loop.of(ArmParams.paper().replace(**changes), Gains(0.85, 79.2, 0.5))
    s = np.concatenate(
        [
            np.linspace(-100, 100, 300) + 1j * np.linspace(-3000, 3000, 300),
            -np.geomspace(1, 1e7, 200) + 0.5j,
        ]
    )
    for part in ("all", "0", "k", "k1", "k2"):
        m, _, det_t, log_mod = exponential_system(loop, s, part)
        g, log_mod2 = _F_exponential(loop, s, part)
        np.testing.assert_allclose(g, np.linalg.det(m) * det_t, rtol=1e-10)
        np.testing.assert_array_equal(log_mod, log_mod2)


def test_count_and_refinement(paper, paper_gains):
    sp = exact_spectrum(paper, paper_gains, omega_max=1e4)
    assert sp.counted == sp.eigenvalues.size
    assert np.all(sp.residual < 1e-10)
    f = np.abs(characteristic_function(paper, paper_gains, sp.oscillatory(3)))
    f_near = np.abs(characteristic_function(paper, paper_gains, sp.oscillatory(3) * (1 + 1e-6)))
    assert np.all(f < 1e-4 * f_near)


@pytest.mark.slow
def test_fast_real_eigenvalue_matches_asymptote(paper, paper_gains):
    """The fast real root approaches -alpha^(3/2)/(2 c^2 k^2) (semi-infinite beam root
    impedance -(1+i) beta^3, derived in shearopt.exact) as k -> 0."""
    for k in (0.85, 0.3):
        g = paper_gains.replace(k=k)
        fast = exact_spectrum(paper, g, omega_max=1000.0).real()[0]
        asym = -(paper.alpha**1.5) / (2 * (paper.servo_gain * k) ** 2)
        assert fast == pytest.approx(asym, rel=0.02)


@pytest.mark.slow
def test_energy_identity_factor(paper):
    """For y = w'' and k1 = k2 = 0, E(t) of (13) obeys E' = -c k [y_t'(root)]^2: checked
    on exact eigenmodes, where E' = 2 Re(s) E. The paper prints -(k/alpha)[...]^2; the
    factor 1/alpha is dimensionally wrong and off by alpha = 78.91 here."""
    g = Gains(0.85, 0.0, 0.0)
    sp = exact_spectrum(paper, g, omega_max=3000.0)
    x, w = np.polynomial.legendre.leggauss(60)
    r, w = 0.5 * paper.length * (x + 1), 0.5 * paper.length * w
    for s in sp.oscillatory(3):
        _, u = eigenfunction(paper, g, s)
        y, y2 = u(r, 2), u(r, 4)
        energy = 0.5 * np.sum(w * np.abs(s * y) ** 2) + 0.5 * paper.alpha * np.sum(
            w * np.abs(y2) ** 2
        )
        boundary = np.abs(s * u(0.0, 3)) ** 2
        assert 2 * s.real * energy == pytest.approx(-paper.servo_gain * g.k * boundary, rel=1e-9)
        assert abs(2 * s.real * energy / (-paper.servo_gain * g.k / paper.alpha * boundary)) > 50


def test_damping_refused(paper, paper_gains):
    with pytest.raises(ValueError, match="damping_ratio"):
        exact_spectrum(paper.replace(damping_ratio=0.01), paper_gains)
    with pytest.raises(ValueError, match="omega_max"):
        exact_spectrum(paper, paper_gains, omega_max=-1.0)


def test_characteristic_function_is_evaluated_point_by_point():
    """F at a set of points does not depend on which other points share the call, bit for
    bit (the argument principle evaluates F only where it refines the contour and
    reuses the rest): the 0-d, split and joined evaluations agree exactly, on points
    that take the Krylov form, the exponential form and both, for every sensor, drive
    and damping model."""
    from shearopt.spectrum.characteristic import F_scaled, Loop

    rng = np.random.default_rng(5)
    p0 = ArmParams.paper()
    for p in (
        p0,
        p0.replace(sensor="gauges", motor_lag=0.002),
        p0.replace(controller="strain", motor="torque", motor_lag=0.01),
        p0.replace(kelvin_voigt=1e-4, viscous_damping=2.0, input_delay=1e-3, payload_ratio=0.2),
    ):
        loop = Loop.of(p, Gains(0.85, 79.2, 0.5))
        s = np.concatenate(
            [
                scale * (rng.normal(size=40) + 1j * rng.normal(size=40))
                for scale in (3.0, 300.0, 3e4)
            ]
        )
        g, m = F_scaled(loop, s)
        for part in (s[:7], s[7:60], s[60:]):
            gp, mp = F_scaled(loop, part)
            i = np.flatnonzero(np.isin(s, part))
            np.testing.assert_array_equal(gp, g[i])
            np.testing.assert_array_equal(mp, m[i])
        g0, m0 = F_scaled(loop, s[70])
        assert g0.shape == () and g0 == g[70] and m0 == m[70]
        empty = np.array([], dtype=complex)
        assert F_scaled(loop, empty)[0].shape == (0,) and _F_krylov(loop, empty).shape == (0,)
