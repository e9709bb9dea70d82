"""The CI check of the paper's analytic bounds (17)-(18).

Draws 2000 random gain points inside the bounds, for each lambda1 (computed and the
paper's 246.74), and requires every one to be stable in the continuous modal model
(N = 16, residual form). Also measures how conservative the bounds are: the share of
points outside them that are stable anyway (asserted to be large, since
the exact boundary k1 > c l k2 k / alpha is a quarter of (18)'s lower bound and (18)'s
upper bound and (17) are not boundaries at all).

The draw is limited to k1 <= 1e4 V/m (cart bandwidth c k1 <= 925 1/s, ten times the
first mode). Inside (18) at larger k1 the cart is nearly clamped and the first mode's
decay rate falls like 1/k1^2 (-4.4e-11 1/s at k1 = 5.9e6, confirmed by the exact
spectrum): still negative, but below what any eigensolver certifies in a matrix whose
norm is 1e11; ``test_decay_vanishes_inside_bounds`` records that.
"""

import numpy as np
import pytest

from shearopt import PAPER_LAMBDA1, ArmParams, Gains, exact_spectrum, first_eigenvalue, paper_bounds
from shearopt.bounds import bounds_hold
from shearopt.maps import MapConfig, compute_chunk

K1_CAP = 1e4


def _inside(params, lam1, n, rng):
    c, length, alpha = params.servo_gain, params.length, params.alpha
    k = 10 ** rng.uniform(-3, 1.7, n)
    k2 = rng.uniform(0, 1, n) * lam1 / (2 * c)
    lo = 4 * length / alpha * c * k2 * k
    hi = alpha / (k * length * c * c)
    lo, top = np.log(np.maximum(lo, 1e-9)), np.log(np.minimum(hi, K1_CAP))
    k1 = np.exp(lo + rng.uniform(0, 1, n) * (top - lo))
    g = np.stack([k, k1, k2], axis=1)
    ok = bounds_hold(params, k, k1, k2, lam1) & (top > lo)
    return g[ok][:n]


@pytest.mark.slow
@pytest.mark.parametrize("which", ["computed", "quoted"])
def test_points_inside_bounds_are_stable(which):
    p = ArmParams.paper()
    lam1 = first_eigenvalue(p) if which == "computed" else PAPER_LAMBDA1
    rng = np.random.default_rng(17 if which == "computed" else 18)
    g = _inside(p, lam1, 4000, rng)[:2000]
    assert g.shape[0] == 2000
    out = compute_chunk(MapConfig(p, 16, True, None, False), g)
    unstable = g[~out["stable"]]
    assert unstable.size == 0, f"unstable points inside (17)-(18): {unstable[:5]}"
    # outside the bounds, but with k, k1, k2 > 0 in the same ranges
    k = 10 ** rng.uniform(-3, 1.7, 4000)
    k1 = 10 ** rng.uniform(-4, np.log10(K1_CAP), 4000)
    k2 = 10 ** rng.uniform(-3, 5, 4000)
    outside = ~bounds_hold(p, k, k1, k2, lam1)
    go = np.stack([k, k1, k2], axis=1)[outside]
    st = compute_chunk(MapConfig(p, 16, True, None, False), go)["stable"]
    share = st.mean()
    # Oracle: the exact boundary for k, k2 > 0 is the line k1 = c l k2 k / alpha (see
    # test_boundary_sampled), so the stable share outside is the share above that line.
    above = go[:, 1] > p.servo_gain * p.length * go[:, 2] * go[:, 0] / p.alpha
    # the share is reported by `shearopt reproduce` (bounds section), not printed here
    assert share > 0.25, (
        f"[{which} lambda1={lam1:.2f}] {go.shape[0]} points outside (17)-(18): "
        f"{100 * share:.1f} % stable anyway (above the exact line: {100 * above.mean():.1f} %)"
    )
    # The line is the rigid-beam limit; where the PI frequency sqrt(c k2) nears the first
    # mode it is not the boundary. Every disagreement must be settled in the map's favour
    # by the exact spectrum.
    bad = np.flatnonzero(st != above)
    assert bad.size < 0.05 * go.shape[0]
    for i in bad:
        g = Gains(*go[i])
        # only the sign of the abscissa matters: the roots right of Re s = -50 1/s decide
        # it (none there: every root lies further left, stable)
        sp = exact_spectrum(p, g, omega_max=3000.0, real_min=-50.0)
        exact_stable = sp.values.size == 0 or sp.abscissa < 0
        assert exact_stable == bool(st[i]), f"map and exact spectrum disagree at {g}"


@pytest.mark.slow
def test_decay_vanishes_inside_bounds():
    """Exact spectrum: at fixed small k the first mode's decay rate inside (18) falls
    like 1/k1^2 as k1 grows (slope -2 on log-log, measured)."""
    p = ArmParams.paper()
    k1s = np.array([1e4, 1e5, 1e6])
    rates = []
    for k1 in k1s:
        g = Gains(0.005, float(k1), 500.0)
        assert paper_bounds(p, g).computed.holds
        rates.append(-exact_spectrum(p, g, omega_max=600.0).oscillatory(1)[0].real)
    slope = np.polyfit(np.log(k1s), np.log(rates), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.1)
