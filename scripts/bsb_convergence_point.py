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
    solutions = {level: {mode: (pd.read_parquet(smk.input[f"{level}_results"]), pd.read_parquet(smk.input[level]))}
                 for level in ("sweep", "refined")}
    meshes = setup.meshes
    table, starts = bsb_convergence.study(setup, grids, solutions, [point], meshes.convergence, meshes.refine,
                                          study["relative_change"], bsb.near_start_options(config["bsb"], study))
    stage.write_outputs(smk, tables={"table": table, "starts": starts})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
