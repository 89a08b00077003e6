"""The results page: the pipeline's comparisons with both papers and its key tables, as one
Markdown page (results/page/results.md) written from the stages' own tables. docs/results.md is the
paper run's copy."""
from __future__ import annotations

import numpy as np
import pandas as pd

OUTCOMES = ("balanced", "no_balanced_state", "solver_failure")


def markdown_table(table: pd.DataFrame) -> str:
    lines = ["| " + " | ".join(map(str, table.columns)) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines)


def bsb_outcomes(summary: pd.DataFrame) -> pd.DataFrame:
    """Per contact mode: solves per direction and outcome, and the balanced range of both levels."""
    value = summary.set_index(["mode", "quantity"])["value"]
    rows = []
    for mode in ("single", "double"):
        row = {"contact": mode}
        for direction in ("forward", "backward"):
            counts = [int(value.get((mode, f"{direction}_{o}"), 0)) for o in OUTCOMES]
            row[f"{direction}: balanced / no balanced state / solver failure"] = " / ".join(map(str, counts))
        for level, prefix in (("converged mesh", ""), ("sweep mesh", "sweep_")):
            low, high = value[(mode, f"{prefix}balanced_x_min")], value[(mode, f"{prefix}balanced_x_max")]
            row[f"balanced both ways, {level} (m)"] = "none" if np.isnan(low) else f"[{low:.2f}, {high:.2f}]"
        row["workspace at this row (m)"] = (f"[{value[(mode, 'workspace_x_min')]:.3f}, "
                                            f"{value[(mode, 'workspace_x_max')]:.3f}]")
        rows.append(row)
    return pd.DataFrame(rows)


def gait_inside(table: pd.DataFrame) -> pd.DataFrame:
    """The gait's COM states against the BSB of each phase's contact mode (Figure 12)."""
    rows = []
    for r in table.itertuples():
        exit_text = ("never" if np.isnan(r.first_exit_s) else
                     f"t = {r.first_exit_s:.2f} s ({100 * r.first_exit_phase_fraction:.0f} % of the phase), "
                     f"X = {r.first_exit_com_x_m:.3f} m, v = {r.first_exit_com_vx_mps:.2f} m/s")
        rows.append({"phase": r.phase, "BSB": r.bsb_mode, "inside": f"{100 * r.inside_fraction:.0f} %",
                     "first exit": exit_text})
    return pd.DataFrame(rows)


def convergence(table: pd.DataFrame) -> pd.DataFrame:
    """The discretization study: one row per mesh, one column per study point, v_extreme and the
    change of d * v_extreme against the reported mesh (bold): negative where the boundary is smaller."""
    points = table[["mode", "direction", "com_x_m"]].drop_duplicates()
    out = pd.DataFrame({"mesh": list(dict.fromkeys(table["mesh"]))})
    for p in points.itertuples(index=False):
        at = table[(table["mode"] == p.mode) & (table["direction"] == p.direction) & (table["com_x_m"] == p.com_x_m)]
        cells = {}
        for r in at.itertuples():
            if r.status != "balanced":
                cells[r.mesh] = r.status
            elif r.reported_mesh:
                cells[r.mesh] = f"**{r.v_extreme_mps:.3f}** (reported)"
            else:
                sign = 1.0 if r.direction == "forward" else -1.0
                cells[r.mesh] = f"{r.v_extreme_mps:.3f} ({100 * sign * r.relative_change_to_reported:+.1f} %)"
        out[f"{p.mode} X = {p.com_x_m:.2f} m {p.direction}"] = [cells.get(m, "not solved") for m in out["mesh"]]
    return out


def gait_checks(table: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({"quantity": table["quantity"], "value": [f"{v:.4g}" for v in table["value"]],
                         "unit": table["unit"], "meaning": table["meaning"]})


def enclosure(table: pd.DataFrame) -> pd.DataFrame:
    """The points where the double contact BSB lies beyond the single contact one, with the limit
    that binds most there in each mode."""
    beyond = table[table["double_beyond_single_mps"] > 1e-6]
    return pd.DataFrame({"X (m)": beyond["com_x_m"].round(3), "direction": beyond["direction"],
                         "single (m/s)": beyond["v_single_mps"].round(3), "double (m/s)": beyond["v_double_mps"].round(3),
                         "double beyond (m/s)": beyond["double_beyond_single_mps"].round(3),
                         "binds in single": beyond["binds_single"], "binds in double": beyond["binds_double"]})


def balance_agreement(table: pd.DataFrame) -> pd.DataFrame:
    """Per mode and measure: how much of the BSB the measure misses and how much it overstates."""
    return pd.DataFrame({"contact": table["mode"], "Y (m)": table["com_y_m"], "measure": table["measure"],
                         "BSB area (m^2/s)": table["bsb_area_m2ps"].round(3),
                         "forward, mean minus BSB (m/s)": table["mean_minus_bsb_forward_mps"].round(3),
                         "backward, mean minus BSB (m/s)": table["mean_minus_bsb_backward_mps"].round(3),
                         "BSB it calls unbalanced": (100 * table["missed_share"]).round(0).map("{:.0f} %".format),
                         "it calls balanced, the BSB not": (100 * table["overstated_share"]).round(0)
                         .map("{:.0f} %".format),
                         "largest overstatement (m/s)": table["largest_overstated_mps"].round(3)})


def page(texts: dict[str, str], tables: dict[str, pd.DataFrame]) -> str:
    """texts: the stages' paper-versus-ours Markdown (compare, bsb, shaping); tables: the BSB summary,
    the gait against the BSBs, the limit that binds most per mode and direction (bsb.summary.most_binding),
    the double contact BSB against the single contact one (bsb.summary.enclosure), the convergence
    study, the gait checks."""
    sections = [
        "# Results\n\nWritten by the pipeline (stage `results_page`) from its own tables; every number here "
        "is in a Parquet file under `results/`. \"agrees\" means within the precision the paper prints the "
        "value with; the notes say why where they differ.",
        "## Paper 000: model, actuator, workspaces, gait\n\nFrom `results/compare/paper_vs_ours.parquet`.\n\n"
        + texts["compare"].strip(),
        "## Paper 000: balance stability boundaries\n\nFrom `results/bsb/paper_vs_ours.parquet`.\n\n"
        + texts["bsb"].strip(),
        "Outcomes per contact mode (`results/bsb/summary.parquet`):\n\n" + markdown_table(bsb_outcomes(tables["summary"])),
        "The gait's COM states against the BSB of each phase (`results/bsb/gait_inside.parquet`, Figure 12):\n\n"
        + markdown_table(gait_inside(tables["gait_inside"])),
        "Which limit holds the boundary (`results/bsb/binding_limits.parquet`, "
        "`results/figures/bsb_binding_limits.png`): at each balanced point the limit with the largest "
        "|d v_extreme / d ln(limit)|; per mode and direction the one that is so at the most points, and its "
        "mean share of the point's total:\n\n" + markdown_table(tables["most_binding"]),
        "Where the double contact BSB lies beyond the single contact one (the paper: inside it everywhere; "
        "`results/bsb/enclosure.parquet`), with the limit that binds most there in each mode:\n\n"
        + markdown_table(enclosure(tables["enclosure"])),
        "## The BSB beside the LIP measures\n\n`results/balance/lip_agreement.parquet` (stage balance_measures, "
        "Figure `balance_measures.png`): of the BSB's area in the (X, v) plane, the share the linear inverted "
        "pendulum's zero-step capture bounds (the XCoM criterion) and those of the LIP with a flywheel call "
        "unbalanced (conservative there), and the states they call balanced that the BSB does not (optimistic "
        "there), as a share of the BSB's area:\n\n" + markdown_table(balance_agreement(tables["balance_agreement"])),
        "## Discretization study\n\n`results/bsb/convergence.parquet`: v_extreme (m/s) on each mesh, and the "
        "change of d x v_extreme against the mode's reported mesh (d = +1 forward, -1 backward: negative where "
        "the boundary is smaller).\n\n" + markdown_table(convergence(tables["convergence"])),
        "## Reference gait\n\n`results/gait/checks.parquet`:\n\n" + markdown_table(gait_checks(tables["gait_checks"])),
        "## Paper 002: Tables 3 and 4\n\nFrom `results/shaping/table3.parquet` and `table4.parquet`.\n\n"
        + texts["shaping"].strip(),
    ]
    return "\n\n".join(sections) + "\n"
