"""The starts of the BSB solves: the kinds of start, and one record per start (the rows of each
solving stage's starts table)."""
from __future__ import annotations

import enum

import numpy as np
import pandas as pd


class Start(enum.StrEnum):
    """What a solve starts from."""
    STATIC = "static"  # the trajectory that stays at a configuration reaching the point
    NEIGHBOUR = "neighbour"  # a neighbouring grid point's solution (in the sweep with its multipliers)
    RETRY = "retry"  # the point's best optimum again, inside larger margins where it failed the check (solve.retry)
    RETRY_MONOTONE = "retry_monotone"  # a retry again with the monotone barrier (the adaptive one returned no solution)
    MUMPS = "mumps"  # a start whose condensed KKT solve broke down, again with MUMPS (nothing passed the check)
    SWEEP = "sweep"  # the sweep's solution at the point, projected on the converged mesh
    REST = "rest"  # the trajectory that stays where the sweep's solution comes to rest
    CHORD = "chord"  # a neighbour's refined solution, at a point below its neighbours' chord
    BETTER_NEIGHBOUR = "better_neighbour"  # a neighbour's refined solution, where that neighbour's value is better
    NEIGHBOUR_COLD = "neighbour_cold"  # a neighbour's refined solution without its multipliers, the cold barrier
    PREVIOUS_MESH = "previous_mesh"  # convergence study: the previous mesh's solution, projected
    REFINED = "refined"  # convergence study: the refined solution, projected
    SWEEP_AS_STORED = "sweep_as_stored"  # convergence study: the stored solution itself, checked, not solved
    REFINED_AS_STORED = "refined_as_stored"
    TIGHTER = "tighter"  # study: a tighter variant's certified solution at the point
    TIGHTER_AS_STORED = "tighter_as_stored"  # study: that solution itself, checked on this NLP, not solved


COLUMNS = ["level", "mode", "direction", "com_x_m", "com_y_m", "intervals", "points_per_interval", "order", "start",
           "return_status", "iterations", "v_mps", "max_violation", "solve_s", "passed", "best"]


def record(attempt: dict) -> dict:
    """One start's record: its kind, IPOPT's status and iterations, the value v (m/s) and largest
    check violation of its solution (nan where IPOPT returned none), seconds, and whether the
    solution passed the check."""
    check = attempt.get("check")
    v, violation = (float(attempt["v"]), float(check["max_violation"])) if check else (np.nan, np.nan)
    return {"start": str(attempt["start"]), "return_status": attempt["return_status"],
            "iterations": int(attempt["iterations"]), "v_mps": v, "max_violation": violation,
            "solve_s": float(attempt["solve_s"]), "passed": bool(violation <= 1.0)}


def table(level: str, mode: str, direction: str, points, results: list, meshes) -> pd.DataFrame:
    """One row per start of each result (bsb.solve.solve_point's, None: not solved) at `points`,
    solved on `meshes` (one per point, or one for all): COLUMNS. best marks the start the point's
    value came from (balanced points only)."""
    meshes = meshes if isinstance(meshes, list) else [meshes] * len(points)
    sign = 1.0 if direction == "forward" else -1.0
    rows = []
    for point, result, mesh in zip(points, results, meshes):
        if result is None:
            continue
        point_rows = [{"level": level, "mode": mode, "direction": direction, "com_x_m": float(point[0]),
                       "com_y_m": float(point[1]), "intervals": mesh.intervals,
                       "points_per_interval": mesh.points_per_interval, "order": order, **attempt, "best": False}
                      for order, attempt in enumerate(result["attempts"])]
        candidates = [r for r in point_rows if r["passed"] and r["start"] == result["best_start"]]
        if result["status"] == "balanced" and candidates:
            max(candidates, key=lambda r: sign * r["v_mps"])["best"] = True
        rows += point_rows
    return pd.DataFrame(rows, columns=COLUMNS)


def attempts(starts: pd.DataFrame) -> list[dict]:
    """The records of one point's rows of a starts table, in their order (read back)."""
    fields = ["start", "return_status", "iterations", "v_mps", "max_violation", "solve_s", "passed"]
    return starts.sort_values("order")[fields].to_dict("records")
