# Stages shaping_gaits and shaping_tables: paper 002's biped under energy shaping (Tables 3-4,
# Figures 13-15).


rule shaping_gaits:
    input:
        es_biped_body=table("es_biped_body"),
        es_human_impedance=table("es_human_impedance"),
    output:
        gaits=report("results/shaping/gaits.parquet", caption="../report/shaping_gaits.rst",
                     category="Energy shaping"),
        orbits=report("results/shaping/orbits.parquet", caption="../report/shaping_gaits.rst",
                      category="Energy shaping"),
        manifest="results/shaping/MANIFEST.shaping_gaits.sha256",
    params:
        code=code_hash("shaping_gaits"),
        **config["shaping"],
    threads: 2
    log:
        stage_log("shaping_gaits"),
    benchmark:
        "logs/shaping_gaits.benchmark.tsv"
    script:
        "../../scripts/shaping_gaits.py"


rule shaping_tables:
    input:
        gaits=rules.shaping_gaits.output.gaits,
        orbits=rules.shaping_gaits.output.orbits,
        es_biped_body=table("es_biped_body"),
        ref_es_table3=table("ref_es_table3"),
        ref_es_table4=table("ref_es_table4"),
    output:
        table3=report("results/shaping/table3.parquet", caption="../report/shaping_tables.rst",
                      category="Energy shaping"),
        table4=report("results/shaping/table4.parquet", caption="../report/shaping_tables.rst",
                      category="Energy shaping"),
        metabolic_cost=report("results/shaping/metabolic_cost.parquet", caption="../report/shaping_tables.rst",
                              category="Energy shaping"),
        markdown=report("results/shaping/paper_vs_ours.md", caption="../report/shaping_tables.rst",
                        category="Paper comparison"),
        fig13_pdf=report("results/figures/fig13_nominal_gait.pdf", caption="../report/fig13.rst", category="Figures"),
        fig13_png=report("results/figures/fig13_nominal_gait.png", caption="../report/fig13.rst", category="Figures"),
        fig14_pdf=report("results/figures/fig14_phase_portraits.pdf", caption="../report/fig14.rst",
                         category="Figures"),
        fig14_png=report("results/figures/fig14_phase_portraits.png", caption="../report/fig14.rst",
                         category="Figures"),
        fig15_pdf=report("results/figures/fig15_metabolic_cost.pdf", caption="../report/fig15.rst",
                         category="Figures"),
        fig15_png=report("results/figures/fig15_metabolic_cost.png", caption="../report/fig15.rst",
                         category="Figures"),
        manifest="results/shaping/MANIFEST.shaping_tables.sha256",
    params:
        code=code_hash("shaping_tables"),
        gravity_mps2=config["shaping"]["gravity_mps2"],
    log:
        stage_log("shaping_tables"),
    script:
        "../../scripts/shaping_tables.py"


rule pe_shaping:
    input:
        orbits=rules.shaping_gaits.output.orbits,
        es_pe_shaping_model=table("es_pe_shaping_model"),
    output:
        torques=report("results/shaping/pe_shaping_torques.parquet", caption="../report/pe_shaping.rst",
                       category="Energy shaping"),
        fig18_pdf=report("results/figures/fig18_pe_shaping_torques.pdf", caption="../report/pe_shaping.rst",
                         category="Figures"),
        fig18_png=report("results/figures/fig18_pe_shaping_torques.png", caption="../report/pe_shaping.rst",
                         category="Figures"),
        manifest="results/shaping/MANIFEST.pe_shaping.sha256",
    params:
        code=code_hash("pe_shaping"),
        gravity_mps2=config["shaping"]["gravity_mps2"],
        **config["pe_shaping"],
    log:
        stage_log("pe_shaping"),
    script:
        "../../scripts/pe_shaping.py"
