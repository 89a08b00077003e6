"""The paper figures, one function each; every function returns a matplotlib Figure."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .actuator import LLA  # noqa: E402


def actuator_limits(lla: LLA, angles, data_angles=None, data_ratios=None) -> plt.Figure:
    """Figure 3: the torque-velocity hexagon at several output angles, the hexagonal-base volume
    over the output range, and the gear ratio fit with its data."""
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
