"""Gain optimization, certificates and reference shaping."""

import json

import numpy as np
import pytest

from shearopt import Gains
from shearopt.optimize import (
    DEFAULT_PARAMS,
    DesignSpec,
    GainDesign,
    certify,
    design_metrics,
    optimize_gains,
    shape_reference,
)
from shearopt.references import SetPoint


def test_certify_known_radius():
    rng = np.random.default_rng(0)
    q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    a = q @ np.diag([0.5, -0.4, 0.3, 0.2, 0.1, 0.05]) @ q.T  # spectral radius 0.5
    assert certify(a, 0.6)["certified"]
    out = certify(a, 0.45)
    assert not out["certified"] and out["spectral_radius"] == pytest.approx(0.5)


@pytest.fixture(scope="module")
def small_design():
    spec = DesignSpec(t_final=1.5)
    return optimize_gains(DEFAULT_PARAMS, spec=spec, n_modes=4, grid=2, starts=2)


@pytest.mark.slow
def test_design_meets_spec_and_beats_paper(small_design):
    d = small_design
    m = d.metrics[0]
    spec = d.spec
    assert m["tip_overshoot_pct"] <= 100 * spec.tip_overshoot
    assert m["cart_overshoot_pct"] <= 100 * spec.cart_overshoot
    assert m["peak_voltage_V"] <= spec.voltage_limit
    assert m["spectral_radius"] <= spec.rho_max
    assert all(c["certified"] for c in d.certificate)
    assert any(c.get("n_modes") == 8 for c in d.certificate)  # the finer model too
    paper = design_metrics(d.scenarios[0], Gains.paper_set_point(), SetPoint(0.1), spec, 0.008, 4)
    assert m["tip_settling_s"] < paper["tip_settling_s"]


@pytest.mark.slow
def test_design_json_roundtrip_reproduces_metrics(small_design):
    back = GainDesign.from_json(small_design.to_json())
    assert back.gains == small_design.gains
    again = back.resimulate()
    for a, b in zip(again, small_design.metrics):
        for key in ("tip_settling_s", "tip_overshoot_pct", "peak_voltage_V", "spectral_radius"):
            assert a[key] == pytest.approx(b[key], rel=1e-9, abs=1e-12)
    assert json.loads(small_design.to_json())["spec"]["voltage_limit"] == 10.0


@pytest.mark.slow
def test_shaped_reference_near_velocity_limit(small_design):
    spec = DesignSpec(t_final=1.5)
    sh = shape_reference(DEFAULT_PARAMS, small_design.gains, n_modes=4, spec=spec, horizon=0.6)
    m = design_metrics(
        DEFAULT_PARAMS.replace(voltage_limit=None),
        small_design.gains,
        sh["reference"],
        spec,
        0.008,
        4,
    )
    bound = 0.1 / (DEFAULT_PARAMS.servo_gain * spec.voltage_limit)  # 0.108 s
    assert sh["velocity_limited_bound_s"] == pytest.approx(bound)
    # the tip may lead the cart a little, but not by much: within 2 samples of the bound
    assert bound - 0.016 <= m["tip_settling_s"] <= 2 * bound
    assert m["peak_voltage_V"] <= spec.voltage_limit * 1.001
    assert m["tip_settling_s"] < 0.3 * small_design.metrics[0]["tip_settling_s"]


def test_infeasible_spec_is_reported():
    spec = DesignSpec(voltage_limit=0.01, t_final=0.5)  # 0.1 m at 0.9 mm/s: cannot settle
    with pytest.raises(RuntimeError, match="constraint"):
        optimize_gains(DEFAULT_PARAMS, spec=spec, n_modes=4, grid=2, starts=1)


def test_bad_spec():
    with pytest.raises(ValueError, match="rho_max"):
        DesignSpec(rho_max=1.5)
    with pytest.raises(ValueError, match="voltage_limit"):
        DesignSpec(voltage_limit=-1)
