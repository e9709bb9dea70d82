"""design_motion, MotionDesign and the sensitivity/trade-off tools.

Oracles: the stored metrics come from the batched simulator (design/batched.py); they
are re-derived by the independent time-stepping simulator (shearopt.simulation) in the
design model, in the 2N-mode model and in the Hermite FEM. The frequency-error
convention is checked against the cantilever's closed-form frequencies
omega_n = beta_n^2 sqrt(alpha) (beta_1 l = 1.8751, Meirovitch, Fundamentals of
Vibrations, 2001, Table 8.1). The Pareto filter is checked against the definition by
a brute-force double loop.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from shearopt.design.motion import METHODS, design_motion
from shearopt.design.result import MotionDesign
from shearopt.design.scenarios import scenario_sets, validation_sample
from shearopt.design.spec import DEFAULT_PARAMS, DesignSpec
from shearopt.design.tradeoff import pareto_mask, sensitivity, tradeoff
from shearopt.fem import FEMModel, fem_held_plant
from shearopt.params import Gains
from shearopt.sampled import sampled_loop

T = 0.008


# one worker computes the quick designs for this module and tests/test_scripts.py
pytestmark = pytest.mark.xdist_group("quick_report")


@pytest.fixture(scope="module")
def designs(quick_designs):
    # the shaper and the shaped reference on the gains design's gains (what they would
    # design for themselves with gains=None, computed once; as `shearopt reproduce` does):
    # tests/conftest.py::quick_designs
    return copy.deepcopy(quick_designs)


def test_methods_listed():
    assert set(METHODS) == {"gains", "filter", "shaped", "zv", "zvd", "zvdd", "ei"}


@pytest.mark.slow
def test_gains_design_is_certified_and_meets_its_spec(designs):
    d = designs["gains"]
    assert d.certified and not d.certificate["reasons"]
    w = d.worst
    assert w["tip_settled"] and w["tip_overshoot_pct"] <= 100 * d.spec.tip_overshoot + 1e-6
    assert w["peak_voltage_V"] <= d.spec.voltage_limit
    # better than the paper's gains on the same loop (0.883 s, tests/test_optimize.py)
    assert w["tip_settling_s"] < 0.88
    for name in ("zv", "shaped"):
        assert designs[name].certified, designs[name].certificate["reasons"]


@pytest.mark.slow
@pytest.mark.parametrize("model,tol_s", [("design", 2e-3), ("fine", 5e-3), ("fem", 5e-3)])
def test_stored_metrics_are_reproduced_by_the_independent_simulator(designs, model, tol_s):
    for name in ("gains", "zv"):
        d = designs[name]
        again = d.resimulate(model, fem_elements=32)[0]
        m = d.nominal
        assert again["tip_settling_s"] == pytest.approx(m["tip_settling_s"], abs=tol_s), name
        assert again["tip_overshoot_pct"] == pytest.approx(m["tip_overshoot_pct"], abs=0.1), name
        assert again["peak_voltage_V"] == pytest.approx(m["peak_voltage_V"], rel=0.02), name


@pytest.mark.slow
def test_json_round_trip_keeps_every_field_and_the_metrics(designs, tmp_path):
    for d in designs.values():
        text = d.to_json()
        back = MotionDesign.from_json(text)
        assert back.gains == d.gains and back.method == d.method
        np.testing.assert_array_equal(back.reference, d.reference)
        assert back.worst == pytest.approx(json.loads(text)["worst"])
        assert back.resimulate("design")[0]["tip_settling_s"] == pytest.approx(
            d.nominal["tip_settling_s"], abs=2e-3
        )


@pytest.mark.slow
def test_shaped_methods_beat_the_step_and_respect_the_velocity_limit(designs):
    g = designs["gains"].worst["tip_settling_s"]
    vel = abs(designs["zv"].target) / (DEFAULT_PARAMS.servo_gain * 10.0)  # 0.108 s
    for name in ("zv", "shaped"):
        d = designs[name]
        assert d.gains == designs["gains"].gains
        assert vel - T <= d.worst["tip_settling_s"] < 0.5 * g
        assert d.reference[-1] == pytest.approx(d.target)
    # a shaper's reference is its impulse train convolved with a ramp from rest: it starts
    # at 0, never decreases, and its feedforward (r_{j+1} - r_j)/(c T) alone stays within
    # the voltage limit
    r = np.r_[0.0, designs["zv"].reference]
    assert np.all(np.diff(r) >= -1e-12)
    assert np.diff(r).max() / (DEFAULT_PARAMS.servo_gain * T) <= 10.0 * (1 + 1e-6)


def test_an_infeasible_spec_raises_instead_of_returning_a_design():
    with pytest.raises(RuntimeError, match="zv"):
        # the velocity-limited move alone takes 0.108 s
        design_motion(method="zv", gains=Gains(1.2216, 69.37, 1.52), spec=DesignSpec(t_final=0.1))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"method": "pid"}, "method"),
        ({"sample_time": -1.0}, "sample_time"),
        ({"target": 0.0}, "target"),
        ({"scenarios": {"mass": (0, 1)}}, "mass"),
        ({"scenarios": {"payload_ratio": (1, 0)}}, "lo <= hi"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        design_motion(**kwargs)


def test_scenario_sets_of_a_box():
    box = {"payload_ratio": (0.0, 1.0), "damping_ratio": (0.0025, 0.02), "motor_lag": (0.0, 0.005)}
    design, check, val = scenario_sets(box, n_random=30, seed=3, n_validation=12, levels=3)
    assert len(design) == 1 + 8  # center and corners
    assert design[0] == {"payload_ratio": 0.5, "damping_ratio": 0.01125, "motor_lag": 0.0025}
    assert not any(s in design for s in check)
    assert len(check) == 27 - 9 + 30  # 3-level grid without the center and corners
    assert len(val) == 12 and not any(s in check or s in design for s in val)
    for s in check + val:
        for k, (lo, hi) in box.items():
            assert lo <= s[k] <= hi
    # reproducible, and the validation stream differs from the check stream
    assert scenario_sets(box, 30, 3, 12, 3) == (design, check, val)
    assert validation_sample(box, 12, 3, 2) != val
    assert scenario_sets(None) == ([{}], [], [])


def test_frequency_error_scales_the_cantilever_frequencies_by_one_plus_e():
    from shearopt.modes import cantilever_modes

    p = DEFAULT_PARAMS
    w0 = cantilever_modes(p.replace(payload_ratio=0.0), 3).omega
    assert w0[0] == pytest.approx(1.8751**2 * np.sqrt(p.alpha) / p.length**2, rel=1e-4)
    for e in (-0.5, 0.3):
        q = p.replace(alpha=p.alpha * (1 + e) ** 2, payload_ratio=0.0)
        np.testing.assert_allclose(cantilever_modes(q, 3).omega, (1 + e) * w0, rtol=1e-12)


@pytest.mark.slow
def test_sensitivity_curves_at_zero_error_match_the_design_and_find_the_instability(designs):
    s = sensitivity(designs, values=[-0.25, 0.0, 0.1])
    assert list(s.design.values) == ["gains", "zv", "shaped"]
    for name, d in designs.items():
        assert float(s.tip_settling_s.sel(design=name, value=0.0)) == pytest.approx(
            d.nominal["tip_settling_s"], abs=2e-3
        )
        assert bool(s.meets_spec.sel(design=name, value=0.0))
    # a 25 % lower first-mode frequency (alpha x 0.5625) destabilises the optimized gains;
    # the 2N-mode model and the FEM confirm it (independent plants)
    assert not s.stable.sel(value=-0.25).any()
    q = DEFAULT_PARAMS.replace(alpha=DEFAULT_PARAMS.alpha * 0.75**2)
    g = designs["gains"].gains
    from shearopt.design.metrics import radii

    assert radii(sampled_loop(q, T, 24), g, None)[0] > 1.01
    assert radii(sampled_loop(q, T, plant=fem_held_plant(FEMModel(q, 32))), g, None)[0] > 1.01
    assert np.isinf(s.tip_settling_s.sel(value=-0.25)).all()


@pytest.mark.slow
def test_sensitivity_bad_input(designs):
    with pytest.raises(ValueError, match="designs"):
        sensitivity([])
    with pytest.raises(ValueError, match="parameter"):
        sensitivity(designs["zv"], parameter="mass")
    with pytest.raises(ValueError, match="> -1"):
        sensitivity(designs["zv"], values=[-1.0])
    with pytest.raises(ValueError, match="box"):
        tradeoff(designs["zv"], {})


def test_pareto_mask_against_the_definition():
    rng = np.random.default_rng(1)
    pts = rng.random((60, 2))
    pts[5] = pts[7]  # ties: neither dominates the other
    brute = np.array(
        [
            not any(np.all(q <= p) and np.any(q < p) for j, q in enumerate(pts) if j != i)
            for i, p in enumerate(pts)
        ]
    )
    np.testing.assert_array_equal(pareto_mask(pts), brute)


@pytest.mark.slow
def test_tradeoff_front(designs):
    tr = tradeoff(designs, {"payload_ratio": (0.0, 0.5)}, n_samples=3)
    nom = tr.nominal_settling_s.values
    worst = tr.worst_settling_s.values
    assert np.all(worst >= nom - 1e-12)
    i = list(tr.design.values).index("shaped")
    # the fastest nominal design is never dominated, but a design that does not settle
    # somewhere in the box (worst inf) is no trade-off point (issue 26: --quick marked one
    # of all-inf designs Pareto-optimal)
    assert bool(tr.pareto.values[i]) == bool(np.isfinite(worst[i]))
    assert not np.any(tr.pareto.values & ~np.isfinite(worst))


@pytest.mark.slow
def test_plot_renders(designs, tmp_path):
    path = tmp_path / "zv.png"
    designs["zv"].plot(path)
    assert path.stat().st_size > 10_000


def test_design_package_imports_its_stages_on_first_use():
    """``import shearopt.design`` is light (the command line reads its defaults from
    it): the optimizer and scipy.optimize come in on first use of a name, and the
    stages are reachable as attributes, as before the lazy imports (fresh process)."""
    import subprocess
    import sys

    code = (
        "import sys, shearopt.design as d; "
        "assert 'scipy.optimize' not in sys.modules and 'shearopt.design.gains' not in sys.modules; "
        "assert d.gains.optimize_gains is d.optimize_gains and d.spec.DesignSpec is d.DesignSpec; "
        "from shearopt.design import *; "
        "assert sorted(d.__all__) == sorted(n for n in d.__all__ if n in dir(d))"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# -- issue 25, item 5: a box too large for the spec -------------------------------------

# 0.1 % damping is far below what the gains search can settle within the spec: the box
# is clearly too large; the nominal damping is 1 % (DEFAULT_PARAMS)
WIDE_DAMPING = {"damping_ratio": (0.001, 0.02)}


def test_a_box_too_large_raises_when_asked_to():
    with pytest.raises(RuntimeError, match="no candidate|not met"):
        design_motion(method="gains", scenarios=WIDE_DAMPING, quick=True, on_infeasible_box="raise")


@pytest.mark.parametrize(
    "kwargs,match",
    [({"on_infeasible_box": "grow"}, "on_infeasible_box"), ({"box_steps": 0}, "box_steps")],
)
def test_box_options_bad_input_names_the_parameter(kwargs, match):
    with pytest.raises(ValueError, match=match):
        design_motion(scenarios=WIDE_DAMPING, **kwargs)


@pytest.mark.slow
def test_a_box_too_large_shrinks_to_a_sub_box_the_design_meets():
    from shearopt.design.scenarios import feasible, metrics_list
    from shearopt.design.worstcase import worst_case

    d = design_motion(method="gains", scenarios=WIDE_DAMPING, quick=True, box_steps=3)
    assert d.box_requested == {"damping_ratio": [0.001, 0.02]}
    assert d.box_scale is not None and 0.0 < d.box_scale < 1.0
    # the sub-box: the requested box shrunk toward the nominal 1 % by box_scale
    lo, hi = d.box["damping_ratio"]
    p0 = DEFAULT_PARAMS.damping_ratio
    assert lo == pytest.approx(p0 + d.box_scale * (0.001 - p0))
    assert hi == pytest.approx(p0 + d.box_scale * (0.02 - p0))
    assert [t["met"] for t in d.box_tried][0] is False  # the requested box was tried
    assert "not met over the requested box" in d.box_note
    assert f"{100 * d.box_scale:.0f} % of it" in d.box_note
    # the design meets the spec at the worst point an independent search of the sub-box
    # finds (another seed than the design's own oracle)
    wc = worst_case(d, d.box, "tip_settling", seed=7)
    assert wc.point["damping_ratio"] >= lo and wc.point["damping_ratio"] <= hi
    (m,) = metrics_list(
        d.params,
        [wc.point],
        d.gains,
        d.reference,
        d.spec,
        T,
        d.n_modes,
        d.target,
        None,
        3 * d.spec.t_final,
    )
    assert feasible(m, d.spec), m
    assert d.certified
    # the sub-box survives the JSON round trip
    back = MotionDesign.from_json(d.to_json())
    assert (back.box, back.box_scale, back.box_note) == (d.box, d.box_scale, d.box_note)
