"""Everything the BSB NLPs of one run share, built from the parameter tables and the config, and
the NLPs of the refinement.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from exobalance.bsb.check import Tolerances
from exobalance.bsb.constraints import ContactLimits, Margins, ModeConstraints, Robot
from exobalance.bsb.linear_solver import LinearSolver
from exobalance.bsb.mesh import Mesh, Meshes
from exobalance.bsb.solver import Solver
from exobalance.bsb.transcription import Transcription
from exobalance.mina import actuator, model, pinocchio_model
from exobalance.mina.chain import PlanarChain
from exobalance.mina.workspace import ContactGeometry


@dataclass(frozen=True)
class Setup:
    """Everything the NLPs of one run share, from the tables and the config's model, actuator,
    workspace and bsb sections, its meshes among them; `transcription(mode, mesh)` builds one NLP,
    `solver(...)` IPOPT on it."""
    robot: Robot
    pin_model: object
    tolerances: object
    check_points_per_interval: int
    ipopt_options: dict
    margins: Margins
    retry_margins: Margins | None  # None: no retry
    linear_solver: LinearSolver
    meshes: Meshes

    @classmethod
    def from_config(cls, tables: dict, config: dict) -> "Setup":
        bsb = config["bsb"]
        params, _, _ = model.build_parameters(tables, config["model"]["fixed_joint_1_deg"],
                                              config["physics"]["gravity_mps2"])
        geometry = ContactGeometry.from_table(tables["foot_and_gait"].iloc[0], config["workspace"]["max_heel_up_deg"])
        joint_actuator = actuator.joint_actuator(tables, bsb["actuator"], config["actuator"]["gear_ratio_degree"])
        joints = actuator.dh_joints(tables["dh_joint_map"], tables["lla_joint_map"], tables["passive_torque"])
        limits = ContactLimits(bsb["friction_coefficient"], geometry.heel_a, geometry.toe_b, geometry.patch_c)
        pin_model = pinocchio_model.build_model(params, pinocchio_model.foot_points(
            geometry.heel_a, geometry.toe_b, params.lengths[0], geometry.patch_c))
        tolerances = Tolerances(**bsb["tolerances"])
        retry = bsb["retry_constraint_margin"]
        return cls(Robot(PlanarChain(params), joints, joint_actuator, geometry, limits), pin_model, tolerances,
                   bsb["check_points_per_interval"],
                   {"ipopt.max_iter": bsb["max_iterations"], "ipopt.max_wall_time": float(bsb["max_wall_time_s"])},
                   Margins.of(tolerances, bsb["constraint_margin"]), Margins.of(tolerances, retry) if retry else None,
                   LinearSolver.from_config(bsb), Meshes.from_config(bsb))

    def transcription(self, mode: str, mesh: Mesh, assembly: str = "compiled") -> Transcription:
        """The NLP of `mode` on `mesh`, within the config's margins (and its retry margins)."""
        return Transcription(ModeConstraints(self.robot, mode), mesh, self.margins, self.retry_margins, assembly)

    def solver(self, transcription: Transcription, linear_solver: LinearSolver | None = None,
               hard_time_limit_s: float | None = None, **ipopt_options) -> Solver:
        """IPOPT on `transcription` with the config's options updated by `ipopt_options`, and the
        config's linear solver unless `linear_solver` is given (hard_time_limit_s: Solver's)."""
        return Solver(transcription, linear_solver or self.linear_solver, {**self.ipopt_options, **ipopt_options},
                      hard_time_limit_s)


def grid_points(grid: pd.DataFrame, bsb: dict, stride: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(COM points, reaching configurations) of the workspace grid's BSB points inside bsb.x_window_m,
    by row and X; every K-th point of each row from its first, K = stride or bsb.grid_stride. The
    rows: the grid's BSB rows (workspace.bsb_rows_m), or a study's rows (bsb.rows_m, set by
    bsb.study.study_setup)."""
    stride = stride or bsb["grid_stride"]
    sel = row_points(grid, bsb)
    sel = sel[sel["com_x_m"].between(*bsb["x_window_m"])].sort_values(["com_y_m", "com_x_m"])
    sel = sel[sel.groupby("com_y_m").cumcount() % stride == 0]
    return sel[["com_x_m", "com_y_m"]].to_numpy(), sel[[f"theta_{k}_rad" for k in range(2, 8)]].to_numpy()


def row_points(grid: pd.DataFrame, bsb: dict) -> pd.DataFrame:
    """The workspace grid's points (in_workspace) on the BSB rows: the grid's (workspace.bsb_rows_m)
    or a study's (bsb.rows_m)."""
    rows = bsb.get("rows_m")
    in_rows = (np.isclose(grid["com_y_m"].to_numpy()[:, None], rows, atol=1e-9).any(axis=1) if rows
               else grid["bsb"].to_numpy(bool))
    return grid[in_rows & grid["in_workspace"].to_numpy(bool)]


def check_window(grid: pd.DataFrame, bsb: dict, mode: str, log) -> None:
    """Before any NLP is built: every BSB row of this mode's workspace (and every row of a study,
    bsb.rows_m) holds grid points inside bsb.x_window_m. A single contact row without stops the run (ValueError naming the key and the
    row's X span: the double contact workspace lies inside the single contact one, so no mode has a
    point there); a double contact one is legitimate (that workspace is the narrower), so it is
    logged and the mode's tables have no points there."""
    low, high = bsb["x_window_m"]
    points = row_points(grid, bsb)
    for y in bsb.get("rows_m", []):  # a study's rows: each must hold points of the workspace
        if not np.isclose(points["com_y_m"].to_numpy(float), y, atol=1e-9).any():
            if mode == "single":
                raise ValueError(f"config bsb.rows_m (the study's rows_m): no grid point of any contact mode on the "
                                 f"row Y = {y:g} m")
            log(f"bsb.rows_m (the study's rows_m): no {mode} contact grid point on the row Y = {y:g} m: its tables "
                "have none there")
    for y, row in points.groupby("com_y_m"):
        if row["com_x_m"].between(low, high).any():
            continue
        where = f"on the row Y = {y:g} m (the {mode} contact workspace's grid points there span X = " \
                f"{row['com_x_m'].min():g} to {row['com_x_m'].max():g} m)"
        if mode == "single":
            raise ValueError(f"config bsb.x_window_m = [{low:g}, {high:g}] holds no grid point of any contact mode "
                             f"{where}")
        log(f"bsb.x_window_m = [{low:g}, {high:g}] holds no {mode} contact grid point {where}: its tables have none")


def near_start_options(bsb: dict, limits: dict) -> dict:
    """IPOPT options for starts near an optimum: the small monotone barrier of bsb.refine.mu_init
    (the default barrier, 0.1, pushes a projected solution far into the interior first), and the
    iteration and time limits of `limits` (a config section with max_iterations, max_wall_time_s)."""
    return {"ipopt.mu_init": float(bsb["refine"]["mu_init"]), "ipopt.mu_strategy": "monotone",
            "ipopt.max_iter": int(limits["max_iterations"]), "ipopt.max_wall_time": float(limits["max_wall_time_s"])}


@dataclass
class RefineSolvers:
    """IPOPT on the NLP on a converged mesh, with two sets of options."""
    near: Solver  # for starts near an optimum (near_start_options)
    cold: Solver  # for the static starts: the sweep's adaptive barrier
    rest_start: bool = False  # also the static start at the sweep optimum's final configuration
    better_neighbour: bool = True  # the pass along the row also starts from each better neighbour


def refine_solvers(setup: Setup, bsb: dict, mode: str) -> RefineSolvers:
    """The refinement's solvers on the converged mesh's NLP, with its iteration and time limits
    (bsb.refine)."""
    transcription, limits = setup.transcription(mode, setup.meshes.refine[mode]), bsb["refine"]
    cold = {"ipopt.max_iter": int(limits["max_iterations"]), "ipopt.max_wall_time": float(limits["max_wall_time_s"])}
    return RefineSolvers(setup.solver(transcription, **near_start_options(bsb, limits)),
                         setup.solver(transcription, **cold), mode in limits["rest_start_modes"],
                         mode in limits["better_neighbour_modes"])
