"""Stage bsb: one contact mode's BSB in one direction, every grid point by continuation sweeps."""
import logging

import pandas as pd
from exobalance import bsb
from exobalance.core import stage


def main(smk):
    tables = stage.load_inputs(smk)
    config, mode, direction = smk.params.setup, smk.wildcards.mode, smk.wildcards.direction
    setup = bsb.Setup.from_config(tables, config)
    grid = pd.read_parquet(smk.input.grid)
    bsb.check_window(grid, config["bsb"], mode, logging.warning)
    points, reach = bsb.grid_points(grid, config["bsb"])
    solver = setup.solver(setup.transcription(mode, setup.meshes.sweep))
    transcription = solver.transcription
    frames, trajectories, starts = [], [], []
    for y in sorted(set(points[:, 1])):  # one continuation sweep per grid row
        row = points[:, 1] == y
        results, table = bsb.sweep(setup, solver, points[row], reach[row], direction, log=logging.info)
        frames.append(table)
        trajectories.append(bsb.trajectory_rows(transcription, points[row], direction, results))
        starts.append(bsb.start_table("sweep", mode, direction, points[row], results, transcription.mesh))
    empty = [], direction, []  # a window without points still gives (empty) tables
    results = pd.concat(frames or [bsb.result_rows(transcription, *empty, 0)], ignore_index=True)
    trajectories = pd.concat(trajectories or [bsb.trajectory_rows(transcription, *empty)], ignore_index=True)
    starts = pd.concat(starts or [bsb.start_table("sweep", mode, direction, [], [], transcription.mesh)], ignore_index=True)
    stage.write_outputs(smk, tables={"results": results, "trajectories": trajectories, "starts": starts})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
