# exobalance: balance stability boundaries of Mina v2 (paper 000) and energy-shaping control of
# backdrivable exoskeletons (paper 002). One rule file per stage in workflow/rules/, one thin
# script per rule in scripts/, the computations in the package workflow/exobalance/.
from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


REPO = Path(workflow.basedir)


include: "workflow/rules/common.smk"
include: "workflow/rules/model.smk"
include: "workflow/rules/actuator.smk"
include: "workflow/rules/workspace.smk"
include: "workflow/rules/gait.smk"
include: "workflow/rules/bsb.smk"
include: "workflow/rules/balance_measures.smk"
include: "workflow/rules/studies.smk"
include: "workflow/rules/actuator_designs.smk"
include: "workflow/rules/shaping.smk"
include: "workflow/rules/compare.smk"
include: "workflow/rules/results_page.smk"
include: "workflow/rules/verify.smk"


rule all:
    input:
        rules.model.output,
        rules.actuator.output,
        expand(rules.workspace.output, mode=["single", "double"]),
        rules.gait.output,
        expand(rules.bsb_table.output, mode=["single", "double"]),
        rules.bsb_summary.output,
        rules.bsb_convergence.output,
        rules.balance_measures.output,
        rules.actuator_designs.output,
        rules.shaping_gaits.output,
        rules.shaping_tables.output,
        rules.pe_shaping.output,
        rules.compare.output,
        rules.results_page.output,
