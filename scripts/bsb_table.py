"""Stage bsb_table: both directions of one contact mode's BSB in one table (and its trajectories)."""
import pandas as pd

from exobalance import provenance, stage


def main(smk):
    prov = provenance.job_provenance(smk, "bsb_table")
    for kind in ("results", "trajectories"):
        table = pd.concat([pd.read_parquet(path) for path in smk.input[kind]], ignore_index=True)
        provenance.write_table(table, smk.output[kind], prov)
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
