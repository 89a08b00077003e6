"""Stage bsb_summary: balanced X ranges and the paper's claims, the gait against the BSBs, Figures 11-12."""
import pandas as pd
from exobalance.bsb import measures
from exobalance.bsb import summary as bsb_summary
from exobalance.core import compare, figures, stage
from exobalance.mina import workspace


def main(smk):
    tables = stage.load_inputs(smk)
    y = smk.params.bsb_rows_m[0]
    results = {mode: pd.read_parquet(smk.input[mode]) for mode in ("single", "double")}
    xranges = {mode: pd.read_parquet(smk.input[f"{mode}_xrange"]) for mode in ("single", "double")}
    summary = bsb_summary.summary(results, xranges, y)
    envs = {mode: bsb_summary.envelope(results[mode], y) for mode in results}
    com = pd.read_parquet(smk.input.com)
    paper = bsb_summary.paper_rows(summary, tables["ref_mina_numbers"], smk.params.grid_spacing_m)
    starts = pd.concat([pd.read_parquet(path) for path in [*smk.input.sweep_starts, *smk.input.refined_starts]],
                       ignore_index=True)
    geometry = workspace.ContactGeometry.from_table(tables["foot_and_gait"].iloc[0], smk.params.max_heel_up_deg)
    supports = {mode: measures.support_edges(geometry, mode) for mode in results}
    limits = {mode: summary.loc[(summary["mode"] == mode) & summary["quantity"].isin(
        ["workspace_x_min", "workspace_x_max"]), "value"].tolist() for mode in results}
    sweep_envs = {mode: bsb_summary.envelope(results[mode], y, "sweep_") for mode in results}
    binding = pd.concat([bsb_summary.binding_limits(results[mode]) for mode in results], ignore_index=True)
    stage.write_outputs(
        smk, tables={"summary": summary, "gait": bsb_summary.gait_against_bsb(com, envs), "paper": paper,
                     "starts": starts, "start_summary": bsb_summary.start_summary(starts), "binding": binding,
                     "enclosure": bsb_summary.enclosure(envs, binding)},
        texts={"paper_markdown": compare.to_markdown(paper)},
        figures={"fig11": figures.bsb_state_space(envs, limits, supports, sweep_envs),
                 "fig12": figures.gait_against_bsb(envs, com), "binding": figures.binding_limits(binding)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
