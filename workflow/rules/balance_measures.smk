# Stage balance_measures: the BSB beside the balance measures people already use (the LIP's XCoM
# bounds, the LIP with a flywheel, the gait's margin of stability) and the BSB's area sensitivities.


rule balance_measures:
    input:
        links=table("links"),
        joint_ranges=table("joint_ranges"),
        dh_joint_map=table("dh_joint_map"),
        foot_and_gait=table("foot_and_gait"),
        single="results/bsb/single.parquet",
        double="results/bsb/double.parquet",
        single_grid="results/workspace/single_grid.parquet",
        double_grid="results/workspace/double_grid.parquet",
        joint_limits=rules.actuator.output.limits,
        com=rules.gait.output.com,
    output:
        comparison=report("results/balance/lip_comparison.parquet", caption="../report/balance.rst",
                          category="Balance measures"),
        agreement=report("results/balance/lip_agreement.parquet", caption="../report/balance.rst",
                         category="Balance measures"),
        margins=report("results/balance/gait_margins.parquet", caption="../report/balance.rst",
                       category="Balance measures"),
        areas=report("results/balance/area_sensitivities.parquet", caption="../report/balance.rst",
                     category="Balance measures"),
        measures_pdf=report("results/figures/balance_measures.pdf", caption="../report/balance.rst", category="Figures"),
        measures_png=report("results/figures/balance_measures.png", caption="../report/balance.rst", category="Figures"),
        margins_figure_pdf=report("results/figures/gait_margins.pdf", caption="../report/balance.rst",
                                  category="Figures"),
        margins_figure_png=report("results/figures/gait_margins.png", caption="../report/balance.rst",
                                  category="Figures"),
        areas_figure_pdf=report("results/figures/bsb_area_sensitivity.pdf", caption="../report/balance.rst",
                                category="Figures"),
        areas_figure_png=report("results/figures/bsb_area_sensitivity.png", caption="../report/balance.rst",
                                category="Figures"),
        manifest="results/balance/MANIFEST.sha256",
    params:
        code=code_hash("balance_measures"),
        fixed_joint_1_deg=config["model"]["fixed_joint_1_deg"],
        gravity_mps2=config["physics"]["gravity_mps2"],
        max_heel_up_deg=config["workspace"]["max_heel_up_deg"],
        bsb_rows_m=config["workspace"]["bsb_rows_m"],
        grid_spacing_m=config["workspace"]["grid_spacing_m"],
    log:
        stage_log("balance_measures"),
    benchmark:
        "logs/balance_measures.benchmark.tsv"
    script:
        "../../scripts/balance_measures.py"
