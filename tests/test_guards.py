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


# ---------------------------------------------------------------- stability_boundary
def _boundary(**kw):
    from shearopt.boundary import stability_boundary

    return stability_boundary(P, {"k2": 0.5}, ("k", "k1"), **kw)


@pytest.mark.parametrize("n_omega", [0, 1, 15, -3, 2.5, "20000", None])
def test_boundary_n_omega_must_be_an_integer_of_at_least_16(n_omega):
    """n_omega = 0 used to return an empty boundary."""
    with pytest.raises((ValueError, TypeError), match="n_omega"):
        _boundary(omega_max=500.0, n_omega=n_omega)


def test_boundary_smallest_n_omega_traces_points():
    bd = _boundary(omega_max=500.0, n_omega=16)
    assert bd.omega.size >= 8  # the two halves of the grid share at most their ends


@pytest.mark.parametrize("kw", [{"omega_max": "2e4"}, {"omega_max": float("nan")}])
def test_boundary_omega_max_named(kw):
    with pytest.raises((ValueError, TypeError), match=r"omega_max .*\[rad s\^-1\]"):
        _boundary(n_omega=200, **kw)


def test_boundary_billion_frequencies_refused_by_default():
    """1e9 samples: ~650 GiB and hours; refused before the grid is allocated."""
    with pytest.raises((MemoryBudgetError, WorkBudgetError), match=r"n_omega = 1000000000 \[-\]"):
        _boundary(n_omega=10**9)


def test_boundary_memory_refused(monkeypatch):
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", "1M")  # 20000 samples need ~14 MB
    with pytest.raises(MemoryBudgetError, match="n_omega = 20000"):
        _boundary()


# ------------------------------------------------------------------- exact_spectrum
def test_exact_spectrum_huge_strip_refused_by_default():
    """omega_max = 1e12 rad/s: ~1.3e5 eigenvalues, hours of work."""
    from shearopt.spectrum.exact import exact_spectrum

    with pytest.raises(WorkBudgetError, match=r"omega_max = 1e\+12 \[rad/s\] \(about \d+ eig"):
        exact_spectrum(P, G, omega_max=1e12)


def test_exact_spectrum_largest_strip_in_use_still_runs():
    """4e5 rad/s is the widest strip the package asks for (small_delay_analysis)."""
    from shearopt.spectrum.exact import exact_spectrum

    sp = exact_spectrum(P, G, omega_max=4e5, tail=False)
    assert sp.values.size > 40


def test_exact_spectrum_work_budget_from_environment(monkeypatch):
    from shearopt.spectrum.exact import exact_spectrum

    monkeypatch.setenv("SHEAROPT_WORK_BUDGET", "0.001")
    with pytest.raises(WorkBudgetError, match=r"omega_max = 3000 \[rad/s\]"):
        exact_spectrum(P, G, omega_max=3000.0)


# ----------------------------------------------------------------- delay_margin_map
LAG_VISC = P.replace(motor_lag=0.002, viscous_damping=40.0)
BIG_AXES = dict(
    k=np.linspace(0.05, 2.0, 1000), k1=np.linspace(10.0, 200.0, 1000), k2=np.linspace(0.1, 1, 100)
)


def test_delay_margin_map_1e8_points_refused_by_default():
    """The check comes before Z and before the stability map of 1e8 points."""
    from shearopt.delay import delay_margin_map

    with pytest.raises((WorkBudgetError, MemoryBudgetError), match=r"100000000-point .*k, k1, k2"):
        delay_margin_map(LAG_VISC, **BIG_AXES)


def test_delay_margin_map_counts_only_stable_points(monkeypatch):
    """Unstable points cost nothing: 1e8 of them with the verdicts given are no search."""
    from shearopt.delay import delay_margin_map

    monkeypatch.setenv("SHEAROPT_WORK_BUDGET", "0.001")
    few = dict(k=[0.5, 1.0], k1=[50.0, 100.0], k2=[0.5])
    with pytest.raises(WorkBudgetError, match="4 stable points"):
        delay_margin_map(LAG_VISC, stable=np.ones(4, bool), **few)


def test_delay_margin_map_memory_refused(monkeypatch):
    from shearopt.delay import delay_margin_map

    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", "1K")
    with pytest.raises(MemoryBudgetError, match="k, k1, k2"):
        delay_margin_map(LAG_VISC, [0.5], [50.0], [0.5], stable=[False])


@pytest.mark.parametrize(
    "kw,word",
    [
        ({"stable": np.ones(5, bool)}, "stable"),
        ({"omega_max": "1e6"}, r"omega_max .*\[rad s\^-1\]"),
    ],
)
def test_delay_margin_map_bad_input_named(kw, word):
    from shearopt.delay import delay_margin_map

    with pytest.raises((ValueError, TypeError), match=word):
        delay_margin_map(LAG_VISC, [0.5, 1.0], [50.0, 100.0], [0.5], **kw)


# -------------------------------------------------------------------- stability_map
def test_map_1e8_points_in_memory_refused_by_default():
    """1e8 points fit the memory budget (47 B a point) but run for hours: without a
    store a killed sweep loses everything, so it is refused, naming store=."""
    from shearopt.maps import stability_map

    # (a machine with less than 9 GB of memory refuses it for its size first)
    with pytest.raises((WorkBudgetError, MemoryBudgetError), match=r"100000000-point map.*store="):
        stability_map(P, progress=False, **BIG_AXES)


def test_map_with_store_is_not_time_bounded(monkeypatch, tmp_path):
    """A store sweep is resumable: the work budget does not apply, the memory one does."""
    from shearopt.maps import stability_map

    monkeypatch.setenv("SHEAROPT_WORK_BUDGET", "0.001")  # the least allowed
    # 200 points of N = 4 are estimated above 1 ms; the models (N = 4, 5) below it
    kw = dict(
        k=np.linspace(0.1, 2.0, 20),
        k1=np.linspace(10.0, 200.0, 10),
        n_modes=4,
        check_modes=5,
        progress=False,
        executor="serial",
    )
    with pytest.raises(WorkBudgetError, match="store="):
        stability_map(P, **kw)
    ds = stability_map(P, store=tmp_path / "m.zarr", **kw)
    assert ds.stable.size == 200


def test_map_chunk_memory_refused(monkeypatch):
    """chunk_size points of closed-loop matrices per worker (~33 GB here, the held map
    43 MB), named before any work."""
    from shearopt.maps import stability_map

    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", "2G")
    with pytest.raises(MemoryBudgetError, match=r"chunk_size = 10000000 \[-\]"):
        stability_map(P, k=BIG_AXES["k"], k1=BIG_AXES["k1"], chunk_size=10**7, progress=False)


def test_boundary_huge_omega_max_refused_by_default():
    """The cost of a frequency sample grows with |s|: omega_max = 1e15 rad/s ran 81 s
    (review of issue 21); refused before any work, naming omega_max."""
    from shearopt import ArmParams
    from shearopt.boundary import stability_boundary
    from shearopt.resources import WorkBudgetError

    with pytest.raises(WorkBudgetError, match="omega_max"):
        stability_boundary(ArmParams.paper(), {"k2": 0.5}, omega_max=1e15)


def test_fem_simulation_with_many_elements_refused_by_default():
    """FEMModel(P, 2000).simulate ran for minutes (review of issue 21): its work grows
    like n_elements^3; refused before the transition matrix is built, naming the
    elements."""
    from shearopt import ArmParams, Gains
    from shearopt.fem import FEMModel
    from shearopt.references import SetPoint
    from shearopt.resources import WorkBudgetError

    with pytest.raises(WorkBudgetError, match="elements"):
        FEMModel(ArmParams.paper(), 2000).simulate(
            Gains(0.85, 79.2, 0.5), SetPoint(0.1), t_final=0.1
        )
