"""Seeded randomized agreement over the parameter space: exact spectrum vs the
independent collocation oracle (1e-8), modal N = 32 and FEM 64 (1e-6 on every resolved
value; no resolved value spurious), and the same stability verdict from all."""

import numpy as np
import pytest

from shearopt import exact_spectrum

from .agreement import compare, oracle_spectrum, random_case

SEED = 20261214
N_CASES = 24


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(SEED)
    return [random_case(rng) for _ in range(N_CASES)]


@pytest.mark.slow
@pytest.mark.parametrize("i", range(N_CASES))
def test_random_case(cases, i):
    p, g = cases[i]
    r = compare(p, g, fem=(i % 3 == 0))
    assert r.n_compared >= 4
    assert r.collocation < 1e-8, (p, g, r)
    assert r.modal < 1e-6, (p, g, r)
    assert r.modal_missed < 1e-6, (p, g, r)
    assert r.fem < 1e-6, (p, g, r)
    assert r.verdicts_agree, (p, g, r.verdicts)
    assert r.verdicts["modal"] != "undecided", (p, g, r.verdicts)


#: Cases of ``benchmarks/bench_agreement.py --cases 1000`` (seed 20261214) that failed
#: before the contour sampling resolved beta(s) l near the Kelvin-Voigt point (84, 188:
#: the argument principle aliased whole turns there and miscounted) and before the
#: comparison covered the roots left of -1/eta (477, 564). Case 987 (viscous damping,
#: lag, gauges, k < 0): the FEM's mode-4 pair is unstable but 1.3e-6 from the 2N mesh,
#: so unresolved; its verdict is now 'undecided', never 'exponentially stable'.
BENCH_CASES = [84, 188, 477, 564, 987]


@pytest.mark.slow
@pytest.mark.parametrize("i", BENCH_CASES)
def test_bench_case(i):
    p, g = random_case(np.random.default_rng([SEED, i]))
    r = compare(p, g, fem=True)
    assert r.collocation < 1e-8, (i, r)
    assert r.modal < 1e-6, (i, r)
    assert r.fem < 1e-6, (i, r)
    assert r.verdicts_agree, (i, r.verdicts)
    if i == 987:
        assert r.verdicts["exact"] == "unstable"
        assert r.verdicts["fem"] == "undecided"


@pytest.mark.slow
def test_count_near_kelvin_voigt_point():
    """The winding number of F around a thin box just right of -1/eta (F analytic, no
    zero there) is 0, as a dense 200001-point unwrap of arg F on each edge says
    independently; the adaptive sampler once counted -8 here (bench case 188)."""
    from shearopt.spectrum.characteristic import F_scaled, Loop
    from shearopt.spectrum.exact import _count_box

    p, g = random_case(np.random.default_rng([SEED, 188]))
    loop = Loop.of(p, g)
    acc = -1.0 / loop.eta
    box = (acc * (1 - 1e-3), acc * (1 - 2e-3), -1539.7856710039737, 1539.7856710039737)
    re0, re1, im0, im1 = box
    corners = [complex(re0, im0), complex(re1, im0), complex(re1, im1), complex(re0, im1)]
    dense = 0.0
    for a, b in zip(corners, corners[1:] + corners[:1]):
        z = a + (b - a) * np.linspace(0.0, 1.0, 200001)
        ph = np.unwrap(np.angle(F_scaled(loop, z)[0]))
        dense += ph[-1] - ph[0]
    assert round(dense / (2 * np.pi)) == 0
    assert abs(_count_box(loop, box)) < 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("i", [84, 188, 211])
def test_default_window_counts_close_with_kelvin_voigt(i):
    """exact_spectrum's default window (stopping 0.1 % right of -1/eta) once refused
    these cases ('counts 29 zeros ... but 13 were found'); its count now closes and its
    values are the collocation oracle's (those right of the window's left edge)."""
    p, g = random_case(np.random.default_rng([SEED, i]))
    om0 = np.sqrt(p.alpha) / p.length**2
    omega_max = 1.2 * om0 * (4.5 * np.pi) ** 2
    ex = exact_spectrum(p, g, omega_max=omega_max)
    assert ex.counted == len(ex)
    col = oracle_spectrum(p, g)
    low = ex.values[np.abs(ex.values) <= 100 * om0]
    d = np.abs(low[:, None] - col[None, :]).min(axis=1) / np.maximum(np.abs(low), 1e-3 * om0)
    assert d.max() < 1e-8
