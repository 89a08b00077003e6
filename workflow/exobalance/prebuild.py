"""Everything a run's jobs compile, compiled (or found in the build cache) before the first job
starts, so that a missing or broken C compiler stops the run at once rather than in a job: the
compiler probe, then for each distinct NLP setup and contact mode of the BSB jobs (the paper
run's and every study variant's) its point functions and the condensed KKT solver, and for the
energy-shaping gaits the walker's dynamics."""
from __future__ import annotations

import json

from exobalance import bsb
from exobalance.core import codegen
from exobalance.core.tables import SPECS, load_table
from exobalance.shaping import biped, gaits, walking

MESH_KEYS = ("sweep_mesh", "refine", "convergence")  # the sections of bsb the point functions do not depend on


def compile_jobs(jobs: list[dict]) -> list[str]:
    """Compile what `jobs` load; the names of what was compiled or found in the cache. Each job is
    {'rule', 'params', 'input', 'wildcards'} (dicts of a Snakemake job's); a BSB NLP job is one
    with params.setup. Raises codegen.CompilerError or codegen.CacheError."""
    codegen.check_compiler()
    done = {}
    for job in jobs:
        params, wildcards = job["params"], job["wildcards"]
        if "setup" in params:
            for mode in nlp_modes(params["setup"], wildcards):
                tables = {name: path for name, path in job["input"].items() if name in SPECS}
                key = (_identity(params["setup"]), mode, json.dumps(tables, sort_keys=True))
                if key not in done:
                    done[key] = f"the {mode} contact NLP of {job['rule']}"
                    compile_bsb(_tables(tables), params["setup"], mode)
        elif job["rule"] == "shaping_gaits" and "walker" not in done:
            done["walker"] = "the walker"
            compile_walker(_tables(job["input"]), params)
    return list(done.values())


def nlp_modes(setup: dict, wildcards: dict) -> list[str]:
    """The contact modes whose NLPs a BSB job builds: its mode, or a convergence point's."""
    if "mode" in wildcards:
        return [wildcards["mode"]]
    return [setup["bsb"]["convergence"]["points"][int(wildcards["point"])]["mode"]]


def compile_bsb(tables: dict, setup: dict, mode: str) -> None:
    """The point functions of `mode`'s NLP and its linear solver: building the NLP compiles them."""
    run = bsb.Setup.from_config(tables, setup)
    run.solver(run.transcription(mode, run.meshes.sweep))


def compile_walker(tables: dict, shaping: dict) -> None:
    """The energy-shaping walker's compiled dynamics (shaping: the config's shaping section)."""
    gaits.make_walker(biped.BipedParameters.from_table(tables["es_biped_body"], shaping["gravity_mps2"]),
                      biped.Impedance.from_table(tables["es_human_impedance"]),
                      walking.SimulationOptions(**shaping["simulation"]))


def _identity(setup: dict) -> str:
    """What an NLP's point functions depend on: its setup without the meshes."""
    return json.dumps({**setup, "bsb": {k: v for k, v in setup["bsb"].items() if k not in MESH_KEYS}},
                      sort_keys=True, default=str)


def _tables(inputs: dict) -> dict:
    return {name: load_table(path, name) for name, path in inputs.items() if name in SPECS}
