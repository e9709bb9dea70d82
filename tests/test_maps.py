"""Stability maps: agreement with the exact spectrum and the sampled loop, the PDE
decay rate and the convergence flag, per-point failures, executors."""

import concurrent.futures as cf

import numpy as np
import pytest

from shearopt import ArmParams, Gains, exact_spectrum
from shearopt.maps import map_point, stability_map
from shearopt.sampled import sampled_loop


@pytest.fixture(scope="module")
def small_axes():
    return dict(
        k=np.linspace(-0.5, 3.0, 6), k1=np.array([0.0, 10.0, 79.2, 300.0]), k2=np.array([0.0, 0.5])
    )


@pytest.mark.slow
def test_continuous_map_matches_exact_spectrum():
    """The map's decay rate is the PDE's: against exact_spectrum (characteristic
    function, independent of the modal model) at points of a small slice."""
    p = ArmParams.paper()
    ks, k1s = np.array([0.3, 0.85, 2.0]), np.array([10.0, 79.2, 300.0])
    ds = stability_map(p, k=ks, k1=k1s, k2=0.5, n_modes=12, executor="serial", progress=False)
    for k in ks:
        for k1 in k1s:
            ex = exact_spectrum(p, Gains(k, k1, 0.5), omega_max=2000.0)
            got = ds.sel(k=k, k1=k1, k2=0.5)
            assert float(got.decay_rate) == pytest.approx(ex.decay_rate, rel=1e-9)
            assert bool(got.stable) == ex.exponentially_stable
            assert bool(got.converged)


@pytest.mark.slow
def test_slow_pi_pole_to_full_precision():
    """The paper's gains: the decisive root is the PI pole near -k2/k1 = -0.0063 1/s next
    to modes at 1e4 rad/s; the map refines it on the secular function to 1e-11."""
    p = ArmParams.paper()
    ex = exact_spectrum(p, Gains.paper_set_point(), omega_max=600.0)
    got = map_point(p, Gains.paper_set_point(), n_modes=32)
    assert got["rate"] == pytest.approx(ex.abscissa, rel=1e-11)
    assert got["stable"] and got["converged"] and got["reason"] == 0
    assert ex.abscissa == pytest.approx(-0.5 / 79.2, rel=0.01)  # the PI pole near -k2/k1


def test_lag_without_damping_is_not_exponentially_stable():
    """Drive lag, no damping: every mode decays but Re lambda_n -> 0 (derived in
    shearopt.spectrum.asymptotics), so the map says 'not stable' with reason 3 and a
    decay rate of 0 although the truncation's own rate is negative."""
    p = ArmParams.paper().replace(motor_lag=0.002)
    got = map_point(p, Gains.paper_set_point())
    assert got["rate"] < -1e-3  # the truncation alone looks stable
    assert got["decay_rate"] == 0.0 and not got["stable"] and got["reason"] == 3


def test_sampled_points_equal_single_point_analysis(small_axes):
    p = ArmParams.paper().replace(damping_ratio=0.01)
    ds = stability_map(
        p, n_modes=8, sample_time=0.008, executor="serial", progress=False, **small_axes
    )
    lp = sampled_loop(p, 0.008, 8)
    for k in small_axes["k"]:
        rho = lp.spectral_radius(Gains(k, 79.2, 0.5))
        pt = ds.sel(k=k, k1=79.2, k2=0.5)
        if bool(pt.converged):
            assert float(pt.rate) == pytest.approx(np.log(rho) / 0.008, rel=1e-9, abs=1e-9)
        assert bool(pt.stable) == (rho < 1 and bool(pt.converged))


def test_extra_axes_and_bounds_flags():
    p = ArmParams.paper()
    ds = stability_map(
        p,
        k=[0.85],
        k1=[79.2],
        k2=[0.5, 2000.0],
        sample_time=[0.004, 0.008],
        damping_ratio=[0.0, 0.01],
        n_modes=6,
        executor="serial",
        progress=False,
    )
    assert dict(ds.sizes) == {"k": 1, "k1": 1, "k2": 2, "sample_time": 2, "damping_ratio": 2}
    assert bool(ds.bounds_quoted.sel(k2=0.5).item()) and not bool(
        ds.bounds_quoted.sel(k2=2000.0).item()
    )
    assert bool(ds.bounds_computed.sel(k2=2000.0).item())
    # undamped sampled loops are never stable (see studies/sampled_critical_gain.py)
    assert not ds.stable.sel(damping_ratio=0.0).any()


def test_huge_gain_is_reported_per_point_not_fatal():
    """k = 1e200 overflows its matrices: that point gets NaN with reason 2, the rest of
    the chunk is computed."""
    p = ArmParams.paper()
    ds = stability_map(
        p, k=[0.85, 1e200], k1=79.2, k2=0.5, n_modes=6, executor="serial", progress=False
    ).squeeze()
    bad = ds.sel(k=1e200)
    assert np.isnan(float(bad.rate)) and int(bad.reason) == 2 and not bool(bad.stable)
    assert bool(ds.sel(k=0.85).stable)


@pytest.mark.parametrize(
    "kw,word",
    [
        ({"k": []}, "k"),
        ({"k1": [np.nan]}, "k1"),
        ({"k": [1.0, 1.0]}, "repeated"),
        ({"k2": "abc"}, "k2"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"sample_time": [-1.0]}, "sample_time"),
        ({"n_modes": 0}, "n_modes"),
        ({"n_modes": 2.5}, "n_modes"),
        ({"damping_ratio": [1.5]}, "damping_ratio"),
        ({"store": "x.h5"}, "store"),
        ({"executor": "threads"}, "executor"),
        ({"k": np.arange(2_000_001.0)}, "k"),
    ],
)
def test_bad_input(kw, word):
    with pytest.raises(ValueError, match=word):
        stability_map(ArmParams.paper(), progress=False, **kw)


def test_map_memory_budget(monkeypatch):
    """A grid too large to hold in memory is refused before any work, naming the remedy."""
    monkeypatch.setenv("SHEAROPT_MEMORY_BUDGET", "1M")
    with pytest.raises(ValueError, match="store"):
        stability_map(
            ArmParams.paper(), k=np.linspace(0, 1, 200), k1=np.linspace(1, 2, 200), progress=False
        )


@pytest.mark.slow
def test_process_pool_matches_serial(small_axes):
    p = ArmParams.paper()
    kw = dict(n_modes=6, chunk_size=8, progress=False, **small_axes)
    with cf.ProcessPoolExecutor(2) as ex:
        par = stability_map(p, executor=ex, **kw)
    ser = stability_map(p, executor="serial", **kw)
    np.testing.assert_array_equal(par.decay_rate.values, ser.decay_rate.values)


@pytest.mark.slow
@pytest.mark.distributed
def test_dask_local_cluster(small_axes):
    distributed = pytest.importorskip("distributed")
    p = ArmParams.paper()
    kw = dict(n_modes=6, chunk_size=8, progress=False, **small_axes)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        ds = stability_map(p, executor=client.get_executor(), **kw)
    ser = stability_map(p, executor="serial", **kw)
    np.testing.assert_array_equal(ds.decay_rate.values, ser.decay_rate.values)


@pytest.mark.slow
def test_binned_tail_law_gives_the_same_map_as_per_point(monkeypatch):
    """Many distinct shear gains: the tail law at bin edges (kernel._tails) must give the
    bit-identical chunk that a per-point evaluation gives (it is used only where it cannot
    decide the decay rate)."""
    from shearopt.maps import kernel

    rng = np.random.default_rng(3)
    n = 2 * kernel.TAIL_BINS + 20
    g = np.column_stack(
        [10 ** rng.uniform(-2, 1, n), 10 ** rng.uniform(0, 3, n), rng.uniform(0, 5, n)]
    )
    cfg = kernel.MapConfig(ArmParams.paper(), 8, True, None, False)
    binned = kernel.compute_chunk(cfg, g)
    monkeypatch.setattr(kernel, "TAIL_BINS", 10**6)
    per_point = kernel.compute_chunk(cfg, g)
    for name, v in binned.items():
        assert np.array_equal(v, per_point[name], equal_nan=v.dtype.kind == "f"), name


_CHECK_CASES = {
    "continuous": (ArmParams.paper(), None),
    "continuous, modal damping": (ArmParams.paper().replace(damping_ratio=0.01), None),
    "continuous, Kelvin-Voigt": (ArmParams.paper().replace(kelvin_voigt=1e-4), None),
    "continuous, lagged servo": (ArmParams.paper().replace(motor_lag=0.003), None),
    "continuous, torque drive": (
        ArmParams.paper().replace(motor="torque", motor_lag=0.01, damping_ratio=0.005),
        None,
    ),
    "sampled": (ArmParams.paper().replace(damping_ratio=0.01), 0.008),
    "sampled, undamped": (ArmParams.paper(), 0.008),
    "sampled, lag": (ArmParams.paper().replace(damping_ratio=0.01, motor_lag=0.002), 0.008),
    "sampled, fractional delay": (
        ArmParams.paper().replace(damping_ratio=0.01, input_delay=0.003),
        0.008,
    ),
}


@pytest.mark.parametrize(
    "case",
    [
        c if c in ("continuous", "sampled") else pytest.param(c, marks=pytest.mark.slow)
        for c in _CHECK_CASES
    ],
)
def test_selective_resolution_check_equals_checking_every_root(case):
    # the 2N check runs only on roots that can decide a variable (maps.kernel._check_roots);
    # oracle: the same chunk with every root checked at 2N (full_check=True)
    from shearopt.maps.kernel import MapConfig, _eigvals, compute_chunk

    params, T = _CHECK_CASES[case]
    cfg = MapConfig(params, 8, True, T, False)
    rng = np.random.default_rng(11)
    g = np.column_stack([rng.uniform(-1, 5, 300), rng.uniform(0, 200, 300), rng.uniform(0, 5, 300)])
    ev, _ = _eigvals(cfg, g)
    full = compute_chunk(cfg, g, roots=ev, full_check=True)
    sel = compute_chunk(cfg, g, roots=ev)
    for name, a in full.items():
        b = sel[name]
        if a.dtype.kind == "f":
            same = np.isclose(a, b, rtol=1e-12, atol=0.0) | (np.isnan(a) & np.isnan(b))
        else:
            same = a == b
        assert same.all(), (name, int((~same).sum()))


@pytest.mark.parametrize("kernel", ["dense", "structured"])
@pytest.mark.parametrize("sample_time", [None, 0.008])
def test_arm_modes_decoupled_at_zero_shear_gain(kernel, sample_time):
    """k = 0: the shear is not fed back, so the arm's modes are not seen by the loop and
    stay the open-loop cantilever modes. With modal damping zeta every one has damping
    ratio zeta exactly (continuous; sampled: ln z / T of the modes below the Nyquist
    frequency pi / T, the first mode among them), so zeta_min = zeta and the least damped
    is a damped cantilever frequency omega_n sqrt(1 - zeta^2), omega_n = b_n^2 sqrt(alpha)
    / l^2, b_n the clamped-free roots of 1 + cos b cosh b = 0 (sampled: the first, the
    only one below Nyquist; continuous: all tie, so any of them). 0.2.0 reported NaN or
    the PI roots' 0.997 there, marked 'ok' (issue 21)."""
    from scipy.optimize import brentq

    zeta = 0.01
    p = ArmParams.paper().replace(damping_ratio=zeta)
    ds = stability_map(
        p, k=[0.0], k1=[20.0, 50.0, 79.2], k2=[0.5], sample_time=sample_time,
        kernel=kernel, progress=False,
    )  # fmt: skip
    b = [brentq(lambda x: 1 + np.cos(x) * np.cosh(x), (n - 0.5) * np.pi - 1, (n - 0.5) * np.pi + 1)
         for n in range(1, 17)]  # fmt: skip
    damped = np.array(b) ** 2 * np.sqrt(p.alpha) / p.length**2 * np.sqrt(1 - zeta**2)
    np.testing.assert_allclose(ds["zeta_min"].values, zeta, rtol=1e-9)
    wl = ds["omega_least"].values.ravel()
    if sample_time is not None:
        np.testing.assert_allclose(wl, damped[0], rtol=1e-9)
    else:
        assert np.all(np.min(np.abs(wl[:, None] / damped[None, :] - 1), axis=1) < 1e-9)
    assert ds["stable"].values.all() and (ds["reason"].values == 0).all()


def test_zeta_min_continuous_in_k_near_zero():
    """A tiny shear gain couples the arm weakly: the least damping ratio moves
    continuously away from the open-loop zeta (no jump at k = 0), and agrees with the
    dense eigenvalues of the 32-mode sampled closed loop (an independent computation)."""
    p = ArmParams.paper().replace(damping_ratio=0.01)
    T = 0.008
    ks = [0.0, 1e-6, 1e-3]
    ds = stability_map(p, k=ks, k1=[79.2], k2=[0.5], sample_time=T, progress=False)
    lp = sampled_loop(p, T, 32)
    for k in ks:
        lam = np.log(np.linalg.eigvals(lp.closed_loop(Gains(k, 79.2, 0.5))).astype(complex)) / T
        osc = lam[(lam.imag > 1e-6) & (np.abs(lam) < 2000.0)]  # resolved low modes
        z_ref = float(np.min(-osc.real / np.abs(osc)))
        assert float(ds["zeta_min"].sel(k=k).item()) == pytest.approx(z_ref, rel=1e-6)


@pytest.mark.parametrize("sample_time", [None, 0.008])
def test_no_nan_variable_with_reason_ok(sample_time):
    """Whatever the gains (negative, zero, past k*, k1 = k2 = 0), a map variable that is
    NaN comes with a reason code other than 0 ('ok')."""
    for p in (ArmParams.paper(), ArmParams.paper().replace(motor_lag=0.002)):
        ds = stability_map(
            p, k=np.linspace(-2.0, 20.0, 12), k1=[0.0, 79.2, 1000.0], k2=[0.0, 50.0],
            sample_time=sample_time, n_modes=8, progress=False,
        )  # fmt: skip
        bad = np.zeros(ds["reason"].shape, dtype=bool)
        for name in ("rate", "decay_rate", "rate_vibration", "zeta_min", "omega_least"):
            bad |= ~np.isfinite(ds[name].values)
        assert not np.any(bad & (ds["reason"].values == 0))


def test_zeta_min_undecided_when_a_less_damped_mode_is_unresolved():
    """8 ms loop, 1 % damping, the paper's gains: at N = 6 the least damped arm mode
    moves by more than 1e-3 between 6 and 12 modes, and the least damped resolved value
    (0.025) is 4x the truth. The map says zeta_min is undecided there (reason 5), and at
    N = 16, where the modes are resolved, gives the least damping of the dense 32-mode
    closed loop to its stated accuracy (values resolved to 1e-3 relative: 1e-3 absolute
    in a damping ratio)."""
    p = ArmParams.paper().replace(damping_ratio=0.01)
    T, g = 0.008, Gains(0.85, 79.2, 0.5)
    low = map_point(p, g, sample_time=T, n_modes=6)
    assert low["stable"] and low["reason"] == 5
    high = map_point(p, g, sample_time=T, n_modes=16)
    lam = np.log(np.linalg.eigvals(sampled_loop(p, T, 32).closed_loop(g)).astype(complex)) / T
    osc = lam[(lam.imag > 1e-6) & (np.abs(lam) < 2000.0)]
    assert high["reason"] == 0
    assert high["zeta_min"] == pytest.approx(float(np.min(-osc.real / np.abs(osc))), abs=1e-3)


_SCREEN_CASES = {
    "ideal": ArmParams.paper(),
    "ideal, gauges": ArmParams.paper().replace(sensor="gauges"),
    "ideal, payload": ArmParams.paper().replace(payload_ratio=0.5),
    "strain": ArmParams.paper().replace(controller="strain"),
    "lag": ArmParams.paper().replace(motor_lag=0.002),
    "lag, viscous": ArmParams.paper().replace(motor_lag=0.002, viscous_damping=5.0),
    "Kelvin-Voigt": ArmParams.paper().replace(kelvin_voigt=1e-4),
    "torque, shear rate": ArmParams.paper().replace(
        motor="torque", motor_lag=0.01, controller="shear_rate"
    ),
}


@pytest.mark.parametrize(
    "case",
    [c if c == "ideal" else pytest.param(c, marks=pytest.mark.slow) for c in _SCREEN_CASES],
)
def test_screened_tail_law_gives_the_same_map_as_the_full_law(case, monkeypatch):
    """The map reads the full tail law only where a sparse screen of the chain says it
    could decide the decay rate (kernel._screened); oracle: the same chunks with the
    full law at every gain (the screen switched off), over negative, zero, small and
    large shear gains."""
    from shearopt.maps import kernel

    p = _SCREEN_CASES[case]
    axes = dict(
        k=np.r_[-1.0, 0.0, np.geomspace(1e-3, 50.0, 10)], k1=[0.0, 79.2, 1e3], k2=[0.0, 5.0]
    )
    kw = dict(n_modes=8, executor="serial", progress=False)
    screened = stability_map(p, **axes, **kw)
    kernel._SCREEN_CACHE.clear()
    monkeypatch.setattr(kernel, "_tail_screen", lambda params, ks, n_from: np.full(ks.size, np.nan))
    full = stability_map(p, **axes, **kw)
    for name in screened.data_vars:
        a, b = screened[name].values, full[name].values
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), name


def test_sampled_map_with_kelvin_voigt_damping():
    """Kelvin-Voigt damping makes the modes beyond N decay so fast that exp(-T b / 2)
    underflows to 0 (0.2.0: 'math domain error' at the default N = 16). The map's rate
    equals ln of the spectral radius of the 16-mode sampled loop over T (an independent
    dense computation)."""
    p = ArmParams.paper().replace(kelvin_voigt=1e-4)
    ds = stability_map(p, k=[0.5, 0.85], k1=[79.2], k2=[0.5], sample_time=0.008, progress=False)
    lp = sampled_loop(p, 0.008, 16)
    for k in (0.5, 0.85):
        pt = ds.sel(k=k, k1=79.2, k2=0.5)
        rho = lp.spectral_radius(Gains(k, 79.2, 0.5))
        assert bool(pt.stable) and float(pt.rate) == pytest.approx(np.log(rho) / 0.008, rel=1e-8)


@pytest.mark.parametrize("kernel", ["dense", "structured"])
def test_nyquist_root_counts_as_oscillatory(kernel):
    """A real negative z (the loop alternating sign every sample) is the Nyquist
    oscillation, whichever sign of zero its imaginary part rounds to: at k = -5,
    k1 = 1e15 the least damped value is z = -0.9934..., zeta = -ln|z| / |ln z| < 0 by
    the dense eigenvalues of the 8-mode sampled loop; the structured kernel's
    continuation gave it Im = -0 and reported the arm's 0.0100 with reason 0."""
    p = ArmParams.paper().replace(damping_ratio=0.01)
    g = Gains(-5.0, 1e15, 0.5)
    ds = stability_map(
        p, k=[-5.0], k1=[20.0, 1e15], k2=[0.5], sample_time=0.008, kernel=kernel,
        n_modes=8, progress=False,
    )  # fmt: skip
    z = np.linalg.eigvals(sampled_loop(p, 0.008, 8).closed_loop(g))
    zn = z[(z.real < 0) & (np.abs(z.imag) < 1e-9)]
    lam = (np.log(np.abs(zn)) + 1j * np.pi) / 0.008
    z_ref = float(np.min(-lam.real / np.abs(lam)))
    assert float(ds.zeta_min.sel(k1=1e15).item()) == pytest.approx(z_ref, rel=1e-6)
