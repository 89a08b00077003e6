"""Periodic gaits as fixed points of the step-to-step Poincare map, and what is measured on them.

The map P acts on the post-heel-strike state z = (phi, theta_1..5, phidot, thetadot_1..5) (the
stance heel is at the origin and at rest there). A gait is z* = P(z*), found by Newton's method
on P(z) - z with a finite-difference Jacobian, seeded by forward simulation from the previous
case's fixed point (continuation). The eigenvalues of that Jacobian at z* decide orbital
stability (all inside the unit circle); one is ~0 because P maps onto the heel-strike surface.
"""
from __future__ import annotations

import logging
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from exobalance.core.processes import die_with_parent
from exobalance.shaping.biped import N_Q, Biped, BipedParameters, Impedance
from exobalance.shaping.control import Shaping
from exobalance.shaping.walking import (
    SimulationOptions,
    StepFailure,
    StepResult,
    Walker,
)

REDUCED = np.r_[2:N_Q, N_Q + 2:2 * N_Q]
COORDINATES = ("x_m", "y_m", "phi_rad", "theta_a_rad", "theta_k_rad", "theta_h_rad", "theta_sk_rad", "theta_sa_rad")
JOINT_COLUMNS = ("ankle", "knee", "hip", "swing_knee", "swing_ankle")  # z: everything but the stance heel's position and velocity
log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FixedPointOptions:
    seed_steps: int = 6  # forward steps from the configured seed state before Newton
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
    attempts: list = field(default_factory=list)  # failed continuations before this result


def full_state(z: np.ndarray) -> np.ndarray:
    x = np.zeros(2 * N_Q)
    x[REDUCED] = z
    return x


def poincare(walker: Walker, z: np.ndarray, record: bool = False) -> StepResult:
    x = full_state(z)
    return walker.step(x[:N_Q], x[N_Q:], record=record)


_WORKER: Walker | None = None


def _init_worker(make_walker, parent_pid: int):
    global _WORKER
    die_with_parent(parent_pid)  # a stopped job leaves no worker running
    _WORKER = make_walker()


def _map_in_worker(task: tuple[np.ndarray, Shaping]) -> np.ndarray:
    z, shaping = task
    _WORKER.shaping = shaping
    return poincare(_WORKER, z).end[REDUCED]


class FixedPointSolver:
    """Damped Newton on P(z) - z, continued in (kappa, mu); the Jacobian's columns run in `workers` processes."""

    def __init__(self, make_walker, options: FixedPointOptions = FixedPointOptions(), workers: int = 1):
        self.make_walker, self.options, self.workers = make_walker, options, workers
        self.walker = make_walker()

    def _map(self, z, shaping: Shaping):
        self.walker.shaping = shaping
        return poincare(self.walker, z).end[REDUCED]

    def jacobian(self, z: np.ndarray, pz: np.ndarray, shaping: Shaping, pool) -> np.ndarray:
        steps = self.options.jacobian_step * np.maximum(1.0, np.abs(z))
        points = [z + h * e for h, e in zip(steps, np.eye(len(z)))]
        images = (list(pool.map(_map_in_worker, [(p, shaping) for p in points])) if pool
                  else [self._map(p, shaping) for p in points])
        return np.column_stack([(image - pz) / h for image, h in zip(images, steps)])

    def solve(self, shaping: Shaping, seed: np.ndarray, seed_shaping: Shaping = Shaping(),
              settle: bool = True) -> Gait:
        """The fixed point for `shaping`, from `seed` (on or near the orbit of `seed_shaping`; with
        `settle`, first simulated forward for seed_steps steps): Newton at every substep of the
        straight path from seed_shaping to shaping (natural-parameter continuation)."""
        z = np.array(seed, dtype=float)
        pool = ProcessPoolExecutor(self.workers, initializer=_init_worker,
                                   initargs=(self.make_walker, os.getpid())) if self.workers > 1 else None
        try:
            for _ in range(self.options.seed_steps if settle else 0):
                z = self._map(z, seed_shaping)
            for sub in self._path(seed_shaping, shaping)[:-1]:
                gait = self._newton(sub, z, pool, record=False)
                if not gait.converged:
                    return _failed(shaping, f"continuation stopped at kappa={sub.kappa:g} mu={sub.mu:g}: "
                                            f"{gait.status}", z)
                z = gait.z
            return self._newton(shaping, z, pool, record=True)
        except StepFailure as err:
            return _failed(shaping, f"failure: {err}", z)
        finally:
            if pool:
                pool.shutdown()

    def _path(self, start: Shaping, target: Shaping) -> list[Shaping]:
        substeps = max(1, int(np.ceil(_distance(start, target) / self.options.continuation_step - 1e-9)))
        return [Shaping(start.kappa + k / substeps * (target.kappa - start.kappa),
                        start.mu + k / substeps * (target.mu - start.mu)) for k in range(1, substeps + 1)]

    def _newton(self, shaping: Shaping, z: np.ndarray, pool, record: bool) -> Gait:
        pz = self._map(z, shaping)
        for iteration in range(self.options.max_iterations + 1):
            residual = float(np.abs(pz - z).max())
            log.info("kappa=%g mu=%g Newton iteration %d: max |P(z) - z| = %.3e", shaping.kappa, shaping.mu,
                     iteration, residual)
            jac = self.jacobian(z, pz, shaping, pool)
            if residual < self.options.tolerance:
                step = poincare(self.walker, z, record=True) if record else None
                return Gait(shaping, True, "converged", z, residual, iteration, np.linalg.eigvals(jac), step)
            if iteration == self.options.max_iterations:
                break
            z, pz = self._damped_step(z, pz, np.linalg.solve(jac - np.eye(len(z)), pz - z), shaping)
        return Gait(shaping, False, "not_converged", z, residual, iteration, np.linalg.eigvals(jac), None)

    def _damped_step(self, z, pz, delta, shaping: Shaping, halvings: int = 4):
        """z - delta, halving delta while the map fails there (the biped falls) or the residual grows."""
        for k in range(halvings + 1):
            candidate = z - delta / 2 ** k
            try:
                image = self._map(candidate, shaping)
            except StepFailure:
                if k == halvings:
                    raise
                continue
            if np.abs(image - candidate).max() < np.abs(pz - z).max() or k == halvings:
                return candidate, image
        raise AssertionError("unreachable")


def _failed(shaping: Shaping, status: str, z: np.ndarray) -> Gait:
    return Gait(shaping, False, status, np.full_like(z, np.nan), np.nan, 0, np.full(len(z), np.nan), None)


def _distance(a: Shaping, b: Shaping) -> float:
    return abs(a.kappa - b.kappa) + abs(a.mu - b.mu)


def solve_cases(solver: FixedPointSolver, cases: list[Shaping], seed: np.ndarray) -> list[Gait]:
    """Every case's gait, in order of distance from the passive one. Each is continued from the
    nearest converged gait so far, then from the next nearest if that fails (the first case from
    `seed`, a state on or near the passive orbit)."""
    passive = Shaping()
    solved: dict[Shaping, Gait] = {}
    for case in sorted(cases, key=lambda c: _distance(c, passive)):
        bases = sorted((g for g in solved.values() if g.converged), key=lambda g: _distance(g.shaping, case))
        starts = [(g.z, g.shaping, False) for g in bases] or [(seed, passive, True)]
        failures = []
        for start_z, start_shaping, settle in starts:
            gait = solver.solve(case, start_z, start_shaping, settle=settle)
            log.info("kappa=%g mu=%g: %s (continued from kappa=%g mu=%g)", case.kappa, case.mu, gait.status,
                     start_shaping.kappa, start_shaping.mu)
            if gait.converged:
                break
            failures.append(f"from kappa={start_shaping.kappa:g} mu={start_shaping.mu:g}: {gait.status}")
        gait.attempts = failures
        solved[case] = gait
    return [solved[c] for c in cases]


def summary_row(gait: Gait, walker: Walker, strategy: str) -> dict:
    """One row of results/shaping/gaits.parquet: how the fixed point was found and what it is."""
    row = {"strategy": strategy, "kappa": gait.shaping.kappa, "mu": gait.shaping.mu, "status": gait.status,
           "converged": gait.converged, "residual": gait.residual, "newton_iterations": gait.iterations,
           "max_abs_eigenvalue": float(np.abs(gait.eigenvalues).max()),
           "eigenvalues_abs": sorted(np.abs(gait.eigenvalues).tolist(), reverse=True),
           "orbitally_stable": bool(np.abs(gait.eigenvalues).max() < 1.0), "fixed_point": gait.z.tolist(),
           "failed_continuations": "; ".join(gait.attempts)}
    step = gait.step
    if step is None:
        return row
    s = step.samples
    length = step.com_displacement_m
    if np.min(s.min_free_shaped_eigenvalue) <= 0:
        log.warning("kappa=%g mu=%g: the shaped inertia M4~ is not positive definite along the gait (smallest "
                    "eigenvalue %.3g kg m^2)", gait.shaping.kappa, gait.shaping.mu,
                    np.min(s.min_free_shaped_eigenvalue))
    row.update({"step_period_s": step.period_s, "step_length_m": length, "step_velocity_mps": length / step.period_s,
                **{f"{name}_phase_s": duration for name, duration in step.phase_durations_s.items()},
                "min_normal_force_N": float(np.min(s.normal_force)),
                "max_matching_residual": float(np.max(s.matching_residual)),
                "min_shaped_eigenvalue": float(np.min(s.min_shaped_eigenvalue)),
                "min_free_shaped_eigenvalue": float(np.min(s.min_free_shaped_eigenvalue)),
                "shaped_inertia_positive_definite": bool(np.min(s.min_free_shaped_eigenvalue) > 0),
                "trailing_toe_lift_mps": trailing_toe_lift(walker, step.end),
                "min_midswing_clearance_m": midswing_clearance(walker, step),
                "max_printed_law_deviation_Nm": float(np.abs(np.asarray(s.printed_law_exo) - np.asarray(s.exo)).max()),
                "max_pe_law_deviation_Nm": pe_law_deviation(walker, step, gait.shaping.mu) if gait.shaping.kappa == 1.0
                else np.nan})
    return row


def trailing_toe_lift(walker: Walker, state: np.ndarray) -> float:
    """Normal velocity of the trailing (new swing) toe just after heel strike: > 0 means it leaves the ground."""
    q, qd = state[:N_Q], state[N_Q:]
    velocity = walker.biped.point_jacobian(q, "swing_toe", "heel") @ qd
    return float(walker.biped.params.ground_normal @ velocity)


def midswing_clearance(walker: Walker, step: StepResult, window=(0.2, 0.8)) -> float:
    """Lowest height of the swing heel and toe above the slope between 20 % and 80 % of the step
    (the model has no swing-foot contact before heel strike; negative = the foot passes below ground)."""
    charts = {"heel": "heel", "flat": "heel", "toe": "toe"}
    t = np.asarray(step.samples.t)
    heights = []
    for ti, q, phase in zip(t, step.samples.q, step.samples.phase):
        if window[0] * step.period_s <= ti <= window[1] * step.period_s:
            pts = walker.biped.points(q, charts[phase])
            heights += [walker.biped.height(pts[name], q[:2]) for name in ("swing_heel", "swing_toe")]
    return float(min(heights))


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
