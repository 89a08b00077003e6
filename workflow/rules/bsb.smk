# Stage bsb: balance stability boundaries (paper 000, Figures 11-12). One job per contact mode and
# direction solves that row by continuation sweeps on the coarse sweep mesh (rule bsb); the points it
# balanced are re-solved on the mode's converged mesh in bsb.refine.parts independent jobs
# (bsb_refine_points: the sweep's and the static start), and one job per mode and direction continues
# from them along the row (bsb_refine: outwards, then from the neighbours); bsb_table joins both directions'
# refined results per mode, bsb_summary compares and draws; bsb_convergence_point solves the
# discretization study behind the converged meshes at one of its points, bsb_convergence joins them.

BSB_TABLES = ["links", "joint_ranges", "dh_joint_map", "foot_and_gait", "lla_actuator", "lla_joint_map",
              "gear_ratio_data", "passive_torque"]


def bsb_tables(cfg):
    """The parameter tables (name -> path) the BSB NLPs of config `cfg` read: a fixed-ratio actuator's
    generation table only when the actuator model is one."""
    names = BSB_TABLES + (["es_actuator_generations"] if cfg["bsb"]["actuator"]["model"] == "fixed_ratio" else [])
    return {name: cfg["tables"][name] for name in names}


DIRECTIONS = ["forward", "backward"]


REFINE_PARTS = range(config["bsb"]["refine"]["parts"])


def single_contact_first(wildcards):
    """Tie-break of the job priorities below: single contact's jobs (the finer converged mesh, the
    longer jobs) before double contact's."""
    return 1 if wildcards["mode"] == "single" else 0


SWEEP_PRIORITY = 5
"""bsb: the sweeps before every refinement part: each is short and opens its row's chain."""


def refine_part_priority(wildcards):
    """bsb_refine_points: the parts of a mode and direction that holds a study point
    (bsb.convergence.points) first, as their chain goes on through bsb_refine to the study point's
    job, the longest tails; a chain left to the end runs on one core alone."""
    holds = any(p["mode"] == wildcards["mode"] and p["direction"] == wildcards["direction"]
                for p in config["bsb"]["convergence"]["points"])
    return 2 * holds + single_contact_first(wildcards)


def row_ends_first(wildcards):
    """Job priority of bsb_refine and bsb_convergence_point (its point's entry): above every
    other BSB job, as they end their row's chain (bsb_refine goes along the row point by point, on
    one core, and the tables wait for it), so that none is left to run alone at the end."""
    return single_contact_first(wildcards) + SWEEP_PRIORITY + 1


def setup_params(cfg, *without):
    """The sections of config `cfg` an NLP depends on, less the bsb keys `without`: params, so that
    changing any of them reruns it (the sweeps do not depend on the refinement's or the study's settings)."""
    bsb = {k: v for k, v in cfg["bsb"].items() if k not in without}
    return {"model": cfg["model"], "physics": cfg["physics"],
            "actuator": {"gear_ratio_degree": cfg["actuator"]["gear_ratio_degree"]},
            "workspace": {"max_heel_up_deg": cfg["workspace"]["max_heel_up_deg"]}, "bsb": bsb}



rule bsb:
    input:
        **bsb_tables(config),
        grid="results/workspace/{mode}_grid.parquet",
    output:
        results=report("results/bsb/{mode}_{direction}.parquet", caption="../report/bsb.rst", category="BSB",
                       subcategory="{mode} {direction}"),
        trajectories=report("results/bsb/{mode}_{direction}_trajectories.parquet", caption="../report/bsb.rst",
                            category="BSB", subcategory="{mode} {direction}"),
        starts=report("results/bsb/{mode}_{direction}_starts.parquet", caption="../report/bsb.rst", category="BSB",
                      subcategory="{mode} {direction}"),
        manifest="results/bsb/MANIFEST.{mode}_{direction}.sha256",
    wildcard_constraints:
        mode="single|double",
        direction="forward|backward",
    params:
        code=code_hash("bsb"),
        setup=setup_params(config, "refine", "convergence"),
    priority: SWEEP_PRIORITY
    log:
        "logs/bsb_{mode}_{direction}.log",
    benchmark:
        "logs/bsb_{mode}_{direction}.benchmark.tsv"
    script:
        "../../scripts/bsb.py"


rule bsb_refine_points:
    input:
        **bsb_tables(config),
        grid="results/workspace/{mode}_grid.parquet",
        results=rules.bsb.output.results,
        trajectories=rules.bsb.output.trajectories,
    output:
        results=report("results/bsb/{mode}_{direction}_refine_points_{part}.parquet", caption="../report/bsb.rst",
                       category="BSB", subcategory="{mode} {direction}"),
        starts=report("results/bsb/{mode}_{direction}_refine_points_{part}_starts.parquet",
                      caption="../report/bsb.rst", category="BSB", subcategory="{mode} {direction}"),
        manifest="results/bsb/MANIFEST.{mode}_{direction}_refine_points_{part}.sha256",
    wildcard_constraints:
        mode="single|double",
        direction="forward|backward",
        part=r"\d+",
    params:
        code=code_hash("bsb_refine_points"),
        setup=setup_params(config, "convergence"),
    priority: refine_part_priority
    log:
        "logs/bsb_refine_points_{mode}_{direction}_{part}.log",
    benchmark:
        "logs/bsb_refine_points_{mode}_{direction}_{part}.benchmark.tsv"
    script:
        "../../scripts/bsb_refine_points.py"


rule bsb_refine:
    input:
        **bsb_tables(config),
        grid="results/workspace/{mode}_grid.parquet",
        results=rules.bsb.output.results,
        first_step=expand("results/bsb/{{mode}}_{{direction}}_refine_points_{part}.parquet", part=REFINE_PARTS),
        first_step_starts=expand("results/bsb/{{mode}}_{{direction}}_refine_points_{part}_starts.parquet",
                                 part=REFINE_PARTS),
    output:
        results=report("results/bsb/{mode}_{direction}_refined.parquet", caption="../report/bsb.rst",
                       category="BSB", subcategory="{mode} {direction}"),
        trajectories=report("results/bsb/{mode}_{direction}_refined_trajectories.parquet",
                            caption="../report/bsb.rst", category="BSB", subcategory="{mode} {direction}"),
        starts=report("results/bsb/{mode}_{direction}_refined_starts.parquet", caption="../report/bsb.rst",
                      category="BSB", subcategory="{mode} {direction}"),
        manifest="results/bsb/MANIFEST.{mode}_{direction}_refined.sha256",
    wildcard_constraints:
        mode="single|double",
        direction="forward|backward",
    params:
        code=code_hash("bsb_refine"),
        setup=setup_params(config, "convergence"),
    priority: row_ends_first
    log:
        "logs/bsb_refine_{mode}_{direction}.log",
    benchmark:
        "logs/bsb_refine_{mode}_{direction}.benchmark.tsv"
    script:
        "../../scripts/bsb_refine.py"


rule bsb_table:
    input:
        results=expand("results/bsb/{{mode}}_{direction}_refined.parquet", direction=DIRECTIONS),
        trajectories=expand("results/bsb/{{mode}}_{direction}_refined_trajectories.parquet", direction=DIRECTIONS),
    output:
        results=report("results/bsb/{mode}.parquet", caption="../report/bsb.rst", category="BSB",
                       subcategory="{mode}"),
        trajectories=report("results/bsb/{mode}_trajectories.parquet", caption="../report/bsb.rst", category="BSB",
                            subcategory="{mode}"),
        manifest="results/bsb/MANIFEST.{mode}.sha256",
    wildcard_constraints:
        mode="single|double",
    params:
        code=code_hash("bsb_table"),
    log:
        "logs/bsb_table_{mode}.log",
    script:
        "../../scripts/bsb_table.py"


rule bsb_summary:
    input:
        foot_and_gait=table("foot_and_gait"),
        ref_mina_numbers=table("ref_mina_numbers"),
        single="results/bsb/single.parquet",
        double="results/bsb/double.parquet",
        sweep_starts=expand(rules.bsb.output.starts, mode=["single", "double"], direction=DIRECTIONS),
        refined_starts=expand(rules.bsb_refine.output.starts, mode=["single", "double"], direction=DIRECTIONS),
        single_xrange="results/workspace/single_xrange.parquet",
        double_xrange="results/workspace/double_xrange.parquet",
        com=rules.gait.output.com,
    output:
        summary=report("results/bsb/summary.parquet", caption="../report/bsb.rst", category="BSB"),
        gait=report("results/bsb/gait_inside.parquet", caption="../report/bsb.rst", category="BSB"),
        paper=report("results/bsb/paper_vs_ours.parquet", caption="../report/bsb.rst", category="BSB"),
        paper_markdown=report("results/bsb/paper_vs_ours.md", caption="../report/bsb.rst", category="BSB"),
        starts=report("results/bsb/starts.parquet", caption="../report/bsb.rst", category="BSB"),
        start_summary=report("results/bsb/start_summary.parquet", caption="../report/bsb.rst", category="BSB"),
        binding=report("results/bsb/binding_limits.parquet", caption="../report/binding_limits.rst", category="BSB"),
        enclosure=report("results/bsb/enclosure.parquet", caption="../report/bsb.rst", category="BSB"),
        binding_pdf=report("results/figures/bsb_binding_limits.pdf", caption="../report/binding_limits.rst",
                           category="Figures"),
        binding_png=report("results/figures/bsb_binding_limits.png", caption="../report/binding_limits.rst",
                           category="Figures"),
        fig11_pdf=report("results/figures/fig11_bsb.pdf", caption="../report/fig11.rst", category="Figures"),
        fig11_png=report("results/figures/fig11_bsb.png", caption="../report/fig11.rst", category="Figures"),
        fig12_pdf=report("results/figures/fig12_gait_bsb.pdf", caption="../report/fig12.rst", category="Figures"),
        fig12_png=report("results/figures/fig12_gait_bsb.png", caption="../report/fig12.rst", category="Figures"),
        manifest="results/bsb/MANIFEST.summary.sha256",
    params:
        code=code_hash("bsb_summary"),
        bsb_rows_m=config["workspace"]["bsb_rows_m"],
        grid_spacing_m=config["workspace"]["grid_spacing_m"],
        max_heel_up_deg=config["workspace"]["max_heel_up_deg"],
    log:
        stage_log("bsb_summary"),
    script:
        "../../scripts/bsb_summary.py"


def convergence_point(wildcards):
    return config["bsb"]["convergence"]["points"][int(wildcards.point)]


def convergence_row(pattern):
    """An input of bsb_convergence_point: `pattern` (an output of bsb or bsb_refine) for its point's
    own row and direction, so that it starts as soon as that row is refined."""
    return lambda wc: pattern.format(**convergence_point(wc))


rule bsb_convergence_point:
    input:
        **bsb_tables(config),
        grid=lambda wc: f"results/workspace/{convergence_point(wc)['mode']}_grid.parquet",
        sweep=convergence_row(rules.bsb.output.trajectories),
        sweep_results=convergence_row(rules.bsb.output.results),
        refined=convergence_row(rules.bsb_refine.output.trajectories),
        refined_results=convergence_row(rules.bsb_refine.output.results),
    output:
        table=report("results/bsb/convergence_{point}.parquet", caption="../report/bsb_convergence.rst",
                     category="BSB"),
        starts=report("results/bsb/convergence_{point}_starts.parquet", caption="../report/bsb_convergence.rst",
                      category="BSB"),
        manifest="results/bsb/MANIFEST.convergence_{point}.sha256",
    wildcard_constraints:
        point=r"\d+",
    params:
        code=code_hash("bsb_convergence_point"),
        setup=setup_params(config),
    priority: lambda wildcards: row_ends_first(convergence_point(wildcards))
    log:
        "logs/bsb_convergence_point_{point}.log",
    benchmark:
        "logs/bsb_convergence_point_{point}.benchmark.tsv"
    script:
        "../../scripts/bsb_convergence_point.py"


rule bsb_convergence:
    input:
        points=expand("results/bsb/convergence_{point}.parquet",
                      point=range(len(config["bsb"]["convergence"]["points"]))),
        starts=expand("results/bsb/convergence_{point}_starts.parquet",
                      point=range(len(config["bsb"]["convergence"]["points"]))),
    output:
        table=report("results/bsb/convergence.parquet", caption="../report/bsb_convergence.rst", category="BSB"),
        starts=report("results/bsb/convergence_starts.parquet", caption="../report/bsb_convergence.rst",
                      category="BSB"),
        figure_pdf=report("results/figures/bsb_convergence.pdf", caption="../report/bsb_convergence.rst",
                          category="Figures"),
        figure_png=report("results/figures/bsb_convergence.png", caption="../report/bsb_convergence.rst",
                          category="Figures"),
        manifest="results/bsb/MANIFEST.convergence.sha256",
    params:
        code=code_hash("bsb_convergence"),
    log:
        stage_log("bsb_convergence"),
    script:
        "../../scripts/bsb_convergence.py"
