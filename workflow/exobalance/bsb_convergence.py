"""Discretization study of the BSB NLP: at a few grid points, v_extreme on a sequence of meshes and
horizons, each solved from the static start, from the previous mesh's solution and from the bsb
stage's solution at that point (its continuation sweep's optimum), both projected on the new mesh.
The NLP is not convex: with the sweep's optimum among the starts, every mesh is searched at least
as well as the default was, and the default mesh's row is at least the value the pipeline reports.
The relative change to the previous mesh and to the default shows whether the default is converged."""
from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from .bsb import DIRECTIONS, BSBProblem, Mesh, Setup, solve_point


def project(problem: BSBProblem, previous: BSBProblem, x: np.ndarray) -> np.ndarray:
    """Decision variables of `problem` whose splines are the least-squares fit, on its collocation
    times, of the solution x of `previous` (times beyond the previous horizon keep its end state)."""
    return _fit(problem, *previous.splines(x), previous.mesh.horizon)


def sweep_solution(problem: BSBProblem, mesh: Mesh, trajectories: pd.DataFrame, direction: str,
                   com_x: float) -> np.ndarray | None:
    """The balanced solution at (direction, com_x) of a trajectories table (bsb.trajectory_rows of a
    sweep on `mesh`, at its collocation times) projected on `problem`; None if there is none."""
    rows = trajectories[(trajectories["mode"] == problem.contact.mode) & (trajectories["direction"] == direction)
                        & np.isclose(trajectories["com_x_m"], com_x) & (trajectories["status"] == "balanced")]
    if rows.empty:
        return None
    rows = rows.sort_values("t_s")
    Q = rows[[f"theta_{k}_rad" for k in range(2, 8)]].to_numpy()
    basis = mesh.basis(rows["t_s"].to_numpy())
    splines = [mesh.spline(np.linalg.lstsq(basis, np.array([problem.coordinates(q) for q in Q]), rcond=None)[0])]
    if problem.double:
        wrench = rows[["trailing_fx_N", "trailing_fy_N", "trailing_moment_Nm"]].to_numpy()
        splines.append(mesh.spline(np.linalg.lstsq(basis, wrench, rcond=None)[0]))
    else:
        splines.append(None)
    return _fit(problem, *splines, mesh.horizon)


def _fit(problem: BSBProblem, u, w, horizon: float) -> np.ndarray:
    """Decision variables of `problem` fitting the splines u (and the trailing wrench w) in the
    least-squares sense on its collocation times (beyond `horizon`: their end values)."""
    t = problem.mesh.collocation_times()
    t_old = np.minimum(t, horizon)
    basis = problem.mesh.basis(t)
    parts = [np.linalg.lstsq(basis, u(t_old), rcond=None)[0].T.ravel()]
    if w is not None:
        parts.append(np.linalg.lstsq(basis, w(t_old), rcond=None)[0].T.ravel())
    return np.concatenate(parts)


def study(setup: Setup, grids: dict, trajectories: pd.DataFrame, points: list[dict], meshes: dict[str, list[Mesh]],
          default: Mesh, threshold: float, max_wall_time_s: float, max_iterations: int) -> pd.DataFrame:
    """One row per (study point, mesh), each mode's meshes (`meshes[mode]`) in the given order:
    v_extreme, its relative change to the previous mesh and to the default mesh (`converged`:
    below `threshold`). trajectories: the bsb stage's (on the default mesh), whose solutions at
    the study points are starts."""
    rows = []
    for mode in sorted({p["mode"] for p in points}):
        if default not in meshes[mode]:
            raise ValueError(f"bsb.convergence.meshes must contain the default mesh ({default.label()}) "
                             f"for {mode} contact")
        mode_points = [p for p in points if p["mode"] == mode]
        previous: dict[int, tuple] = {}
        for mesh in meshes[mode]:
            start = time.perf_counter()
            problem = setup.problem(mode, mesh, **{"ipopt.max_wall_time": float(max_wall_time_s),
                                                   "ipopt.max_iter": int(max_iterations)})
            build_s = time.perf_counter() - start
            for k, spec in enumerate(mode_points):
                rows.append(_solve(setup, problem, grids[mode], spec, previous, k, build_s,
                                   lambda x: sweep_solution(problem, default, trajectories, spec["direction"], x)))
    table = pd.DataFrame(rows)
    at_default = table[table["mesh"] == default.label()].set_index(["mode", "direction", "com_x_m"])["v_extreme_mps"]
    reference = at_default.reindex(pd.MultiIndex.from_frame(table[["mode", "direction", "com_x_m"]])).to_numpy()
    table["relative_change_to_default"] = (table["v_extreme_mps"] - reference) / np.abs(reference)
    table["default_mesh"] = table["mesh"] == default.label()
    table["within_threshold_of_default"] = table["relative_change_to_default"].abs() < threshold
    return table


def _solve(setup, problem, grid, spec, previous, k, build_s, sweep_at) -> dict:
    """One study point on one mesh; sweep_at(com_x): the bsb stage's solution there, projected."""
    com, reach = grid
    i = int(np.argmin(np.abs(com[:, 0] - spec["com_x_m"])))
    direction = DIRECTIONS[spec["direction"]]
    starts = [("static", problem.static_start(reach[i]), None)]
    if k in previous and previous[k][1] is not None:
        starts.append(("previous_mesh", project(problem, previous[k][0], previous[k][1]), None))
    sweep = sweep_at(com[i][0])
    if sweep is not None:
        starts.append(("sweep", sweep, None))
    result = solve_point(problem, setup.pin_model, com[i], direction, starts, setup.tolerances,
                         setup.check_points_per_interval)
    v_before = previous[k][2] if k in previous else np.nan
    previous[k] = (problem, result["x"] if result["status"] == "balanced" else None, result["v_extreme_mps"])
    change = (result["v_extreme_mps"] - v_before) / abs(v_before) if np.isfinite(v_before) else np.nan
    mesh = problem.mesh
    logging.info("%s %s x=%+.3f %s: %s v=%.4f (change %.4f)", problem.contact.mode, spec["direction"], com[i][0],
                 mesh.label(), result["status"], result["v_extreme_mps"], change)
    check = result["check"] or {}
    return {"mode": problem.contact.mode, "direction": spec["direction"], "com_x_m": com[i][0], "com_y_m": com[i][1],
            "mesh": mesh.label(), "horizon_s": mesh.horizon, "intervals": mesh.intervals,
            "points_per_interval": mesh.points_per_interval, "grading": mesh.grading,
            "status": result["status"], "v_extreme_mps": result["v_extreme_mps"], "best_start": result["best_start"],
            "relative_change": change,
            "max_violation": check.get("max_violation", np.nan), "iterations": result["iterations"],
            "solve_s": result["solve_s"], "build_s": build_s, "return_statuses": result["return_statuses"]}
