"""Provenance and integrity: what produced each output, and whether it is still what was produced.

- `code_hash` hashes the package modules that a stage script imports (transitively), so that a
  rule can take it as a param: Snakemake's code trigger only sees the script file itself.
- `write_table` writes Parquet atomically with the provenance in the file's schema metadata.
- `write_manifest` / `verify_manifests` keep a sha256sum-compatible MANIFEST.sha256 per stage.
"""
from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
from importlib import metadata
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from exobalance import __version__

PACKAGE = "exobalance"
METADATA_KEY = b"exobalance"
MANIFEST = "MANIFEST.sha256"  # one per stage; a stage of several jobs writes MANIFEST.<job>.sha256
DEPENDENCIES = ("numpy", "scipy", "pandas", "pyarrow", "casadi", "pin", "matplotlib", "snakemake")


def sha256_file(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def sha256_json(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()


def _imported_modules(path: Path, package_dir: Path) -> frozenset[Path]:
    """Package modules that the file at `path` imports directly."""
    stat = path.stat()
    return _parsed_imports(path, package_dir, stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=None)
def _parsed_imports(path: Path, package_dir: Path, mtime_ns: int, size: int) -> frozenset[Path]:
    """_imported_modules, parsed once per file version: a dry run hashes every stage's code (14 rules)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = _package_of(path, package_dir)
    found = set()
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: only meaningful inside the package
                if package is None:
                    continue
                parent = package[:len(package) - node.level + 1]
                base = ".".join(parent + ([base] if base else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] != PACKAGE:
                continue
            module = package_dir.joinpath(*parts[1:])
            for candidate in (module.with_suffix(".py"), module / "__init__.py"):
                if candidate.is_file():
                    found.add(candidate)
    return frozenset(found)


def _package_of(path: Path, package_dir: Path) -> list[str] | None:
    """The dotted package (as parts) that the module at `path` belongs to; None outside the package."""
    try:
        relative = path.resolve().relative_to(package_dir.resolve())
    except ValueError:
        return None
    return [PACKAGE, *relative.parent.parts]


def package_sources(script, package_dir) -> list[Path]:
    """The package modules `script` imports, directly or through other package modules."""
    package_dir = Path(package_dir)
    todo, seen = [Path(script)], set()
    while todo:
        for module in _imported_modules(todo.pop(), package_dir):
            if module not in seen:
                seen.add(module)
                todo.append(module)
    seen.add(package_dir / "__init__.py")
    return sorted(seen)


def code_hash(script, package_dir) -> str:
    """sha256 over the names and contents of the package modules that `script` uses."""
    package_dir = Path(package_dir)
    digest = hashlib.sha256()
    for module in package_sources(script, package_dir):
        digest.update(str(module.relative_to(package_dir)).encode())
        digest.update(module.read_bytes())
    return digest.hexdigest()


def dependency_versions() -> dict[str, str]:
    versions = {}
    for name in DEPENDENCIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def job_provenance(smk, stage: str) -> dict:
    """Provenance of one Snakemake job: config, params, code and input hashes, versions."""
    params = {k: v for k, v in smk.params.items()}
    return {
        "stage": stage,
        "rule": smk.rule,
        "config_sha256": sha256_json(smk.config),
        "params": params,
        "package_version": __version__,
        "source_sha256": params.get("code", ""),
        "dependencies": dependency_versions(),
        "inputs": {str(p): sha256_file(p) for p in smk.input},
    }


def _atomic_path(path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    return path.with_name(f".{path.name}.partial")


def write_table(df: pd.DataFrame, path, provenance: dict) -> None:
    """Parquet with the provenance as JSON under the schema metadata key b'exobalance'."""
    path = Path(path)
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[METADATA_KEY] = json.dumps(provenance, sort_keys=True, default=str).encode()
    tmp = _atomic_path(path)
    pq.write_table(table.replace_schema_metadata(meta), tmp)
    os.replace(tmp, path)


def read_provenance(path) -> dict:
    return json.loads(pq.read_schema(path).metadata[METADATA_KEY])


def write_text(text: str, path) -> None:
    path = Path(path)
    tmp = _atomic_path(path)
    tmp.write_text(text)
    os.replace(tmp, path)


def save_figure(fig, paths) -> None:
    """Save a matplotlib figure to each path (PDF without a creation date, so bytes are reproducible)."""
    for path in map(Path, paths):
        tmp = _atomic_path(path)
        meta = {"CreationDate": None} if path.suffix == ".pdf" else {}
        fig.savefig(tmp, format=path.suffix[1:], metadata=meta, dpi=150, bbox_inches="tight")
        os.replace(tmp, path)


def write_manifest(manifest, outputs) -> None:
    """sha256sum-style manifest of `outputs`, paths relative to the manifest's folder (`sha256sum -c` works there)."""
    manifest = Path(manifest)
    lines = [f"{sha256_file(p)}  {os.path.relpath(p, manifest.parent)}"
             for p in sorted(map(str, outputs)) if Path(p).resolve() != manifest.resolve()]
    write_text("\n".join(lines) + "\n", manifest)


def verify_manifests(results_dir) -> tuple[list[str], int]:
    """Re-hash every file listed in results/*/MANIFEST.sha256: (problems, files checked)."""
    problems, checked = [], 0
    manifests = sorted(Path(results_dir).glob("*/MANIFEST*.sha256"))
    if not manifests:
        problems.append(f"{results_dir}: no {MANIFEST} found; run the workflow first")
    for manifest in manifests:
        for line in manifest.read_text().splitlines():
            digest, name = line.split("  ", 1)
            path = manifest.parent / name
            checked += 1
            if not path.is_file():
                problems.append(f"{path}: missing (listed in {manifest})")
            elif sha256_file(path) != digest:
                problems.append(f"{path}: changed since it was written (sha256 differs from {manifest})")
    return problems, checked
