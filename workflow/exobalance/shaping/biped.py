"""The 8-DOF planar biped of paper 002 (Table 2): kinematics, M, C, N, contacts, impacts, relabelling.

Configuration q = (x, y, phi, theta_a, theta_k, theta_h, theta_sk, theta_sa) as in paper 002.
Conventions (those of the model published by the authors' lab, paper 002's ref. [36]; see
docs/energy_shaping.md, checked in tests/test_biped.py):

- Absolute angles are measured counter-clockwise from the vertical; a segment at angle alpha
  points along e(alpha) = (-sin alpha, cos alpha). The walker progresses in -x, down the slope
  y = x tan(gamma).
- phi is the stance foot's heel-to-ankle angle (= gamma when the foot lies flat); the other
  angles are relative, counter-clockwise positive along the chain stance heel -> ankle -> knee ->
  hip -> swing knee -> swing ankle -> swing heel; theta_h is the angle between the thighs.
- Foot: a right triangle, ankle l_a above the heel perpendicular to the sole, toe l_f from the
  heel along the sole; its mass is a point at l_a / 2 on the heel-ankle line. Thigh and shank
  masses at their midpoints with inertias I_t, I_s; the hip (trunk) a point mass.
- (x, y) is the stance heel in the heel chart (heel-contact and flat-foot phases) and the stance
  toe in the toe chart (toe-contact phase), so that every contact constraint fixes leading
  coordinates: A = [I_c 0] (paper 002 eq. 14).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import pandas as pd

N_Q = 8
JOINTS = ("ankle", "knee", "hip", "swing_knee", "swing_ankle")  # q[3:8]
IMPEDANCE_SLOTS = ("stance_ankle", "stance_knee", "hip", "swing_knee", "swing_ankle")  # table rows, q[3:8] order
CHARTS = ("heel", "toe")


@dataclass(frozen=True)
class BipedParameters:
    hip_mass: float
    thigh_mass: float
    shank_mass: float
    foot_mass: float
    thigh_inertia: float
    shank_inertia: float
    thigh_length: float
    shank_length: float
    heel_length: float  # l_a: heel to ankle, perpendicular to the sole
    foot_length: float  # l_f: heel to toe along the sole
    slope: float  # gamma
    gravity: float

    @classmethod
    def from_table(cls, body: pd.DataFrame, gravity: float) -> "BipedParameters":
        b = body.iloc[0]
        return cls(hip_mass=b.hip_mass_kg, thigh_mass=b.thigh_mass_kg, shank_mass=b.shank_mass_kg,
                   foot_mass=b.foot_mass_kg, thigh_inertia=b.thigh_inertia_kgm2,
                   shank_inertia=b.shank_inertia_kgm2, thigh_length=b.thigh_length_m,
                   shank_length=b.shank_length_m, heel_length=b.heel_length_m, foot_length=b.foot_length_m,
                   slope=b.slope_rad, gravity=gravity)

    @property
    def total_mass(self) -> float:
        return self.hip_mass + 2 * (self.thigh_mass + self.shank_mass + self.foot_mass)

    @property
    def leg_length(self) -> float:
        return self.thigh_length + self.shank_length

    @property
    def ground_normal(self) -> np.ndarray:
        return np.array([-np.sin(self.slope), np.cos(self.slope)])

    @property
    def walking_direction(self) -> np.ndarray:
        """Unit vector along the slope in the direction of progression (down the slope, -x)."""
        return np.array([-np.cos(self.slope), -np.sin(self.slope)])


@dataclass(frozen=True)
class Impedance:
    """Human joint impedance of paper 002 eq. 45 per coordinate slot q[3:8]."""
    equilibrium: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray

    @classmethod
    def from_table(cls, table: pd.DataFrame) -> "Impedance":
        t = table.set_index("joint").loc[list(IMPEDANCE_SLOTS)]
        return cls(t["equilibrium_rad"].to_numpy(float), t["stiffness_Nm_per_rad"].to_numpy(float),
                   t["damping_Nms_per_rad"].to_numpy(float))

    def torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """v_j = -K_pj (q_j - qbar_j) - K_dj qdot_j for the five joints."""
        return -self.stiffness * (q[3:] - self.equilibrium) - self.damping * qd[3:]


def unit_vector(angle):
    """e(angle) = (-sin angle, cos angle): the direction of a segment at `angle` from the vertical."""
    return ca.vertcat(-ca.sin(angle), ca.cos(angle))


def absolute_angles(q):
    """Absolute angles of stance foot (heel->ankle), shank, thigh, swing thigh, swing shank, swing foot (ankle->heel)."""
    foot = q[2]
    shank = foot + q[3]
    thigh = shank + q[4]
    swing_thigh = thigh + np.pi + q[5]
    swing_shank = swing_thigh + q[6]
    swing_foot = swing_shank + q[7]
    return foot, shank, thigh, swing_thigh, swing_shank, swing_foot


class Biped:
    """CasADi Functions of the biped in each chart ('heel' or 'toe'), built once.

    points[chart](q) -> dict of 2x1 positions; mass_matrix, gravity_vector (N = grad P),
    coriolis_matrix (Christoffel symbols), bias (C qd + N), energy (kinetic, potential).
    """

    def __init__(self, params: BipedParameters):
        self.params = params
        self._q = ca.SX.sym("q", N_Q)
        self._qd = ca.SX.sym("qd", N_Q)
        self.functions = {chart: self._build(chart) for chart in CHARTS}

    # --- symbolic model ---------------------------------------------------------------------
    def _points(self, q, chart: str) -> dict:
        p = self.params
        foot, shank, thigh, swing_thigh, swing_shank, swing_foot = absolute_angles(q)
        root = q[0:2]
        toe_offset = p.foot_length * unit_vector(foot + np.pi / 2)
        heel = root if chart == "heel" else root - toe_offset
        ankle = heel + p.heel_length * unit_vector(foot)
        knee = ankle + p.shank_length * unit_vector(shank)
        hip = knee + p.thigh_length * unit_vector(thigh)
        swing_knee = hip + p.thigh_length * unit_vector(swing_thigh)
        swing_ankle = swing_knee + p.shank_length * unit_vector(swing_shank)
        swing_heel = swing_ankle + p.heel_length * unit_vector(swing_foot)
        return {
            "heel": heel, "toe": heel + toe_offset, "ankle": ankle, "knee": knee, "hip": hip,
            "swing_knee": swing_knee, "swing_ankle": swing_ankle, "swing_heel": swing_heel,
            "swing_toe": swing_heel + p.foot_length * unit_vector(swing_foot - np.pi / 2),
            "foot_com": heel + 0.5 * p.heel_length * unit_vector(foot),
            "shank_com": 0.5 * (ankle + knee), "thigh_com": 0.5 * (knee + hip),
            "swing_thigh_com": 0.5 * (hip + swing_knee), "swing_shank_com": 0.5 * (swing_knee + swing_ankle),
            "swing_foot_com": swing_ankle + 0.5 * p.heel_length * unit_vector(swing_foot),
        }

    def _masses(self):
        p = self.params
        return {"foot_com": p.foot_mass, "shank_com": p.shank_mass, "thigh_com": p.thigh_mass, "hip": p.hip_mass,
                "swing_thigh_com": p.thigh_mass, "swing_shank_com": p.shank_mass, "swing_foot_com": p.foot_mass}

    def _inertias(self, q):
        """(inertia, absolute angle) of the segments that have one: shanks and thighs."""
        p = self.params
        _, shank, thigh, swing_thigh, swing_shank, _ = absolute_angles(q)
        return [(p.shank_inertia, shank), (p.thigh_inertia, thigh), (p.thigh_inertia, swing_thigh),
                (p.shank_inertia, swing_shank)]

    def _build(self, chart: str) -> dict:
        q, qd = self._q, self._qd
        pts = self._points(q, chart)
        masses = self._masses()
        translational = ca.SX.zeros(N_Q, N_Q)
        potential = 0
        for name, m in masses.items():
            jac = ca.jacobian(pts[name], q)
            translational += m * jac.T @ jac
            potential += m * self.params.gravity * pts[name][1]
        rotational = ca.SX.zeros(N_Q, N_Q)
        for inertia, angle in self._inertias(q):
            jac = ca.jacobian(angle, q)
            rotational += inertia * jac.T @ jac
        mass_matrix = translational + rotational
        gravity = ca.gradient(potential, q)
        coriolis = self._christoffel(mass_matrix, q, qd)
        com = sum(m * pts[name] for name, m in masses.items()) / self.params.total_mass
        kinetic = 0.5 * qd.T @ mass_matrix @ qd
        point_names = list(pts)
        return {
            "points": ca.Function(f"points_{chart}", [q], [ca.horzcat(*pts.values())]),
            "point_names": point_names,
            "mass_matrix": ca.Function(f"M_{chart}", [q], [mass_matrix]),
            "rotational_inertia": ca.Function(f"MI_{chart}", [q], [rotational]),
            "gravity": ca.Function(f"N_{chart}", [q], [gravity]),
            "coriolis": ca.Function(f"C_{chart}", [q, qd], [coriolis]),
            "bias": ca.Function(f"h_{chart}", [q, qd], [coriolis @ qd + gravity]),
            "mass_matrix_rate": ca.Function(f"Mdot_{chart}", [q, qd], [ca.jtimes(mass_matrix, q, qd)]),
            "energy": ca.Function(f"E_{chart}", [q, qd], [kinetic, potential]),
            "com": ca.Function(f"com_{chart}", [q, qd], [com, ca.jtimes(com, q, qd)]),
            "jacobian": {name: ca.Function(f"J_{name}_{chart}", [q], [ca.jacobian(pts[name], q)])
                         for name in ("heel", "toe", "swing_heel", "swing_toe")},
        }

    @staticmethod
    def _christoffel(mass_matrix, q, qd):
        """C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) qd_i."""
        dm = [ca.jacobian(mass_matrix[:, j], q) for j in range(N_Q)]  # dm[j][k, i] = dM_kj / dq_i
        c = ca.SX.zeros(N_Q, N_Q)
        for k in range(N_Q):
            for j in range(N_Q):
                c[k, j] = sum(0.5 * (dm[j][k, i] + dm[i][k, j] - dm[j][i, k]) * qd[i] for i in range(N_Q))
        return c

    # --- numeric helpers ----------------------------------------------------------------------
    def points(self, q, chart: str) -> dict[str, np.ndarray]:
        f = self.functions[chart]
        values = np.asarray(f["points"](q))
        return {name: values[:, k] for k, name in enumerate(f["point_names"])}

    def mass_matrix(self, q, chart: str) -> np.ndarray:
        return np.asarray(self.functions[chart]["mass_matrix"](q))

    def bias(self, q, qd, chart: str) -> np.ndarray:
        return np.asarray(self.functions[chart]["bias"](q, qd)).ravel()

    def gravity_vector(self, q, chart: str) -> np.ndarray:
        return np.asarray(self.functions[chart]["gravity"](q)).ravel()

    def energy(self, q, qd, chart: str) -> float:
        kinetic, potential = self.functions[chart]["energy"](q, qd)
        return float(kinetic) + float(potential)

    def com(self, q, qd, chart: str) -> tuple[np.ndarray, np.ndarray]:
        pos, vel = self.functions[chart]["com"](q, qd)
        return np.asarray(pos).ravel(), np.asarray(vel).ravel()

    def point_jacobian(self, q, name: str, chart: str) -> np.ndarray:
        return np.asarray(self.functions[chart]["jacobian"][name](q))

    def height(self, point: np.ndarray, root: np.ndarray) -> float:
        """Height of `point` above the slope through the contact point `root`."""
        return float(self.params.ground_normal @ (point - root))

    @cached_property
    def joint_rotational_inertia(self) -> np.ndarray:
        """M_I: the constant joint block (q[3:8]) of the rotational part of M (paper 002 eq. 42)."""
        block = np.asarray(self.functions["heel"]["rotational_inertia"](np.zeros(N_Q)))[3:, 3:]
        return block

    # --- chart changes, impacts, relabelling ---------------------------------------------------
    def to_toe_chart(self, q: np.ndarray) -> np.ndarray:
        """Same configuration, root moved from the heel to the toe (no velocity change in a flat foot)."""
        out = np.array(q, dtype=float)
        out[0:2] = self.points(q, "heel")["toe"]
        return out

    @staticmethod
    def impact(mass_matrix: np.ndarray, jacobian: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rigid inelastic impact: qd+ with J qd+ = 0 and M (qd+ - qd-) = J' Lambda; returns (qd+, Lambda)."""
        m_inv_jt = np.linalg.solve(mass_matrix, jacobian.T)
        impulse = np.linalg.solve(jacobian @ m_inv_jt, -jacobian @ qd)
        return qd + m_inv_jt @ impulse, impulse

    def relabel(self, q: np.ndarray, qd: np.ndarray, chart: str) -> tuple[np.ndarray, np.ndarray]:
        """Swap the legs after heel strike: the swing heel becomes the stance heel (heel chart,
        translated to the origin); the angles follow from the absolute ones (see module doc)."""
        swing_foot = float(absolute_angles(np.asarray(q, dtype=float))[5])
        new_q = np.zeros(N_Q)
        new_q[2] = _wrap(swing_foot + np.pi)  # new foot heel->ankle = old swing ankle->heel reversed
        new_q[3:] = -np.array(q[3:])[::-1]
        new_qd = np.zeros(N_Q)
        new_qd[0:2] = self.point_jacobian(q, "swing_heel", chart) @ qd
        new_qd[2] = np.sum(qd[2:])  # rate of the old swing foot's absolute angle
        new_qd[3:] = -np.array(qd[3:])[::-1]
        return new_q, new_qd


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)
