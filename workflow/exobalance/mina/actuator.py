"""The Linear Linkage Actuator (LLA) and the combined torque-velocity limits (paper 000, eqs. 1-13).

Pure functions shared by the NLPs, the independent checks and the tests. They accept floats, numpy
arrays or CasADi expressions alike. Every limit is returned in normalized form g <= 0: the value
is the fractional excess over the limit (0.1 = 10 % beyond it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd

RPM = 2 * math.pi / 60


def _exp(x):
    return ca.exp(x) if isinstance(x, (ca.SX, ca.MX, ca.DM)) else np.exp(x)


def gear_ratio(theta_a, coeffs):
    """R(theta_A) = c0 + c1 theta_A + c2 theta_A^2 + c3 theta_A^3 (Horner form)."""
    out = 0.0
    for c in reversed(tuple(coeffs)):
        out = out * theta_a + c
    return out


def fit_gear_ratio(angles, ratios, degree: int = 3) -> tuple[np.ndarray, float]:
    """Least-squares polynomial fit of the gear ratio data: (c0..c_degree, residual RMS)."""
    angles, ratios = np.asarray(angles, float), np.asarray(ratios, float)
    if len(angles) <= degree:
        raise ValueError(f"a degree-{degree} fit needs more than {degree} data points, got {len(angles)}")
    coeffs = np.polynomial.polynomial.polyfit(angles, ratios, degree)
    residual = ratios - np.polynomial.polynomial.polyval(angles, coeffs)
    return coeffs, float(np.sqrt(np.mean(residual ** 2)))


def passive_torque(theta_h, B1, k1, B2, k2):
    """Eq. 6: human passive joint torque (Nm) at the anatomical angle theta_H (rad)."""
    return B1 * _exp(k1 * theta_h) + B2 * _exp(k2 * theta_h)


@dataclass(frozen=True)
class LLA:
    """Actuator-space limits at one output angle (eqs. 1-3)."""
    omega_max: float  # rad/s, motor no-load speed
    torque_max: float  # Nm, motor stall torque
    coeffs: tuple[float, ...]  # gear ratio polynomial c0..c3
    output_min: float  # rad, admissible output range of theta_A
    output_max: float

    @classmethod
    def from_table(cls, row: pd.Series, coeffs) -> "LLA":
        return cls(omega_max=float(row["no_load_speed_rpm"]) * RPM, torque_max=float(row["stall_torque_Nm"]),
                   coeffs=tuple(float(c) for c in coeffs), output_min=float(row["output_min_rad"]),
                   output_max=float(row["output_max_rad"]))

    def ratio(self, theta_a):
        return gear_ratio(theta_a, self.coeffs)

    def usage(self, theta_a, theta_a_dot, tau_a):
        """Eqs. 1-3 as three quantities each within [-1, 1]: motor speed / no-load speed (1), motor
        torque / stall torque (2) and their sum (3, quadrants I/III)."""
        r = self.ratio(theta_a)
        speed = theta_a_dot * r / self.omega_max
        load = tau_a / (self.torque_max * r)
        return [speed, load, speed + load]

    def limits(self, theta_a, theta_a_dot, tau_a):
        """Eqs. 1-3 as six normalized constraints g <= 0: velocity (1), torque (2), quadrants I/III (3)."""
        speed, load, both = self.usage(theta_a, theta_a_dot, tau_a)
        return [speed - 1, -speed - 1, load - 1, -load - 1, both - 1, -both - 1]

    def hexagon(self, theta_a) -> np.ndarray:
        """The six vertices (tau_A, theta_A_dot) of the feasible region at theta_A, counterclockwise."""
        r = self.ratio(theta_a)
        tau, vel = self.torque_max * r, self.omega_max / r
        return np.array([[tau, 0.0], [0.0, vel], [-tau, vel], [-tau, 0.0], [0.0, -vel], [tau, -vel]])


@dataclass(frozen=True)
class DHJoint:
    """One DH joint's maps to actuator space (eqs. 7, 8, 10, 11).

    theta_anat = sign * theta + offset (eq. 7);  theta_R = act_sign * (theta_A + act_offset) (eq. 4),
    hence f(theta) = act_sign * theta_anat - act_offset (eq. 8) and
    phi(tau, theta) = act_sign * (sign * tau - tau_H(theta_anat)) (eq. 11)."""
    dh_joint: int
    side: str
    anatomical_joint: str
    sign: float
    offset: float  # rad
    act_sign: float
    act_offset: float  # rad
    passive: tuple[float, float, float, float]  # B1, k1, B2, k2 of Table 1

    def anatomical(self, theta):
        return self.sign * theta + self.offset

    def to_actuator(self, theta):
        """Eq. 8: theta_A = f_i(theta_i)."""
        return self.act_sign * self.anatomical(theta) - self.act_offset

    def to_actuator_rate(self, theta_dot):
        """d f_i(theta_i) / dt."""
        return self.act_sign * self.sign * theta_dot

    def passive_torque(self, theta):
        return passive_torque(self.anatomical(theta), *self.passive)

    def actuator_torque(self, tau, theta):
        """Eq. 11: tau_A = phi_i(tau_i, theta_i), the robot's share after the passive human torque."""
        return self.act_sign * (self.sign * tau - self.passive_torque(theta))

    def limits(self, lla: LLA, theta, theta_dot, tau):
        """Eqs. 9, 12, 13 as six normalized constraints g <= 0 in DH joint space."""
        return lla.limits(*self._actuator_state(theta, theta_dot, tau))

    def usage(self, lla: LLA, theta, theta_dot, tau):
        """Eqs. 9, 12, 13 as three quantities within [-1, 1] (LLA.usage) in DH joint space."""
        return lla.usage(*self._actuator_state(theta, theta_dot, tau))

    def _actuator_state(self, theta, theta_dot, tau):
        return self.to_actuator(theta), self.to_actuator_rate(theta_dot), self.actuator_torque(tau, theta)

    def torque_bounds(self, lla: LLA, theta):
        """Eq. 12 solved for tau_i: [sign tau_H - T R, sign tau_H + T R] (velocity-independent part)."""
        centre = self.sign * self.passive_torque(theta)
        half = lla.torque_max * lla.ratio(self.to_actuator(theta))
        return centre - half, centre + half

    def velocity_bound(self, lla: LLA, theta):
        """Eq. 9: |theta_dot_i| <= omega_max / R(f_i(theta_i))."""
        return lla.omega_max / lla.ratio(self.to_actuator(theta))


def dh_joints(dh_map: pd.DataFrame, lla_map: pd.DataFrame, passive: pd.DataFrame) -> list[DHJoint]:
    """The six DH joints 2..7 from the joint-map tables and Table 1."""
    act = lla_map.set_index("joint")
    pas = passive.set_index("joint")
    out = []
    for m in dh_map.sort_values("dh_joint").itertuples():
        a, p = act.loc[m.anatomical_joint], pas.loc[m.anatomical_joint]
        out.append(DHJoint(dh_joint=int(m.dh_joint), side=m.side, anatomical_joint=m.anatomical_joint,
                           sign=float(m.sign), offset=math.radians(m.offset_deg),
                           act_sign=float(a["sign"]), act_offset=float(a["offset_rad"]),
                           passive=(float(p["B1_Nm"]), float(p["k1_per_rad"]), float(p["B2_Nm"]),
                                    float(p["k2_per_rad"]))))
    return out


def joint_limit_samples(joints: list[DHJoint], lla: LLA, bounds: pd.DataFrame, n: int) -> pd.DataFrame:
    """The DH-space limits sampled over each joint's DH range: a table to read and plot."""
    rows = []
    b = bounds.set_index("dh_joint")
    for j in joints:
        theta = np.linspace(b.loc[j.dh_joint, "lower_rad"], b.loc[j.dh_joint, "upper_rad"], n)
        theta_a = j.to_actuator(theta)
        lo, hi = j.torque_bounds(lla, theta)
        rows.append(pd.DataFrame({
            "dh_joint": j.dh_joint, "side": j.side, "anatomical_joint": j.anatomical_joint,
            "theta_rad": theta, "anatomical_rad": j.anatomical(theta), "actuator_angle_rad": theta_a,
            "in_actuator_range": (theta_a >= lla.output_min) & (theta_a <= lla.output_max),
            "gear_ratio": lla.ratio(theta_a), "velocity_bound_radps": j.velocity_bound(lla, theta),
            "passive_torque_Nm": j.passive_torque(theta), "torque_lower_Nm": lo, "torque_upper_Nm": hi}))
    return pd.concat(rows, ignore_index=True)


def fit_table(data: pd.DataFrame, lla_row: pd.Series, degree: int, source: str) -> tuple[pd.DataFrame, LLA]:
    """Fit R(theta_A) to the gear ratio data; one row with the coefficients, residual, data range,
    the ratio's extremes over that range and the motor constants, and the resulting `LLA`."""
    angles, ratios = data["output_angle_rad"].to_numpy(), data["gear_ratio"].to_numpy()
    coeffs, rms = fit_gear_ratio(angles, ratios, degree)
    lla = LLA.from_table(lla_row, coeffs)
    sweep = np.linspace(angles.min(), angles.max(), 2001)
    ratio = lla.ratio(sweep)
    row = {f"c{k}": c for k, c in enumerate(coeffs)}
    row.update({"degree": degree, "residual_rms": rms, "n_points": len(angles),
                "angle_min_rad": angles.min(), "angle_max_rad": angles.max(),
                "ratio_min": ratio.min(), "ratio_min_at_rad": sweep[ratio.argmin()],
                "ratio_max": ratio.max(), "ratio_max_at_rad": sweep[ratio.argmax()],
                "mid_stroke_rad": float(lla_row["mid_stroke_rad"]),
                "ratio_mid_stroke": lla.ratio(float(lla_row["mid_stroke_rad"])),
                "no_load_speed_radps": lla.omega_max, "stall_torque_Nm": lla.torque_max, "data_table": source})
    return pd.DataFrame([row]), lla
