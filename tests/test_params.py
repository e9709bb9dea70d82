import math
import re

import pytest

from shearopt import ArmParams, Gains


@pytest.mark.parametrize(
    "field,value,unit",
    [
        ("alpha", -1.0, "N m^3 kg^-1"),
        ("alpha", math.nan, "N m^3 kg^-1"),
        ("length", 0.0, r"\[m\]"),
        ("length", math.inf, r"\[m\]"),
        ("servo_gain", -0.1, "m s^-1 V^-1"),
        ("gauge_spacing", 0.6, r"\[m\]"),
        ("sample_time", 0.0, r"\[s\]"),
        ("motor_lag", -1e-3, r"\[s\]"),
        ("damping_ratio", -0.1, r"\[-\]"),
        ("payload_ratio", -1.0, r"\[-\]"),
        ("voltage_limit", 0.0, r"\[V\]"),
    ],
)
def test_bad_params_name_field_and_unit(field, value, unit):
    with pytest.raises(ValueError, match=field) as e:
        ArmParams.paper().replace(**{field: value})
    assert e.match(unit if unit.startswith(r"\[") else re.escape(unit))


def test_bad_choices():
    with pytest.raises(ValueError, match="sensor"):
        ArmParams(sensor="laser")
    with pytest.raises(ValueError, match="motor_lag"):
        ArmParams(motor="torque")
    with pytest.raises(ValueError, match="shear_rate"):
        ArmParams(controller="shear_rate")


@pytest.mark.parametrize("name", ["k", "k1", "k2"])
def test_bad_gains(name):
    with pytest.raises(ValueError, match=name):
        Gains(**{"k": 1.0, name: math.nan})


def test_paper_values():
    p = ArmParams.paper()
    assert (p.alpha, p.length, p.servo_gain, p.gauge_spacing, p.sample_time) == (
        78.91,
        0.6,
        0.0925,
        0.010,
        0.008,
    )
    assert p.sensor == "point" and p.motor_lag == 0 and p.damping_ratio == 0
    with pytest.raises(AttributeError):
        p.alpha = 1.0  # type: ignore[misc]
