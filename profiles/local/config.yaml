# The local profile (what `make run` uses): snakemake --profile profiles/local
cores: 2
show-failed-logs: true
