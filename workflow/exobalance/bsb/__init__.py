"""Balance stability boundaries (paper 000, Mummolo et al. 2018): one NLP per grid point and direction.

Modules, in the order of the method:
  mesh      the trajectory space: clamped B-splines on a graded knot mesh, collocation times
  problem   the NLP of one contact mode and mesh (constraints I-IV), grid point and direction as parameters
  check     the independent check of a solution (Pinocchio, on a finer time grid)
  solve     one grid point from several starts, each in a guarded process, the best checked optimum kept
  method    the algorithm: continuation sweeps, refinement on the converged mesh, outward
            continuation, the pass along the row
  results   the stages' tables, and stored solutions read back as starts
  setup     what the NLPs of one run share, from the tables and the config
  summary, convergence, bench: the tables and figures, the discretization study, the benchmark

The names the stage scripts use are importable from here.
"""
from exobalance.bsb.mesh import Mesh, Meshes
from exobalance.bsb.method import (below_chord, continue_row, from_tighter, part_indices, refine_points, refine_row,
                                   row_starts, sweep, sweep_row)
from exobalance.bsb.problem import DIRECTIONS, BSBProblem, ContactLimits, Margins, closed_chain, hard_time_limit
from exobalance.bsb.results import (RESULT_COLUMNS, SWEEP_COLUMNS, first_step_results, first_step_table, project,
                                    refined_rows, refined_trajectories, result_rows, solution_mesh,
                                    stored_final_configuration, stored_solution, trajectory_rows)
from exobalance.bsb.setup import RefineNLPs, Setup, check_window, grid_points, near_start_options, refine_problems
from exobalance.bsb.solve import better_result, guarded_solve, solve_point
from exobalance.bsb.starts import Start
from exobalance.bsb.starts import table as start_table

__all__ = ["Mesh", "Meshes", "below_chord", "continue_row", "from_tighter", "part_indices", "refine_points",
           "refine_row", "row_starts", "sweep", "sweep_row",
           "DIRECTIONS", "BSBProblem", "ContactLimits", "Margins", "closed_chain", "hard_time_limit",
           "RESULT_COLUMNS", "SWEEP_COLUMNS", "first_step_results", "first_step_table", "project", "refined_rows",
           "refined_trajectories", "result_rows", "solution_mesh", "stored_final_configuration", "stored_solution",
           "trajectory_rows", "RefineNLPs", "Setup", "check_window", "grid_points", "near_start_options",
           "refine_problems", "better_result", "guarded_solve", "solve_point", "Start", "start_table"]
