"""Each verdict of shearopt validate, asserted (the test fails if a verdict changes)."""

import copy

import pytest

# one worker computes the quick claims for this module and tests/test_scripts.py
pytestmark = pytest.mark.xdist_group("quick_report")


@pytest.fixture(scope="module")
def quick_claims(quick_claims_list):
    return {c.number: c for c in copy.deepcopy(quick_claims_list)}


@pytest.mark.slow
def test_claim1_exponential_stability(quick_claims):
    """Holds for the paper's ideal servo (high modes level off at -alpha/(c k l)), not for
    a drive lag (Re lambda_n -> 0), none for a torque drive: 'holds, qualified'."""
    c = quick_claims[1]
    assert c.verdict == "holds, qualified"
    rates = c.numbers["max_re_by_k"]
    assert all(r < 0 for r in rates.values())
    d = c.numbers["drives"]
    assert d["ideal"]["tail_form"] == "constant" and d["ideal"]["decay_rate"] > 0
    assert d["ideal"]["tail_limit"] == pytest.approx(-78.91 / (0.0925 * 1.0 * 0.6), rel=1e-12)
    assert d["lag 2 ms"]["tail_form"] == "zero" and d["lag 2 ms"]["decay_rate"] == 0.0
    assert d["torque 10 ms"]["decay_rate"] <= 0.0
    # first-order perturbation of mode 1 at small k: q_tt + omega^2 q = -gamma x_tt with
    # x_t = -c k phi3(0) q and phi3(0) = -gamma omega^2 / alpha (phi3 = third derivative)
    # give Re(lambda_1) = -c k gamma_1^2 omega_1^2 / (2 alpha); gamma_1 by quadrature.
    from scipy.integrate import quad

    from shearopt import ArmParams, cantilever_modes

    p = ArmParams.paper()
    ms = cantilever_modes(p, 1)
    gamma1 = quad(lambda r: ms.shape([r])[0, 0], 0, p.length)[0]
    predicted = -p.servo_gain * 0.01 * gamma1**2 * ms.omega[0] ** 2 / (2 * p.alpha)
    assert rates[0.01] == pytest.approx(predicted, rel=2e-3)


@pytest.mark.slow
def test_claim2_strain_feedback_sign(quick_claims):
    c = quick_claims[2]
    assert c.verdict == "refuted"
    assert c.numbers["min_re_k+0.1"] > 0 and c.numbers["max_re_k-0.1"] < 0
    assert c.numbers["rho_sampled_k-1_zeta1pc"] < 1


@pytest.mark.slow
def test_claim3_position_unchanged(quick_claims):
    c = quick_claims[3]
    assert c.numbers["max_cart_difference_m"] < 0.01 * 0.1
    assert (
        c.numbers["tip_vibration_after_1.5s_shear_m"]
        < 0.2 * c.numbers["tip_vibration_after_1.5s_pi_m"]
    )


@pytest.mark.slow
def test_claim4_bounds(quick_claims):
    c = quick_claims[4]
    assert c.verdict == "holds, qualified"
    assert c.numbers["computed"]["stable_inside"] == 1.0
    assert c.numbers["exact_k1_slope_at_k2_0.5"] == pytest.approx(
        c.numbers["bound18_k1_slope"] / 4, rel=1e-4
    )


@pytest.mark.slow
def test_claim5_lambda1(quick_claims):
    c = quick_claims[5]
    assert c.verdict == "refuted"
    # from the tabulated root beta_1 l = 1.87510407 (Blevins)
    assert c.numbers["ratio"] == pytest.approx(78.91 * (1.87510407 / 0.6) ** 4 / 246.74, rel=1e-8)


@pytest.mark.slow
def test_claim6_payload(quick_claims):
    assert quick_claims[6].verdict == "holds"


@pytest.mark.slow
def test_claim7_torque_drive(quick_claims):
    c = quick_claims[7]
    assert c.verdict == "holds"
    # shear rate with a torque drive is the velocity servo's shear loop with k / tau
    assert c.numbers["max_re_shear_rate_k0.01"] == pytest.approx(
        c.numbers["velocity_servo_k1"], rel=1e-9
    )


@pytest.mark.slow
def test_claim8_sampling(quick_claims):
    c = quick_claims[8]
    assert c.numbers["k_star_undamped"] is None
    assert 0.005 < c.numbers["least_damping_k0.85"] < 0.01
    assert c.numbers["k_star_zeta1pc_gauges"] == pytest.approx(
        c.numbers["k_star_zeta1pc_point"], rel=1e-3
    )


@pytest.mark.slow
def test_claim9_energy_rate(quick_claims):
    c = quick_claims[9]
    assert c.verdict == "corrected"
    assert c.numbers["ratio_to_c_k"] == pytest.approx(1.0, rel=1e-9)
    assert c.numbers["ratio_to_c_k_over_alpha"] == pytest.approx(78.91, rel=1e-9)


@pytest.mark.slow
def test_claim10_small_delays(quick_claims):
    """The verdict from the high-frequency loop gain (LRW 1996), confirmed independently by
    the roots of the exact delayed characteristic function at a small delay: the ideal
    servo has a root with Re > 0 at tau_d = 0.1 ms, the Kelvin-Voigt arm none."""
    from shearopt.delay import _max_re_with_delay
    from shearopt.params import ArmParams, Gains

    c = quick_claims[10]
    assert c.verdict == "refuted"
    rows = c.numbers
    assert not rows["ideal servo (the paper's model)"]["robust"]
    assert not rows["lag 2 ms"]["robust"]
    assert rows["Kelvin-Voigt 1e-4 s"]["robust"]
    g = Gains(0.85, 79.2, 0.5)
    p = ArmParams.paper()
    assert _max_re_with_delay(p, g, 1e-4)[0] > 100.0
    assert _max_re_with_delay(p.replace(kelvin_voigt=1e-4), g, 1e-4)[0] < 0.0
