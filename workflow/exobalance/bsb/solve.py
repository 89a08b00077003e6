"""Solving one grid point: each start in a forked process that dies with its job and is killed
at a hard time limit, each solution checked independently, the best checked one kept.
"""
from __future__ import annotations

import multiprocessing
import os
import time
from typing import TYPE_CHECKING

import numpy as np

from exobalance.bsb.check import check
from exobalance.core.processes import die_with_parent
from exobalance.bsb.starts import Start, record

if TYPE_CHECKING:
    from exobalance.bsb.setup import Setup
    from exobalance.bsb.solver import Solver

INFEASIBLE = ("Infeasible_Problem_Detected",)
# IPOPT's statuses of a breakdown in its step computation, where another linear solver may go on
BREAKDOWNS = ("Error_In_Step_Computation", "Restoration_Failed", "Invalid_Number_Detected", "Internal_Error")


def _solve_in_child(solver: Solver, connection, args, parent_pid: int) -> None:
    die_with_parent(parent_pid)
    try:
        result = solver.solve(*args)
        result["multipliers"] = tuple(np.asarray(m).ravel() for m in result["multipliers"])
        connection.send(result)
    except Exception as err:  # sent to the parent, which records it as this start's failure
        connection.send(err)
    finally:
        connection.close()


def guarded_solve(solver: Solver, *args) -> dict:
    """solver.solve(*args) in a forked child process (it inherits the built NLP), killed after
    `solver.hard_time_limit` seconds: a solve that hangs inside the linear algebra (where IPOPT's
    own time limit is never checked) or kills its process fails this start only. An exception
    in the solve is raised here; a timeout or a dead child raise RuntimeError."""
    if not np.isfinite(solver.hard_time_limit):
        return solver.solve(*args)
    context = multiprocessing.get_context("fork")
    receiver, sender = context.Pipe(duplex=False)
    child = context.Process(target=_solve_in_child, args=(solver, sender, args, os.getpid()), daemon=True)
    start = time.perf_counter()
    child.start()
    sender.close()
    try:
        if not receiver.poll(solver.hard_time_limit):
            raise RuntimeError(f"hard time limit: no result after {solver.hard_time_limit:g} s")
        try:
            result = receiver.recv()
        except EOFError:
            child.join(5.0)
            raise RuntimeError(f"the solve's process died (exit code {child.exitcode})") from None
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receiver.close()
    if isinstance(result, Exception):
        raise result
    result["solve_s"] = time.perf_counter() - start
    return result


def solve_point(solver: Solver, pin_model, point, direction: float, starts: list[tuple],
                tolerances, check_points_per_interval: int) -> dict:
    """Solve from each start (kind, x0, multipliers or None) and keep the best solution that
    passes the independent check. If the best optimum fails the check (between the collocation
    points), it is solved again from itself with larger margins in the knot intervals where it
    failed (Start.RETRY, `retry`); if no solution passes and a start broke down in the condensed
    KKT solver (BREAKDOWNS), that start is solved once more by the same NLP with MUMPS
    (Start.MUMPS), so that no point is lost to the faster solver. `attempts`: every start's
    record (starts.record), in order.

    status: 'balanced' (a checked solution), 'no_balanced_state' (IPOPT reports the problem locally
    infeasible from every start), or 'solver_failure' (anything else: iteration or time limit,
    restoration failure, a solution that fails the check)."""
    attempts = []

    def attempt(name, x0, multipliers, bounds=None, nlp=solver, monotone=False):
        start = time.perf_counter()
        try:
            result = guarded_solve(nlp, point, direction, x0, multipliers, bounds, monotone)
        except Exception as err:  # a crashing or hanging solve is a failure of this start, not of the run
            attempts.append({"start": name, "return_status": f"error: {err}"[:200], "iterations": 0,
                             "solve_s": time.perf_counter() - start, "v": np.nan})
            return
        result["start"], result["bounds"] = name, bounds
        attempts.append(result)
        if result["success"]:
            result["check"] = check(nlp.transcription, pin_model, result["x"], point, check_points_per_interval, tolerances)

    for name, x0, multipliers in starts:
        attempt(name, x0, multipliers)
    optimum = max((a for a in attempts if "check" in a), key=lambda a: a["v"] * direction, default=None)
    if solver.transcription.retry_margins is not None and optimum is not None and not _passes(optimum):
        retry(solver, optimum, tolerances, attempt, attempts)
    passed = [a for a in attempts if _passes(a)]
    broken = [x0 for (_, x0, _), a in zip(starts, attempts) if a["return_status"] in BREAKDOWNS]
    if not passed and broken and solver.linear_solver.name == "condensed":
        attempt(Start.MUMPS, broken[0], None, nlp=solver.with_mumps())
        passed = [a for a in attempts[-1:] if _passes(a)]
    best = max(passed, key=lambda a: a["v"] * direction, default=None)
    work = {"starts": len(attempts), "iterations": sum(a["iterations"] for a in attempts),
              "solve_s": sum(a["solve_s"] for a in attempts),
              "attempts": [record(a) for a in attempts]}
    if best is not None:
        return {**work, "status": "balanced", "v_extreme_mps": best["v"], "best_start": best["start"],
                "x": best["x"], "multipliers": best["multipliers"], "bounds": best["bounds"], "check": best["check"],
                "limit_sensitivity": solver.transcription.limit_sensitivities(best["x"], best["multipliers"][1],
                                                                              direction)}
    infeasible = all(a["return_status"] in INFEASIBLE for a in attempts)
    checked = [a for a in attempts if "check" in a]
    closest = min(checked, key=lambda a: a["check"]["max_violation"]) if checked else None
    return {**work, "status": "no_balanced_state" if infeasible else "solver_failure", "v_extreme_mps": np.nan,
            "best_start": closest["start"] if closest else "", "x": closest["x"] if closest else None,
            "check": closest["check"] if closest else None}


LOCAL_RETRY_ROUNDS = 2


def retry(solver: Solver, optimum: dict, tolerances, attempt, attempts: list) -> None:
    """Solve a point's optimum that failed the check again from itself (with its multipliers),
    first inside larger margins only in the knot intervals where it failed: as many tolerances
    more as its violation there, the margin that would just make up for the overshoot between the
    points were it unchanged (Transcription.local_retry_bounds); if that solution fails too, from it
    with its own violations added, at most LOCAL_RETRY_ROUNDS times. Violations between the
    collocation points are local, so margins raised only there keep the optimum
    (docs/measurements.md#local-retry-margins). Last, if no
    local round passed, inside the retry margins everywhere (Transcription.retry_bounds), from the
    optimum. Every round is start 'retry'; one whose adaptive barrier solve returns no solution is
    solved again with the monotone barrier ('retry_monotone'). `attempt`, `attempts`: solve_point's."""

    def solved(x0: dict, bounds) -> bool:  # a round from x0's solution; True: its solution passed
        attempt(Start.RETRY, x0["x"], x0["multipliers"], bounds)
        if "check" not in attempts[-1]:
            attempt(Start.RETRY_MONOTONE, x0["x"], x0["multipliers"], bounds, monotone=True)
        return _passes(attempts[-1])

    extra, latest = np.zeros(solver.mesh.intervals), optimum
    for _ in range(LOCAL_RETRY_ROUNDS):
        violation = latest["check"]["interval_violation"]
        extra = extra + np.where(violation > 1.0, violation, 0.0)
        if solved(latest, solver.transcription.local_retry_bounds(extra, tolerances)):
            return
        if "check" not in attempts[-1]:
            break
        latest = attempts[-1]
    solved(optimum, solver.transcription.retry_bounds)


def _passes(attempt: dict) -> bool:
    """A solution whose largest check violation is within its tolerance."""
    return "check" in attempt and attempt["check"]["max_violation"] <= 1.0


def better_result(a: dict, b: dict, direction: float) -> dict:
    """The better of two results for one point (a balanced one with the larger d * v), with the
    work of both."""
    work = {k: a[k] + b[k] for k in ("starts", "iterations", "solve_s")}
    work["attempts"] = a["attempts"] + b["attempts"]
    balanced = [r for r in (a, b) if r["status"] == "balanced"]
    if balanced:
        return {**max(balanced, key=lambda r: r["v_extreme_mps"] * direction), **work}
    status = "no_balanced_state" if a["status"] == b["status"] == "no_balanced_state" else "solver_failure"
    return {**b, **work, "status": status}


def stored_candidate(setup: Setup, solver: Solver, point, direction: float, name: str, x: np.ndarray) -> dict:
    """A stored solution x of `solver` itself as a bsb.solve_point result, not solved again:
    'balanced' if it passes the independent check (its v from the NLP's objective), else a
    solver failure; no IPOPT iterations (its seconds are the check's)."""
    start = time.perf_counter()
    t = solver.transcription
    result_check = check(t, setup.pin_model, x, point, setup.check_points_per_interval, setup.tolerances)
    v = -float(t.boundary(x, np.r_[point, direction])[0]) * direction  # the objective: -d * COM X velocity
    balanced = result_check["max_violation"] <= 1.0
    seconds = time.perf_counter() - start
    attempt = record({"start": name, "return_status": "not_solved", "iterations": 0, "v": v, "check": result_check,
                      "solve_s": seconds})
    return {"status": "balanced" if balanced else "solver_failure", "v_extreme_mps": v if balanced else np.nan,
            "best_start": name, "x": x, "multipliers": None, "limit_sensitivity": {}, "check": result_check, "starts": 1,
            "iterations": 0, "solve_s": seconds, "attempts": [attempt]}
