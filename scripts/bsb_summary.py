"""Stage bsb_summary: balanced X ranges and the paper's claims, the gait against the BSBs, Figures 11-12."""
import pandas as pd

from exobalance import bsb_summary, compare, figures, provenance, stage, workspace


def main(smk):
    tables = stage.load_inputs(smk)
    y = smk.params.bsb_rows_m[0]
    results = {mode: pd.read_parquet(smk.input[mode]) for mode in ("single", "double")}
    xranges = {mode: pd.read_parquet(smk.input[f"{mode}_xrange"]) for mode in ("single", "double")}
    summary = bsb_summary.summary(results, xranges, y)
    envs = {mode: bsb_summary.envelope(results[mode], y) for mode in results}
    com = pd.read_parquet(smk.input.com)
    prov = provenance.job_provenance(smk, "bsb_summary")
    provenance.write_table(summary, smk.output.summary, prov)
    provenance.write_table(bsb_summary.gait_against_bsb(com, envs), smk.output.gait, prov)
    paper = bsb_summary.paper_rows(summary, tables["ref_mina_numbers"], smk.params.grid_spacing_m)
    provenance.write_table(paper, smk.output.paper, prov)
    provenance.write_text(compare.to_markdown(paper), smk.output.paper_markdown)
    sweeps = [bsb_summary.starts(pd.read_parquet(path), "sweep") for path in smk.input.sweeps]
    refinements = [bsb_summary.starts(results[mode], "refinement") for mode in ("single", "double")]
    starts = pd.concat(sweeps + refinements, ignore_index=True)
    provenance.write_table(starts, smk.output.starts, prov)
    provenance.write_table(bsb_summary.start_summary(starts), smk.output.start_summary, prov)
    geometry = workspace.ContactGeometry.from_table(tables["foot_and_gait"].iloc[0], smk.params.max_heel_up_deg)
    limits = {mode: summary.loc[(summary["mode"] == mode) & summary["quantity"].isin(
        ["workspace_x_min", "workspace_x_max"]), "value"].tolist() for mode in results}
    sweep_envs = {mode: bsb_summary.envelope(results[mode], y, "sweep_") for mode in results}
    provenance.save_figure(figures.bsb_state_space(envs, limits, geometry, sweep_envs),
                           [smk.output.fig11_pdf, smk.output.fig11_png])
    provenance.save_figure(figures.gait_against_bsb(envs, com), [smk.output.fig12_pdf, smk.output.fig12_png])
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
