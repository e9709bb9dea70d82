"""The labelled exact stable map against per-point exact spectra (the proven-complete
exact_spectrum with the tail law: an independent verdict at each point), on random
points of several slices; its self-check when the trace misses a crossing; bad input."""

from __future__ import annotations

import numpy as np
import pytest

from shearopt import ArmParams, Gains, exact_spectrum
from shearopt.maps.labelled import exact_stable_map

P = ArmParams.paper()


@pytest.mark.slow
@pytest.mark.parametrize(
    "params,k,k1,k2",
    [
        (P, np.linspace(-1, 3, 60), np.linspace(-50, 400, 50), 0.5),  # degenerate slice: lines
        (P.replace(kelvin_voigt=1e-4), np.linspace(-1, 3, 60), np.linspace(-50, 400, 50), 0.5),
        (P, 0.85, np.linspace(-50, 400, 40), np.linspace(-5, 20, 30)),
        (
            P.replace(sensor="gauges", payload_ratio=0.5),
            np.linspace(0.05, 4, 40),
            np.linspace(-20, 300, 30),
            2.0,
        ),
    ],
)
def test_labelled_map_agrees_with_per_point_exact_spectra(params, k, k1, k2):
    ds = exact_stable_map(params, k, k1, k2)
    assert ds.attrs["fallback_regions"] == "[]"
    dims = list(ds.stable.dims)
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(8):
        i, j = (int(rng.integers(ds.sizes[d])) for d in dims)
        if ds.exact_points.values[i, j]:
            continue
        g = {dims[0]: float(ds[dims[0]][i]), dims[1]: float(ds[dims[1]][j])}
        g.update({n: float(ds[n]) for n in ("k", "k1", "k2") if n not in g})
        ex = exact_spectrum(params, Gains(g["k"], g["k1"], g["k2"]))
        assert ex.exponentially_stable == bool(ds.stable.values[i, j]), g
        checked += 1
    assert checked >= 4
    # both verdicts occur in these slices: the test compares something
    assert ds.stable.any() and not ds.stable.all()


@pytest.mark.slow
def test_missed_crossings_are_caught_by_the_verification_points():
    """Traced only up to 50 rad/s, the Kelvin-Voigt slice loses a crossing curve; two
    regions merge, their exact verdicts disagree, and the map refuses rather than label."""
    with pytest.raises(RuntimeError, match="disagreeing exact verdicts"):
        exact_stable_map(
            P.replace(kelvin_voigt=1e-4),
            np.linspace(-1, 3, 60),
            np.linspace(-50, 400, 50),
            0.5,
            omega_max=50.0,
            verify=4,
            fallback_limit=10,
        )


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"params": P.replace(damping_ratio=0.01)}, "damping_ratio"),
        ({"k": 0.85, "k1": 79.2, "k2": 0.5}, "exactly two"),
        (
            {"k": np.linspace(0, 1, 5), "k1": np.linspace(0, 1, 5), "k2": np.linspace(0, 1, 5)},
            "exactly two",
        ),
        ({"k": [0.5, 0.5]}, "repeated"),
        ({"omega_max": -1.0}, "omega_max"),
        ({"params": None}, "params"),
        ({"spectrum_omega_max": 0.0}, r"spectrum_omega_max must be > 0 \[rad s\^-1\]"),
        ({"spectrum_omega_max": "1e4"}, "spectrum_omega_max"),
        ({"fallback_limit": -1}, "fallback_limit"),
        ({"fallback_limit": 2.5}, "fallback_limit"),
        ({"seed": "a"}, "seed"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"params": P, "k": np.linspace(0.1, 1, 5), "k1": np.linspace(10, 100, 4), "k2": 0.5}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        exact_stable_map(**args)
