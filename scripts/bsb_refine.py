"""Stage bsb_refine: one contact mode's BSB in one direction, the sweep's solutions re-solved on the converged mesh."""
import logging

import pandas as pd

from exobalance import bsb, bsb_refine, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    config, mode, direction = smk.params.setup, smk.wildcards.mode, smk.wildcards.direction
    setup = bsb.Setup.from_config(tables, config)
    nlps = bsb_refine.refine_problems(setup, config["bsb"], mode)
    problem = nlps.near
    points, reach = bsb.grid_points(pd.read_parquet(smk.input.grid), config["bsb"]["x_window_m"])
    sweep_rows, sweep_trajectories = pd.read_parquet(smk.input.results), pd.read_parquet(smk.input.trajectories)
    sweep_mesh = bsb.mesh_from_config(config["bsb"])
    frames, trajectories = [], []
    for y in sorted(set(points[:, 1])):  # grid row by grid row, as the sweeps
        row = points[:, 1] == y
        results = bsb_refine.refine_row(setup, nlps, sweep_mesh, points[row], reach[row], direction,
                                        sweep_trajectories, log=logging.info)
        frames.append(bsb_refine.refined_rows(problem, points[row], direction, results,
                                              setup.check_points_per_interval, sweep_rows))
        trajectories.append(bsb_refine.refined_trajectories(problem, points[row], direction, results))
    empty = points[:0], direction, []  # a window without points still gives (empty) tables
    results = pd.concat(frames or [bsb_refine.refined_rows(problem, *empty, 0, sweep_rows)], ignore_index=True)
    trajectories = pd.concat(trajectories or [bsb.trajectory_rows(problem, *empty)], ignore_index=True)
    prov = provenance.job_provenance(smk, "bsb_refine")
    provenance.write_table(results, smk.output.results, prov)
    provenance.write_table(trajectories, smk.output.trajectories, prov)
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
