# Stage actuator_designs: paper 002's actuator generations (output torque, power, reflected
# inertia) and Table 1's exoskeleton mass.


rule actuator_designs:
    input:
        es_actuator_generations=table("es_actuator_generations"),
        es_exoskeleton_mass=table("es_exoskeleton_mass"),
    output:
        designs=report("results/shaping/actuator_designs.parquet", caption="../report/actuator_designs.rst",
                       category="Energy shaping"),
        mass=report("results/shaping/exoskeleton_mass.parquet", caption="../report/actuator_designs.rst",
                    category="Energy shaping"),
        manifest="results/shaping/MANIFEST.actuator_designs.sha256",
    params:
        code=code_hash("actuator_designs"),
    log:
        stage_log("actuator_designs"),
    script:
        "../../scripts/actuator_designs.py"
