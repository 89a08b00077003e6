"""The Linear Linkage Actuator (LLA) and the combined torque-velocity limits (paper 000, eqs. 1-13).

Pure functions shared by the NLPs, the independent checks and the tests. They accept floats, numpy
arrays or CasADi expressions alike. Every limit is returned in normalized form g <= 0: the value
is the fractional excess over the limit (0.1 = 10 % beyond it).
"""
from __future__ import annotations

import dataclasses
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
        return normalized_limits(self.usage(theta_a, theta_a_dot, tau_a))

    def hexagon(self, theta_a) -> np.ndarray:
        """The six vertices (tau_A, theta_A_dot) of the feasible region at theta_A, counterclockwise."""
        r = self.ratio(theta_a)
        tau, vel = self.torque_max * r, self.omega_max / r
        return np.array([[tau, 0.0], [0.0, vel], [-tau, vel], [-tau, 0.0], [0.0, -vel], [tau, -vel]])


def normalized_limits(usage: list) -> list:
    """Quantities within [-1, 1] as two normalized constraints g <= 0 each (u - 1, -u - 1)."""
    return [g for u in usage for g in (u - 1, -u - 1)]


@dataclass(frozen=True)
class FixedRatio:
    """A motor and a fixed-ratio gearbox at the joint (paper 002's actuator generations): the LLA's
    limits with a constant ratio (eqs. 1-3: speed, motor torque and the torque-speed line) and the
    output's structural peak torque. The line runs from the motor's peak torque at stall to zero
    at its no-load speed, taken as the peak output speed times the ratio: the speed the working
    voltage allows (paper 002: "the motor's velocity output was limited by working voltage")."""
    gear_ratio: float
    omega_max: float  # rad/s, motor no-load speed
    torque_max: float  # Nm, motor peak torque
    output_torque_max: float  # Nm, structural peak torque at the output

    @classmethod
    def from_table(cls, row: pd.Series, stall_torque_scale: float = 1.0) -> "FixedRatio":
        """From a row of tables.es_actuator_generations (ValueError naming a missing column)."""
        needed = ("transmission_ratio", "motor_peak_torque_Nm", "peak_torque_limit_Nm", "peak_output_speed_rpm")
        missing = [c for c in needed if pd.isna(row.get(c))]
        if missing:
            raise ValueError(f"es_actuator_generations: generation {int(row['generation'])} ({row['device']}) gives no "
                             f"{', '.join(missing)}: "
                             f"a fixed-ratio actuator needs {', '.join(needed)}")
        ratio = float(row["transmission_ratio"])
        return cls(gear_ratio=ratio, omega_max=float(row["peak_output_speed_rpm"]) * RPM * ratio,
                   torque_max=float(row["motor_peak_torque_Nm"]) * stall_torque_scale,
                   output_torque_max=float(row["peak_torque_limit_Nm"]))

    def usage(self, theta_a, theta_a_dot, tau_a):
        """Motor speed / no-load speed, motor torque / peak torque, their sum (the torque-speed
        line) and output torque / structural peak, each within [-1, 1]."""
        speed = theta_a_dot * self.gear_ratio / self.omega_max
        load = tau_a / (self.torque_max * self.gear_ratio)
        return [speed, load, speed + load, tau_a / self.output_torque_max]

    def limits(self, theta_a, theta_a_dot, tau_a):
        return normalized_limits(self.usage(theta_a, theta_a_dot, tau_a))


@dataclass(frozen=True)
class NoActuatorLimits:
    """No actuator limits: any joint torque at any speed (human passive torques and contact only),
    the upper bound every actuator's boundary lies below."""

    def usage(self, theta_a, theta_a_dot, tau_a):
        return []

    def limits(self, theta_a, theta_a_dot, tau_a):
        return []


ACTUATOR_MODELS = ("lla", "fixed_ratio", "none")


def joint_actuator(tables: dict, spec: dict, gear_ratio_degree: int):
    """The BSB's joint actuator model (config bsb.actuator): 'lla' (paper 000's LLA, its ratio
    fitted to the gear ratio data), 'fixed_ratio' (the generation's row of
    es_actuator_generations) or 'none'; the motor's stall (peak) torque times stall_torque_scale."""
    model, scale = spec["model"], float(spec["stall_torque_scale"])
    if model == "lla":
        _, lla = fit_table(tables["gear_ratio_data"], tables["lla_actuator"].iloc[0], gear_ratio_degree, "")
        return dataclasses.replace(lla, torque_max=lla.torque_max * scale)
    if model == "fixed_ratio":
        generations = tables["es_actuator_generations"].set_index("generation", drop=False)
        if spec["generation"] not in generations.index:
            raise ValueError(f"bsb.actuator.generation {spec['generation']} is not a row of es_actuator_generations "
                             f"(generations {sorted(generations.index)})")
        return FixedRatio.from_table(generations.loc[spec["generation"]], scale)
    if model == "none":
        return NoActuatorLimits()
    raise ValueError(f"bsb.actuator.model must be one of {ACTUATOR_MODELS}, got {model!r}")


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

    @property
    def name(self) -> str:
        return f"{self.side}_{self.anatomical_joint}"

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

    def limits(self, actuator, theta, theta_dot, tau):
        """Eqs. 9, 12, 13 as normalized constraints g <= 0 in DH joint space (six for the LLA)."""
        return actuator.limits(*self.actuator_state(theta, theta_dot, tau))

    def usage(self, actuator, theta, theta_dot, tau):
        """Eqs. 9, 12, 13 as quantities within [-1, 1] (the actuator's usage) in DH joint space."""
        return actuator.usage(*self.actuator_state(theta, theta_dot, tau))

    def actuator_state(self, theta, theta_dot, tau):
        """(theta_A, theta_A rate, tau_A) in actuator space."""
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
