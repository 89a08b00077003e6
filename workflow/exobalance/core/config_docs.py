"""config/README.md, generated from the config schema: every key with its type, unit, default and
description (the tests check that the file is current). Regenerate after editing the schema:

    python -m exobalance.core.config_docs workflow/schemas/config.schema.yaml > config/README.md
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

HEADER = """# Configuration keys

Generated from `workflow/schemas/config.schema.yaml` by `python -m exobalance.core.config_docs`;
do not edit by hand. `config/config.yaml` is the paper run and spells out every default;
`config/smoke.yaml` (and any file of your own) holds only the keys it changes (Snakemake
merges each `--configfile` over `config.yaml`). The run is validated against the schema, and every
parameter table against its spec, before any job starts.

| key | type | unit | default | description |
|---|---|---|---|---|
"""
LONG_DEFAULT = 60  # characters: longer defaults are left to config.yaml


def _keys(schema: dict, prefix: str = "", parent_default=None):
    """(dotted key, schema, default) of every key, in the schema's order; a key without a default
    of its own takes its object's."""
    for key, sub in schema.get("properties", {}).items():
        default = sub.get("default", (parent_default or {}).get(key))
        yield f"{prefix}{key}", sub, default
        yield from _keys(sub, f"{prefix}{key}.", default if isinstance(default, dict) else None)


def _cell(text) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _default(sub: dict, default) -> str:
    if sub.get("type") == "object" and sub.get("properties"):
        return "(its keys)"
    text = json.dumps(default)
    if len(text) > LONG_DEFAULT:
        count = f"{len(default)} entries" if isinstance(default, list) else "see"
        return f"({count}; see `config/config.yaml`)"
    return f"`{text}`"


def markdown(schema: dict) -> str:
    rows = [f"| `{key}` | {sub.get('type', '')} | {_cell(sub.get('unit', ''))} | {_default(sub, default)} | "
            f"{_cell(sub.get('description', ''))} |" for key, sub, default in _keys(schema)]
    return HEADER + "\n".join(rows) + "\n"


def main(argv=None) -> int:
    path = Path((argv or sys.argv[1:] or ["workflow/schemas/config.schema.yaml"])[0])
    sys.stdout.write(markdown(yaml.safe_load(path.read_text())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
