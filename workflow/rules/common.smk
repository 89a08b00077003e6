# Checks that run before any job: the config against its schema, every table against its spec; and,
# once the run's jobs are known, everything they compile (a missing C compiler stops it there).
import mimetypes
import time

from snakemake.exceptions import WorkflowError
from snakemake.logging import logger
from snakemake.utils import validate

from exobalance.bsb.linear_solver import LinearSolver
from exobalance.core import codegen, config_checks, provenance
from exobalance.core.tables import TableError, load_all
from exobalance.mina.actuator import joint_actuator

MOVED_KEYS = {  # keys of earlier configs: where their settings live now
    f"bsb.{key}": f"bsb.sweep_mesh.{key}" for key in ("horizon_s", "intervals", "points_per_interval", "grading")
}
for old_key, new_key in MOVED_KEYS.items():
    section, key = old_key.split(".")
    if key in config.get(section, {}):
        raise WorkflowError(f"config key {old_key} was moved: the sweep's mesh is one entry, {new_key.rsplit('.', 1)[0]}: "
                            f"{{horizon_s, intervals, points_per_interval, grading}} (set {new_key})")

validate(config, "../schemas/config.schema.yaml")
try:
    config_checks.check(config)
except config_checks.ConfigError as err:
    raise WorkflowError(f"config {err}") from None

try:  # an HSL solver needs its library: say so now, not in the first BSB job
    LinearSolver.from_config(config["bsb"])
except ValueError as err:
    raise WorkflowError(f"config bsb.linear_solver / bsb.hsllib: {err}") from None

try:
    TABLES = load_all(config["tables"])
except TableError as err:
    raise WorkflowError(f"invalid parameter table: {err}") from None

try:  # the actuator model must be buildable from its table before any BSB job
    joint_actuator(TABLES, config["bsb"]["actuator"], config["actuator"]["gear_ratio_degree"])
except ValueError as err:
    raise WorkflowError(f"config bsb.actuator: {err}") from None



onstart:
    from exobalance import prebuild  # the energy-shaping modules only for a run that starts

    started = time.perf_counter()
    jobs = [{"rule": job.rule.name, "params": dict(job.params.items()), "input": dict(job.input.items()),
             "wildcards": dict(job.wildcards.items())} for job in workflow.dag.needrun_jobs()]
    try:
        built = prebuild.compile_jobs(jobs)
    except (codegen.CompilerError, codegen.CacheError) as err:
        raise WorkflowError(f"before any job: {err}") from None
    logger.info(f"compiled code ready in {codegen.cache_dir()} ({time.perf_counter() - started:.1f} s): "
                + (", ".join(built) or "the compiler probe"))


mimetypes.add_type("application/vnd.apache.parquet", ".parquet")  # for `snakemake --report`

PACKAGE_DIR = REPO / "workflow" / "exobalance"


def code_hash(stage):
    """Hash of the package modules that scripts/<stage>.py uses: a param, so edits rerun the stage."""
    return provenance.code_hash(REPO / "scripts" / f"{stage}.py", PACKAGE_DIR)


def table(name):
    return config["tables"][name]


def stage_log(stage):
    return f"logs/{stage}.log"
