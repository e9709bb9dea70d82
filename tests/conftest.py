import os

import numpy as np
import pytest

from shearopt import ArmParams, Gains


def pytest_configure(config):
    """Under pytest-xdist (``-n 2``: the README's test command) the workers share the
    cores: one BLAS thread each, as shearopt's own worker pools do."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1)


@pytest.fixture
def paper() -> ArmParams:
    return ArmParams.paper()


@pytest.fixture
def paper_gains() -> Gains:
    return Gains.paper_set_point()


def fit_order(ns, errs) -> float:
    """Slope of -log(err) against log(N) (least squares)."""
    return float(-np.polyfit(np.log(ns), np.log(errs), 1)[0])
