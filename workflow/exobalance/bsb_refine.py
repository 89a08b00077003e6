"""Second level of the BSB method: the sweep's solutions re-solved on the mode's converged mesh.

The continuation sweeps (stage bsb) search each point's optimum on a coarse mesh, where a solve is
cheap; the convergence study shows that mesh's v_extreme 2-18 % below the converged one (the
coarse spline space cannot express the fastest recoveries). Each point the sweep balanced is
therefore solved twice more on the converged mesh, and the better checked solution kept: from its
sweep solution projected there (least squares on the new collocation times), with a small monotone
barrier so that IPOPT stays with that optimum instead of re-searching from the interior; and cold,
from its static configuration with the sweep's adaptive barrier, which on the finer mesh can reach
a better local optimum than the coarse one led to (measured: 0.9045 vs 0.9038 m/s at single
contact X = 0.02 m forward). Beyond the ends of the refined range, the next point out is solved
from its refined neighbour (continuation on the converged mesh), outwards until one is not
balanced: the converged mesh may balance points the coarse one could not. The points beyond that
keep the sweep's outcome, on the sweep's mesh (`refined` False; their mesh columns say so): there
the coarse mesh found nothing to refine, and a cold start on the converged mesh costs minutes.
Last, a point whose d * v_extreme lies below the chord of its two neighbours' is solved again from
each neighbour's refined solution, until no such start is left: a boundary varies smoothly with x,
and such a dip is a worse local optimum (measured: single X = -0.26 m forward 1.4497 to 1.5087 m/s
from X = -0.28 m's solution; starting every point from both neighbours instead, measured on 126
of those some 160 solves, took 1,772 s and gained more than 1e-4 m/s only at points below the chord).
The first step (refine_points) is independent per point, so the pipeline runs it in parts (stage
bsb_refine_points, first_step_table) and continues along each row from all parts (stage bsb_refine).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .bsb import (DIRECTIONS, RESULT_COLUMNS, BSBProblem, Mesh, Setup, better_result, result_rows,
                  solve_point, trajectory_rows)

SWEEP_COLUMNS = ["status", "v_extreme_mps", "max_violation", "iterations", "solve_s", "starts", "best_start",
                 "horizon_s", "intervals", "points_per_interval", "grading"]


def project(problem: BSBProblem, previous: BSBProblem, x: np.ndarray) -> np.ndarray:
    """Decision variables of `problem` whose splines are the least-squares fit, on its collocation
    times, of the solution x of `previous` (times beyond the previous horizon keep its end state)."""
    return _fit(problem, *previous.splines(x), previous.mesh.horizon)


def stored_solution(problem: BSBProblem, mesh: Mesh, trajectories: pd.DataFrame, direction: str,
                   point) -> np.ndarray | None:
    """The balanced solution at (direction, COM point) of a trajectories table (bsb.trajectory_rows
    of solutions on `mesh`, at its collocation times) projected on `problem`; None if there is none.
    On `mesh` itself the fit recovers the solution's decision variables exactly."""
    rows = _stored_rows(problem, trajectories, direction, point)
    if rows is None:
        return None
    Q = rows[STATE_COLUMNS].to_numpy()
    basis = mesh.basis(rows["t_s"].to_numpy())
    u = mesh.spline(np.linalg.lstsq(basis, np.array([problem.coordinates(q) for q in Q]), rcond=None)[0])
    w = None
    if problem.double:
        wrench = rows[["trailing_fx_N", "trailing_fy_N", "trailing_moment_Nm"]].to_numpy()
        w = mesh.spline(np.linalg.lstsq(basis, wrench, rcond=None)[0])
    return _fit(problem, u, w, mesh.horizon)


def stored_final_configuration(problem: BSBProblem, trajectories: pd.DataFrame, direction: str,
                               point) -> np.ndarray | None:
    """The configuration q (6) in which the stored balanced solution at (direction, COM point) comes
    to rest (its state at t_f); None if there is none."""
    rows = _stored_rows(problem, trajectories, direction, point)
    return None if rows is None else rows[STATE_COLUMNS].to_numpy()[-1]


STATE_COLUMNS = [f"theta_{k}_rad" for k in range(2, 8)]


def _stored_rows(problem: BSBProblem, trajectories: pd.DataFrame, direction: str, point) -> pd.DataFrame | None:
    """The rows of the stored balanced solution at (direction, COM point), by time; None if none."""
    if trajectories.empty:  # (a sweep that kept no trajectory writes a table without the state columns)
        return None
    rows = trajectories[(trajectories["mode"] == problem.contact.mode) & (trajectories["direction"] == direction)
                        & np.isclose(trajectories["com_x_m"], point[0]) & np.isclose(trajectories["com_y_m"], point[1])
                        & (trajectories["status"] == "balanced")]
    return None if rows.empty else rows.sort_values("t_s")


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


def refined_mesh(bsb: dict, mode: str) -> Mesh:
    """The converged mesh of a contact mode (config bsb.refine.<mode>)."""
    m = bsb["refine"][mode]
    return Mesh(m["horizon_s"], m["intervals"], m["points_per_interval"], m["grading"])


def near_start_options(bsb: dict, limits: dict) -> dict:
    """IPOPT options for starts near an optimum: the small monotone barrier of bsb.refine.mu_init
    (the default barrier, 0.1, pushes a projected solution far into the interior first), and the
    iteration and time limits of `limits` (a config section with max_iterations, max_wall_time_s)."""
    return {"ipopt.mu_init": float(bsb["refine"]["mu_init"]), "ipopt.mu_strategy": "monotone",
            "ipopt.max_iter": int(limits["max_iterations"]), "ipopt.max_wall_time": float(limits["max_wall_time_s"])}


@dataclass
class RefineNLPs:
    """The NLP on a converged mesh, built twice: IPOPT's options are fixed when it is built."""
    near: BSBProblem  # for starts near an optimum (near_start_options)
    cold: BSBProblem  # for the static starts: the sweep's adaptive barrier
    rest_start: bool = False  # also the static start at the sweep optimum's final configuration


def refine_problems(setup: Setup, bsb: dict, mode: str) -> RefineNLPs:
    """The refinement's NLPs on the converged mesh, with its iteration and time limits (bsb.refine)."""
    mesh, limits = refined_mesh(bsb, mode), bsb["refine"]
    cold = {"ipopt.max_iter": int(limits["max_iterations"]), "ipopt.max_wall_time": float(limits["max_wall_time_s"])}
    return RefineNLPs(setup.problem(mode, mesh, **near_start_options(bsb, limits)), setup.problem(mode, mesh, **cold),
                      mode in limits["rest_start_modes"])


CHORD_RETRY_MIN_GAIN_MPS = 1e-4
"""A neighbour's solution is tried again at a point below the chord only once its d * v has grown by
more than this since the last try: smaller changes give the same start in effect (measured: single
X = -0.12 and -0.10 m backward re-solved on 1e-5 m/s changes of each other, 88 s, no gain)."""


def refine_row(setup: Setup, nlps: RefineNLPs, sweep_mesh: Mesh, points: np.ndarray, reach: np.ndarray,
               direction_name: str, trajectories: pd.DataFrame, log=None) -> list[dict | None]:
    """bsb.solve_point results on the converged mesh for the points of one grid row (None: not
    refined, the sweep's outcome stands): refine_points at every point, then continue_row."""
    indices = np.arange(len(points))
    results = refine_points(setup, nlps, sweep_mesh, points, reach, direction_name, trajectories, indices, log)
    return continue_row(setup, nlps, points, direction_name, results, log)


def refine_points(setup: Setup, nlps: RefineNLPs, sweep_mesh: Mesh, points: np.ndarray, reach: np.ndarray,
                  direction_name: str, trajectories: pd.DataFrame, indices, log=None) -> list[dict | None]:
    """The refinement's first step at the row's points `indices`, each independent of the others (so
    they may be solved in any order or process): at every point the sweep balanced, from the sweep's
    solution ('sweep'), from the static configuration ('static') and, if nlps.rest_start, from rest
    in the configuration the sweep's solution ends in ('rest'), the best kept; None elsewhere.
    The rest start is cold: the finer mesh's optimum near the sweep's end pose is often a better one
    than the sweep's start, kept near its coarse path by the small barrier, reaches."""
    results: list[dict | None] = [None] * len(points)
    for i in indices:
        x0 = stored_solution(nlps.near, sweep_mesh, trajectories, direction_name, points[i])
        if x0 is not None:
            _solve(setup, nlps.near, points, i, direction_name, ("sweep", x0, None), results, log)
            static = [("static", reach[i])]
            if nlps.rest_start:
                static.append(("rest", stored_final_configuration(nlps.near, trajectories, direction_name, points[i])))
            for name, q in static:
                _solve(setup, nlps.cold, points, i, direction_name, (name, nlps.cold.static_start(q), None), results, log)
    return results


def part_indices(points: np.ndarray, sweep_rows: pd.DataFrame, parts: int, part: int) -> np.ndarray:
    """The points (indices into `points`) whose refine_points step is part `part` of `parts` (stage
    bsb_refine_points): the points the sweep balanced, in the order of `points`, dealt out in turn, so
    that each part gets an equal share of the solves (the others need none)."""
    balanced = np.flatnonzero(_sweep_at(points, sweep_rows)["status"].to_numpy() == "balanced")
    return balanced[part::parts]


FIRST_STEP_FIELDS = ["status", "v_extreme_mps", "best_start", "starts", "iterations", "solve_s", "return_statuses"]
CHECK_FIELDS = ["max_violation", "worst_category", "final_vertical_reaction_N", "v_check_mps"]


def first_step_table(points: np.ndarray, results: list[dict | None]) -> pd.DataFrame:
    """The refine_points results (None: not refined, left out) as a table for first_step_results:
    what continue_row and refined_rows use, the solution x as a list column (float64: read back
    exactly) and the independent check's figures as check_<field> (the multipliers are not kept:
    the refinement's later starts do not use them)."""
    rows = []
    for point, r in zip(points, results):
        if r is not None:
            check = r["check"] or {}
            rows.append({"com_x_m": point[0], "com_y_m": point[1], **{k: r[k] for k in FIRST_STEP_FIELDS},
                         "x": None if r["x"] is None else np.asarray(r["x"], float).tolist(),
                         "checked": bool(check), **{f"check_{k}": check.get(k) for k in CHECK_FIELDS}})
    columns = ["com_x_m", "com_y_m", *FIRST_STEP_FIELDS, "x", "checked", *(f"check_{k}" for k in CHECK_FIELDS)]
    return pd.DataFrame(rows, columns=columns)


def first_step_results(table: pd.DataFrame, points: np.ndarray) -> list[dict | None]:
    """The results of first_step_table (the tables of all parts concatenated) at `points`, None where
    it has none; each point at most once."""
    key = ["com_x_m", "com_y_m"]
    if table.duplicated(key).any():
        raise ValueError(f"points refined twice: {table.loc[table.duplicated(key), key].to_numpy().tolist()}")
    at = pd.DataFrame(points, columns=key).reset_index().merge(table, on=key, how="inner")
    if len(at) < len(table):
        raise ValueError("refined points that are not grid points of this stage (run stage bsb_refine_points again)")
    results: list[dict | None] = [None] * len(points)
    for row in at.to_dict("records"):
        check = {k: row[f"check_{k}"] for k in CHECK_FIELDS} if row["checked"] else None
        x = None if row["x"] is None else np.asarray(row["x"], float)
        results[row["index"]] = {**{k: row[k] for k in FIRST_STEP_FIELDS}, "x": x, "check": check}
    return results


def continue_row(setup: Setup, nlps: RefineNLPs, points: np.ndarray, direction_name: str,
                 results: list[dict | None], log=None) -> list[dict | None]:
    """The refinement's steps along the row after refine_points (`results`, updated in place and
    returned): outwards from the refined range's ends from the neighbour's refined solution
    ('neighbour'), in both sweep directions, at every point not balanced next to one that is; last,
    every point below its neighbours' chord (below_chord) from each neighbour's refined solution
    ('chord'), until no new start is left (CHORD_RETRY_MIN_GAIN_MPS)."""
    direction = DIRECTIONS[direction_name]
    order = np.argsort(points[:, 0])
    for sweep in (order, order[::-1]):
        for previous, i in zip(sweep[:-1], sweep[1:]):
            balanced = [r is not None and r["status"] == "balanced" for r in (results[previous], results[i])]
            if balanced[0] and not balanced[1]:
                _solve(setup, nlps.near, points, i, direction_name, ("neighbour", results[previous]["x"], None),
                       results, log)
    tried = {}  # (point, neighbour): the neighbour's d * v when its solution was last tried there
    while True:
        speed = np.array([direction * r["v_extreme_mps"] if r is not None and r["status"] == "balanced" else np.nan
                          for r in results])
        starts = [(order[k], j) for k in below_chord(points[order, 0], speed[order]) for j in order[[k - 1, k + 1]]
                  if speed[j] > tried.get((order[k], j), -np.inf) + CHORD_RETRY_MIN_GAIN_MPS]
        if not starts:
            return results
        for i, j in starts:
            tried[i, j] = speed[j]
            _solve(setup, nlps.near, points, i, direction_name, ("chord", results[j]["x"], None), results, log)


def _solve(setup: Setup, problem: BSBProblem, points: np.ndarray, i: int, direction_name: str, start: tuple,
           results: list[dict | None], log) -> None:
    """Solve point i from `start` and keep the better of that and results[i] there (bsb.better_result)."""
    direction = DIRECTIONS[direction_name]
    result = solve_point(problem, setup.pin_model, points[i], direction, [start], setup.tolerances,
                         setup.check_points_per_interval)
    if log:
        log(f"{problem.contact.mode} {direction_name} x={points[i][0]:+.3f} from {start[0]}: {result['status']} "
            f"v={result['v_extreme_mps']:.4f} ({result['return_statuses']}; {result['solve_s']:.2f} s)")
    results[i] = result if results[i] is None else better_result(results[i], result, direction)


def below_chord(x: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Indices k (x ascending) whose speed (d * v_extreme; NaN: not balanced) lies below the chord
    of both neighbours' (k - 1, k + 1, both balanced). A boundary is a maximum over trajectories and
    varies smoothly with x, so a point below its neighbours' chord is likely a worse local optimum:
    the refinement solves it again from each neighbour's solution (start 'chord')."""
    k = np.arange(1, len(x) - 1)
    chord = speed[k - 1] + (speed[k + 1] - speed[k - 1]) * (x[k] - x[k - 1]) / (x[k + 1] - x[k - 1])
    with np.errstate(invalid="ignore"):
        return k[speed[k] < chord]  # False wherever a NaN is involved


def refined_rows(problem: BSBProblem, points: np.ndarray, direction_name: str, results: list[dict | None],
                 check_points_per_interval: int, sweep_rows: pd.DataFrame) -> pd.DataFrame:
    """One row per point (bsb.RESULT_COLUMNS): the refined result, or where there is none the
    sweep's row (`refined` False), with the sweep's outcome beside it (sweep_<column>)."""
    sweep = _sweep_at(points, sweep_rows)
    done = np.array([r is not None for r in results], bool)
    refined = result_rows(problem, points[done], direction_name, [r for r in results if r is not None],
                          check_points_per_interval)
    parts = [part.assign(refined=flag, order=np.flatnonzero(done == flag))
             for part, flag in ((refined, True), (sweep.loc[~done, RESULT_COLUMNS], False)) if len(part)]
    table = pd.concat(parts or [refined.assign(refined=True, order=0)]).sort_values("order")
    table = table.drop(columns="order").reset_index(drop=True)
    for column in SWEEP_COLUMNS:
        table[f"sweep_{column}"] = sweep[column].to_numpy()
    return table


def _sweep_at(points: np.ndarray, sweep_rows: pd.DataFrame) -> pd.DataFrame:
    """The sweep's rows at `points`, in their order; an error if one is missing."""
    key = ["com_x_m", "com_y_m"]
    sweep = pd.DataFrame(points, columns=key).merge(sweep_rows, on=key, how="left", validate="one_to_one")
    if sweep["status"].isna().any():
        missing = sweep.loc[sweep["status"].isna(), key].to_numpy().tolist()
        raise ValueError(f"the sweep's results lack the points {missing} (run stage bsb again)")
    return sweep


def refined_trajectories(problem: BSBProblem, points: np.ndarray, direction_name: str,
                         results: list[dict | None]) -> pd.DataFrame:
    """bsb.trajectory_rows of the refined results (the others' are in the sweep's table)."""
    done = [r is not None for r in results]
    return trajectory_rows(problem, points[done], direction_name, [r for r in results if r is not None])
