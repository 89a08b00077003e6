"""Stage bsb_convergence: the discretization study's table and figure, its points joined in config order
(the evidence for bsb.refine)."""
import pandas as pd

from exobalance import figures, provenance, stage


def main(smk):
    table = pd.concat(map(pd.read_parquet, smk.input.points), ignore_index=True)
    provenance.write_table(table, smk.output.table, provenance.job_provenance(smk, "bsb_convergence"))
    provenance.save_figure(figures.convergence(table), [smk.output.figure_pdf, smk.output.figure_png])
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
