"""Compiled C: CasADi functions (C code generated for a few small functions) and the project's own
C sources, built once with the C compiler and cached by the code's sha256, so that a rebuilt NLP
with the same functions (another job, a test) loads the library instead of compiling it again.

The compiler is $CC (default `cc`). The cache is the user's own: $EXOBALANCE_CACHE, or exobalance
in the user's cache folder ($XDG_CACHE_HOME, default ~/.cache), created private; a cache folder that
another user owns or may write to is refused, as a library put there would run inside the run."""
from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import stat
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

FLAGS = ("-O2", "-fPIC", "-shared")
INSTALL_HINT = ("install one (Debian/Ubuntu: apt-get install gcc; Fedora: dnf install gcc; macOS: "
                "xcode-select --install) or set CC to the compiler's command")
PROBE = "int exobalance_probe(void) { return 42; }\n"


class CompilerError(RuntimeError):
    """The C compiler is missing or does not build a loadable shared library."""


class CacheError(RuntimeError):
    """The build cache is not the user's own private folder."""


def compiler() -> list[str]:
    """The C compiler's command: $CC (it may carry flags), default cc."""
    return shlex.split(os.environ.get("CC") or "cc")


def cache_dir() -> Path:
    """The user's build cache (module docstring), created with mode 0700 if missing, checked private."""
    chosen = os.environ.get("EXOBALANCE_CACHE")
    path = Path(chosen) if chosen else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "exobalance"
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    check_private(path)
    return path


def check_private(path: Path) -> None:
    """Raise CacheError unless `path` is a folder of this user's that nobody else may write to."""
    info = path.stat()
    if info.st_uid != os.getuid():
        raise CacheError(f"build cache {path} belongs to another user (uid {info.st_uid}): compiled code is loaded "
                         "from it, so it must be your own; set EXOBALANCE_CACHE to a folder of yours")
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise CacheError(f"build cache {path} is writable by other users (mode {stat.filemode(info.st_mode)}): "
                         f"compiled code is loaded from it; make it private (chmod 700 {path}) or set "
                         "EXOBALANCE_CACHE to a private folder")


def compile_functions(functions: list[ca.Function], name: str) -> dict[str, ca.Function]:
    """The functions as compiled externals, by name."""
    with tempfile.TemporaryDirectory() as work:
        generator = ca.CodeGenerator(f"{name}.c")
        for function in functions:
            generator.add(function)
        library = compile_library(Path(generator.generate(work + os.sep)), name)
    return {f.name(): ca.external(f.name(), str(library)) for f in functions}


def compile_library(source: Path, name: str, flags: tuple[str, ...] = (), libraries: tuple[str, ...] = ()) -> Path:
    """The shared library of a C source (compiled with `flags`, linked to `libraries`), cached by
    the source's and the command's sha256. The library is written atomically (compiled to a
    temporary name, then renamed), so parallel jobs never load a half-written file."""
    command = [*compiler(), *FLAGS, *flags]
    digest = hashlib.sha256(source.read_bytes() + " ".join(command + list(libraries)).encode()).hexdigest()[:16]
    library = cache_dir() / f"{name}_{digest}.so"
    if not library.exists():
        partial = library.with_suffix(f".{os.getpid()}.partial")
        try:
            result = subprocess.run([*command, str(source), "-o", str(partial), *libraries, "-lm"],
                                    capture_output=True, text=True)
        except OSError as err:  # not found, not executable
            raise CompilerError(f"the C compiler {command[0]!r} ($CC, default cc) cannot be run ({err.strerror}): "
                                f"{INSTALL_HINT}") from None
        if result.returncode != 0 or not partial.is_file():
            partial.unlink(missing_ok=True)
            raise CompilerError(f"the C compiler {' '.join(command)!r} built no library of {name} (exit code "
                                f"{result.returncode}): {result.stderr[-2000:]}")
        os.replace(partial, library)
    return library


def check_compiler() -> None:
    """Compile and load a one-line C library (found in the cache after the first time): raises
    CompilerError or CacheError, naming the compiler or the folder, if the run could not compile."""
    with tempfile.TemporaryDirectory() as work:
        source = Path(work) / "exobalance_probe.c"
        source.write_text(PROBE)
        library = compile_library(source, "exobalance_probe")
    try:
        answer = ctypes.CDLL(str(library)).exobalance_probe()
    except OSError as err:
        raise CompilerError(f"the library the C compiler {compiler()[0]!r} built cannot be loaded ({err}): "
                            f"{INSTALL_HINT}") from None
    if answer != 42:
        raise CompilerError(f"the library the C compiler {compiler()[0]!r} built returns {answer}, not 42")
