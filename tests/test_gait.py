"""The reference gait: contact kinematics of each phase (checked with Pinocchio), waypoints,
periodicity, rates, and the measured-trajectory switch."""
import numpy as np
import pandas as pd
import pinocchio as pin
import pytest
from conftest import CONFIG, REPO
from exobalance.core import tables
from exobalance.mina import gait
from exobalance.mina import pinocchio_model as pm
from exobalance.mina import workspace as ws
from scipy.interpolate import CubicSpline

PAPER_SPEED_MPS = 0.29
PAPER_MEAN_COM_HEIGHT_M = 1.00


@pytest.fixture(scope="module")
def setup(paper_tables, planar_chain, foot):
    geometry = ws.ContactGeometry.from_table(foot, CONFIG["workspace"]["max_heel_up_deg"])
    joints = gait.JointMap(paper_tables["dh_joint_map"])
    g = CONFIG["gait"]
    spec = gait.GaitSpec.from_tables(foot, paper_tables["gait_waypoints"], g["toe_off_plantarflexion_deg"],
                                     g["trunk_lean_deg"], 200)
    trajectories = gait.generate(planar_chain, joints, spec, geometry)
    com = gait.com_trajectory(planar_chain, trajectories, geometry)
    return geometry, joints, spec, trajectories, com


def _frames(pin_model, q):
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, pm.full_configuration(q))
    return {f.name: data.oMf[i].translation[:2] for i, f in enumerate(pin_model.frames)}


def test_speed_and_mean_com_height(setup, foot):
    geometry, _, spec, trajectories, com = setup
    duration = spec.swing_duration + spec.transfer_duration
    assert geometry.step_length / duration == pytest.approx(PAPER_SPEED_MPS, abs=0.005)
    assert trajectories.t_s.iloc[-1] == pytest.approx(duration)
    mean_height = np.trapezoid(com.com_y_m, com.t_s) / duration
    assert mean_height == pytest.approx(PAPER_MEAN_COM_HEIGHT_M, abs=0.02)  # ours: 0.991 m (README)
    assert com.com_x_m.iloc[-1] - com.com_x_m.iloc[0] == pytest.approx(geometry.step_length, abs=0.01)


def test_transfer_keeps_the_trailing_foot_pinned(setup, pin_model, params):
    geometry, _, _, trajectories, _ = setup
    q, _ = gait.dh_columns(trajectories[trajectories.phase == "transfer"])
    assert np.all(q >= params.lower[:, None] - 1e-9) and np.all(q <= params.upper[:, None] + 1e-9)
    for qk in q.T[::5]:
        f = _frames(pin_model, qk)
        metatarsal = f["left_sole"] + (geometry.toe_b - geometry.patch_c) / geometry.toe_b * (f["left_toe"] - f["left_sole"])
        np.testing.assert_allclose(metatarsal, [geometry.metatarsal_x, 0.0], atol=1e-9)
        assert f["left_heel"][1] >= -1e-9  # heel up, never into the ground


def test_swing_passes_its_waypoints_and_lands_flat(setup, pin_model, params):
    geometry, _, spec, trajectories, com = setup
    swing = trajectories[trajectories.phase == "swing"]
    q, _ = gait.dh_columns(swing)
    assert np.all(q >= params.lower[:, None] - 1e-9) and np.all(q <= params.upper[:, None] + 1e-9)
    targets = {"back_mid": (-spec.back_fraction * geometry.step_length, spec.swing_height),
               "front_mid": (spec.front_fraction * geometry.step_length, spec.swing_height),
               "foothold": (geometry.step_length, 0.0)}
    for r in spec.waypoints.itertuples():
        if r.waypoint in targets:
            k = np.argmin(np.abs(swing.t_s.to_numpy() - spec.transfer_duration - r.time_fraction * spec.swing_duration))
            np.testing.assert_allclose(_frames(pin_model, q[:, k])["left_sole"], targets[r.waypoint], atol=1e-9)
    end = _frames(pin_model, q[:, -1])
    assert end["left_heel"][1] == pytest.approx(0, abs=1e-9) and end["left_toe"][1] == pytest.approx(0, abs=1e-9)
    inner = com[com.phase == "swing"].iloc[5:-5]
    assert (inner.left_sole_y_m > 0).all()  # the swing foot is off the ground, as the contact sequence says


def test_contact_sequence_matches_the_phases(paper_tables):
    seq = paper_tables["contact_sequence"]
    feet_on = (seq[["left_foot", "right_foot"]] != "off").sum(axis=1)
    assert (feet_on[seq.phase == "transfer"] == 2).all() and (feet_on[seq.phase == "swing"] == 1).all()


def test_step_is_periodic(setup):
    """The transfer starts in the mirror image of the pose the swing ends in (legs swapped)."""
    _, joints, _, trajectories, _ = setup
    q, _ = gait.dh_columns(trajectories)
    np.testing.assert_allclose(q[:, 0], joints.mirror(q[:, -1:])[:, 0], atol=0.02)  # the 1 mm pelvis link


def test_rates_are_the_derivatives_of_the_angles(setup, planar_chain):
    _, _, _, trajectories, com = setup
    for phase in gait.PHASES:
        part = trajectories[trajectories.phase == phase]
        t = part.t_s.to_numpy()
        q, qd = gait.dh_columns(part)
        np.testing.assert_allclose(CubicSpline(t, q, axis=1)(t, 1)[:, 2:-2], qd[:, 2:-2], atol=5e-4)
        c = com[com.phase == phase]
        np.testing.assert_allclose(CubicSpline(t, c.com_x_m)(t, 1)[2:-2], c.com_vx_mps.iloc[2:-2], atol=1e-4)


def test_the_step_walks_through_its_phase_boundaries(setup, planar_chain):
    """The COM keeps moving: through the swing at no less than half the walking speed, forward at
    every phase boundary, where the joint rates are continuous (the end of transfer is the start of
    the swing) and periodic (the step starts in the mirror image of the rates it ends with); the
    stance hip extends through single support; the trailing foot's pitch rests at both ends of the
    transfer (the point-to-point toe-off). The checks table says the same."""
    geometry, joints, spec, trajectories, com = setup
    checks = _checks(planar_chain, setup)
    speed = geometry.step_length / (spec.transfer_duration + spec.swing_duration)
    swing = com[com.phase == "swing"]
    assert swing.com_vx_mps.min() > 0.5 * speed and checks["swing_com_vx_min"] == swing.com_vx_mps.iloc[1:-1].min()
    hip = trajectories.loc[trajectories.phase == "swing", "right_hip_rad"].to_numpy()
    assert np.all(np.diff(hip) >= 0) and checks["stance_hip_extends_monotonically"] == 1.0
    for boundary in ("transfer_start", "toe_off", "foothold"):
        assert checks[f"com_vx_at_{boundary}"] > 0.5 * speed
    transfer, swing_rows = (trajectories[trajectories.phase == p] for p in gait.PHASES)
    _, qd_transfer = gait.dh_columns(transfer)
    _, qd_swing = gait.dh_columns(swing_rows)
    np.testing.assert_allclose(qd_transfer[:, -1], qd_swing[:, 0], atol=1e-5)  # one-sided differences there
    mirrored = joints.mirror_rates(qd_swing[:, -1:])[:, 0]
    np.testing.assert_allclose(qd_transfer[:3, 0], mirrored[:3], atol=1e-5)  # the leading leg, by construction
    np.testing.assert_allclose(qd_transfer[3:, 0], mirrored[3:], atol=0.02)  # the closed loop (the 1 mm pelvis link)
    assert np.abs(qd_transfer[:, 0]).max() > 0.1  # not at rest
    pitch_rate = np.gradient(com.loc[com.phase == "transfer", "left_heel_up_rad"].to_numpy(), transfer.t_s.to_numpy())
    assert abs(pitch_rate[0]) < 0.02 and abs(pitch_rate[-1]) < 0.02 and pitch_rate.max() > 1.0


def test_the_swing_foot_lands_at_rest(setup, planar_chain):
    """At the foothold the swing foot's sole point and pitch do not move (finite differences of the
    chain's frames along the landing's rates), though the stance leg does."""
    _, _, _, trajectories, _ = setup
    q, qd = gait.dh_columns(trajectories.iloc[-1:])
    h = 1e-6

    def foot(qk):
        return np.r_[np.asarray(planar_chain.point(qk, np.zeros(2))).ravel(),
                     np.asarray(planar_chain.frames(qk)[1]).ravel()[6]]

    velocity = (foot(q[:, 0] + h * qd[:, 0]) - foot(q[:, 0] - h * qd[:, 0])) / (2 * h)
    assert np.abs(velocity).max() < 1e-6 and np.abs(qd[:3, 0]).max() > 0.1


def test_the_landing_rates_are_the_stance_legs_mean_rates(setup):
    geometry, joints, spec, trajectories, _ = setup
    q, qd = gait.dh_columns(trajectories)
    np.testing.assert_allclose(qd[:3, -1], (q[:3, -1] - q[:3, 0]) / (spec.transfer_duration + spec.swing_duration),
                               atol=1e-9)


def test_the_earlier_waypoints_at_rest_stop_the_com_and_the_checks_say_so(paper_tables, planar_chain, foot, setup):
    """The waypoints up to version 0.1.0 with every joint at rest at the phase boundaries: the COM
    all but stops in mid-swing and the stance hip flexes back in single support; the checks report
    both, and the COM at rest at every phase boundary."""
    geometry, joints, _, _, _ = setup
    waypoints = tables.load_table(REPO / "config/tables/mina_v2/gait_waypoints_at_rest.csv", "gait_waypoints")
    g = CONFIG["gait"]
    spec = gait.GaitSpec.from_tables(foot, waypoints, g["toe_off_plantarflexion_deg"], g["trunk_lean_deg"], 100,
                                     rest_at_phase_boundaries=True)
    trajectories = gait.generate(planar_chain, joints, spec, geometry)
    com = gait.com_trajectory(planar_chain, trajectories, geometry)
    checks = _checks(planar_chain, (geometry, joints, spec, trajectories, com))
    assert checks["swing_com_vx_min"] < 0.01 and checks["stance_hip_extends_monotonically"] == 0.0
    assert checks["stance_hip_flexion_reversal_max"] > np.deg2rad(2.0)
    for boundary in ("transfer_start", "toe_off", "foothold"):
        assert abs(checks[f"com_vx_at_{boundary}"]) < 1e-6 and abs(checks[f"com_vy_at_{boundary}"]) < 1e-6


def _checks(planar_chain, setup) -> pd.Series:
    """The gait's checks table as a series by quantity."""
    geometry, _, spec, trajectories, com = setup
    contacts = {mode: ws.ContactKinematics(planar_chain, geometry, mode) for mode in ws.MODES}
    duration = spec.transfer_duration + spec.swing_duration
    return gait.checks(planar_chain, trajectories, com, contacts, geometry, duration).set_index("quantity")["value"]


def test_min_jerk_between_two_points_is_the_quintic():
    """x(t) = x0 + (x1 - x0)(10 s^3 - 15 s^4 + 6 s^5), s = t / T (Flash and Hogan)."""
    spline = gait.min_jerk([0.0, 2.0], np.array([[1.0], [3.0]]))
    s = np.linspace(0, 1, 11)
    np.testing.assert_allclose(spline(2 * s)[:, 0], 1 + 2 * (10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5), atol=1e-12)


def test_min_jerk_with_a_free_end_acceleration_has_no_jerk_there():
    """Least jerk with the end acceleration left free: the natural condition, zero jerk at that end;
    the given velocities and the waypoints still hold."""
    spline = gait.min_jerk([0.0, 0.5, 1.0], np.array([[0.0], [0.4], [1.0]]), (None, None), ([0.3], gait.FREE))
    assert spline(1.0, 3)[0] == pytest.approx(0.0, abs=1e-9) and spline(1.0, 1)[0] == pytest.approx(0.3)
    assert spline(0.5)[0] == pytest.approx(0.4) and abs(spline(1.0, 2)[0]) > 0.1
    at_rest = gait.min_jerk([0.0, 0.5, 1.0], np.array([[0.0], [0.4], [1.0]]))
    assert at_rest(1.0, 2)[0] == pytest.approx(0.0, abs=1e-9)


def test_measured_trajectories_feed_the_same_tables(setup):
    """The example measured-gait file (the generated gait at 20 Hz) is read back to its angles."""
    _, joints, _, trajectories, _ = setup
    measured = tables.load_table(REPO / CONFIG["tables"]["measured_gait"], "measured_gait")
    read = gait.from_measured(measured, joints)
    assert list(read.columns) == list(trajectories.columns)
    for phase in gait.PHASES:
        ours, theirs = trajectories[trajectories.phase == phase], read[read.phase == phase]
        for col in [c for c in ours.columns if c.endswith("_rad")]:
            np.testing.assert_allclose(np.interp(theirs.t_s, ours.t_s, ours[col]), theirs[col], atol=1e-5)
        rate = np.interp(theirs.t_s, ours.t_s, ours.theta_5_radps)
        assert np.abs(rate - theirs.theta_5_radps)[1:-1].max() < 0.3  # a cubic spline of 20 Hz samples, inside


def test_unreachable_waypoint_is_a_clear_error(paper_tables, planar_chain, foot, setup):
    geometry, joints, _, _, _ = setup
    waypoints = paper_tables["gait_waypoints"].copy()
    waypoints.loc[waypoints.waypoint == "foothold", "stance_ankle_deg"] = 10.0  # leaning back: 0.4 m out of reach
    spec = gait.GaitSpec.from_tables(foot, waypoints, 20, 10, 50)
    with pytest.raises(ValueError, match="unreachable within the joint limits"):
        gait.generate(planar_chain, joints, spec, geometry)


def test_measured_table_with_too_few_samples_is_rejected(setup):
    _, joints, _, _, _ = setup
    measured = tables.load_table(REPO / CONFIG["tables"]["measured_gait"], "measured_gait")
    with pytest.raises(ValueError, match="phase 'swing' needs at least 4 samples"):
        gait.from_measured(pd.concat([measured[measured.phase == "transfer"], measured[measured.phase == "swing"][:2]]),
                           joints)


def _swing_foot_heights(pin_model, geometry, q, bend):
    """Heel, metatarsal point and front edge heights of the swing foot (Pinocchio frames), the toe
    patch turned up by `bend` about the metatarsal point."""
    f = _frames(pin_model, q)
    metatarsal = f["left_sole"] + (geometry.toe_b - geometry.patch_c) / geometry.toe_b * (f["left_toe"] - f["left_sole"])
    c, s = np.cos(bend), np.sin(bend)
    toe = metatarsal + np.array([[c, -s], [s, c]]) @ (f["left_toe"] - metatarsal)
    return np.array([f["left_heel"][1], metatarsal[1], toe[1]])


def test_swing_foot_stays_above_the_ground(setup, pin_model):
    """Every point of the swing foot, heel to front edge, is on or above the ground through the
    swing (to the check's 1 mm), with its toe patch as the gait states it: resting on the ground,
    bent, from toe-off until the plate is straight, then straight."""
    geometry, _, spec, trajectories, com = setup
    swing = (trajectories.phase == "swing").to_numpy()
    q, _ = gait.dh_columns(trajectories[swing])
    bend = com.left_toe_bend_rad.to_numpy()[swing]
    heights = np.array([_swing_foot_heights(pin_model, geometry, qk, b) for qk, b in zip(q.T, bend)])
    assert heights.min() >= -1e-3
    resting = bend > 0
    assert resting[0] and not resting[-1] and np.all(np.diff(resting.astype(int)) <= 0)  # rests, then leaves
    np.testing.assert_allclose(heights[resting, 2], 0.0, atol=1e-9)  # the front edge rests on the ground
    assert bend[0] == pytest.approx(com.left_heel_up_rad.to_numpy()[swing][0], abs=1e-9)  # flat at toe-off
    straight = _swing_foot_heights(pin_model, geometry, q[:, ~resting][:, 0], 0.0)
    assert 0.0 <= straight[2] < 5e-3  # it leaves the ground straight (within one 5 ms sample)


def test_gait_check_rejects_a_swing_toe_below_the_ground(paper_tables, planar_chain, foot, setup, pin_model):
    """With the front midpoint posed as the earlier waypoints had it (stance knee 12 deg, swing foot
    pitch 20 deg), the swing foot comes down toe first: its straight plate's front edge goes 7 mm
    below the ground (Pinocchio), and the gait's contact check reports it."""
    geometry, joints, _, _, _ = setup
    waypoints = paper_tables["gait_waypoints"].copy()
    waypoints.loc[waypoints.waypoint == "front_mid", ["stance_knee_deg", "swing_foot_pitch_deg"]] = [12.0, 20.0]
    spec = gait.GaitSpec.from_tables(foot, waypoints, CONFIG["gait"]["toe_off_plantarflexion_deg"],
                                     CONFIG["gait"]["trunk_lean_deg"], 100)
    trajectories = gait.generate(planar_chain, joints, spec, geometry)
    com = gait.com_trajectory(planar_chain, trajectories, geometry)
    swing = (trajectories.phase == "swing").to_numpy()
    q, _ = gait.dh_columns(trajectories[swing])
    bend = com.left_toe_bend_rad.to_numpy()[swing]
    lowest = min(_swing_foot_heights(pin_model, geometry, qk, b).min() for qk, b in zip(q.T, bend))
    assert lowest < -5e-3
    contacts = {mode: ws.ContactKinematics(planar_chain, geometry, mode) for mode in ws.MODES}
    checks = gait.checks(planar_chain, trajectories, com, contacts, geometry, 1.4).set_index("quantity")["value"]
    assert checks["swing_contact_violation_max"] == pytest.approx(-lowest, abs=1e-6)
