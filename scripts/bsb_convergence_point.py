"""Stage bsb_convergence_point: the discretization study at one of its points (bsb.convergence.points),
v_extreme on each of the study's meshes and horizons; stage bsb_convergence joins the points."""
import pandas as pd

from exobalance import bsb, bsb_convergence, bsb_refine, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    config = smk.params.setup
    study = config["bsb"]["convergence"]
    point = study["points"][int(smk.wildcards.point)]
    mode = point["mode"]
    setup = bsb.Setup.from_config(tables, config)
    grids = {mode: bsb.grid_points(pd.read_parquet(smk.input.grid), (-10.0, 10.0))}
    meshes = {mode: [bsb.Mesh(m["horizon_s"], m["intervals"], m["points_per_interval"], m["grading"])
                     for m in study["meshes"] if mode in m.get("modes", ["single", "double"])]}
    reported = {mode: bsb_refine.refined_mesh(config["bsb"], mode)}
    solutions = {"sweep": {mode: (bsb.mesh_from_config(config["bsb"]), pd.concat(map(pd.read_parquet, smk.input.sweep)))},
                 "refined": {mode: (reported[mode], pd.read_parquet(smk.input.refined))}}
    table = bsb_convergence.study(setup, grids, solutions, [point], meshes, reported, study["relative_change"],
                                  bsb_refine.near_start_options(config["bsb"], study))
    provenance.write_table(table, smk.output.table, provenance.job_provenance(smk, "bsb_convergence_point"))
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
