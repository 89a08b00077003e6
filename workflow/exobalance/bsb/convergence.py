"""Discretization study of the BSB NLP: at a few grid points, v_extreme on a sequence of meshes and
horizons, each solved from the previous mesh's solution, from the sweep's solution at that point
(stage bsb, on the sweep mesh) and from the refined solution (stage bsb_refine, on the mode's
converged mesh), all projected on the new mesh, with the refinement's small monotone barrier (a
projected start is near an optimum); from the static start only where none of these exists. The
NLP is not convex: with the pipeline's own solutions among the starts, every mesh is searched at
least as well as the pipeline did. On the sweep mesh and the reported (refined) mesh the pipeline's
solution there is a solution of the study's NLP itself: there it is a candidate as it is (start
'<name>_as_stored', checked again), not a start, so that the study's value there is at least the
pipeline's (solved from, it is the pipeline's own solve again, which does not keep its optimum:
docs/measurements.md). The relative change to
the previous mesh and to the reported mesh shows whether the reported mesh is converged."""
from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from exobalance.bsb.mesh import Mesh
from exobalance.bsb.constraints import DIRECTIONS
from exobalance.bsb.results import project, solution_mesh, stored_solution
from exobalance.bsb.setup import Setup
from exobalance.bsb import starts as start_records
from exobalance.bsb.solve import better_result, solve_point, stored_candidate
from exobalance.bsb.starts import Start


def study(setup: Setup, grids: dict, solutions: dict[str, dict], points: list[dict],
          meshes: dict[str, list[Mesh]], reported: dict[str, Mesh], threshold: float,
          options: dict) -> tuple[pd.DataFrame, pd.DataFrame]:
    """One row per (study point, mesh), each mode's meshes (`meshes[mode]`) in the given order:
    v_extreme, its relative change to the previous mesh and to the mode's reported mesh
    (`within_threshold_of_reported`: below `threshold`); and the starts table of all its solves.
    solutions: start name -> mode -> (result table, trajectories table) of the pipeline's solutions
    ('sweep', 'refined'); options: IPOPT's."""
    rows, start_tables = [], []
    for mode in sorted({p["mode"] for p in points}):
        if reported[mode] not in meshes[mode]:
            raise ValueError(f"bsb.convergence.meshes must contain the reported mesh ({reported[mode].label()}, "
                             f"bsb.refine.{mode}) for {mode} contact")
        mode_points = [p for p in points if p["mode"] == mode]
        previous: dict[int, tuple] = {}
        for mesh in meshes[mode]:
            start = time.perf_counter()
            solver = setup.solver(setup.transcription(mode, mesh), **options)
            build_s = time.perf_counter() - start
            for k, spec in enumerate(mode_points):
                row, result = _solve(setup, solver, grids[mode], spec, previous, k, build_s,
                                     {name: stored[mode] for name, stored in solutions.items()})
                rows.append(row)
                start_tables.append(start_records.table("convergence", mode, spec["direction"],
                                                        [(row["com_x_m"], row["com_y_m"])], [result], mesh))
    table = pd.DataFrame(rows)
    key = ["mode", "direction", "com_x_m"]
    table["reported_mesh"] = [mesh == reported[mode].label() for mode, mesh in zip(table["mode"], table["mesh"])]
    at_reported = table[table["reported_mesh"]].set_index(key)["v_extreme_mps"]
    reference = at_reported.reindex(pd.MultiIndex.from_frame(table[key])).to_numpy()
    table["relative_change_to_reported"] = (table["v_extreme_mps"] - reference) / np.abs(reference)
    table["within_threshold_of_reported"] = table["relative_change_to_reported"].abs() < threshold
    return table, pd.concat(start_tables, ignore_index=True)


def study_point_index(com: np.ndarray, spec: dict, key: str = "bsb.convergence.points") -> int:
    """The index in `com` (the mode's grid points inside bsb.x_window_m, by row then X) of the study
    point `spec`: the grid point at its COM X on the first BSB row. A ValueError naming `key` if
    there is none (outside the window or the mode's workspace), before any NLP is built."""
    rows = np.unique(com[:, 1])
    if len(rows) == 0:
        raise ValueError(f"{key}: {spec['mode']} contact has no grid point on the BSB rows inside bsb.x_window_m, "
                         "so no study point there")
    on_row = np.flatnonzero(np.isclose(com[:, 1], rows[0], atol=1e-9))
    at = on_row[np.isclose(com[on_row, 0], spec["com_x_m"], atol=1e-9)]
    if len(at) == 0:
        raise ValueError(f"{key}: com_x_m = {spec['com_x_m']:g} is no {spec['mode']} contact grid point of the first "
                         f"BSB row Y = {rows[0]:g} m inside bsb.x_window_m: those span X = {com[on_row, 0].min():g} "
                         f"to {com[on_row, 0].max():g} m")
    return int(at[0])


def _solve(setup, solver, grid, spec, previous, k, build_s, solutions) -> tuple[dict, dict]:
    """One study point on one mesh, from the static start, the previous mesh's and the pipeline's
    solutions: its row of the study's table, and its solve_point result."""
    com, reach = grid
    transcription = solver.transcription
    i = study_point_index(com, spec)
    direction = DIRECTIONS[spec["direction"]]
    starts, stored = [], []
    if k in previous and previous[k][1] is not None:
        starts.append((Start.PREVIOUS_MESH, project(transcription, previous[k][0], previous[k][1]), None))
    for name, (rows, trajectories) in solutions.items():
        x0 = stored_solution(transcription, rows, trajectories, spec["direction"], com[i])
        if x0 is not None and solution_mesh(rows, spec["direction"], com[i]) == transcription.mesh:  # this NLP's optimum
            stored.append((Start(f"{name}_as_stored"), x0))
        elif x0 is not None:
            starts.append((Start(name), x0, None))
    if not starts and not stored:  # the small barrier suits starts near an optimum; a static start only as the last resort
        starts.append((Start.STATIC, transcription.static_start(reach[i]), None))
    result = solve_point(solver, setup.pin_model, com[i], direction, starts, setup.tolerances,
                         setup.check_points_per_interval) if starts else None
    for name, x in stored:
        candidate = stored_candidate(setup, solver, com[i], direction, name, x)
        result = candidate if result is None else better_result(result, candidate, direction)
    v_before = previous[k][2] if k in previous else np.nan
    previous[k] = (transcription, result["x"] if result["status"] == "balanced" else None, result["v_extreme_mps"])
    change = (result["v_extreme_mps"] - v_before) / abs(v_before) if np.isfinite(v_before) else np.nan
    mesh = transcription.mesh
    logging.info("%s %s x=%+.3f %s: %s v=%.4f (change %.4f)", transcription.mode, spec["direction"], com[i][0],
                 mesh.label(), result["status"], result["v_extreme_mps"], change)
    check = result["check"] or {}
    return {"mode": transcription.mode, "direction": spec["direction"], "com_x_m": com[i][0], "com_y_m": com[i][1],
            "mesh": mesh.label(), "horizon_s": mesh.horizon, "intervals": mesh.intervals,
            "points_per_interval": mesh.points_per_interval, "grading": mesh.grading,
            "status": result["status"], "v_extreme_mps": result["v_extreme_mps"], "best_start": result["best_start"],
            "relative_change": change,
            "max_violation": check.get("max_violation", np.nan), "iterations": result["iterations"],
            "solve_s": result["solve_s"], "build_s": build_s}, result
