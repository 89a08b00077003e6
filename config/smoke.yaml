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
bsb:
  sweep_mesh: {horizon_s: 2.0, intervals: 6, points_per_interval: 6, grading: 2.5}
  check_points_per_interval: 20
  max_wall_time_s: 300  # the iteration limit bounds these small solves; a busy machine must not fail them
  x_window_m: [-0.05, 0.05]
  refine:
    single: {horizon_s: 2.0, intervals: 8, points_per_interval: 6, grading: 2.5}
    double: {horizon_s: 2.0, intervals: 8, points_per_interval: 6, grading: 2.5}
    parts: 2
  convergence:
    points:
    - {mode: single, com_x_m: 0.0, direction: forward}
    meshes:
    - {horizon_s: 2.0, intervals: 6, points_per_interval: 6, grading: 2.5}
    - {horizon_s: 2.0, intervals: 8, points_per_interval: 6, grading: 2.5}
shaping:
  cases:
  - {strategy: passive, kappa: 1.0, mu: 1.0}
  - {strategy: PE, kappa: 1.0, mu: 0.9}
  - {strategy: KE, kappa: 1.2, mu: 1.0}
  simulation:
    rtol: 1.0e-08
    atol: 1.0e-08
    samples_per_second: 200
  fixed_point:
    seed_steps: 2
    tolerance: 1.0e-06
