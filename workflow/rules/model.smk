# Stage model: the equivalent DH model (paper 000 Table 2-3, eq. 7), its Pinocchio URDF.


rule model:
    input:
        links=table("links"),
        joint_ranges=table("joint_ranges"),
        dh_joint_map=table("dh_joint_map"),
        foot_and_gait=table("foot_and_gait"),
    output:
        equivalent=report("results/model/equivalent_model.parquet", caption="../report/model.rst",
                          category="Model"),
        bounds=report("results/model/joint_bounds.parquet", caption="../report/model.rst", category="Model"),
        summary=report("results/model/summary.parquet", caption="../report/model.rst", category="Model"),
        urdf=report("results/model/mina_v2_equivalent.urdf", caption="../report/model.rst", category="Model"),
        manifest="results/model/MANIFEST.sha256",
    params:
        code=code_hash("model"),
        fixed_joint_1_deg=config["model"]["fixed_joint_1_deg"],
        gravity_mps2=config["physics"]["gravity_mps2"],
    log:
        stage_log("model"),
    benchmark:
        "logs/model.benchmark.tsv"
    script:
        "../../scripts/model.py"
