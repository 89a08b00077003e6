"""Independent check of a BSB solution: the optimal trajectory re-evaluated with Pinocchio on a
time grid much finer than the collocation grid (between the points too).

Each category's largest violation is compared with its tolerance; `max_violation` is the largest
ratio (<= 1 passes). The trajectory comes from scipy's B-spline of the solution's control points (through the closed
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


def check(problem, pin_model: pin.Model, x: np.ndarray, point, points_per_interval: int,
          tolerances: Tolerances) -> dict:
    """Violations per category, max_violation, final vertical ground reaction, initial COM velocity,
    of the solution x of `problem` (a bsb.BSBProblem) at the COM point `point`."""
    mesh, chain = problem.mesh, problem.chain
    t = mesh.collocation_times(points_per_interval)
    Q, Qd, Qdd, W = problem.states(x, t)
    data = pin_model.createData()
    lim, geometry = problem.limits, problem.geometry
    clearance = [pin_model.getFrameId(name) for name in CLEARANCE_FOOT_POINTS[problem.contact.mode]]
    metatarsal = pin_model.getFrameId("left_metatarsal")
    bodies = [pin_model.getFrameId(f"link{k}_end") for k in range(1, 8)]
    worst = dict.fromkeys(CATEGORIES, 0.0)

    def record(name, value):
        worst[name] = max(worst[name], float(value))

    lower, upper = chain.params.lower, chain.params.upper
    scales = problem.limit_scales  # the NLP's limits: the model's times these
    friction, heel_a, toe_b = lim.friction * scales["friction"], lim.heel_a * scales["heel_cop"], lim.toe_b * scales["toe_cop"]
    for k in range(len(t)):
        q, qd, qdd, w = Q[k], Qd[k], Qdd[k], W[k]
        qf = pm.full_configuration(q)
        pin.framesForwardKinematics(pin_model, data, qf)
        fext = [pin.Force.Zero() for _ in range(pin_model.njoints)]
        if problem.double:
            at = data.oMf[metatarsal].translation
            f_world = pin.SE3(np.eye(3), at).act(pin.Force(np.r_[w[:2], 0.0], np.array([0.0, 0.0, w[2]])))
            fext[7] = data.oMi[7].actInv(f_world)
        tau_full = pin.rnea(pin_model, data, qf, pm.full_velocity(qd), pm.full_velocity(qdd), fext)
        fx, fy, mz = tau_full[:3]
        tau = tau_full[3:]
        for j, joint in enumerate(problem.joints):
            state = problem.scaled_actuator_state(joint, q[j], qd[j], tau[j])
            record("actuator_limit", max(problem.actuator.limits(*state), default=0.0))
        record("joint_limit", max(np.max(lower - q), np.max(q - upper)))
        record("leading_contact_force", max(-fy, abs(fx) - friction * fy))
        # COP within the sole as the NLP states it: the ground moment a sole that cannot pull would
        # lack (Nm), well defined also when the foot carries almost no load
        record("leading_cop", max(mz - toe_b * fy, -heel_a * fy - mz))
        heights = [data.oMf[b].translation[1] for b in bodies]
        heights += [data.oMi[j].act(pin_model.inertias[j].lever)[1] for j in range(1, pin_model.njoints)]
        heights += [data.oMf[f].translation[1] for f in clearance]
        record("ground_clearance", -min(heights))
        if problem.double:
            pin_error = data.oMf[metatarsal].translation[:2] - [geometry.metatarsal_x, 0.0]
            record("trailing_pin", np.abs(pin_error).max())
            pitch = heel_up_angle(np.sum(q) + chain.params.fixed_joint_1_rad)
            record("trailing_pitch", max(-pitch, pitch - geometry.max_heel_up))
            record("trailing_contact_force", max(-w[1], abs(w[0]) - friction * w[1]))
            record("trailing_cop", max(w[2] - lim.patch_c * scales["trailing_patch_cop"] * w[1], -w[2]))
    final_fy = float(fy + W[-1][1])  # leading plus trailing vertical reaction at t_f
    com0 = pin.centerOfMass(pin_model, data, pm.full_configuration(Q[0]), pm.full_velocity(Qd[0]))
    record("initial_com", np.abs(com0[:2] - np.asarray(point)).max())
    v0 = float(data.vcom[0][0])
    record("final_rest", max(np.abs(Qd[-1]).max(), np.abs(Qdd[-1]).max()))
    ratios = {name: worst[name] / getattr(tolerances, CATEGORIES[name][1]) for name in worst}
    return {"violations": worst, "max_violation": max(ratios.values()),
            "worst_category": max(ratios, key=ratios.get), "final_vertical_reaction_N": final_fy,
            "v_check_mps": v0}
