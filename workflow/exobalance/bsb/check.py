"""Independent check of a BSB solution: the optimal trajectory re-evaluated with Pinocchio on a
time grid much finer than the collocation grid (between the points too).

Each category's largest violation is compared with its tolerance; `max_violation` is the largest
ratio (<= 1 passes), `interval_violation` the largest in each knot interval of the mesh (where a
retry needs larger margins, bsb.solve). The trajectory comes from scipy's B-spline of the solution's control points (through the closed
chain in double contact, whose pin and pitch are checked here),
the dynamics from Pinocchio's RNEA (the planar root joint's torque is the leading foot's ground
wrench), the actuator limits from the shared functions of `exobalance.actuator`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from exobalance.mina import pinocchio_model as pm
from exobalance.mina.workspace import CLEARANCE_FOOT_POINTS, heel_up_angle

CATEGORIES = {  # name: (unit, tolerance key)
    "actuator_limit": ("fraction of the limit", "actuator_fraction"),
    "joint_limit": ("rad", "angle_rad"),
    "leading_contact_force": ("N", "force_N"),
    "leading_cop": ("Nm", "moment_Nm"),
    "trailing_contact_force": ("N", "force_N"),
    "trailing_cop": ("Nm", "moment_Nm"),
    "trailing_pin": ("m", "length_m"),
    "trailing_pitch": ("rad", "angle_rad"),
    "ground_clearance": ("m", "length_m"),
    "initial_com": ("m", "length_m"),
    "final_rest": ("rad/s or rad/s^2", "rate"),
}


@dataclass(frozen=True)
class Tolerances:
    actuator_fraction: float
    angle_rad: float
    force_N: float
    moment_Nm: float
    length_m: float
    rate: float


def check(transcription, pin_model: pin.Model, x: np.ndarray, point, points_per_interval: int,
          tolerances: Tolerances) -> dict:
    """Violations per category, max_violation, interval_violation (the largest ratio in each knot
    interval, both its ends included), final vertical ground reaction, initial COM velocity, of
    the solution x of `transcription` (a bsb.Transcription) at the COM point `point`. Pinocchio runs time
    by time; the limits are then evaluated on all times at once. A NaN counts as an infinite
    violation."""
    constraints, mesh = transcription.constraints, transcription.mesh
    chain = constraints.chain
    t = mesh.collocation_times(points_per_interval)
    Q, Qd, Qdd, W = transcription.states(x, t)
    wrench, tau, heights, metatarsal = _pinocchio_along(constraints, pin_model, Q, Qd, Qdd, W)
    fx, fy, mz = wrench.T
    lim, geometry = constraints.limits, constraints.geometry
    worst = dict.fromkeys(CATEGORIES, 0.0)
    ratio_along = np.zeros(len(t))  # the largest ratio to its tolerance at each time

    def record(name, values, at=slice(None)):
        """values: one row per time of t (or of t[at]), any number of columns."""
        values = np.asarray(values, float).reshape(len(t[at]), -1)
        along = np.where(np.isnan(values), np.inf, values).max(axis=1, initial=0.0)
        worst[name] = max(worst[name], float(along.max(initial=0.0)))
        ratio_along[at] = np.maximum(ratio_along[at], along / getattr(tolerances, CATEGORIES[name][1]))

    lower, upper = chain.params.lower, chain.params.upper
    scales = constraints.limit_scales  # the NLP's limits: the model's times these
    friction, heel_a, toe_b = lim.friction * scales["friction"], lim.heel_a * scales["heel_cop"], lim.toe_b * scales["toe_cop"]
    for j, joint in enumerate(constraints.joints):
        state = constraints.scaled_actuator_state(joint, Q[:, j], Qd[:, j], tau[:, j])
        limits = [np.broadcast_to(limit, len(t)) for limit in constraints.actuator.limits(*state)]
        record("actuator_limit", np.column_stack(limits or [np.zeros(len(t))]))
    record("joint_limit", np.c_[lower - Q, Q - upper])
    record("leading_contact_force", np.maximum(-fy, np.abs(fx) - friction * fy))
    # COP within the sole as the NLP states it: the ground moment a sole that cannot pull would
    # lack (Nm), well defined also when the foot carries almost no load
    record("leading_cop", np.maximum(mz - toe_b * fy, -heel_a * fy - mz))
    record("ground_clearance", -heights)
    if constraints.double:
        record("trailing_pin", np.abs(metatarsal - [geometry.metatarsal_x, 0.0]))
        pitch = heel_up_angle(Q.sum(axis=1) + chain.params.fixed_joint_1_rad)
        record("trailing_pitch", np.maximum(-pitch, pitch - geometry.max_heel_up))
        record("trailing_contact_force", np.maximum(-W[:, 1], np.abs(W[:, 0]) - friction * W[:, 1]))
        record("trailing_cop", np.maximum(W[:, 2] - lim.patch_c * scales["trailing_patch_cop"] * W[:, 1], -W[:, 2]))
    final_fy = float(fy[-1] + W[-1][1])  # leading plus trailing vertical reaction at t_f
    data = pin_model.createData()
    com0 = pin.centerOfMass(pin_model, data, pm.full_configuration(Q[0]), pm.full_velocity(Qd[0]))
    record("initial_com", np.abs(com0[:2] - np.asarray(point)), at=slice(0, 1))
    v0 = float(data.vcom[0][0])
    record("final_rest", np.r_[np.abs(Qd[-1]), np.abs(Qdd[-1])], at=slice(-1, None))
    ratios = {name: worst[name] / getattr(tolerances, CATEGORIES[name][1]) for name in worst}
    intervals = np.zeros(mesh.intervals)
    for of_time in mesh.time_intervals(points_per_interval):  # a time at an inner knot counts for both
        np.maximum.at(intervals, of_time, ratio_along)
    return {"violations": worst, "max_violation": max(ratios.values()), "interval_violation": intervals,
            "worst_category": max(ratios, key=ratios.get), "final_vertical_reaction_N": final_fy,
            "v_check_mps": v0}


def _pinocchio_along(constraints, pin_model: pin.Model, Q, Qd, Qdd, W):
    """Pinocchio at each time: the leading foot's ground wrench (fx, fy, mz: the planar root's
    RNEA torque), the joint torques, the heights of the body frames, the links' centres of mass
    and the clearance points (one row per time), and the trailing metatarsal point's position.
    The heights come from each time's joint placements (Pinocchio's forward kinematics), applied to
    the points' fixed positions in their joints' frames for all times at once: reading every
    frame's placement one by one from Python cost most of the check's time."""
    data = pin_model.createData()
    clearance = [pin_model.getFrameId(name) for name in CLEARANCE_FOOT_POINTS[constraints.mode]]
    metatarsal = pin_model.frames[pin_model.getFrameId("left_metatarsal")]
    frames = [pin_model.frames[pin_model.getFrameId(f"link{k}_end")] for k in range(1, 8)]
    frames += [pin_model.frames[f] for f in clearance]
    # every body point as (its joint, its position in that joint's frame)
    points = [(frame.parentJoint, frame.placement.translation) for frame in frames]
    points += [(j, pin_model.inertias[j].lever) for j in range(1, pin_model.njoints)]
    joint_of, local = np.array([j for j, _ in points]), np.array([p for _, p in points])
    wrench, tau = np.empty((len(Q), 3)), np.empty((len(Q), Q.shape[1]))
    placements = np.empty((len(Q), pin_model.njoints, 4, 4))
    for k in range(len(Q)):
        qf = pm.full_configuration(Q[k])
        pin.forwardKinematics(pin_model, data, qf)
        placements[k] = [M.homogeneous for M in data.oMi]
        velocity, acceleration = pm.full_velocity(Qd[k]), pm.full_velocity(Qdd[k])
        if constraints.double:  # the trailing wrench W acts at the metatarsal point
            at = _position(placements[k, metatarsal.parentJoint], metatarsal.placement.translation)
            fext = [pin.Force.Zero() for _ in range(pin_model.njoints)]
            f_world = pin.SE3(np.eye(3), at).act(pin.Force(np.r_[W[k, :2], 0.0], np.array([0.0, 0.0, W[k, 2]])))
            fext[7] = data.oMi[7].actInv(f_world)
            tau_full = pin.rnea(pin_model, data, qf, velocity, acceleration, fext)
        else:
            tau_full = pin.rnea(pin_model, data, qf, velocity, acceleration)
        wrench[k], tau[k] = tau_full[:3], tau_full[3:]
    heights = _position(placements[:, joint_of], local)[..., 1]
    at_metatarsal = _position(placements[:, metatarsal.parentJoint], metatarsal.placement.translation)[:, :2]
    return wrench, tau, heights, at_metatarsal


def _position(placement: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World positions of points at `local` in their joints' frames, from the joints' homogeneous
    placements (..., 4, 4); local (..., 3) broadcast against them."""
    return np.einsum("...ij,...j->...i", placement[..., :3, :3], local) + placement[..., :3, 3]
