"""Memory and work guards (issue 21): every request whose allocation or run time grows
with an argument is estimated before anything is allocated or run, and refused beyond
the budget with one message naming the argument, its unit and the estimate.

Oracles: the documented contract (shearopt.resources; each guard's measured cost per
unit is stated at its estimate). "Quick" is asserted structurally, never by timing: the
refused calls would allocate gigabytes to petabytes or run for hours, so reaching the
error at all shows that it came first (a tiny SHEAROPT_MEMORY_BUDGET or
SHEAROPT_WORK_BUDGET makes a refusal cheap to trigger where the default would need a
huge argument; the 1e8-point map and omega_max = 1e12 use the real defaults)."""

from __future__ import annotations

import numpy as np
import pytest

from shearopt import ArmParams, Gains, ModalModel
from shearopt.resources import (
    DEFAULT_WORK_BUDGET,
    MemoryBudgetError,
    WorkBudgetError,
    check_memory,
    check_work,
    memory_budget,
    work_budget,
)

P = ArmParams.paper()
G = Gains.paper_set_point()


@pytest.fixture(autouse=True)
def _default_budgets(monkeypatch):
    """Every test starts from the defaults, whatever the environment of the run says."""
    monkeypatch.delenv("SHEAROPT_MEMORY_BUDGET", raising=False)
    monkeypatch.delenv("SHEAROPT_WORK_BUDGET", raising=False)


# ------------------------------------------------------------------------- budgets
@pytest.mark.parametrize("text", ["1e400", "-1", "0", "nan", "inf", "-inf", "garbage", "4X", "0.5"])
def test_memory_budget_rejects_bad_values_with_one_message(monkeypatch, text):
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", text)
    with pytest.raises(ValueError, match=r"SHEAROPT_MEMORY_BUDGET must be a finite number .*\[B\]"):
        memory_budget()


@pytest.mark.parametrize(
    "text,expected", [("4G", 4 * 2**30), ("512M", 512 * 2**20), ("1e9", 10**9), ("2 GiB", 2**31)]
)
def test_memory_budget_accepts_sizes(monkeypatch, text, expected):
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", text)
    assert memory_budget() == expected


@pytest.mark.parametrize("text", ["1e400", "-5", "0", "nan", "soon"])
def test_work_budget_rejects_bad_values(monkeypatch, text):
    monkeypatch.setenv("SHEAROPT_WORK_BUDGET", text)
    with pytest.raises(ValueError, match=r"SHEAROPT_WORK_BUDGET must be a finite number .*\[s\]"):
        work_budget()


@pytest.mark.parametrize("text,expected", [("90", 90.0), ("2min", 120.0), ("1h", 3600.0)])
def test_work_budget_accepts_durations(monkeypatch, text, expected):
    monkeypatch.setenv("SHEAROPT_WORK_BUDGET", text)
    assert work_budget() == expected


def test_default_work_budget():
    assert work_budget() == DEFAULT_WORK_BUDGET


@pytest.mark.parametrize("value", [float("inf"), float("nan")])
def test_an_overflowed_estimate_is_refused(value):
    """An estimate that overflowed to inf (or NaN) is beyond any budget, not silently in."""
    with pytest.raises(MemoryBudgetError, match="n_things"):
        check_memory(value, "a thing", "lower n_things [-]")
    with pytest.raises(WorkBudgetError, match="n_things"):
        check_work(value, "a thing", "lower n_things [-]")


def test_budget_errors_are_value_errors():
    """The CLI and callers that degrade gracefully catch ValueError."""
    assert issubclass(MemoryBudgetError, ValueError)
    assert issubclass(WorkBudgetError, ValueError)


# ------------------------------------------------------------------------ ModalModel
def test_modal_model_2048_modes_refused_by_default():
    """The build grows like N^2 (about 85 s at N = 2048): refused before it starts."""
    with pytest.raises(WorkBudgetError, match=r"n_modes = 2048 \[-\]"):
        ModalModel(P, n_modes=2048)


def test_modal_model_memory_refused(monkeypatch):
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", "1M")
    with pytest.raises(MemoryBudgetError, match=r"n_modes = 200 \[-\]"):
        ModalModel(P, n_modes=200)


def test_modal_model_cached_build_not_refused(monkeypatch):
    """A model already built in this process costs nothing to construct again."""
    ModalModel(P, n_modes=4)
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", "1")
    assert ModalModel(P, n_modes=4).n_modes == 4


@pytest.mark.parametrize("residual", ["no", "False", 0, 1, None, 1.0])
def test_modal_model_residual_must_be_bool(residual):
    with pytest.raises(TypeError, match="residual"):
        ModalModel(P, n_modes=4, residual=residual)


def test_modal_model_residual_numpy_bool():
    assert ModalModel(P, n_modes=4, residual=np.bool_(False)).residual is False
    assert ModalModel(P, n_modes=4, residual=np.True_).n_states == ModalModel(P, 4).n_states
