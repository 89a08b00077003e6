# Stage results_page: both papers' comparisons and the key result tables on one page (results/page/results.md).


rule results_page:
    input:
        compare_markdown=rules.compare.output.markdown,
        bsb_markdown=rules.bsb_summary.output.paper_markdown,
        shaping_markdown=rules.shaping_tables.output.markdown,
        summary=rules.bsb_summary.output.summary,
        gait_inside=rules.bsb_summary.output.gait,
        binding=rules.bsb_summary.output.binding,
        enclosure=rules.bsb_summary.output.enclosure,
        balance_agreement=rules.balance_measures.output.agreement,
        convergence=rules.bsb_convergence.output.table,
        gait_checks=rules.gait.output.checks,
    output:
        page=report("results/page/results.md", caption="../report/results_page.rst", category="Results"),
        manifest="results/page/MANIFEST.sha256",
    params:
        code=code_hash("results_page"),
    log:
        stage_log("results_page"),
    script:
        "../../scripts/results_page.py"
