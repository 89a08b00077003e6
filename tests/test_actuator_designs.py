"""Paper 002's actuator generations: hand-computed values from the stated specs."""
import pandas as pd
import pytest
from conftest import REPO
from exobalance.core.tables import load_table
from exobalance.shaping import actuator_designs

TABLES = REPO / "config" / "tables" / "energy_shaping"


@pytest.fixture(scope="module")
def designs():
    table = load_table(TABLES / "actuator_generations.csv", "es_actuator_generations")
    return actuator_designs.designs(table).set_index("generation")


def test_peak_output_torque_is_motor_torque_times_ratio_times_efficiency(designs):
    assert designs.loc[0, "peak_output_torque_max_Nm"] == pytest.approx(1.29 * 43.71 * 0.90)  # 50.75 Nm
    assert designs.loc[1, "peak_output_torque_min_Nm"] == pytest.approx(7.2 * 24 * 0.835)  # 144.3 Nm
    assert designs.loc[1, "peak_output_torque_max_Nm"] == pytest.approx(7.2 * 24 * 0.88)  # 152.1 Nm
    assert pd.isna(designs.loc[2, "peak_output_torque_max_Nm"])  # Generation Two's motor is not given


def test_usable_peak_is_capped_by_the_structural_limit(designs):
    assert designs.loc[1, "usable_peak_torque_Nm"] == 60.0
    assert designs.loc[0, "usable_peak_torque_Nm"] == designs.loc[0, "peak_output_torque_max_Nm"]  # no limit stated


def test_reflected_inertia_scales_with_the_ratio_squared(designs):
    assert designs.loc[1, "reflected_inertia_vs_gen1"] == 1.0
    assert designs.loc[2, "reflected_inertia_vs_gen1"] == pytest.approx(49 / 576)  # "about 1/10"
    assert designs.loc[0, "reflected_inertia_vs_gen1"] == pytest.approx((43.71 / 24) ** 2)


def test_power_and_speed(designs):
    assert designs.loc[1, "peak_output_power_max_W"] == pytest.approx(200 * 0.88)
    assert designs.loc[1, "peak_output_speed_radps"] == pytest.approx(80 * 2 * 3.141592653589793 / 60)


def test_missing_reference_generation_is_an_error(designs):
    table = load_table(TABLES / "actuator_generations.csv", "es_actuator_generations")
    with pytest.raises(ValueError, match="reference generation 1 missing"):
        actuator_designs.designs(table[table.generation != 1])


def test_exoskeleton_total_mass():
    table = load_table(TABLES / "table1_exoskeleton_mass.csv", "es_exoskeleton_mass")
    mass = actuator_designs.exoskeleton_mass(table).set_index("component")["mass_kg"]
    assert mass["total"] == pytest.approx(2.106 + 1.843 + 0.356 + 0.632 + 0.471)  # 5.408; paper prints 5.41
