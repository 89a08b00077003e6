# The paper run: paper 000 (Mina v2 BSBs) and paper 002 (energy shaping).
# Every key is described, with unit and default, in workflow/schemas/config.schema.yaml.
tables:
  passive_torque: config/tables/mina_v2/table1_passive_torque.csv
  links: config/tables/mina_v2/table2_links.csv
  joint_ranges: config/tables/mina_v2/table3_joint_ranges.csv
  dh_joint_map: config/tables/mina_v2/dh_joint_map.csv
  lla_actuator: config/tables/mina_v2/lla_actuator.csv
  lla_joint_map: config/tables/mina_v2/lla_joint_map.csv
  gear_ratio_data: config/tables/mina_v2/lla_gear_ratio_data.csv
  foot_and_gait: config/tables/mina_v2/foot_and_gait.csv
  contact_sequence: config/tables/mina_v2/contact_sequence.csv
  es_exoskeleton_mass: config/tables/energy_shaping/table1_exoskeleton_mass.csv
  es_biped_body: config/tables/energy_shaping/table2_biped_body.csv
  es_human_impedance: config/tables/energy_shaping/table2_human_impedance.csv
  es_pe_shaping_model: config/tables/energy_shaping/table5_pe_shaping_model.csv
  es_actuator_generations: config/tables/energy_shaping/actuator_generations.csv
  ref_table2_equivalent: config/tables/reference/mina_v2_table2_equivalent.csv
  ref_table3_combined: config/tables/reference/mina_v2_table3_combined.csv
  ref_table3_dh: config/tables/reference/mina_v2_table3_dh.csv
  ref_mina_numbers: config/tables/reference/mina_v2_numbers.csv
  ref_es_claims: config/tables/reference/energy_shaping_claims.csv
  ref_es_table3: config/tables/reference/energy_shaping_table3.csv
  ref_es_table4: config/tables/reference/energy_shaping_table4.csv
  gait_waypoints: config/tables/mina_v2/gait_waypoints.csv
  measured_gait: config/tables/mina_v2/example_measured_gait.csv
physics:
  gravity_mps2: 9.80665
model:
  fixed_joint_1_deg: 90
actuator:
  gear_ratio_degree: 3
  figure_angles_rad:
  - 0.0
  - -0.6
  - -1.25
  - -1.84
  - -2.3
  limit_samples: 61
workspace:
  grid_spacing_m: 0.02
  bsb_rows_m:
  - 1.0
  bsb_all_rows: false
  samples: 400000
  at_bound_probability: 0.2
  sample_band_m: 0.0025
  starts: 4
  max_heel_up_deg: 90
  boundary_bin_m: 0.01
  seed: 20181015
  sensitivity_offsets_m:
  - -0.02
  - -0.015
  - -0.01
  - -0.005
  - 0.005
  - 0.01
  - 0.015
  - 0.02
  - 0.025
  - 0.03
gait:
  source: generated
  toe_off_plantarflexion_deg: 20
  trunk_lean_deg: 10
  samples_per_second: 100
  rest_at_phase_boundaries: false
bsb:
  friction_coefficient: 0.8
  actuator: {model: lla, stall_torque_scale: 1.0, generation: 1}
  sweep_mesh: {horizon_s: 2.0, intervals: 14, points_per_interval: 8, grading: 2.5}
  constraint_margin: 1.0
  retry_constraint_margin: 3.0
  check_points_per_interval: 40
  tolerances:
    actuator_fraction: 0.01
    angle_rad: 0.001
    force_N: 1.0
    moment_Nm: 1.0
    length_m: 0.001
    rate: 0.001
  max_iterations: 300
  max_wall_time_s: 30
  linear_solver: condensed
  hsllib: ""
  condensed_threshold: 1.0e-5
  x_window_m:
  - -10.0
  - 10.0
  grid_stride: 1
  refine:
    single: {horizon_s: 2.0, intervals: 80, points_per_interval: 4, grading: 2.5}
    double: {horizon_s: 2.0, intervals: 40, points_per_interval: 4, grading: 2.5}
    mu_init: 0.001
    max_iterations: 1000
    max_wall_time_s: 300
    parts: 4
    rest_start_modes: [single]
    better_neighbour_modes: [single]
  convergence:
    points:
    - {mode: single, com_x_m: 0.14, direction: forward}
    - {mode: single, com_x_m: -0.18, direction: backward}
    - {mode: double, com_x_m: 0.0, direction: forward}
    meshes:
    - {horizon_s: 2.0, intervals: 10, points_per_interval: 8, grading: 2.5}
    - {horizon_s: 2.0, intervals: 14, points_per_interval: 8, grading: 2.5}
    - {horizon_s: 2.0, intervals: 20, points_per_interval: 4, grading: 2.5}
    - {horizon_s: 2.0, intervals: 28, points_per_interval: 4, grading: 2.5}
    - {horizon_s: 2.0, intervals: 40, points_per_interval: 4, grading: 2.5}
    - {horizon_s: 2.0, intervals: 56, points_per_interval: 4, grading: 2.5}
    - {horizon_s: 2.0, intervals: 80, points_per_interval: 4, grading: 2.5}
    - {horizon_s: 2.0, intervals: 112, points_per_interval: 4, grading: 2.5, modes: [single]}
    - {horizon_s: 2.0, intervals: 28, points_per_interval: 8, grading: 2.5}
    - {horizon_s: 3.0, intervals: 28, points_per_interval: 4, grading: 2.5}
    relative_change: 0.01
    max_wall_time_s: 300
    max_iterations: 1000
shaping:
  gravity_mps2: 9.81
  seed_state:
    q: [0.0, 0.0, -0.25481, 0.25019, -0.16032, 0.49991, -0.03509, -0.2025]
    qd: [0.0, 0.0, -15.09921, 18.83342, -3.058, 0.56038, -0.40946, -0.5144]
  cases:
  - {strategy: passive, kappa: 1.0, mu: 1.0}
  - {strategy: PE, kappa: 1.0, mu: 1.1}
  - {strategy: PE, kappa: 1.0, mu: 1.05}
  - {strategy: PE, kappa: 1.0, mu: 0.95}
  - {strategy: PE, kappa: 1.0, mu: 0.9}
  - {strategy: KE, kappa: 2.0, mu: 1.0}
  - {strategy: KE, kappa: 1.2, mu: 1.0}
  - {strategy: KE, kappa: 0.8, mu: 1.0}
  - {strategy: KE, kappa: 0.0, mu: 1.0}
  - {strategy: total, kappa: 1.2, mu: 1.2}
  - {strategy: total, kappa: 0.85, mu: 0.85}
  - {strategy: total, kappa: 1.2, mu: 1.1}
  - {strategy: total, kappa: 0.0, mu: 0.9}
  simulation:
    rtol: 1.0e-10
    atol: 1.0e-10
    max_phase_s: 2.0
    min_hip_height_m: 0.4
    samples_per_second: 500
  fixed_point:
    seed_steps: 6
    tolerance: 1.0e-08
    max_iterations: 8
    jacobian_step: 1.0e-06
    continuation_step: 0.1
pe_shaping:
  heel_length_m: 0.07
  settings:
  - {name: positive BWS, stance_bws: 0.1, swing_bws: 0.2}
  - {name: negative BWS, stance_bws: -0.05, swing_bws: -0.1}
