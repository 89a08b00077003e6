"""Stage shaping_tables: paper 002's Tables 3-4, eq. 46's metabolic cost, Figures 13-15."""
import pandas as pd
from exobalance.core import figures, stage
from exobalance.shaping import biped
from exobalance.shaping import tables as shaping_tables


def main(smk):
    tables = stage.load_inputs(smk)
    gaits, orbits = pd.read_parquet(smk.input.gaits), pd.read_parquet(smk.input.orbits)
    params = biped.BipedParameters.from_table(tables["es_biped_body"], smk.params.gravity_mps2)
    t3 = shaping_tables.table3(gaits, tables["ref_es_table3"])
    t4 = shaping_tables.table4(gaits, tables["ref_es_table4"])
    cost = shaping_tables.metabolic_cost(orbits, params.total_mass, params.gravity, params.leg_length)
    stage.write_outputs(smk, tables={"table3": t3, "table4": t4, "metabolic_cost": cost},
                        texts={"markdown": shaping_tables.to_markdown(t3, t4)},
                        figures={"fig13": figures.nominal_gait(orbits[orbits.strategy == "passive"]),
                                 "fig14": figures.shaping_phase_portraits(orbits), "fig15": figures.metabolic_cost(cost)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
