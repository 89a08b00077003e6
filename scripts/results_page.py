"""Stage results_page: both papers' comparisons and the key result tables on one Markdown page."""
from pathlib import Path

import pandas as pd

from exobalance.bsb.summary import most_binding
from exobalance.core import results_page, stage


def main(smk):
    texts = {name: Path(smk.input[f"{name}_markdown"]).read_text() for name in ("compare", "bsb", "shaping")}
    tables = {name: pd.read_parquet(smk.input[name]) for name in ("summary", "gait_inside", "binding", "enclosure",
                                                                         "balance_agreement", "convergence", "gait_checks")}
    tables["most_binding"] = most_binding(tables.pop("binding"), ["mode", "direction"])
    stage.write_outputs(smk, texts={"page": results_page.page(texts, tables)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
