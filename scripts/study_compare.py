"""Stage study_compare: a study's variants side by side (envelopes, balanced ranges, the paper run,
the nesting of looser and tighter variants, binding limits, the gait inside), its figure and summary."""
import pandas as pd
from exobalance.bsb import Start, study
from exobalance.core import figures, stage


def main(smk):
    spec, frames = smk.params.spec, {}
    for (variant, _), path in zip(smk.params.entries, smk.input.tables):
        frames.setdefault(variant, []).append(pd.read_parquet(path))
    paper = smk.params.paper_variants
    tables = study.compare(frames, spec, paper[0] if paper else None, pd.read_parquet(smk.input.com),
                           smk.params.paper_rows_m)
    stage.write_outputs(smk, tables=tables, texts={"summary": study.summary_markdown(spec["title"], tables)},
                        figures={"figure": figures.study_boundaries(tables["envelopes"], spec["title"],
                                                                           Start.TIGHTER_AS_STORED)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
