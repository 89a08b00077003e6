"""Stage bsb: one contact mode's BSB in one direction, every grid point by continuation sweeps."""
import logging

import pandas as pd

from exobalance import bsb, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    config, mode, direction = smk.params.setup, smk.wildcards.mode, smk.wildcards.direction
    setup = bsb.Setup.from_config(tables, config)
    problem = setup.problem(mode, bsb.mesh_from_config(config["bsb"]))
    points, reach = bsb.grid_points(pd.read_parquet(smk.input.grid), config["bsb"]["x_window_m"])
    frames, trajectories = [], []
    for y in sorted(set(points[:, 1])):  # one continuation sweep per grid row
        row = points[:, 1] == y
        results, table = setup.sweep(problem, points[row], reach[row], direction, log=logging.info)
        frames.append(table)
        trajectories.append(bsb.trajectory_rows(problem, points[row], direction, results))
    prov = provenance.job_provenance(smk, "bsb")
    empty = [], direction, []  # a window without points still gives (empty) tables
    results = pd.concat(frames or [bsb.result_rows(problem, *empty, 0)], ignore_index=True)
    trajectories = pd.concat(trajectories or [bsb.trajectory_rows(problem, *empty)], ignore_index=True)
    provenance.write_table(results, smk.output.results, prov)
    provenance.write_table(trajectories, smk.output.trajectories, prov)
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
