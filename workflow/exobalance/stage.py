"""What every stage script does around its computation: read its tables, log to its log file."""
from __future__ import annotations

import logging
import sys

from .tables import SPECS, load_table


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
