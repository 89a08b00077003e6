# The pipeline on a SLURM cluster, through Snakemake's SLURM executor plugin:
#   snakemake --profile profiles/slurm --configfile config/config.yaml      (or: make run-slurm)
# Partition, account and QoS are the cluster's: set them with SLURM's own variables before the run,
#   export SBATCH_PARTITION=... SBATCH_ACCOUNT=... SBATCH_QOS=...
# (sbatch reads them; the profile names none, and without an account the plugin tries to guess
# one, then goes on). Per-rule threads, memory and time limits below are the paper run's measured
# peaks (logs/*.benchmark.tsv) with margin: see docs/cluster.md.
executor: slurm
jobs: 100                     # jobs queued at once; the paper run has at most 30 that can run together
latency-wait: 60              # seconds for a job's outputs to appear on a shared file system
retries: 2                    # a job that died with its node is submitted again
rerun-incomplete: true
keep-going: true              # one failed job does not stop the others
show-failed-logs: true
slurm-keep-successful-logs: true
default-resources:             # every other rule takes seconds
  mem_mb: 1000
  runtime: 15                 # minutes
set-threads:
  shaping_gaits: 2
set-resources:                # measured peaks: at least resident memory x 1.7, longest job x 2.5 (docs/cluster.md)
  model: {mem_mb: 1000, runtime: 10}
  actuator: {mem_mb: 1000, runtime: 10}
  workspace: {mem_mb: 1500, runtime: 15}
  gait: {mem_mb: 1000, runtime: 10}
  bsb: {mem_mb: 1000, runtime: 45}
  bsb_refine_points: {mem_mb: 1000, runtime: 60}
  bsb_refine: {mem_mb: 1000, runtime: 60}
  bsb_convergence_point: {mem_mb: 1500, runtime: 30}
  shaping_gaits: {mem_mb: 1000, runtime: 15}
  # a study's variants (docs/studies.md): the BSB rules' jobs on the study's rows, one after the
  # other in a job (the height study: 8 rows), so 8x the paper run's limits
  study_bsb: {mem_mb: 1000, runtime: 360}
  study_bsb_refine_points: {mem_mb: 1000, runtime: 480}
  study_bsb_refine: {mem_mb: 1000, runtime: 480}
