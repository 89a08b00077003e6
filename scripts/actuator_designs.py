"""Stage actuator_designs: paper 002's actuator generations and Table 1's exoskeleton mass."""
from exobalance import actuator_designs, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    prov = provenance.job_provenance(smk, "actuator_designs")
    provenance.write_table(actuator_designs.designs(tables["es_actuator_generations"]), smk.output.designs, prov)
    provenance.write_table(actuator_designs.exoskeleton_mass(tables["es_exoskeleton_mass"]), smk.output.mass, prov)
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
