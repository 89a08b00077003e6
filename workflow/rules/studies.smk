# Studies beyond the papers (config/studies/<name>.yaml, docs/studies.md): each variant of a study
# runs the BSB stages of the paper run (the same rules, with the variant's config) into
# results/studies/{study}/{variant}/bsb/, unless its BSB settings are the paper run's (then its
# results are the paper run's); study_compare draws a study's variants side by side.
from snakemake.exceptions import WorkflowError

from exobalance.bsb import study as bsb_study

STUDIES = config["studies"]

wildcard_constraints:
    study=r"[A-Za-z0-9_.-]+",
    variant=r"[A-Za-z0-9_.-]+",


def variant_identity(cfg):
    """What a variant's BSB results depend on: its NLP settings and its parameter tables."""
    return setup_params(cfg), bsb_tables(cfg)


def variant_dir(study, variant):
    return bsb_study.results_dir(config, study, variant, variant_identity)


for study_name, variant_name in bsb_study.variants(config):  # before any job: every variant a valid config
    key = f"studies.{study_name}.variants.{variant_name}"
    try:
        bsb_study.check_study(config, study_name)
        variant_cfg = bsb_study.variant_config(config, study_name, variant_name)
        validate(variant_cfg, "../schemas/config.schema.yaml")
        config_checks.check(bsb_study.study_setup(config, study_name, variant_name))
        tables = load_all(bsb_tables(variant_cfg))
        joint_actuator(tables, variant_cfg["bsb"]["actuator"], variant_cfg["actuator"]["gear_ratio_degree"])
    except TableError as err:
        raise WorkflowError(f"{key}.config: invalid parameter table: {err}") from None
    except Exception as err:
        raise WorkflowError(f"{key}.config: {err}") from None
    tighter = STUDIES[study_name]["variants"][variant_name].get("tighter")
    if tighter and variant_dir(study_name, variant_name) == bsb_study.PAPER_BSB_DIR:
        raise WorkflowError(f"{key}.tighter: this variant is the paper run (its config changes no BSB setting), "
                            "which a study does not solve again: name a tighter variant only on another variant")


def variant_setup(*without):
    """params.setup of a study's job: the variant's setup_params."""
    return lambda wc: setup_params(bsb_study.study_setup(config, wc.study, wc.variant), *without)


def variant_tables(wc):
    cfg = bsb_study.variant_config(config, wc.study, wc.variant)
    return bsb_tables(cfg)


def tighter_inputs(wc):
    """The tighter variant's refined results and trajectories (none if the variant names none)."""
    tighter = STUDIES[wc.study]["variants"][wc.variant].get("tighter")
    if tighter is None:
        return {}
    at = f"{variant_dir(wc.study, tighter)}/{wc.mode}_{wc.direction}_refined"
    return {"tighter_results": f"{at}.parquet", "tighter_trajectories": f"{at}_trajectories.parquet"}


STUDY_BSB = "results/studies/{study}/{variant}/bsb"
STUDY_LOGS = "logs/studies/{study}/{variant}"
STUDY_PARTS = lambda wc: range(bsb_study.variant_config(config, wc.study, wc.variant)["bsb"]["refine"]["parts"])


use rule bsb as study_bsb with:
    input:
        unpack(variant_tables),
        grid="results/workspace/{mode}_grid.parquet",
    output:
        results=f"{STUDY_BSB}/{{mode}}_{{direction}}.parquet",
        trajectories=f"{STUDY_BSB}/{{mode}}_{{direction}}_trajectories.parquet",
        starts=f"{STUDY_BSB}/{{mode}}_{{direction}}_starts.parquet",
        manifest=f"{STUDY_BSB}/MANIFEST.{{mode}}_{{direction}}.sha256",
    params:
        code=code_hash("bsb"),
        setup=variant_setup("refine", "convergence"),
    log:
        f"{STUDY_LOGS}/bsb_{{mode}}_{{direction}}.log",
    benchmark:
        f"{STUDY_LOGS}/bsb_{{mode}}_{{direction}}.benchmark.tsv"


use rule bsb_refine_points as study_bsb_refine_points with:
    input:
        unpack(variant_tables),
        grid="results/workspace/{mode}_grid.parquet",
        results=rules.study_bsb.output.results,
        trajectories=rules.study_bsb.output.trajectories,
    output:
        results=f"{STUDY_BSB}/{{mode}}_{{direction}}_refine_points_{{part}}.parquet",
        starts=f"{STUDY_BSB}/{{mode}}_{{direction}}_refine_points_{{part}}_starts.parquet",
        manifest=f"{STUDY_BSB}/MANIFEST.{{mode}}_{{direction}}_refine_points_{{part}}.sha256",
    params:
        code=code_hash("bsb_refine_points"),
        setup=variant_setup("convergence"),
    log:
        f"{STUDY_LOGS}/bsb_refine_points_{{mode}}_{{direction}}_{{part}}.log",
    benchmark:
        f"{STUDY_LOGS}/bsb_refine_points_{{mode}}_{{direction}}_{{part}}.benchmark.tsv"


use rule bsb_refine as study_bsb_refine with:
    input:
        unpack(variant_tables),
        unpack(tighter_inputs),
        grid="results/workspace/{mode}_grid.parquet",
        results=rules.study_bsb.output.results,
        first_step=lambda wc: expand(f"{STUDY_BSB}/{{mode}}_{{direction}}_refine_points_{{part}}.parquet",
                                     **wc, part=STUDY_PARTS(wc)),
        first_step_starts=lambda wc: expand(f"{STUDY_BSB}/{{mode}}_{{direction}}_refine_points_{{part}}_starts.parquet",
                                            **wc, part=STUDY_PARTS(wc)),
    output:
        results=f"{STUDY_BSB}/{{mode}}_{{direction}}_refined.parquet",
        trajectories=f"{STUDY_BSB}/{{mode}}_{{direction}}_refined_trajectories.parquet",
        starts=f"{STUDY_BSB}/{{mode}}_{{direction}}_refined_starts.parquet",
        manifest=f"{STUDY_BSB}/MANIFEST.{{mode}}_{{direction}}_refined.sha256",
    params:
        code=code_hash("bsb_refine"),
        setup=variant_setup("convergence"),
    log:
        f"{STUDY_LOGS}/bsb_refine_{{mode}}_{{direction}}.log",
    benchmark:
        f"{STUDY_LOGS}/bsb_refine_{{mode}}_{{direction}}.benchmark.tsv"


use rule bsb_table as study_bsb_table with:
    input:
        results=lambda wc: expand(f"{STUDY_BSB}/{{mode}}_{{direction}}_refined.parquet", **wc, direction=DIRECTIONS),
        trajectories=lambda wc: expand(f"{STUDY_BSB}/{{mode}}_{{direction}}_refined_trajectories.parquet", **wc,
                                       direction=DIRECTIONS),
    output:
        results=f"{STUDY_BSB}/{{mode}}.parquet",
        trajectories=f"{STUDY_BSB}/{{mode}}_trajectories.parquet",
        manifest=f"{STUDY_BSB}/MANIFEST.{{mode}}.sha256",
    log:
        f"{STUDY_LOGS}/bsb_table_{{mode}}.log",


def study_tables(wc):
    """Every variant's result table of every mode of the study, in the order of study_entries."""
    return [f"{variant_dir(wc.study, v)}/{m}.parquet" for v, m in study_entries(wc.study)]


def study_entries(study):
    spec = STUDIES[study]
    return [(v, m) for v in spec["variants"] for m in spec["modes"]]


rule study_compare:
    input:
        tables=study_tables,
        com=rules.gait.output.com,
    output:
        envelopes="results/studies/{study}/envelopes.parquet",
        ranges="results/studies/{study}/ranges.parquet",
        against_paper="results/studies/{study}/against_paper.parquet",
        nesting="results/studies/{study}/nesting.parquet",
        binding="results/studies/{study}/binding_limits.parquet",
        gait="results/studies/{study}/gait_inside.parquet",
        summary="results/studies/{study}/summary.md",
        figure_pdf="results/studies/{study}/bsb.pdf",
        figure_png="results/studies/{study}/bsb.png",
        manifest="results/studies/{study}/MANIFEST.study.sha256",
    params:
        code=code_hash("study_compare"),
        spec=lambda wc: STUDIES[wc.study],
        entries=lambda wc: study_entries(wc.study),
        paper_variants=lambda wc: [v for v in STUDIES[wc.study]["variants"]
                                   if variant_dir(wc.study, v) == bsb_study.PAPER_BSB_DIR],
        paper_rows_m=config["workspace"]["bsb_rows_m"],
    log:
        "logs/studies/{study}/study_compare.log",
    script:
        "../../scripts/study_compare.py"
