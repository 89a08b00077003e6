"""Stage pe_shaping: eq. 47's knee and ankle commands on the unilateral exoskeleton (Table 5) along
the passive gait, for each body-weight-support setting; Figure 18-like plot."""
import pandas as pd
from exobalance.core import figures, stage
from exobalance.shaping import pe_shaping


def main(smk):
    tables = stage.load_inputs(smk)
    orbits = pd.read_parquet(smk.input.orbits)
    model = pe_shaping.LegModel.from_table(tables["es_pe_shaping_model"], smk.params.heel_length_m,
                                           smk.params.gravity_mps2)
    torques = pe_shaping.torque_commands(orbits[orbits.strategy == "passive"], model, smk.params.settings)
    stage.write_outputs(smk, tables={"torques": torques}, figures={"fig18": figures.pe_shaping_torques(torques)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
