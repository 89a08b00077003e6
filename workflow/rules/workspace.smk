# Stage workspace: contact-specific COM workspaces (paper 000, Figure 9), one job per contact mode.


rule workspace:
    input:
        links=table("links"),
        joint_ranges=table("joint_ranges"),
        dh_joint_map=table("dh_joint_map"),
        foot_and_gait=table("foot_and_gait"),
    output:
        cloud=report("results/workspace/{mode}_cloud.parquet", caption="../report/workspace.rst",
                     category="Workspace", subcategory="{mode}"),
        xrange=report("results/workspace/{mode}_xrange.parquet", caption="../report/workspace.rst",
                      category="Workspace", subcategory="{mode}"),
        boundary=report("results/workspace/{mode}_boundary.parquet", caption="../report/workspace.rst",
                        category="Workspace", subcategory="{mode}"),
        grid=report("results/workspace/{mode}_grid.parquet", caption="../report/workspace.rst",
                    category="Workspace", subcategory="{mode}"),
        manifest="results/workspace/MANIFEST.{mode}.sha256",
    wildcard_constraints:
        mode="single|double",
    params:
        code=code_hash("workspace"),
        fixed_joint_1_deg=config["model"]["fixed_joint_1_deg"],
        gravity_mps2=config["physics"]["gravity_mps2"],
        **config["workspace"],
    log:
        "logs/workspace_{mode}.log",
    benchmark:
        "logs/workspace_{mode}.benchmark.tsv"
    script:
        "../../scripts/workspace.py"
