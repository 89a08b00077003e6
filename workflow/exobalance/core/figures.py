"""The paper figures, one function each; every function returns a matplotlib Figure."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def actuator_limits(lla, angles, data_angles=None, data_ratios=None) -> plt.Figure:
    """Figure 3: the torque-velocity hexagon at several output angles, the hexagonal-base volume
    over the output range, and the gear ratio fit with its data (`lla`: an actuator.LLA)."""
    fig = plt.figure(figsize=(13, 4.2))
    ax_hex = fig.add_subplot(1, 3, 1)
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(angles)))
    for theta_a, color in zip(angles, colors):
        hexagon = np.vstack([lla.hexagon(theta_a)] * 2)[:7]
        ax_hex.plot(hexagon[:, 0], hexagon[:, 1], color=color,
                    label=rf"$\theta^A$ = {theta_a:.2f} rad, R = {lla.ratio(theta_a):.1f}")
    ax_hex.axhline(0, color="0.6", lw=0.6)
    ax_hex.axvline(0, color="0.6", lw=0.6)
    ax_hex.set(xlabel=r"$\tau^A$ (Nm)", ylabel=r"$\dot\theta^A$ (rad/s)",
               title="Feasible torque-velocity region (eqs. 1-3)")
    ax_hex.legend(fontsize=7, loc="upper right")

    ax_vol = fig.add_subplot(1, 3, 2, projection="3d")
    sweep = np.linspace(lla.output_min, lla.output_max, 60)
    rings = np.array([np.vstack([lla.hexagon(t), lla.hexagon(t)[:1]]) for t in sweep])  # (60, 7, 2)
    theta = np.repeat(sweep[:, None], 7, axis=1)
    ax_vol.plot_surface(rings[:, :, 0], theta, rings[:, :, 1], color="tab:blue", alpha=0.35, linewidth=0)
    for t in angles:
        ring = np.vstack([lla.hexagon(t), lla.hexagon(t)[:1]])
        ax_vol.plot(ring[:, 0], np.full(7, t), ring[:, 1], color="k", lw=0.8)
    ax_vol.set(xlabel=r"$\tau^A$ (Nm)", ylabel=r"$\theta^A$ (rad)", zlabel=r"$\dot\theta^A$ (rad/s)",
               title="Hexagonal-base volume")

    ax_r = fig.add_subplot(1, 3, 3)
    ax_r.plot(sweep, lla.ratio(sweep), color="tab:red", label="cubic fit")
    if data_angles is not None:
        ax_r.plot(data_angles, data_ratios, "o", ms=3, color="k", label="gear ratio table")
    ax_r.set(xlabel=r"$\theta^A$ (rad)", ylabel="effective gear ratio R", title="Gear ratio (Figure 2)")
    ax_r.legend(fontsize=8)
    fig.tight_layout()
    return fig


def workspaces(ws: dict, com, geometry) -> plt.Figure:
    """Figure 9: single and double contact COM workspaces, their grids, one step's COM trajectory,
    and the contact dimensions a + b (leading foot) and c (trailing toe patch)."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [1, 1.4]})
    styles = {"single": ("tab:blue", "single contact"), "double": ("tab:orange", "double contact")}
    for ax in axes:
        for mode, (color, label) in styles.items():
            cloud = ws[f"{mode}_cloud"]
            cloud = cloud.iloc[:: max(1, len(cloud) // 40000)]
            ax.plot(cloud["com_x_m"], cloud["com_y_m"], ",", color=color, alpha=0.25, rasterized=True)
            ax.plot([], [], "s", color=color, alpha=0.4, label=f"{label} workspace (sampled COMs)")
            grid = ws[f"{mode}_grid"]
            grid = grid[grid["in_workspace"]]
            ax.plot(grid["com_x_m"], grid["com_y_m"], ".", ms=1.5, color=color, alpha=0.6)
            bsb = grid[grid["bsb"]]
            ax.plot(bsb["com_x_m"], bsb["com_y_m"], "o", ms=3.5, mfc="none", color=color,
                    label=f"{label} BSB grid points")
        for phase, color in (("transfer", "tab:red"), ("swing", "k")):
            part = com[com["phase"] == phase]
            ax.plot(part["com_x_m"], part["com_y_m"], color=color, lw=2, label=f"COM, {phase}")
        ax.set(xlabel="COM X (m)", ylabel="COM Y (m)")
        ax.set_aspect("equal", adjustable="datalim")
    ax = axes[0]
    ax.plot([-geometry.heel_a, geometry.toe_b], [0, 0], color="k", lw=4, solid_capstyle="butt")
    ax.plot([geometry.metatarsal_x, geometry.front_edge_x], [0, 0], color="tab:red", lw=4, solid_capstyle="butt")
    ax.annotate("a + b", ((geometry.toe_b - geometry.heel_a) / 2, 0), (0.05, 0.12), ha="center",
                arrowprops={"arrowstyle": "->"})
    ax.annotate("c", ((geometry.metatarsal_x + geometry.front_edge_x) / 2, 0), (-0.3, 0.12), ha="center",
                arrowprops={"arrowstyle": "->"})
    ax.set_title("COM workspaces (paper 000, Figure 9)")
    zoom = axes[1]
    zoom.set_xlim(-0.55, 0.55)
    zoom.set_ylim(0.86, 1.1)
    zoom.set_aspect("auto")
    zoom.set_title("near the gait's COM height")
    zoom.legend(fontsize=7, loc="lower center", ncol=2)
    fig.tight_layout()
    return fig


def joint_trajectories(trajectories, names) -> plt.Figure:
    """Figure 10-like: anatomical joint angles of each leg over one step, transfer shaded."""
    fig, axes = plt.subplots(3, 2, figsize=(11, 7), sharex=True)
    t = trajectories["t_s"]
    transfer = trajectories.loc[trajectories["phase"] == "transfer", "t_s"]
    for col, side in enumerate(("right", "left")):
        for row, joint in enumerate(("hip", "knee", "ankle")):
            ax = axes[row, col]
            ax.axvspan(transfer.min(), transfer.max(), color="0.85", label="transfer")
            ax.plot(t, np.rad2deg(trajectories[f"{side}_{joint}_rad"]), color="k")
            ax.set_ylabel(f"{joint} (deg)")
            if row == 0:
                ax.set_title(f"{side} leg ({'leading' if side == 'right' else 'trailing, then swing'})")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Joint trajectories of one step (anatomical: hip extension, knee flexion, ankle plantar flexion +)")
    fig.tight_layout()
    return fig


BSB_STYLES = {"single": ("tab:blue", "single contact"), "double": ("tab:orange", "double contact")}
# a grid point-direction that is not balanced: its outcome's marker on the axis, a forward one just
# above it, a backward one just below
UNBALANCED_MARKERS = {"no_balanced_state": ("o", "no balanced state"), "solver_failure": ("x", "solver failure")}
UNBALANCED_OFFSET_MPS = 0.07


def _bsb_band(ax, env, mode):
    color, label = BSB_STYLES[mode]
    ok = env[env["balanced"]]
    ax.fill_between(ok["com_x_m"], ok["v_backward_mps"], ok["v_forward_mps"], color=color, alpha=0.25,
                    label=f"{label} BSB")
    for direction, marker in (("forward", "^"), ("backward", "v")):
        solved = env[env[f"{direction}_status"] == "balanced"]
        ax.plot(solved["com_x_m"], solved[f"v_{direction}_mps"], marker, ms=3, color=color, lw=1, ls="-")
    for status, (marker, outcome) in UNBALANCED_MARKERS.items():
        points = [(env[env[f"{direction}_status"] == status]["com_x_m"], sign * UNBALANCED_OFFSET_MPS)
                  for direction, sign in (("forward", 1.0), ("backward", -1.0))]
        x = np.concatenate([xs.to_numpy() for xs, _ in points])
        v = np.concatenate([np.full(len(xs), offset) for xs, offset in points])
        ax.plot(x, v, marker, color=color, ms=5, mfc="none",
                label=f"{label}: {outcome}" if len(x) else None)


def _state_axes(ax, title):
    """Axis line, labels and the legend below the axes (the BSB bands fill the state space)."""
    ax.axhline(0, color="0.5", lw=0.6)
    ax.set(xlabel="COM X (m)", title=title)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, frameon=False)


def _unbalanced_note(fig):
    fig.text(0.5, 0.005, "markers on the zero line: grid points not balanced (forward just above the line, "
             "backward just below)", ha="center", va="bottom", fontsize=7)


def bsb_state_space(envs: dict, workspace_x: dict, support: dict, sweep_envs: dict | None = None) -> plt.Figure:
    """Figure 11: single and double contact BSBs in the X state space (COM X, COM X velocity), the
    workspace X limits of the row and the base of support (`support`: mode -> (rear, front) X);
    dotted, the coarse sweep's boundary (`sweep_envs`) that the converged mesh refines."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.0), sharey=True)
    for ax, mode in zip(axes, ("single", "double")):
        _bsb_band(ax, envs[mode], mode)
        if sweep_envs is not None:
            coarse = sweep_envs[mode]
            for direction in ("forward", "backward"):
                ok = coarse[coarse[f"{direction}_status"] == "balanced"]
                ax.plot(ok["com_x_m"], ok[f"v_{direction}_mps"], ":", color=BSB_STYLES[mode][0], lw=1,
                        label=f"{BSB_STYLES[mode][1]}, sweep mesh" if direction == "forward" else None)
        if mode == "double":
            _bsb_band(ax, envs["single"], "single")
        for x in workspace_x[mode]:
            ax.axvline(x, color=BSB_STYLES[mode][0], ls="--", lw=1)
        ax.axvline(np.nan, color="0.3", ls="--", lw=1, label="workspace X limits")
        ax.axvspan(*support[mode], color="0.8", alpha=0.6, label="base of support")
        _state_axes(ax, f"{BSB_STYLES[mode][1]} (paper 000, Figure 11)")
    axes[0].set_ylabel("COM X velocity (m/s)")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _unbalanced_note(fig)
    return fig


LINE_STYLES = ("-", "--", "-.", ":")


def study_boundaries(envelope, title: str, stored_start: str) -> plt.Figure:
    """A study's BSBs (stage study_compare): per contact mode and row, each variant's forward and
    backward boundary over COM X (balanced points only), one colour and line style per variant (or,
    when the study has one variant and several rows, the rows' slices coloured by height); hollow
    markers: a value that is the tighter variant's solution as stored, best start `stored_start` (the
    curves coincide there)."""
    modes = list(dict.fromkeys(envelope["mode"]))
    fig, axes = plt.subplots(1, len(modes), figsize=(6.5 * len(modes), 6.0), sharey=True, squeeze=False)
    rows = sorted(set(envelope["com_y_m"]))
    curves = [(v, label, y) for v, label in dict.fromkeys(zip(envelope["variant"], envelope["label"])) for y in rows]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    by_height = len(curves) == len(rows) > 1  # one variant's rows: named by height, the variant in the title
    if by_height:
        colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(rows)))
        fig.suptitle(curves[0][1])
    for ax, mode in zip(axes[0], modes):
        for k, (variant, label, y) in enumerate(curves):
            part = envelope[(envelope["mode"] == mode) & (envelope["variant"] == variant) & (envelope["com_y_m"] == y)]
            if part.empty:  # a row outside this mode's workspace
                continue
            name = label if len(rows) == 1 else f"Y = {y:.2f} m" if by_height else f"{label}, Y = {y:.2f} m"
            color, style = colors[k % len(colors)], LINE_STYLES[(k // len(rows)) % len(LINE_STYLES)]
            for direction, marker in (("forward", "^"), ("backward", "v")):
                ok = part[(part["direction"] == direction) & (part["status"] == "balanced")].sort_values("com_x_m")
                ax.plot(ok["com_x_m"], ok["v_extreme_mps"], ls=style, lw=1, color=color,
                        label=name if direction == "forward" else None)
                stored = ok["best_start"] == stored_start
                for points, face in ((ok[~stored], color), (ok[stored], "none")):
                    ax.plot(points["com_x_m"], points["v_extreme_mps"], marker, ls="none", ms=4, color=color,
                            markerfacecolor=face)
        if envelope.loc[envelope["mode"] == mode, "best_start"].eq(stored_start).any():
            ax.plot([], [], "o", color="0.4", markerfacecolor="none", label="the tighter variant's solution as stored")
        _state_axes(ax, f"{BSB_STYLES[mode][1]}: {title}")
    axes[0][0].set_ylabel("COM X velocity (m/s)")
    fig.tight_layout()
    return fig


def binding_limits(table, title: str = "which limit holds the boundary") -> plt.Figure:
    """Per contact mode and direction, along the row: the share of each limit in the total
    |d v_extreme / d ln(limit)| at every balanced point (stage bsb_summary's binding_limits table),
    as stacked bars; the limits that never reach 5 % of a point's total are summed as "other"."""
    modes = [m for m in ("single", "double") if m in set(table["mode"])]
    if not modes:  # no balanced point in any mode
        fig, ax = plt.subplots(figsize=(13, 3.8))
        ax.text(0.5, 0.5, "no balanced point: no limit holds a boundary", ha="center", va="center")
        ax.set_axis_off()
        fig.suptitle(title)
        return fig
    fig, axes = plt.subplots(len(modes), 2, figsize=(13, 3.8 * len(modes)), sharey=True, squeeze=False)
    shown = sorted(set(table.loc[table["share"] >= 0.05, "limit"]))
    colors = dict(zip(shown, plt.get_cmap("tab20").colors))
    for row, mode in zip(axes, modes):
        for ax, direction in zip(row, ("forward", "backward")):
            part = table[(table["mode"] == mode) & (table["direction"] == direction)]
            part = part.assign(limit=np.where(part["limit"].isin(shown), part["limit"], "other"))
            shares = part.pivot_table(index="com_x_m", columns="limit", values="share", aggfunc="sum").fillna(0.0)
            bottom = np.zeros(len(shares))
            width = 0.8 * np.min(np.diff(shares.index)) if len(shares) > 1 else 0.01
            for limit in [*shown, "other"]:
                if limit in shares:
                    ax.bar(shares.index, shares[limit], width, bottom=bottom, color=colors.get(limit, "0.7"),
                           label=limit.replace("_", " "))
                    bottom += shares[limit].to_numpy()
            ax.set(title=f"{BSB_STYLES[mode][1]}, {direction}", xlabel="COM X (m)", ylim=(0, 1))
        row[0].set_ylabel("share of |dv / d ln(limit)|")
    handles = {h.get_label(): h for ax in axes.ravel() for h in ax.get_legend_handles_labels()[0]}
    fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=6, fontsize=7, frameon=False)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig


def gait_against_bsb(envs: dict, com) -> plt.Figure:
    """Figure 12: the gait's COM state trajectory, transfer against the double contact BSB and
    swing against the single contact BSB, with each phase's start and end."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.0), sharey=True)
    for ax, (phase, mode) in zip(axes, (("transfer", "double"), ("swing", "single"))):
        _bsb_band(ax, envs[mode], mode)
        part = com[com["phase"] == phase]
        ax.plot(part["com_x_m"], part["com_vx_mps"], color="k", lw=2, label=f"COM, {phase}")
        ax.plot(part["com_x_m"].iloc[0], part["com_vx_mps"].iloc[0], "o", color="tab:green", ms=7, label="start")
        ax.plot(part["com_x_m"].iloc[-1], part["com_vx_mps"].iloc[-1], "s", color="tab:red", ms=7, label="end")
        _state_axes(ax, f"{phase} against the {BSB_STYLES[mode][1]} BSB (paper 000, Figure 12)")
    axes[0].set_ylabel("COM X velocity (m/s)")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _unbalanced_note(fig)
    return fig


def balance_measures(envs: dict, comparison, supports: dict) -> plt.Figure:
    """On Figure 11's axes, per contact mode: the BSB, the LIP's zero-step capture bounds (the
    XCoM criterion) and those of the LIP with a flywheel (stage balance_measures); the base of
    support (`supports`: mode -> (rear, front) X)."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.0), sharey=True)
    for ax, mode in zip(axes, ("single", "double")):
        color = BSB_STYLES[mode][0]
        _bsb_band(ax, envs[mode], mode)
        part = comparison[comparison["mode"] == mode].sort_values("com_x_m")
        for measure, style, label in (("lip", "-", "LIP / XCoM bounds"), ("flywheel", "--", "LIP with flywheel")):
            for side in ("forward", "backward"):
                ax.plot(part["com_x_m"], part[f"{measure}_{side}_mps"], style, color="k", lw=1.2,
                        label=label if side == "forward" else None)
        ax.axvspan(*supports[mode], color="0.8", alpha=0.6, label="base of support")
        ax.plot([], [], color=color)
        _state_axes(ax, f"{BSB_STYLES[mode][1]}: BSB against the LIP measures")
    axes[0].set_ylabel("COM X velocity (m/s)")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _unbalanced_note(fig)
    return fig


def gait_margins(margins) -> plt.Figure:
    """The gait's margins of stability (XCoM to the front and rear edges of each phase's base of
    support) through the step, shaded where the XCoM criterion and the BSB test disagree."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for column, label, style in (("mos_forward_m", "MoS to the front edge", "-"),
                                 ("mos_backward_m", "MoS to the rear edge", "--")):
        ax.plot(margins["t_s"], margins[column], style, color="k", lw=1.5, label=label)
    t = margins["t_s"].to_numpy()
    ax.fill_between(t, 0, 1, where=margins["disagree"].to_numpy(), transform=ax.get_xaxis_transform(),
                    color="tab:red", alpha=0.2, label="XCoM criterion and BSB disagree")
    boundary = margins.loc[margins["phase"] == "swing", "t_s"].min()
    ax.axvline(boundary, color="0.5", lw=0.8, ls=":")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.set(xlabel="t (s)", ylabel="margin of stability (m)", title="the gait's margin of stability (transfer | swing)")
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    return fig


def area_sensitivity(table) -> plt.Figure:
    """Per contact mode (first row): the BSB area's change for 1 % more of each limit, ranked."""
    modes = [m for m in ("single", "double") if m in set(table["mode"])]
    fig, axes = plt.subplots(1, max(len(modes), 1), figsize=(13, 4.8), squeeze=False)
    for ax, mode in zip(axes[0], modes):
        part = table[(table["mode"] == mode) & (table["com_y_m"] == table.loc[table["mode"] == mode, "com_y_m"].min())]
        part = part.sort_values("area_change_per_percent_m2ps")
        ax.barh(part["limit"].str.replace("_", " "), 1e3 * part["area_change_per_percent_m2ps"], color=BSB_STYLES[mode][0])
        ax.set(xlabel="area change for 1 % more of the limit (1e-3 m^2/s)", title=f"{BSB_STYLES[mode][1]} BSB")
        ax.tick_params(axis="y", labelsize=7)
    fig.suptitle("which upgrade buys the most balance")
    fig.tight_layout()
    return fig


def convergence(study) -> plt.Figure:
    """v_extreme per mesh at every study point, and the relative change to the previous mesh."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.6))
    # the meshes in the order solved, from the mode that solves the most (a mode may skip some)
    per_mode = [part["mesh"].drop_duplicates().tolist() for _, part in study.groupby("mode")]
    labels = max(per_mode, key=len)
    labels += [mesh for mesh in study["mesh"].drop_duplicates() if mesh not in labels]
    for (mode, x, direction), part in study.groupby(["mode", "com_x_m", "direction"]):
        label = f"{mode} x={x:+.2f} {direction}"
        positions = [labels.index(mesh) for mesh in part["mesh"]]
        axes[0].plot(positions, part["v_extreme_mps"], "o-", label=label)
        axes[1].semilogy(positions, part["relative_change"].abs(), "o-", label=label)
    for ax in axes:
        ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=6)
    axes[0].set(ylabel="v_extreme (m/s)", title="BSB value per mesh (a missing point: not balanced on that mesh)")
    axes[1].set(ylabel="|relative change| to the previous mesh", title="Mesh and horizon convergence")
    axes[1].axhline(0.01, color="k", ls="--", lw=1, label="1 %")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    return fig


SHAPING_COLUMNS = {"KE": "kinetic energy shaping", "PE": "potential energy shaping", "total": "total energy shaping"}
PORTRAIT_ROWS = (("phi_rad", r"$\phi$"), ("theta_h_rad", r"hip $\theta_h$"), ("theta_sk_rad", r"swing knee $\theta_{sk}$"),
                 ("theta_a_rad", r"stance ankle $\theta_a$"))


def _leg_over_strides(step, strides: int):
    """One leg's knee and ankle over `strides` strides from the periodic step: in stance it is the
    stance leg (theta_k, theta_a), in the next step the swing leg (-theta_sk, -theta_sa: the
    relabelling reverses the chain)."""
    t, period = step.t_s.to_numpy(), step.t_s.max()
    times, knee, ankle = [], [], []
    for k in range(2 * strides):
        stance = k % 2 == 0
        times.append(t + k * period)
        knee.append(step.theta_k_rad if stance else -step.theta_sk_rad)
        ankle.append(step.theta_a_rad if stance else -step.theta_sa_rad)
    return np.concatenate(times), np.concatenate(knee), np.concatenate(ankle)


def nominal_gait(passive) -> plt.Figure:
    """Figure 13: (a) knee and ankle of one leg over four strides of the passive gait, (b) the phase
    portrait of every coordinate during one step."""
    fig, (ax_t, ax_p) = plt.subplots(1, 2, figsize=(12, 4.2))
    t, knee, ankle = _leg_over_strides(passive, 4)
    ax_t.plot(t, knee, label="knee")
    ax_t.plot(t, ankle, label="ankle")
    ax_t.set(xlabel="t (s)", ylabel="angle (rad)", title="(a) one leg over four strides (passive gait)")
    ax_t.legend()
    for name in ("phi_rad", "theta_a_rad", "theta_k_rad", "theta_h_rad", "theta_sk_rad", "theta_sa_rad"):
        ax_p.plot(passive[name], passive[f"{name}_per_s"], label=name.replace("_rad", ""))
    ax_p.set(xlabel="angle (rad)", ylabel="rate (rad/s)", title="(b) phase portrait of one step")
    ax_p.legend(fontsize=8)
    fig.tight_layout()
    return fig


def shaping_phase_portraits(orbits) -> plt.Figure:
    """Figure 14: phase portraits of the passive and shaped gaits, a column per shaping strategy."""
    fig, axes = plt.subplots(len(PORTRAIT_ROWS), 3, figsize=(13, 12))
    passive = orbits[orbits.strategy == "passive"]
    for col, (strategy, title) in enumerate(SHAPING_COLUMNS.items()):
        cases = orbits[orbits.strategy == strategy]
        for row, (name, label) in enumerate(PORTRAIT_ROWS):
            ax = axes[row, col]
            ax.plot(passive[name], passive[f"{name}_per_s"], color="k", lw=1.5, label="passive")
            for (kappa, mu), case in cases.groupby(["kappa", "mu"]):
                ax.plot(case[name], case[f"{name}_per_s"], lw=1, label=rf"$\kappa$={kappa:g}, $\mu$={mu:g}")
            ax.set(xlabel=f"{label} (rad)", ylabel="rate (rad/s)")
            if row == 0:
                ax.set_title(title)
                ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def metabolic_cost(costs) -> plt.Figure:
    """Figure 15: eq. 46 summed over the actuated human joints, per case, stacked by joint."""
    fig, ax = plt.subplots(figsize=(11, 4.5))
    labels = [("passive" if r.strategy == "passive" else rf"{r.strategy} $\kappa$={r.kappa:g} $\mu$={r.mu:g}")
              for r in costs.itertuples()]
    x = np.arange(len(costs))
    bottom = np.zeros(len(costs))
    for joint in ("ankle", "knee", "hip", "swing_knee", "swing_ankle"):
        values = costs[f"cost_{joint}"].to_numpy()
        ax.bar(x, values, bottom=bottom, label=joint)
        bottom += values
    for xi, total in zip(x, costs.cost_total):
        ax.text(xi, total, f"{total:.2e}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x, labels, rotation=35, ha="right", fontsize=8)
    ax.set(ylabel=r"$\sum_j \alpha_j^2$ (eq. 46)", title="Estimated metabolic cost of the human joints")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def pe_shaping_torques(torques) -> plt.Figure:
    """Figure 18-like: eq. 47's ankle and knee commands over one gait cycle per BWS setting."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharex=True)
    for (name, stance, swing), frame in torques.groupby(["setting", "stance_bws", "swing_bws"], sort=False):
        for ax, joint in zip(axes, ("ankle", "knee")):
            ax.plot(frame.gait_cycle_pct, frame[f"{joint}_Nm"],
                    label=f"{name}: {stance:+.0%} stance, {swing:+.0%} swing BWS")
    for ax, joint in zip(axes, ("ankle", "knee")):
        ax.axvline(50, color="0.6", lw=0.6)
        ax.set(xlabel="gait cycle (%)  (stance | swing)", ylabel=f"{joint} command (Nm)",
               title=f"{joint} (eq. 47, Table 5 model)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
