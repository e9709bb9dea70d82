"""The digital shear filter of the motion design (shearopt.design.filter).

Oracles: Jury's stability test against the roots of the denominator (np.roots), and
the filtered loop's matrix against the filter run as its own difference equation
(f_j = b0 s_j + b1 s_{j-1} + b2 s_{j-2} - a1 f_{j-1} - a2 f_{j-2}, the definition of
scipy.signal.lfilter's (b, a)) inside a step-by-step run of the sampled loop.
"""

from __future__ import annotations

import numpy as np
import pytest

from shearopt.design.filter import ShearFilter, filtered_closed_loop, filtered_closed_loops
from shearopt.design.metrics import batch_radii
from shearopt.params import ArmParams, Gains
from shearopt.sampled import sampled_loop


def test_jury_test_equals_the_roots_of_the_denominator():
    rng = np.random.default_rng(3)
    checked = 0
    for a1, a2 in rng.uniform(-2.5, 2.5, size=(4000, 2)):
        mod = np.abs(np.roots([1.0, a1, a2])).max()
        if abs(mod - 1.0) < 1e-9:
            continue  # on the circle to round-off: either verdict is right
        checked += 1
        if mod < 1.0:
            ShearFilter((1.0, 0.0, 0.0), (1.0, a1, a2))
        else:
            with pytest.raises(ValueError, match="unit circle"):
                ShearFilter((1.0, 0.0, 0.0), (1.0, a1, a2))
    assert checked > 3900


def test_from_poles_zeros_has_unit_dc_gain_and_its_poles():
    f = ShearFilter.from_poles_zeros(0.8, 0.5, 1.0, 2.0)
    assert abs(f.response(0.0, 0.008) - 1.0) < 1e-14
    poles = np.sort_complex(np.roots(f.a))
    assert np.allclose(poles, np.sort_complex(0.8 * np.exp([-0.5j, 0.5j])), atol=1e-14)


def _loop():
    return sampled_loop(ArmParams.paper().replace(damping_ratio=0.01), 0.008, 8)


def test_batched_filtered_loops_equal_the_single_builder():
    lp = _loop()
    rng = np.random.default_rng(1)
    g = np.column_stack([rng.uniform(0, 2, 7), rng.uniform(10, 100, 7), rng.uniform(0.1, 2, 7)])
    filts = [ShearFilter.from_poles_zeros(*row) for row in rng.uniform(0, 0.9, size=(7, 4))]
    coef = np.stack([f.coefficients for f in filts])
    batch = filtered_closed_loops(lp, g, coef)
    for i in range(7):
        assert np.array_equal(batch[i], filtered_closed_loop(lp, g[i], filts[i]))
    rho, _ = batch_radii(lp, g, coef)
    single = [
        np.abs(np.linalg.eigvals(filtered_closed_loop(lp, g[i], filts[i]))).max() for i in range(7)
    ]
    assert np.allclose(rho, single, rtol=1e-12)


def test_filtered_loop_matrix_is_the_filter_difference_equation():
    lp = _loop()
    gains = Gains(0.6, 79.2, 0.5)
    filt = ShearFilter.from_poles_zeros(0.7, 0.9, 0.95, 2.4)
    A = filtered_closed_loop(lp, gains, filt)
    n = lp.Ad.shape[0]
    rng = np.random.default_rng(2)
    xi = rng.normal(size=n)
    z = np.concatenate([xi, [0.0, 0.0]])  # filter at rest: no past s, no past f
    b, a = filt.b, filt.a
    s_hist, f_hist = [0.0, 0.0], [0.0, 0.0]  # s_{j-1}, s_{j-2}; f_{j-1}, f_{j-2}
    for _ in range(40):
        s = float(lp.Cy[2] @ xi)
        f = b[0] * s + b[1] * s_hist[0] + b[2] * s_hist[1] - a[1] * f_hist[0] - a[2] * f_hist[1]
        v = -gains.k1 * (lp.Cy[0] @ xi) - gains.k2 * (lp.Cy[1] @ xi) - gains.k * f
        xi = lp.Ad @ xi + lp.Bd * v
        s_hist, f_hist = [s, s_hist[0]], [f, f_hist[0]]
        z = A @ z
        assert np.allclose(z[:n], xi, rtol=1e-10, atol=1e-12 * np.abs(xi).max())


def test_identity_filter_keeps_the_unfiltered_spectrum():
    lp = _loop()
    gains = Gains.paper_set_point()
    plain = np.linalg.eigvals(lp.closed_loop(gains))
    with_f = np.linalg.eigvals(filtered_closed_loop(lp, gains, ShearFilter.identity()))
    # the same spectrum plus the two filter states at z = 0
    assert (np.abs(with_f) < 1e-12).sum() == (np.abs(plain) < 1e-12).sum() + 2
    big_p, big_f = plain[np.abs(plain) >= 1e-12], with_f[np.abs(with_f) >= 1e-12]
    assert big_p.size == big_f.size
    assert np.abs(big_p[:, None] - big_f[None, :]).min(axis=1).max() < 1e-9
