"""Stage workspace: the COM workspace of one contact mode, sampled and optimized, and its grid."""
import logging

import numpy as np
from exobalance.core import stage
from exobalance.mina import workspace


def main(smk):
    tables = stage.load_inputs(smk)
    p = smk.params
    planar, geometry = workspace.chain_and_geometry(tables, p.fixed_joint_1_deg, p.gravity_mps2, p.max_heel_up_deg)
    contact = workspace.ContactKinematics(planar, geometry, smk.wildcards.mode)
    rng = np.random.default_rng(p.seed)
    Q = workspace.sample_configurations(planar, contact, p.samples, rng, p.at_bound_probability)
    cloud = workspace.cloud_table(planar, Q)
    coms = cloud[["com_x_m", "com_y_m"]].to_numpy().T
    near_bsb_rows = sorted({round(y + dy, 10) for y in p.bsb_rows_m for dy in p.sensitivity_offsets_m})
    xranges = workspace.x_ranges(planar, contact, Q, coms, p.grid_spacing_m, p.sample_band_m, p.starts, rng,
                                 near_bsb_rows)
    grid = workspace.grid(planar, contact, xranges, Q, coms, p.grid_spacing_m, p.bsb_rows_m, p.bsb_all_rows,
                          p.starts)
    if not p.bsb_all_rows:
        workspace.check_bsb_rows(grid, p.bsb_rows_m, smk.wildcards.mode, logging.warning)
    stage.write_outputs(smk, tables={"cloud": cloud, "xrange": xranges,
                                     "boundary": workspace.boundary(coms, p.boundary_bin_m), "grid": grid})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
