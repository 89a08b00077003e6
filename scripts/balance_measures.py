"""Stage balance_measures: the BSB beside the LIP's XCoM bounds, the flywheel LIP, the gait's margin
of stability and the BSB's area sensitivities."""
import pandas as pd
from exobalance.bsb import measures
from exobalance.bsb import summary as bsb_summary
from exobalance.core import figures, stage
from exobalance.mina import workspace


def main(smk):
    tables = stage.load_inputs(smk)
    p = smk.params
    planar, geometry = workspace.chain_and_geometry(tables, p.fixed_joint_1_deg, p.gravity_mps2, p.max_heel_up_deg)
    limits = pd.read_parquet(smk.input.joint_limits)
    hip = limits[limits["dh_joint"] == measures.HIP + 2]
    results = {mode: pd.read_parquet(smk.input[mode]) for mode in ("single", "double")}
    grids = {mode: pd.read_parquet(smk.input[f"{mode}_grid"]) for mode in results}
    comparison = pd.concat([measures.comparison(results[mode], grids[mode], planar, geometry, hip, mode)
                            for mode in results], ignore_index=True)
    y = p.bsb_rows_m[0]
    envs = {mode: bsb_summary.envelope(results[mode], y) for mode in results}
    margins = measures.gait_margins(pd.read_parquet(smk.input.com), geometry, planar.params.gravity, envs)
    areas = pd.concat([measures.area_sensitivities(results[mode], p.grid_spacing_m) for mode in results],
                      ignore_index=True)
    supports = {mode: measures.support_edges(geometry, mode) for mode in results}
    stage.write_outputs(
        smk, tables={"comparison": comparison, "agreement": measures.agreement(comparison, p.grid_spacing_m),
                     "margins": margins, "areas": areas},
        figures={"measures": figures.balance_measures(envs, comparison, supports),
                 "margins_figure": figures.gait_margins(margins), "areas_figure": figures.area_sensitivity(areas)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
