"""Studies beyond the papers: named sets of variants of the paper run's BSB stages.

A study file (config/studies/<name>.yaml, given after config.yaml with --configfile) holds under
`studies.<name>` the contact modes it solves and its variants, each a partial config merged over
the paper run's (only what it changes). A variant whose BSB settings equal the paper run's is the
paper run: its results are the paper run's files, not solved again. Every other variant is solved
by the same BSB stages into results/studies/<study>/<variant>/bsb/. A variant may name a `tighter`
variant of the same study (every constraint of the tighter NLP implies its own): the tighter
variant's certified solutions are then candidates and starts of the looser one, so that the looser
boundary is nowhere below the tighter one where both balance.
"""
from __future__ import annotations

import copy

import numpy as np
import pandas as pd

from exobalance.bsb.starts import Start
from exobalance.bsb.summary import balanced_ranges, binding_limits, gait_against_rows, most_binding
from exobalance.core.results_page import markdown_table

PAPER_BSB_DIR = "results/bsb"


def merged(base: dict, overrides: dict) -> dict:
    """A deep copy of `base` with `overrides` merged in (mappings key by key; lists and values replaced)."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merged(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def variant_config(config: dict, study: str, variant: str) -> dict:
    """The paper run's config with the variant's overrides (and without the studies)."""
    paper = {k: v for k, v in config.items() if k != "studies"}
    return merged(paper, config["studies"][study]["variants"][variant].get("config", {}))


def study_setup(config: dict, study: str, variant: str) -> dict:
    """variant_config with the study's grid rows (studies.<study>.rows_m, if given) as bsb.rows_m,
    the rows the BSB stages then solve (bsb.setup.grid_points)."""
    out = variant_config(config, study, variant)
    rows = config["studies"][study].get("rows_m")
    if rows:
        out["bsb"]["rows_m"] = [float(y) for y in rows]
    return out


def variants(config: dict) -> list[tuple[str, str]]:
    """(study, variant) of every variant of every study in the config."""
    return [(s, v) for s, spec in config.get("studies", {}).items() for v in spec["variants"]]


def check_study(config: dict, study: str) -> None:
    """ValueError naming the key when a study's modes or a variant's `tighter` are inconsistent."""
    spec = config["studies"][study]
    names = list(spec["variants"])
    for name, variant in spec["variants"].items():
        tighter = variant.get("tighter")
        if tighter is None:
            continue
        if tighter not in names or tighter == name:
            raise ValueError(f"studies.{study}.variants.{name}.tighter: {tighter!r} is not another variant of "
                             f"the study (one of {[n for n in names if n != name]})")
        seen, at = {name}, tighter
        while at is not None:  # the tighter chain must end
            if at in seen:
                raise ValueError(f"studies.{study}.variants.{name}.tighter: the tighter variants form a cycle")
            seen.add(at)
            at = spec["variants"][at].get("tighter")


def results_dir(config: dict, study: str, variant: str, setup_of) -> str:
    """Where the variant's BSB results are: the paper run's when its BSB setup (`setup_of(config)`:
    the config sections the NLPs depend on, its rows included) equals the paper run's, else its own
    directory."""
    if setup_of(study_setup(config, study, variant)) == setup_of(config):
        return PAPER_BSB_DIR
    return f"results/studies/{study}/{variant}/bsb"


def envelopes(tables: dict[str, pd.DataFrame], labels: dict[str, str]) -> pd.DataFrame:
    """One row per variant, point and direction: the outcome and v_extreme of the variant's result
    table (`tables`: variant -> its modes' bsb tables joined), in the order of `labels`."""
    columns = ["mode", "direction", "com_x_m", "com_y_m", "status", "v_extreme_mps", "max_violation",
               "best_start", "refined"]
    frames = [tables[v][columns].assign(variant=v, label=labels[v]) for v in labels]
    out = pd.concat(frames, ignore_index=True)
    return out[["variant", "label", *columns]]


def ranges(envelope: pd.DataFrame) -> pd.DataFrame:
    """Per variant, mode, direction and row: the balanced X range, the number of balanced points, the
    extreme v (the largest |v_extreme|) and `from_tighter`, the balanced points whose value is the
    tighter variant's solution as stored (none of the variant's own solves certified a larger one)."""
    frames, keys = [], ["mode", "direction", "com_y_m"]
    for (variant, label), rows in envelope.groupby(["variant", "label"], sort=False):
        r = balanced_ranges(rows)
        balanced = rows[rows["status"] == "balanced"]
        extreme = (balanced.assign(speed=balanced["v_extreme_mps"].abs(),
                                   stored=balanced["best_start"] == Start.TIGHTER_AS_STORED)
                   .groupby(keys).agg(max_abs_v_mps=("speed", "max"), from_tighter=("stored", "sum")).reset_index())
        frames.append(r.merge(extreme, on=keys, how="left").assign(variant=variant, label=label))
    out = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
    return out[["variant", "label", *keys, "x_min_m", "x_max_m", "balanced", "max_abs_v_mps",
                "from_tighter"]] if len(out) else out


def against(envelope: pd.DataFrame, reference: str | None) -> pd.DataFrame:
    """Each variant's v_extreme beside the reference variant's (the paper run's; None: the study has
    none) at the same point and direction: the gain d * (variant - reference) (positive: a larger
    boundary; NaN where either is not balanced) and whether each balances."""
    keys = ["mode", "direction", "com_x_m", "com_y_m"]
    ref = envelope[envelope["variant"] == reference][keys + ["status", "v_extreme_mps"]]  # empty for None
    ref = ref.rename(columns={"status": "reference_status", "v_extreme_mps": "reference_v_mps"})
    out = envelope.merge(ref, on=keys, how="left")
    both = (out["status"] == "balanced") & (out["reference_status"] == "balanced")
    d = np.where(out["direction"] == "forward", 1.0, -1.0)
    out["gain_mps"] = np.where(both, d * (out["v_extreme_mps"] - out["reference_v_mps"]), np.nan)
    return out


def looser_below_tighter(envelope: pd.DataFrame, tighter: dict[str, str], tolerance_mps: float = 1e-6) -> pd.DataFrame:
    """The points where a variant's boundary lies below its tighter variant's (both balanced, the
    looser's d * v smaller by more than `tolerance_mps`), or where only the tighter one balances:
    empty when the studies' nesting holds."""
    keys = ["mode", "direction", "com_x_m", "com_y_m"]
    columns = ["looser", "tighter", *keys, "status", "v_extreme_mps", "status_tighter", "v_extreme_mps_tighter"]
    frames = [pd.DataFrame(columns=columns)]
    for looser, tight in tighter.items():
        a = envelope[envelope["variant"] == looser].set_index(keys)
        b = envelope[envelope["variant"] == tight].set_index(keys)
        joined = a.join(b, lsuffix="", rsuffix="_tighter", how="inner")
        d = np.where(joined.index.get_level_values("direction") == "forward", 1.0, -1.0)
        tight_ok = joined["status_tighter"] == "balanced"
        lost = tight_ok & (joined["status"] != "balanced")
        below = tight_ok & (joined["status"] == "balanced") & (
            d * joined["v_extreme_mps"] < d * joined["v_extreme_mps_tighter"] - tolerance_mps)
        bad = joined[lost | below].reset_index()
        frames.append(bad.assign(looser=looser, tighter=tight)[columns])
    return pd.concat(frames, ignore_index=True)


def gait_inside(com: pd.DataFrame, tables: list[pd.DataFrame], paper_rows_m) -> pd.DataFrame:
    """The gait's COM states against a variant's BSBs (its modes' result tables): at their own
    height, and, where the variant has several rows, also against its paper row alone (the paper's
    stand-in, on the variant's own grid points), so that the two differ by the height alone.
    Column `against`: 'own height' or the row tested against."""
    by_mode = {t["mode"].iloc[0]: t for t in tables}
    rows = sorted(set().union(*(t["com_y_m"] for t in tables)))
    if len(rows) == 1:
        return gait_against_rows(com, by_mode).assign(against=f"Y = {rows[0]:.2f} m")
    frames = [gait_against_rows(com, by_mode).assign(against="own height")]
    for y in (y for y in rows if np.isclose(y, paper_rows_m).any()):
        paper_row = {m: t[np.isclose(t["com_y_m"], y)] for m, t in by_mode.items()}
        paper_row = {m: t for m, t in paper_row.items() if len(t)}  # a mode's rows may end below it
        frames.append(gait_against_rows(com, paper_row).assign(against=f"Y = {y:.2f} m"))
    return pd.concat(frames, ignore_index=True)


def compare(frames: dict[str, list[pd.DataFrame]], spec: dict, paper_variant: str | None,
            com: pd.DataFrame, paper_rows_m) -> dict[str, pd.DataFrame]:
    """Stage study_compare's tables from each variant's result tables (`frames`: variant -> its
    modes' tables), the study's spec, the gait's COM trajectory and the paper run's BSB rows:
    envelopes, ranges, against_paper, nesting, binding (limits) and gait (inside, gait_inside),
    each with the variants' labels."""
    labels = {name: variant["label"] for name, variant in spec["variants"].items()}
    joined = {v: pd.concat(f, ignore_index=True) for v, f in frames.items()}
    envelope = envelopes(joined, labels)
    tighter = {name: v["tighter"] for name, v in spec["variants"].items() if v.get("tighter")}
    binding = pd.concat([binding_limits(t).assign(variant=v, label=labels[v]) for v, t in joined.items()],
                        ignore_index=True)
    gait = pd.concat([gait_inside(com, frames[v], paper_rows_m).assign(variant=v, label=labels[v]) for v in frames],
                     ignore_index=True)
    return {"envelopes": envelope, "ranges": ranges(envelope), "against_paper": against(envelope, paper_variant),
            "nesting": looser_below_tighter(envelope, tighter), "binding": binding, "gait": gait}


def summary_markdown(title: str, tables: dict[str, pd.DataFrame]) -> str:
    """The study's page section (results/studies/<study>/summary.md) from compare's tables: balanced
    ranges per variant, the differences to the paper run's variant, the nesting check, the limit
    that binds most often and the gait inside."""
    ranges_table, against_paper, nesting, binding, gait = (tables[k] for k in ("ranges", "against_paper", "nesting",
                                                                              "binding", "gait"))
    out = [f"### {title}", "", "Balanced X ranges (m) and the largest |v_extreme| (m/s):", ""]
    r = ranges_table.assign(range_m=[f"{a:+.2f} to {b:+.2f}" for a, b in zip(ranges_table["x_min_m"],
                                                                           ranges_table["x_max_m"])])
    r = r.assign(max_abs_v_mps=r["max_abs_v_mps"].round(4), from_tighter=r["from_tighter"].fillna(0).astype(int))
    out += [markdown_table(r[["label", "mode", "direction", "com_y_m", "range_m", "balanced", "max_abs_v_mps",
                              "from_tighter"]]), "",
            "from_tighter: balanced points whose value is the tighter variant's certified solution as stored "
            "(the variant's own solves found none larger that passes the check).", ""]
    both = against_paper[against_paper["gain_mps"].notna()]
    if len(both):
        d = (both.groupby(["label", "mode", "direction"], sort=False)["gain_mps"]
             .agg(points="count", smallest="min", largest="max").round(4).reset_index())
        d[["smallest", "largest"]] += 0.0  # no "-0.0"
        out += ["The boundary's gain over the paper run's where both balance, d x (v_extreme - paper's) (m/s; "
                "negative: smaller):", "", markdown_table(d), ""]
    out += ["Nesting (no variant below its tighter one): " + ("holds at every point." if nesting.empty else
            f"**violated at {len(nesting)} points** (nesting.parquet)."), ""]
    if len(binding):
        out += ["The limit that binds most at the balanced points:", "",
                markdown_table(most_binding(binding, ["label", "mode", "direction"])), ""]
    if len(gait):
        g = gait.assign(inside=gait["inside_fraction"].round(3), tested=gait["tested_fraction"].round(3))
        out += ["The gait's COM states inside the BSB (fraction of the phase):", "",
                markdown_table(g[["label", "phase", "bsb_mode", "against", "rows", "tested", "inside"]]), ""]
    return "\n".join(out)
