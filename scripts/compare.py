"""Stage compare: the paper's numbers beside ours, as Parquet and as the README's Markdown table."""
import pandas as pd
from exobalance.core import compare, stage


def main(smk):
    tables = stage.load_inputs(smk)
    results = {name: pd.read_parquet(smk.input[name])
               for name in ("equivalent", "bounds", "summary", "fit", "actuator_designs", "exoskeleton_mass")}
    rows = (compare.model_rows(results["equivalent"], results["summary"], tables["ref_table2_equivalent"],
                               tables["ref_mina_numbers"])
            + compare.bounds_rows(results["bounds"], tables["ref_table3_combined"], tables["ref_table3_dh"])
            + compare.actuator_rows(results["fit"], tables["ref_mina_numbers"])
            + compare.workspace_rows({mode: pd.read_parquet(smk.input[f"{mode}_xrange"]) for mode in ("single", "double")},
                                     tables["ref_mina_numbers"])
            + compare.gait_rows(pd.read_parquet(smk.input.gait_checks), tables["ref_mina_numbers"])
            + compare.actuator_design_rows(results["actuator_designs"], results["exoskeleton_mass"],
                                           tables["ref_es_claims"]))
    table = pd.DataFrame(rows, columns=compare.COLUMNS)
    stage.write_outputs(smk, tables={"table": table}, texts={"markdown": compare.to_markdown(table),
                                                            "key_markdown": compare.to_markdown(compare.key_rows(table))})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
