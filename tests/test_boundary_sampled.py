"""Exact D-decomposition boundaries and the sampled-data loop."""

import numpy as np
import pytest

from shearopt import Gains, ModalModel
from shearopt.boundary import stability_boundary
from shearopt.maps import stability_map
from shearopt.sampled import sampled_loop, scan_shear_gain


def test_exact_k1_boundary_is_the_low_frequency_routh_line(paper):
    """At low frequency the beam is a rigid mass: alpha w'''(0) = l x_tt, so the loop is
    (c k l / alpha) x''' + x'' + c k1 x' + c k2 x = 0; Routh: k1 > c l k2 k / alpha.
    The exact D-decomposition line must have that slope, crossing at omega = sqrt(c k2)."""
    bd = stability_boundary(paper, {"k2": 0.5}, ("k", "k1"), omega_max=200.0, n_omega=4000)
    lines = [ln for ln in bd.general_lines if abs(ln[1]) > 0.5]
    assert len(lines) == 1
    ca, cb, c0, w = lines[0]
    slope = -ca / cb
    # the rigid-beam reduction is exact up to (omega0 / omega1)^2 = (0.215 / 86.8)^2 = 6e-6
    assert slope == pytest.approx(paper.servo_gain * paper.length * 0.5 / paper.alpha, rel=2e-5)
    assert w == pytest.approx(np.sqrt(paper.servo_gain * 0.5), rel=1e-6)
    assert c0 == pytest.approx(0.0, abs=1e-12)


@pytest.mark.slow
def test_map_boundary_agrees_with_exact_within_grid(paper):
    """Along k1 at fixed k, the modal map's stability edge lies in the grid cell that
    contains the exact line."""
    bd = stability_boundary(paper, {"k2": 0.5}, ("k", "k1"), omega_max=200.0, n_omega=4000)
    ca, cb, c0, _ = [ln for ln in bd.general_lines if abs(ln[1]) > 0.5][0]
    k1 = np.linspace(0.0, 0.01, 41)
    ks = np.array([2.0, 10.0, 20.0])
    ds = stability_map(paper, k=ks, k1=k1, k2=0.5, n_modes=16, executor="serial", progress=False)
    for k in ks:
        st = ds.stable.sel(k=k, k2=0.5).values
        i = int(np.argmax(st))  # first stable grid point
        assert not st[:i].any() and st[i:].all()
        exact = (c0 - ca * k) / cb
        assert k1[i - 1] <= exact <= k1[i]


def test_k_k2_slice_has_no_boundary_for_positive_gains(paper):
    """(k, k2) at k1 = 79.2: stable for every k > 0, k2 > 0 in the map and the exact
    boundary has only the k = 0 and k2 = 0 lines in that quadrant."""
    bd = stability_boundary(paper, {"k1": 79.2}, ("k", "k2"), omega_max=5000.0, n_omega=4000)
    assert ("k", 0.0) in bd.lines and any(n == "k2" and v == 0 for n, v in bd.lines)
    assert len(bd.segments_in((0.0, 20.0), (0.0, 5000.0))) == 0
    ds = stability_map(
        paper,
        k=np.linspace(0.5, 20, 5),
        k1=79.2,
        k2=np.linspace(1, 5000, 5),
        n_modes=12,
        executor="serial",
        progress=False,
    )
    assert ds.stable.all()


def test_sampled_converges_to_continuous_as_T_to_0(paper, paper_gains):
    """Lowest eigenvalues of the sampled loop, as log(mu)/T, approach the continuous ones
    at first order in T (forward-rectangle integral and the hold's half-period lag)."""
    p = paper.replace(damping_ratio=0.01)
    m = ModalModel(p, 6)
    ev = m.eigenvalues(paper_gains)
    target = ev[ev.imag > 0][np.argsort(ev[ev.imag > 0].imag)][0]
    ts = np.array([4e-4, 2e-4, 1e-4, 5e-5])
    errs = []
    for T in ts:
        mu = np.linalg.eigvals(sampled_loop(p, T, 6).closed_loop(paper_gains))
        lam = np.log(mu.astype(complex)) / T
        errs.append(np.min(np.abs(lam - target)) / abs(target))
    order = np.polyfit(np.log(ts), np.log(errs), 1)[0]
    assert order == pytest.approx(1.0, abs=0.15)
    assert errs[-1] < 1e-2


def test_ideal_sampled_jump_matches_lag_limit(paper, paper_gains):
    """The ideal servo's velocity-jump discretization is the limit of a vanishing motor
    lag (an independent code path: the lag model is discretized by expm of A)."""
    p = paper.replace(damping_ratio=0.01)
    a_ideal = sampled_loop(p, 0.008, 4).closed_loop(paper_gains)
    mu_ideal = np.sort(np.abs(np.linalg.eigvals(a_ideal)))
    mu_lag = np.sort(
        np.abs(
            np.linalg.eigvals(
                sampled_loop(p.replace(motor_lag=1e-7), 0.008, 4).closed_loop(paper_gains)
            )
        )
    )
    np.testing.assert_allclose(mu_lag[-8:], mu_ideal[-8:], rtol=1e-4)


def test_critical_gain_converged_and_damping_needed(paper):
    """Paper's PI gains at T = 8 ms: undamped -> no stable k; 1 % damping -> stable up to
    k* ~ 1.24 (the paper's 0.85 inside), the same with N = 16 and 32 to 1e-3."""
    assert scan_shear_gain(paper, n_modes=16, k_max=3.0, n_grid=61).critical_gain is None
    p = paper.replace(damping_ratio=0.01)
    k16 = scan_shear_gain(p, n_modes=16, k_max=3.0, n_grid=61).critical_gain
    k32 = scan_shear_gain(p, n_modes=32, k_max=3.0, n_grid=61).critical_gain
    assert k16 is not None and k32 is not None
    assert k16 == pytest.approx(k32, rel=1e-3)
    assert 0.85 < k32 < 3.0
    assert sampled_loop(p, n_modes=32).spectral_radius(Gains(0.85, 79.2, 0.5)) < 1
    # the independent discretization (Hermite FEM in the same 8 ms loop) has the same k*
    from shearopt.fem import FEMModel, fem_held_plant

    fem_loop = sampled_loop(p, 0.008, plant=fem_held_plant(FEMModel(p, 32)))

    def rho(k):
        return fem_loop.spectral_radius(Gains(k, 79.2, 0.5))

    assert rho(0.995 * k32) < 1 < rho(1.005 * k32)


def test_delay_adds_a_state(paper):
    lp = sampled_loop(paper, 0.008, 4, delay=True)
    assert lp.state_names[-1] == "V_prev1" and lp.computation_delay == 0.008
    assert lp.closed_loop(Gains(0.1, 79.2, 0.5)).shape[0] == len(lp.state_names)
    with pytest.raises(ValueError, match="sample_time"):
        sampled_loop(paper, 0.0, 4)


_SCAN_CASES = [
    # (params changes, k1, k2, k_max, N)
    ({}, 79.2, 0.5, 3.0, 16),  # undamped: poles on the unit circle
    ({"damping_ratio": 0.01}, 79.2, 0.5, 6.0, 16),
    # k2 = 0: an eigenvalue exactly at z = 1 (a pole of G on the circle), few angle gaps
    ({"damping_ratio": 0.01}, 79.2, 0.0, 6.0, 4),
    ({"damping_ratio": 0.01, "sensor": "gauges"}, 79.2, 0.5, 6.0, 16),
    ({"damping_ratio": 0.01, "motor_lag": 0.005}, 79.2, 0.5, 6.0, 32),  # deflated tiny roots
    ({"damping_ratio": 0.02, "motor": "torque", "motor_lag": 0.01}, 79.2, 0.5, 6.0, 8),
    ({"damping_ratio": 0.03, "controller": "strain"}, 300.0, 5.0, 30.0, 8),
    ({"damping_ratio": 0.02, "input_delay": 0.004}, 79.2, 0.5, 30.0, 8),
    # stable intervals away from k = 0 (found by a random search of 150 loops, all agreeing)
    (
        {"damping_ratio": 0.03, "motor_lag": 0.002, "input_delay": 0.002},
        2898.186,
        168.67,
        11.096,
        6,
    ),
    ({"damping_ratio": 0.1}, 2835.074, 48.771, 34.23, 6),
    (
        {"damping_ratio": 0.1, "motor_lag": 0.01, "sensor": "gauges", "input_delay": 0.002},
        2686.422,
        137.902,
        30.45,
        6,
    ),
]


@pytest.mark.parametrize(
    "changes,k1,k2,k_max,n",
    [
        c if i in (1, 2, 8) else pytest.param(*c, marks=pytest.mark.slow)
        for i, c in enumerate(_SCAN_CASES)
    ],
)
def test_root_locus_scan_equals_the_grid_scan(paper, changes, k1, k2, k_max, n):
    # oracle: rho(A_cl) on a 2001-point grid, each sign change of rho - 1 refined by Brent
    p = paper.replace(**changes)
    grid = scan_shear_gain(p, k1, k2, n_modes=n, k_max=k_max, n_grid=2001, method="grid")
    locus = scan_shear_gain(p, k1, k2, n_modes=n, k_max=k_max)
    assert len(locus.intervals) == len(grid.intervals)
    if grid.intervals:
        np.testing.assert_allclose(locus.intervals, grid.intervals, rtol=1e-9, atol=1e-12)
    if grid.critical_gain is None:
        assert locus.critical_gain is None
    else:
        assert locus.critical_gain == pytest.approx(grid.critical_gain, rel=1e-9)
    assert locus.k.size < 50  # a few spectra, not a grid


def test_critical_damping_on_the_interpolated_plant(paper):
    from shearopt.sampled import _damping_family, critical_damping, held_plant

    at = _damping_family(paper, 8, 0.2)
    assert at is not None
    for z in (0.003, 0.0071, 0.15):
        direct = held_plant(paper.replace(damping_ratio=z), 8)
        for f in ("F", "H", "J", "Jv", "Cy"):
            np.testing.assert_allclose(getattr(at(z), f), getattr(direct, f), rtol=1e-12, atol=1e-9)
    gains = Gains(0.85, 79.2, 0.5)
    z = critical_damping(paper, gains, n_modes=8, tol=1e-5)
    assert z is not None

    # oracle: the loop built directly (no interpolation) either side of the answer
    def rho(zeta):
        return sampled_loop(paper.replace(damping_ratio=zeta), n_modes=8).spectral_radius(gains)

    assert rho(z) < 1.0 < rho(z - 2e-5)


@pytest.mark.parametrize("kw,word", [({"zeta_max": 0.0}, "zeta_max"), ({"tol": -1.0}, "tol")])
def test_critical_damping_bad_input(paper, kw, word):
    from shearopt.sampled import critical_damping

    with pytest.raises(ValueError, match=word):
        critical_damping(paper, Gains(0.85, 79.2, 0.5), n_modes=4, **kw)
