"""The reference gait of one step (paper 000, "System Control and Experiments", Figures 7, 9, 10).

One step, with the leading (right) foot flat at the origin throughout:
- transfer (double contact): the leading leg's joints follow minimum-jerk trajectories (the body
  rotates about the leading ankle) while the trailing foot pitches heel-up about its pinned
  metatarsal point, by minimum jerk from flat to the pitch at which the trailing ankle reaches the
  toe-off plantar flexion; the trailing leg closes the loop (two-link inverse kinematics);
- swing (single contact): the swing foot passes through four waypoints (its start, back and
  front midpoints at height h_s, the foothold at stride 2 l_s); the joint angles at the
  waypoints come from inverse kinematics, the joint trajectories are minimum-jerk splines through
  them (quintic, C4 at the waypoints).
The step is periodic: the transfer starts in the mirror image (legs swapped, shifted by l_s) of the
state, pose and rates, in which the swing ends. The leading (stance) leg follows one spline through
the whole step, so the body keeps moving across the phase boundaries; only the trailing foot's
pitch rests at the ends of the transfer (the paper's point-to-point toe-off), and the swing foot
lands at rest. The boundary rates are those of least jerk (`boundary_rates`). With
gait.rest_at_phase_boundaries every joint rests at both ends of each phase instead. The stance
leg's posture at the swing waypoints, their timing and the trunk lean are not in the paper: they
come from config (gait_waypoints.csv, gait.trunk_lean_deg).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd
from scipy.interpolate import BSpline, make_interp_spline
from scipy.optimize import brentq

from exobalance.mina.chain import PlanarChain, left_leg_ik
from exobalance.mina.workspace import ContactGeometry, close_double_loop, heel_up_angle

PHASES = ("transfer", "swing")
INSIDE_TOL = 1e-3  # m or rad: a foot plate 1 mm into the ground is a shoe's compliance, not a fault


@dataclass(frozen=True)
class GaitSpec:
    swing_height: float  # m
    back_fraction: float
    front_fraction: float
    swing_duration: float  # s
    transfer_duration: float  # s
    toe_off_plantarflexion: float  # rad, trailing ankle at the end of transfer
    trunk_lean: float  # rad, forward lean of the upper body from vertical (0: upright)
    samples_per_second: float
    waypoints: pd.DataFrame  # swing waypoints: time fraction, stance ankle/knee, swing foot pitch
    rest_at_phase_boundaries: bool = False  # every joint at rest at both ends of each phase

    @classmethod
    def from_tables(cls, foot: pd.Series, waypoints: pd.DataFrame, toe_off_deg: float, trunk_lean_deg: float,
                    samples_per_second: float, rest_at_phase_boundaries: bool = False) -> "GaitSpec":
        return cls(float(foot["swing_height_m"]), float(foot["swing_back_fraction"]),
                   float(foot["swing_front_fraction"]), float(foot["swing_duration_s"]),
                   float(foot["transfer_duration_s"]), np.deg2rad(toe_off_deg), np.deg2rad(trunk_lean_deg),
                   float(samples_per_second), waypoints.sort_values("time_fraction").reset_index(drop=True),
                   bool(rest_at_phase_boundaries))


class JointMap:
    """DH <-> anatomical angles (eq. 7) for whole configurations, and the left-right mirror."""

    def __init__(self, dh_joint_map: pd.DataFrame):
        m = dh_joint_map.sort_values("dh_joint")
        self.names = [f"{r.side}_{r.anatomical_joint}" for r in m.itertuples()]
        self.sign = m["sign"].to_numpy(float)[:, None]
        self.offset = np.deg2rad(m["offset_deg"].to_numpy(float))[:, None]
        self.mirror_index = [self.names.index(self._other_side(n)) for n in self.names]

    @staticmethod
    def _other_side(name: str) -> str:
        side, joint = name.split("_")
        return f"{'left' if side == 'right' else 'right'}_{joint}"

    def to_anatomical(self, Q):
        return self.sign * Q + self.offset

    def to_dh(self, A):
        return (A - self.offset) / self.sign

    def mirror(self, Q):
        """The same posture with the legs swapped (columns of DH configurations)."""
        return self.to_dh(self.to_anatomical(Q)[self.mirror_index])

    def mirror_rates(self, Qd):
        """The same joint rates with the legs swapped (columns of DH rates)."""
        return (self.sign * Qd)[self.mirror_index] / self.sign


FREE = "free"  # min_jerk: an end acceleration left free (its natural condition for least jerk: zero jerk there)


def min_jerk(times, values, start=(None, None), end=(None, None)) -> BSpline:
    """Minimum-jerk trajectory through the waypoints (rows of `values` at `times`): the quintic
    interpolating spline with the given (velocity, acceleration) at each end, `start` and `end`
    (None: zero, so by default at rest at both ends; an acceleration FREE: left free)."""
    zero = np.zeros(np.asarray(values).shape[1:])

    def conditions(rate, acceleration):
        second = (3, zero) if acceleration is FREE else (2, zero if acceleration is None else acceleration)
        return [(1, zero if rate is None else np.asarray(rate, float)), second]

    return make_interp_spline(times, values, k=5, bc_type=(conditions(*start), conditions(*end)))


def _stance_leg(chain: PlanarChain, joints: JointMap, ankle: float, knee: float, trunk_lean: float) -> np.ndarray:
    """theta_2..4 for stance ankle and knee angles (anatomical) and the trunk's forward lean."""
    right = joints.to_dh(np.array([[ankle], [knee], [0.0], [0.0], [0.0], [0.0]]))[:2, 0]
    ang4 = -trunk_lean  # the upper body is perpendicular to link 4, so link 4 is horizontal when upright
    theta4 = ang4 - chain.params.fixed_joint_1_rad - right.sum()
    return np.array([right[0], right[1], theta4])


def _stance_at(chain: PlanarChain, joints: JointMap, spec: GaitSpec, waypoint: str) -> np.ndarray:
    """theta_2..4 of the stance leg at a swing waypoint (gait_waypoints.csv)."""
    row = spec.waypoints.set_index("waypoint").loc[waypoint]
    return _stance_leg(chain, joints, np.deg2rad(row["stance_ankle_deg"]), np.deg2rad(row["stance_knee_deg"]),
                       spec.trunk_lean)


def _swing_leg(chain: PlanarChain, right: np.ndarray, sole: np.ndarray, heel_up: float) -> np.ndarray:
    """The full configuration with the left sole point at `sole` and pitch `heel_up`, on the knee
    branch that lies within the joint limits."""
    ang7 = -np.pi / 2 - heel_up
    ankle = sole - chain.params.lengths[6] * np.array([np.cos(ang7), np.sin(ang7)])
    for Q in left_leg_ik(chain, right[:, None], ankle[:, None], np.array([ang7])):
        if _within(chain, Q[:, 0]):
            return Q[:, 0]
    raise ValueError(f"gait waypoint unreachable within the joint limits: swing sole at {sole.round(3)} m, "
                     f"stance leg theta_2..4 = {np.rad2deg(right).round(1)} deg")


def swing_waypoints(chain: PlanarChain, joints: JointMap, spec: GaitSpec, geometry: ContactGeometry,
                    start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Times and DH configurations (k x 6) of the swing waypoints; the first is the end of transfer."""
    wp = spec.waypoints
    targets = {"back_mid": np.array([-spec.back_fraction * geometry.step_length, spec.swing_height]),
               "front_mid": np.array([spec.front_fraction * geometry.step_length, spec.swing_height]),
               "foothold": np.array([geometry.step_length, 0.0])}
    poses = [start]
    for r in wp.itertuples():
        if r.waypoint != "swing_start":
            right = _stance_at(chain, joints, spec, r.waypoint)
            poses.append(_swing_leg(chain, right, targets[r.waypoint], np.deg2rad(r.swing_foot_pitch_deg)))
    return wp["time_fraction"].to_numpy() * spec.swing_duration, np.array(poses)


def _within(chain: PlanarChain, q: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(q)) and np.all(q >= chain.params.lower - 1e-9)
                and np.all(q <= chain.params.upper + 1e-9))


def transfer_pose(chain: PlanarChain, geometry: ContactGeometry, leading: np.ndarray, heel_up: float) -> np.ndarray:
    """The configuration with the leading leg at `leading` (theta_2..4) and the trailing foot pinned
    at its metatarsal point with pitch `heel_up`, on the knee branch within the joint limits."""
    branches = close_double_loop(chain, geometry, leading[:, None], np.array([heel_up]))
    for Q in branches:
        if _within(chain, Q[:, 0]):
            return Q[:, 0]
    best = min(branches, key=lambda Q: np.nan_to_num(np.abs(Q[:, 0]).sum(), nan=np.inf))[:, 0]
    raise ValueError(f"transfer: the trailing leg cannot reach its pinned foot within the joint limits at "
                     f"heel-up {np.rad2deg(heel_up):.1f} deg, leading leg {np.rad2deg(leading).round(1)} deg "
                     f"(closest: {np.rad2deg(best).round(1)} deg)")


def toe_off_pitch(chain: PlanarChain, joints: JointMap, geometry: ContactGeometry, leading: np.ndarray,
                  plantarflexion: float) -> float:
    """The trailing foot's heel-up pitch at which its ankle reaches `plantarflexion` (anatomical),
    with the leading leg at `leading`: scan the pitches the trailing leg can reach, then refine."""
    def ankle_error(heel_up):
        return joints.to_anatomical(transfer_pose(chain, geometry, leading, heel_up)[:, None])[5, 0] - plantarflexion

    def error_or_nan(heel_up):
        try:
            return ankle_error(heel_up)
        except ValueError:
            return np.nan

    pitches = np.linspace(0.0, geometry.max_heel_up - 1e-6, 361)
    errors = np.array([error_or_nan(a) for a in pitches])
    crossing = np.flatnonzero(np.isfinite(errors[:-1]) & np.isfinite(errors[1:]) & (errors[:-1] * errors[1:] <= 0))
    if not len(crossing):
        reach = np.rad2deg(errors[np.isfinite(errors)] + plantarflexion)
        span = f"{reach.min():.1f} to {reach.max():.1f} deg" if len(reach) else "none"
        raise ValueError(f"transfer: the trailing ankle cannot reach the toe-off plantar flexion "
                         f"{np.rad2deg(plantarflexion):.1f} deg at the swing start pose (reachable: {span})")
    k = crossing[0]
    return brentq(ankle_error, pitches[k], pitches[k + 1], xtol=1e-12)


def _sample_times(duration: float, samples_per_second: float) -> np.ndarray:
    return np.linspace(0.0, duration, int(round(duration * samples_per_second)) + 1)


def generate(chain: PlanarChain, joints: JointMap, spec: GaitSpec, geometry: ContactGeometry) -> pd.DataFrame:
    """Joint trajectories of one step: t_s, phase, DH angles theta_k_rad and rates theta_k_radps."""
    foothold_pitch = spec.waypoints.set_index("waypoint").loc["foothold", "swing_foot_pitch_deg"]
    end_pose = _swing_leg(chain, _stance_at(chain, joints, spec, "foothold"), np.array([geometry.step_length, 0.0]),
                          np.deg2rad(foothold_pitch))
    pitch_end = toe_off_pitch(chain, joints, geometry, _stance_at(chain, joints, spec, "swing_start"),
                              spec.toe_off_plantarflexion)
    rates = np.zeros(3) if spec.rest_at_phase_boundaries else landing_rates(joints, end_pose, spec)
    return _step(chain, joints, spec, geometry, end_pose, pitch_end, rates)


def _step(chain: PlanarChain, joints: JointMap, spec: GaitSpec, geometry: ContactGeometry, end_pose: np.ndarray,
          pitch_end: float, stance_end_rates: np.ndarray) -> pd.DataFrame:
    """The step whose stance leg lands with the rates `stance_end_rates` (theta_2..4 at the end of
    the swing). The transfer starts in the mirror image of the end state, pose and rates, the swing
    foot at rest at landing. rest_at_phase_boundaries: every joint at rest at both ends of each
    phase (a spline per phase)."""
    Tt, Ts = spec.transfer_duration, spec.swing_duration
    transfer_start = joints.mirror(end_pose[:, None])[:, 0]
    swing_rates = resting_foot_rates(chain, end_pose, stance_end_rates)
    start_rates = joints.mirror_rates(np.r_[stance_end_rates, swing_rates][:, None])[:3, 0]
    wp = spec.waypoints
    stance = np.array([_stance_at(chain, joints, spec, w) for w in wp["waypoint"]])
    if spec.rest_at_phase_boundaries:  # the transfer's own spline; the swing has one of all joints
        leading = min_jerk([0.0, Tt], np.vstack([transfer_start[:3], stance[0]]))
    else:  # one spline through the whole step: the stance leg keeps moving at the phase boundaries
        leading = min_jerk(np.r_[0.0, Tt + wp["time_fraction"].to_numpy() * Ts], np.vstack([transfer_start[:3], stance]),
                           (start_rates, None), (stance_end_rates, None))
    pitch = min_jerk([0.0, Tt], np.array([[0.0], [pitch_end]]))  # the point-to-point toe-off, at rest at both ends

    def pose(t):
        return transfer_pose(chain, geometry, leading(t), float(pitch(t)[0]))

    h = 1e-6  # rates by central differences of the closed-form pose (accurate to ~1e-9 rad/s)
    t_transfer = _sample_times(Tt, spec.samples_per_second)
    transfer_q = np.array([pose(t) for t in t_transfer])
    transfer_qd = np.array([(pose(min(t + h, Tt)) - pose(max(t - h, 0.0))) / (min(t + h, Tt) - max(t - h, 0.0))
                            for t in t_transfer])

    # swing: the swing leg by minimum jerk through its waypoints from the end of transfer, landing at rest
    times, poses = swing_waypoints(chain, joints, spec, geometry, transfer_q[-1])
    t_swing = _sample_times(Ts, spec.samples_per_second)
    if spec.rest_at_phase_boundaries:
        swing = min_jerk(times, poses)
        swing_q, swing_qd = swing(t_swing), swing(t_swing, 1)
    else:
        swing = min_jerk(times, poses[:, 3:], (transfer_qd[-1, 3:], FREE), (swing_rates, FREE))
        swing_q = np.c_[leading(Tt + t_swing), swing(t_swing)]
        swing_qd = np.c_[leading(Tt + t_swing, 1), swing(t_swing, 1)]
    frames = [joint_table(t, phase, q.T, qd.T, joints)
              for phase, t, q, qd in (("transfer", t_transfer, transfer_q, transfer_qd),
                                      ("swing", Tt + t_swing, swing_q, swing_qd))]
    return pd.concat(frames, ignore_index=True)


def resting_foot_rates(chain: PlanarChain, q: np.ndarray, stance_rates: np.ndarray) -> np.ndarray:
    """The swing leg's rates (theta_5..7) that keep the swing foot at rest (its sole point and its
    pitch) at configuration q while the stance leg moves with `stance_rates` (theta_2..4)."""
    qs = ca.SX.sym("q", 6)
    angles = chain.frames(qs)[1]
    foot = ca.vertcat(chain.point(qs, ca.DM.zeros(2)), angles[angles.numel() - 1])
    jacobian = np.asarray(ca.Function("foot_jacobian", [qs], [ca.jacobian(foot, qs)])(q))
    return -np.linalg.solve(jacobian[:, 3:], jacobian[:, :3] @ np.asarray(stance_rates, float))


def landing_rates(joints: JointMap, end_pose: np.ndarray, spec: GaitSpec) -> np.ndarray:
    """The stance leg's rates (theta_2..4) at landing: its mean rates through the stance, from the
    transfer's start (the mirror image of the landing pose) to the landing, so that the leading
    leg's one spline through the step moves at its average pace at both ends."""
    start = joints.mirror(end_pose[:, None])[:3, 0]
    return (end_pose[:3] - start) / (spec.transfer_duration + spec.swing_duration)


def joint_table(t, phase, Q: np.ndarray, Qd: np.ndarray, joints: JointMap) -> pd.DataFrame:
    """t_s, phase, anatomical angles and rates per joint, DH angles and rates (Q, Qd: 6 x n)."""
    table = pd.DataFrame({"t_s": t, "phase": phase})
    anatomical, anatomical_rate = joints.to_anatomical(Q), joints.sign * Qd
    for k, name in enumerate(joints.names):
        table[f"{name}_rad"] = anatomical[k]
        table[f"{name}_radps"] = anatomical_rate[k]
    for k in range(6):
        table[f"theta_{k + 2}_rad"] = Q[k]
        table[f"theta_{k + 2}_radps"] = Qd[k]
    return table


def dh_columns(table: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    q = table[[f"theta_{k}_rad" for k in range(2, 8)]].to_numpy().T
    qd = table[[f"theta_{k}_radps" for k in range(2, 8)]].to_numpy().T
    return q, qd


def from_measured(measured: pd.DataFrame, joints: JointMap) -> pd.DataFrame:
    """Joint trajectories from measured anatomical angles (deg) over time; rates from a cubic
    spline of each phase's samples."""
    frames = []
    for phase in PHASES:
        part = measured[measured["phase"] == phase].sort_values("t_s")
        if len(part) < 4:
            raise ValueError(f"measured gait: phase '{phase}' needs at least 4 samples, has {len(part)}")
        t = part["t_s"].to_numpy()
        A = np.deg2rad(part[[f"{name}_deg" for name in joints.names]].to_numpy().T)
        Ad = make_interp_spline(t, A.T, k=3)(t, 1).T
        frames.append(joint_table(t, phase, joints.to_dh(A), Ad / joints.sign, joints))
    return pd.concat(frames, ignore_index=True)


def toe_patch_bend(chain: PlanarChain, geometry: ContactGeometry, phase: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The trailing (swing) foot's toe patch bend at the metatarsal point (rad, toe up) per sample.
    Transfer: the toe patch lies flat on the ground (bend = heel-up pitch). Swing: unloaded at
    toe-off, the toe patch rests on the ground while the foot rises, until the plate is straight;
    from then on it stays straight (the assumption stated in gait_waypoints.csv)."""
    ang7 = np.asarray(chain.frames(q)[1]).reshape(-1, 7)[:, 6]
    pitch = heel_up_angle(ang7)
    metatarsal_y = np.asarray(chain.point(q, geometry.metatarsal_local))[1]
    # the bend that keeps the front edge on the ground: the toe patch at asin(y / c) below the horizontal
    resting = pitch - np.arcsin(np.clip(metatarsal_y / geometry.patch_c, -1.0, 1.0))
    bend = np.where(phase == "transfer", pitch, 0.0)
    swing = np.flatnonzero(phase == "swing")
    straight = swing[resting[swing] <= 0.0]
    release = straight[0] if len(straight) else swing[-1] + 1
    bend[swing[swing < release]] = resting[swing[swing < release]]
    return bend


def com_trajectory(chain: PlanarChain, trajectories: pd.DataFrame, geometry: ContactGeometry) -> pd.DataFrame:
    """COM position and velocity along the joint trajectories, with the swing foot, the trailing
    foot's heel-up pitch and its toe patch bend."""
    q, qd = dh_columns(trajectories)
    com = np.asarray(chain.com(q))
    vcom = np.asarray(chain.com_velocity(q, qd))
    sole = np.asarray(chain.point(q, np.zeros(2)))
    ang7 = np.asarray(chain.frames(q)[1]).reshape(-1, 7)[:, 6]
    return pd.DataFrame({"t_s": trajectories["t_s"], "phase": trajectories["phase"],
                         "com_x_m": com[0], "com_y_m": com[1], "com_vx_mps": vcom[0], "com_vy_mps": vcom[1],
                         "left_sole_x_m": sole[0], "left_sole_y_m": sole[1],
                         "left_heel_up_rad": heel_up_angle(ang7),
                         "left_toe_bend_rad": toe_patch_bend(chain, geometry, trajectories["phase"].to_numpy(), q)})


def walking_checks(trajectories: pd.DataFrame, com: pd.DataFrame) -> list[tuple]:
    """Whether the step walks: the smallest COM X velocity inside the swing (its end samples left
    out), the stance (right) hip's largest flexion back during single support (0: it extends
    monotonically, to INSIDE_TOL), and the COM velocity at each phase boundary."""
    swing = (com["phase"] == "swing").to_numpy()
    hip = trajectories.loc[swing, "right_hip_rad"].to_numpy()  # anatomical: extension increases it
    reversal = float(np.max(np.maximum.accumulate(hip) - hip))
    rows = [("swing_com_vx_min", com.loc[swing, "com_vx_mps"].iloc[1:-1].min(), "m/s",
             "smallest COM X velocity inside the swing (its first and last samples left out)"),
            ("stance_hip_flexion_reversal_max", reversal, "rad",
             "largest flexion of the stance hip back from its most extended angle so far in single support"),
            ("stance_hip_extends_monotonically", float(reversal <= INSIDE_TOL), "1",
             f"1 when the stance hip extends through single support (reversal at most {INSIDE_TOL:g} rad)")]
    transfer = com[com["phase"] == "transfer"]
    for name, sample in (("transfer_start", com.iloc[0]), ("toe_off", transfer.iloc[-1]), ("foothold", com.iloc[-1])):
        rows += [(f"com_vx_at_{name}", sample["com_vx_mps"], "m/s", f"COM X velocity at the {name.replace('_', ' ')}"),
                 (f"com_vy_at_{name}", sample["com_vy_mps"], "m/s", f"COM Y velocity at the {name.replace('_', ' ')}")]
    return rows


def checks(chain: PlanarChain, trajectories: pd.DataFrame, com: pd.DataFrame, contacts: dict,
           geometry: ContactGeometry, duration: float) -> pd.DataFrame:
    """The gait's figures and checks: speed, mean COM height, joint limits and contact kinematics
    of each phase, the share of the phase inside its workspace (its configuration meets both to
    INSIDE_TOL, so its COM is a point of that workspace), the swing foot at its foothold."""
    q, _ = dh_columns(trajectories)
    p = chain.params
    rows = [("walking_speed", geometry.step_length / duration, "m/s", "one step of l_s per transfer + swing"),
            ("mean_com_height", np.trapezoid(com["com_y_m"], com["t_s"]) / (com["t_s"].iloc[-1] - com["t_s"].iloc[0]),
             "m", "time average over the step")]
    limit_excess = np.maximum(np.maximum(p.lower[:, None] - q, q - p.upper[:, None]), 0).max(axis=0)
    bend = com["left_toe_bend_rad"].to_numpy()
    for phase, mode in (("transfer", "double"), ("swing", "single")):
        sel = (trajectories["phase"] == phase).to_numpy()
        rows += [(f"{phase}_joint_limit_excess_max", limit_excess[sel].max(), "rad", "0 when within the DH bounds"),
                 (f"{phase}_contact_violation_max", contacts[mode].violation(q[:, sel], bend[sel]).max(), "m or rad",
                  f"{mode} contact kinematics with the toe patch's bend; 0 when met"),
                 (f"{phase}_inside_{mode}_workspace_fraction",
                  ((limit_excess[sel] <= INSIDE_TOL) & (contacts[mode].violation(q[:, sel]) <= INSIDE_TOL)).mean(),
                  "1", f"share of samples meeting the {mode} workspace's constraints (a straight swing foot "
                  f"plate) to {INSIDE_TOL:g} m or rad")]
    swing = com[com["phase"] == "swing"]
    rows.append(("swing_toe_release_time", swing.loc[swing["left_toe_bend_rad"] <= 0.0, "t_s"].min()
                 - swing["t_s"].iloc[0], "s", "from toe-off until the swing foot's plate is straight and its toe "
                 "leaves the ground"))
    rows += walking_checks(trajectories, com)
    end = swing.iloc[-1]
    rows += [("swing_end_foothold_error", float(np.hypot(end.left_sole_x_m - geometry.step_length, end.left_sole_y_m)),
              "m", "distance of the swing sole point from the foothold (l_s, 0)"),
             ("transfer_heel_up_min", com.loc[com["phase"] == "transfer", "left_heel_up_rad"].min(), "rad",
              "trailing foot pitch, >= 0 heel up"),
             ("transfer_heel_up_max", com.loc[com["phase"] == "transfer", "left_heel_up_rad"].max(), "rad",
              "trailing foot pitch at toe-off")]
    return pd.DataFrame(rows, columns=["quantity", "value", "unit", "meaning"])
