"""The equivalent model and DH bounds against the values the paper prints (Table 2, Table 3)."""
import numpy as np
import pytest
from exobalance.mina import model

PAPER_TOTAL_MASS_KG = 114.7
PAPER_WEIGHT_N = 1124.9


def test_equivalent_masses_match_table2(built, paper_tables):
    _, equivalent, _ = built
    ref = paper_tables["ref_table2_equivalent"].set_index("link")
    eq = equivalent.set_index("link")
    np.testing.assert_allclose(eq["mass_kg"], ref["mass_kg"], atol=5e-4)


def test_equivalent_coms_match_table2_within_input_rounding(built, paper_tables):
    """Inputs and outputs are printed to 0.01 cm: each rounding contributes <= 0.005 cm."""
    _, equivalent, _ = built
    ref = paper_tables["ref_table2_equivalent"].set_index("link")
    eq = equivalent.set_index("link")
    np.testing.assert_allclose(100 * eq["com_x_m"], ref["com_x_cm"], atol=0.01)
    np.testing.assert_allclose(100 * eq["com_y_m"], ref["com_y_cm"], atol=0.01)


def test_equivalent_com_is_mass_weighted_mean_by_hand():
    """Link 1 by hand: (0.760 (-5.89) + 1.209 (-6.55)) / 1.969 cm."""
    import pandas as pd
    links = pd.DataFrame([{"link": 1, "body_part": "foot", "length_m": 0.087, "robot_mass_kg": 0.760,
                           "robot_payload_mass_kg": 0.0, "human_mass_kg": 1.209, "robot_com_x_cm": -5.89,
                           "robot_com_y_cm": -3.44, "human_com_x_cm": -6.55, "human_com_y_cm": -5.08}])
    eq = model.equivalent_links(links).iloc[0]
    assert eq["mass_kg"] == pytest.approx(1.969)
    assert eq["com_x_m"] == pytest.approx((0.760 * -5.89 + 1.209 * -6.55) / 1.969 / 100)
    assert eq["com_y_m"] == pytest.approx((0.760 * -3.44 + 1.209 * -5.08) / 1.969 / 100)


def test_total_mass_and_weight(params):
    assert params.total_mass == pytest.approx(114.708, abs=1e-9)
    assert params.total_mass == pytest.approx(PAPER_TOTAL_MASS_KG, abs=0.05)
    assert params.weight == pytest.approx(PAPER_WEIGHT_N, abs=0.05)


def test_combined_ranges_match_table3(paper_tables):
    combined = model.combined_ranges(paper_tables["joint_ranges"]).set_index("joint")
    ref = paper_tables["ref_table3_combined"].set_index("joint")
    np.testing.assert_array_equal(combined.loc[ref.index, "min_deg"], ref["min_deg"])
    np.testing.assert_array_equal(combined.loc[ref.index, "max_deg"], ref["max_deg"])


def test_dh_bounds_match_table3(built, paper_tables):
    _, _, bounds = built
    ref = paper_tables["ref_table3_dh"].set_index("dh_joint")
    b = bounds.set_index("dh_joint")
    np.testing.assert_array_equal(b.loc[ref.index, "lower_deg"], ref["lower_deg"])
    np.testing.assert_array_equal(b.loc[ref.index, "upper_deg"], ref["upper_deg"])


def test_eq7_by_hand(paper_tables):
    """Eq. 7: ankle = theta_2 = -theta_7, knee = theta_3 = -theta_6, hip = theta_4 + pi/2 = -theta_5 - pi/2."""
    ankle, knee, hip = 0.3, 1.1, -0.7
    theta = model.anatomical_to_dh({"right_ankle": ankle, "right_knee": knee, "right_hip": hip,
                                    "left_ankle": ankle, "left_knee": knee, "left_hip": hip},
                                   paper_tables["dh_joint_map"])
    np.testing.assert_allclose(theta, [ankle, knee, hip - np.pi / 2, -hip - np.pi / 2, -knee, -ankle])


def test_disjoint_ranges_are_an_error(paper_tables):
    ranges = paper_tables["joint_ranges"].copy()
    ranges.loc[ranges["joint"] == "knee", ["robot_min_deg", "robot_max_deg"]] = [125.0, 130.0]
    with pytest.raises(ValueError, match="knee"):
        model.combined_ranges(ranges)
