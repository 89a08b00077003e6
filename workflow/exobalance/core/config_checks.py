"""The rules of a config that its schema cannot state, checked before any job: each one broken is
refused with the key, its value and the rule. (What depends on the workspace as well, a BSB row
or window without grid points, is checked by the first stage that has the grid.)"""
from __future__ import annotations

GRID_TOLERANCE = 1e-6  # in grid spacings: a value this close to a multiple of the spacing is on it


class ConfigError(ValueError):
    """A config value that breaks a rule: the message names the key, the value and the rule."""


def check(config: dict) -> None:
    """Raise ConfigError for the first broken rule of `config` (validated by its schema already)."""
    spacing = float(config["workspace"]["grid_spacing_m"])
    bsb = config["bsb"]
    low, high = bsb["x_window_m"]
    if not low < high:
        raise ConfigError(f"bsb.x_window_m = {bsb['x_window_m']}: the window [min, max] needs min < max")
    for k, y in enumerate(config["workspace"]["bsb_rows_m"]):
        _on_grid(f"workspace.bsb_rows_m[{k}]", y, spacing, "a BSB row is a grid row")
    for k, y in enumerate(bsb.get("rows_m", [])):  # a study's rows (bsb.study.study_setup)
        _on_grid(f"bsb.rows_m[{k}] (the study's rows_m)", y, spacing, "a BSB row is a grid row")
    for k, point in enumerate(bsb["convergence"]["points"]):
        _on_grid(f"bsb.convergence.points[{k}].com_x_m", point["com_x_m"], spacing,
                 "a study point is a grid point of the first BSB row")


def _on_grid(key: str, value: float, spacing: float, rule: str) -> None:
    steps = value / spacing
    if abs(steps - round(steps)) > GRID_TOLERANCE:
        raise ConfigError(f"{key} = {value:g}: {rule}, a multiple of workspace.grid_spacing_m = {spacing:g} m "
                          f"(the nearest: {round(steps) * spacing:.10g})")
