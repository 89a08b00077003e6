"""The physics of the BSB NLP (paper 000, constraints I-IV) for one contact mode, at one collocation
point and at the horizon's ends, as functions of the local state z = (u, u', u'', trailing wrench):
the mode's independent coordinates u and their derivatives, lifted to the six DH angles q.

  I   the combined torque-velocity limits (eqs. 9, 12, 13, passive human torque included) and the
      DH joint limits;
  II  contact kinematics (single: leading foot fixed, every body point above the ground; double:
      also the trailing foot pinned at its metatarsal point, heel-up pitch in range);
  III unilateral normal force, friction cone and centre of pressure within the contact (a + b at
      the leading foot, c at the trailing toe patch);
  IV  COM(q(0)) = r*, contacts kept for the whole horizon, static equilibrium at t_f
      (zero joint velocities and accelerations).
Torques and the leading foot's wrench come from the chain's inverse dynamics. The objective is
-d * COM X velocity at t = 0 (d: +1 forward, -1 backward). `transcription` puts these onto a mesh.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from exobalance.mina.actuator import DHJoint
from exobalance.mina.chain import PlanarChain
from exobalance.mina.workspace import ContactGeometry, ContactKinematics, heel_up_angle

DIRECTIONS = {"forward": 1.0, "backward": -1.0}


@dataclass(frozen=True)
class ContactLimits:
    friction: float  # Coulomb coefficient at both feet
    heel_a: float  # m, leading foot sole behind the ankle projection
    toe_b: float  # m, ... in front of it
    patch_c: float  # m, trailing toe patch length, in front of the metatarsal point


@dataclass(frozen=True)
class Margins:
    """How far inside each limit the constraints are imposed at the collocation points (units of
    bsb_check.Tolerances); zero: exactly at the limits."""
    actuator_fraction: float = 0.0
    angle_rad: float = 0.0
    force_N: float = 0.0
    moment_Nm: float = 0.0
    length_m: float = 0.0

    @classmethod
    def of(cls, tolerances, fraction: float) -> "Margins":
        return cls(*(fraction * getattr(tolerances, f) for f in cls.__dataclass_fields__))


@dataclass(frozen=True)
class Robot:
    """What the NLP constrains: the planar chain, its DH joints with their actuator model, the feet."""
    chain: PlanarChain
    joints: list[DHJoint]
    actuator: object  # the joint actuator model (actuator.joint_actuator)
    geometry: ContactGeometry
    limits: ContactLimits


def _wrapped(angle):
    """The angle in (-pi, pi], smoothly (every DH joint range lies inside it)."""
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def closed_chain(chain: PlanarChain, geometry: ContactGeometry) -> ca.Function:
    """Double contact: the configuration q (6) as a function of the independent coordinates
    u = (theta_2, theta_3, theta_4, heel-up pitch of the trailing foot): the trailing foot pinned at
    its metatarsal point, the left leg by two-link inverse kinematics on the knee branch of the
    workspace configurations (workspace.close_double_loop, branch +1)."""
    u = ca.SX.sym("u", 4)
    ang7 = -np.pi / 2 - u[3]
    x7, y7 = ca.vertcat(ca.cos(ang7), ca.sin(ang7)), ca.vertcat(-ca.sin(ang7), ca.cos(ang7))
    ankle = ca.DM([geometry.metatarsal_x, 0.0]) - geometry.metatarsal_local[1] * y7 - chain.params.lengths[6] * x7
    positions, angles = chain.frames(ca.vertcat(u[:3], ca.DM.zeros(3)))
    hip, ang4 = positions[:, 3], angles[3]
    L5, L6 = chain.params.lengths[4:6]
    d = ankle - hip
    dist = ca.norm_2(d)
    ang5 = ca.atan2(d[1], d[0]) + ca.acos((L5 ** 2 + dist ** 2 - L6 ** 2) / (2 * L5 * dist))
    knee = hip + L5 * ca.vertcat(ca.cos(ang5), ca.sin(ang5))
    ang6 = ca.atan2(ankle[1] - knee[1], ankle[0] - knee[0])
    q = ca.vertcat(u[:3], _wrapped(ang5 - ang4), _wrapped(ang6 - ang5), _wrapped(ang7 - ang6))
    return ca.Function("closed_chain", [u], [q])


def limit_names(joints: list[DHJoint], actuator, mode: str) -> list[str]:
    """The limits of an NLP that limit_scales and limit_sensitivities name: each joint's actuator
    torque and speed limit (if the actuator has limits), the friction coefficient (both feet), the
    leading foot's COP limits behind (heel) and ahead of the ankle (toe) and in double contact the
    trailing toe patch's length."""
    names = []
    if actuator.usage(0.0, 0.0, 0.0):
        names += [f"{kind}_{j.name}" for kind in ("torque", "speed") for j in joints]
    names += ["friction", "heel_cop", "toe_cop"]
    return names + (["trailing_patch_cop"] if mode == "double" else [])


def _divided(value, factor):
    """value / factor, and value itself for a factor of exactly 1 (the nominal NLP keeps its graph)."""
    return value if isinstance(factor, float) and factor == 1.0 else value / factor



class ModeConstraints:
    """Constraints I-IV of one contact mode as functions of one collocation point's local state
    z = (u, u', u'', trailing wrench): u the mode's independent coordinates (the six DH angles in
    single contact; theta_2..4 and the trailing foot's heel-up pitch in double contact, where
    `closed_chain` gives the rest), the wrench the trailing foot's (double contact only).
    limit_scales: each limit of limit_names times its factor (default 1)."""

    def __init__(self, robot: Robot, mode: str, limit_scales: dict | None = None):
        self.robot, self.mode, self.double = robot, mode, mode == "double"
        self.chain, self.joints, self.actuator = robot.chain, robot.joints, robot.actuator
        self.geometry, self.limits = robot.geometry, robot.limits
        self.contact = ContactKinematics(robot.chain, robot.geometry, mode)
        self.limit_names = limit_names(robot.joints, robot.actuator, mode)
        unknown = sorted(set(limit_scales or {}) - set(self.limit_names))
        if unknown:
            raise ValueError(f"limit_scales: unknown limits {unknown} (known: {self.limit_names})")
        self.limit_scales = {name: float((limit_scales or {}).get(name, 1.0)) for name in self.limit_names}
        self.weight = robot.chain.params.weight
        self.n_u, self.n_wrench = (4, 3) if self.double else (6, 0)
        self.n_z = 3 * self.n_u + self.n_wrench
        self.lift = self._lift()

    def split(self, z):
        """(u, u', u'', trailing wrench) of a point's z (the wrench is zero in single contact)."""
        n_u = self.n_u
        w = z[3 * n_u:] if self.double else ca.DM.zeros(3)
        return z[:n_u], z[n_u:2 * n_u], z[2 * n_u:3 * n_u], w

    def objective_and_boundary(self, z_start, z_end, p):
        """(-d * COM X velocity at t = 0; COM(q(0)) - r* and the rates of u at t_f (zero rates of u,
        hence of q), all = 0) from z at the horizon's ends; p = (r*, d)."""
        u0, ud0, udd0, _ = self.split(z_start)
        _, ud_end, udd_end, _ = self.split(z_end)
        q0, qd0, _ = self.lift(u0, ud0, udd0)
        objective = -p[2] * self.chain.com_velocity(q0, qd0)[0]
        return objective, ca.vertcat(self.chain.com(q0) - p[:2], ud_end, udd_end)

    def _lift(self) -> ca.Function:
        """(u, u', u'') -> (q, q', q''): identity in single contact, the closed chain in double."""
        n_u = self.n_u
        u, ud, udd = ca.SX.sym("u", n_u), ca.SX.sym("ud", n_u), ca.SX.sym("udd", n_u)
        if not self.double:
            return ca.Function("lift", [u, ud, udd], [u, ud, udd])
        q = closed_chain(self.chain, self.geometry)(u)
        qd = ca.jtimes(q, u, ud)
        qdd = ca.jtimes(qd, u, ud) + ca.jtimes(q, u, udd)
        return ca.Function("lift", [u, ud, udd], [q, qd, qdd])

    def point_constraints(self, m: Margins, relative=None):
        """g(z) at one collocation point, with its bounds `m` inside the limits: actuator limits,
        leading foot unilateral / friction / COP, body heights, and in double contact the limits of
        the dependent left leg joints and the trailing wrench's. Forces are scaled by the weight.
        The limits are the model's times limit_scales; `relative` (an SX vector over limit_names):
        g(z, relative) with every limit times its entry as well (for limit_sensitivities)."""
        z = ca.SX.sym("z", self.n_z)

        def scale(name):
            factor = self.limit_scales[name]
            return factor if relative is None else factor * relative[self.limit_names.index(name)]

        u, ud, udd, w = self.split(z)  # w: trailing force X, Y (N) at the metatarsal point, moment about it (Nm)
        q, qd, qdd = self.lift(u, ud, udd)
        g, lo, hi = [], [], []

        def add(expr, lower, upper):
            g.append(expr)
            size = expr.shape[0]
            lo.extend(np.broadcast_to(lower, size))
            hi.extend(np.broadcast_to(upper, size))

        # m: imposed at the points, so that the check between them has room
        wrench_upper = -np.r_[[m.force_N] * 3, [m.moment_Nm] * 2] / self.weight
        local = ca.DM(self.geometry.metatarsal_local)
        tau, wrench = self.chain.inverse_dynamics(q, qd, qdd, w[:2], local, w[2])
        # two-sided rows (-1 <= usage <= 1): half the rows of the six one-sided limits, the same set
        usage = []
        for k, j in enumerate(self.joints):
            usage += self.actuator.usage(*self.scaled_actuator_state(j, q[k], qd[k], tau[k], scale))
        add(ca.vertcat(*usage), -1 + m.actuator_fraction, 1 - m.actuator_fraction)
        friction = self.limits.friction * scale("friction")
        add(self._foot_wrench(wrench[0], wrench[1], wrench[2], -self.limits.heel_a * scale("heel_cop"),
                              self.limits.toe_b * scale("toe_cop"), friction), -np.inf, wrench_upper)
        # body points above the ground (workspace.CLEARANCE_FOOT_POINTS: the swing foot plate in single contact)
        add(self.contact.heights(q, 0.0), m.length_m, np.inf)
        if self.double:
            add(q[3:], self.chain.params.lower[3:] + m.angle_rad, self.chain.params.upper[3:] - m.angle_rad)
            # the moment about the metatarsal point of a ground force with its COP on the toe patch
            add(self._foot_wrench(w[0], w[1], w[2], 0.0, self.limits.patch_c * scale("trailing_patch_cop"), friction),
                -np.inf, wrench_upper)
        inputs = [z] if relative is None else [z, relative]
        function = ca.Function("point_constraints", inputs, [ca.vertcat(*g)])
        return function, np.array(lo), np.array(hi)

    def scaled_actuator_state(self, joint: DHJoint, theta, theta_dot, tau, scale=None):
        """joint.actuator_state with its speed and torque limits scaled (`scale`: limit name -> factor,
        default limit_scales): a limit of 2 is half as much usage. The NLP's and the check's."""
        scale = scale or self.limit_scales.__getitem__
        theta_a, rate, tau_a = joint.actuator_state(theta, theta_dot, tau)
        if f"torque_{joint.name}" in self.limit_names:
            rate, tau_a = _divided(rate, scale(f"speed_{joint.name}")), _divided(tau_a, scale(f"torque_{joint.name}"))
        return theta_a, rate, tau_a

    def _foot_wrench(self, fx, fy, moment, cop_min, cop_max, mu):
        """Unilateral, friction cone and COP in [cop_min, cop_max] as g <= 0, scaled by the weight.
        `moment` is about the point from which the COP is measured: COP = moment / fy."""
        W = self.weight
        return ca.vertcat(-fy, fx - mu * fy, -fx - mu * fy, moment - cop_max * fy, cop_min * fy - moment) / W

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """The independent coordinates u of a configuration q of this mode."""
        if not self.double:
            return np.asarray(q, float)
        return np.r_[q[:3], heel_up_angle(np.sum(q) + self.chain.params.fixed_joint_1_rad)]
