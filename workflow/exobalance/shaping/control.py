"""Energy shaping on the equivalent constrained dynamics (paper 002 eqs. 15-43).

With the contact constraints A = [I_c 0] (eq. 14), the shaped system keeps M's first rows and
scales the joint block's limb inertias (eq. 42: M4~ = M_D + kappa M_I) and the joint rows of the
gravity vector (eq. 43: N~ = (N_1..3, mu N_4..8)). M~ - M is constant, so C~ = C.
B = [0_(3x5); I_5] maps the five joint torques (exoskeleton u and human v alike).

`control_law` is written in CasADi operations, so the same code gives numbers (DM inputs) and
the expressions of the simulation's compiled right-hand side (SX inputs).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from exobalance.shaping.biped import N_Q

N_ACTUATED = 5
B = np.vstack([np.zeros((N_Q - N_ACTUATED, N_ACTUATED)), np.eye(N_ACTUATED)])


@dataclass(frozen=True)
class Shaping:
    kappa: float = 1.0  # limb inertia scale (KE shaping)
    mu: float = 1.0  # gravity scale in the actuated rows (PE shaping)


def constraint_matrix(n_constraints: int) -> np.ndarray:
    return np.eye(N_Q)[:n_constraints]


def shaped_terms(mass_matrix, gravity, joint_inertia, kappa, mu):
    """M~ and N~ of eqs. 42-43 (CasADi results for numpy or CasADi inputs)."""
    added_inertia = ca.DM(B @ joint_inertia @ B.T)
    actuated_rows = ca.DM(B @ B.T)
    return mass_matrix + (kappa - 1.0) * added_inertia, gravity + (mu - 1.0) * (actuated_rows @ gravity)


def projector(mass_matrix, a):
    """I - A' W A M^-1 with W = (A M^-1 A')^-1 (eq. 16)."""
    m_inv_at = ca.solve(mass_matrix, ca.DM(a.T))
    w_a_m_inv = ca.solve(ca.DM(a) @ m_inv_at, m_inv_at.T)  # W A M^-1 (M symmetric)
    return ca.DM.eye(N_Q) - ca.DM(a.T) @ w_a_m_inv


def control_law(mass_matrix, coriolis_qd, gravity, joint_inertia, n_constraints: int, kappa, mu):
    """u = (B_l' B_l)^-1 B_l' [C_l qd + N_l - M_l M~_l^-1 (C~_l qd + N~_l)] (eq. 41 as printed), Adot = 0.

    Numerically poor: M's smallest eigenvalue is ~3e-4 kg m^2 (the nearly massless foot), so
    M M~^-1 loses ~6 digits. The simulation uses `exoskeleton_torque`, the same law in reduced
    coordinates; tests check that both agree."""
    a = constraint_matrix(n_constraints)
    shaped_mass, shaped_gravity = shaped_terms(mass_matrix, gravity, joint_inertia, kappa, mu)
    b_l = projector(mass_matrix, a) @ ca.DM(B)
    open_loop = projector(mass_matrix, a) @ (coriolis_qd + gravity)
    closed_loop = projector(shaped_mass, a) @ (coriolis_qd + shaped_gravity)
    target = open_loop - mass_matrix @ ca.solve(shaped_mass, closed_loop)
    return ca.solve(b_l.T @ b_l, b_l.T @ target)


def exoskeleton_torque(mass_matrix, coriolis_qd, gravity, joint_inertia, n_constraints: int, kappa, mu):
    """Eq. 41 in the free coordinates q_r = q[c:] (A = [I_c 0]): the plant M4 qdd_r + h_r = B_r (v + u)
    matches M4~ qdd_r + h~_r = B~_r v with B~_r = M4~ M4^-1 B_r (eq. 39) iff
    B_r u = h_r - M4 M4~^-1 h~_r = h_r - h~_r + (kappa - 1) Delta M4~^-1 h~_r, Delta = diag(0, M_I), so
    u = (1 - mu) N_joints + (kappa - 1) M_I (M4~^-1 h~_r)_joints. Its unactuated row vanishes: matching."""
    c = n_constraints
    shaped_mass, shaped_gravity = shaped_terms(mass_matrix, gravity, joint_inertia, kappa, mu)
    free_acceleration = ca.solve(shaped_mass[c:, c:], coriolis_qd[c:] + shaped_gravity[c:])
    return (1.0 - mu) * gravity[3:] + (kappa - 1.0) * (ca.DM(joint_inertia) @ free_acceleration[-N_ACTUATED:])


@dataclass(frozen=True)
class Diagnostics:
    matching_residual: float  # largest |.| of eqs. 20-22 with B_lambda's left annihilator, relative to the terms
    min_shaped_eigenvalue: float  # smallest eigenvalue of M~ (kg m^2)
    min_free_shaped_eigenvalue: float  # smallest eigenvalue of M4~ = M~[c:, c:], the phase's free block
    printed_law_torque: np.ndarray  # u of eq. 41 as printed (`control_law`)


def left_annihilator(b_l: np.ndarray) -> np.ndarray:
    """An orthonormal basis of the left null space of B_lambda ((n - p) x n, eq. 32's B_l-perp)."""
    u, _, _ = np.linalg.svd(b_l)
    return u[:, b_l.shape[1]:].T


def diagnostics(mass_matrix, coriolis_qd, gravity, joint_inertia, n_constraints: int, shaping: Shaping) -> Diagnostics:
    """The KE (20), PE (21) and human-input (22) matching residuals with B~ of eq. 39, each relative to
    the largest term it balances, and the smallest eigenvalues of M~ and M4~ (M4~ must stay
    positive definite)."""
    c = n_constraints
    a = constraint_matrix(c)
    shaped_mass, shaped_gravity = (np.asarray(t) for t in shaped_terms(
        ca.DM(mass_matrix), ca.DM(gravity), joint_inertia, shaping.kappa, shaping.mu))
    shaped_gravity = shaped_gravity.ravel()
    p, p_shaped = np.asarray(projector(mass_matrix, a)), np.asarray(projector(shaped_mass, a))
    b_l = p @ B
    ratio = mass_matrix @ np.linalg.inv(shaped_mass)
    shaped_b = np.zeros_like(B)
    shaped_b[c:] = shaped_mass[c:, c:] @ np.linalg.solve(mass_matrix[c:, c:], B[c:])  # eq. 39
    perp = left_annihilator(b_l)
    conditions = [(p @ coriolis_qd, ratio @ (p_shaped @ coriolis_qd)),  # eq. 20
                  (p @ gravity, ratio @ (p_shaped @ shaped_gravity)),  # eq. 21
                  (b_l, ratio @ (p_shaped @ shaped_b))]  # eq. 22
    residual = max(np.abs(perp @ (lhs - rhs)).max() / max(np.abs(lhs).max(), np.abs(rhs).max(), 1e-300)
                   for lhs, rhs in conditions)
    printed = control_law(ca.DM(mass_matrix), ca.DM(coriolis_qd), ca.DM(gravity), joint_inertia, c, shaping.kappa,
                          shaping.mu)
    return Diagnostics(float(residual), float(np.linalg.eigvalsh(shaped_mass).min()),
                       float(np.linalg.eigvalsh(shaped_mass[c:, c:]).min()), np.asarray(printed).ravel())
