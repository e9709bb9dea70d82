"""The batched candidate simulator of the motion design (shearopt.design.batched).

Oracle: shearopt.simulation.simulate, the single-run simulator (its own sampled-loop
recursion in simulate._sampled), on the same T/16 output grid, candidate by candidate:
the same drives, integer and fractional computation delays, the saturation and the
digital shear filter. The batched run may only reorder floating-point sums.
"""

from __future__ import annotations

import numpy as np
import pytest

from shearopt.design.batched import BatchedLoop
from shearopt.design.filter import ShearFilter
from shearopt.params import ArmParams, Gains
from shearopt.references import SetPoint
from shearopt.simulation import simulate

T = 0.008
BASE = ArmParams.paper().replace(damping_ratio=0.01, voltage_limit=10.0)
CASES = {
    "ideal servo": {},
    "gauges, one-sample delay": {"sensor": "gauges", "input_delay": T},
    "fractional delay": {"input_delay": 0.003},
    "lagged servo": {"motor_lag": 0.002},
}
GAINS = [Gains(0.85, 79.2, 0.5), Gains(1.2, 70.8, 1.55), Gains(0.3, 150.0, 0.2)]
FILTERS = [None, ShearFilter.from_poles_zeros(0.6, 0.8, 1.0, 2.5)]


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("filt", FILTERS, ids=["no filter", "filter"])
def test_batched_runs_equal_single_simulations(case, filt):
    p = BASE.replace(**CASES[case])
    bl = BatchedLoop(p, T, 8)
    g = np.array([gi.as_array() for gi in GAINS])
    coef = None if filt is None else np.tile(filt.coefficients, (len(GAINS), 1))
    out = bl.simulate(g, np.array([0.1]), 1.0, coef)
    assert not out["diverged"].any()
    for i, gi in enumerate(GAINS):
        r = simulate(
            p, gi, SetPoint(0.1), 1.0, sample_time=T, n_modes=8, dt=T / 16, shear_filter=filt
        )
        n = min(r.t.size, out["t"].size)
        np.testing.assert_allclose(out["t"][:n], r.t[:n], rtol=0, atol=1e-12)
        for key, ref in (("tip", r.tip), ("x", r.x)):
            np.testing.assert_allclose(out[key][i, :n], ref[:n], rtol=1e-9, atol=1e-12)


def test_a_diverging_candidate_is_marked_and_leaves_the_others_alone():
    bl = BatchedLoop(BASE.replace(voltage_limit=None), T, 8)
    g = np.array([[0.85, 79.2, 0.5], [40.0, 79.2, 0.5]])  # far past k* ~ 1.24: diverges
    out = bl.simulate(g, np.array([0.1]), 6.0)
    alone = bl.simulate(g[:1], np.array([0.1]), 6.0)
    assert out["diverged"].tolist() == [False, True]
    np.testing.assert_allclose(out["tip"][0], alone["tip"][0], rtol=1e-12, atol=1e-15)
