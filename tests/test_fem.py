"""The Hermite FEM: convergence to the exact spectrum with measured order, agreement
with the modal model in time, and the energy identity along FEM solutions."""

import numpy as np
import pytest

from shearopt import ArmParams, Gains, exact_spectrum
from shearopt.convergence import fit_order
from shearopt.fem import FEMModel
from shearopt.references import SetPoint
from shearopt.simulation import simulate


def _lowest(ev, n=3):
    ev = ev[ev.imag > 0]
    return ev[np.argsort(ev.imag)][:n]


def test_open_loop_fem_frequencies_converge_at_fourth_order(paper):
    """Cubic Hermite elements: eigenvalue errors O(h^4) (Strang & Fix), against the
    roots of 1 + cos b cosh b = 0 (Blevins' table)."""
    b = np.array([1.87510407, 4.69409113, 7.85475744])
    om = np.sqrt(paper.alpha) * (b / paper.length) ** 2
    ns = np.array([4, 8, 16])
    errs = []
    for ne in ns:
        w, _ = FEMModel(paper, int(ne)).structural_modes()
        errs.append(abs(w[2] - om[2]) / om[2])
    assert fit_order(ns, errs) == pytest.approx(4.0, abs=0.3)


@pytest.mark.slow
def test_closed_loop_fem_matches_exact_spectrum(paper, paper_gains):
    ex = exact_spectrum(paper, paper_gains, omega_max=2000.0).oscillatory(3)
    ns = np.array([8, 16, 32])
    errs = []
    for ne in ns:
        errs.append(
            np.max(
                np.abs(_lowest(FEMModel(paper, int(ne)).eigenvalues(paper_gains)) - ex) / np.abs(ex)
            )
        )
    assert fit_order(ns, errs) == pytest.approx(4.0, abs=0.3)
    e64 = _lowest(FEMModel(paper, 64).eigenvalues(paper_gains))
    assert np.max(np.abs(e64 - ex) / np.abs(ex)) < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [{"payload_ratio": 0.5}, {"sensor": "gauges"}, {"motor_lag": 0.005}, {"controller": "strain"}],
)
def test_fem_variants_match_exact(changes):
    p = ArmParams.paper().replace(**changes)
    g = Gains(-0.5 if changes.get("controller") == "strain" else 0.85, 79.2, 0.5)
    ex = exact_spectrum(p, g, omega_max=2000.0).oscillatory(3)
    np.testing.assert_allclose(_lowest(FEMModel(p, 64).eigenvalues(g)), ex, rtol=1e-5)


def test_fem_and_modal_set_point_agree(paper, paper_gains):
    fr = FEMModel(paper, 64).simulate(paper_gains, SetPoint(0.1), 3.0, dt=1e-3)
    mr = simulate(paper, paper_gains, SetPoint(0.1), 3.0, n_modes=32, dt=1e-3)
    assert np.max(np.abs(fr.tip - mr.tip)) < 1e-5
    assert np.max(np.abs(fr.x - mr.x)) < 1e-5


def test_fem_damped_matches_modal(paper, paper_gains):
    """With 2 % modal damping (built from the mesh's own modes) FEM and modal agree."""
    from shearopt import ModalModel

    p = paper.replace(damping_ratio=0.02)
    md = _lowest(ModalModel(p, 32).eigenvalues(paper_gains))
    np.testing.assert_allclose(_lowest(FEMModel(p, 48).eigenvalues(paper_gains)), md, rtol=2e-5)


@pytest.mark.slow
def test_energy_identity_along_fem_solution(paper):
    """Sec. II-B for y = w'': E(0) - E(T) = int_0^T c k [y_t'(root)]^2 dt (the corrected
    factor), and E decays at twice the spectral abscissa of the exact spectrum."""
    from shearopt.validate import fem_energy_check

    r = fem_energy_check(32, t_final=1.0)
    assert r["energy_lost"] == pytest.approx(r["boundary_integral"], rel=1e-5)
    assert r["decay_rate_from_energy"] == pytest.approx(r["twice_abscissa"], rel=2e-3)


def test_fem_bad_input(paper):
    with pytest.raises(ValueError, match="n_elements"):
        FEMModel(paper, 0)
    with pytest.raises(ValueError, match="shear_rate"):
        FEMModel(paper.replace(motor="torque", motor_lag=0.01, controller="shear_rate"), 8)


def test_fem_sampled_loop_matches_modal():
    """The 8 ms digital loop on the FEM (ideal servo, gauges, 1 % damping) against the
    modal model with N = 32: the tip agrees to 1e-5 m."""
    from shearopt.fem import fem_held_plant

    p = ArmParams.paper().replace(sensor="gauges", damping_ratio=0.01)
    g = Gains.paper_set_point()
    ref = simulate(p, g, 0.1, 2.0, sample_time=0.008, n_modes=32, dt=0.001)
    r = simulate(p, g, 0.1, 2.0, sample_time=0.008, plant=fem_held_plant(FEMModel(p, 64)), dt=0.001)
    assert np.max(np.abs(r.tip - ref.tip)) < 1e-5


@pytest.mark.slow
@pytest.mark.parametrize("motor", ["velocity", "torque"])
def test_fem_held_plant_with_a_drive_converges_to_the_modal_loop(motor):
    """Lagged velocity drive and torque drive (5 ms) in the FEM's sampled loop: its
    eigenvalues (|z| > 0.5) converge to the modal model's (N = 32, an independent
    discretization) at the Hermite elements' fourth order in h (measured from 16, 32 and
    64 elements); the held voltage is a state so the sensor's x_tt feedthrough reads it."""
    from shearopt.fem import fem_held_plant
    from shearopt.sampled import sampled_loop

    p = ArmParams.paper().replace(sensor="gauges", damping_ratio=0.01, motor_lag=0.005, motor=motor)
    g = Gains.paper_set_point()
    zm = np.linalg.eigvals(sampled_loop(p, 0.008, 32).closed_loop(g))
    ref = zm[np.abs(zm) > 0.5]
    err = []
    for ne in (16, 32, 64):
        zf = np.linalg.eigvals(
            sampled_loop(p, 0.008, plant=fem_held_plant(FEMModel(p, ne))).closed_loop(g)
        )
        err.append(max(np.min(np.abs(zf - z)) for z in ref))
    orders = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert err[-1] < 1e-3
    assert np.all(orders > 3.5), orders
