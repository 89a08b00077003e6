"""The LLA model (paper 000 eqs. 1-13) against hand computations and the published fit."""
import math

import casadi as ca
import numpy as np
import pytest
from exobalance.mina import actuator

PUBLISHED = [41.14, -42.75, -47.03, -12.84]


@pytest.fixture(scope="module")
def fitted(paper_tables):
    return actuator.fit_table(paper_tables["gear_ratio_data"], paper_tables["lla_actuator"].iloc[0], 3, "shipped")


@pytest.fixture(scope="module")
def lla(fitted):
    return fitted[1]


@pytest.fixture(scope="module")
def joints(paper_tables):
    return {j.dh_joint: j for j in actuator.dh_joints(paper_tables["dh_joint_map"], paper_tables["lla_joint_map"],
                                                      paper_tables["passive_torque"])}


def test_fit_recovers_published_coefficients(fitted):
    fit = fitted[0].iloc[0]
    np.testing.assert_allclose([fit[f"c{k}"] for k in range(4)], PUBLISHED, atol=1e-9)
    assert fit["residual_rms"] < 1e-9
    assert fit["n_points"] == 24


def test_fit_of_noisy_data_is_least_squares():
    """On noisy data the fit's residual is orthogonal to the polynomial basis (normal equations)."""
    rng = np.random.default_rng(3)
    angles = np.linspace(-2.3, 0, 40)
    ratios = np.polynomial.polynomial.polyval(angles, PUBLISHED) + rng.normal(0, 0.3, angles.size)
    coeffs, rms = actuator.fit_gear_ratio(angles, ratios)
    residual = ratios - actuator.gear_ratio(angles, coeffs)
    basis = np.vander(angles, 4, increasing=True)
    np.testing.assert_allclose(basis.T @ residual, 0, atol=1e-8)
    assert 0.2 < rms < 0.4
    with pytest.raises(ValueError, match="more than 3"):
        actuator.fit_gear_ratio(angles[:3], ratios[:3])


def test_gear_ratio_and_speed_by_hand(lla):
    assert lla.ratio(0.0) == pytest.approx(41.14)
    assert lla.ratio(-1.0) == pytest.approx(41.14 + 42.75 - 47.03 + 12.84)
    assert lla.omega_max == pytest.approx(3340 * 2 * math.pi / 60)
    assert lla.omega_max == pytest.approx(349.76, abs=0.005)
    assert lla.torque_max == 2.7


def test_hexagon_vertices_lie_on_its_boundary(lla):
    for theta_a in np.linspace(-2.3, 0, 7):
        vertices = lla.hexagon(theta_a)
        assert len(vertices) == 6
        for tau, vel in vertices:
            g = np.array(lla.limits(theta_a, vel, tau))
            assert g.max() == pytest.approx(0.0, abs=1e-12)  # on the boundary
            assert (g <= 1e-12).all()  # and feasible
            assert np.array(lla.limits(theta_a, 1.01 * vel, 1.01 * tau)).max() > 0  # just outside
        # counterclockwise polygon: positive shoelace area equal to the rectangle minus two corner triangles
        x, y = vertices[:, 0], vertices[:, 1]
        area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
        tau_max, vel_max = 2.7 * lla.ratio(theta_a), lla.omega_max / lla.ratio(theta_a)
        assert area == pytest.approx(4 * tau_max * vel_max - tau_max * vel_max)


def test_actuator_limits_by_hand(lla):
    """At theta_A = 0: R = 41.14, T R = 111.078 Nm, omega / R = 8.5018 rad/s."""
    r = 41.14
    tau_max, vel_max = 2.7 * r, lla.omega_max / r
    # midpoint of the quadrant-I edge: eq. 3 active, eqs. 1-2 slack by half
    g = lla.limits(0.0, vel_max / 2, tau_max / 2)
    np.testing.assert_allclose(g, [-0.5, -1.5, -0.5, -1.5, 0.0, -2.0], atol=1e-12)
    # quadrant II corner (negative work) is feasible: no torque-speed coupling there
    assert max(lla.limits(0.0, vel_max, -tau_max)) == pytest.approx(0.0, abs=1e-12)
    # 10 % over the stall torque
    assert lla.limits(0.0, 0.0, 1.1 * tau_max)[2] == pytest.approx(0.1)


def _paper_eq8(i, th):
    return {2: th - 1.05, 3: -th, 4: -(th + math.pi / 2) - 1.28, 5: th + math.pi / 2 - 1.28,
            6: th, 7: -th - 1.05}[i]


def _tau_h(joint, th):
    params = {"ankle": (-0.0005781, 5.819, 0.967, -6.090), "knee": (0, 0, 6.250, -4.521),
              "hip": (-1.210, 6.351, 0.476, -5.910)}[joint]
    b1, k1, b2, k2 = params
    return b1 * math.exp(k1 * th) + b2 * math.exp(k2 * th)


def _paper_eq11(i, tau, th):
    return {2: tau - _tau_h("ankle", th), 3: -(tau - _tau_h("knee", th)),
            4: -(tau - _tau_h("hip", th + math.pi / 2)), 5: tau + _tau_h("hip", -th - math.pi / 2),
            6: tau + _tau_h("knee", -th), 7: -tau - _tau_h("ankle", -th)}[i]


def test_eq8_and_eq11_as_printed(joints):
    """The DH-space maps built from the tables equal eqs. 8 and 11 typed in from the paper."""
    rng = np.random.default_rng(11)
    for i, joint in joints.items():
        for th, tau in zip(rng.uniform(-3.5, 1.5, 20), rng.normal(0, 80, 20)):
            assert joint.to_actuator(th) == pytest.approx(_paper_eq8(i, th), abs=1e-12)
            assert joint.actuator_torque(tau, th) == pytest.approx(_paper_eq11(i, tau, th), rel=1e-12, abs=1e-9)
            h = 1e-6  # d f_i / dt by finite differences
            rate = (joint.to_actuator(th + h) - joint.to_actuator(th - h)) / (2 * h)
            assert joint.to_actuator_rate(1.0) == pytest.approx(rate, abs=1e-8)


def test_passive_torque_by_hand(joints):
    assert joints[2].passive_torque(0.0) == pytest.approx(-0.0005781 + 0.967)
    assert joints[3].passive_torque(1.0) == pytest.approx(6.25 * math.exp(-4.521))
    hip = -1.0  # 57 deg hip flexion: theta_4 = hip - pi/2
    assert joints[4].passive_torque(hip - math.pi / 2) == pytest.approx(
        -1.210 * math.exp(-6.351) + 0.476 * math.exp(5.910))


def test_dh_limits_eqs_9_12_13_by_hand(joints, lla):
    """Eqs. 9, 12, 13 at one state of the right knee (theta_3 = 0.8 rad, theta_A = -0.8 rad)."""
    knee = joints[3]
    th, thd, tau = 0.8, 2.0, 60.0
    r = lla.ratio(-0.8)
    f_dot = -thd
    phi = -(tau - 6.25 * math.exp(-4.521 * th))
    expected = [f_dot * r / lla.omega_max - 1, -f_dot * r / lla.omega_max - 1,
                phi / (2.7 * r) - 1, -phi / (2.7 * r) - 1,
                (f_dot * r + lla.omega_max / (2.7 * r) * phi) / lla.omega_max - 1,
                -(f_dot * r + lla.omega_max / (2.7 * r) * phi) / lla.omega_max - 1]
    np.testing.assert_allclose(knee.limits(lla, th, thd, tau), expected, rtol=1e-12)


def test_two_sided_usage_is_the_same_set_as_the_six_limits(joints, lla):
    """The NLP imposes |usage| <= 1 (three two-sided rows); the check and the figures use the six
    one-sided limits of eqs. 9, 12, 13: the largest violation is the same at any state."""
    rng = np.random.default_rng(1)
    for joint in joints.values():
        for th, thd, tau in zip(rng.uniform(-1.5, 1.5, 50), rng.uniform(-6, 6, 50), rng.uniform(-150, 150, 50)):
            usage = np.abs(joint.usage(lla, th, thd, tau))
            assert usage.max() - 1 == pytest.approx(max(joint.limits(lla, th, thd, tau)), abs=1e-12)


def test_torque_and_velocity_bounds_are_where_limits_become_active(joints, lla, built):
    bounds = built[2].set_index("dh_joint")
    for i, joint in joints.items():
        for th in np.linspace(bounds.loc[i, "lower_rad"], bounds.loc[i, "upper_rad"], 5):
            lo, hi = joint.torque_bounds(lla, th)
            assert max(joint.limits(lla, th, 0.0, hi)) == pytest.approx(0, abs=1e-12)
            assert max(joint.limits(lla, th, 0.0, lo)) == pytest.approx(0, abs=1e-12)
            unloaded = joint.sign * joint.passive_torque(th)  # the actuator carries no torque
            assert max(joint.limits(lla, th, joint.velocity_bound(lla, th), unloaded)) == pytest.approx(0, abs=1e-12)


def test_functions_accept_casadi_symbols(joints, lla):
    """The same functions build CasADi expressions for the NLPs; they evaluate like numpy."""
    th, thd, tau = ca.SX.sym("th"), ca.SX.sym("thd"), ca.SX.sym("tau")
    for joint in joints.values():
        f = ca.Function("g", [th, thd, tau], [ca.vertcat(*joint.limits(lla, th, thd, tau))])
        np.testing.assert_allclose(np.asarray(f(0.3, -1.2, 25.0)).ravel(), joint.limits(lla, 0.3, -1.2, 25.0),
                                   rtol=1e-12)


def test_limit_samples_cover_dh_ranges(joints, lla, built):
    _, _, bounds = built
    samples = actuator.joint_limit_samples(list(joints.values()), lla, bounds, 11)
    assert len(samples) == 66
    knee = samples[samples.dh_joint == 3]
    assert knee.theta_rad.min() == pytest.approx(0.0) and knee.theta_rad.max() == pytest.approx(math.radians(118))
    assert (samples.torque_upper_Nm > samples.torque_lower_Nm).all()
    # the right hip's deep flexion maps beyond theta_A = 0, outside the LLA's admissible range
    hip = samples[samples.dh_joint == 4]
    assert not hip.in_actuator_range.all() and hip.in_actuator_range.any()


LLA_SPEC = {"model": "lla", "stall_torque_scale": 1.0, "generation": 1}


def test_generation_one_is_the_papers_motor_and_gearbox(paper_tables):
    """Paper 002's Generation One: 7.2 Nm motor, 24:1, 60 Nm structural peak, 80 r/min peak output
    speed taken as the no-load end of the torque-speed line (hand-computed)."""
    gen1 = actuator.joint_actuator(paper_tables, {**LLA_SPEC, "model": "fixed_ratio"}, 3)
    assert gen1.gear_ratio == 24.0
    no_load = 80 * 2 * math.pi / 60 * 24  # rad/s at the motor
    assert gen1.omega_max == pytest.approx(no_load)
    # at half the peak output speed and a quarter of the stall output torque: on the line at 3/4
    speed, load, both, peak = gen1.usage(0.0, 0.5 * 80 * 2 * math.pi / 60, 0.25 * 7.2 * 24)
    assert (speed, load, both) == pytest.approx((0.5, 0.25, 0.75))
    assert peak == pytest.approx(0.25 * 7.2 * 24 / 60)  # 43.2 Nm of the 60 Nm structure
    # the structure binds first in torque: 61 Nm at rest violates only the peak row
    limits = np.array(gen1.limits(0.0, 0.0, 61.0))
    assert limits.max() == pytest.approx(61 / 60 - 1)
    assert np.sum(limits > 0) == 1


def test_a_generation_without_a_complete_row_is_refused(paper_tables):
    with pytest.raises(ValueError, match="generation 2 .* gives no motor_peak_torque_Nm"):
        actuator.joint_actuator(paper_tables, {**LLA_SPEC, "model": "fixed_ratio", "generation": 2}, 3)
    with pytest.raises(ValueError, match="not a row"):
        actuator.joint_actuator(paper_tables, {**LLA_SPEC, "model": "fixed_ratio", "generation": 7}, 3)


def test_the_stall_torque_scale_scales_only_the_torque_limit(paper_tables, lla):
    twice = actuator.joint_actuator(paper_tables, {**LLA_SPEC, "stall_torque_scale": 2.0}, 3)
    assert actuator.joint_actuator(paper_tables, LLA_SPEC, 3) == lla
    theta_a, rate, tau = -1.25, 0.3, 40.0
    speed, load, _ = lla.usage(theta_a, rate, tau)
    speed2, load2, both2 = twice.usage(theta_a, rate, tau)
    assert (speed2, load2, both2) == pytest.approx((speed, load / 2, speed + load / 2))


def test_lla_limits_are_its_usage_on_both_sides(lla):
    speed, load, both = lla.usage(-1.0, 0.2, 15.0)
    assert lla.limits(-1.0, 0.2, 15.0) == pytest.approx([speed - 1, -speed - 1, load - 1, -load - 1, both - 1, -both - 1])
    assert actuator.NoActuatorLimits().limits(-1.0, 0.2, 1e6) == []
