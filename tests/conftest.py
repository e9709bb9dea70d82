import numpy as np
import pytest

from shearopt import ArmParams, Gains


@pytest.fixture
def paper() -> ArmParams:
    return ArmParams.paper()


@pytest.fixture
def paper_gains() -> Gains:
    return Gains.paper_set_point()


def fit_order(ns, errs) -> float:
    """Slope of -log(err) against log(N) (least squares)."""
    return float(-np.polyfit(np.log(ns), np.log(errs), 1)[0])
