"""Periodic gaits as fixed points of the step-to-step Poincare map, and what is measured on them.

The map P acts on the post-heel-strike state z = (phi, theta_1..5, phidot, thetadot_1..5) (the
stance heel is at the origin and at rest there). A gait is z* = P(z*), found by Newton's method
on P(z) - z with a finite-difference Jacobian, seeded by forward simulation from the previous
case's fixed point (continuation). The eigenvalues of that Jacobian at z* decide orbital
stability (all inside the unit circle); one is ~0 because P maps onto the heel-strike surface.
"""
from __future__ import annotations

import logging
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .biped import N_Q, Biped, BipedParameters, Impedance
from .shaping import Shaping
from .walking import SimulationOptions, StepFailure, StepResult, Walker

REDUCED = np.r_[2:N_Q, N_Q + 2:2 * N_Q]
COORDINATES = ("x_m", "y_m", "phi_rad", "theta_a_rad", "theta_k_rad", "theta_h_rad", "theta_sk_rad", "theta_sa_rad")
JOINT_COLUMNS = ("ankle", "knee", "hip", "swing_knee", "swing_ankle")  # z: everything but the stance heel's position and velocity
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FixedPointOptions:
    seed_steps: int = 6  # forward steps before Newton (and at each continuation substep)
    tolerance: float = 1e-8  # on max |P(z) - z|
    max_iterations: int = 8
    jacobian_step: float = 1e-6  # relative finite-difference step
    continuation_step: float = 0.1  # largest change of kappa + mu between continuation substeps


def make_walker(params: BipedParameters, impedance: Impedance, options: SimulationOptions) -> Walker:
    """A Walker from plain data (picklable arguments, so worker processes can build their own)."""
    return Walker(Biped(params), impedance, Shaping(), options)


@dataclass
class Gait:
    shaping: Shaping
    converged: bool
    status: str  # converged | not_converged | failure: <reason>
    z: np.ndarray  # fixed point (NaN when not found)
    residual: float  # max |P(z) - z|
    iterations: int
    eigenvalues: np.ndarray  # of dP/dz at z
    step: StepResult | None  # one recorded step on the orbit


def full_state(z: np.ndarray) -> np.ndarray:
    x = np.zeros(2 * N_Q)
    x[REDUCED] = z
    return x


def poincare(walker: Walker, z: np.ndarray, record: bool = False) -> StepResult:
    x = full_state(z)
    return walker.step(x[:N_Q], x[N_Q:], record=record)


_WORKER: Walker | None = None


def _init_worker(make_walker, shaping: Shaping):
    global _WORKER
    _WORKER = make_walker()
    _WORKER.shaping = shaping


def _map_in_worker(z: np.ndarray) -> np.ndarray:
    return poincare(_WORKER, z).end[REDUCED]


class FixedPointSolver:
    """Newton on P(z) - z; the Jacobian's columns run in `workers` processes."""

    def __init__(self, make_walker, options: FixedPointOptions = FixedPointOptions(), workers: int = 1):
        self.make_walker, self.options, self.workers = make_walker, options, workers
        self.walker = make_walker()

    def jacobian(self, z: np.ndarray, pz: np.ndarray, pool) -> np.ndarray:
        steps = self.options.jacobian_step * np.maximum(1.0, np.abs(z))
        points = [z + h * e for h, e in zip(steps, np.eye(len(z)))]
        images = list(pool.map(_map_in_worker, points)) if pool else [self._map(p) for p in points]
        return np.column_stack([(image - pz) / h for image, h in zip(images, steps)])

    def _map(self, z):
        return poincare(self.walker, z).end[REDUCED]

    def solve(self, shaping: Shaping, seed: np.ndarray, seed_shaping: Shaping = Shaping()) -> Gait:
        """The fixed point for `shaping`, continued from the orbit through `seed` under `seed_shaping`."""
        z = np.array(seed, dtype=float)
        pool = (ProcessPoolExecutor(self.workers, initializer=_init_worker, initargs=(self.make_walker, shaping))
                if self.workers > 1 else None)
        try:
            z = self._continue(seed_shaping, shaping, z)
            return self._newton(shaping, z, pool)
        except StepFailure as err:
            return Gait(shaping, False, f"failure: {err}", np.full_like(z, np.nan), np.nan, 0,
                        np.full(len(z), np.nan), None)
        finally:
            if pool:
                pool.shutdown()

    def _continue(self, start: Shaping, target: Shaping, z: np.ndarray) -> np.ndarray:
        """Forward steps along the straight path from `start` to `target` in (kappa, mu)."""
        distance = abs(target.kappa - start.kappa) + abs(target.mu - start.mu)
        substeps = max(1, int(np.ceil(distance / self.options.continuation_step - 1e-9)))
        for k in range(1, substeps + 1):
            f = k / substeps
            self.walker.shaping = Shaping(start.kappa + f * (target.kappa - start.kappa),
                                          start.mu + f * (target.mu - start.mu))
            for _ in range(self.options.seed_steps):
                z = self._map(z)
        return z

    def _newton(self, shaping: Shaping, z: np.ndarray, pool) -> Gait:
        self.walker.shaping = shaping
        jac = None
        for iteration in range(self.options.max_iterations + 1):
            pz = self._map(z)
            residual = float(np.abs(pz - z).max())
            log.info("kappa=%g mu=%g Newton iteration %d: max |P(z) - z| = %.3e", shaping.kappa, shaping.mu,
                     iteration, residual)
            jac = self.jacobian(z, pz, pool)
            if residual < self.options.tolerance:
                break
            if iteration == self.options.max_iterations:
                return Gait(shaping, False, "not_converged", z, residual, iteration, np.linalg.eigvals(jac), None)
            z = z - np.linalg.solve(jac - np.eye(len(z)), pz - z)
        step = poincare(self.walker, z, record=True)
        return Gait(shaping, True, "converged", z, residual, iteration, np.linalg.eigvals(jac), step)


def _distance(a: Shaping, b: Shaping) -> float:
    return abs(a.kappa - b.kappa) + abs(a.mu - b.mu)


def solve_cases(solver: FixedPointSolver, cases: list[Shaping], seed: np.ndarray) -> list[Gait]:
    """Every case's gait, in order of distance from the passive one, each continued from the nearest
    converged gait so far (the first from `seed`, a state on or near the passive orbit)."""
    passive = Shaping()
    solved: dict[Shaping, Gait] = {}
    for case in sorted(cases, key=lambda c: _distance(c, passive)):
        converged = [g for g in solved.values() if g.converged]
        base = min(converged, key=lambda g: _distance(g.shaping, case)) if converged else None
        start_z, start_shaping = (base.z, base.shaping) if base else (seed, passive)
        solved[case] = solver.solve(case, start_z, start_shaping)
        log.info("kappa=%g mu=%g: %s (continued from kappa=%g mu=%g)", case.kappa, case.mu, solved[case].status,
                 start_shaping.kappa, start_shaping.mu)
    return [solved[c] for c in cases]


def metabolic_cost(step: StepResult, total_mass: float, gravity: float, leg_length: float) -> np.ndarray:
    """Paper 002 eq. 46 per actuated joint: sum v_j^2 dt / (T (m g l)^2), trapezoidal in t."""
    t = np.asarray(step.samples.t)
    v = np.asarray(step.samples.human)
    integral = np.trapezoid(v ** 2, t, axis=0)
    return integral / (step.period_s * (total_mass * gravity * leg_length) ** 2)


def summary_row(gait: Gait, walker: Walker, strategy: str) -> dict:
    """One row of results/shaping/gaits.parquet: how the fixed point was found and what it is."""
    row = {"strategy": strategy, "kappa": gait.shaping.kappa, "mu": gait.shaping.mu, "status": gait.status,
           "converged": gait.converged, "residual": gait.residual, "newton_iterations": gait.iterations,
           "max_abs_eigenvalue": float(np.abs(gait.eigenvalues).max()),
           "eigenvalues_abs": sorted(np.abs(gait.eigenvalues).tolist(), reverse=True),
           "orbitally_stable": bool(np.abs(gait.eigenvalues).max() < 1.0), "fixed_point": gait.z.tolist()}
    step = gait.step
    if step is None:
        return row
    s = step.samples
    length = step.com_displacement_m
    row.update({"step_period_s": step.period_s, "step_length_m": length, "step_velocity_mps": length / step.period_s,
                **{f"{name}_phase_s": duration for name, duration in step.phase_durations_s.items()},
                "min_normal_force_N": float(np.min(s.normal_force)),
                "max_matching_residual": float(np.max(s.matching_residual)),
                "min_shaped_eigenvalue": float(np.min(s.min_shaped_eigenvalue)),
                "min_free_shaped_eigenvalue": float(np.min(s.min_free_shaped_eigenvalue)),
                "shaped_inertia_positive_definite": bool(np.min(s.min_free_shaped_eigenvalue) > 0),
                "trailing_toe_lift_mps": trailing_toe_lift(walker, step.end),
                "max_printed_law_deviation_Nm": float(np.abs(np.asarray(s.printed_law_exo) - np.asarray(s.exo)).max()),
                "max_pe_law_deviation_Nm": pe_law_deviation(walker, step, gait.shaping.mu) if gait.shaping.kappa == 1.0
                else np.nan})
    return row


def trailing_toe_lift(walker: Walker, state: np.ndarray) -> float:
    """Normal velocity of the trailing (new swing) toe just after heel strike: > 0 means it leaves the ground."""
    q, qd = state[:N_Q], state[N_Q:]
    velocity = walker.biped.point_jacobian(q, "swing_toe", "heel") @ qd
    return float(walker.biped.params.ground_normal @ velocity)


def pe_law_deviation(walker: Walker, step: StepResult, mu: float) -> float:
    """max |u - (1 - mu) N_joints| along the step, u from eq. 41 as printed: with kappa = 1 it must
    reduce to eq. 47's form."""
    charts = {"heel": "heel", "flat": "heel", "toe": "toe"}
    deviations = [np.abs(np.asarray(u) - (1 - mu) * walker.biped.gravity_vector(q, charts[phase])[3:]).max()
                  for q, u, phase in zip(step.samples.q, step.samples.printed_law_exo, step.samples.phase)]
    return float(max(deviations))


def orbit_frame(gait: Gait, strategy: str) -> pd.DataFrame:
    """The recorded step on the orbit: one row per sample."""
    s = gait.step.samples
    frame = pd.DataFrame({"strategy": strategy, "kappa": gait.shaping.kappa, "mu": gait.shaping.mu,
                          "t_s": s.t, "phase": s.phase, "normal_force_N": s.normal_force, "cop_m": s.cop,
                          "matching_residual": s.matching_residual})
    q, qd, v, u = (np.asarray(a) for a in (s.q, s.qd, s.human, s.exo))
    for k, name in enumerate(COORDINATES):
        frame[name] = q[:, k]
        frame[f"{name}_per_s"] = qd[:, k]
    for k, joint in enumerate(JOINT_COLUMNS):
        frame[f"human_{joint}_Nm"] = v[:, k]
        frame[f"exo_{joint}_Nm"] = u[:, k]
    return frame
