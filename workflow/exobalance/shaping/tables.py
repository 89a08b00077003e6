"""Paper 002's result tables from the gaits: Table 3 (step length, velocity, period), Table 4 (the
Froude-number prediction), eq. 46's metabolic cost, and their comparison with the paper."""
from __future__ import annotations

import numpy as np
import pandas as pd

JOINTS = ("ankle", "knee", "hip", "swing_knee", "swing_ankle")
MEASURES = (("step_length_m", "step length", "m"), ("step_velocity_mps", "step velocity", "m/s"),
            ("step_period_s", "step period", "s"))


def _passive(gaits: pd.DataFrame) -> pd.Series:
    passive = gaits[(gaits.kappa == 1.0) & (gaits.mu == 1.0) & gaits.converged]
    if passive.empty:
        raise ValueError("shaping cases: no converged passive gait (kappa = mu = 1) to compare with")
    return passive.iloc[0]


def table3(gaits: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """Our Table 3 beside the paper's: each measure, its relative change against the passive gait
    (ours and the paper's), and the difference from the paper."""
    ours = gaits[["strategy", "kappa", "mu", "status", "orbitally_stable", "max_abs_eigenvalue", "heel_phase_s",
                  "flat_phase_s", "toe_phase_s", *(m for m, _, _ in MEASURES)]]
    table = reference.merge(ours, on=["strategy", "kappa", "mu"], how="left", suffixes=("_paper", ""))
    passive, paper_passive = _passive(gaits), reference[(reference.kappa == 1) & (reference.mu == 1)].iloc[0]
    for measure, _, _ in MEASURES:
        table[f"{measure}_change"] = table[measure] / passive[measure] - 1
        table[f"{measure}_change_paper"] = table[f"{measure}_paper"] / paper_passive[measure] - 1
        table[f"{measure}_difference"] = table[measure] / table[f"{measure}_paper"] - 1
    return table


def table4(gaits: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """Table 4: simulated step velocity against the Froude prediction v_passive sqrt(mu), for the PE rows."""
    passive = _passive(gaits)
    pe = gaits[(gaits.kappa == 1.0)].set_index("mu")
    table = reference.rename(columns={"step_velocity_mps": "step_velocity_mps_paper",
                                      "predicted_velocity_mps": "predicted_velocity_mps_paper"}).copy()
    table["step_velocity_mps"] = [pe.loc[mu, "step_velocity_mps"] if mu in pe.index else np.nan for mu in table.mu]
    table["predicted_velocity_mps"] = passive["step_velocity_mps"] * np.sqrt(table.mu)
    table["prediction_error"] = table.step_velocity_mps / table.predicted_velocity_mps - 1
    table["prediction_error_paper"] = table.step_velocity_mps_paper / table.predicted_velocity_mps_paper - 1
    return table


def metabolic_cost(orbits: pd.DataFrame, total_mass: float, gravity: float, leg_length: float) -> pd.DataFrame:
    """Eq. 46 per actuated human joint and case: int v_j^2 dt / (T (m g l)^2) over one step (trapezoidal;
    the samples span the step from heel strike to heel strike), and the sum over the joints."""
    rows = []
    for (strategy, kappa, mu), step in orbits.groupby(["strategy", "kappa", "mu"], sort=False):
        period = step.t_s.max() - step.t_s.min()
        costs = {joint: np.trapezoid(step[f"human_{joint}_Nm"] ** 2, step.t_s) / (period * (total_mass * gravity
                                                                                             * leg_length) ** 2)
                 for joint in JOINTS}
        rows.append({"strategy": strategy, "kappa": kappa, "mu": mu,
                     **{f"cost_{joint}": value for joint, value in costs.items()}, "cost_total": sum(costs.values())})
    return pd.DataFrame(rows)


def _case(r) -> str:
    if r.strategy == "passive":
        return "passive"
    if r.strategy == "PE":
        return f"PE (mu = {r.mu:g})"
    if r.strategy == "KE":
        return f"KE (kappa = {r.kappa:g})"
    return f"total (kappa = {r.kappa:g}, mu = {r.mu:g})"


def _fmt(value, spec: str) -> str:
    return "n/a" if pd.isna(value) else format(value, spec)


def _stability(r) -> str:
    if pd.isna(r.status):
        return "not run"
    return "yes" if r.orbitally_stable else f"**{r.status}**"


def to_markdown(t3: pd.DataFrame, t4: pd.DataFrame) -> str:
    """The README's Table 3 and Table 4 comparisons."""
    lines = ["| case | step length paper / ours (m) | change vs passive paper / ours | step velocity paper / ours (m/s) "
             "| change paper / ours | step period paper / ours (s) | change paper / ours | period difference | stable |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in t3.itertuples():
        cells = [_case(r)]
        for measure, _, _ in MEASURES:
            paper, ours = getattr(r, f"{measure}_paper"), getattr(r, measure)
            cells.append(f"{paper:.4f} / {_fmt(ours, '.4f')}")
            cells.append(f"{getattr(r, f'{measure}_change_paper'):+.1%} / {_fmt(getattr(r, f'{measure}_change'), '+.1%')}")
        cells.append(_fmt(r.step_period_s_difference, "+.2%"))
        cells.append(_stability(r))
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "| mu | step velocity paper / ours (m/s) | Froude prediction paper / ours (m/s) "
              "| simulated vs predicted paper / ours |", "|---|---|---|---|"]
    for r in t4.itertuples():
        lines.append(f"| {r.mu:g} | {r.step_velocity_mps_paper:.3f} / {_fmt(r.step_velocity_mps, '.3f')} | "
                     f"{r.predicted_velocity_mps_paper:.3f} / {r.predicted_velocity_mps:.3f} | "
                     f"{r.prediction_error_paper:+.1%} / {_fmt(r.prediction_error, '+.1%')} |")
    return "\n".join(lines) + "\n"
