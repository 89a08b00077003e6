"""Stage bsb_convergence_point: the discretization study at one of its points (bsb.convergence.points),
v_extreme on each of the study's meshes and horizons; stage bsb_convergence joins the points."""
import pandas as pd
from exobalance import bsb
from exobalance.bsb import convergence as bsb_convergence
from exobalance.core import stage


def main(smk):
    tables = stage.load_inputs(smk)
    config = smk.params.setup
    study = config["bsb"]["convergence"]
    index = int(smk.wildcards.point)
    point = study["points"][index]
    mode = point["mode"]
    grids = {mode: bsb.grid_points(pd.read_parquet(smk.input.grid), config["bsb"], stride=1)}
    bsb_convergence.study_point_index(grids[mode][0], point, f"config bsb.convergence.points[{index}]")
    setup = bsb.Setup.from_config(tables, config)
    meshes = {mode: [bsb.Mesh.from_config(m)
                     for m in study["meshes"] if mode in m.get("modes", ["single", "double"])]}
    reported = {mode: bsb.Mesh.from_config(config["bsb"]["refine"][mode])}
    solutions = {"sweep": {mode: (bsb.Mesh.from_config(config["bsb"]["sweep_mesh"]), pd.read_parquet(smk.input.sweep))},
                 "refined": {mode: (reported[mode], pd.read_parquet(smk.input.refined))}}
    table, starts = bsb_convergence.study(setup, grids, solutions, [point], meshes, reported, study["relative_change"],
                                  bsb.near_start_options(config["bsb"], study))
    stage.write_outputs(smk, tables={"table": table, "starts": starts})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
