"""Stage bsb_refine_points: one part of the refinement's first step (the sweep and static starts on the
converged mesh) for one contact mode and direction; stage bsb_refine continues from all parts."""
import logging

import pandas as pd
from exobalance import bsb
from exobalance.core import stage


def main(smk):
    tables = stage.load_inputs(smk)
    config, mode, direction = smk.params.setup, smk.wildcards.mode, smk.wildcards.direction
    setup = bsb.Setup.from_config(tables, config)
    solvers = bsb.refine_solvers(setup, config["bsb"], mode)
    points, reach = bsb.grid_points(pd.read_parquet(smk.input.grid), config["bsb"])
    sweep_rows = pd.read_parquet(smk.input.results)
    indices = bsb.part_indices(points, sweep_rows, config["bsb"]["refine"]["parts"], int(smk.wildcards.part))
    results = bsb.refine_points(setup, solvers, sweep_rows, points, reach, direction,
                                pd.read_parquet(smk.input.trajectories), indices, log=logging.info)
    starts = bsb.start_table("refinement", mode, direction, points, results, solvers.near.mesh)
    stage.write_outputs(smk, tables={"results": bsb.first_step_table(points, results), "starts": starts})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
