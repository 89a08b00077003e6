"""Everything a run compiles, compiled (or found in the build cache) before its first job, so that a
missing or broken C compiler stops the run at once rather than in its first BSB job: the compiler
probe, the condensed KKT solver (if it is the linear solver), each contact mode's BSB point
functions and the energy-shaping walker's dynamics. A study variant whose limits differ from the
run's has point functions of its own, compiled by its first job with the compiler checked here."""
from __future__ import annotations

from exobalance import bsb
from exobalance.core import codegen
from exobalance.shaping import biped, gaits, walking

MODES = ("single", "double")


def compile_run(tables: dict, config: dict) -> None:
    """Compile what a run of `config` (its tables loaded) loads; raises codegen.CompilerError or
    codegen.CacheError. With everything in the cache, only the symbolic functions are built."""
    codegen.check_compiler()
    for mode in MODES:
        compile_bsb(tables, config, mode)
    compile_walker(tables, config)


def compile_bsb(tables: dict, config: dict, mode: str) -> None:
    """The point functions of `mode`'s NLP and the linear solver: building the NLP compiles them."""
    bsb.Setup.from_config(tables, config).problem(mode, bsb.Mesh.from_config(config["bsb"]["sweep_mesh"]))


def compile_walker(tables: dict, config: dict) -> None:
    """The energy-shaping walker's compiled dynamics."""
    shaping = config["shaping"]
    gaits.make_walker(biped.BipedParameters.from_table(tables["es_biped_body"], shaping["gravity_mps2"]),
                      biped.Impedance.from_table(tables["es_human_impedance"]),
                      walking.SimulationOptions(**shaping["simulation"]))
