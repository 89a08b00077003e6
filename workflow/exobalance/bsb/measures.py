"""The balance measures people already use, beside the BSB on its own grid (stage balance_measures).

- The linear inverted pendulum (LIP) at the grid point's COM height y, omega0 = sqrt(g / y): a
  state (x, v) is capturable without a step when its extrapolated centre of mass (Hof's XCoM,
  x + v / omega0, the LIP's capture point) lies in the base of support [u_rear, u_front], so
  v in [omega0 (u_rear - x), omega0 (u_front - x)] (Hof, Gazendam and Sinke 2005; Pratt et al.
  2006). The base of support is the NLP's: single contact the stance foot from its heel to its
  front edge, double contact from the trailing toe patch's rear edge (the metatarsal point) to the
  leading foot's front edge.
- The LIP with a flywheel (Pratt et al. 2006): a torque tau on the flywheel moves the centroidal
  moment pivot by tau / (m g). Spun with tau_max for t1 and stopped with -tau_max for t1 (its
  angle then tau_max t1^2 / I), it moves the capture point by
  Delta = tau_max / (m g) (1 - exp(-omega0 t1))^2 beyond each edge. Here the flywheel is the upper
  body, a point mass rotating about the stance hip (I = m_4 r^2 at the grid point's reaching
  configuration), tau_max the smaller of the stance hip's two torque bounds at zero speed there
  (the spin needs one, the stop the other), the angle the hip's room to its nearer joint bound.
- The margin of stability of a gait (Hof et al. 2005): the XCoM's distance to the front edge
  (forward) and to the rear edge (backward) of the phase's base of support.
- The BSB's area in the (X, v) plane and its change per 1 % of each limit, from the sensitivities
  the BSB tables carry (d v_extreme / d ln(limit)).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from exobalance.bsb.summary import PHASE_MODES, SENSITIVITY_PREFIX, SENSITIVITY_SUFFIX, envelope, inside
from exobalance.mina.chain import PlanarChain
from exobalance.mina.workspace import ContactGeometry

HIP = 2  # index of the stance (right) hip among the DH joints theta_2..7


def support_edges(geometry: ContactGeometry, mode: str) -> tuple[float, float]:
    """(rear, front) X of the base of support of a contact mode (the NLP's contact geometry)."""
    rear = -geometry.heel_a if mode == "single" else geometry.metatarsal_x
    return rear, geometry.toe_b


def lip_bounds(x, y, gravity: float, edges: tuple[float, float], margin=0.0) -> tuple[np.ndarray, np.ndarray]:
    """(backward, forward) COM X velocity bounds of zero-step capturability of the LIP at COM (x, y):
    the XCoM x + v / omega0 within the base of support `edges`, widened by `margin` on both sides."""
    omega = np.sqrt(gravity / np.asarray(y, float))
    x = np.asarray(x, float)
    return omega * (edges[0] - margin - x), omega * (edges[1] + margin - x)


def flywheel_margin(torque, inertia, angle, mass: float, gravity: float, y) -> np.ndarray:
    """Delta (m): how far the flywheel moves the capture point beyond an edge (module docstring)."""
    omega = np.sqrt(gravity / np.asarray(y, float))
    spin_time = np.sqrt(np.asarray(angle, float) * np.asarray(inertia, float) / np.asarray(torque, float))
    return np.asarray(torque, float) / (mass * gravity) * (1.0 - np.exp(-omega * spin_time)) ** 2


def flywheel_parameters(chain: PlanarChain, reach: np.ndarray, hip_limits: pd.DataFrame) -> pd.DataFrame:
    """Per reaching configuration (rows of `reach`, theta_2..7): the upper body's inertia about the
    stance hip (point mass), the smaller of the stance hip's torque bounds at zero speed
    (hip_limits: the actuator stage's joint_limits rows of that joint) and the hip's room to its
    nearer joint bound."""
    p = chain.params
    positions, angles = chain.frames(reach.T)
    n = len(reach)
    positions = np.asarray(positions).reshape(2, n, 7)
    angles = np.asarray(angles).reshape(n, 7)
    c, s = np.cos(angles[:, 3]), np.sin(angles[:, 3])
    com = positions[:, :, 3] + np.vstack([c * p.coms[3, 0] - s * p.coms[3, 1], s * p.coms[3, 0] + c * p.coms[3, 1]])
    inertia = p.masses[3] * np.sum((com - positions[:, :, 2]) ** 2, axis=0)
    limits = hip_limits.sort_values("theta_rad")
    theta = reach[:, HIP]
    torque = np.minimum(np.abs(np.interp(theta, limits["theta_rad"], limits["torque_lower_Nm"])),
                        np.abs(np.interp(theta, limits["theta_rad"], limits["torque_upper_Nm"])))
    room = np.maximum(np.minimum(p.upper[HIP] - theta, theta - p.lower[HIP]), 0.0)  # a pose at its bound: none
    return pd.DataFrame({"upper_body_inertia_kgm2": inertia, "hip_torque_Nm": torque, "hip_room_rad": room})


COMPARISON_COLUMNS = ["mode", "com_x_m", "com_y_m", "bsb_backward_mps", "bsb_forward_mps", "bsb_status_backward",
                      "bsb_status_forward", "lip_backward_mps", "lip_forward_mps", "flywheel_backward_mps",
                      "flywheel_forward_mps", "flywheel_margin_m", "upper_body_inertia_kgm2", "hip_torque_Nm",
                      "hip_room_rad", "lip_minus_bsb_backward_mps", "lip_minus_bsb_forward_mps"]


def comparison(results: pd.DataFrame, grid: pd.DataFrame, chain: PlanarChain, geometry: ContactGeometry,
               hip_limits: pd.DataFrame, mode: str) -> pd.DataFrame:
    """Per grid point of the mode's BSB table: the BSB's backward and forward extrema (NaN where the
    direction is not balanced), the LIP's (XCoM) and the flywheel LIP's bounds, and their
    differences to the BSB (lip_minus_bsb_*: > 0 where the LIP allows more)."""
    gravity, mass = chain.params.gravity, chain.params.total_mass
    rows = [pd.DataFrame(columns=COMPARISON_COLUMNS)]  # a mode without points: typed and empty
    for y in sorted(set(results["com_y_m"])):
        env = envelope(results, y)
        at = grid[np.isclose(grid["com_y_m"], y)]
        at = at.set_index(at["com_x_m"].round(9))
        reach = at.loc[env["com_x_m"].round(9), [f"theta_{k}_rad" for k in range(2, 8)]].to_numpy(float)
        fly = flywheel_parameters(chain, reach, hip_limits)
        delta = flywheel_margin(fly["hip_torque_Nm"], fly["upper_body_inertia_kgm2"], fly["hip_room_rad"], mass,
                                gravity, y)
        edges = support_edges(geometry, mode)
        lip = lip_bounds(env["com_x_m"], y, gravity, edges)
        flywheel = lip_bounds(env["com_x_m"], y, gravity, edges, delta)
        table = pd.DataFrame({"mode": mode, "com_x_m": env["com_x_m"], "com_y_m": y,
                              "bsb_backward_mps": env["v_backward_mps"].where(env["backward_status"] == "balanced"),
                              "bsb_forward_mps": env["v_forward_mps"].where(env["forward_status"] == "balanced"),
                              "bsb_status_backward": env["backward_status"], "bsb_status_forward": env["forward_status"],
                              "lip_backward_mps": lip[0], "lip_forward_mps": lip[1],
                              "flywheel_backward_mps": flywheel[0], "flywheel_forward_mps": flywheel[1],
                              "flywheel_margin_m": delta, **fly})
        for side in ("backward", "forward"):
            table[f"lip_minus_bsb_{side}_mps"] = table[f"lip_{side}_mps"] - table[f"bsb_{side}_mps"]
        rows.append(table)
    return pd.concat(rows, ignore_index=True).astype({c: float for c in COMPARISON_COLUMNS
                                                       if c not in ("mode", "bsb_status_backward", "bsb_status_forward")})


def _interval_overlap(lo_a, hi_a, lo_b, hi_b) -> np.ndarray:
    return np.maximum(np.minimum(hi_a, hi_b) - np.maximum(lo_a, lo_b), 0.0)


def agreement(table: pd.DataFrame, spacing: float) -> pd.DataFrame:
    """Per mode, row and measure (lip, flywheel), over the points where the BSB is known in both
    directions (balanced, or no balanced state: an empty interval): the BSB's velocity interval
    the measure calls unbalanced (it is conservative there) and the states it calls balanced that
    the BSB does not (it is optimistic there: the dangerous side), as areas in the (X, v) plane
    (m^2/s: the intervals' lengths times the grid spacing) and as shares of the BSB's area; and
    per direction the mean over the balanced points of the measure's bound minus the BSB's (m/s;
    forward > 0 and backward < 0: the measure allows more there)."""
    rows = []
    for (mode, y), part in table.groupby(["mode", "com_y_m"]):
        known = part[part["bsb_status_forward"].isin(["balanced", "no_balanced_state"])
                     & part["bsb_status_backward"].isin(["balanced", "no_balanced_state"])]
        balanced = (known["bsb_status_forward"] == "balanced") & (known["bsb_status_backward"] == "balanced")
        lo = known["bsb_backward_mps"].where(balanced, 0.0).to_numpy()
        hi = known["bsb_forward_mps"].where(balanced, 0.0).to_numpy()
        bsb_area = float(np.sum(hi - lo) * spacing)
        for measure in ("lip", "flywheel"):
            m_lo, m_hi = known[f"{measure}_backward_mps"].to_numpy(), known[f"{measure}_forward_mps"].to_numpy()
            common = _interval_overlap(lo, hi, m_lo, m_hi)
            missed = float(np.sum(hi - lo - common) * spacing)
            overstated = float(np.sum(np.maximum(m_hi - m_lo, 0.0) - common) * spacing)
            differences = {f"mean_{measure_side}_mps": float(np.mean(
                (known[f"{measure}_{side}_mps"] - known[f"bsb_{side}_mps"])[balanced])) if balanced.any() else np.nan
                for side, measure_side in (("forward", "minus_bsb_forward"), ("backward", "minus_bsb_backward"))}
            rows.append({"mode": mode, "com_y_m": y, "measure": measure, "points": len(known), **differences,
                         "bsb_area_m2ps": bsb_area, "missed_m2ps": missed, "overstated_m2ps": overstated,
                         "missed_share": missed / bsb_area if bsb_area > 0 else np.nan,
                         "overstated_share": overstated / bsb_area if bsb_area > 0 else np.nan,
                         "largest_overstated_mps": float(np.max(np.maximum(m_hi - m_lo, 0.0) - common))
                         if len(known) else np.nan})
    return pd.DataFrame(rows, columns=["mode", "com_y_m", "measure", "points", "mean_minus_bsb_forward_mps",
                                       "mean_minus_bsb_backward_mps", "bsb_area_m2ps", "missed_m2ps",
                                       "overstated_m2ps", "missed_share", "overstated_share", "largest_overstated_mps"])


def gait_margins(com: pd.DataFrame, geometry: ContactGeometry, gravity: float, envs: dict) -> pd.DataFrame:
    """Per gait sample: the XCoM, the margins of stability to the front and rear edges of its phase's
    base of support (> 0 inside), whether the XCoM criterion and the BSB (bsb.summary.inside) call
    the state balanced, and where they disagree."""
    frames = []
    for phase, mode in PHASE_MODES.items():
        part = com[com["phase"] == phase]
        rear, front = support_edges(geometry, mode)
        xcom = part["com_x_m"] + part["com_vx_mps"] / np.sqrt(gravity / part["com_y_m"])
        table = pd.DataFrame({"t_s": part["t_s"], "phase": phase, "bsb_mode": mode, "com_x_m": part["com_x_m"],
                              "com_vx_mps": part["com_vx_mps"], "xcom_m": xcom, "mos_forward_m": front - xcom,
                              "mos_backward_m": xcom - rear})
        table["xcom_inside"] = (table["mos_forward_m"] >= 0) & (table["mos_backward_m"] >= 0)
        table["bsb_inside"] = inside(envs[mode], part["com_x_m"], part["com_vx_mps"])
        table["disagree"] = table["xcom_inside"] != table["bsb_inside"]
        frames.append(table)
    return pd.concat(frames, ignore_index=True)


def area_sensitivities(results: pd.DataFrame, spacing: float) -> pd.DataFrame:
    """Per mode, row and limit: the BSB's area in the (X, v) plane over its points balanced in both
    directions (m^2/s: the velocity intervals times the grid spacing) and the area's change for 1 %
    more of the limit, 0.01 times the sum over those points of d v_forward / d ln(limit) minus
    d v_backward / d ln(limit), times the spacing (envelope theorem: the tables' sensitivities),
    ranked by that change."""
    columns = [c for c in results.columns if c.startswith(SENSITIVITY_PREFIX) and c.endswith(SENSITIVITY_SUFFIX)]
    rows = []
    for (mode, y), part in results.groupby(["mode", "com_y_m"]):
        wide = part[part["status"] == "balanced"].pivot_table(index="com_x_m", columns="direction",
                                                              values=["v_extreme_mps", *columns], aggfunc="first")
        if "forward" not in wide.columns.get_level_values(1) or "backward" not in wide.columns.get_level_values(1):
            continue
        both = wide.dropna(subset=[("v_extreme_mps", "forward"), ("v_extreme_mps", "backward")])
        area = float((both[("v_extreme_mps", "forward")] - both[("v_extreme_mps", "backward")]).sum() * spacing)
        for column in columns:
            if column not in both.columns.get_level_values(0) or both[column].isna().all().all():
                continue  # not a limit of this mode's NLP
            change = 0.01 * spacing * float((both[(column, "forward")] - both[(column, "backward")]).sum())
            rows.append({"mode": mode, "com_y_m": y, "limit": column.removeprefix(SENSITIVITY_PREFIX)
                         .removesuffix(SENSITIVITY_SUFFIX), "area_m2ps": area, "area_change_per_percent_m2ps": change,
                         "relative_change_per_percent": change / area if area > 0 else np.nan})
    table = pd.DataFrame(rows, columns=["mode", "com_y_m", "limit", "area_m2ps", "area_change_per_percent_m2ps",
                                        "relative_change_per_percent"])
    table["rank"] = table.groupby(["mode", "com_y_m"])["area_change_per_percent_m2ps"].rank(ascending=False,
                                                                                           method="first")
    return table.sort_values(["mode", "com_y_m", "rank"]).reset_index(drop=True)


def predicted_area(areas: pd.DataFrame, log_changes: dict[str, float]) -> pd.DataFrame:
    """Per mode and row: the BSB's area after changing limits by the factors exp(log_changes[limit])
    (limit -> change of its logarithm), predicted to first order from area_sensitivities' table:
    the area plus 100 times each limit's change per 1 % times its log change."""
    rows = []
    for (mode, y), part in areas.groupby(["mode", "com_y_m"]):
        per_limit = part.set_index("limit")["area_change_per_percent_m2ps"]
        change = sum(100.0 * per_limit.get(limit, 0.0) * log_change for limit, log_change in log_changes.items())
        rows.append({"mode": mode, "com_y_m": y, "area_m2ps": float(part["area_m2ps"].iloc[0]),
                     "predicted_area_m2ps": float(part["area_m2ps"].iloc[0] + change)})
    return pd.DataFrame(rows, columns=["mode", "com_y_m", "area_m2ps", "predicted_area_m2ps"])
