"""One step of the biped walking down the slope, the step-to-step Poincare map and its fixed point.

A step starts just after heel strike (heel chart, stance heel at the origin) and runs through
the phases of paper 002 Figure 11 (docs/energy_shaping.md):
heel contact (c = 2) -> foot slap when phi reaches gamma (inelastic impact under the flat-foot
constraint) -> flat foot (c = 3) -> toe contact (c = 2, toe chart) when the centre of pressure
reaches the toe -> swing heel strike (inelastic impact with the new heel constraint only) ->
legs relabelled; the trailing toe leaves the ground at once.
Human impedance (eq. 45) acts on all five joints in every phase; the exoskeleton adds the
energy-shaping law of eq. 41.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from exobalance.core import codegen
from exobalance.shaping.biped import N_Q, Biped, Impedance
from exobalance.shaping.control import B, Shaping, diagnostics, exoskeleton_torque


@dataclass(frozen=True)
class Phase:
    name: str
    chart: str
    n_constraints: int


HEEL = Phase("heel", "heel", 2)
FLAT = Phase("flat", "heel", 3)
TOE = Phase("toe", "toe", 2)
PHASES = (HEEL, FLAT, TOE)


@dataclass(frozen=True)
class SimulationOptions:
    rtol: float = 1e-10
    atol: float = 1e-10
    max_phase_s: float = 2.0  # a phase that lasts longer is a failure
    min_hip_height_m: float = 0.4  # the biped has fallen below this
    samples_per_second: float = 500.0  # stored trajectory samples (dense output)


class StepFailure(RuntimeError):
    """The biped fell, a contact pulled on the ground, or a phase did not end."""


@dataclass
class Sample:
    """Trajectory samples of one step, in the step's frame (stance heel at the origin)."""
    t: list = field(default_factory=list)
    phase: list = field(default_factory=list)
    q: list = field(default_factory=list)
    qd: list = field(default_factory=list)
    human: list = field(default_factory=list)
    exo: list = field(default_factory=list)
    normal_force: list = field(default_factory=list)
    cop: list = field(default_factory=list)
    matching_residual: list = field(default_factory=list)
    min_shaped_eigenvalue: list = field(default_factory=list)
    min_free_shaped_eigenvalue: list = field(default_factory=list)
    printed_law_exo: list = field(default_factory=list)


@dataclass
class StepResult:
    start: np.ndarray  # post-heel-strike state (q, qd) at the step start
    end: np.ndarray  # the next post-heel-strike state (relabelled)
    period_s: float
    phase_durations_s: dict
    com_displacement_m: float
    samples: Sample
    impulses: dict


def closed_loop_function(biped: Biped, impedance: Impedance, phase: Phase) -> ca.Function:
    """(x = (q, qd), kappa, mu) -> (xdot, contact multipliers, human torque v, exoskeleton torque u)
    in one phase: the constrained dynamics M qdd + C qd + N + A' lambda = B (v + u), A = [I_c 0]."""
    x, kappa, mu = ca.SX.sym("x", 2 * N_Q), ca.SX.sym("kappa"), ca.SX.sym("mu")
    q, qd = x[:N_Q], x[N_Q:]
    f = biped.functions[phase.chart]
    mass_matrix, bias, gravity = f["mass_matrix"](q), f["bias"](q, qd), f["gravity"](q)
    human = -ca.DM(impedance.stiffness) * (q[3:] - ca.DM(impedance.equilibrium)) - ca.DM(impedance.damping) * qd[3:]
    exo = exoskeleton_torque(mass_matrix, bias - gravity, gravity, biped.joint_rotational_inertia,
                             phase.n_constraints, kappa, mu)
    tau = ca.DM(B) @ (human + exo)
    c = phase.n_constraints
    qdd_free = ca.solve(mass_matrix[c:, c:], tau[c:] - bias[c:])
    qdd = ca.vertcat(ca.DM.zeros(c), qdd_free)
    multipliers = tau[:c] - bias[:c] - mass_matrix[:c, c:] @ qdd_free  # M qdd + h + A' lambda = tau
    return ca.Function(f"closed_loop_{phase.name}", [x, kappa, mu], [ca.vertcat(qd, qdd), multipliers, human, exo],
                       ["x", "kappa", "mu"], ["xdot", "multipliers", "human", "exo"], {"cse": True})


def state_rate_function(closed_loop: ca.Function, phase: Phase) -> ca.Function:
    """(x, kappa, mu) -> xdot of a phase's closed loop alone: what the ODE solver calls."""
    x, kappa, mu = ca.SX.sym("x", 2 * N_Q), ca.SX.sym("kappa"), ca.SX.sym("mu")
    return ca.Function(f"state_rate_{phase.name}", [x, kappa, mu], [ca.densify(closed_loop(x, kappa, mu)[0])],
                       {"cse": True})


class BufferedCall:
    """Repeated calls of a Function of dense vector inputs and one dense output through CasADi's
    function buffer, without Function.__call__'s argument and result conversions, which dominate a
    small function (an ODE solver calls the walker's closed loop some 10,000 times a step)."""

    def __init__(self, function: ca.Function):
        if function.n_out() != 1 or not function.sparsity_out(0).is_dense():
            raise ValueError(f"{function.name()}: a buffered call needs one dense output")
        self._inputs = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._output = np.zeros(function.nnz_out(0))
        self._buffer, self._evaluate = function.buffer()
        for i, array in enumerate(self._inputs):
            self._buffer.set_arg(i, memoryview(array))
        self._buffer.set_res(0, memoryview(self._output))

    def __call__(self, *args) -> np.ndarray:
        for array, value in zip(self._inputs, args):
            array[:] = value
        self._evaluate()
        return self._output.copy()  # a new array: callers such as an ODE solver keep it


class Walker:
    """The biped with human impedance and an energy-shaping exoskeleton; `shaping` may be changed
    between steps (the compiled dynamics take kappa and mu as inputs)."""

    def __init__(self, biped: Biped, impedance: Impedance, shaping: Shaping = Shaping(),
                 options: SimulationOptions = SimulationOptions()):
        self.biped, self.impedance, self.shaping, self.options = biped, impedance, shaping, options
        self.joint_inertia = biped.joint_rotational_inertia
        # compiled (the same arithmetic: the steps are bit for bit those of CasADi's own evaluation),
        # the state rate called through a buffer: a step 2.xx times faster
        loops = {phase.name: closed_loop_function(biped, impedance, phase) for phase in PHASES}
        rates = [state_rate_function(loops[phase.name], phase) for phase in PHASES]
        compiled = codegen.compile_functions([*loops.values(), *rates], "walker")
        self.closed_loop = {name: compiled[loop.name()] for name, loop in loops.items()}
        self._state_rate = {phase.name: BufferedCall(compiled[rate.name()]) for phase, rate in zip(PHASES, rates)}

    # --- dynamics -----------------------------------------------------------------------------
    def evaluate(self, q, qd, phase: Phase) -> dict:
        """State derivative, contact multipliers and inputs at one state."""
        xdot, multipliers, human, exo = self.closed_loop[phase.name](np.concatenate([q, qd]), self.shaping.kappa,
                                                                     self.shaping.mu)
        return {"xdot": np.asarray(xdot).ravel(), "multipliers": np.asarray(multipliers).ravel(),
                "human": np.asarray(human).ravel(), "exo": np.asarray(exo).ravel()}

    def diagnostics(self, q, qd, phase: Phase):
        chart = phase.chart
        gravity = self.biped.gravity_vector(q, chart)
        return diagnostics(self.biped.mass_matrix(q, chart), self.biped.bias(q, qd, chart) - gravity, gravity,
                           self.joint_inertia, phase.n_constraints, self.shaping)

    def ground_reaction(self, multipliers: np.ndarray, q) -> tuple[float, float, float]:
        """(normal force, tangential force, COP distance from the heel along the sole) at the stance foot.

        The ground's force on the foot is -lambda[0:2]; in the flat-foot phase -lambda[2] is its
        moment about the heel (the root), so the COP sits where that moment vanishes."""
        p = self.biped.params
        force = -multipliers[:2]
        normal = float(p.ground_normal @ force)
        tangential = float(p.walking_direction @ force)
        cop = float(multipliers[2] / normal) if len(multipliers) == 3 else float("nan")
        return normal, tangential, cop

    def _rhs(self, phase: Phase):
        state_rate, kappa, mu = self._state_rate[phase.name], self.shaping.kappa, self.shaping.mu

        def rhs(_t, x):
            return state_rate(x, kappa, mu)
        return rhs

    # --- events -------------------------------------------------------------------------------
    def _events(self, phase: Phase):
        p = self.biped.params
        opts = self.options

        def fallen(_t, x):
            q = x[:N_Q]
            return self.biped.height(self.biped.points(q, phase.chart)["hip"], q[:2]) - opts.min_hip_height_m
        fallen.terminal, fallen.direction = True, -1

        if phase is HEEL:
            def end(_t, x):
                return x[2] - p.slope  # foot slap when phi reaches gamma
            end.direction = 1
        elif phase is FLAT:
            def end(_t, x):
                q, qd = x[:N_Q], x[N_Q:]
                normal, _, cop = self.ground_reaction(self.evaluate(q, qd, phase)["multipliers"], q)
                return cop - p.foot_length  # the COP reaches the toe
            end.direction = 1
        else:
            def end(_t, x):
                q = x[:N_Q]
                pts = self.biped.points(q, "toe")
                ahead = p.walking_direction @ (pts["swing_heel"] - pts["toe"]) > 0
                return self.biped.height(pts["swing_heel"], q[:2]) if ahead else 1.0
            end.direction = -1
        end.terminal = True
        return [end, fallen]

    # --- one step -----------------------------------------------------------------------------
    def step(self, q0, qd0, record: bool = False) -> StepResult:
        """Simulate one step from the post-heel-strike state (q0, qd0) to the next one."""
        q, qd = np.array(q0, dtype=float), np.array(qd0, dtype=float)
        com0, _ = self.biped.com(q, qd, "heel")
        samples = Sample()
        durations, impulses, t0 = {}, {}, 0.0
        phases = PHASES if q[2] < self.biped.params.slope else PHASES[1:]
        for phase in phases:
            if phase is FLAT:
                qd, impulses["foot_slap"] = self.biped.impact(self.biped.mass_matrix(q, "heel"),
                                                              np.eye(N_Q)[:3], qd)
            if phase is TOE:
                q = self.biped.to_toe_chart(q)
            sol = self._integrate(phase, q, qd, t0)
            if record:
                self._record(samples, sol, phase, t0)
            durations[phase.name] = sol.t[-1] - t0
            t0 = sol.t[-1]
            q, qd = sol.y[:N_Q, -1].copy(), sol.y[N_Q:, -1].copy()
        com_end, _ = self.biped.com(q, qd, "toe")
        qd, impulses["heel_strike"] = self.biped.impact(self.biped.mass_matrix(q, "toe"),
                                                        self.biped.point_jacobian(q, "swing_heel", "toe"), qd)
        new_q, new_qd = self.biped.relabel(q, qd, "toe")
        displacement = float(np.linalg.norm(com_end - com0))
        return StepResult(np.concatenate([q0, qd0]), np.concatenate([new_q, new_qd]), t0, durations,
                          displacement, samples, impulses)

    def _integrate(self, phase: Phase, q, qd, t0: float):
        events = self._events(phase)
        sol = solve_ivp(self._rhs(phase), (t0, t0 + self.options.max_phase_s), np.concatenate([q, qd]),
                        method="DOP853", rtol=self.options.rtol, atol=self.options.atol, events=events,
                        dense_output=True)
        if not sol.success:
            raise StepFailure(f"{phase.name} phase: integration failed ({sol.message})")
        if sol.t_events[1].size:
            raise StepFailure(f"{phase.name} phase: the biped fell (hip below {self.options.min_hip_height_m} m)")
        if not sol.t_events[0].size:
            raise StepFailure(f"{phase.name} phase did not end within {self.options.max_phase_s} s")
        sol.t[-1] = sol.t_events[0][0]
        sol.y[:, -1] = sol.y_events[0][0]
        return sol

    def _record(self, samples: Sample, sol, phase: Phase, t0: float):
        t_end = sol.t[-1]
        n = max(2, int(np.ceil((t_end - t0) * self.options.samples_per_second)) + 1)
        for t in np.linspace(t0, t_end, n):
            x = sol.sol(t)
            q, qd = x[:N_Q], x[N_Q:]
            ev = self.evaluate(q, qd, phase)
            normal, _, cop = self.ground_reaction(ev["multipliers"], q)
            samples.t.append(t)
            samples.phase.append(phase.name)
            samples.q.append(q)
            samples.qd.append(qd)
            samples.human.append(ev["human"])
            samples.exo.append(ev["exo"])
            samples.normal_force.append(normal)
            samples.cop.append(cop)
            diag = self.diagnostics(q, qd, phase)
            samples.matching_residual.append(diag.matching_residual)
            samples.min_shaped_eigenvalue.append(diag.min_shaped_eigenvalue)
            samples.min_free_shaped_eigenvalue.append(diag.min_free_shaped_eigenvalue)
            samples.printed_law_exo.append(diag.printed_law_torque)
