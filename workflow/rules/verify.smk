# `snakemake --cores 1 verify`: re-hash every output listed in results/*/MANIFEST.sha256 and
# fail naming any file that changed. It has no output, so it runs every time it is asked for.


rule verify:
    localrule: True
    params:
        results="results",
    script:
        "../../scripts/verify.py"
