"""Balance stability boundaries (paper 000, Mummolo et al. 2018): one NLP per grid point and direction.

Modules, in the order of the method:
  mesh           the trajectory space: clamped B-splines on a graded knot mesh, collocation times
  constraints    the physics of one contact mode at one collocation point (constraints I-IV)
  transcription  the NLP of one contact mode on a mesh, grid point and direction as parameters
  solver         IPOPT on one transcribed NLP: options, linear solver, one instance per kind of start
  linear_solver, condensed_kkt.c   the KKT systems' linear solver
  check          the independent check of a solution (Pinocchio, on a finer time grid)
  starts         the kinds of start and their records
  solve          one grid point from several starts, each in a guarded process, the best checked optimum kept
  method         the algorithm: continuation sweeps, refinement on the converged mesh, outward
                 continuation, the pass along the row
  results        the stages' tables, and stored solutions read back as starts
  setup          what the NLPs of one run share, from the tables and the config
  summary, convergence, bench: the tables and figures, the discretization study, the benchmark
  measures       the balance measures beside the BSB (XCoM / capture point, flywheel, margin of stability, area)

The names the stage scripts use are importable from here.
"""
from exobalance.bsb.mesh import Mesh, Meshes
from exobalance.bsb.method import (below_chord, continue_row, from_tighter, part_indices, refine_points, refine_row,
                                   row_starts, sweep, sweep_row)
from exobalance.bsb.constraints import DIRECTIONS, ContactLimits, Margins, ModeConstraints, Robot, closed_chain
from exobalance.bsb.results import (RESULT_COLUMNS, SWEEP_COLUMNS, first_step_results, first_step_table, project,
                                    refined_rows, refined_trajectories, result_rows, solution_mesh,
                                    stored_final_configuration, stored_solution, trajectory_rows)
from exobalance.bsb.setup import RefineSolvers, Setup, check_window, grid_points, near_start_options, refine_solvers
from exobalance.bsb.solve import better_result, guarded_solve, solve_point
from exobalance.bsb.solver import Solver, hard_time_limit
from exobalance.bsb.starts import Start
from exobalance.bsb.starts import table as start_table
from exobalance.bsb.transcription import Transcription

__all__ = ["Mesh", "Meshes", "below_chord", "continue_row", "from_tighter", "part_indices", "refine_points",
           "refine_row", "row_starts", "sweep", "sweep_row",
           "DIRECTIONS", "ContactLimits", "Margins", "ModeConstraints", "Robot", "closed_chain", "Solver",
           "hard_time_limit", "Transcription",
           "RESULT_COLUMNS", "SWEEP_COLUMNS", "first_step_results", "first_step_table", "project", "refined_rows",
           "refined_trajectories", "result_rows", "solution_mesh", "stored_final_configuration", "stored_solution",
           "trajectory_rows", "RefineSolvers", "Setup", "check_window", "grid_points", "near_start_options",
           "refine_solvers", "better_result", "guarded_solve", "solve_point", "Start", "start_table"]
