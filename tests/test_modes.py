"""Cantilever modes against independent values.

Oracles: the roots of 1 + cos b cosh b = 0 are tabulated in Blevins, *Formulas
for natural frequency and mode shape* (1979), table 8-1 (1.87510407,
4.69409113, 7.85475744, 10.99554073, 14.13716839); the tip-mass frequency
equation is Blevins' case 3 of table 8-8; the static cantilever under uniform
load has root shear q l / EI and root moment -q l^2 / (2 EI) (elementary beam
theory). Normalisations are checked by adaptive quadrature, not by the
closed forms the code uses.
"""

import numpy as np
import pytest
from scipy.integrate import quad

from shearopt import ArmParams, cantilever_modes, cantilever_roots, first_eigenvalue
from shearopt.modes import static_compliance, static_deflection

from .conftest import fit_order


def test_roots_tabulated():
    ref = [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839]
    np.testing.assert_allclose(cantilever_roots(5), ref, atol=1e-8)
    # and they solve the frequency equation itself to 1e-9 (scaled by cosh)
    b = cantilever_roots(5)
    assert np.all(np.abs((1 + np.cos(b) * np.cosh(b)) / np.cosh(b)) < 1e-9)


def test_roots_asymptotic_to_200():
    b = cantilever_roots(200)
    n = np.arange(1, 201)
    assert np.all(np.isfinite(b))
    np.testing.assert_allclose(b[20:], (n[20:] - 0.5) * np.pi, rtol=0, atol=1e-12)


@pytest.mark.parametrize("mu", [0.3, 1.0, 5.0])
def test_tip_mass_roots_solve_classical_equation(mu):
    b = cantilever_roots(6, mu)
    f = 1 + np.cos(b) * np.cosh(b) + mu * b * (np.cos(b) * np.sinh(b) - np.sin(b) * np.cosh(b))
    assert np.all(np.abs(f / np.cosh(b)) < 1e-9 * (1 + mu * b))
    assert np.all(b[:-1] < cantilever_roots(6)[:-1])  # a tip mass lowers every frequency


@pytest.mark.parametrize("mu", [0.0, 0.7])
def test_normalisation_and_participation_by_quadrature(mu):
    p = ArmParams.paper().replace(payload_ratio=mu)
    ms = cantilever_modes(p, 6)
    m_tip = mu * p.length
    for n in range(6):

        def f(r, n=n):
            return ms.shape([r])[n, 0]

        mass = quad(lambda r, f=f: f(r) ** 2, 0, p.length, epsabs=1e-13, limit=200)[0]
        mass += m_tip * f(p.length) ** 2
        gam = quad(f, 0, p.length, epsabs=1e-13, limit=200)[0] + m_tip * f(p.length)
        assert mass == pytest.approx(1.0, abs=1e-10)
        assert ms.gamma[n] == pytest.approx(gam, rel=1e-9)


def test_boundary_conditions_and_ode():
    p = ArmParams.paper()
    ms = cantilever_modes(p, 8)
    np.testing.assert_allclose(ms.shape([0.0], 0)[:, 0], 0, atol=1e-9)
    np.testing.assert_allclose(ms.shape([0.0], 1)[:, 0], 0, atol=1e-8)
    scale2 = ms.beta**2 / np.sqrt(p.length)
    np.testing.assert_allclose(ms.shape([p.length], 2)[:, 0] / scale2, 0, atol=1e-10)
    np.testing.assert_allclose(ms.shape([p.length], 3)[:, 0] / (scale2 * ms.beta), 0, atol=1e-10)


def test_finite_at_200_and_mass_completeness():
    p = ArmParams.paper()
    ms = cantilever_modes(p, 200)
    for d in range(4):
        assert np.all(np.isfinite(ms.shape(np.linspace(0, p.length, 7), d)))
    # sum of gamma_n^2 -> l (the beam's mass per unit rho A); the tail is ~ 4 l / (pi^2 N)
    s = np.cumsum(ms.gamma**2)
    tail = p.length - s[-1]
    assert 0 < tail < 1.1 * 4 * p.length / (np.pi**2 * 200)
    assert tail > 0.9 * 4 * p.length / (np.pi**2 * 200.5)


def test_first_eigenvalue_paper():
    # alpha (1.87510407 / 0.6)^4
    assert first_eigenvalue(ArmParams.paper()) == pytest.approx(
        78.91 * (1.87510407 / 0.6) ** 4, rel=1e-8
    )


def test_static_limit_series_converge_to_beam_theory():
    """Static modal response q_n = -gamma_n a / omega_n^2 summed: root shear -> a l / alpha
    at first order in 1/N (measured), root moment -> -a l^2/(2 alpha) at second order."""
    p = ArmParams.paper()
    a = 1.0
    ns = np.array([8, 16, 32, 64, 128])
    shear_err, moment_err = [], []
    for n in ns:
        ms = cantilever_modes(p, int(n))
        q = -ms.gamma * a / ms.omega**2
        shear_err.append(abs(ms.shape([0.0], 3)[:, 0] @ q - a * p.length / p.alpha))
        moment_err.append(abs(ms.shape([0.0], 2)[:, 0] @ q + a * p.length**2 / (2 * p.alpha)))
    assert fit_order(ns, shear_err) == pytest.approx(1.0, abs=0.1)
    assert fit_order(ns, moment_err) == pytest.approx(2.0, abs=0.15)
    assert moment_err[-1] < 1e-4 * p.length**2 / p.alpha
    # closed forms used for the residual mode
    assert static_deflection(p, 0.0, 3) == pytest.approx(p.length / p.alpha)
    assert static_deflection(p, 0.0, 2) == pytest.approx(-(p.length**2) / (2 * p.alpha))
    assert static_deflection(p, p.length, 0) == pytest.approx(-(p.length**4) / (8 * p.alpha))


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_static_compliance_closed_form(mu):
    p = ArmParams.paper().replace(payload_ratio=mu)
    ms = cantilever_modes(p, 3000)
    total = np.sum(ms.gamma**2 / ms.omega**2)
    assert total == pytest.approx(static_compliance(p), rel=1e-9)


def test_residual_mode_carries_missing_mass():
    p = ArmParams.paper().replace(payload_ratio=0.2)
    ms = cantilever_modes(p, 10, residual=True)
    assert ms.residual is not None
    assert np.sum(ms.gamma**2) + ms.residual.gamma**2 == pytest.approx(p.mass_length, rel=1e-14)
    assert ms.residual.omega > ms.omega[-1]


def test_bad_n_modes():
    with pytest.raises(ValueError, match="n_modes"):
        cantilever_modes(ArmParams.paper(), 0)
