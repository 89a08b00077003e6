"""Paper 002's actuator generations: output torque, power and reflected inertia from their specs.

Output torque is motor torque x transmission ratio x efficiency (paper 002 eq. 1 at peak current),
over the efficiency range the paper states. Reflected inertia scales with the square of the ratio
(J_reflected = J_rotor xi^2); the paper gives no rotor inertias, so it is reported relative to
Generation One with the same rotor inertia assumed for every generation.
"""
from __future__ import annotations

import math

import pandas as pd

REFERENCE_GENERATION = 1  # reflected inertia is relative to this generation's
RPM_TO_RADPS = 2 * math.pi / 60


def _usable_peak(theoretical_max: float, structural_limit: float) -> float:
    """The peak a design can deliver: its theoretical peak, capped by a stated structural limit."""
    if math.isnan(structural_limit):
        return theoretical_max
    if math.isnan(theoretical_max):
        return structural_limit
    return min(theoretical_max, structural_limit)


def designs(generations: pd.DataFrame) -> pd.DataFrame:
    """One row per generation: the stated specs and what follows from them (NaN where a spec is missing)."""
    g = generations.sort_values("generation").set_index("generation")
    if REFERENCE_GENERATION not in g.index:
        raise ValueError(f"actuator generations: reference generation {REFERENCE_GENERATION} missing")
    ratio_ref = g.loc[REFERENCE_GENERATION, "transmission_ratio"]
    out = pd.DataFrame(index=g.index)
    out["device"] = g["device"]
    out["transmission_ratio"] = g["transmission_ratio"]
    out["efficiency_min"] = g["efficiency_min"]
    out["efficiency_max"] = g["efficiency_max"]
    out["motor_peak_torque_Nm"] = g["motor_peak_torque_Nm"]
    out["peak_output_torque_min_Nm"] = g["motor_peak_torque_Nm"] * g["transmission_ratio"] * g["efficiency_min"]
    out["peak_output_torque_max_Nm"] = g["motor_peak_torque_Nm"] * g["transmission_ratio"] * g["efficiency_max"]
    out["peak_torque_limit_Nm"] = g["peak_torque_limit_Nm"]
    out["usable_peak_torque_Nm"] = [_usable_peak(t, s) for t, s in
                                    zip(out["peak_output_torque_max_Nm"], g["peak_torque_limit_Nm"])]
    out["continuous_torque_Nm"] = g["continuous_torque_Nm"]
    out["motor_peak_power_W"] = g["motor_peak_power_W"]
    out["peak_output_power_min_W"] = g["motor_peak_power_W"] * g["efficiency_min"]
    out["peak_output_power_max_W"] = g["motor_peak_power_W"] * g["efficiency_max"]
    out["peak_output_speed_radps"] = g["peak_output_speed_rpm"] * RPM_TO_RADPS
    out["continuous_power_at_peak_speed_W"] = g["continuous_torque_Nm"] * out["peak_output_speed_radps"]
    out["reflected_inertia_vs_gen1"] = (g["transmission_ratio"] / ratio_ref) ** 2
    return out.reset_index()


def exoskeleton_mass(components: pd.DataFrame) -> pd.DataFrame:
    """Table 1's components with their total as a last row."""
    total = pd.DataFrame([{"component": "total", "mass_kg": components["mass_kg"].sum()}])
    return pd.concat([components[["component", "mass_kg"]], total], ignore_index=True)
