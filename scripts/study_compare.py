"""Stage study_compare: a study's variants side by side (envelopes, balanced ranges, the paper run,
the nesting of looser and tighter variants) and its figure."""
import pandas as pd
from exobalance.bsb import study
from exobalance.bsb import summary as bsb_summary
from exobalance.core import figures, stage


def main(smk):
    spec = smk.params.spec
    labels = {name: variant["label"] for name, variant in spec["variants"].items()}
    frames = {}
    for (variant, _), path in zip(smk.params.entries, smk.input.tables):
        frames.setdefault(variant, []).append(pd.read_parquet(path))
    envelope = study.envelopes({v: pd.concat(f, ignore_index=True) for v, f in frames.items()}, labels)
    paper = smk.params.paper_variants
    against = study.against(envelope, paper[0]) if paper else envelope.iloc[:0]
    tighter = {name: v["tighter"] for name, v in spec["variants"].items() if v.get("tighter")}
    nesting = study.looser_below_tighter(envelope, tighter)
    binding = pd.concat([bsb_summary.binding_limits(pd.concat(f, ignore_index=True)).assign(variant=v)
                         for v, f in frames.items()], ignore_index=True)
    com = pd.read_parquet(smk.input.com)
    gait = pd.concat([bsb_summary.gait_against_rows(com, {t["mode"].iloc[0]: t for t in f}).assign(variant=v)
                      for v, f in frames.items()], ignore_index=True)
    stage.write_outputs(smk, tables={"envelopes": envelope, "ranges": study.ranges(envelope),
                                     "against_paper": against, "nesting": nesting, "binding": binding,
                                     "gait": gait},
                        figures={"figure": figures.study_boundaries(envelope, spec["title"])})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
