"""IPOPT on one transcribed BSB NLP: its options, the linear solver, one IPOPT instance per kind of
start, the solve call."""
from __future__ import annotations

import time

import casadi as ca
import numpy as np

from exobalance.bsb.linear_solver import LinearSolver, time_order
from exobalance.bsb.transcription import Transcription

# SX, the adaptive barrier, MUMPS's AMF ordering without MC64's permuting scaling: each chosen on
# measurements (docs/measurements.md, Adopted)
OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 500, "ipopt.tol": 1e-8,
           "ipopt.acceptable_tol": 1e-6, "ipopt.mu_strategy": "adaptive", "ipopt.mumps_pivot_order": 2,
           "ipopt.mumps_permuting_scaling": 0}
# a start with a neighbour's multipliers: the adaptive barrier from a primal-dual start too (fewer
# iterations, the same or larger values: docs/measurements.md); the monotone one stays for a retry
# whose adaptive solve fails the check (it ends further inside the margins)
WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
        "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.mu_init": 1e-4, "ipopt.mu_strategy": "adaptive"}
MONOTONE = {"ipopt.mu_strategy": "monotone"}
# the IPOPT instances of a solver, by kind of start, each over the solver's options
INSTANCES = {"cold": {}, "warm": WARM, "warm_monotone": {**WARM, **MONOTONE}}


def hard_time_limit(max_wall_time_s: float) -> float:
    """The time after which `solve.guarded_solve` kills a solve: IPOPT checks its own wall time limit
    only between iterations, so a solve stuck inside one factorization needs this one."""
    return 2.0 * max_wall_time_s + 10.0


class Solver:
    """IPOPT on `transcription` with OPTIONS updated by `options` and the linear solver's: from a
    trajectory alone (cold), from a trajectory and a neighbour's multipliers (warm), the latter with
    the monotone barrier; each IPOPT instance (INSTANCES) built on first use from the one NLP.
    hard_time_limit_s: when `solve.guarded_solve` kills a solve (default: hard_time_limit of IPOPT's
    max_wall_time)."""

    def __init__(self, transcription: Transcription, linear_solver: LinearSolver | None = None,
                 options: dict | None = None, hard_time_limit_s: float | None = None):
        self.transcription, self.mesh = transcription, transcription.mesh
        self.linear_solver = linear_solver or LinearSolver()
        self.options = {**OPTIONS, **(options or {})}
        self._linear_solver_options = self.linear_solver.ipopt_options()  # (compiles the condensed solver)
        self.hard_time_limit = (hard_time_limit(float(self.options.get("ipopt.max_wall_time", np.inf)))
                                if hard_time_limit_s is None else float(hard_time_limit_s))
        self.variable_order = time_order(self.mesh.n_control, transcription.n_u + transcription.n_wrench)
        self._instances: dict[str, ca.Function] = {}
        self._with_mumps = None

    def instance(self, kind: str) -> ca.Function:
        """The IPOPT instance for starts of `kind` (INSTANCES)."""
        if kind not in self._instances:
            t = self.transcription
            options = {**self.options, **self._linear_solver_options, **INSTANCES[kind], **t.derivatives}
            suffix = "" if kind == "cold" else f"_{kind}"
            self._instances[kind] = ca.nlpsol(f"bsb_{t.mode}{suffix}", "ipopt", t.nlp, options)
        return self._instances[kind]

    def with_mumps(self) -> "Solver":
        """The same NLP solved with MUMPS (built on first use, then kept; the same hard time limit)."""
        if self._with_mumps is None:
            self._with_mumps = Solver(self.transcription, LinearSolver("mumps"), self.options, self.hard_time_limit)
        return self._with_mumps

    def solve(self, point, direction: float, x0: np.ndarray, multipliers: tuple | None = None,
              bounds: tuple | None = None, monotone: bool = False) -> dict:
        """One IPOPT solve from x0 (and the multipliers (lam_x, lam_g) of a neighbour's solution);
        bounds: (lbg, ubg) other than the nominal ones (a retry's); monotone: a primal-dual start with
        the monotone barrier."""
        start = time.perf_counter()
        t = self.transcription
        lbg, ubg = bounds if bounds is not None else (t.lbg, t.ubg)
        args = {"x0": x0, "p": np.r_[point, direction], "lbx": t.lbx, "ubx": t.ubx, "lbg": lbg, "ubg": ubg}
        kind = "cold"
        if multipliers is not None:
            kind = "warm_monotone" if monotone else "warm"
            args.update(lam_x0=multipliers[0], lam_g0=multipliers[1])
        solver = self.instance(kind)
        self.linear_solver.before_solve(self.variable_order)
        sol = solver(**args)
        stats = solver.stats()
        return {"x": np.asarray(sol["x"]).ravel(), "multipliers": (sol["lam_x"], sol["lam_g"]),
                "v": -float(sol["f"]) * direction, "return_status": stats["return_status"],
                "success": bool(stats["success"]), "iterations": int(stats["iter_count"]),
                "solve_s": time.perf_counter() - start}
