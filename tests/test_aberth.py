"""The structured root kernel (shearopt.maps.aberth): all N-mode eigenvalues from the
loop function by Aberth-Ehrlich iterations, against dense eigenvalues, its fallback,
and maps computed with it.

Oracle: LAPACK's dense eigenvalues (``np.linalg.eigvals`` of the closed-loop matrices
built from the gain polynomial, :func:`shearopt.maps.kernel._eigvals`), an independent
computation from the matrices rather than from the loop function. Dense values lose
digits where the matrices (norm 1e4-1e14) dwarf a root, so each is polished by Newton
steps on the loop function D (``shearopt.structure.newton_batch``, as the map kernel
does) and the polish is kept only where it moves the dense value by less than 1e-6
relative (Newton on D jumps away from roots that are poles of prod (x - p_j), i.e.
structural zeros). Sampled roots below 1e-10 (the held velocity, the delay buffer and
Kelvin-Voigt-damped modes, whose dense values are round-off of size eps ||Ad|| n) are
compared absolutely, as compute_chunk treats them.
"""

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from shearopt import ArmParams, Gains, exact_spectrum
from shearopt.maps import map_point, stability_map
from shearopt.maps.aberth import continuation, numba_available, structured_roots
from shearopt.maps.kernel import MapConfig, _eigvals, compute_chunk, prepare
from shearopt.structure import newton_batch

# numba compiles the kernel once per checkout (8 s): on one worker, not on both
pytestmark = pytest.mark.xdist_group("numba")

PAPER = ArmParams.paper()
CASES = {
    "ideal": (PAPER, None, False),
    "ideal-damped": (PAPER.replace(kelvin_voigt=1e-4, viscous_damping=0.5), None, False),
    "lag": (PAPER.replace(motor_lag=0.002), None, False),
    "lag-kelvin-voigt": (PAPER.replace(motor_lag=0.002, kelvin_voigt=1e-4), None, False),
    "torque": (PAPER.replace(motor="torque", motor_lag=0.002), None, False),
    "torque-viscous": (
        PAPER.replace(motor="torque", motor_lag=0.002, viscous_damping=0.5),
        None,
        False,
    ),
    "sampled": (PAPER.replace(damping_ratio=0.01), 0.008, False),
    "sampled-undamped": (PAPER, 0.008, False),
    "sampled-delay": (PAPER.replace(damping_ratio=0.01), 0.008, True),
    "sampled-lag-kv-delay": (PAPER.replace(motor_lag=0.002, kelvin_voigt=1e-4), 0.008, True),
}
#: the test map: a C-ordered grid, as a chunk of stability_map lays it out
GRID = np.stack(
    np.meshgrid(np.linspace(0.05, 3.0, 5), [10.0, 79.2, 300.0], [0.5, 2.0], indexing="ij"), -1
).reshape(-1, 3)
RTOL = 1e-10
#: largest share of points allowed to take the dense fallback on the test grid: a
#: property of the method (the structured path serves the map), not a path assertion;
#: on an AVX-512 CPU (OpenBLAS SkylakeX) 1 of 12 sampled-delay points falls back
MAX_FALLBACK = 0.25


def oracle(cfg, gains):
    """Dense eigvals, polished by Newton on D where that stays within 1e-6 relative."""
    pr = prepare(cfg)
    ev, ok = _eigvals(cfg, gains)
    assert ok.all()
    pol, _ = newton_batch(pr.fn, ev, gains, iterations=12)
    keep = np.isfinite(pol) & (np.abs(pol - ev) <= 1e-6 * np.abs(ev))
    return np.where(keep, pol, ev)


def worst_error(cfg, got, ref):
    """Largest relative distance over matched pairs (optimal assignment per point)."""
    pr = prepare(cfg)
    sampled = cfg.sample_time is not None
    floor = 1e-9 if sampled else 1e-6 * pr.omega1
    worst = 0.0
    for a, b in zip(got, ref):
        cost = np.abs(a[:, None] - b[None, :])
        i, j = linear_sum_assignment(cost)
        err = cost[i, j] / np.maximum(np.abs(b[j]), floor)
        if sampled:  # structural zeros: both below 1e-10
            tiny = np.abs(b[j]) < 1e-10
            err = np.where(tiny, np.where(np.abs(a[i]) < 1e-10, 0.0, np.inf), err)
        worst = max(worst, float(err.max()))
    return worst


@pytest.mark.parametrize("case", list(CASES))
def test_roots_match_polished_dense_eigenvalues(case):
    p, T, delay = CASES[case]
    cfg = MapConfig(p, 8, True, T, delay)
    got = structured_roots(cfg, GRID)
    assert got.backend == ("numba" if numba_available() else "numpy")
    assert got.ok.all() and got.roots.shape == (GRID.shape[0], prepare(cfg).fn.n_roots)
    # the answer, whichever path each point took: a point whose Aberth roots fail their
    # own check gets the dense values, and which points do depends on rounding (BLAS
    # kernel, CPU): tests/test_aberth.py asserts no path, only the tolerance and that
    # the structured path carries most of the map (else it would be no faster)
    assert worst_error(cfg, got.roots, oracle(cfg, GRID)) <= RTOL
    assert got.fallback.mean() <= MAX_FALLBACK


@pytest.mark.parametrize("case", ["lag", "sampled-delay"])
def test_numpy_backend_matches(case):
    p, T, delay = CASES[case]
    cfg = MapConfig(p, 6, True, T, delay)
    got = structured_roots(cfg, GRID[:12], backend="numpy")
    assert got.backend == "numpy" and got.ok.all()
    assert got.fallback.mean() <= MAX_FALLBACK
    assert worst_error(cfg, got.roots, oracle(cfg, GRID[:12])) <= RTOL


def test_fallback_when_aberth_is_made_to_fail():
    """One sweep cannot meet the step tolerance: every point but none is missed, each
    gets exactly the dense values."""
    cfg = MapConfig(PAPER, 8, True, None, False)
    got = structured_roots(cfg, GRID, iterations=1)
    assert got.fallback.all() and got.ok.all()
    np.testing.assert_array_equal(got.roots, _eigvals(cfg, GRID)[0])


def test_fallback_at_a_double_root():
    """k1 = k2 = 0: the integrator chain gives a double root, at s = 0 (continuous) or
    z = 1 (sampled). The approximations meet there (to ~1e-19 1/s, or exactly on the
    rigid block's pole), fail the separation check and the point gets the dense values
    (so a knife-edge verdict such as rate = 0 against a tail law of 0 is the dense
    kernel's); the neighbours stay structured."""
    g = np.array([[0.85, 79.2, 0.5], [0.85, 0.0, 0.0], [0.9, 79.2, 0.5]])
    for T in (None, 0.008):
        cfg = MapConfig(PAPER.replace(damping_ratio=0.01), 8, True, T, False)
        got = structured_roots(cfg, g, prev=[-1, 0, 0])
        # the double root cannot pass the separation check: dense there, by design
        assert got.fallback[1]
        np.testing.assert_array_equal(got.roots[1], _eigvals(cfg, g[1:2])[0][0])
        # the neighbours: right to the tolerance, whichever path rounding sent them
        keep = [0, 2]
        assert worst_error(cfg, got.roots[keep], oracle(cfg, g[keep])) <= RTOL


def test_overflow_point_is_nan_not_fatal():
    g = np.array([[0.85, 79.2, 0.5], [1e200, 79.2, 0.5]])
    got = structured_roots(MapConfig(PAPER, 6, True, None, False), g)
    assert got.ok.tolist() == [True, False] and np.isnan(got.roots[1]).all()


def test_input_delay_uses_dense():
    """e^{-s tau_d} makes D transcendental: no structured path, dense for all points."""
    cfg = MapConfig(PAPER.replace(input_delay=0.001), 6, True, None, False)
    got = structured_roots(cfg, GRID[:3])
    assert got.backend == "dense" and got.fallback.all()


def test_continuation_order():
    prev = continuation(GRID)  # shape (5, 3, 2)
    assert prev[0] == -1 and (prev[1:] >= 0).all() and (prev < np.arange(GRID.shape[0])).all()
    steps = np.count_nonzero(GRID[1:] != GRID[prev[1:]], axis=1)
    assert (steps == 1).all()  # one gain changes by one grid step
    shuffled = GRID[np.random.default_rng(1).permutation(GRID.shape[0])]
    np.testing.assert_array_equal(continuation(shuffled), np.arange(GRID.shape[0]) - 1)


@pytest.mark.parametrize(
    "p,T,delay",
    [
        (PAPER, None, False),
        (PAPER.replace(motor_lag=0.002), None, False),
        (PAPER.replace(damping_ratio=0.01), 0.008, True),
    ],
    ids=["ideal", "lag", "sampled-delay"],
)
def test_map_with_structured_kernel_equals_dense(p, T, delay):
    """Same verdicts; the decay rate to 1e-9 relative (k1 = 0, k2 = 0 and an overflowing
    gain included: fallback points)."""
    axes = dict(k=[-0.5, 0.3, 0.85, 2.0, 1e200], k1=[0.0, 79.2, 300.0], k2=[0.0, 0.5])
    kw = dict(n_modes=6, sample_time=T, delay=delay, executor="serial", progress=False)
    a = stability_map(p, **axes, **kw)
    b = stability_map(p, **axes, kernel="structured", **kw)
    for name in ("stable", "converged"):
        np.testing.assert_array_equal(a[name].values, b[name].values)
    # the verdict's reason; 4 and 5 (the vibration metrics: no oscillatory value resolved
    # to 1e-3, or a less damped one unresolved) depend on which borderline 6-mode values
    # pass that loose check
    verdict = [np.where(d.reason.values >= 4, 0, d.reason.values) for d in (a, b)]
    np.testing.assert_array_equal(*verdict)
    np.testing.assert_allclose(b.decay_rate.values, a.decay_rate.values, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.rate.values, a.rate.values, rtol=1e-9, atol=1e-12)


def test_kernel_argument_is_validated():
    with pytest.raises(ValueError, match="kernel"):
        stability_map(PAPER, kernel="eig", progress=False)
    with pytest.raises(ValueError, match="kernel"):
        MapConfig(PAPER, 6, True, None, False, kernel="aberth")
    with pytest.raises(ValueError, match="backend"):
        structured_roots(MapConfig(PAPER, 6, True, None, False), GRID[:2], backend="cuda")


def test_huge_shear_gain_structured_matches_exact_spectrum():
    """k = 1e6: matrices of norm ~1e11, where dense eigvals misplace the decisive pair
    by ~1 % (and the map reads 'not converged'); the structured roots give the exact
    spectrum's abscissa (characteristic function of the PDE, shearopt.exact) to 1e-9."""
    p = PAPER.replace(motor_lag=0.002, viscous_damping=1.0)
    g = np.array([[1e6, 300.0, 0.5]])
    ex = exact_spectrum(p, Gains(*g[0]), omega_max=3000.0)
    got = map_point(p, Gains(*g[0]), n_modes=12)
    cfg = MapConfig(p, 12, True, None, False, kernel="structured")
    out = compute_chunk(cfg, g)
    assert out["rate"][0] == pytest.approx(ex.abscissa, rel=1e-9)
    assert bool(out["converged"][0]) and not got["converged"]  # dense: not resolved
