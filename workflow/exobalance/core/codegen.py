"""Compiled C: CasADi functions (C code generated for a few small functions) and the project's own
C sources, built once with the C compiler and cached by the code's sha256, so that a rebuilt NLP
with the same functions (another job, a test) loads the library instead of compiling it again."""
from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

COMPILER = ["gcc", "-O2", "-fPIC", "-shared"]


def cache_dir() -> Path:
    """$EXOBALANCE_CACHE, or exobalance-build in the system's temporary directory."""
    path = Path(os.environ.get("EXOBALANCE_CACHE") or Path(tempfile.gettempdir()) / "exobalance-build")
    path.mkdir(parents=True, exist_ok=True)
    return path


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
    command = [*COMPILER, *flags]
    digest = hashlib.sha256(source.read_bytes() + " ".join(command + list(libraries)).encode()).hexdigest()[:16]
    library = cache_dir() / f"{name}_{digest}.so"
    if not library.exists():
        partial = library.with_suffix(f".{os.getpid()}.partial")
        result = subprocess.run([*command, str(source), "-o", str(partial), *libraries, "-lm"],
                                capture_output=True, text=True)
        if result.returncode != 0:
            raise RuntimeError(f"compiling {name} failed: {result.stderr[-2000:]}")
        os.replace(partial, library)
    return library
