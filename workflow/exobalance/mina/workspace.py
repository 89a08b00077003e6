"""Contact-specific COM workspaces (paper 000, "Dynamic Model With Contact Constraints", Figure 9).

Single contact: the leading (right) foot flat at the origin (the chain's fixed base); every body
point above the ground. Double contact: in addition the trailing (left) foot's toe patch of length
c lies flat with its front edge at X = -(l_s - b); the foot pitches heel-up (angle >= 0) about the
metatarsal point at X = -(l_s - b + c), a closed chain.

Two methods that check each other: `sample_*` draws configurations that satisfy the contact
kinematics exactly (double contact by closing the loop analytically, not by rejection), giving a
COM point cloud; `ExtremeCOM` finds, for a COM height Y, the minimum and maximum COM X by
constrained optimization (IPOPT) from several starts.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import pandas as pd

from exobalance.mina import model
from exobalance.mina.chain import PlanarChain, left_leg_ik

MODES = ("single", "double")
FEASIBILITY_TOL = 1e-7  # m or rad: what counts as meeting a constraint (IPOPT relaxes bounds slightly)


@dataclass(frozen=True)
class ContactGeometry:
    heel_a: float  # m, ankle ground projection to the heel edge
    toe_b: float  # m, ... to the toe edge
    patch_c: float  # m, trailing toe contact patch
    step_length: float  # m
    max_heel_up: float  # rad, largest heel-up pitch of the trailing foot

    @property
    def front_edge_x(self) -> float:
        return -(self.step_length - self.toe_b)

    @property
    def metatarsal_x(self) -> float:
        return -(self.step_length - self.toe_b + self.patch_c)

    @property
    def metatarsal_local(self) -> np.ndarray:
        """The metatarsal point in frame 7 (left sole point), along the sole towards the toe."""
        return np.array([0.0, self.toe_b - self.patch_c])

    def trailing_foot_point(self, name: str, bend=0.0):
        """A point of the trailing (swing) foot plate in frame 7 (x_7 along link 7 from the ankle to
        the sole, y_7 along the sole towards the toe): 'left_heel', 'left_metatarsal', or 'left_toe'
        (the front edge), whose toe patch is bent up by `bend` (rad) at the metatarsal point
        (0: a straight plate; numbers or CasADi expressions)."""
        if name == "left_heel":
            return np.array([0.0, -self.heel_a])
        if name == "left_metatarsal":
            return self.metatarsal_local
        if name == "left_toe":
            return ca.vertcat(-self.patch_c * ca.sin(bend), self.toe_b - self.patch_c + self.patch_c * ca.cos(bend))
        raise ValueError(f"unknown trailing foot point {name!r}")

    @classmethod
    def from_table(cls, row: pd.Series, max_heel_up_deg: float) -> "ContactGeometry":
        return cls(float(row["heel_length_a_m"]), float(row["toe_length_b_m"]), float(row["toe_patch_c_m"]),
                   float(row["step_length_m"]), float(np.deg2rad(max_heel_up_deg)))


# The trailing (swing) foot's plate points that must stay on or above the ground in each contact mode,
# besides every joint and point mass (paper 000: "the Y-coordinate of the swing foot and any other part
# of the system is constrained to be above the ground level"). Single contact: the whole swing foot
# plate, heel to front edge (unloaded, it is straight). Double contact: none; the closed chain pins
# the metatarsal point on the ground, the toe patch lies flat in front of it up to the front edge
# fixed at -(l_s - b) (paper: the front edge is fixed, the orientation about the metatarsal point
# free; the plate bends there), and the heel-up bound (>= 0) keeps the rear of the plate above it.
# Shared by the workspaces, the gait checks, the BSB NLP and the BSB's independent check.
CLEARANCE_FOOT_POINTS = {"single": ("left_heel", "left_metatarsal", "left_toe"), "double": ()}


def chain_and_geometry(tables: dict, fixed_joint_1_deg: float, gravity: float,
                       max_heel_up_deg: float) -> tuple[PlanarChain, ContactGeometry]:
    """The planar chain of the combined model and the feet's contact geometry, from the loaded
    tables (links, joint ranges, DH map, foot_and_gait) and the config's values."""
    params, _, _ = model.build_parameters(tables, fixed_joint_1_deg, gravity)
    return PlanarChain(params), ContactGeometry.from_table(tables["foot_and_gait"].iloc[0], max_heel_up_deg)


def heel_up_angle(ang7):
    """Heel-up pitch of the left foot: 0 when flat (ang_7 = -90 deg), positive heel up."""
    return -(ang7 + np.pi / 2)


class ContactKinematics:
    """The contact constraints of one mode as one CasADi Function g(q) with bounds lbg <= g <= ubg.

    Rows: the heights of the body points that must stay on or above the ground (`heights`: every
    joint, every point mass, the mode's CLEARANCE_FOOT_POINTS; >= 0), then in double contact the
    metatarsal point minus its pinned position (= 0) and the heel-up pitch (in [0, max_heel_up]).
    heights(q, bend) takes the swing foot's toe patch bend (0 for the straight plate of g)."""

    def __init__(self, chain: PlanarChain, geometry: ContactGeometry, mode: str):
        if mode not in MODES:
            raise ValueError(f"contact mode must be one of {MODES}, got {mode!r}")
        self.mode, self.geometry = mode, geometry
        q, bend = ca.SX.sym("q", 6), ca.SX.sym("bend")
        positions, angles = chain.frames(q)
        metatarsal = chain.point(q, ca.DM(geometry.metatarsal_local))
        foot = [chain.point(q, geometry.trailing_foot_point(name, bend))[1] for name in CLEARANCE_FOOT_POINTS[mode]]
        heights = ca.vertcat(positions[1, :].T, chain.masses(q)[1, :].T, *foot)
        self.heights = ca.Function(f"heights_{mode}", [q, bend], [heights], ["q", "bend"], ["heights"])
        n = heights.shape[0]
        g, lbg, ubg = [heights], [0.0] * n, [np.inf] * n
        if mode == "double":
            g += [metatarsal - ca.DM([geometry.metatarsal_x, 0.0]), heel_up_angle(angles[6])]
            lbg += [0.0, 0.0, 0.0]
            ubg += [0.0, 0.0, geometry.max_heel_up]
        self.g_bent = ca.Function(f"contact_{mode}_bent", [q, bend], [ca.vertcat(*g)])
        self.g = ca.Function(f"contact_{mode}", [q], [self.g_bent(q, 0.0)])
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)

    def violation(self, Q: np.ndarray, bend=0.0) -> np.ndarray:
        """Largest constraint violation of each column of Q (6 x n), 0 when feasible; `bend`: the
        swing foot's toe patch bend per column (0: a straight plate)."""
        bend = np.broadcast_to(np.asarray(bend, float), (Q.shape[1],))
        g = np.asarray(self.g_bent(Q, bend[None, :])).reshape(len(self.lbg), -1)
        return np.maximum(np.maximum(self.lbg[:, None] - g, g - self.ubg[:, None]), 0).max(axis=0)


def close_double_loop(chain: PlanarChain, geometry: ContactGeometry, right: np.ndarray,
                      heel_up: np.ndarray) -> list[np.ndarray]:
    """Configurations (one 6 x n array per knee branch, NaN where unreachable) whose trailing foot is
    pinned at its metatarsal point with heel-up pitch `heel_up` (n), for the right-leg angles
    `right` (3 x n): the left ankle's position follows from the pin, the left leg from two-link IK."""
    ang7 = -np.pi / 2 - heel_up
    x7 = np.array([np.cos(ang7), np.sin(ang7)])
    y7 = np.array([-np.sin(ang7), np.cos(ang7)])
    metatarsal = np.array([[geometry.metatarsal_x], [0.0]])
    ankle = metatarsal - geometry.metatarsal_local[1] * y7 - chain.params.lengths[6] * x7
    return left_leg_ik(chain, right, ankle, ang7)


def _within_bounds(Q, lower, upper):
    return np.all((Q >= lower[:, None] - 1e-12) & (Q <= upper[:, None] + 1e-12), axis=0)


def _draw(lower, upper, n, at_bound, rng):
    """n draws per coordinate, uniform, except that with probability `at_bound` a coordinate sits at
    one of its bounds: the workspace boundary lies where joints are at their limits, which uniform
    draws in several dimensions reach only rarely."""
    lower, upper = np.asarray(lower, float)[:, None], np.asarray(upper, float)[:, None]
    x = rng.uniform(lower, upper, (len(lower), n))
    pinned = rng.random(x.shape) < at_bound
    return np.where(pinned, np.where(rng.random(x.shape) < 0.5, lower, upper), x)


def sample_configurations(chain: PlanarChain, contact: ContactKinematics, n: int, rng: np.random.Generator,
                          at_bound: float = 0.2) -> np.ndarray:
    """Feasible configurations (6 x k) of the contact mode from n draws (see `_draw`)."""
    lower, upper = chain.params.lower, chain.params.upper
    if contact.mode == "single":
        candidates = [_draw(lower, upper, n, at_bound, rng)]
    else:
        drawn = _draw(np.r_[lower[:3], 0.0], np.r_[upper[:3], contact.geometry.max_heel_up], n, at_bound, rng)
        right, heel_up = drawn[:3], drawn[3]
        candidates = close_double_loop(chain, contact.geometry, right, heel_up)
    Q = np.hstack([c[:, np.all(np.isfinite(c), axis=0) & _within_bounds(c, lower, upper)] for c in candidates])
    return Q[:, contact.violation(Q) <= 1e-9]


class ExtremeCOM:
    """min / max COM X at a given COM height Y: IPOPT problems built once per mode, with (Y, sign) as
    parameters. Each start is solved twice, as a cold start (IPOPT pushes it off the joint limits,
    which can lead into another basin) and as a warm start that stays close to it (tiny bound push
    and barrier parameter); the best solution that meets every constraint wins."""

    WARM = {"ipopt.bound_push": 1e-9, "ipopt.bound_frac": 1e-9, "ipopt.mu_init": 1e-5}

    def __init__(self, chain: PlanarChain, contact: ContactKinematics, ipopt_options: dict | None = None):
        q = ca.SX.sym("q", 6)
        p = ca.SX.sym("p", 2)  # (Y, sign): minimize sign * com_x
        com = chain.com(q)
        nlp = {"x": q, "p": p, "f": p[1] * com[0], "g": ca.vertcat(com[1] - p[0], contact.g(q))}
        options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
                   "ipopt.max_iter": 300, "ipopt.bound_relax_factor": 1e-10, **(ipopt_options or {})}
        self.solvers = [ca.nlpsol("extreme_com_cold", "ipopt", nlp, options),
                        ca.nlpsol("extreme_com_warm", "ipopt", nlp, {**options, **self.WARM})]
        self.lbg = np.concatenate([[0.0], contact.lbg])
        self.ubg = np.concatenate([[0.0], contact.ubg])
        self.lower, self.upper = chain.params.lower, chain.params.upper
        self.com, self.contact = chain.com, contact

    def solve(self, y: float, sign: float, starts: np.ndarray) -> dict:
        """Best solution over the starts (columns of a 6 x k array) that meets every constraint."""
        best = {"status": "not_reached", "x": np.nan, "q": np.full(6, np.nan), "successful_starts": 0,
                "starts": starts.shape[1]}
        for q0 in starts.T:
            found = False
            for solver in self.solvers:
                sol = solver(x0=q0, p=[y, sign], lbx=self.lower, ubx=self.upper, lbg=self.lbg, ubg=self.ubg)
                q = np.asarray(sol["x"]).ravel()
                com = np.asarray(self.com(q)).ravel()
                if not (solver.stats()["success"] and abs(com[1] - y) <= FEASIBILITY_TOL
                        and self.contact.violation(q[:, None])[0] <= FEASIBILITY_TOL):
                    continue
                found = True
                if best["status"] != "optimal" or sign * com[0] < sign * best["x"]:
                    best.update(status="optimal", x=float(com[0]), q=q)
            best["successful_starts"] += found
        return best


def grid_rows(y_min: float, y_max: float, spacing: float) -> np.ndarray:
    """Multiples of `spacing` in [y_min, y_max] (the grid is anchored at 0, so X = 0 is a grid column)."""
    k = np.arange(np.ceil(y_min / spacing - 1e-9), np.floor(y_max / spacing + 1e-9) + 1)
    return np.round(k * spacing, 10)


def x_ranges(chain: PlanarChain, contact: ContactKinematics, cloud: np.ndarray, coms: np.ndarray,
             spacing: float, band: float, n_starts: int, rng: np.random.Generator,
             extra_rows=()) -> pd.DataFrame:
    """Per grid row Y (and per extra row, `grid_row` False): the sampled X range (cloud points
    within +-band of Y) and the optimized one, with how it was obtained."""
    extreme = ExtremeCOM(chain, contact)
    rows = grid_rows(coms[1].min() - spacing, coms[1].max() + spacing, spacing)
    table = []
    extra = [float(y) for y in extra_rows if not np.isclose(rows, y).any()]
    for y, on_grid in [(y, True) for y in rows] + [(y, False) for y in extra]:
        in_band = np.flatnonzero(np.abs(coms[1] - y) <= band)
        near = in_band if len(in_band) else np.argsort(np.abs(coms[1] - y))[:n_starts]
        base = {"y_m": y, "grid_row": on_grid, "n_samples": len(in_band)}
        table.append({**base, "method": "sampled", "status": "sampled" if len(in_band) else "no_samples",
                      "x_min_m": coms[0, in_band].min() if len(in_band) else np.nan,
                      "x_max_m": coms[0, in_band].max() if len(in_band) else np.nan,
                      "starts": 0, "successful_starts": 0})
        result = {}
        for sign, side in ((1.0, "min"), (-1.0, "max")):
            extreme_first = near[np.argsort(sign * coms[0, near])][:1]
            others = rng.choice(near, min(n_starts - 1, len(near)), replace=False)
            result[side] = extreme.solve(y, sign, cloud[:, np.unique(np.concatenate([extreme_first, others]))])
        table.append({**base, "method": "optimized",
                      "status": "optimal" if all(r["status"] == "optimal" for r in result.values()) else "not_reached",
                      "x_min_m": result["min"]["x"], "x_max_m": result["max"]["x"],
                      "starts": result["min"]["starts"] + result["max"]["starts"],
                      "successful_starts": result["min"]["successful_starts"] + result["max"]["successful_starts"],
                      **{f"q_{side}_{k + 2}": result[side]["q"][k] for side in ("min", "max") for k in range(6)}})
    return pd.DataFrame(table)


def cloud_table(chain: PlanarChain, Q: np.ndarray) -> pd.DataFrame:
    """The sampled configurations and their COM, one row each."""
    com = np.asarray(chain.com(Q))
    table = pd.DataFrame({"com_x_m": com[0], "com_y_m": com[1]})
    for k in range(6):
        table[f"theta_{k + 2}_rad"] = Q[k]
    return table


def boundary(coms: np.ndarray, bin_width: float) -> pd.DataFrame:
    """The sampled cloud's outline: per Y bin the extreme X (a polygon: x_min upwards, x_max down)."""
    bins = np.floor(coms[1] / bin_width).astype(int)
    df = pd.DataFrame({"bin": bins, "x": coms[0], "y": coms[1]})
    out = df.groupby("bin").agg(y_m=("y", "mean"), x_min_m=("x", "min"), x_max_m=("x", "max"),
                                n_samples=("x", "size")).reset_index(drop=True)
    return out


class COMReach:
    """A configuration with its COM at a given point that meets the contact constraints: the
    closest (in joint space) to a reference, by IPOPT, built once per mode with the point and the
    reference as parameters. Proves that a grid point lies inside the workspace, and gives the BSB
    stage a configuration to start from."""

    def __init__(self, chain: PlanarChain, contact: ContactKinematics):
        q = ca.SX.sym("q", 6)
        p = ca.SX.sym("p", 8)  # COM target (2), reference configuration (6)
        nlp = {"x": q, "p": p, "f": ca.sumsqr(q - p[2:]), "g": ca.vertcat(chain.com(q) - p[:2], contact.g(q))}
        options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-10,
                   "ipopt.max_iter": 200, "ipopt.bound_relax_factor": 1e-10}
        self.solver = ca.nlpsol("com_reach", "ipopt", nlp, options)
        self.lbg = np.concatenate([[0.0, 0.0], contact.lbg])
        self.ubg = np.concatenate([[0.0, 0.0], contact.ubg])
        self.lower, self.upper = chain.params.lower, chain.params.upper
        self.com, self.contact = chain.com, contact

    def solve(self, point, starts: np.ndarray) -> np.ndarray | None:
        """A feasible configuration from the first start that leads to one, or None."""
        for q0 in starts.T:
            sol = self.solver(x0=q0, p=np.r_[point, q0], lbx=self.lower, ubx=self.upper, lbg=self.lbg, ubg=self.ubg)
            q = np.asarray(sol["x"]).ravel()
            if (np.abs(np.asarray(self.com(q)).ravel() - point).max() <= FEASIBILITY_TOL
                    and self.contact.violation(q[:, None])[0] <= FEASIBILITY_TOL):
                return q
        return None


def grid(chain: PlanarChain, contact: ContactKinematics, xranges: pd.DataFrame, cloud: np.ndarray,
         coms: np.ndarray, spacing: float, bsb_rows: list[float], all_rows: bool, n_starts: int) -> pd.DataFrame:
    """The rectangular grid of COM sample points inside the workspace, each with a configuration
    that reaches it (the nearest cloud samples as starts). A candidate inside its row's X range
    that no start reaches is kept with in_workspace False: a row's reachable X need not be one
    interval (single contact has a hole below Y = 0.75 m)."""
    reach = COMReach(chain, contact)
    opt = xranges[(xranges["method"] == "optimized") & (xranges["status"] == "optimal") & xranges["grid_row"]]
    rows = []
    for r in opt.itertuples():
        for x in grid_rows(r.x_min_m, r.x_max_m, spacing):
            point = np.array([x, r.y_m])
            nearest = np.argsort(np.hypot(coms[0] - x, coms[1] - r.y_m))[:n_starts]
            q = reach.solve(point, cloud[:, nearest])
            rows.append({"com_x_m": x, "com_y_m": r.y_m, "in_workspace": q is not None,
                         "bsb": all_rows or any(abs(r.y_m - y) < 1e-9 for y in bsb_rows),
                         **{f"theta_{k + 2}_rad": (np.nan if q is None else q[k]) for k in range(6)}})
    return pd.DataFrame(rows)


def check_bsb_rows(grid: pd.DataFrame, rows, mode: str, log) -> None:
    """Every BSB row (workspace.bsb_rows_m) holds grid points of this mode's workspace. A single
    contact row without stops the run (ValueError naming the key and the grid's Y span: the double
    contact workspace lies inside the single contact one, so no mode has a point there); a double
    contact one is legitimate (that workspace is the narrower), so it is logged and the mode's BSB
    tables have no points there."""
    inside = grid.loc[grid["in_workspace"].to_numpy(bool), "com_y_m"].to_numpy() if len(grid) else np.zeros(0)
    empty = [float(y) for y in rows if not np.isclose(inside, y, atol=1e-9).any()]
    if not empty:
        return
    span = (f"its grid points span Y = {inside.min():g} to {inside.max():g} m" if len(inside)
            else "it has no grid point")
    rows_text = ", ".join(f"{y:g}" for y in empty)
    if mode == "single":
        raise ValueError(f"config workspace.bsb_rows_m: no grid point of any contact mode on the row Y = {rows_text} m "
                         f"(the single contact workspace, which holds the double contact one: {span})")
    log(f"workspace.bsb_rows_m: no grid point of the {mode} contact workspace on the row Y = {rows_text} m ({span}): "
        "its BSB tables have none there")
