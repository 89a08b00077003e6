"""The BSB stages' tables: one row per point (outcome, value, check, work, mesh), the solutions'
trajectories at the collocation times, the refinement's first-step tables, and stored solutions read
back as starts.
"""
from __future__ import annotations

import json

import numpy as np
import pandas as pd

from exobalance.bsb import starts
from exobalance.bsb.mesh import Mesh
from exobalance.bsb.transcription import Transcription

RESULT_COLUMNS = ["mode", "direction", "com_x_m", "com_y_m", "status", "v_extreme_mps", "max_violation",
                  "worst_category", "final_vertical_reaction_N", "v_check_mps", "iterations", "solve_s", "starts",
                  "best_start", "horizon_s", "intervals", "points_per_interval", "grading",
                  "check_points_per_interval"]


def result_rows(transcription: Transcription, points: np.ndarray, direction_name: str, results: list[dict],
                check_points_per_interval: int) -> pd.DataFrame:
    """One row per point: outcome, extreme velocity, check, work and mesh (RESULT_COLUMNS)."""
    mesh, rows = transcription.mesh, []
    sensitivities = sensitivity_columns(transcription)
    for point, r in zip(points, results):
        c = r["check"] or {}
        sensitivity = r.get("limit_sensitivity") or {}
        rows.append({"mode": transcription.mode, "direction": direction_name, "com_x_m": point[0],
                     "com_y_m": point[1], "status": r["status"], "v_extreme_mps": r["v_extreme_mps"],
                     "max_violation": c.get("max_violation", np.nan), "worst_category": c.get("worst_category", ""),
                     "final_vertical_reaction_N": c.get("final_vertical_reaction_N", np.nan),
                     "v_check_mps": c.get("v_check_mps", np.nan), "iterations": r["iterations"],
                     "solve_s": r["solve_s"], "starts": r["starts"], "best_start": r["best_start"],
                     "horizon_s": mesh.horizon, "intervals": mesh.intervals,
                     "points_per_interval": mesh.points_per_interval, "grading": mesh.grading,
                     "check_points_per_interval": check_points_per_interval,
                     **{column: sensitivity.get(name, np.nan) for name, column in sensitivities.items()}})
    return pd.DataFrame(rows, columns=[*RESULT_COLUMNS, *sensitivities.values()])


def sensitivity_columns(transcription: Transcription) -> dict[str, str]:
    """limit name -> its column of the result tables: d v_extreme / d ln(limit) (m/s) of the point's
    value, from its solve's multipliers (Transcription.limit_sensitivities); NaN where the value is not
    a solve's (a stored solution checked again) or the point is not balanced."""
    return {name: f"dv_dln_{name}_mps" for name in transcription.constraints.limit_names}


def trajectory_rows(transcription: Transcription, points: np.ndarray, direction_name: str, results: list[dict]) -> pd.DataFrame:
    """The trajectory of every solution kept (balanced, or the closest rejected one) at the
    collocation times: DH angles, rates, accelerations and, in double contact, the trailing wrench."""
    t = transcription.mesh.collocation_times()
    frames = []
    for point, r in zip(points, results):
        if r["x"] is None:
            continue
        states = transcription.states(r["x"], t)
        table = pd.DataFrame({"mode": transcription.mode, "direction": direction_name, "com_x_m": point[0],
                              "com_y_m": point[1], "status": r["status"], "t_s": t})
        for values, suffix in zip(states, ("rad", "radps", "radps2")):
            for k in range(6):
                table[f"theta_{k + 2}_{suffix}"] = values[:, k]
        if transcription.double:
            for k, name in enumerate(("trailing_fx_N", "trailing_fy_N", "trailing_moment_Nm")):
                table[name] = states[3][:, k]
        frames.append(table)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["mode", "direction", "t_s"])

SWEEP_COLUMNS = ["status", "v_extreme_mps", "max_violation", "iterations", "solve_s", "starts", "best_start",
                 "horizon_s", "intervals", "points_per_interval", "grading"]


def refined_rows(transcription: Transcription, points: np.ndarray, direction_name: str, results: list[dict | None],
                 check_points_per_interval: int, sweep_rows: pd.DataFrame) -> pd.DataFrame:
    """One row per point (bsb.RESULT_COLUMNS): the refined result, or where there is none the
    sweep's row (`refined` False), with the sweep's outcome beside it (sweep_<column>)."""
    sweep = sweep_at(points, sweep_rows)
    done = np.array([r is not None for r in results], bool)
    refined = result_rows(transcription, points[done], direction_name, [r for r in results if r is not None],
                          check_points_per_interval)
    parts = [part.assign(refined=flag, order=np.flatnonzero(done == flag))
             for part, flag in ((refined, True), (sweep.loc[~done].reindex(columns=refined.columns), False)) if len(part)]
    table = pd.concat(parts or [refined.assign(refined=True, order=0)]).sort_values("order")
    table = table.drop(columns="order").reset_index(drop=True)
    for column in SWEEP_COLUMNS:
        table[f"sweep_{column}"] = sweep[column].to_numpy()
    return table


def float_keys(table: pd.DataFrame) -> pd.DataFrame:
    """`table` with its COM point columns as floats, to merge on: a table written without rows has
    columns of no type."""
    return table.astype({"com_x_m": float, "com_y_m": float})


def sweep_at(points: np.ndarray, sweep_rows: pd.DataFrame) -> pd.DataFrame:
    """The sweep's rows at `points`, in their order; an error if one is missing."""
    key = ["com_x_m", "com_y_m"]
    sweep = pd.DataFrame(points, columns=key).merge(float_keys(sweep_rows), on=key, how="left", validate="one_to_one")
    if sweep["status"].isna().any():
        missing = sweep.loc[sweep["status"].isna(), key].to_numpy().tolist()
        raise ValueError(f"the sweep's results lack the points {missing} (run stage bsb again)")
    return sweep


def refined_trajectories(transcription: Transcription, points: np.ndarray, direction_name: str,
                         results: list[dict | None]) -> pd.DataFrame:
    """bsb.trajectory_rows of the refined results (the others' are in the sweep's table)."""
    done = [r is not None for r in results]
    return trajectory_rows(transcription, points[done], direction_name, [r for r in results if r is not None])

FIRST_STEP_FIELDS = ["status", "v_extreme_mps", "best_start", "starts", "iterations", "solve_s"]

CHECK_FIELDS = ["max_violation", "worst_category", "final_vertical_reaction_N", "v_check_mps"]


def first_step_table(points: np.ndarray, results: list[dict | None]) -> pd.DataFrame:
    """The refine_points results (None: not refined, left out) as a table for first_step_results:
    what continue_row and refined_rows use, the solution x and its multipliers (lam_x, lam_g: the
    warm starts of the refinement's later steps) as list columns (float64: read back exactly) and
    the independent check's figures as check_<field>. The starts are in the stage's starts table."""
    rows = []
    for point, r in zip(points, results):
        if r is not None:
            check = r["check"] or {}
            lam_x, lam_g = r.get("multipliers") or (None, None)
            rows.append({"com_x_m": point[0], "com_y_m": point[1], **{k: r[k] for k in FIRST_STEP_FIELDS},
                         **{k: None if v is None else np.asarray(v, float).ravel().tolist()
                            for k, v in (("x", r["x"]), ("lam_x", lam_x), ("lam_g", lam_g))},
                         "limit_sensitivity": json.dumps(r.get("limit_sensitivity") or {}),
                         "checked": bool(check), **{f"check_{k}": check.get(k) for k in CHECK_FIELDS}})
    columns = ["com_x_m", "com_y_m", *FIRST_STEP_FIELDS, "x", "lam_x", "lam_g", "limit_sensitivity", "checked",
               *(f"check_{k}" for k in CHECK_FIELDS)]
    return pd.DataFrame(rows, columns=columns)


def first_step_results(table: pd.DataFrame, start_table: pd.DataFrame, points: np.ndarray) -> list[dict | None]:
    """The results of first_step_table (the tables of all parts concatenated) at `points`, with their
    starts read back from the parts' starts tables; None where it has none; each point at most once."""
    key = ["com_x_m", "com_y_m"]
    if table.duplicated(key).any():
        raise ValueError(f"points refined twice: {table.loc[table.duplicated(key), key].to_numpy().tolist()}")
    at = pd.DataFrame(points, columns=key).reset_index().merge(float_keys(table), on=key, how="inner")
    if len(at) < len(table):
        raise ValueError("refined points that are not grid points of this stage (run stage bsb_refine_points again)")
    results: list[dict | None] = [None] * len(points)
    for row in at.to_dict("records"):
        check = {k: row[f"check_{k}"] for k in CHECK_FIELDS} if row["checked"] else None
        x = None if row["x"] is None else np.asarray(row["x"], float)
        multipliers = None if row["lam_g"] is None else (np.asarray(row["lam_x"], float), np.asarray(row["lam_g"], float))
        at_point = np.isclose(start_table["com_x_m"], row["com_x_m"]) & np.isclose(start_table["com_y_m"], row["com_y_m"])
        results[row["index"]] = {**{k: row[k] for k in FIRST_STEP_FIELDS}, "x": x, "multipliers": multipliers,
                                 "check": check,
                                 "limit_sensitivity": json.loads(row["limit_sensitivity"]),
                                 "attempts": starts.attempts(start_table[at_point])}
    return results

STATE_COLUMNS = [f"theta_{k}_rad" for k in range(2, 8)]


def _stored_rows(transcription: Transcription, trajectories: pd.DataFrame, direction: str, point) -> pd.DataFrame | None:
    """The rows of the stored balanced solution at (direction, COM point), by time; None if none."""
    if trajectories.empty:  # (a sweep that kept no trajectory writes a table without the state columns)
        return None
    rows = trajectories[(trajectories["mode"] == transcription.mode) & (trajectories["direction"] == direction)
                        & np.isclose(trajectories["com_x_m"], point[0]) & np.isclose(trajectories["com_y_m"], point[1])
                        & (trajectories["status"] == "balanced")]
    return None if rows.empty else rows.sort_values("t_s")


def solution_mesh(results: pd.DataFrame, direction: str, point) -> Mesh | None:
    """The mesh the solution at (direction, COM point) of a result table was solved on, from its
    row's columns (Mesh.of_row); None if the table has no row there."""
    results = float_keys(results)
    at = results[(results["direction"] == direction) & np.isclose(results["com_x_m"], point[0])
                 & np.isclose(results["com_y_m"], point[1])]
    return Mesh.of_row(at.iloc[0]) if len(at) else None


def stored_solution(transcription: Transcription, results: pd.DataFrame, trajectories: pd.DataFrame, direction: str,
                    point) -> np.ndarray | None:
    """The balanced solution at (direction, COM point) of a trajectories table (bsb.trajectory_rows,
    at the collocation times of its mesh, solution_mesh of its result table `results`) projected on
    `transcription`; None if there is none. On its own mesh the fit recovers the solution's decision
    variables exactly."""
    rows = _stored_rows(transcription, trajectories, direction, point)
    mesh = None if rows is None else solution_mesh(results, direction, point)
    if mesh is None:
        return None
    Q = rows[STATE_COLUMNS].to_numpy()
    basis = mesh.basis(rows["t_s"].to_numpy())
    u = mesh.spline(np.linalg.lstsq(basis, np.array([transcription.constraints.coordinates(q) for q in Q]), rcond=None)[0])
    w = None
    if transcription.double:
        wrench = rows[["trailing_fx_N", "trailing_fy_N", "trailing_moment_Nm"]].to_numpy()
        w = mesh.spline(np.linalg.lstsq(basis, wrench, rcond=None)[0])
    return _fit(transcription, u, w, mesh.horizon)


def stored_final_configuration(transcription: Transcription, trajectories: pd.DataFrame, direction: str,
                               point) -> np.ndarray | None:
    """The configuration q (6) in which the stored balanced solution at (direction, COM point) comes
    to rest (its state at t_f); None if there is none."""
    rows = _stored_rows(transcription, trajectories, direction, point)
    return None if rows is None else rows[STATE_COLUMNS].to_numpy()[-1]


def project(transcription: Transcription, previous: Transcription, x: np.ndarray) -> np.ndarray:
    """Decision variables of `transcription` whose splines are the least-squares fit, on its collocation
    times, of the solution x of `previous` (times beyond the previous horizon keep its end state)."""
    return _fit(transcription, *previous.splines(x), previous.mesh.horizon)


def _fit(transcription: Transcription, u, w, horizon: float) -> np.ndarray:
    """Decision variables of `transcription` fitting the splines u (and the trailing wrench w) in the
    least-squares sense on its collocation times (beyond `horizon`: their end values)."""
    t = transcription.mesh.collocation_times()
    t_old = np.minimum(t, horizon)
    basis = transcription.mesh.basis(t)
    parts = [np.linalg.lstsq(basis, u(t_old), rcond=None)[0].T.ravel()]
    if w is not None:
        parts.append(np.linalg.lstsq(basis, w(t_old), rcond=None)[0].T.ravel())
    return np.concatenate(parts)
