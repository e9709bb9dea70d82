import os

import numpy as np
import pytest

from shearopt import ArmParams, Gains


def pytest_configure(config):
    """Under pytest-xdist (``-n 2``: the README's test command) the workers share the
    cores: one BLAS thread each, as shearopt's own worker pools do.

    And xdist's default scheduling ('load') becomes 'loadgroup': the same, except that
    the tests marked ``xdist_group(name)`` run on one worker, so that a cost they share
    in one process is paid once rather than once per worker (the quick claims and
    designs below; numba's one-time compile of the structured kernel, 8 s on a fresh
    checkout)."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1)
    given = [
        *config.invocation_params.args,
        *os.environ.get("PYTEST_ADDOPTS", "").split(),
        *config.getini("addopts"),
    ]
    explicit = any(a == "--dist" or a.startswith(("--dist=", "-d")) for a in given)
    if explicit:
        return
    if hasattr(config, "workerinput"):
        config.option.loadgroup = True  # a worker: name each test's group in its node id
    elif getattr(config.option, "dist", "no") == "load":
        config.option.dist = "loadgroup"  # the controller: schedule by group


@pytest.fixture(scope="session")
def quick_claims_list():
    """``validate.claims(quick=True)``, computed once per test process. test_claims.py
    asserts every verdict and number from it; the tests of what is built around the
    claims (the validation section of the report, the claims study and CLI in
    test_scripts.py) reuse it instead of computing the same ten claims again. Those tests
    carry ``xdist_group("quick_report")``; each gets its own deep copy."""
    from shearopt import validate

    return validate.claims(quick=True)


@pytest.fixture(scope="session")
def quick_designs():
    """The quick gains, zv and shaped designs of the default arm, the shapers on the gains
    design's gains: ``design_motion(..., quick=True)`` as `shearopt reproduce --quick`
    makes them. test_motion.py checks them; test_scripts.py's report test reuses them
    (group ``quick_report``, as for the claims)."""
    from shearopt.design.motion import design_motion

    out = {"gains": design_motion(method="gains", quick=True)}
    for m in ("zv", "shaped"):
        out[m] = design_motion(method=m, quick=True, gains=out["gains"].gains)
    return out


@pytest.fixture
def paper() -> ArmParams:
    return ArmParams.paper()


@pytest.fixture
def paper_gains() -> Gains:
    return Gains.paper_set_point()


def fit_order(ns, errs) -> float:
    """Slope of -log(err) against log(N) (least squares)."""
    return float(-np.polyfit(np.log(ns), np.log(errs), 1)[0])
