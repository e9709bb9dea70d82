"""Time responses against independent solutions and python-control's step_info."""

import numpy as np
import pytest

from shearopt import Gains, cantilever_modes
from shearopt.metrics import step_info
from shearopt.references import Astroid, Circle, FunctionReference, SampledReference, SetPoint
from shearopt.simulation import simulate, simulate_xy

from .test_model import hand_A


def _hand_step(p, g, n, xd, t):
    """Set-point response by eigen-decomposition of the hand-assembled closed loop."""
    ms = cantilever_modes(p, n, residual=True)
    om = np.append(ms.omega, ms.residual.omega)
    ga = np.append(ms.gamma, ms.residual.gamma)
    m = om.size
    c = p.servo_gain
    A = hand_A(p, g, n)
    b = np.zeros(2 + 2 * m)
    b[0] = c * g.k1
    b[1] = -1.0
    b[2 + m :] = -ga * c * (-g.k1 * c * g.k1 + g.k2)
    z0 = np.zeros(2 + 2 * m)
    z0[2 + m :] = -ga * c * g.k1 * xd  # the ideal servo's velocity step at t = 0+
    zss = -np.linalg.solve(A, b * xd)
    lam, V = np.linalg.eig(A)
    coef = np.linalg.solve(V, z0 - zss)
    z = (V @ (coef[:, None] * np.exp(lam[:, None] * t[None, :]))).real.T + zss
    # tip: x + sum phi_n(l) q_n + residual mode with the static tail of w(l)
    phil = ms.shape([p.length])[:, 0]
    tail = -(p.length**4) / (8 * p.alpha) + phil @ (ms.gamma / ms.omega**2)
    row = np.append(phil, -tail * ms.residual.omega**2 / ms.residual.gamma)
    return z[:, 0] + z[:, 2 : 2 + m] @ row


def test_set_point_equals_independent_modal_solution(paper, paper_gains):
    t = np.linspace(0, 3, 3001)
    r = simulate(paper, paper_gains, SetPoint(0.1), 3.0, n_modes=12, dt=1e-3)
    ref = _hand_step(paper, paper_gains, 12, 0.1, t)
    assert np.max(np.abs(r.tip - ref)) < 1e-6
    assert r.x[-1] == pytest.approx(0.1, abs=1e-4)


@pytest.mark.slow
def test_saturation_path_equals_linear_when_inactive(paper, paper_gains):
    lin = simulate(paper, paper_gains, SetPoint(0.1), 0.5, n_modes=4, dt=1e-3)
    sat = simulate(
        paper.replace(voltage_limit=100.0), paper_gains, SetPoint(0.1), 0.5, n_modes=4, dt=1e-3
    )
    assert np.max(np.abs(lin.tip - sat.tip)) < 1e-7


@pytest.mark.slow
def test_saturation_limits_voltage(paper, paper_gains):
    r = simulate(
        paper.replace(voltage_limit=3.0), paper_gains, SetPoint(0.1), 1.0, n_modes=4, dt=1e-3
    )
    assert np.max(np.abs(r.voltage)) <= 3.0 + 1e-12
    # velocity-limited: the cart cannot move faster than c V_lim
    assert np.max(np.abs(np.diff(r.x) / 1e-3)) <= paper.servo_gain * 3.0 * (1 + 1e-6)


def test_sampled_converges_to_continuous(paper, paper_gains):
    """With a drive lag (2 ms) the digital loop converges to the continuous one at first
    order in T. (With the ideal servo it does not in general: each held-voltage step is a
    velocity jump whose root-shear response is singular, and fast sampling can then
    destabilise modes near the Nyquist frequency; see the sampled-data study.)"""
    p = paper.replace(damping_ratio=0.01, motor_lag=0.002)
    cont = simulate(p, paper_gains, SetPoint(0.1), 1.0, n_modes=6, dt=1e-4)
    errs = []
    ts = np.array([2e-3, 1e-3, 5e-4, 2.5e-4])
    for T in ts:
        r = simulate(p, paper_gains, SetPoint(0.1), 1.0, sample_time=T, n_modes=6, dt=1e-4)
        ci = np.interp(r.t, cont.t, cont.x)
        errs.append(np.max(np.abs(r.x - ci)))
    order = np.polyfit(np.log(ts), np.log(errs), 1)[0]
    assert order == pytest.approx(1.0, abs=0.2)


def test_unstable_sampled_loop_raises(paper, paper_gains):
    with pytest.raises(RuntimeError, match="unstable"):
        simulate(paper, Gains(5.0, 79.2, 0.5), SetPoint(0.1), 30.0, sample_time=0.008, n_modes=4)


def test_noise_is_seeded(paper, paper_gains):
    p = paper.replace(damping_ratio=0.01)
    a = simulate(
        p, paper_gains, SetPoint(0.1), 0.5, sample_time=0.008, n_modes=4, noise=0.05, seed=3
    )
    b = simulate(
        p, paper_gains, SetPoint(0.1), 0.5, sample_time=0.008, n_modes=4, noise=0.05, seed=3
    )
    c = simulate(
        p, paper_gains, SetPoint(0.1), 0.5, sample_time=0.008, n_modes=4, noise=0.05, seed=4
    )
    np.testing.assert_array_equal(a.tip, b.tip)
    assert not np.array_equal(a.tip, c.tip)


def test_circle_feedforward_tracks(paper):
    g = Gains(0.34, 79.2, 0.5)
    r = simulate_xy(
        paper.replace(damping_ratio=0.01),
        g,
        Circle(axis="x"),
        Circle(axis="y"),
        6.0,
        sample_time=0.008,
        n_modes=8,
    )
    # after the start-up transient the tip follows the 70 mm circle closely
    assert r.tracking(after=3.0)["max"] < 0.005
    assert r.tracking(after=0.0)["max"] > 0.05  # starts at the origin, 70 mm away


def test_references_derivatives():
    t = np.linspace(0, 3, 3001)
    for ref in (Circle(axis="x"), Circle(axis="y"), Astroid(axis="x"), Astroid(axis="y")):
        x, v, a = ref(t)
        np.testing.assert_allclose(np.gradient(x, t)[5:-5], v[5:-5], atol=2e-4)
        np.testing.assert_allclose(np.gradient(v, t)[5:-5], a[5:-5], atol=2e-3)
    f = FunctionReference(lambda s: 0.05 * np.sin(s))
    x, v, a = f(t)
    np.testing.assert_allclose(v, 0.05 * np.cos(t), atol=1e-8)
    s = SampledReference(t, 0.05 * np.sin(t))
    np.testing.assert_allclose(s(t[10:-10])[1], 0.05 * np.cos(t[10:-10]), atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize(
    "sys",
    [
        (
            [[-1.0, -1.0], [1.0, 0.0]],
            [[1.0], [0.0]],
            [[0.0, 1.0]],
            [[0.0]],
        ),  # python-control doc example
        ([[-2.0]], [[2.0]], [[1.0]], [[0.0]]),
        ([[0.0, 1.0], [-4.0, -0.4]], [[0.0], [4.0]], [[1.0, 0.0]], [[0.0]]),
    ],
)
def test_step_info_matches_python_control(sys):
    control = pytest.importorskip("control")
    s = control.ss(*sys)
    t = np.linspace(0, 30, 30001)
    resp = control.step_response(s, t)
    ref = control.step_info(s, T=t)
    got = step_info(resp.time, resp.outputs, final=float(s.dcgain()))
    dt = t[1] - t[0]
    for key in ("RiseTime", "SettlingTime", "PeakTime"):
        assert got[key] == pytest.approx(ref[key], abs=dt)
    for key in (
        "Overshoot",
        "Undershoot",
        "Peak",
        "SettlingMin",
        "SettlingMax",
        "SteadyStateValue",
    ):
        assert got[key] == pytest.approx(ref[key], rel=5e-3, abs=1e-9)


@pytest.mark.parametrize(
    "kw,word",
    [
        ({"t_final": -1.0}, "t_final"),
        ({"sample_time": 0.0}, "sample_time"),
        ({"reference": "circle"}, "reference"),
        ({"noise": 0.1}, "sample_time"),
    ],
)
def test_bad_input(paper, paper_gains, kw, word):
    args = {"t_final": 1.0, **kw}
    with pytest.raises(ValueError, match=word):
        simulate(paper, paper_gains, n_modes=2, **args)


def test_response_export(tmp_path, paper, paper_gains):
    import json

    import xarray as xr

    r = simulate(paper, paper_gains, SetPoint(0.1), 0.2, n_modes=2)
    r.to_netcdf(tmp_path / "r.nc")
    back = xr.load_dataset(tmp_path / "r.nc")
    np.testing.assert_array_equal(back.tip.values, r.tip)
    assert back.tip.attrs["units"] == "m"
    assert json.loads(r.to_json())["t"][-1] == pytest.approx(0.2)
