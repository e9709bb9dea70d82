"""The CasADi modal model: hand-assembled matrices, convergence to the exact PDE
spectrum with measured order, and structural properties."""

import numpy as np
import pytest

from shearopt import ArmParams, Gains, ModalModel, cantilever_modes, exact_spectrum

from .conftest import fit_order


def hand_A(p: ArmParams, g: Gains, n: int, zeta: float = 0.0) -> np.ndarray:
    """Ideal servo, point shear, residual mode; assembled with numpy from the ODEs
    x_t = c V, V = -k1 x - k2 I - k s, s = -(1/alpha) sum gamma_j omega_j^2 q_j (force
    balance with the complete mass), q_tt = -omega^2 q - 2 zeta omega q_t - gamma x_tt."""
    ms = cantilever_modes(p, n, residual=True)
    om = np.append(ms.omega, ms.residual.omega)
    ga = np.append(ms.gamma, ms.residual.gamma)
    cs = -ga * om**2 / p.alpha
    m = om.size
    c = p.servo_gain
    A = np.zeros((2 + 2 * m, 2 + 2 * m))
    xt = np.zeros(2 + 2 * m)
    xt[0], xt[1], xt[2 : 2 + m] = -c * g.k1, -c * g.k2, -c * g.k * cs
    A[0] = xt
    A[1, 0] = 1.0
    A[2 : 2 + m, 2 + m :] = np.eye(m)
    acc = -c * g.k1 * xt
    acc[0] += -c * g.k2
    acc[2 + m :] += -c * g.k * cs
    A[2 + m :, 2 : 2 + m] = -np.diag(om**2)
    A[2 + m :, 2 + m :] = -np.diag(2 * zeta * om)
    A[2 + m :] -= np.outer(ga, acc)
    return A


@pytest.mark.parametrize("zeta", [0.0, 0.02])
def test_casadi_jacobian_equals_hand_assembly(zeta):
    p = ArmParams.paper().replace(damping_ratio=zeta)
    g = Gains(0.85, 79.2, 0.5)
    lin = ModalModel(p, 12, residual=True).linearize(g)
    A = hand_A(p, g, 12, zeta)
    scale = np.abs(A).max()
    np.testing.assert_allclose(lin.A, A, rtol=1e-12, atol=1e-12 * scale)


def test_plain_shear_series_equals_phi3():
    """residual=False uses sum phi_n'''(0) q_n, which the plain output must reproduce."""
    p = ArmParams.paper()
    m = ModalModel(p, 6, residual=False)
    lin = m.linearize(Gains(0.85, 0, 0))
    c_shear, _ = lin.output("root_shear")
    phi3 = cantilever_modes(p, 6).shape([0.0], 3)[:, 0]
    np.testing.assert_allclose(c_shear[2:8], phi3, rtol=1e-12)


def _lowest(ev, n=3):
    ev = ev[ev.imag > 0]
    return ev[np.argsort(ev.imag)][:n]


@pytest.mark.slow
@pytest.mark.parametrize("k", [0.85, 9.19])
def test_modal_converges_to_exact_with_measured_order(paper, k):
    g = Gains(k, 79.2, 0.5)
    ex = exact_spectrum(paper, g, omega_max=2000.0).oscillatory(3)
    ns_plain, ns_res = np.array([16, 32, 64]), np.array([4, 6, 8, 12])
    err_plain, err_res = [], []
    for n in ns_plain:
        e_p = _lowest(ModalModel(paper, int(n), residual=False).eigenvalues(g))
        err_plain.append(np.max(np.abs(e_p - ex) / np.abs(ex)))
    for n in ns_res:
        e_r = _lowest(ModalModel(paper, int(n), residual=True).eigenvalues(g))
        err_res.append(np.max(np.abs(e_r - ex) / np.abs(ex)))
    order_plain = fit_order(ns_plain, err_plain)
    order_res = fit_order(ns_res, err_res)
    assert order_plain == pytest.approx(1.0, abs=0.25)
    # The residual mode matches two moments of the truncated tail's transfer function,
    # so the error of the retained-mode eigenvalues falls like N^-9 (measured ~ 8-10).
    assert order_res > 7.0
    # the acceptance: N = 32 matches the three lowest to 1e-6 relative
    e32 = _lowest(ModalModel(paper, 32, residual=True).eigenvalues(g))
    assert np.max(np.abs(e32 - ex) / np.abs(ex)) < 1e-6


def test_pure_shear_feedback_damps_every_mode(paper):
    for k in (0.1, 0.85, 5.0):
        ev = ModalModel(paper, 16).eigenvalues(Gains(k, 0.0, 0.0))
        nonzero = ev[np.abs(ev) > 1e-8]
        assert nonzero.size == ev.size - 2  # x and I: the two zero eigenvalues
        assert np.all(nonzero.real < 0)
    ev0 = ModalModel(paper, 16).eigenvalues(Gains(0.0, 0.0, 0.0))
    # k = 0 is conservative: every eigenvalue on the imaginary axis
    assert np.max(np.abs(ev0.real)) < 1e-9 * np.max(np.abs(ev0))


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [
        {"payload_ratio": 0.5},
        {"sensor": "gauges"},
        {"motor_lag": 0.005},
        {"motor": "torque", "motor_lag": 0.01, "controller": "shear_rate"},
        {"controller": "strain"},
    ],
)
def test_variants_match_exact(changes):
    """Each loop variant's modal model against the exact characteristic function."""
    p = ArmParams.paper().replace(**changes)
    k = (
        0.02
        if changes.get("controller") == "shear_rate"
        else (0.5 if changes.get("controller") == "strain" else 0.85)
    )
    g = Gains(k, 79.2, 0.5)
    ex = exact_spectrum(p, g, omega_max=2000.0).oscillatory(3)
    md = _lowest(ModalModel(p, 40).eigenvalues(g))
    np.testing.assert_allclose(md, ex, rtol=1e-6)


@pytest.mark.slow
def test_linear_model_api(paper, paper_gains):
    m = ModalModel(paper, 8)
    lin = m.linearize(paper_gains)
    assert lin.A.shape == (m.n_states, m.n_states)
    assert lin.state_names[:2] == ("x", "I")
    assert "tip" in lin.output_names and lin.units["shear"] == "m^-2"
    d = lin.discretize(0.008)
    # exact ZOH: Ad = expm(A T) checked against the eigen-decomposition
    w, v = np.linalg.eig(lin.A)
    ad = (v * np.exp(w * 0.008)) @ np.linalg.inv(v)
    np.testing.assert_allclose(d.Ad, ad.real, atol=1e-9)
    sys = lin.to_control()
    np.testing.assert_allclose(
        np.sort_complex(sys.poles()), np.sort_complex(lin.eigenvalues()), rtol=1e-6
    )


def test_saturation_linearization():
    p = ArmParams.paper().replace(voltage_limit=5.0)
    m = ModalModel(p, 6)
    g = Gains(0.85, 79.2, 0.5)
    inside = m.linearize(g)
    x0 = np.zeros(m.n_states)
    x0[0] = -1.0  # 79 V demanded: saturated
    sat = m.linearize(g, x0=x0)
    assert np.allclose(sat.A[0], 0.0)  # x_t = c V_limit: no feedback at this point
    assert not np.allclose(inside.A[0], 0.0)


def test_bad_model_input(paper):
    with pytest.raises(ValueError, match="n_modes"):
        ModalModel(paper, 0)
    m = ModalModel(paper, 4)
    with pytest.raises(ValueError, match="gains"):
        m.linearize([1.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="x0"):
        m.linearize(Gains(1.0), x0=np.zeros(3))


def test_equal_models_share_one_build(monkeypatch):
    """ModalModel(params, n, residual) is built once per process (shearopt.model._BUILT):
    an equal model reuses the CasADi functions and read-only mode arrays, and linearizes
    to exactly the matrices of a fresh build; other parameters get their own build; the
    store stays bounded."""
    import shearopt.model as M

    p = ArmParams.paper().replace(motor_lag=0.0031)  # not built by another test
    g = Gains(0.85, 79.2, 0.5)
    M._BUILT.pop((p, 10, True), None)
    a = M.ModalModel(p, 10)
    b = M.ModalModel(p, 10)
    assert b.jacobians is a.jacobians and b.modes is a.modes
    with pytest.raises(ValueError, match="read-only"):
        b.modes.omega[0] = 1.0
    M._BUILT.pop((p, 10, True))
    fresh = M.ModalModel(p, 10)
    assert fresh.jacobians is not a.jacobians
    la, lf = b.linearize(g), fresh.linearize(g)
    for x, y in ((la.A, lf.A), (la.B, lf.B), (la.C, lf.C), (la.D, lf.D)):
        np.testing.assert_array_equal(x, y)
    assert M.ModalModel(p, 10, residual=False).jacobians is not a.jacobians
    assert M.ModalModel(p.replace(motor_lag=0.0032), 10).jacobians is not a.jacobians
    monkeypatch.setattr(M, "_BUILT_MAX", 3)
    for i in range(6):
        M.ModalModel(p.replace(motor_lag=0.001 + 1e-6 * i), 2)
    assert len(M._BUILT) == 3
    # least recently used out: using the oldest kept model keeps it
    keys = list(M._BUILT)
    M.ModalModel(keys[0][0], 2)
    M.ModalModel(p.replace(motor_lag=0.002), 2)
    assert keys[0] in M._BUILT and keys[1] not in M._BUILT
    # a model above _BUILT_MODES is built every time, not kept
    big = M.ModalModel(p, M._BUILT_MODES + 1)
    assert (p, M._BUILT_MODES + 1, True) not in M._BUILT and big.modes.omega.flags.writeable


def test_discrete_model_to_control():
    """DiscreteModel.to_control(): python-control's own c2d of the continuous system
    (zero-order hold, an independent discretization) has the same Ad, Bd, and the
    exported system keeps dt and the names."""
    import control

    m = ModalModel(ArmParams.paper(), 4)
    lin = m.linearize(Gains(0.85, 79.2, 0.5))
    d = lin.discretize(0.008)
    sys = d.to_control()
    assert sys.dt == 0.008 and sys.state_labels == list(d.state_names)
    ref = control.c2d(lin.to_control(), 0.008, method="zoh")
    np.testing.assert_allclose(sys.A, ref.A, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(sys.B, ref.B, rtol=1e-9, atol=1e-12)
