"""The BSB method: how each grid point's value is found.

1. Sweep (stage bsb), on the coarse sweep mesh: each grid row by continuation, left to right, every
   point started from its static configuration and from its left neighbour's solution (with its
   multipliers), then right to left from the right neighbour's; the better checked result wins
   (`sweep_row`). An optimum that fails the independent check is solved again from itself with
   larger margins where it failed (start 'retry', `solve.retry`).
2. Refinement (stages bsb_refine_points and bsb_refine): the sweep's solutions re-solved on the
   mode's converged mesh (`refine_points`, then `continue_row`).

Why two levels: the continuation sweeps search each point's optimum on a coarse mesh, where a solve is
cheap; the convergence study shows that mesh's v_extreme 2-18 % below the converged one (the
coarse spline space cannot express the fastest recoveries). Each point the sweep balanced is
therefore solved twice more on the converged mesh, and the better checked solution kept: from its
sweep solution projected there (least squares on the new collocation times), with a small monotone
barrier so that IPOPT stays with that optimum instead of re-searching from the interior; and cold,
from its static configuration with the sweep's adaptive barrier, which on the finer mesh can reach
a better local optimum than the coarse one led to (docs/measurements.md). Beyond the ends of the
refined range, the next point out is solved from its refined neighbour (continuation on the
converged mesh), outwards until one is not balanced: the converged mesh may balance points the coarse one could not. The points beyond that
keep the sweep's outcome, on the sweep's mesh (`refined` False; their mesh columns say so): there
the coarse mesh found nothing to refine, and a cold start on the converged mesh costs minutes.
Last, a point whose d * v_extreme lies below the chord of its two neighbours' is solved again from
each neighbour's refined solution, and (in the modes of bsb.refine.better_neighbour_modes) any
other point from each neighbour whose d * v_extreme is larger, until no such start is left
(`row_starts`): a boundary varies smoothly with x, and such a dip is a worse local optimum
(docs/measurements.md, the chord pass). Each start carries the neighbour's multipliers, so it costs
a warm solve; where one ends locally infeasible, the point is solved cold from each neighbour's
solution.
The first step (refine_points) is independent per point, so the pipeline runs it in parts (stage
bsb_refine_points, first_step_table) and continues along each row from all parts (stage bsb_refine).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from exobalance.bsb.mesh import Mesh
from exobalance.bsb.constraints import DIRECTIONS
from exobalance.bsb.results import result_rows, stored_final_configuration, stored_solution, sweep_at
from exobalance.bsb.setup import RefineSolvers, Setup
from exobalance.bsb.solve import INFEASIBLE, better_result, solve_point, stored_candidate
from exobalance.bsb.solver import Solver
from exobalance.bsb.starts import Start


def sweep_row(solver: Solver, pin_model, points: np.ndarray, reach: np.ndarray, direction: float,
              tolerances, check_points_per_interval: int, log=None, continuation: bool = True) -> list[dict]:
    """All points of one grid row in one direction by continuation: a sweep left to right, each
    point started from its static configuration (`reach`) and from its left neighbour's solution,
    then a sweep right to left started from the right neighbour's; the better checked result wins.
    continuation=False is the plain baseline: one cold static start per point."""
    order = np.argsort(points[:, 0])
    results: dict[int, dict] = {}
    for sweep in (order, order[::-1]) if continuation else (order,):
        previous = None
        for i in sweep:
            starts = [] if i in results else [(Start.STATIC, solver.transcription.static_start(reach[i]), None)]
            if continuation and previous is not None and previous["status"] == "balanced":
                starts.append((Start.NEIGHBOUR, previous["x"], previous["multipliers"]))
            if starts:
                result = solve_point(solver, pin_model, points[i], direction, starts, tolerances,
                                     check_points_per_interval)
                results[i] = better_result(results[i], result, direction) if i in results else result
            previous = results[i]
            if log and starts:
                log(f"{solver.transcription.mode} {direction:+.0f} x={points[i][0]:+.3f}: {results[i]['status']} "
                    f"v={results[i]['v_extreme_mps']:.4f} ({results[i]['iterations']} it, {results[i]['solve_s']:.2f} s)")
    return [results[i] for i in range(len(points))]

def sweep(setup: Setup, solver: Solver, points, reach, direction_name: str, log=None, continuation=True):
    """sweep_row with the run's check settings: the results and their result_rows table."""
    results = sweep_row(solver, setup.pin_model, points, reach, DIRECTIONS[direction_name], setup.tolerances,
                        setup.check_points_per_interval, log, continuation)
    return results, result_rows(solver.transcription, points, direction_name, results, setup.check_points_per_interval)


NEIGHBOUR_RETRY_MIN_GAIN_MPS = 1e-4
"""A neighbour's solution is tried again at a point (row_starts) only once its d * v has grown by
more than this since the last try: smaller changes give the same start in effect
(docs/measurements.md)."""


def refine_row(setup: Setup, solvers: RefineSolvers, sweep_rows: pd.DataFrame, points: np.ndarray, reach: np.ndarray,
               direction_name: str, trajectories: pd.DataFrame, log=None) -> list[dict | None]:
    """bsb.solve_point results on the converged mesh for the points of one grid row (None: not
    refined, the sweep's outcome stands): refine_points at every point, then continue_row."""
    indices = np.arange(len(points))
    results = refine_points(setup, solvers, sweep_rows, points, reach, direction_name, trajectories, indices, log)
    return continue_row(setup, solvers, points, direction_name, results, log)


def refine_points(setup: Setup, solvers: RefineSolvers, sweep_rows: pd.DataFrame, points: np.ndarray, reach: np.ndarray,
                  direction_name: str, trajectories: pd.DataFrame, indices, log=None) -> list[dict | None]:
    """The refinement's first step at the row's points `indices`, each independent of the others (so
    they may be solved in any order or process): at every point the sweep balanced, from the sweep's
    solution ('sweep'), from the static configuration ('static') and, if solvers.rest_start, from rest
    in the configuration the sweep's solution ends in ('rest'), the best kept; None elsewhere.
    sweep_rows, trajectories: the sweep's result and trajectories tables. The rest start is cold: the
    finer mesh's optimum near the sweep's end pose is often a better one than the sweep's start,
    kept near its coarse path by the small barrier, reaches."""
    results: list[dict | None] = [None] * len(points)
    for i in indices:
        x0 = stored_solution(solvers.near.transcription, sweep_rows, trajectories, direction_name, points[i])
        if x0 is not None:
            _solve(setup, solvers.near, points, i, direction_name, (Start.SWEEP, x0, None), results, log)
            static = [(Start.STATIC, reach[i])]
            if solvers.rest_start:
                static.append((Start.REST, stored_final_configuration(solvers.near.transcription, trajectories, direction_name, points[i])))
            for name, q in static:
                _solve(setup, solvers.cold, points, i, direction_name, (name, solvers.cold.transcription.static_start(q), None), results, log)
    return results


def part_indices(points: np.ndarray, sweep_rows: pd.DataFrame, parts: int, part: int) -> np.ndarray:
    """The points (indices into `points`) whose refine_points step is part `part` of `parts` (stage
    bsb_refine_points): the points the sweep balanced, in the order of `points`, dealt out in turn, so
    that each part gets an equal share of the solves (the others need none)."""
    balanced = np.flatnonzero(sweep_at(points, sweep_rows)["status"].to_numpy() == "balanced")
    return balanced[part::parts]


def continue_row(setup: Setup, solvers: RefineSolvers, points: np.ndarray, direction_name: str,
                 results: list[dict | None], log=None) -> list[dict | None]:
    """The refinement's steps along the row after refine_points (`results`, updated in place and
    returned): outwards from the refined range's ends from the neighbour's refined solution
    ('neighbour'), in both sweep directions, at every point not balanced next to one that is; last,
    the pass along the row (row_starts: from the neighbours' refined solutions at every point below
    its neighbours' chord or, if solvers.better_neighbour, with a better neighbour), until no new start
    is left (NEIGHBOUR_RETRY_MIN_GAIN_MPS). A point where such a start ends locally infeasible is
    solved once more from each balanced neighbour's solution without its multipliers, by the cold
    NLP's barrier, which first moves into the interior instead of staying near the neighbour's
    optimum ('neighbour_cold'; made only where a warm start failed, as made everywhere they gain
    at almost no point: docs/measurements.md#cold-starts-from-the-neighbours)."""
    direction = DIRECTIONS[direction_name]
    order = np.argsort(points[:, 0])
    for sweep in (order, order[::-1]):
        for previous, i in zip(sweep[:-1], sweep[1:]):
            balanced = [r is not None and r["status"] == "balanced" for r in (results[previous], results[i])]
            if balanced[0] and not balanced[1]:
                _solve(setup, solvers.near, points, i, direction_name, (Start.NEIGHBOUR, results[previous]["x"],
                                                                      results[previous].get("multipliers")), results, log)
    tried = {}  # (point, neighbour): the neighbour's d * v when its solution was last tried there
    tried_cold = set()  # (point, neighbour) solved cold from the neighbour's solution
    while True:
        speed = np.array([direction * r["v_extreme_mps"] if r is not None and r["status"] == "balanced" else np.nan
                          for r in results])
        starts = [(i, j, kind) for i, j, kind in row_starts(points[:, 0], speed, solvers.better_neighbour)
                  if speed[j] > tried.get((i, j), -np.inf) + NEIGHBOUR_RETRY_MIN_GAIN_MPS]
        if not starts:
            return results
        infeasible = set()
        for i, j, kind in starts:
            tried[i, j] = speed[j]
            result = _solve(setup, solvers.near, points, i, direction_name,
                            (kind, results[j]["x"], results[j].get("multipliers")), results, log)
            if result["attempts"][0]["return_status"] in INFEASIBLE:
                infeasible.add(i)
        for i, j in balanced_neighbours(points[:, 0], speed, sorted(infeasible)):
            if (i, j) not in tried_cold:
                tried_cold.add((i, j))
                _solve(setup, solvers.cold, points, i, direction_name, (Start.NEIGHBOUR_COLD, results[j]["x"], None),
                       results, log)


def balanced_neighbours(x: np.ndarray, speed: np.ndarray, indices) -> list[tuple[int, int]]:
    """(point i, neighbour j) for each of the points `indices` (into x, any order) and each of its
    neighbours along x that is balanced (speed, d * v_extreme, not NaN)."""
    order = np.argsort(x)
    rank = np.empty(len(x), int)
    rank[order] = np.arange(len(x))
    return [(int(i), int(order[k])) for i in indices for k in (rank[i] - 1, rank[i] + 1)
            if 0 <= k < len(x) and not np.isnan(speed[order[k]])]


def row_starts(x: np.ndarray, speed: np.ndarray, better_neighbour: bool = True) -> list[tuple[int, int, Start]]:
    """The starts of the pass along a row, (point i, neighbour j, kind), indices into x (any order;
    speed: d * v_extreme, NaN where not balanced): at a point below its neighbours' chord from each
    neighbour ('chord'), elsewhere, if better_neighbour, from each balanced neighbour with the
    larger speed ('better_neighbour'). Below the chord or not, a neighbour that balances faster
    shows that the point's optimum may be a worse local one (docs/measurements.md)."""
    order = np.argsort(x)
    chord = set(order[below_chord(x[order], speed[order])])
    starts = []
    for i, j in balanced_neighbours(x, speed, order):
        if i in chord:
            starts.append((i, j, Start.CHORD))
        elif better_neighbour and speed[j] > speed[i]:  # False wherever a NaN is involved
            starts.append((i, j, Start.BETTER_NEIGHBOUR))
    return starts


def from_tighter(setup: Setup, solvers: RefineSolvers, points: np.ndarray, direction_name: str,
                 results: list[dict | None], tighter_rows: pd.DataFrame, tighter_trajectories: pd.DataFrame,
                 log=None) -> list[dict | None]:
    """A study's looser variant (`results` updated in place and returned): at every point where the
    tighter variant's refined result balances, its solution, which meets every constraint of this
    NLP, checked here as it is ('tighter_as_stored', not solved; on the same mesh only) and solved
    from ('tighter'). So this boundary is nowhere below the tighter one where that passes the check."""
    direction = DIRECTIONS[direction_name]
    rows = tighter_rows[(tighter_rows["direction"] == direction_name) & (tighter_rows["status"] == "balanced")]
    for row in rows.itertuples():
        i = int(np.argmin(np.hypot(points[:, 0] - row.com_x_m, points[:, 1] - row.com_y_m)))
        if np.hypot(*(points[i] - (row.com_x_m, row.com_y_m))) > 1e-9:
            continue  # not a point of this run's grid
        x0 = stored_solution(solvers.near.transcription, rows, tighter_trajectories, direction_name, points[i])
        if x0 is None:
            continue
        _solve(setup, solvers.near, points, i, direction_name, (Start.TIGHTER, x0, None), results, log)
        if Mesh.of_row(row) == solvers.near.mesh:
            candidate = stored_candidate(setup, solvers.near, points[i], direction, Start.TIGHTER_AS_STORED, x0)
            results[i] = better_result(results[i], candidate, direction)
    return results


def _solve(setup: Setup, solver: Solver, points: np.ndarray, i: int, direction_name: str, start: tuple,
           results: list[dict | None], log) -> dict:
    """Solve point i from `start` and keep the better of that and results[i] there (bsb.better_result);
    returns this start's own result."""
    direction = DIRECTIONS[direction_name]
    result = solve_point(solver, setup.pin_model, points[i], direction, [start], setup.tolerances,
                         setup.check_points_per_interval)
    if log:
        log(f"{solver.transcription.mode} {direction_name} x={points[i][0]:+.3f} from {start[0]}: {result['status']} "
            f"v={result['v_extreme_mps']:.4f} ({result['attempts'][-1]['return_status']}; {result['solve_s']:.2f} s)")
    results[i] = result if results[i] is None else better_result(results[i], result, direction)
    return result


def below_chord(x: np.ndarray, speed: np.ndarray) -> np.ndarray:
    """Indices k (x ascending) whose speed (d * v_extreme; NaN: not balanced) lies below the chord
    of both neighbours' (k - 1, k + 1, both balanced). A boundary is a maximum over trajectories and
    varies smoothly with x, so a point below its neighbours' chord is likely a worse local optimum:
    the refinement solves it again from each neighbour's solution (start 'chord')."""
    k = np.arange(1, len(x) - 1)
    chord = speed[k - 1] + (speed[k + 1] - speed[k - 1]) * (x[k] - x[k - 1]) / (x[k + 1] - x[k - 1])
    with np.errstate(invalid="ignore"):
        return k[speed[k] < chord]  # False wherever a NaN is involved
