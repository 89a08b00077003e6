"""The compiler and the build cache: the compiler named by $CC, the cache the user's own."""
import os
import stat

import casadi as ca
import pytest
from exobalance.core import codegen


@pytest.fixture
def private_cache(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("EXOBALANCE_CACHE", str(cache))
    return cache


def test_the_compiler_is_cc_unless_CC_names_another(monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    assert codegen.compiler() == ["cc"]
    monkeypatch.setenv("CC", "clang -m64")
    assert codegen.compiler() == ["clang", "-m64"]


def test_a_missing_compiler_is_named_with_how_to_install_one(private_cache, monkeypatch):
    monkeypatch.setenv("CC", "no-such-cc")
    with pytest.raises(codegen.CompilerError, match="the C compiler 'no-such-cc' .* install one .*apt-get install gcc"):
        codegen.check_compiler()


@pytest.mark.parametrize("broken", ["false", "true"])
def test_a_compiler_that_builds_no_library_is_refused(private_cache, monkeypatch, broken):
    monkeypatch.setenv("CC", broken)  # fails; succeeds without writing the library
    with pytest.raises(codegen.CompilerError, match=f"'{broken} -O2 -fPIC -shared' built no library"):
        codegen.check_compiler()
    assert not any(private_cache.iterdir())  # nothing half-written left to load


def test_a_compiled_function_equals_casadis_evaluation(private_cache):
    x = ca.SX.sym("x", 2)
    f = ca.Function("codegen_probe", [x], [ca.sin(x[0]) * x[1] ** 2])
    compiled = codegen.compile_functions([f], "codegen_probe")["codegen_probe"]
    assert float(compiled([0.3, -1.7])) == float(f([0.3, -1.7]))
    assert [p.name for p in private_cache.iterdir() if p.suffix == ".so"][0].startswith("codegen_probe_")


def test_the_default_cache_is_a_private_folder_in_the_users_cache(tmp_path, monkeypatch):
    monkeypatch.delenv("EXOBALANCE_CACHE", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    path = codegen.cache_dir()
    assert path == tmp_path / "exobalance"
    assert stat.S_IMODE(path.stat().st_mode) == 0o700


def test_a_cache_others_may_write_to_is_refused(private_cache):
    private_cache.mkdir(mode=0o700)
    os.chmod(private_cache, 0o777)
    with pytest.raises(codegen.CacheError, match="writable by other users .*chmod 700"):
        codegen.check_compiler()


def test_a_cache_of_another_user_is_refused(private_cache, monkeypatch):
    private_cache.mkdir(mode=0o700)
    owner = private_cache.stat().st_uid
    monkeypatch.setattr(codegen.os, "getuid", lambda: owner + 1)  # the caller is someone else
    with pytest.raises(codegen.CacheError, match=f"belongs to another user \\(uid {owner}\\)"):
        codegen.check_compiler()
