"""Stage bsb_table: both directions of one contact mode's BSB in one table (and its trajectories)."""
import pandas as pd
from exobalance.core import stage


def main(smk):
    stage.write_outputs(smk, tables={kind: pd.concat([pd.read_parquet(path) for path in smk.input[kind]],
                                                     ignore_index=True) for kind in ("results", "trajectories")})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
