"""Self-check of tests/oracle/asymptotics.py against an independent root finder.

The reference eigenvalues come from a 5 x 5 determinant built directly from PDE_SPEC.md
(general solution in the scaled exponential basis e^{mu_j (r - r_j)}, mu_j = i^j beta,
r_j = l where Re mu_j > 0, else 0), solved by the secant method.  No closed form of the
asymptotic analysis is used for the reference values.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.oracle import asymptotics as A

PAPER = dict(A.DEFAULTS)
ALPHA, L, C, K = PAPER["alpha"], PAPER["length"], PAPER["servo_gain"], PAPER["k"]
CK = C * K


def cfg(**kw):
    c = dict(PAPER)
    c.update(kw)
    return c


class _Det:
    """det of the boundary/control system at s (fixed branch and scaling near s_ref)."""

    def __init__(self, c: dict, s_ref: complex, tau_d: float = 0.0):
        self.c, self.tau_d = c, tau_d
        self.phi = np.angle(self._z(s_ref))
        mu = self._beta(s_ref) * 1j ** np.arange(4)
        self.rj = np.where(mu.real > 0, c["length"], 0.0)
        self.scale = 1.0
        self.scale = 1.0 / max(np.abs(self._matrix(s_ref)[4]).max(), 1e-300)

    def _z(self, s):
        c = self.c
        return -(s * s + c["viscous_damping"] * s) / (c["alpha"] * (1 + c["kelvin_voigt"] * s))

    def _beta(self, s):
        return np.exp(1j * self.phi / 4) * (self._z(s) * np.exp(-1j * self.phi)) ** 0.25

    def _matrix(self, s):
        c = self.c
        a, l, d, eta = c["alpha"], c["length"], c["viscous_damping"], c["kelvin_voigt"]
        m = c["payload_ratio"] * l
        b = self._beta(s)
        mu = b * 1j ** np.arange(4)
        e0, el = np.exp(-mu * self.rj), np.exp(mu * (l - self.rj))
        M = np.zeros((5, 5), complex)
        M[0, :4], M[0, 4] = e0, -1
        M[1, :4] = mu * e0 / b
        M[2, :4] = mu**2 * el / b**2
        M[3, :4] = (
            (a * (1 + eta * s) * mu**3 - m * (s * s + d * s)) * el / (a * (1 + eta * s) * b**3)
        )
        if c["controller"] == "strain":
            S = mu**2 * e0
        elif c["sensor"] == "point":
            S = mu**3 * e0
        else:
            eps = c["gauge_spacing"]
            S = (mu**2 * np.exp(mu * (eps - self.rj)) - mu**2 * e0) / eps
        G = s if c["controller"] == "shear_rate" else 1.0
        tau = c["motor_lag"]
        Pd = tau * s**3 if c["motor"] == "torque" else (tau * s + 1) * s * s
        ed = np.exp(-s * self.tau_d)
        M[4, :4] = c["servo_gain"] * ed * c["k"] * s * G * S
        M[4, 4] = Pd + c["servo_gain"] * ed * (c["k1"] * s + c["k2"])
        return M

    def __call__(self, s):
        M = self._matrix(s)
        M[4] *= self.scale
        return np.linalg.det(M)


def full_root(c: dict, s0: complex, tau_d: float = 0.0) -> complex:
    f = _Det(c, s0, tau_d)
    x0, x1 = complex(s0), complex(s0) * (1 + 1e-7) + 1e-7
    f0, f1 = f(x0), f(x1)
    for _ in range(100):
        if f1 == f0:
            break
        x2 = x1 - f1 * (x1 - x0) / (f1 - f0)
        x0, f0, x1, f1 = x1, f1, x2, f(x2)
        if abs(x1 - x0) < 1e-15 * max(abs(x1), 1.0):
            break
    return x1


def chain_full(c: dict, n: int) -> complex:
    """Reference n-th chain eigenvalue: start on the line Re s = -d/2 at the predicted Im."""
    p = A.chain_root(c, n)
    s = full_root(c, 1j * p.imag - c["viscous_damping"] / 2)
    assert abs(s.imag - p.imag) < 1e-6 * abs(p.imag)  # same member of the chain
    return s


# (config, relative tolerance of the closed-form law at n = 50, 100, 200)
SERIES_CASES = {
    "ideal_point": (cfg(), (3e-3, 2e-4, 2e-5)),
    "ideal_point_payload": (cfg(payload_ratio=0.5), (3e-3, 2e-4, 2e-5)),
    "ideal_gauges": (cfg(sensor="gauges"), (2e-5, 3e-6, 3e-6)),
    "ideal_strain_kneg": (cfg(controller="strain", k=-K), (1e-8, 1e-9, 1e-10)),
    "ideal_strain_kpos": (cfg(controller="strain"), (1e-8, 1e-9, 1e-10)),
    "lag_point": (cfg(motor_lag=0.002), (1e-4, 2e-5, 5e-6)),
    "torque_rate": (
        cfg(motor="torque", motor_lag=0.002, controller="shear_rate"),
        (1e-7, 1e-8, 1e-9),
    ),
    "lag_rate": (cfg(motor_lag=0.002, controller="shear_rate"), (1e-7, 1e-8, 1e-9)),
    "ideal_point_visc": (cfg(viscous_damping=1.0), (3e-3, 2e-4, 2e-5)),
    "ideal_gauges_visc": (cfg(sensor="gauges", viscous_damping=1.0), (2e-5, 3e-6, 3e-6)),
    "lag_point_visc": (cfg(motor_lag=0.002, viscous_damping=1.0), (3e-6, 3e-7, 3e-8)),
}


@pytest.mark.parametrize("name", list(SERIES_CASES))
def test_chain_real_parts(name):
    c, tols = SERIES_CASES[name]
    for n, tol in zip((50, 100, 200), tols):
        s = chain_full(c, n)
        assert abs(A.predicted_re(c, n) - s.real) <= tol * abs(s.real), (n, s)
        red = A.chain_root(c, n)
        assert abs(red.real - s.real) <= 1e-7 * abs(s.real) + 1e-12 * abs(s.imag)


def test_chain_limits_closed_forms():
    lim = A.chain_real_part_limit(cfg())
    assert lim["form"] == "constant" and math.isclose(lim["constant"], -ALPHA / (CK * L))
    assert A.chain_real_part_limit(cfg(payload_ratio=0.5))["constant"] == lim["constant"]
    lim = A.chain_real_part_limit(cfg(viscous_damping=1.0))
    assert math.isclose(lim["constant"], -ALPHA / (CK * L) - 0.5)
    lim = A.chain_real_part_limit(cfg(motor_lag=0.002))
    assert lim["form"] == "power" and lim["exponent"] == -1
    assert math.isclose(lim["constant"], -2 * CK / (0.002**2 * math.sqrt(ALPHA) * L))
    for motor in ("torque", "velocity"):
        lim = A.chain_real_part_limit(cfg(motor=motor, motor_lag=0.002, controller="shear_rate"))
        assert math.isclose(lim["constant"], -ALPHA * 0.002 / (CK * L))
    kap = math.sqrt(ALPHA) / CK
    lim = A.chain_real_part_limit(cfg(controller="strain"))
    assert lim["form"] == "plus_infinity" and lim["exponent"] == 0.5
    assert math.isclose(lim["constant"], ALPHA**0.25 / L * math.log((kap + 1) / (kap - 1)))
    assert A.chain_real_part_limit(cfg(controller="strain", k=-K))["form"] == "minus_infinity"
    lim = A.chain_real_part_limit(cfg(sensor="gauges"))
    lo, hi = lim["constant_range"]
    assert lim["form"] == "minus_infinity" and lo < hi < 0
    # Re(lambda_n)/sqrt(omega_n) -> C(beta_n eps) for the gauges, n large
    c = cfg(sensor="gauges")
    s = chain_full(c, 400)
    theta = (A._gauge_leading_beta(A.normalize(c), 400).real * 0.01) % (2 * math.pi)
    assert math.isclose(s.real / math.sqrt(s.imag), lim["coefficient"](theta), rel_tol=2e-3)
    # torque drive, point shear, k1 = k2 = 0: conservative, Re = 0
    c = cfg(motor="torque", motor_lag=0.002, k1=0.0, k2=0.0)
    for n in (50, 200):
        assert abs(chain_full(c, n).real) < 1e-9
    # lag drive: Re -> 0 like omega^-1
    c = cfg(motor_lag=0.002)
    lim = A.chain_real_part_limit(c)
    s = chain_full(c, 300)
    assert math.isclose(s.real * s.imag, lim["constant"], rel_tol=1e-3)


@pytest.mark.slow
def test_fast_real_roots():
    sig = ALPHA**1.5 / (2 * CK**2)
    for c, sign in ((cfg(), -1), (cfg(k=-K), 1), (cfg(payload_ratio=0.5), -1)):
        fr = A.fast_real_roots(c)
        assert len(fr["roots"]) == 1 and math.isclose(fr["leading"][0], sign * sig)
        r = fr["roots"][0]
        assert math.isclose(full_root(c, r + 1e-6j).real, r, rel_tol=1e-9)
    # gauges: two far real roots, K' h(u) = 1
    c = cfg(sensor="gauges")
    fr = A.fast_real_roots(c)
    assert len(fr["roots"]) == 2 and all(x < 0 for x in fr["roots"])
    for r, r0 in zip(sorted(fr["roots"]), sorted(fr["leading"])):
        assert math.isclose(full_root(c, r + 1e-6j).real, r, rel_tol=1e-9)
        assert math.isclose(r, r0, rel_tol=1e-3)
    # Kelvin-Voigt: the fast root moves into (-1/eta, 0)
    c = cfg(kelvin_voigt=1e-5)
    fr = A.fast_real_roots(c)
    (r,) = fr["roots"]
    assert -1e5 < r < 0 and math.isclose(full_root(c, r + 1e-6j).real, r, rel_tol=1e-9)
    assert fr["R_negative"] == math.inf
    # no far real roots: strain, torque, shear_rate
    for c in (
        cfg(controller="strain"),
        cfg(motor="torque", motor_lag=0.002, k1=0.0, k2=0.0),
        cfg(motor_lag=0.002, controller="shear_rate"),
    ):
        assert A.fast_real_roots(c)["roots"] == []


def test_kelvin_voigt_real_chains():
    for c in (cfg(kelvin_voigt=1e-5), cfg(sensor="gauges", kelvin_voigt=1e-5)):
        for which in ("far", "near"):
            for n in (50, 200):
                r = A.kv_real_chain(c, n, which)
                s = full_root(c, r * (1 + 1e-10) + 1e-6j)
                ref = abs(s.real + 1e5) if which == "near" else abs(s.real)
                assert abs(s.real - r) <= 1e-9 * ref and abs(s.imag) < 1e-6
    c = cfg(kelvin_voigt=1e-5)
    s = A.kv_real_chain(c, 200, "far")
    assert math.isclose(A.kv_real_chain(c, 200, "far", method="series"), s, rel_tol=1e-6)


@pytest.mark.slow
def test_loop_gain():
    c = cfg(motor_lag=0.002, viscous_damping=1.0)
    g = A.high_frequency_loop_gain(c)
    assert math.isclose(g, 4 * CK / (0.002 * math.sqrt(ALPHA) * L * 1.0))
    b0 = (100 * math.pi + math.pi / 2) / L
    w0 = math.sqrt(ALPHA) * b0**2
    w = w0 + np.linspace(-20, 20, 4001)
    gmax = max(abs(A.loop_gain(c, 1j * x)) for x in w)
    assert math.isclose(gmax, g, rel_tol=2e-3)
    assert A.delay_robust(c) is False
    assert A.delay_robust(cfg(motor_lag=0.002, viscous_damping=40.0)) is True
    for c in (
        cfg(kelvin_voigt=1e-5),
        cfg(sensor="gauges", kelvin_voigt=1e-5),
        cfg(motor_lag=0.002, kelvin_voigt=1e-5),
    ):
        assert A.high_frequency_loop_gain(c) == 0.0 and A.delay_robust(c) is True
        g1 = max(abs(A.loop_gain(c, 1j * x)) for x in np.linspace(1e6, 1.1e6, 300))
        g2 = max(abs(A.loop_gain(c, 1j * x)) for x in np.linspace(1e7, 1.1e7, 300))
        assert g2 < g1 < 1.0
    for c in (
        cfg(),
        cfg(sensor="gauges"),
        cfg(controller="strain", k=-K),
        cfg(viscous_damping=1.0),
        cfg(sensor="gauges", viscous_damping=1.0),
    ):
        assert A.high_frequency_loop_gain(c) == math.inf and A.delay_robust(c) is False
    for c in (
        cfg(motor_lag=0.002),
        cfg(controller="strain"),
        cfg(motor="torque", motor_lag=0.002, k1=0.0, k2=0.0),
    ):
        assert A.delay_robust(c) is None  # not exponentially stable at tau_d = 0


def test_delayed_lag_chain():
    c = cfg(motor_lag=0.002, viscous_damping=1.0)
    td = 1e-4
    worst = -math.inf
    for n in (50, 51, 100):
        s = chain_full(c, n)
        for j in range(1, 11):  # continuation in the delay
            s = full_root(c, s, td * j / 10)
        assert abs(s.real - A.delayed_chain_re(c, n, td)) < 0.05
        assert abs(s.real - A.chain_root(c, n, tau_d=td).real) < 1e-6
        worst = max(worst, s.real)
    assert worst > 10.0  # unstable for a small delay


def test_delayed_ideal_servo_roots_grow():
    c = A.normalize(cfg())
    td = 1e-4
    res = []
    for j in (100, 1000):
        w = (j + 0.5) * math.pi / td
        b = (w / math.sqrt(ALPHA)) ** 0.5
        sig0 = math.log(CK * b / math.sqrt(ALPHA)) / td
        for sg in (sig0, 2 * sig0, 0.5 * sig0):
            b0 = np.sqrt(-1j * complex(sg, w) / math.sqrt(ALPHA))
            bb = A._secant(lambda x: A._reduced(c, x, td), b0)
            if abs(A._reduced(c, bb, td)) < 1e-9 * abs(A._reduced(c, bb * (1 + 1e-6), td)):
                break
        else:
            raise AssertionError("reduced delay equation: no root")
        sr = complex(A._s_of_beta(c, bb))
        s = full_root(c, sr, td)
        assert abs(s - sr) < 1e-6 * abs(s)
        res.append(s.real)
    assert 0 < res[0] < res[1]
