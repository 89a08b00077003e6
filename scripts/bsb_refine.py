"""Stage bsb_refine: one contact mode's BSB in one direction on the converged mesh, continued along each
grid row from the first step of all parts of stage bsb_refine_points."""
import logging

import numpy as np
import pandas as pd
from exobalance import bsb
from exobalance.core import stage


def main(smk):
    tables = stage.load_inputs(smk)
    config, mode, direction = smk.params.setup, smk.wildcards.mode, smk.wildcards.direction
    setup = bsb.Setup.from_config(tables, config)
    solvers = bsb.refine_solvers(setup, config["bsb"], mode)
    transcription = solvers.near.transcription
    points, _ = bsb.grid_points(pd.read_parquet(smk.input.grid), config["bsb"])
    sweep_rows = pd.read_parquet(smk.input.results)
    first_step = pd.concat([pd.read_parquet(path) for path in smk.input.first_step], ignore_index=True)
    first_starts = pd.concat([pd.read_parquet(path) for path in smk.input.first_step_starts], ignore_index=True)
    first_results = bsb.first_step_results(first_step, first_starts, points)
    if "tighter_results" in smk.input.keys():  # a study's looser variant: from the tighter one's solutions
        first_results = bsb.from_tighter(setup, solvers, points, direction, first_results,
                                         pd.read_parquet(smk.input.tighter_results),
                                         pd.read_parquet(smk.input.tighter_trajectories), log=logging.info)
    frames, trajectories, starts = [], [], []
    for y in sorted(set(points[:, 1])):  # grid row by grid row, as the sweeps
        row = np.flatnonzero(points[:, 1] == y)
        results = bsb.continue_row(setup, solvers, points[row], direction, [first_results[k] for k in row],
                                   log=logging.info)
        frames.append(bsb.refined_rows(transcription, points[row], direction, results, setup.check_points_per_interval,
                                       sweep_rows))
        trajectories.append(bsb.refined_trajectories(transcription, points[row], direction, results))
        starts.append(bsb.start_table("refinement", mode, direction, points[row], results, transcription.mesh))
    empty = points[:0], direction, []  # a window without points still gives (empty) tables
    results = pd.concat(frames or [bsb.refined_rows(transcription, *empty, 0, sweep_rows)], ignore_index=True)
    trajectories = pd.concat(trajectories or [bsb.trajectory_rows(transcription, *empty)], ignore_index=True)
    starts = pd.concat(starts or [bsb.start_table("refinement", mode, direction, [], [], transcription.mesh)],
                       ignore_index=True)
    stage.write_outputs(smk, tables={"results": results, "trajectories": trajectories, "starts": starts})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
