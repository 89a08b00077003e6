"""The balance measures beside the BSB against independent computations: the LIP bound against a
simulated LIP with its centre of pressure at the edge, the flywheel margin against a simulation
of the flywheel model, the margin of stability and the BSB's area and sensitivities by hand."""
import numpy as np
import pandas as pd
import pytest
from exobalance.bsb import measures
from scipy.integrate import solve_ivp

G, Y, EDGE = 9.81, 1.0, 0.2


def _lip(x0, v0, cmp_of_t, t_end):
    """The LIP's COM (x, v) at t_end: x'' = omega^2 (x - p(t)), p the centroidal moment pivot."""
    omega2 = G / Y
    done = solve_ivp(lambda t, s: [s[1], omega2 * (s[0] - cmp_of_t(t))], (0, t_end), [x0, v0], rtol=1e-11,
                     atol=1e-12, max_step=0.01)
    return done.y[:, -1]


def test_at_the_lip_bound_the_com_just_comes_to_rest_over_the_edge():
    """From the forward bound with the centre of pressure at the front edge, the COM approaches the
    edge and stops there; a little faster it passes it, a little slower it falls back."""
    x0 = -0.05
    _, v_forward = measures.lip_bounds(x0, Y, G, (-0.1, EDGE))
    x, v = _lip(x0, float(v_forward), lambda t: EDGE, 3.0)
    assert x == pytest.approx(EDGE, abs=1e-4) and abs(v) < 1e-3
    assert _lip(x0, float(v_forward) + 0.01, lambda t: EDGE, 3.0)[0] > EDGE + 0.01
    assert _lip(x0, float(v_forward) - 0.01, lambda t: EDGE, 3.0)[0] < EDGE - 0.01
    backward, _ = measures.lip_bounds(x0, Y, G, (-0.1, EDGE))
    assert backward == pytest.approx(-np.sqrt(G / Y) * 0.05)


def test_the_flywheel_margin_is_what_a_spun_and_stopped_flywheel_buys():
    """The flywheel model: the torque tau moves the centroidal moment pivot by tau / (m g) beyond the
    edge for t1, back by as much for t1 (the flywheel stopped, having turned tau t1^2 / I); from the
    widened bound the COM comes to rest over the edge, and the flywheel's angle is the room given."""
    mass, torque, inertia, angle = 115.0, 120.0, 8.0, 0.3
    delta = float(measures.flywheel_margin(torque, inertia, angle, mass, G, Y))
    t1 = np.sqrt(angle * inertia / torque)
    shift = torque / (mass * G)
    x0 = 0.0
    _, v_forward = measures.lip_bounds(x0, Y, G, (-0.1, EDGE), delta)
    pivot = lambda t: EDGE + shift if t < t1 else EDGE - shift if t < 2 * t1 else EDGE  # noqa: E731
    x, v = _lip(x0, float(v_forward), pivot, 2 * t1 + 3.0)
    assert x == pytest.approx(EDGE, abs=1e-3) and abs(v) < 5e-3
    assert torque / inertia * t1 ** 2 == pytest.approx(angle)
    assert 0 < delta < shift  # never more than the pivot's shift (an endless spin)
    assert float(measures.flywheel_margin(torque, inertia, 0.0, mass, G, Y)) == 0.0


def test_the_margin_of_stability_by_hand():
    """XCoM = x + v / omega0; MoS forward to the front edge, backward to the rear edge."""
    geometry = type("G", (), {"heel_a": 0.1, "toe_b": 0.2, "metatarsal_x": -0.3})()
    com = pd.DataFrame({"t_s": [0.0, 0.1], "phase": ["transfer", "swing"], "com_x_m": [0.0, 0.1],
                        "com_vx_mps": [0.3, 0.5], "com_y_m": [1.0, 1.0]})
    env = pd.DataFrame({"com_x_m": [-0.5, 0.5], "v_backward_mps": [-1.0, -1.0], "v_forward_mps": [1.0, 0.2],
                        "balanced": [True, True]})
    margins = measures.gait_margins(com, geometry, G, {"single": env, "double": env})
    omega = np.sqrt(G)
    assert margins["xcom_m"].tolist() == pytest.approx([0.3 / omega, 0.1 + 0.5 / omega])
    assert margins["mos_forward_m"].tolist() == pytest.approx([0.2 - 0.3 / omega, 0.2 - 0.1 - 0.5 / omega])
    assert margins["mos_backward_m"].tolist() == pytest.approx([0.3 / omega + 0.3, 0.1 + 0.5 / omega + 0.1])
    # the swing sample's XCoM, 0.26 m, lies beyond the front edge; the BSB at x = 0.1 allows up to
    # 1.0 - 0.8 * 0.6 = 0.52 m/s, so it calls 0.5 m/s balanced: the two disagree there
    assert margins["xcom_inside"].tolist() == [True, False]
    assert margins["bsb_inside"].tolist() == [True, True] and margins["disagree"].tolist() == [False, True]


def test_the_area_and_its_sensitivity_by_hand():
    """Two points 0.1 m apart, intervals [-0.5, 1.0] and [-0.7, 0.5]: area (1.5 + 1.2) 0.1 = 0.27 m^2/s;
    with d v_forward / d ln(torque) = 0.2, 0.1 and d v_backward / d ln(torque) = -0.1, 0: for 1 %
    more torque 0.01 (0.3 + 0.1) 0.1 = 0.0004 m^2/s."""
    rows = [{"mode": "single", "com_y_m": 1.0, "com_x_m": x, "direction": d, "status": "balanced", "v_extreme_mps": v,
             "dv_dln_torque_a_mps": s, "dv_dln_friction_mps": 0.0}
            for x, d, v, s in ((0.0, "forward", 1.0, 0.2), (0.0, "backward", -0.5, -0.1),
                               (0.1, "forward", 0.5, 0.1), (0.1, "backward", -0.7, 0.0))]
    table = measures.area_sensitivities(pd.DataFrame(rows), 0.1).set_index("limit")
    assert table.loc["torque_a", "area_m2ps"] == pytest.approx(0.27)
    assert table.loc["torque_a", "area_change_per_percent_m2ps"] == pytest.approx(0.0004)
    assert table.loc["torque_a", "rank"] == 1 and table.loc["friction", "area_change_per_percent_m2ps"] == 0.0


def test_a_predicted_area_adds_each_limits_change_times_its_log_change():
    areas = pd.DataFrame({"mode": "single", "com_y_m": 1.0, "limit": ["torque_a", "torque_b", "friction"],
                          "area_m2ps": 0.27, "area_change_per_percent_m2ps": [0.0004, 0.0001, 0.0]})
    predicted = measures.predicted_area(areas, {"torque_a": np.log(2.0), "torque_b": np.log(2.0)})
    assert predicted["predicted_area_m2ps"].item() == pytest.approx(0.27 + 100 * 0.0005 * np.log(2.0))


def test_what_the_lip_misses_and_overstates_by_hand():
    """BSB [-0.5, 1.0] at x = 0 and no balanced state at x = 0.1; the LIP's [0.0, 0.6] and [-0.3, 0.3]:
    missed 0.5 + 0.4 = 0.9 of 1.5 (times the spacing), overstated 0 + 0.6."""
    table = pd.DataFrame({"mode": "single", "com_y_m": 1.0, "com_x_m": [0.0, 0.1],
                          "bsb_backward_mps": [-0.5, np.nan], "bsb_forward_mps": [1.0, np.nan],
                          "bsb_status_backward": ["balanced", "no_balanced_state"],
                          "bsb_status_forward": ["balanced", "no_balanced_state"],
                          "lip_backward_mps": [0.0, -0.3], "lip_forward_mps": [0.6, 0.3],
                          "flywheel_backward_mps": [-0.1, -0.4], "flywheel_forward_mps": [0.7, 0.4]})
    agreement = measures.agreement(table, 0.1).set_index("measure")
    assert agreement.loc["lip", "bsb_area_m2ps"] == pytest.approx(0.15)
    assert agreement.loc["lip", "missed_m2ps"] == pytest.approx(0.09)
    assert agreement.loc["lip", "overstated_m2ps"] == pytest.approx(0.06)
    assert agreement.loc["lip", "missed_share"] == pytest.approx(0.6)
    assert agreement.loc["flywheel", "missed_m2ps"] == pytest.approx(0.07)  # [-0.1, 0.7] inside [-0.5, 1.0]
    assert agreement.loc["lip", "mean_minus_bsb_forward_mps"] == pytest.approx(-0.4)  # the balanced point only
    assert agreement.loc["lip", "mean_minus_bsb_backward_mps"] == pytest.approx(0.5)


def test_the_support_edges_are_the_nlps():
    geometry = type("G", (), {"heel_a": 0.099, "toe_b": 0.235, "metatarsal_x": -0.245})()
    assert measures.support_edges(geometry, "single") == (-0.099, 0.235)
    assert measures.support_edges(geometry, "double") == (-0.245, 0.235)


def test_the_flywheels_parameters_from_the_model(planar_chain):
    """The upper body's inertia about the stance hip is its point mass times the squared distance of
    its centre of mass (link 4's length plus its local COM: the same in every pose); the torque is
    the smaller bound at the pose's hip angle, the room the nearer joint bound's distance."""
    p = planar_chain.params
    reach = np.array([[0.0, 0.3, -1.8, -1.5, 0.2, 0.0], [0.1, 0.5, -1.7, -1.6, 0.4, 0.1]])
    limits = pd.DataFrame({"theta_rad": [-3.0, 0.0], "torque_lower_Nm": [-50.0, -150.0], "torque_upper_Nm": [100.0, 100.0]})
    table = measures.flywheel_parameters(planar_chain, reach, limits)
    r = np.array([p.lengths[3] + p.coms[3, 0], p.coms[3, 1]])
    np.testing.assert_allclose(table["upper_body_inertia_kgm2"], p.masses[3] * r @ r, rtol=1e-12)
    expected = [min(abs(-50 - 100 * (q + 3) / 3), 100.0) for q in reach[:, 2]]  # the lower bound interpolated
    np.testing.assert_allclose(table["hip_torque_Nm"], expected)
    np.testing.assert_allclose(table["hip_room_rad"], np.minimum(p.upper[2] - reach[:, 2], reach[:, 2] - p.lower[2]))


def test_a_mode_without_points_gives_typed_empty_tables(planar_chain):
    """A BSB window beside a mode's workspace leaves its tables empty; so are its measures."""
    empty = pd.DataFrame(columns=["mode", "com_x_m", "com_y_m", "direction", "status", "v_extreme_mps"])
    geometry = type("G", (), {"heel_a": 0.1, "toe_b": 0.2, "metatarsal_x": -0.3})()
    table = measures.comparison(empty, pd.DataFrame(), planar_chain, geometry, pd.DataFrame(), "double")
    assert len(table) == 0 and table["com_x_m"].dtype == float
    assert len(measures.agreement(table, 0.02)) == 0 and len(measures.area_sensitivities(empty, 0.02)) == 0
