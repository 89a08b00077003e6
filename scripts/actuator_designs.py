"""Stage actuator_designs: paper 002's actuator generations and Table 1's exoskeleton mass."""
from exobalance.core import stage
from exobalance.shaping import actuator_designs


def main(smk):
    tables = stage.load_inputs(smk)
    stage.write_outputs(smk, tables={"designs": actuator_designs.designs(tables["es_actuator_generations"]),
                                     "mass": actuator_designs.exoskeleton_mass(tables["es_exoskeleton_mass"])})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
