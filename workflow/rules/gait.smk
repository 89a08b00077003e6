# Stage gait: the walking gait's joint and COM trajectories for one step (paper 000, Figures 9-10).


def gait_tables(wildcards):
    names = ["links", "joint_ranges", "dh_joint_map", "foot_and_gait"]
    names.append("measured_gait" if config["gait"]["source"] == "measured" else "gait_waypoints")
    return {name: table(name) for name in names}


rule gait:
    input:
        unpack(gait_tables),
        **{f"{mode}_{kind}": f"results/workspace/{mode}_{kind}.parquet"
           for mode in ("single", "double") for kind in ("cloud", "xrange", "grid")},
    output:
        joints=report("results/gait/joint_trajectories.parquet", caption="../report/gait.rst", category="Gait"),
        com=report("results/gait/com_trajectory.parquet", caption="../report/gait.rst", category="Gait"),
        checks=report("results/gait/checks.parquet", caption="../report/gait.rst", category="Gait"),
        fig09_pdf=report("results/figures/fig09_workspaces.pdf", caption="../report/fig09.rst", category="Figures"),
        fig09_png=report("results/figures/fig09_workspaces.png", caption="../report/fig09.rst", category="Figures"),
        fig10_pdf=report("results/figures/fig10_joint_trajectories.pdf", caption="../report/fig10.rst",
                         category="Figures"),
        fig10_png=report("results/figures/fig10_joint_trajectories.png", caption="../report/fig10.rst",
                         category="Figures"),
        manifest="results/gait/MANIFEST.sha256",
    params:
        code=code_hash("gait"),
        fixed_joint_1_deg=config["model"]["fixed_joint_1_deg"],
        gravity_mps2=config["physics"]["gravity_mps2"],
        max_heel_up_deg=config["workspace"]["max_heel_up_deg"],
        **config["gait"],
    log:
        stage_log("gait"),
    benchmark:
        "logs/gait.benchmark.tsv"
    script:
        "../../scripts/gait.py"
