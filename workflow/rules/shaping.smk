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
