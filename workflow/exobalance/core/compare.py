"""Paper versus ours: every paper number the pipeline reproduces, with the difference.

Each row carries the tolerance implied by the precision the paper prints the value with (half a
unit of its last digit) and whether ours agrees within it; `note` says why where they differ.
"""
from __future__ import annotations

import pandas as pd

# The robot and human COMs are printed to 0.01 cm as well: their rounding (<= 0.005 cm in a
# mass-weighted mean) adds to the output's own (0.005 cm), so agreement means within 0.01 cm.
COM_ROUNDING_NOTE = ("beyond the output's print precision (0.005 cm) but within the rounding of the "
                     "printed robot and human inputs (0.01 cm in all)")
COLUMNS = ["group", "quantity", "unit", "paper", "ours", "difference", "tolerance", "agrees", "note"]


def comparison_row(group, quantity, unit, paper, ours, tolerance, note=""):
    diff = float(ours) - float(paper)
    return {"group": group, "quantity": quantity, "unit": unit, "paper": float(paper), "ours": float(ours),
            "difference": diff, "tolerance": tolerance, "agrees": bool(abs(diff) <= tolerance + 1e-12),
            "note": note}


def model_rows(equivalent: pd.DataFrame, summary: pd.DataFrame, ref_equivalent: pd.DataFrame,
               numbers: pd.DataFrame) -> list[dict]:
    ref = numbers.set_index("quantity")["value"]
    ours = summary.set_index("quantity")["value"]
    rows = [comparison_row("model", "total mass", "kg", ref["total_mass"], ours["total_mass"], 0.05),
            comparison_row("model", "weight (= final vertical ground reaction at rest)", "N", ref["weight"],
                           ours["weight"], 0.05)]
    eq = equivalent.set_index("link")
    for r in ref_equivalent.sort_values("link").itertuples():
        name = f"link {r.link} ({eq.loc[r.link, 'body_part']})"
        rows.append(comparison_row("Table 2", f"{name} mass m_i", "kg", r.mass_kg, eq.loc[r.link, "mass_kg"], 0.0005))
        for axis in ("x", "y"):
            paper, ours = getattr(r, f"com_{axis}_cm"), 100 * eq.loc[r.link, f"com_{axis}_m"]
            note = COM_ROUNDING_NOTE if abs(ours - paper) > 0.005 else ""
            rows.append(comparison_row("Table 2", f"{name} COM {axis}_i", "cm", paper, ours, 0.01, note))
    return rows


def bounds_rows(bounds: pd.DataFrame, ref_combined: pd.DataFrame, ref_dh: pd.DataFrame) -> list[dict]:
    rows = []
    combined = bounds.drop_duplicates("anatomical_joint").set_index("anatomical_joint")
    for r in ref_combined.itertuples():
        rows.append(comparison_row("Table 3", f"combined {r.joint} min", "deg", r.min_deg,
                                   combined.loc[r.joint, "anatomical_min_deg"], 0.0))
        rows.append(comparison_row("Table 3", f"combined {r.joint} max", "deg", r.max_deg,
                                   combined.loc[r.joint, "anatomical_max_deg"], 0.0))
    b = bounds.set_index("dh_joint")
    for r in ref_dh.sort_values("dh_joint").itertuples():
        rows.append(comparison_row("Table 3", f"theta_{r.dh_joint} lower", "deg", r.lower_deg,
                                   b.loc[r.dh_joint, "lower_deg"], 0.0))
        rows.append(comparison_row("Table 3", f"theta_{r.dh_joint} upper", "deg", r.upper_deg,
                                   b.loc[r.dh_joint, "upper_deg"], 0.0))
    return rows


def actuator_rows(fit: pd.DataFrame, numbers: pd.DataFrame) -> list[dict]:
    ref = numbers.set_index("quantity")
    f = fit.iloc[0]
    coeffs = [f[f"c{k}"] for k in range(4)]
    note = "fit to the shipped table sampled from the published polynomial (Figure 2 data unpublished)"
    rows = [comparison_row("actuator", f"gear ratio c{k}", ref.loc[f"gear_ratio_c{k}", "unit"],
                           ref.loc[f"gear_ratio_c{k}", "value"], coeffs[k], 0.005, note) for k in range(4)]
    value = ref["value"]
    rows += [
        comparison_row("actuator", "no-load speed omega_max", "rad/s", value["no_load_speed"], f["no_load_speed_radps"],
                       0.005, "3,340 rpm x 2 pi / 60"),
        comparison_row("actuator", "gear ratio minimum over the data range", "1", value["gear_ratio_min"],
                       f["ratio_min"], 0.5, f"at theta_A = {f['ratio_min_at_rad']:.3f} rad"),
        comparison_row("actuator", "gear ratio maximum over the data range", "1", value["gear_ratio_max"],
                       f["ratio_max"], 0.5, f"at theta_A = {f['ratio_max_at_rad']:.3f} rad"),
        comparison_row("actuator", f"gear ratio at mid-stroke ({f['mid_stroke_rad']:g} rad)", "1",
                       value["gear_ratio_mid_stroke"], f["ratio_mid_stroke"], 0.5, "the paper: ~46"),
    ]
    return rows


KEY_QUANTITIES = [  # the README's table: a few rows of each stage whose numbers the paper prints
    "total mass", "weight (= final vertical ground reaction at rest)", "gear ratio at mid-stroke (-1.25 rad)",
    "single contact workspace X min at Y = 1 m", "single contact workspace X max at Y = 1 m",
    "double contact workspace X min at Y = 1 m", "double contact workspace X max at Y = 1 m", "walking speed",
    "mean COM height over the step", "Generation One theoretical peak output torque (upper efficiency)",
    "Table 1 exoskeleton total mass"]


def key_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The KEY_QUANTITIES rows, in that order."""
    return df.set_index("quantity").loc[KEY_QUANTITIES].reset_index()


def to_markdown(df: pd.DataFrame) -> str:
    lines = ["| quantity | unit | paper | ours | difference | agrees | note |", "|---|---|---|---|---|---|---|"]
    for r in df.itertuples():
        difference = round(r.difference, 4) + 0.0  # + 0.0: no "-0.0000" (stable across machines)
        lines.append(f"| {r.quantity} | {r.unit} | {r.paper:g} | {r.ours:.6g} | {difference:+.4f} | "
                     f"{'yes' if r.agrees else '**no**'} | {r.note} |")
    return "\n".join(lines) + "\n"


def _height_matching(opt: pd.DataFrame, column: str, value: float) -> float:
    """The COM height at which our optimized X extreme equals `value` (linear between rows), or NaN."""
    rows = opt.sort_values("y_m")
    x, y = rows[column].to_numpy(), rows["y_m"].to_numpy()
    for k in range(len(x) - 1):
        if (x[k] - value) * (x[k + 1] - value) <= 0 and x[k] != x[k + 1]:
            return float(y[k] + (value - x[k]) * (y[k + 1] - y[k]) / (x[k + 1] - x[k]))
    return float("nan")


def workspace_rows(xranges: dict, numbers: pd.DataFrame) -> list[dict]:
    """The workspace X ranges at the paper's row height, with the height at which ours would match
    (between the rows optimized around it: workspace.sensitivity_offsets_m)."""
    ref = numbers.set_index("quantity")["value"]
    y_row = ref["workspace_row_height"]
    rows = []
    for mode, xrange in xranges.items():
        opt = xrange[(xrange["method"] == "optimized") & (xrange["status"] == "optimal")]
        at_row = opt[(opt["y_m"] - y_row).abs() < 1e-9].iloc[0]
        for side, column in (("min", "x_min_m"), ("max", "x_max_m")):
            paper = ref[f"{mode}_workspace_x_{side}"]
            decimals = len(f"{paper:g}".split(".")[-1])
            sensitivity = opt[~opt["grid_row"] | ((opt["y_m"] - y_row).abs() < 1e-9)]
            match = _height_matching(sensitivity, column, paper)
            note = f"ours equals the paper's at Y = {match:.3f} m" if match == match else ""
            rows.append(comparison_row("workspace", f"{mode} contact workspace X {side} at Y = {y_row:g} m", "m", paper,
                                       at_row[column], 0.5 * 10 ** -decimals, note))
    return rows


def gait_rows(checks: pd.DataFrame, numbers: pd.DataFrame) -> list[dict]:
    ref = numbers.set_index("quantity")["value"]
    ours = checks.set_index("quantity")["value"]
    return [comparison_row("gait", "walking speed", "m/s", ref["walking_speed"], ours["walking_speed"], 0.005,
                           "generated gait: l_s / (transfer + swing)"),
            comparison_row("gait", "mean COM height over the step", "m", ref["mean_com_height"],
                           ours["mean_com_height"], 0.005, "generated gait: stance posture and trunk lean are assumptions (gait_waypoints.csv)")]


def actuator_design_rows(designs: pd.DataFrame, mass: pd.DataFrame, claims: pd.DataFrame) -> list[dict]:
    """Paper 002's stated actuator numbers against what its specs give (Generations 0-2, Table 1)."""
    ref = claims.set_index("quantity")["value"]
    d = designs.set_index("generation")
    gen0, gen1, gen2 = d.loc[0], d.loc[1], d.loc[2]
    total = mass.set_index("component").loc["total", "mass_kg"]
    spec = (f"{gen0['motor_peak_torque_Nm']:g} Nm x {gen0['transmission_ratio']:g} x "
            f"{gen0['efficiency_max']:g}; the paper rounds the estimate to 50")
    over = (f"'over 150 Nm': {gen1['peak_output_torque_min_Nm']:.1f} Nm at {gen1['efficiency_min']:.1%} "
            f"efficiency, {gen1['peak_output_torque_max_Nm']:.1f} Nm at {gen1['efficiency_max']:.1%}")
    return [
        comparison_row("paper 002 actuators", "Generation Zero peak output torque", "Nm", ref["gen0_peak_torque"],
                       gen0["peak_output_torque_max_Nm"], 0.5, spec),
        comparison_row("paper 002 actuators", "Generation One theoretical peak output torque (upper efficiency)", "Nm",
                       ref["gen1_theoretical_peak_torque_min"], gen1["peak_output_torque_max_Nm"], 5.0, over),
        comparison_row("paper 002 actuators", "Generation One usable peak torque", "Nm", ref["gen1_peak_torque"],
                       gen1["usable_peak_torque_Nm"], 0.5,
                       "the stated structural / driver limit, below the theoretical peak"),
        comparison_row("paper 002 actuators", "Generation One continuous torque", "Nm", ref["gen1_continuous_torque"],
                       gen1["continuous_torque_Nm"], 0.5,
                       "stated (input); thermal limit, not derivable from the specs"),
        comparison_row("paper 002 actuators", "Generation Two reflected inertia / Generation One", "1",
                       ref["gen2_reflected_inertia_ratio"], gen2["reflected_inertia_vs_gen1"], 0.05,
                       f"({gen2['transmission_ratio']:g} / {gen1['transmission_ratio']:g})^2, "
                       "same rotor inertia assumed"),
        comparison_row("paper 002 actuators", "Table 1 exoskeleton total mass", "kg", ref["exoskeleton_total_mass"],
                       total, 0.005, "sum of the five components"),
    ]
