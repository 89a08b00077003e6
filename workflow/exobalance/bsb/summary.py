"""What the BSB tables say: the envelope per mode, the balanced X range, the paper's claims, and
the walking gait's COM state against the BSBs (paper 000, Figures 11-12)."""
from __future__ import annotations

import numpy as np
import pandas as pd

PHASE_MODES = {"transfer": "double", "swing": "single"}


def envelope(results: pd.DataFrame, y: float, level: str = "") -> pd.DataFrame:
    """Per grid point of row y: the forward (largest) and backward (smallest) balanced COM X
    velocity and each direction's status; `balanced` when both directions have a solution.
    level 'sweep_': the continuation sweep's outcome (columns sweep_v_extreme_mps, sweep_status)."""
    row = results[np.isclose(results["com_y_m"], y)]
    wide = row.pivot_table(index="com_x_m", columns="direction", values=f"{level}v_extreme_mps", aggfunc="first",
                           dropna=False)
    status = row.pivot_table(index="com_x_m", columns="direction", values=f"{level}status", aggfunc="first")
    out = pd.DataFrame({"com_x_m": wide.index.to_numpy(float)})  # float: an empty table's index has no type
    for direction in ("forward", "backward"):
        out[f"v_{direction}_mps"] = wide[direction].to_numpy() if direction in wide else np.nan
        out[f"{direction}_status"] = status[direction].to_numpy() if direction in status else "not_solved"
    out["balanced"] = (out["forward_status"] == "balanced") & (out["backward_status"] == "balanced")
    return out


def balanced_range(env: pd.DataFrame) -> tuple[float, float]:
    x = env.loc[env["balanced"], "com_x_m"]
    return (float(x.min()), float(x.max())) if len(x) else (np.nan, np.nan)


def inside(env: pd.DataFrame, x, v) -> np.ndarray:
    """Whether the COM states (x, v) lie within the BSB: between its backward and forward velocity,
    linearly interpolated between neighbouring balanced grid points, and within the balanced X range."""
    env = env[env["balanced"]]
    x, v = np.asarray(x, float), np.asarray(v, float)
    if len(env) == 0:
        return np.zeros(len(x), bool)
    lo = np.interp(x, env["com_x_m"], env["v_backward_mps"])
    hi = np.interp(x, env["com_x_m"], env["v_forward_mps"])
    within_x = (x >= env["com_x_m"].min()) & (x <= env["com_x_m"].max())
    return within_x & (v >= lo) & (v <= hi)


def at_rest_range(env: pd.DataFrame) -> tuple[float, float]:
    """The X range where the BSB's velocity interval contains zero (forward extremum >= 0 and
    backward extremum <= 0: the COM can be at rest there), its ends where the forward and the
    backward extremum cross zero, linearly interpolated between the balanced grid points around
    each crossing (a balanced end point itself where it does not cross): the paper's range read
    as the sign of the extrema sought along +X and -X."""
    env = env[env["balanced"]].sort_values("com_x_m")
    x, forward, backward = (env[c].to_numpy(float) for c in ("com_x_m", "v_forward_mps", "v_backward_mps"))
    at_rest = np.flatnonzero((forward >= 0) & (backward <= 0))
    if not len(at_rest):
        return np.nan, np.nan
    first, last = at_rest[0], at_rest[-1]

    def crossing(k, j, v):  # where v crosses zero between points k and j (j outside the range)
        return x[k] + (x[j] - x[k]) * v[k] / (v[k] - v[j])

    low = crossing(first, first - 1, backward) if first > 0 and backward[first - 1] > 0 else x[first]
    high = crossing(last, last + 1, forward) if last + 1 < len(x) and forward[last + 1] < 0 else x[last]
    return float(low), float(high)


def _rows_of_mode(mode: str, results: pd.DataFrame, env: pd.DataFrame, xrange: pd.DataFrame, y: float) -> list:
    x_min, x_max = balanced_range(env)
    rest_min, rest_max = at_rest_range(env)
    optimized = xrange[np.isclose(xrange["y_m"], y) & (xrange["method"] == "optimized")]
    ws_min, ws_max = (float(optimized["x_min_m"].iloc[0]), float(optimized["x_max_m"].iloc[0])) if len(optimized) \
        else (np.nan, np.nan)
    grid = env["com_x_m"]
    balanced = results[results["status"] == "balanced"]["final_vertical_reaction_N"]
    rows = [(mode, "balanced_x_min", x_min, "m", "smallest grid X with a balanced state in both directions"),
            (mode, "balanced_x_max", x_max, "m", "largest grid X with a balanced state in both directions"),
            (mode, "at_rest_x_min", rest_min, "m", "smallest X where the velocity interval contains zero (at_rest_range)"),
            (mode, "at_rest_x_max", rest_max, "m", "largest X where the velocity interval contains zero (at_rest_range)"),
            (mode, "workspace_x_min", ws_min, "m", "optimized workspace X range at this row"),
            (mode, "workspace_x_max", ws_max, "m", "optimized workspace X range at this row"),
            (mode, "grid_x_min", float(grid.min()) if len(grid) else np.nan, "m", "first solved grid point"),
            (mode, "grid_x_max", float(grid.max()) if len(grid) else np.nan, "m", "last solved grid point"),
            (mode, "final_vertical_reaction_min", float(balanced.min()) if len(balanced) else np.nan, "N",
             "total vertical ground reaction at t_f over balanced solutions (paper: 1,124.9 N for all)"),
            (mode, "final_vertical_reaction_max", float(balanced.max()) if len(balanced) else np.nan, "N",
             "total vertical ground reaction at t_f over balanced solutions")]
    for (direction, status), n in results.groupby(["direction", "status"]).size().items():
        rows.append((mode, f"{direction}_{status}", float(n), "points", "solves with this outcome"))
    if "sweep_status" in results:  # the refined table: also the coarse sweep's range
        sweep_min, sweep_max = balanced_range(envelope(results, y, "sweep_"))
        rows += [(mode, "sweep_balanced_x_min", sweep_min, "m", "as balanced_x_min, on the continuation sweep's mesh"),
                 (mode, "sweep_balanced_x_max", sweep_max, "m", "as balanced_x_max, on the continuation sweep's mesh"),
                 (mode, "refined_points", float(results["refined"].sum()), "points",
                  "point-directions solved on the converged mesh (the others keep the sweep's outcome)")]
    return rows


def summary(results: dict, xranges: dict, y: float) -> pd.DataFrame:
    """The balanced X range, outcome counts and final reactions per mode, and whether the double
    contact BSB lies inside the single contact BSB where both exist (paper: yes)."""
    envs = {mode: envelope(results[mode], y) for mode in results}
    rows = [r for mode in results for r in _rows_of_mode(mode, results[mode], envs[mode], xranges[mode], y)]
    excess = enclosure(envs).groupby("com_x_m")["double_beyond_single_mps"].max()  # per common point
    both = excess.index
    rows += [("both", "common_balanced_points", float(len(both)), "points", "grid X balanced in both modes"),
             ("both", "double_outside_single_max", float(excess.max()) if len(both) else np.nan, "m/s",
              "largest amount by which the double BSB leaves the single BSB (<= 0: inside)"),
             ("both", "double_inside_single_fraction", float(np.mean(excess <= 1e-6)) if len(both) else np.nan, "-",
              "share of common points where the double BSB lies inside the single BSB")]
    return pd.DataFrame(rows, columns=["mode", "quantity", "value", "unit", "meaning"])


def enclosure(envs: dict, binding: pd.DataFrame | None = None) -> pd.DataFrame:
    """Per grid X balanced in both modes and per direction: how far the double contact BSB's
    extremum lies beyond the single contact one's (m/s; > 0: outside it, the paper says <= 0), and
    the limit that binds most there in each mode (binding_limits' rank 1; none without `binding`)."""
    both = envs["double"][envs["double"]["balanced"]].merge(envs["single"][envs["single"]["balanced"]], on="com_x_m",
                                                             suffixes=("_double", "_single"))
    top = binding[binding["rank"] == 1] if binding is not None else pd.DataFrame(
        columns=["mode", "direction", "com_x_m", "limit"])
    top = top.set_index([top["mode"], top["direction"], top["com_x_m"].astype(float).round(9)])["limit"]
    rows = []
    for r in both.itertuples():
        for direction, sign in (("forward", 1.0), ("backward", -1.0)):
            double, single = getattr(r, f"v_{direction}_mps_double"), getattr(r, f"v_{direction}_mps_single")
            rows.append({"com_x_m": r.com_x_m, "direction": direction, "v_single_mps": single, "v_double_mps": double,
                         "double_beyond_single_mps": sign * (double - single),
                         "binds_single": top.get(("single", direction, round(r.com_x_m, 9)), ""),
                         "binds_double": top.get(("double", direction, round(r.com_x_m, 9)), "")})
    return pd.DataFrame(rows, columns=["com_x_m", "direction", "v_single_mps", "v_double_mps",
                                       "double_beyond_single_mps", "binds_single", "binds_double"])


def gait_against_bsb(com: pd.DataFrame, envs: dict) -> pd.DataFrame:
    """Per gait phase, against the BSB of its contact mode (transfer: double, swing: single): the
    share of samples inside, the first time outside (NaN if none) and the state there."""
    rows = []
    for phase, mode in PHASE_MODES.items():
        part = com[com["phase"] == phase]
        ok = inside(envs[mode], part["com_x_m"], part["com_vx_mps"])
        first = int(np.argmin(ok)) if not ok.all() else None
        t0, t1 = part["t_s"].iloc[0], part["t_s"].iloc[-1]
        rows.append({"phase": phase, "bsb_mode": mode, "samples": len(part), "inside_fraction": float(ok.mean()),
                     "first_exit_s": float(part["t_s"].iloc[first]) if first is not None else np.nan,
                     "first_exit_phase_fraction": float((part["t_s"].iloc[first] - t0) / (t1 - t0))
                     if first is not None else np.nan,
                     "first_exit_com_x_m": float(part["com_x_m"].iloc[first]) if first is not None else np.nan,
                     "first_exit_com_vx_mps": float(part["com_vx_mps"].iloc[first]) if first is not None else np.nan})
    return pd.DataFrame(rows)


def balanced_ranges(rows: pd.DataFrame) -> pd.DataFrame:
    """Per mode, direction and row: the lowest and highest X of the balanced points, and how many."""
    balanced = rows[rows["status"] == "balanced"]
    return (balanced.groupby(["mode", "direction", "com_y_m"])["com_x_m"].agg(["min", "max", "count"])
            .rename(columns={"min": "x_min_m", "max": "x_max_m", "count": "balanced"}).reset_index())


def most_binding(binding: pd.DataFrame, by: list[str]) -> pd.DataFrame:
    """Per group `by` of a binding_limits table: the limit that binds most at the most points (rank
    1), at how many of the balanced points, and its mean share there."""
    top = binding[binding["rank"] == 1]
    rows = []
    for key, group in top.groupby(by, sort=False):
        counts = group["limit"].value_counts()
        limit = counts.index[0]
        rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))), "binds most": limit,
                     "points": f"{counts.iloc[0]} of {len(group)}",
                     "mean share": round(float(group.loc[group["limit"] == limit, "share"].mean()), 2)})
    return pd.DataFrame(rows, columns=[*by, "binds most", "points", "mean share"])


def inside_between_rows(envs: dict[float, pd.DataFrame], x, y, v) -> tuple[np.ndarray, np.ndarray]:
    """(inside, tested) for COM states (x, y, v) against BSBs on several rows (envs: row Y -> envelope):
    between the two rows around y, each row's backward and forward velocity at x (as `inside`)
    interpolated linearly in y, and x within both rows' balanced X ranges; `tested` False (and
    inside False) where y lies outside the rows."""
    rows = np.array(sorted(envs))
    x, y, v = (np.asarray(a, float) for a in (x, y, v))
    tested = (y >= rows[0]) & (y <= rows[-1])
    upper = np.clip(np.searchsorted(rows, y), 1, len(rows) - 1) if len(rows) > 1 else np.zeros(len(y), int)
    lower = np.maximum(upper - 1, 0)
    ok = np.zeros(len(x), bool)
    for k in np.flatnonzero(tested):
        bounds = []
        for row in {rows[lower[k]], rows[upper[k]]}:
            env = envs[row][envs[row]["balanced"]]
            if len(env) == 0 or not env["com_x_m"].min() <= x[k] <= env["com_x_m"].max():
                break
            bounds.append((row, np.interp(x[k], env["com_x_m"], env["v_backward_mps"]),
                           np.interp(x[k], env["com_x_m"], env["v_forward_mps"])))
        else:
            (y0, lo0, hi0), (y1, lo1, hi1) = bounds[0], bounds[-1]
            w = 0.0 if y1 == y0 else (y[k] - y0) / (y1 - y0)
            ok[k] = (lo0 + w * (lo1 - lo0)) <= v[k] <= (hi0 + w * (hi1 - hi0))
    return ok, tested


def gait_against_rows(com: pd.DataFrame, results: dict[str, pd.DataFrame]) -> pd.DataFrame:
    """gait_against_bsb at the COM's own height: per phase whose contact mode is in `results` (mode
    -> result table on several rows), each sample against the BSB interpolated between the rows
    around its COM Y (inside_between_rows); with one row, against that row (the paper's stand-in)."""
    rows = []
    for phase, mode in PHASE_MODES.items():
        if mode not in results:
            continue
        part = com[com["phase"] == phase]
        heights = sorted(set(results[mode]["com_y_m"]))
        envs = {y: envelope(results[mode], y) for y in heights}
        if len(heights) == 1:
            ok, tested = inside(envs[heights[0]], part["com_x_m"], part["com_vx_mps"]), np.ones(len(part), bool)
        else:
            ok, tested = inside_between_rows(envs, part["com_x_m"], part["com_y_m"], part["com_vx_mps"])
        first = int(np.argmin(ok)) if not ok.all() else None
        rows.append({"phase": phase, "bsb_mode": mode, "rows": len(heights), "samples": len(part),
                     "tested_fraction": float(tested.mean()), "inside_fraction": float(ok.mean()),
                     "first_exit_s": float(part["t_s"].iloc[first]) if first is not None else np.nan,
                     "first_exit_com_y_m": float(part["com_y_m"].iloc[first]) if first is not None else np.nan})
    return pd.DataFrame(rows, columns=["phase", "bsb_mode", "rows", "samples", "tested_fraction", "inside_fraction",
                                       "first_exit_s", "first_exit_com_y_m"])


def start_summary(starts: pd.DataFrame, gain_mps: float = 1e-4) -> pd.DataFrame:
    """From the stages' starts tables (bsb.starts.COLUMNS), per level, mode, direction and start kind: solves, iterations, seconds, the points it gave the value
    at, and where its solves were worth more than gain_mps: the points whose value would be that
    much lower (or not balanced) with the other starts' solves alone, and the largest such loss.
    A start's solves also feed later starts (the retry, the pass along the row), so this is what its own
    solutions gave, not what leaving it out of a run would give."""
    rows = []
    for (level, mode, direction), group in starts.groupby(["level", "mode", "direction"], sort=False):
        d = 1.0 if direction == "forward" else -1.0
        points = group.groupby(["com_x_m", "com_y_m"])
        for name, own in group.groupby("start", sort=False):
            losses = []
            for _, point in points:
                passed = point[point["passed"]]
                if not (passed["start"] == name).any():
                    continue
                best = (passed["v_mps"] * d).max()
                others = passed.loc[passed["start"] != name, "v_mps"] * d
                losses.append(best - others.max() if len(others) else np.inf)
            losses = np.array(losses)
            sole = losses[losses > gain_mps]
            rows.append({"level": level, "mode": mode, "direction": direction, "start": name, "solves": len(own),
                         "iterations": int(own["iterations"].sum()), "solve_s": float(own["solve_s"].sum()),
                         "best_points": int(own["best"].sum()), "sole_best_points": len(sole),
                         "only_balanced_points": int(np.isinf(sole).sum()),
                         "largest_loss_mps": float(sole[np.isfinite(sole)].max()) if np.isfinite(sole).any()
                         else np.nan})
    return pd.DataFrame(rows)


def paper_rows(summary: pd.DataFrame, numbers: pd.DataFrame, grid_spacing: float) -> pd.DataFrame:
    """The paper's BSB statements beside ours (compare.COLUMNS). Grid quantities agree within half
    a grid spacing; the double BSB 'reaches' a workspace limit when its last balanced grid point is
    within one spacing of it."""
    from exobalance.core.compare import COLUMNS, comparison_row
    ref = numbers.set_index("quantity")["value"]
    ours = summary.set_index(["mode", "quantity"])["value"]
    half = grid_spacing / 2
    rows = [comparison_row("bsb", f"single contact balanced X {side}", "m", ref[f"single_bsb_x_{side}"],
                           ours[("single", f"balanced_x_{side}")], half, "grid points balanced in both directions")
            for side in ("min", "max")]
    rows += [comparison_row("bsb", f"single contact X {side} where the velocity interval contains zero", "m",
                            ref[f"single_bsb_x_{side}"], ours[("single", f"at_rest_x_{side}")], half,
                            "the paper's range read as the sign of the extrema along +X and -X (at rest possible); "
                            "zero crossings interpolated between grid points")
             for side in ("min", "max")]
    for mode in ("single", "double"):
        for side in ("min", "max"):
            rows.append(comparison_row("bsb", f"{mode} contact final vertical ground reaction, {side} over solutions",
                                       "N", ref["weight"], ours[(mode, f"final_vertical_reaction_{side}")], 0.05))
    for side in ("min", "max"):
        gap = ours[("double", f"balanced_x_{side}")] - ours[("double", f"workspace_x_{side}")]
        rows.append(comparison_row("bsb", f"double contact BSB X {side} minus workspace X {side} (paper: reaches it)",
                                   "m", 0.0, gap, grid_spacing))
    outside = ours[("both", "double_outside_single_max")]
    row = comparison_row("bsb", "double contact BSB beyond the single contact BSB, largest (paper: inside, <= 0)",
                         "m/s", 0.0, outside, 0.0)
    row["agrees"] = bool(outside <= 1e-6)
    rows.append(row)
    return pd.DataFrame(rows, columns=COLUMNS)


SENSITIVITY_PREFIX, SENSITIVITY_SUFFIX = "dv_dln_", "_mps"


def binding_limits(results: pd.DataFrame) -> pd.DataFrame:
    """Which limit holds the boundary where (from a result table's dv_dln_<limit>_mps columns): one
    row per balanced point, direction and limit with d v_extreme / d ln(limit) (m/s for a 100 %
    larger limit; d * that is >= 0 where the limit binds), its rank at the point by |value| (1:
    the limit that binds most) and its share of the point's total |value|."""
    columns = [c for c in results.columns if c.startswith(SENSITIVITY_PREFIX) and c.endswith(SENSITIVITY_SUFFIX)]
    keys = ["mode", "direction", "com_x_m", "com_y_m"]
    balanced = results[(results["status"] == "balanced") & results[columns].notna().any(axis=1)]
    long = balanced.melt(id_vars=[*keys, "v_extreme_mps"], value_vars=columns, var_name="limit",
                         value_name="dv_dln_limit_mps")
    long = long.dropna(subset=["dv_dln_limit_mps"])  # not a limit of that point's NLP (another mode's)
    long["limit"] = long["limit"].str.removeprefix(SENSITIVITY_PREFIX).str.removesuffix(SENSITIVITY_SUFFIX)
    size = long["dv_dln_limit_mps"].abs()
    long["rank"] = size.groupby([long[k] for k in keys]).rank(ascending=False, method="first").astype(int)
    total = size.groupby([long[k] for k in keys]).transform("sum")
    long["share"] = np.where(total > 0, size / total, np.nan)
    numbers = ["com_x_m", "com_y_m", "v_extreme_mps", "dv_dln_limit_mps", "share"]  # typed even without rows
    return long.astype(dict.fromkeys(numbers, float)).sort_values([*keys, "rank"]).reset_index(drop=True)
