"""No silent divergence (issue 21): every simulation raises on a trace past the
divergence bound, or returns it cut there and flagged; an unstable loop is marked
whatever the horizon; huge FEM runs are refused before allocation; numpy scalars are
references. The review's probes, one test each, then the shared policy."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from shearopt import ArmParams, Gains
from shearopt.design.batched import BatchedLoop
from shearopt.fem import FEMModel
from shearopt.references import SetPoint
from shearopt.resources import MemoryBudgetError
from shearopt.sampled import sampled_loop
from shearopt.simulation import simulate, simulate_xy

P = ArmParams.paper()
G = Gains(0.85, 79.2, 0.5)
T = 0.008
#: the sampled tests' arm (as tests/test_batched.py): damped, so that the paper gains
#: are stable in the 8-mode digital loop
DAMPED = P.replace(damping_ratio=0.01)


def _strict_json(text: str) -> object:
    """json.loads refusing NaN and Infinity (which json.dumps writes silently)."""

    def refuse(name: str) -> None:
        raise AssertionError(f"non-finite value {name} in JSON")

    return json.loads(text, parse_constant=refuse)


def _bound(params: ArmParams, amplitude: float) -> float:
    """The documented bound, 1e3 (max |x_d| + l). [m]"""
    return 1e3 * (abs(amplitude) + params.length)


# -- the review's probes ------------------------------------------------------------


def test_fem_probe_fast_instability_raises_or_is_flagged_never_nan():
    fem = FEMModel(P, 8)
    with pytest.raises(RuntimeError, match=r"unstable.*growth rate"):
        fem.simulate(Gains(-5, 79.2, 0.5), SetPoint(0.1), t_final=5.0)
    r = fem.simulate(Gains(-5, 79.2, 0.5), SetPoint(0.1), t_final=5.0, on_divergence="flag")
    assert r.diverged and r.unstable
    assert r.diverged_at is not None and 0.0 < r.diverged_at < 5.0
    for name in ("t", "x", "tip", "deflection", "shear", "voltage", "energy"):
        a = getattr(r, name)
        assert a.shape == r.t.shape
        assert np.all(np.isfinite(a)), name
    assert r.t[-1] < r.diverged_at
    assert np.max(np.abs(r.tip)) <= _bound(P, 0.1)


def test_modal_probe_blow_up_below_1e100_is_caught():
    """The review's |tip| = 4.5e16 m at 3 s: caught at the bound, not at 1e100."""
    g = Gains(-1e-4, 79.2, 0.5)
    with pytest.raises(RuntimeError, match=r"diverged at t = .* s .*beyond 700 m.*unstable"):
        simulate(P, g, t_final=3.0)
    r = simulate(P, g, t_final=3.0, on_divergence="flag")
    assert r.diverged and r.unstable and r.diverged_at < 3.0
    assert np.max(np.abs(r.tip)) <= _bound(P, 0.1)
    assert all(np.all(np.isfinite(getattr(r, n))) for n in ("x", "tip", "shear", "voltage"))
    # no finite metric from a diverged trace
    m = r.metrics()
    assert m["diverged"] is True
    assert m["peak_voltage"] == math.inf and m["residual_vibration"]["max"] == math.inf
    assert m["tip"]["Settled"] is False and math.isnan(m["tip"]["SettlingTime"])
    d = _strict_json(r.to_json())
    assert d["diverged"] is True and d["unstable"] is True
    assert d["diverged_at"] == pytest.approx(r.diverged_at)


def test_slow_instability_is_marked_on_a_short_horizon():
    """k2 < 0: the PI root is real and positive. Rigid arm, ideal servo (x_t = c V):
    s^2 + c k1 s + c k2 = 0, so s = (-c k1 + sqrt((c k1)^2 - 4 c k2)) / 2, about
    -k2 / k1 = 6.3e-3 1/s: a factor 1.02 over 3 s, yet the loop is unstable."""
    g = Gains(0.85, 79.2, -0.5)
    r = simulate(P, g, t_final=3.0)
    c = P.servo_gain
    s_rigid = (-c * g.k1 + math.sqrt((c * g.k1) ** 2 - 4 * c * g.k2)) / 2
    assert r.unstable and not r.diverged and r.diverged_at is None
    assert r.info["growth_rate"] == pytest.approx(s_rigid, rel=1e-2)
    assert r.info["growth"] == pytest.approx(math.exp(s_rigid * 3.0), rel=1e-3)
    m = r.metrics()
    assert m["unstable"] is True and m["tip"]["Settled"] is False
    # the stable loop is not marked, and settles
    ok = simulate(P, G, t_final=3.0)
    assert not ok.unstable and not ok.diverged and ok.info["growth_rate"] < 0
    assert ok.metrics()["cart"]["Settled"] is True


def test_sampled_slow_instability_is_marked():
    r = simulate(DAMPED, Gains(0.85, 79.2, -0.5), 0.1, 1.0, sample_time=T, n_modes=8)
    assert r.unstable and not r.diverged
    lp = sampled_loop(DAMPED, T, 8)  # the independent construction of the loop
    assert lp.spectral_radius(Gains(0.85, 79.2, -0.5)) > 1.0
    assert lp.spectral_radius(G) < 1.0
    assert not simulate(DAMPED, G, 0.1, 1.0, sample_time=T, n_modes=8).unstable


def test_fem_huge_run_is_refused_before_allocation(monkeypatch):
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", str(2**30))
    fem = FEMModel(P, 16)
    with pytest.raises(MemoryBudgetError, match=r"t_final = 20000 s.*GiB") as exc:
        fem.simulate(G, SetPoint(0.1), t_final=2e4)
    # the estimate covers at least the state history: (t_final / dt + 1) x n_states doubles
    n_states = fem.closed_loop(G)[0].shape[0]
    est = float(re.search(r"about ([0-9.]+) GiB", str(exc.value)).group(1))
    assert est >= 8 * (2e7 + 1) * n_states / 2**30


@pytest.mark.parametrize("value", [np.float32(0.1), np.float64(0.1), np.int64(0), np.array(0.1)])
def test_numpy_scalar_reference_is_a_set_point(value):
    r = simulate(P, G, value, t_final=0.2, n_modes=4)
    assert np.all(r.xd == float(value))
    f = FEMModel(P, 4).simulate(G, value, t_final=0.2)
    assert f.x.size == r.t.size


@pytest.mark.parametrize("value", [math.nan, np.float32(np.inf), "0.1", True, [0.1], np.ones(3)])
def test_bad_reference_is_refused_naming_it(value):
    with pytest.raises(ValueError, match="reference"):
        simulate(P, G, value, t_final=0.2, n_modes=4)
    if not isinstance(value, (list, np.ndarray)):
        with pytest.raises(ValueError, match="reference"):
            FEMModel(P, 4).simulate(G, value, t_final=0.2)


# -- one policy everywhere ----------------------------------------------------------


def test_sampled_divergence_is_cut_flagged_and_agrees_with_the_batched_loop():
    p = DAMPED.replace(voltage_limit=None)
    g = Gains(40.0, 79.2, 0.5)  # far past the critical shear gain
    with pytest.raises(RuntimeError, match=r"sampled loop .*unstable"):
        simulate(p, g, 0.1, 6.0, sample_time=T, n_modes=8, dt=T / 16)
    r = simulate(p, g, 0.1, 6.0, sample_time=T, n_modes=8, dt=T / 16, on_divergence="flag")
    assert r.diverged and r.unstable and r.diverged_at < 6.0
    assert np.all(np.isfinite(r.tip)) and np.max(np.abs(r.tip)) <= _bound(p, 0.1)
    assert r.samples is not None and np.all(r.samples["t"] < r.diverged_at)
    bl = BatchedLoop(p, T, 8)
    out = bl.simulate(np.array([G.as_array(), g.as_array()]), np.array([0.1]), 6.0)
    assert out["diverged"].tolist() == [False, True]
    assert out["unstable"].tolist() == [False, True]
    assert out["diverged_at"][0] == math.inf
    assert out["diverged_at"][1] == pytest.approx(r.diverged_at, abs=T / 16)
    # the diverged candidate has no values from there on, finite ones before; the
    # stable one is untouched
    after = out["t"] >= out["diverged_at"][1]
    assert np.all(np.isnan(out["tip"][1, after])) and np.all(np.isfinite(out["tip"][1, ~after]))
    assert np.all(np.isfinite(out["tip"][0])) and np.all(np.isfinite(out["voltage"][0]))
    with pytest.raises(RuntimeError, match=r"candidate 1 of 2"):
        bl.simulate(np.array([G.as_array(), g.as_array()]), np.array([0.1]), 6.0, None, "raise")


def test_batched_unstable_matches_the_independent_sampled_loop():
    p = DAMPED.replace(voltage_limit=None, input_delay=0.003)  # a fractional delay
    gains = np.array([[0.85, 79.2, 0.5], [0.85, 79.2, -0.5], [3.0, 79.2, 0.5], [0.0, 79.2, 0.0]])
    out = BatchedLoop(p, T, 6).simulate(gains, np.array([0.1]), 0.5)
    lp = sampled_loop(p, T, 6)
    want = [lp.spectral_radius(Gains(*row)) > 1.0 + 1e-9 for row in gains]
    assert out["unstable"].tolist() == want
    assert want[1] and not want[3]  # k2 < 0 grows; k2 = 0 is marginal (radius 1), not marked


def test_marginal_integrator_is_not_unstable():
    r = simulate(P, Gains(0.85, 79.2, 0.0), t_final=1.0, n_modes=8)
    assert not r.unstable and not r.diverged


def test_on_divergence_is_checked():
    with pytest.raises(ValueError, match="on_divergence"):
        simulate(P, G, t_final=0.2, n_modes=4, on_divergence="ignore")
    with pytest.raises(ValueError, match="on_divergence"):
        FEMModel(P, 4).simulate(G, 0.1, 0.2, on_divergence=None)
    with pytest.raises(ValueError, match="on_divergence"):
        BatchedLoop(DAMPED, T, 4).simulate(
            np.array([G.as_array()]), np.array([0.1]), 0.2, None, "x"
        )


def test_xy_and_dataset_carry_the_flags():
    g = Gains(-1e-4, 79.2, 0.5)
    r = simulate_xy(P, g, 0.05, 0.05, t_final=3.0, on_divergence="flag")
    assert r.diverged and r.unstable
    assert r.tracking() == {"rms": math.inf, "max": math.inf}
    ds = simulate(P, g, t_final=3.0, on_divergence="flag").to_dataset()
    assert ds.attrs["diverged"] == 1 and ds.attrs["unstable"] == 1
    assert ds.attrs["diverged_at"] < 3.0
    assert np.all(np.isfinite(ds["tip"].values))


def test_the_policy_lives_below_the_simulators():
    """shearopt.divergence imports neither simulator; the FEM applies the policy without
    importing shearopt.simulation (it sits above the plants), and simulate uses the same
    definitions (one policy)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import shearopt.divergence\n"
        "assert 'shearopt.simulation' not in sys.modules and 'shearopt.fem' not in sys.modules\n"
        "from shearopt import ArmParams, Gains\n"
        "from shearopt.fem import FEMModel\n"
        "r = FEMModel(ArmParams.paper(), 4).simulate(Gains(-5, 79.2, 0.5), 0.1, 5.0,\n"
        "                                            on_divergence='flag')\n"
        "assert r.diverged and r.unstable\n"
        "assert 'shearopt.simulation' not in sys.modules, 'fem imported simulate'\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    import shearopt.divergence as policy
    import shearopt.simulation as sim

    assert sim.divergence_bound is policy.divergence_bound
    assert sim.first_divergence is policy.first_divergence


# -- design metrics of a diverging candidate: the worst values, never NaN -----------

#: far past the critical shear gain: the 8-mode digital loop of DAMPED diverges (its
#: spectral radius, from the independent sampled_loop, is checked > 1 below)
G_DIVERGING = Gains(40.0, 79.2, 0.5)
WORST = {
    "tip_settling_s": math.inf,
    "cart_settling_s": math.inf,
    "tip_settled": False,
    "tip_overshoot_pct": math.inf,
    "cart_overshoot_pct": math.inf,
    "peak_voltage_V": math.inf,
    "residual_tip_vibration_m": math.inf,
}


def test_design_metrics_of_a_diverging_candidate_are_the_worst_not_an_error():
    from shearopt.design.metrics import design_metrics
    from shearopt.design.spec import DesignSpec

    p, spec = DAMPED.replace(voltage_limit=None), DesignSpec()
    assert sampled_loop(p, T, 8).spectral_radius(G_DIVERGING) > 1.0
    bad = design_metrics(p, G_DIVERGING, SetPoint(0.1), spec, T, 8)
    good = design_metrics(p, G, SetPoint(0.1), spec, T, 8)
    assert bad.keys() == good.keys()
    assert {k: bad[k] for k in WORST} == WORST
    assert bad["spectral_radius"] > 1.0
    assert all(math.isfinite(v) for v in good.values() if not isinstance(v, bool))


def test_batch_metrics_of_a_diverged_candidate_have_no_nan():
    from shearopt.design.metrics import batch_metrics
    from shearopt.design.spec import DesignSpec

    bl = BatchedLoop(DAMPED.replace(voltage_limit=None), T, 8)
    gains = np.array([G.as_array(), G_DIVERGING.as_array()])
    m = batch_metrics(bl, gains, np.array([0.1]), DesignSpec(), 0.1)
    assert m["diverged"].tolist() == [False, True]
    for key, want in WORST.items():
        assert m[key][1] == want, key
        assert not np.any(np.isnan(m[key].astype(float))), key
    assert math.isfinite(m["peak_voltage_V"][0]) and math.isfinite(m["tip_settling_s"][0])
    # inf ranks last: the stable candidate is the better one in every objective
    assert np.argmin(m["tip_settling_s"]) == 0 and np.argmin(m["peak_voltage_V"]) == 0


def _design(gains: Gains) -> object:
    """A MotionDesign holding ``gains`` for the set-point move (no search run)."""
    from shearopt.design.result import MotionDesign
    from shearopt.design.spec import DesignSpec

    p = DAMPED.replace(voltage_limit=None)
    return MotionDesign(
        "gains", p, gains, None, np.array([0.1]), T, 0.1, DesignSpec(), [{}], [], [], [], {}, 4
    )


def test_sensitivity_and_tradeoff_of_a_diverging_design_are_inf_not_nan():
    from shearopt.design.tradeoff import sensitivity, tradeoff

    designs = {"ok": _design(G), "diverging": _design(G_DIVERGING)}
    ds = sensitivity(designs, "frequency", values=[-0.05, 0.0], t_final=2.0)
    for name in ("tip_settling_s", "residual_vibration_m", "tip_overshoot_pct", "peak_voltage_V"):
        v = ds[name].values
        assert not np.any(np.isnan(v)), name
        assert np.all(v[1] == math.inf), name  # the diverging design, at every value
        assert np.all(np.isfinite(v[0])), name
    assert not ds["meets_spec"].values[1].any() and not ds["stable"].values[1].any()
    tr = tradeoff(designs, {"payload_ratio": (0.0, 0.1)}, n_samples=1, t_final=0.5)
    assert tr["worst_settling_s"].values.tolist()[1] == math.inf
    assert not np.any(np.isnan(tr["nominal_settling_s"].values))
    assert tr["pareto"].values.tolist() == [True, False]  # inf is dominated


def test_shaper_design_on_a_diverging_loop_says_so():
    """The shaper's mode fit reads the loop's samples: a diverging loop (NaN from there
    on in the batched screen) is refused by name, not fitted."""
    from shearopt.design.motion import design_motion

    with pytest.raises(RuntimeError, match=r"diverges at t = .* s"):
        design_motion(DAMPED, method="zv", gains=G_DIVERGING, quick=True, n_modes=4)


def test_saturated_unstable_loop_is_flagged_not_a_casadi_error():
    """With a voltage limit the loop is integrated by CVODES, which gives up
    (CV_TOO_MUCH_WORK) on an unstable loop's blow-up; that is divergence under the policy
    (raise, or a flagged trace), not CasADi's raw error (review of issue 21)."""
    p = ArmParams.paper().replace(voltage_limit=10.0)
    g = Gains(-0.5, 79.2, 0.5)
    r = simulate(p, g, t_final=0.5, on_divergence="flag")
    assert r.diverged and r.unstable and np.all(np.isfinite(r.tip))
    with pytest.raises(RuntimeError, match="diverged"):
        simulate(p, g, t_final=0.5)


@pytest.mark.parametrize(
    "kw, word",
    [
        ({"gains": np.array([[np.nan, 79.2, 0.5]])}, "gains"),
        ({"gains": np.zeros((3, 2))}, "gains"),
        ({"t_final": -1.0}, "t_final"),
        ({"t_final": float("nan")}, "t_final"),
        ({"reference": np.array([np.nan, 0.1])}, "reference"),
        ({"reference": "0.1"}, "reference"),
    ],
)
def test_batched_simulate_refuses_bad_input_by_name(kw, word):
    """BatchedLoop.simulate: a NaN gain was a raw LinAlgError, t_final = -1 'negative
    dimensions', a NaN reference 'diverged at t = 0' (review of issue 21)."""
    loop = BatchedLoop(ArmParams.paper().replace(damping_ratio=0.01), 0.008, 8)
    args = {"gains": np.array([[0.85, 79.2, 0.5]]), "reference": np.full(10, 0.1), "t_final": 0.1}
    args.update(kw)
    with pytest.raises(ValueError, match=word):
        loop.simulate(**args)
