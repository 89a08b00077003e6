# Stage compare: every paper number the pipeline reproduces beside ours (key_results.md: the README's table).


rule compare:
    input:
        equivalent=rules.model.output.equivalent,
        bounds=rules.model.output.bounds,
        summary=rules.model.output.summary,
        fit=rules.actuator.output.fit,
        limits=rules.actuator.output.limits,
        single_xrange="results/workspace/single_xrange.parquet",
        double_xrange="results/workspace/double_xrange.parquet",
        gait_checks=rules.gait.output.checks,
        actuator_designs=rules.actuator_designs.output.designs,
        exoskeleton_mass=rules.actuator_designs.output.mass,
        ref_table2_equivalent=table("ref_table2_equivalent"),
        ref_table3_combined=table("ref_table3_combined"),
        ref_table3_dh=table("ref_table3_dh"),
        ref_mina_numbers=table("ref_mina_numbers"),
        ref_es_claims=table("ref_es_claims"),
    output:
        table=report("results/compare/paper_vs_ours.parquet", caption="../report/compare.rst",
                     category="Paper comparison"),
        markdown=report("results/compare/paper_vs_ours.md", caption="../report/compare.rst",
                        category="Paper comparison"),
        key_markdown=report("results/compare/key_results.md", caption="../report/compare.rst",
                            category="Paper comparison"),
        manifest="results/compare/MANIFEST.sha256",
    params:
        code=code_hash("compare"),
    log:
        stage_log("compare"),
    script:
        "../../scripts/compare.py"
