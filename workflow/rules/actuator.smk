# Stage actuator: the gear ratio fit, the LLA limits in DH joint space (paper 000 eqs. 1-13), Figure 3.


rule actuator:
    input:
        lla_actuator=table("lla_actuator"),
        lla_joint_map=table("lla_joint_map"),
        gear_ratio_data=table("gear_ratio_data"),
        passive_torque=table("passive_torque"),
        joint_ranges=table("joint_ranges"),
        dh_joint_map=table("dh_joint_map"),
    output:
        fit=report("results/actuator/gear_ratio_fit.parquet", caption="../report/actuator.rst",
                   category="Actuator"),
        limits=report("results/actuator/joint_limits.parquet", caption="../report/actuator.rst",
                      category="Actuator"),
        figure_pdf=report("results/figures/fig03_actuator_limits.pdf", caption="../report/fig03.rst",
                          category="Figures"),
        figure_png=report("results/figures/fig03_actuator_limits.png", caption="../report/fig03.rst",
                          category="Figures"),
        manifest="results/actuator/MANIFEST.sha256",
    params:
        code=code_hash("actuator"),
        degree=config["actuator"]["gear_ratio_degree"],
        figure_angles_rad=config["actuator"]["figure_angles_rad"],
        limit_samples=config["actuator"]["limit_samples"],
    log:
        stage_log("actuator"),
    benchmark:
        "logs/actuator.benchmark.tsv"
    script:
        "../../scripts/actuator.py"
