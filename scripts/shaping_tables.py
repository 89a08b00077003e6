"""Stage shaping_tables: paper 002's Tables 3-4, eq. 46's metabolic cost, Figures 13-15."""
import pandas as pd

from exobalance import biped, figures, provenance, shaping_tables, stage


def main(smk):
    tables = stage.load_inputs(smk)
    gaits, orbits = pd.read_parquet(smk.input.gaits), pd.read_parquet(smk.input.orbits)
    params = biped.BipedParameters.from_table(tables["es_biped_body"], smk.params.gravity_mps2)
    t3 = shaping_tables.table3(gaits, tables["ref_es_table3"])
    t4 = shaping_tables.table4(gaits, tables["ref_es_table4"])
    cost = shaping_tables.metabolic_cost(orbits, params.total_mass, params.gravity, params.leg_length)
    prov = provenance.job_provenance(smk, "shaping_tables")
    provenance.write_table(t3, smk.output.table3, prov)
    provenance.write_table(t4, smk.output.table4, prov)
    provenance.write_table(cost, smk.output.metabolic_cost, prov)
    provenance.write_text(shaping_tables.to_markdown(t3, t4), smk.output.markdown)
    provenance.save_figure(figures.nominal_gait(orbits[orbits.strategy == "passive"]),
                           [smk.output.fig13_pdf, smk.output.fig13_png])
    provenance.save_figure(figures.shaping_phase_portraits(orbits), [smk.output.fig14_pdf, smk.output.fig14_png])
    provenance.save_figure(figures.metabolic_cost(cost), [smk.output.fig15_pdf, smk.output.fig15_png])
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
