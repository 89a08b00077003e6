"""Stage bsb_convergence: the discretization study's table and figure, its points joined in config order
(the evidence for bsb.refine)."""
import pandas as pd
from exobalance.core import figures, stage


def main(smk):
    table = pd.concat(map(pd.read_parquet, smk.input.points), ignore_index=True)
    starts = pd.concat(map(pd.read_parquet, smk.input.starts), ignore_index=True)
    stage.write_outputs(smk, tables={"table": table, "starts": starts}, figures={"figure": figures.convergence(table)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
