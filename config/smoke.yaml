# A few-minute version of the same DAG, used by the tests: only what differs from config.yaml.
# Run with: snakemake --configfile config/smoke.yaml --cores 2
actuator:
  limit_samples: 11
workspace:
  samples: 30000
  starts: 2
  grid_spacing_m: 0.05
gait:
  samples_per_second: 50
