"""Stage bsb_convergence: v_extreme on refined meshes and horizons at a few points (the evidence for bsb.refine)."""
import pandas as pd

from exobalance import bsb, bsb_convergence, bsb_refine, figures, provenance, stage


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
    reported = {mode: bsb_refine.refined_mesh(config["bsb"], mode) for mode in ("single", "double")}
    sweep_mesh = bsb.mesh_from_config(config["bsb"])
    solutions = {"sweep": {mode: (sweep_mesh, pd.concat(map(pd.read_parquet, smk.input[f"{mode}_sweep"])))
                           for mode in ("single", "double")},
                 "refined": {mode: (reported[mode], pd.read_parquet(smk.input[f"{mode}_refined"]))
                             for mode in ("single", "double")}}
    table = bsb_convergence.study(setup, grids, solutions, study["points"], meshes, reported,
                                  study["relative_change"], bsb_refine.near_start_options(config["bsb"], study))
    provenance.write_table(table, smk.output.table, provenance.job_provenance(smk, "bsb_convergence"))
    provenance.save_figure(figures.convergence(table), [smk.output.figure_pdf, smk.output.figure_png])
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
