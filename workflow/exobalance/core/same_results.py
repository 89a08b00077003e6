"""Whether two runs gave the same results: every Parquet table equal, value for value, in every
column but the wall times, and every figure and text file equal byte for byte. For checking that a
change to the code changes no result (run the smoke config on both commits, then compare):

    python -m exobalance.core.same_results RUN_A/results RUN_B/results

Files or columns that only one run has are listed, not counted as differences (a new output).
Exit status 1 if anything both runs have differs.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

WALL_TIME_COLUMNS = {"solve_s", "sweep_solve_s", "build_s", "elapsed_s", "seconds"}
START_RECORD_COLUMN = "return_statuses"  # start:status:iterations:v:violation:seconds;... (older runs)
COMPARED = (".parquet", ".pdf", ".png", ".md", ".urdf")


def _without_seconds(records: str) -> str:
    """A start record without each start's seconds (its last field)."""
    return ";".join(re.sub(r":[^:;]*$", "", record) for record in records.split(";")) if records else records


def _same(u, v) -> bool:
    """Equal values, NaN equal to NaN, arrays (list cells) element by element."""
    if isinstance(u, (list, tuple, np.ndarray)) or isinstance(v, (list, tuple, np.ndarray)):
        try:
            return np.array_equal(np.asarray(u, float), np.asarray(v, float), equal_nan=True)
        except (TypeError, ValueError):
            return np.array_equal(np.asarray(u, object), np.asarray(v, object))
    if pd.isna(u) and pd.isna(v):
        return True
    return bool(u == v)


def _table_differences(a: Path, b: Path) -> tuple[list[str], list[str]]:
    """(differences, notes) between two Parquet tables, wall-time columns left out."""
    left, right = pd.read_parquet(a), pd.read_parquet(b)
    notes = [f"column {c!r} only in {path}" for path, only in ((a, set(left) - set(right)), (b, set(right) - set(left)))
             for c in sorted(only)]
    common = [c for c in left.columns if c in right.columns and c not in WALL_TIME_COLUMNS]
    if len(left) != len(right):
        return [f"{a}: {len(left)} rows against {len(right)}"], notes
    differences = []
    for column in common:
        x, y = left[column], right[column]
        if column == START_RECORD_COLUMN:
            x, y = x.map(_without_seconds), y.map(_without_seconds)
        unequal = sum(not _same(u, v) for u, v in zip(x, y))
        if unequal:
            differences.append(f"{a}: column {column!r} differs in {unequal} of {len(x)} rows")
    return differences, notes


def compare(a: Path, b: Path) -> tuple[list[str], list[str]]:
    """(differences, notes) between the result folders a and b."""
    files = {root: {p.relative_to(root) for p in root.rglob("*") if p.suffix in COMPARED} for root in (a, b)}
    notes = [f"only in {root}: {name}" for root, other in ((a, b), (b, a))
             for name in sorted(files[root] - files[other])]
    differences = []
    for name in sorted(files[a] & files[b]):
        if name.suffix == ".parquet":
            found, table_notes = _table_differences(a / name, b / name)
            differences += found
            notes += table_notes
        elif (a / name).read_bytes() != (b / name).read_bytes():
            differences.append(f"{name}: bytes differ")
    return differences, notes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    args = parser.parse_args(argv)
    differences, notes = compare(args.a, args.b)
    for line in notes:
        print(f"note: {line}")
    for line in differences:
        print(f"DIFFERS: {line}")
    print(f"{len(differences)} difference(s)")
    return 1 if differences else 0


if __name__ == "__main__":
    sys.exit(main())
