"""Eq. 47 on the unilateral knee-ankle exoskeleton: gravity torques of the stance and swing leg
models against hand-derived lever arms, and the commands' scaling with body-weight support."""
import numpy as np
import pandas as pd
import pytest
from conftest import REPO
from exobalance.core.tables import load_table
from exobalance.shaping import pe_shaping

G = 9.81


@pytest.fixture(scope="module")
def model():
    table = load_table(REPO / "config/tables/energy_shaping/table5_pe_shaping_model.csv", "es_pe_shaping_model")
    return pe_shaping.LegModel.from_table(table, heel_length=0.07, gravity=G)


def test_masses_combine_human_and_exoskeleton(model):
    assert model.thigh_mass == pytest.approx(11.228 + 2.106)
    assert model.shank_mass == pytest.approx(6.582 + 1.843)
    assert model.foot_mass == pytest.approx(1.745 + 0.356)


def test_stance_gravity_torques_by_hand(model):
    """Knee: the thigh (at mid-length) and the upper body (at the hip) above it; ankle: also the shank.
    With a segment at absolute angle alpha, raising the joint below it by d moves a point at
    distance r along the segment by -r sin(alpha) d vertically."""
    q = np.array([0.1, -0.05, 0.08, 0.15, -0.3])
    shank, thigh = q[2] + q[3], q[2] + q[3] + q[4]
    n = np.asarray(model.stance_gravity()(q)).ravel()
    knee = -G * np.sin(thigh) * model.thigh_length * (0.5 * model.thigh_mass + model.upper_body_mass)
    ankle = knee - G * np.sin(shank) * model.shank_length * (
        0.5 * model.shank_mass + model.thigh_mass + model.upper_body_mass)
    assert n[4] == pytest.approx(knee) and n[3] == pytest.approx(ankle)
    upright = np.asarray(model.stance_gravity()(np.zeros(5))).ravel()
    assert np.abs(upright[3:]).max() < 1e-12  # segments vertical: no gravity torque


def test_swing_gravity_torques_by_hand(model):
    q = np.array([0.0, 0.9, np.pi + 0.3, 0.4, -0.2])
    shank, foot = q[2] + q[3], q[2] + q[3] + q[4]
    n = np.asarray(model.swing_gravity()(q)).ravel()
    ankle = -G * np.sin(foot) * 0.5 * model.heel_length * model.foot_mass
    knee = ankle - G * np.sin(shank) * model.shank_length * (0.5 * model.shank_mass + model.foot_mass)
    assert n[4] == pytest.approx(ankle) and n[3] == pytest.approx(knee)


def test_commands_scale_with_body_weight_support(model):
    t = np.linspace(0, 0.5, 11)
    orbit = pd.DataFrame({"t_s": t, "x_m": 0.0, "y_m": 0.0, "phi_rad": 0.1, "theta_a_rad": 0.1 * t,
                          "theta_k_rad": -0.2, "theta_h_rad": 0.3 - t, "theta_sk_rad": 0.4, "theta_sa_rad": -0.1})
    settings = [{"name": "positive", "stance_bws": 0.10, "swing_bws": 0.20},
                {"name": "double", "stance_bws": 0.20, "swing_bws": 0.40},
                {"name": "negative", "stance_bws": -0.05, "swing_bws": -0.10}]
    out = pe_shaping.torque_commands(orbit, model, settings)
    by = {name: frame.reset_index(drop=True) for name, frame in out.groupby("setting")}
    np.testing.assert_allclose(by["double"].knee_Nm, 2 * by["positive"].knee_Nm)
    np.testing.assert_allclose(by["negative"].ankle_Nm, -0.5 * by["positive"].ankle_Nm)
    assert set(out.phase) == {"stance", "swing"} and out.gait_cycle_pct.max() == pytest.approx(100)
