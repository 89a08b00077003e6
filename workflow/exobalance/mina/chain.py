"""The planar 7-link chain as CasADi expressions: kinematics, COM, inverse dynamics, contact wrench.

Conventions (paper 000, Figure 6; checked against Pinocchio in tests/test_chain.py):
frame i sits at the distal end of link i with x_i along the link; ang_i = theta_1 + ... + theta_i;
p_i = p_{i-1} + L_i (cos ang_i, sin ang_i) with p_0 at the ground origin under the leading (right)
ankle; link i's point mass sits at p_i + R(ang_i) r_i. Joint 1 is fixed (link 1 points up from the
sole to the ankle), so the generalized coordinates are q = (theta_2, ..., theta_7).
Gravity acts along -Y. Point masses only, as the paper states.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pandas as pd

from exobalance.mina.model import ChainParameters, anatomical_to_dh

N_Q = 6


def _rot(angle):
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))


class PlanarChain:
    """CasADi Functions of the chain, built once from `ChainParameters`.

    frames(q) -> (2x7 positions p_1..p_7, 1x7 absolute angles ang_1..ang_7)
    masses(q) -> 2x7 positions of the point masses
    com(q) -> 2x1 whole-body COM;  com_velocity(q, qd) -> 2x1
    inverse_dynamics(q, qd, qdd, f_ext, p_ext, m_ext) -> (6x1 joint torques tau_2..7, 3x1 ground wrench)
      f_ext is an external force (2x1) on link 7 applied at the link-7-frame point p_ext (2x1,
      local coordinates) and m_ext an external moment on link 7, e.g. the trailing foot's ground
      reaction in double contact; the ground wrench (Fx, Fy, Mz about the origin) is what the
      ground applies to the leading foot.
    """

    def __init__(self, params: ChainParameters):
        self.params = params
        q = ca.SX.sym("q", N_Q)
        qd = ca.SX.sym("qd", N_Q)
        qdd = ca.SX.sym("qdd", N_Q)
        f_ext = ca.SX.sym("f_ext", 2)
        p_ext = ca.SX.sym("p_ext", 2)
        m_ext = ca.SX.sym("m_ext")
        positions, angles, masses = self._kinematics(q)
        m = params.masses
        com = sum(m[i] * masses[i] for i in range(7)) / params.total_mass
        self.frames = ca.Function("frames", [q], [ca.horzcat(*positions), ca.horzcat(*angles)],
                                  ["q"], ["p", "ang"])
        self.masses = ca.Function("masses", [q], [ca.horzcat(*masses)], ["q"], ["c"])
        self.com = ca.Function("com", [q], [com], ["q"], ["com"])
        self.com_velocity = ca.Function("com_velocity", [q, qd], [ca.jtimes(com, q, qd)],
                                        ["q", "qd"], ["vcom"])
        self.point = ca.Function("point", [q, p_ext], [positions[6] + _rot(angles[6]) @ p_ext],
                                 ["q", "p_local"], ["p"])
        tau, wrench = self._inverse_dynamics(q, qd, qdd, masses, positions[6], angles[6], f_ext, p_ext, m_ext)
        self.inverse_dynamics = ca.Function("inverse_dynamics", [q, qd, qdd, f_ext, p_ext, m_ext],
                                            [tau, wrench],
                                            ["q", "qd", "qdd", "f_ext", "p_ext", "m_ext"], ["tau", "wrench"])

    def _kinematics(self, q):
        p = self.params
        thetas = [p.fixed_joint_1_rad] + [q[i] for i in range(N_Q)]
        positions, angles, masses = [], [], []
        pos, ang = ca.SX.zeros(2), 0
        for i in range(7):
            ang = ang + thetas[i]
            pos = pos + p.lengths[i] * ca.vertcat(ca.cos(ang), ca.sin(ang))
            positions.append(pos)
            angles.append(ang)
            masses.append(pos + _rot(ang) @ ca.DM(p.coms[i]))
        return positions, angles, masses

    def _inverse_dynamics(self, q, qd, qdd, masses, p7, ang7, f_ext, p_ext, m_ext):
        """tau = sum_i J_i^T m_i (a_i + g e_y) - J_ext^T f_ext - J_ang7^T m_ext (point masses)."""
        g = ca.DM([0.0, self.params.gravity])
        tau = ca.SX.zeros(N_Q)
        force = ca.SX.zeros(2)
        moment = 0
        for i, c in enumerate(masses):
            jac = ca.jacobian(c, q)
            acc = jac @ qdd + ca.jtimes(jac @ qd, q, qd)
            f = self.params.masses[i] * (acc + g)
            tau += jac.T @ f
            force += f
            moment += c[0] * f[1] - c[1] * f[0]
        p_contact = p7 + _rot(ang7) @ p_ext
        tau -= ca.jacobian(p_contact, q).T @ f_ext + ca.jacobian(ang7, q).T * m_ext
        force -= f_ext
        moment -= p_contact[0] * f_ext[1] - p_contact[1] * f_ext[0] + m_ext
        return tau, ca.vertcat(force, moment)

    def static_wrench(self, q) -> np.ndarray:
        """Ground wrench (Fx, Fy, Mz) at rest in single contact, numerically."""
        zero = np.zeros(N_Q)
        _, wrench = self.inverse_dynamics(q, zero, zero, np.zeros(2), np.zeros(2), 0.0)
        return np.asarray(wrench).ravel()


def _wrap_near(angle, centre):
    """`angle` shifted by multiples of 2 pi into [centre - pi, centre + pi)."""
    return (angle - centre + np.pi) % (2 * np.pi) - np.pi + centre


def left_leg_ik(chain: PlanarChain, right: np.ndarray, ankle: np.ndarray, ang7: np.ndarray) -> list[np.ndarray]:
    """Left-leg angles theta_5..7 that put the left ankle at `ankle` (2 x n) with link 7 at the
    absolute angle `ang7` (n), for right-leg angles `right` (theta_2..4, 3 x n): two-link inverse
    kinematics from the left hip. One full 6 x n configuration per knee branch, NaN where the ankle
    is out of reach; angles are wrapped to the middle of each joint's range."""
    n = right.shape[1]
    positions, angles = chain.frames(np.vstack([right, np.zeros((3, n))]))
    # mapped evaluation concatenates the 2 x 7 outputs of the n columns side by side
    hip = np.asarray(positions).reshape(2, n, 7)[:, :, 3]
    ang4 = np.asarray(angles).reshape(n, 7)[:, 3]
    L5, L6 = chain.params.lengths[4:6]
    d = ankle - hip
    dist = np.hypot(d[0], d[1])
    with np.errstate(invalid="ignore"):
        beta = np.arccos((L5 ** 2 + dist ** 2 - L6 ** 2) / (2 * L5 * dist))
    centre = (chain.params.lower + chain.params.upper) / 2
    out = []
    for branch in (1.0, -1.0):
        ang5 = np.arctan2(d[1], d[0]) + branch * beta
        knee = hip + L5 * np.array([np.cos(ang5), np.sin(ang5)])
        ang6 = np.arctan2(ankle[1] - knee[1], ankle[0] - knee[0])
        left = [ang5 - ang4, ang6 - ang5, ang7 - ang6]
        out.append(np.vstack([right] + [_wrap_near(left[k], centre[3 + k]) for k in range(3)]))
    return out


def upright_summary(params: ChainParameters, joint_map: pd.DataFrame) -> pd.DataFrame:
    """Total mass, weight and the upright standing pose (all anatomical angles zero)."""
    zero = {f"{side}_{joint}": 0.0 for side in ("right", "left") for joint in ("ankle", "knee", "hip")}
    q = anatomical_to_dh(zero, joint_map)
    chain = PlanarChain(params)
    com = np.asarray(chain.com(q)).ravel()
    positions = np.asarray(chain.frames(q)[0])
    wrench = chain.static_wrench(q)
    rows = [("total_mass", params.total_mass, "kg"), ("weight", params.weight, "N"),
            ("upright_hip_height", positions[1, 2], "m"), ("upright_com_x", com[0], "m"),
            ("upright_com_y", com[1], "m"), ("upright_vertical_ground_reaction", wrench[1], "N"),
            ("upright_centre_of_pressure_x", wrench[2] / wrench[1], "m")]
    return pd.DataFrame(rows, columns=["quantity", "value", "unit"])
