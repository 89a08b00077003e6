"""Which package modules a stage's code hash covers, and that an edit is seen in the same process."""
import os

import pytest

from exobalance.core import provenance


def test_an_edited_import_changes_the_modules_and_the_hash(tmp_path):
    package = tmp_path / "exobalance"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "a.py").write_text("from . import b\n")
    (package / "b.py").write_text("x = 1\n")
    (package / "c.py").write_text("y = 2\n")
    script = tmp_path / "stage.py"
    script.write_text("from exobalance import a\n")
    names = lambda: [p.name for p in provenance.package_sources(script, package)]
    assert names() == ["__init__.py", "a.py", "b.py"]
    before = provenance.code_hash(script, package)
    stat = (package / "b.py").stat()
    (package / "b.py").write_text("from .c import y\n")
    os.utime(package / "b.py", ns=(stat.st_atime_ns, stat.st_mtime_ns + 1))  # a coarse clock: 1 ns later
    assert names() == ["__init__.py", "a.py", "b.py", "c.py"]
    assert provenance.code_hash(script, package) != before


def test_benchmark_files_are_assigned_to_their_rules(tmp_path):
    """The rule of a benchmark file is the longest rule name its name starts with (bsb_refine_points
    before bsb_refine before bsb), and the per-rule table sums and maximizes by hand."""
    from exobalance.core import benchmarks
    for name, rule in [("bsb_single_forward", "bsb"), ("bsb_refine_single_forward", "bsb_refine"),
                       ("bsb_refine_points_double_backward_3", "bsb_refine_points"), ("workspace_single", "workspace"),
                       ("bsb_convergence_point_0", "bsb_convergence_point"), ("model", "model")]:
        assert benchmarks.rule_of(tmp_path / f"{name}.benchmark.tsv") == rule
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    for name, seconds, rss in [("bsb_single_forward", 600.0, 400.0), ("bsb_double_forward", 200.0, 450.0)]:
        (tmp_path / f"{name}.benchmark.tsv").write_text(header + f"{seconds}\t0:10:00\t{rss}\t0\t0\t0\t0\t0\t0\t0\n")
    row = benchmarks.table(tmp_path).set_index("rule").loc["bsb"]
    assert (row["jobs"], row["longest_s"], row["total_s"], row["max_rss_mb"]) == (2, 600.0, 800.0, 450.0)
    other = tmp_path / "variant"  # a study's cost: several variants' folders together
    other.mkdir()
    (other / "bsb_single_forward.benchmark.tsv").write_text(header + "100.0\t0:01:40\t500.0\t0\t0\t0\t0\t0\t0\t0\n")
    row = benchmarks.table(tmp_path, other).set_index("rule").loc["bsb"]
    assert (row["jobs"], row["longest_s"], row["total_s"], row["max_rss_mb"]) == (3, 600.0, 900.0, 500.0)
    with pytest.raises(SystemExit, match="no benchmark files"):
        benchmarks.table(tmp_path / "empty")
