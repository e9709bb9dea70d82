"""Bad input and unbounded requests fail fast, with an error naming the parameter and its
unit; unstable simulations raise instead of returning NaN (issue 14's probes, as tests).

Oracles: the expected errors are the documented contract (the parameter's name and unit
in one message, before any large allocation); "fast" is asserted as "no allocation
happened", by running under a small memory budget (SHEAROPT_MEMORY_BUDGET)."""

from __future__ import annotations

import numpy as np
import pytest

from shearopt import ArmParams, Gains, ModalModel
from shearopt.fem import FEMModel
from shearopt.metrics import step_info
from shearopt.modes import cantilever_roots
from shearopt.resources import MemoryBudgetError
from shearopt.simulation import simulate

P = ArmParams.paper()
G = Gains.paper_set_point()


@pytest.mark.parametrize(
    "call,exc,match",
    [
        (lambda: simulate(P, G, t_final="3"), ValueError, r"t_final .*\[s\]"),
        (lambda: simulate(P, G, t_final=None), ValueError, r"t_final .*\[s\]"),
        (
            lambda: simulate(P, G, t_final=1.0, sample_time="0.008"),
            ValueError,
            r"sample_time .*\[s\]",
        ),
        (lambda: simulate(P, G, t_final=0.1, sample_time=0.5), ValueError, "sample_time"),
        (lambda: simulate(P, G, t_final=0.1, dt=0.5), ValueError, r"dt \("),
        (lambda: simulate(P, G, t_final=1.0, sample_time=0.008, dt=0.01), ValueError, "dt"),
        (lambda: ModalModel(P, None), ValueError, r"n_modes .*\[-\]"),
        (lambda: ModalModel(P, 100000), ValueError, "n_modes must be an integer <= 2048"),
        (lambda: cantilever_roots(4, payload_ratio=-1), ValueError, r"payload_ratio .*\[-\]"),
        (lambda: cantilever_roots(2.5), ValueError, "n_modes"),
    ],
)
def test_bad_input_is_named(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


@pytest.mark.parametrize(
    "call,match",
    [
        (lambda: FEMModel(P, 100000), "n_elements"),
        (lambda: simulate(P, G, t_final=1e5, n_modes=6), "t_final"),
        (lambda: simulate(P, G, t_final=1e5, sample_time=0.008, n_modes=6), "t_final"),
    ],
)
def test_huge_requests_are_refused_before_allocation(call, match, monkeypatch):
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", str(2**30))  # 1 GiB
    with pytest.raises(MemoryBudgetError, match=match):
        call()


@pytest.mark.parametrize("gains", [Gains(-5.0, 79.2, 0.5), Gains(0.85, -79.2, 0.5)])
def test_unstable_continuous_simulation_raises(gains):
    """k < 0: a fast real root (exact spectrum, claim tests); k1 < 0: the PI root crosses.
    Neither may come back as NaN or as a finite blow-up marked as nothing."""
    with pytest.raises(RuntimeError, match="unstable"):
        simulate(P, gains, t_final=60.0 if gains.k > 0 else 3.0, n_modes=8, dt=2e-3)


def test_step_info_sign_and_settling_flag():
    t = np.linspace(0.0, 1.0, 1001)
    # a negative move overshooting to -0.11 reads 10 %, as its mirror image does
    y = -0.1 * (1 - np.exp(-30 * t)) - 0.01 * np.exp(-(((t - 0.2) / 0.05) ** 2))
    neg, pos = step_info(t, y, final=-0.1), step_info(t, -y, final=0.1)
    assert neg["Overshoot"] == pytest.approx(pos["Overshoot"], rel=1e-12)
    assert neg["Overshoot"] > 5.0
    # a response that never crosses zero towards the final value has no overshoot
    assert step_info(t, np.linspace(-0.2, -0.5, t.size), final=0.1)["Overshoot"] == 0.0
    # without a final value, a response still rising at the horizon is not "settled"
    slow = 0.1 * (1 - np.exp(-t))
    assert not step_info(t, slow)["Settled"]
    assert step_info(t, 0.1 * (1 - np.exp(-20 * t)))["Settled"]
