"""What every stage script does around its computation: read its tables, log to its log file."""
from __future__ import annotations

import logging
import sys

from exobalance.core.tables import SPECS, load_table


def load_inputs(smk) -> dict:
    """Every named input of the job that is a parameter table, loaded and validated by its spec."""
    return {name: load_table(path, name) for name, path in smk.input.items() if name in SPECS}


def run(main, smk) -> None:
    """Run `main(smk)` with warnings and errors going to the job's log file."""
    if smk.log:
        sys.stderr = open(smk.log[0], "w")
    logging.basicConfig(stream=sys.stderr, level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s")
    logging.captureWarnings(True)
    try:
        main(smk)
    except Exception:
        logging.exception("stage %s failed", smk.rule)
        raise


def write_outputs(smk, tables: dict | None = None, figures: dict | None = None, texts: dict | None = None) -> None:
    """Write the job's outputs, then its manifest of all of them (output `manifest`): each table
    (output name -> DataFrame) as Parquet with the job's provenance, each figure (name -> matplotlib
    figure) to its outputs <name>_pdf and <name>_png, each text (output name -> str)."""
    from exobalance.core import (
        provenance,  # matplotlib and pyarrow only for jobs that write
    )
    prov = provenance.job_provenance(smk, smk.rule)
    for name, table in (tables or {}).items():
        provenance.write_table(table, smk.output[name], prov)
    for name, text in (texts or {}).items():
        provenance.write_text(text, smk.output[name])
    for name, figure in (figures or {}).items():
        provenance.save_figure(figure, [smk.output[f"{name}_pdf"], smk.output[f"{name}_png"]])
    provenance.write_manifest(smk.output.manifest, smk.output)
