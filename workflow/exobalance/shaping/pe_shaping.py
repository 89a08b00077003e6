"""PE shaping on the unilateral knee-ankle exoskeleton (paper 002 eq. 47, Table 5).

u_st = (1 - mu_st) N_st(4,5) in stance and u_sw = (1 - mu_sw) N_sw(4,5) in swing, where N is the
gravity vector of the stance-leg model q_st = (p_x, p_y, phi, theta_a, theta_k) (foot, shank,
thigh and the hip carrying the upper body) and of the swing-leg model q_sw = (h_x, h_y, theta_th,
theta_sk, theta_sa) (hip as floating base, thigh, shank, foot); rows 4-5 are the ankle and knee
(stance) and knee and ankle (swing). Human and exoskeleton masses are combined per segment, as the
paper says. Table 5 does not give where the segment masses sit or the heel height: we assume the
conventions of the biped of Table 2 (segment masses at their midpoints, the foot's at half the
heel-ankle line, the exoskeleton modules with the segment they are on) and the configured heel
height. Angles follow exobalance.biped (counter-clockwise from the vertical, walking in -x).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd

from exobalance.shaping.biped import unit_vector


@dataclass(frozen=True)
class LegModel:
    upper_body_mass: float  # hip and upper body (stance model only)
    thigh_mass: float  # thigh + knee exoskeleton module
    shank_mass: float  # shank + ankle exoskeleton module
    foot_mass: float  # foot + shoe insert
    thigh_length: float
    shank_length: float
    heel_length: float  # assumed (not in Table 5)
    gravity: float

    @classmethod
    def from_table(cls, table: pd.DataFrame, heel_length: float, gravity: float) -> "LegModel":
        t = table.iloc[0]
        return cls(upper_body_mass=t.hip_upper_body_mass_kg, thigh_mass=t.thigh_mass_kg + t.knee_exo_mass_kg,
                   shank_mass=t.shank_mass_kg + t.ankle_exo_mass_kg, foot_mass=t.foot_mass_kg + t.shoe_insert_mass_kg,
                   thigh_length=t.thigh_length_m, shank_length=t.shank_length_m, heel_length=heel_length,
                   gravity=gravity)

    def stance_gravity(self) -> ca.Function:
        """q_st -> N_st = dP/dq_st (5x1)."""
        q = ca.SX.sym("q_st", 5)
        foot, shank = q[2], q[2] + q[3]
        thigh = shank + q[4]
        ankle = q[0:2] + self.heel_length * unit_vector(foot)
        knee = ankle + self.shank_length * unit_vector(shank)
        hip = knee + self.thigh_length * unit_vector(thigh)
        masses = [(self.foot_mass, q[0:2] + 0.5 * self.heel_length * unit_vector(foot)),
                  (self.shank_mass, 0.5 * (ankle + knee)), (self.thigh_mass, 0.5 * (knee + hip)),
                  (self.upper_body_mass, hip)]
        return ca.Function("N_st", [q], [ca.gradient(self._potential(masses), q)])

    def swing_gravity(self) -> ca.Function:
        """q_sw -> N_sw = dP/dq_sw (5x1)."""
        q = ca.SX.sym("q_sw", 5)
        thigh = q[2]
        shank = thigh + q[3]
        foot = shank + q[4]  # ankle -> heel
        knee = q[0:2] + self.thigh_length * unit_vector(thigh)
        ankle = knee + self.shank_length * unit_vector(shank)
        masses = [(self.thigh_mass, 0.5 * (q[0:2] + knee)), (self.shank_mass, 0.5 * (knee + ankle)),
                  (self.foot_mass, ankle + 0.5 * self.heel_length * unit_vector(foot))]
        return ca.Function("N_sw", [q], [ca.gradient(self._potential(masses), q)])

    def _potential(self, masses):
        return sum(m * self.gravity * p[1] for m, p in masses)


def leg_configurations(orbit: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """The exoskeleton leg over one gait cycle from the biped's periodic step: in the first step it
    is the stance leg, q_st = (x, y, phi, theta_a, theta_k); in the next the swing leg, q_sw =
    (hip, swing thigh's absolute angle, theta_sk, theta_sa) (hip position irrelevant to N_sw)."""
    q_st = orbit[["x_m", "y_m", "phi_rad", "theta_a_rad", "theta_k_rad"]].to_numpy()
    swing_thigh = orbit.phi_rad + orbit.theta_a_rad + orbit.theta_k_rad + np.pi + orbit.theta_h_rad
    q_sw = np.column_stack([np.zeros(len(orbit)), np.zeros(len(orbit)), swing_thigh, orbit.theta_sk_rad,
                            orbit.theta_sa_rad])
    return q_st, q_sw


def torque_commands(orbit: pd.DataFrame, model: LegModel, settings: list[dict]) -> pd.DataFrame:
    """Knee and ankle commands of eq. 47 over one gait cycle (stance step, then swing step) for each
    BWS setting; mu = 1 - BWS fraction."""
    q_st, q_sw = leg_configurations(orbit)
    n_st = np.asarray(model.stance_gravity().map(len(orbit))(q_st.T)).T
    n_sw = np.asarray(model.swing_gravity().map(len(orbit))(q_sw.T)).T
    t = orbit.t_s.to_numpy()
    period = t.max()
    frames = []
    for setting in settings:
        mu_st, mu_sw = 1 - setting["stance_bws"], 1 - setting["swing_bws"]
        stance = pd.DataFrame({"phase": "stance", "t_s": t, "ankle_Nm": (1 - mu_st) * n_st[:, 3],
                               "knee_Nm": (1 - mu_st) * n_st[:, 4]})
        swing = pd.DataFrame({"phase": "swing", "t_s": t + period, "knee_Nm": (1 - mu_sw) * n_sw[:, 3],
                              "ankle_Nm": (1 - mu_sw) * n_sw[:, 4]})
        frame = pd.concat([stance, swing], ignore_index=True)
        frame.insert(0, "setting", setting["name"])
        frame.insert(1, "stance_bws", setting["stance_bws"])
        frame.insert(2, "swing_bws", setting["swing_bws"])
        frame["gait_cycle_pct"] = 100 * frame.t_s / (2 * period)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)
