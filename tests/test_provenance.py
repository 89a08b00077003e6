"""Which package modules a stage's code hash covers, and that an edit is seen in the same process."""
import os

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
