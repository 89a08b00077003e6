"""Stage bsb_refine_points: one part of the refinement's first step (the sweep and static starts on the
converged mesh) for one contact mode and direction; stage bsb_refine continues from all parts."""
import logging

import pandas as pd

from exobalance import bsb, bsb_refine, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    config, mode, direction = smk.params.setup, smk.wildcards.mode, smk.wildcards.direction
    setup = bsb.Setup.from_config(tables, config)
    nlps = bsb_refine.refine_problems(setup, config["bsb"], mode)
    points, reach = bsb.grid_points(pd.read_parquet(smk.input.grid), config["bsb"]["x_window_m"])
    indices = bsb_refine.part_indices(points, pd.read_parquet(smk.input.results), config["bsb"]["refine"]["parts"],
                                      int(smk.wildcards.part))
    results = bsb_refine.refine_points(setup, nlps, bsb.mesh_from_config(config["bsb"]), points, reach, direction,
                                       pd.read_parquet(smk.input.trajectories), indices, log=logging.info)
    prov = provenance.job_provenance(smk, "bsb_refine_points")
    provenance.write_table(bsb_refine.first_step_table(points, results), smk.output.results, prov)
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
