"""Stage bsb_convergence: v_extreme on refined meshes and horizons at a few points (the default's evidence)."""
import pandas as pd

from exobalance import bsb, bsb_convergence, figures, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    config = smk.params.setup
    study = config["bsb"]["convergence"]
    setup = bsb.Setup.from_config(tables, config)
    grids = {mode: bsb.grid_points(pd.read_parquet(smk.input[f"{mode}_grid"]), (-10.0, 10.0))
             for mode in ("single", "double")}
    meshes = {mode: [bsb.Mesh(m["horizon_s"], m["intervals"], m["points_per_interval"], m["grading"])
                     for m in study["meshes"] if mode in m.get("modes", ["single", "double"])]
              for mode in ("single", "double")}
    trajectories = pd.concat([pd.read_parquet(smk.input[f"{mode}_trajectories"]) for mode in ("single", "double")])
    table = bsb_convergence.study(setup, grids, trajectories, study["points"], meshes,
                                  bsb.mesh_from_config(config["bsb"]), study["relative_change"],
                                  study["max_wall_time_s"], study["max_iterations"])
    provenance.write_table(table, smk.output.table, provenance.job_provenance(smk, "bsb_convergence"))
    provenance.save_figure(figures.convergence(table), [smk.output.figure_pdf, smk.output.figure_png])
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
