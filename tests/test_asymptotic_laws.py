"""shearopt's asymptotic laws against the independent derivation in
tests/oracle/ASYMPTOTICS.md (tests/oracle/asymptotics.py: written from PDE_SPEC.md
alone, checked there against its own root finder and mpmath)."""

import dataclasses

import numpy as np
import pytest

from shearopt import ArmParams, Gains, exact_spectrum
from shearopt.delay import high_frequency_gain
from shearopt.spectrum.asymptotics import chain, tail_law
from shearopt.spectrum.characteristic import Loop

from .oracle import asymptotics as oracle

PAPER = ArmParams.paper()
G = Gains.paper_set_point()

CONFIGS = {
    "ideal point": dict(),
    "payload 0.5": dict(payload_ratio=0.5),
    "gauges": dict(sensor="gauges"),
    "strain k>0": dict(controller="strain"),
    "strain k<0": dict(controller="strain", k=-0.85),
    "lag 2 ms": dict(motor_lag=0.002),
    "torque, no PI": dict(motor="torque", motor_lag=0.01, k1=0.0, k2=0.0),
    "torque shear rate": dict(motor="torque", motor_lag=0.01, controller="shear_rate", k=0.02),
    "lag shear rate": dict(motor_lag=0.01, controller="shear_rate", k=0.02),
    "viscous": dict(viscous_damping=1.0),
    "lag viscous": dict(motor_lag=0.002, viscous_damping=1.0),
    "Kelvin-Voigt": dict(kelvin_voigt=1e-5),
}
FORMS = {
    "constant": "constant",
    "power": "zero",
    "plus_infinity": "plus_infinity",
    "minus_infinity": "minus_infinity",
}


def _case(changes):
    ch = dict(changes)
    gains = Gains(ch.pop("k", G.k), ch.pop("k1", G.k1), ch.pop("k2", G.k2))
    return PAPER.replace(**ch), gains


def _config(p, g):
    d = {f.name: getattr(p, f.name) for f in dataclasses.fields(p) if f.name in oracle.DEFAULTS}
    return {**d, "k": g.k, "k1": g.k1, "k2": g.k2}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_tail_law_matches_the_derivation(name):
    p, g = _case(CONFIGS[name])
    mine = tail_law(Loop.of(p, g), 5)
    ref = oracle.chain_real_part_limit(_config(p, g))
    expected = FORMS[ref["form"]]
    if name == "torque, no PI":  # exactly conservative: Re = 0 for every mode
        assert mine.form == "zero" and mine.sup_beyond == 0.0
        return
    assert mine.form == expected, (mine.form, ref)
    if expected == "constant":
        assert mine.limit == pytest.approx(ref["constant"], rel=1e-4)


@pytest.mark.parametrize(
    "name", ["ideal point", "payload 0.5", "gauges", "lag 2 ms", "viscous", "lag viscous"]
)
def test_chain_roots_match_the_derivation(name):
    p, g = _case(CONFIGS[name])
    cfg = _config(p, g)
    for n in (20, 50):
        ref = oracle.chain_root(cfg, n)
        got = chain(Loop.of(p, g), np.array([float(n)]))[0]
        # match by frequency (the two index the chain differently)
        got = chain(Loop.of(p, g), np.arange(n - 2, n + 3, dtype=float))
        best = got[np.argmin(np.abs(got - ref))]
        assert abs(best - ref) < 1e-9 * abs(ref), (n, best, ref)


@pytest.mark.slow
def test_fast_real_root_matches_the_derivation():
    sp = exact_spectrum(PAPER, G, omega_max=1e4)
    ref = oracle.fast_real_roots(_config(PAPER, G))["roots"]
    assert sp.real()[0] == pytest.approx(ref[0], rel=1e-9)
    # a payload leaves it unchanged (the fast-root equation factors exactly)
    sp_m = exact_spectrum(PAPER.replace(payload_ratio=2.0), G, omega_max=1e4)
    assert sp_m.real()[0] == pytest.approx(ref[0], rel=1e-9)


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [
        dict(motor_lag=0.002, viscous_damping=40.0),
        dict(motor_lag=0.002, viscous_damping=10.0),
        dict(),
        dict(kelvin_voigt=1e-4),
        dict(viscous_damping=10.0),
    ],
)
def test_high_frequency_loop_gain_matches_the_derivation(changes):
    p, g = _case(changes)
    ref = oracle.high_frequency_loop_gain(_config(p, g))
    hf = high_frequency_gain(p, g)
    got = hf["limsup"]
    if np.isinf(ref):
        assert got == ref
    elif ref == 0:  # decays like omega^(-1/4): shearopt reports the last decade's peak
        assert got < 0.1 and hf["trend"] < -0.1
    else:
        assert got == pytest.approx(ref, rel=2e-3)


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes", [{}, {"motor_lag": 0.002}, {"sensor": "gauges", "payload_ratio": 1.0}]
)
def test_batched_tails_equal_one_law_per_gain(changes):
    """tail_sups (the chains of many shear gains in one batch, as the maps use it)
    gives exactly the numbers of one tail_law per gain (both signs, five decades)."""
    from shearopt.spectrum.asymptotics import tail_sups

    loop = Loop.of(ArmParams.paper().replace(**changes), Gains(1.0, 0.0, 0.0))
    ks = np.concatenate([-np.geomspace(1e-3, 10, 4), np.geomspace(1e-3, 50, 9)])
    one = [tail_law(loop.with_gains(float(k), 0.0, 0.0), 8).sup_beyond for k in ks]
    np.testing.assert_array_equal(tail_sups(loop, ks, 8), one)
