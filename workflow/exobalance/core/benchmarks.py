"""What each rule's jobs took, from Snakemake's benchmark files (logs/<rule>[_<wildcards>].benchmark.tsv):
per rule the jobs, the longest wall time, the largest resident memory and the sum of wall times.
The SLURM profile's per-rule limits come from a paper run's table (docs/cluster.md); a study's
cost is its variants' folders together:

    python -m exobalance.core.benchmarks logs
    python -m exobalance.core.benchmarks logs/studies/friction/*
"""
from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

RULES = ("model", "actuator", "workspace", "gait", "bsb_refine_points", "bsb_refine", "bsb_table", "bsb_summary",
         "bsb_convergence_point", "bsb_convergence", "bsb", "actuator_designs", "shaping_gaits", "shaping_tables",
         "pe_shaping", "compare", "results_page")


def rule_of(path: Path) -> str:
    """The rule a benchmark file belongs to: the longest rule name its file name starts with."""
    stem = path.name.removesuffix(".benchmark.tsv")
    matches = [r for r in RULES if stem == r or stem.startswith(f"{r}_")]
    if not matches:
        raise ValueError(f"{path}: not a benchmark file of a known rule")
    return max(matches, key=len)


def table(*folders: Path) -> pd.DataFrame:
    rows = []
    for path in sorted(p for folder in folders for p in Path(folder).glob("*.benchmark.tsv")):
        last = pd.read_csv(path, sep="\t").iloc[-1]
        rows.append({"rule": rule_of(path), "s": float(last["s"]), "max_rss_mb": float(last["max_rss"])})
    if not rows:
        raise SystemExit(f"no benchmark files (*.benchmark.tsv) in {', '.join(map(str, folders))}")
    jobs = pd.DataFrame(rows)
    return (jobs.groupby("rule").agg(jobs=("s", "size"), longest_s=("s", "max"), total_s=("s", "sum"),
                                     max_rss_mb=("max_rss_mb", "max")).reset_index()
            .sort_values("total_s", ascending=False))


def main(argv=None) -> int:
    result = table(*map(Path, argv or sys.argv[1:] or ["logs"]))
    print("| rule | jobs | longest job (s) | all its jobs (s) | largest resident memory (MB) |")
    print("|---|---|---|---|---|")
    for r in result.itertuples():
        print(f"| `{r.rule}` | {r.jobs} | {r.longest_s:,.0f} | {r.total_s:,.0f} | {r.max_rss_mb:,.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
