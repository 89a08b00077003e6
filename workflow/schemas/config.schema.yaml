# JSON schema of config/config.yaml, checked (and defaults filled) before any job runs.
$schema: https://json-schema.org/draft/2020-12/schema
description: exobalance workflow configuration. Every key has a description, a unit and a default; paths are relative
  to the repository root.
type: object
additionalProperties: false
properties:
  tables:
    type: object
    description: Parameter and reference tables (CSV, units in the column names); each is validated before any job
      runs.
    unit: path
    default: {}
    additionalProperties: false
    properties:
      passive_torque:
        type: string
        description: 'Paper 000 Table 1: human passive joint torque parameters (eq. 6)'
        unit: path
        default: config/tables/mina_v2/table1_passive_torque.csv
      links:
        type: string
        description: 'Paper 000 Table 2: robot and human link lengths, masses and local COM vectors'
        unit: path
        default: config/tables/mina_v2/table2_links.csv
      joint_ranges:
        type: string
        description: 'Paper 000 Table 3: human and robot anatomical ranges of motion'
        unit: path
        default: config/tables/mina_v2/table3_joint_ranges.csv
      dh_joint_map:
        type: string
        description: 'Paper 000 eqs. 7 and 10: DH joint to anatomical joint signs and offsets'
        unit: path
        default: config/tables/mina_v2/dh_joint_map.csv
      lla_actuator:
        type: string
        description: 'Paper 000: LLA no-load speed, stall torque and output range'
        unit: path
        default: config/tables/mina_v2/lla_actuator.csv
      lla_joint_map:
        type: string
        description: 'Paper 000 eqs. 4-5: actuator space to anatomical joint space'
        unit: path
        default: config/tables/mina_v2/lla_joint_map.csv
      gear_ratio_data:
        type: string
        description: 'Gear ratio data (output angle, ratio) for the cubic fit; shipped: sampled from the paper''s
          published fit, point it at measured data'
        unit: path
        default: config/tables/mina_v2/lla_gear_ratio_data.csv
      foot_and_gait:
        type: string
        description: 'Paper 000: foot and contact dimensions a, b, c and the reference gait geometry and timing'
        unit: path
        default: config/tables/mina_v2/foot_and_gait.csv
      contact_sequence:
        type: string
        description: 'Paper 000: contact sequence of feet and crutches over three steps'
        unit: path
        default: config/tables/mina_v2/contact_sequence.csv
      es_exoskeleton_mass:
        type: string
        description: 'Paper 002 Table 1: knee-ankle exoskeleton component masses'
        unit: path
        default: config/tables/energy_shaping/table1_exoskeleton_mass.csv
      es_biped_body:
        type: string
        description: 'Paper 002 Table 2: 8-DOF biped masses, inertias, lengths and slope'
        unit: path
        default: config/tables/energy_shaping/table2_biped_body.csv
      es_human_impedance:
        type: string
        description: 'Paper 002 Table 2: human joint impedance gains and equilibria (eq. 45)'
        unit: path
        default: config/tables/energy_shaping/table2_human_impedance.csv
      es_pe_shaping_model:
        type: string
        description: 'Paper 002 Table 5: PE-shaping controller model parameters (eq. 47)'
        unit: path
        default: config/tables/energy_shaping/table5_pe_shaping_model.csv
      es_actuator_generations:
        type: string
        description: 'Paper 002: actuator specifications of Generations 0, 1 and 2'
        unit: path
        default: config/tables/energy_shaping/actuator_generations.csv
      ref_table2_equivalent:
        type: string
        description: 'Reference: paper 000 Table 2 equivalent columns as printed'
        unit: path
        default: config/tables/reference/mina_v2_table2_equivalent.csv
      ref_table3_combined:
        type: string
        description: 'Reference: paper 000 Table 3 combined-system ranges as printed'
        unit: path
        default: config/tables/reference/mina_v2_table3_combined.csv
      ref_table3_dh:
        type: string
        description: 'Reference: paper 000 Table 3 DH bounds as printed'
        unit: path
        default: config/tables/reference/mina_v2_table3_dh.csv
      ref_mina_numbers:
        type: string
        description: 'Reference: single numbers stated in paper 000'
        unit: path
        default: config/tables/reference/mina_v2_numbers.csv
      ref_es_claims:
        type: string
        description: 'Reference: actuator numbers stated in paper 002'
        unit: path
        default: config/tables/reference/energy_shaping_claims.csv
      ref_es_table3:
        type: string
        description: 'Reference: paper 002 Table 3 gait results'
        unit: path
        default: config/tables/reference/energy_shaping_table3.csv
      ref_es_table4:
        type: string
        description: 'Reference: paper 002 Table 4 Froude analysis'
        unit: path
        default: config/tables/reference/energy_shaping_table4.csv
      gait_waypoints:
        type: string
        description: 'Swing waypoints of the generated gait: timing, stance leg posture, swing foot pitch (assumptions,
          not in the paper).'
        unit: path
        default: config/tables/mina_v2/gait_waypoints.csv
      measured_gait:
        type: string
        description: Measured joint trajectories (anatomical angles in deg over time, per phase), used when gait.source
          is 'measured'.
        unit: path
        default: config/tables/mina_v2/example_measured_gait.csv
  physics:
    type: object
    description: Physical constants.
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      gravity_mps2:
        type: number
        exclusiveMinimum: 0
        description: Gravitational acceleration along -Y.
        unit: m/s^2
        default: 9.80665
  model:
    type: object
    description: Equivalent DH model (stage model).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      fixed_joint_1_deg:
        type: number
        minimum: -180
        maximum: 180
        description: Angle of the fixed DH joint 1 (link 1 from the leading sole up to the ankle; paper 000 Figure
          6).
        unit: deg
        default: 90
  actuator:
    type: object
    description: LLA actuator model (stage actuator).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      gear_ratio_degree:
        type: integer
        minimum: 1
        maximum: 6
        description: 'Degree of the least-squares polynomial fit R(theta_A) (the paper: cubic).'
        unit: '-'
        default: 3
      figure_angles_rad:
        type: array
        minItems: 1
        items:
          type: number
          minimum: -6.3
          maximum: 6.3
        description: Output angles theta_A at which Figure 3 draws the torque-velocity hexagon.
        unit: rad
        default:
        - 0.0
        - -0.6
        - -1.25
        - -1.84
        - -2.3
      limit_samples:
        type: integer
        minimum: 2
        maximum: 100000
        description: Angles per DH joint at which results/actuator/joint_limits.parquet samples the limits of eqs.
          9 and 12.
        unit: '-'
        default: 61
  workspace:
    type: object
    description: Contact-specific COM workspaces (stage workspace).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      grid_spacing_m:
        type: number
        exclusiveMinimum: 0
        maximum: 0.5
        description: 'Spacing of the rectangular COM sample grid, in X and Y; the grid is anchored at 0 (paper:
          2 cm).'
        unit: m
        default: 0.02
      bsb_rows_m:
        type: array
        items:
          type: number
        minItems: 1
        description: 'Grid rows Y whose points the BSB stage uses (paper: the row Y = 1.00 m); each a multiple of
          grid_spacing_m, and each must hold points of the single contact workspace.'
        unit: m
        default:
        - 1.0
      bsb_all_rows:
        type: boolean
        description: Use every grid row for the BSB stage instead of bsb_rows_m (a full BSB map).
        unit: '-'
        default: false
      samples:
        type: integer
        minimum: 100
        maximum: 100000000
        description: Joint-space draws for the sampled workspace (feasible ones are kept).
        unit: '-'
        default: 400000
      at_bound_probability:
        type: number
        minimum: 0
        maximum: 1
        description: Probability that a drawn joint sits at one of its limits, where the workspace boundary lies.
        unit: '-'
        default: 0.2
      sample_band_m:
        type: number
        exclusiveMinimum: 0
        maximum: 0.1
        description: Half-width of the Y band of cloud points that gives a row's sampled X range.
        unit: m
        default: 0.0025
      starts:
        type: integer
        minimum: 1
        maximum: 100
        description: Starts per row and side of the constrained optimization of the COM X extremes.
        unit: '-'
        default: 4
      max_heel_up_deg:
        type: number
        minimum: 0
        exclusiveMaximum: 180
        description: 'Largest heel-up pitch of the trailing foot about its metatarsal point in double contact (paper:
          left free; 90 = foot vertical).'
        unit: deg
        default: 90
      boundary_bin_m:
        type: number
        exclusiveMinimum: 0
        maximum: 0.1
        description: Y bin width of the sampled cloud's outline.
        unit: m
        default: 0.01
      seed:
        type: integer
        minimum: 0
        description: Seed of the random draws, so that a run is reproducible.
        unit: '-'
        default: 20181015
      sensitivity_offsets_m:
        type: array
        items:
          type: number
          minimum: -0.5
          maximum: 0.5
        description: Offsets from each BSB row at which the X range is also optimized, to show its sensitivity to
          Y.
        unit: m
        default:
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
    type: object
    description: The walking gait of one step (stage gait).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      source:
        type: string
        enum:
        - generated
        - measured
        description: '''generated'': the reference gait built as paper 000 describes; ''measured'': joint trajectories
          read from tables.measured_gait.'
        unit: '-'
        default: generated
      toe_off_plantarflexion_deg:
        type: number
        minimum: -30
        maximum: 40
        description: Trailing ankle plantar flexion at the end of transfer (toe-off; not given in the paper).
        unit: deg
        default: 20
      trunk_lean_deg:
        type: number
        minimum: -30
        maximum: 60
        description: Forward lean of the upper body from vertical during the step (not given in the paper; the 0
          deg hip extension limit needs some lean).
        unit: deg
        default: 10
      samples_per_second:
        type: number
        minimum: 10
        maximum: 10000
        description: Time samples per second of the generated trajectories.
        unit: 1/s
        default: 100
      rest_at_phase_boundaries:
        type: boolean
        description: 'true: every joint of the generated gait at rest at both ends of each phase (the gait up to version
          0.1.0, with config/tables/mina_v2/gait_waypoints_at_rest.csv); false: the body keeps moving across the phase boundaries,
          only the trailing foot''s pitch resting at the ends of the transfer (the point-to-point toe-off) and the swing
          foot landing at rest.'
        unit: '-'
        default: false
  bsb:
    type: object
    description: Balance stability boundaries (stages bsb, bsb_refine, bsb_table, bsb_summary, bsb_convergence).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      friction_coefficient:
        type: number
        exclusiveMinimum: 0
        maximum: 3
        description: Coulomb friction coefficient at both feet (constraint III; not given in paper 000).
        unit: '-'
        default: 0.8
      actuator:
        type: object
        description: 'The joint actuator model of the BSB NLPs and checks (constraints I): "lla" (paper 000''s LLA,
          tables.lla_actuator, its gear ratio fitted to tables.gear_ratio_data), "fixed_ratio" (a motor and a
          fixed-ratio gearbox at every joint, the row `generation` of tables.es_actuator_generations: speed, motor
          torque and torque-speed line at the constant ratio, and the structural peak output torque) or "none" (no
          actuator limits: human passive torques and contact only).'
        unit: '-'
        default: {model: lla, stall_torque_scale: 1.0, generation: 1}
        additionalProperties: false
        properties:
          model:
            enum: [lla, fixed_ratio, none]
            description: Which actuator model.
            unit: '-'
            default: lla
          stall_torque_scale:
            type: number
            exclusiveMinimum: 0
            maximum: 100
            description: Multiplies the motor's stall (peak) torque of the lla and fixed_ratio models.
            unit: '-'
            default: 1.0
          generation:
            type: integer
            minimum: 0
            description: 'fixed_ratio: the row (column generation) of tables.es_actuator_generations.'
            unit: '-'
            default: 1
      sweep_mesh:
        type: object
        description: 'The mesh of the continuation sweeps (stage bsb): coarse, so that their solves are cheap;
          bsb.refine holds the converged meshes. A mesh: cubic B-spline joint trajectories on [0, t_f] with
          knot i at t_f (i / intervals)^grading, constraints I-III imposed at points_per_interval equally
          spaced collocation points per knot interval.'
        unit: '-'
        default: {horizon_s: 2.0, intervals: 14, points_per_interval: 8, grading: 2.5}
        additionalProperties: false
        required: [horizon_s, intervals, points_per_interval, grading]
        properties: &mesh
          horizon_s:
            type: number
            exclusiveMinimum: 0
            maximum: 20
            description: Horizon t_f of the trajectories; static equilibrium is imposed at t_f.
            unit: s
          intervals:
            type: integer
            minimum: 1
            maximum: 400
            description: Knot intervals of the cubic B-spline joint trajectories.
            unit: '-'
          points_per_interval:
            type: integer
            minimum: 1
            maximum: 100
            description: Collocation points per knot interval at which constraints I-III are imposed.
            unit: '-'
          grading:
            type: number
            minimum: 1
            maximum: 4
            description: Knot i sits at t_f (i / intervals)^grading; > 1 refines the mesh near t = 0.
            unit: '-'
      constraint_margin:
        type: number
        minimum: 0
        maximum: 10
        description: 'At the collocation points every inequality of I-III is imposed this many check tolerances inside
          its limit, so that a solution keeps within the tolerance between the points too (0: at the limits).'
        unit: check tolerances
        default: 1.0
      retry_constraint_margin:
        type: number
        minimum: 0
        maximum: 10
        description: 'When the best optimum at a point fails the independent check, it is solved again from itself,
          first with larger margins only in the knot intervals where it failed (by its violation there), then, if no
          such retry passes, with every inequality this many check tolerances inside its limit (start "retry"); 0
          disables the retry.'
        unit: check tolerances
        default: 3.0
      linear_solver:
        type: string
        enum: [condensed, mumps, ma27, ma57, ma77, ma86, ma97]
        description: 'IPOPT''s linear solver for the BSB NLPs: condensed (the project''s condensed KKT solver,
          docs/bsb.md), mumps (IPOPT''s own; the benchmark''s baseline), or an HSL solver from the library
          bsb.hsllib (HSL is licensed: not installed by the project).'
        unit: '-'
        default: condensed
      hsllib:
        type: string
        description: 'Path of the HSL shared library (libhsl.so) for an HSL linear_solver; unused otherwise ("": none).'
        unit: '-'
        default: ""
      condensed_threshold:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        description: 'The condensed solver eliminates an inequality row onto the control points when its
          effective diagonal (after its slack) is below -condensed_threshold; the nearly active rows above it stay
          in the factorised band, where their large barrier weights cannot swamp the Hessian.'
        unit: '-'
        default: 1.0e-5
      check_points_per_interval:
        type: integer
        minimum: 2
        maximum: 1000
        description: Points per knot interval of the independent Pinocchio check (finer than the collocation grid).
        unit: '-'
        default: 40
      tolerances:
        type: object
        description: Largest violation per category that the independent check accepts.
        unit: '-'
        default: {}
        additionalProperties: false
        properties:
          actuator_fraction:
            type: number
            exclusiveMinimum: 0
            description: Torque-velocity limits of eqs. 9, 12, 13 (normalized form).
            unit: fraction of the limit
            default: 0.01
          angle_rad:
            type: number
            exclusiveMinimum: 0
            description: Joint limits and trailing foot pitch.
            unit: rad
            default: 0.001
          force_N:
            type: number
            exclusiveMinimum: 0
            description: Unilateral and friction cone constraints.
            unit: N
            default: 1.0
          moment_Nm:
            type: number
            exclusiveMinimum: 0
            description: Centre of pressure within its contact, as the ground moment beyond the contact's edge
              (1 Nm = the COP 1 mm outside under the full weight).
            unit: Nm
            default: 1.0
          length_m:
            type: number
            exclusiveMinimum: 0
            description: Ground clearance, trailing pin, initial COM.
            unit: m
            default: 0.001
          rate:
            type: number
            exclusiveMinimum: 0
            description: Joint velocities and accelerations at t_f (static equilibrium).
            unit: rad/s or rad/s^2
            default: 0.001
      max_iterations:
        type: integer
        minimum: 1
        maximum: 100000
        description: IPOPT iteration limit per solve.
        unit: '-'
        default: 300
      max_wall_time_s:
        type: number
        exclusiveMinimum: 0
        description: Wall time limit per solve (IPOPT max_wall_time); a solve that hits it is a solver_failure.
        unit: s
        default: 30
      x_window_m:
        type: array
        items:
          type: number
        minItems: 2
        maxItems: 2
        description: Only grid points with COM X in [min, max] are solved (the smoke run solves a few); min < max,
          and every BSB row must hold single contact points inside it.
        unit: m
        default:
        - -10.0
        - 10.0
      grid_stride:
        type: integer
        minimum: 1
        maximum: 100
        description: 'Every K-th grid point of each BSB row is solved, from the row''s first (1: all; 2: a reduced
          grid of every other point). The convergence study''s points are solved whatever it says.'
        unit: '-'
        default: 1
      refine:
        type: object
        description: 'The second level of the BSB method (stage bsb_refine): each point the sweep balanced
          re-solved on its mode''s converged mesh from the sweep''s solution and from its static start.'
        unit: '-'
        default: {}
        additionalProperties: false
        properties:
          single:
            type: object
            description: The converged mesh of single contact (chosen by the convergence study).
            unit: '-'
            default: {horizon_s: 2.0, intervals: 80, points_per_interval: 4, grading: 2.5}
            additionalProperties: false
            required: [horizon_s, intervals, points_per_interval, grading]
            properties: *mesh
          double:
            type: object
            description: The converged mesh of double contact (chosen by the convergence study).
            unit: '-'
            default: {horizon_s: 2.0, intervals: 40, points_per_interval: 4, grading: 2.5}
            additionalProperties: false
            required: [horizon_s, intervals, points_per_interval, grading]
            properties: *mesh
          mu_init:
            type: number
            exclusiveMinimum: 0
            maximum: 1
            description: IPOPT's initial barrier parameter (monotone strategy) for starts near an optimum (the
              refinement's and the convergence study's projected starts).
            unit: '-'
            default: 0.001
          max_iterations:
            type: integer
            minimum: 1
            maximum: 100000
            description: IPOPT iteration limit per refined solve.
            unit: '-'
            default: 1000
          max_wall_time_s:
            type: number
            exclusiveMinimum: 0
            description: Wall time limit per refined solve (a guard against a hanging solve; the iteration
              limit, unlike this one, does not depend on the machine's load); a solve that hits it is a solver_failure.
            unit: s
            default: 300
          parts:
            type: integer
            minimum: 1
            maximum: 1000
            description: 'Jobs per contact mode and direction for the refinement''s first step (stage
              bsb_refine_points): the points the sweep balanced are dealt out in turn, each part solved
              in its own job, so that both cores stay busy; the results do not depend on it.'
            unit: '-'
            default: 4
          rest_start_modes:
            type: array
            description: 'Contact modes whose refinement also solves each point cold from the rest
              configuration its sweep optimum ends in (start rest): measured on the paper run, better
              optima at 24 of 57 single contact point-directions (up to 0.025 m/s), none in double contact,
              where 6 of its 18 such starts ran into the iteration limit.'
            unit: '-'
            default: [single]
            uniqueItems: true
            items:
              type: string
              enum: [single, double]
          better_neighbour_modes:
            type: array
            description: 'Contact modes whose pass along the refined row also solves each point from each
              neighbour that balances faster (start better_neighbour; the points below their neighbours''
              chord are solved from both neighbours in every mode): measured on two paper runs, better
              optima at 9 of 58 single contact starts by more than 1e-4 m/s (up to 0.0127 m/s), none in
              double contact, where its 14 such starts cost 45 of the run''s 1,120 CPU s.'
            unit: '-'
            default: [single]
            uniqueItems: true
            items:
              type: string
              enum: [single, double]
      convergence:
        type: object
        description: The discretization study (stage bsb_convergence, results/bsb/convergence.parquet).
        unit: '-'
        default: {}
        additionalProperties: false
        properties:
          points:
            type: array
            description: 'Study points: mode (single|double), COM X (m; a grid point of the first BSB row, so a
              multiple of workspace.grid_spacing_m, inside bsb.x_window_m and the mode''s workspace) and direction
              (forward|backward).'
            unit: '-'
            items:
              type: object
              additionalProperties: false
              required: [mode, com_x_m, direction]
              properties:
                mode:
                  type: string
                  enum: [single, double]
                com_x_m:
                  type: number
                direction:
                  type: string
                  enum: [forward, backward]
            default:
            - {mode: single, com_x_m: 0.14, direction: forward}
            - {mode: single, com_x_m: -0.18, direction: backward}
            - {mode: double, com_x_m: 0.0, direction: forward}
          meshes:
            type: array
            description: Meshes solved at the study points (of the contact modes in `modes`, default both), in
              this order; the default mesh must be among them for every mode.
            unit: '-'
            items:
              type: object
              additionalProperties: false
              required: [horizon_s, intervals, points_per_interval, grading]
              properties:
                <<: *mesh
                modes:
                  type: array
                  description: The contact modes whose study points this mesh is solved at (default both).
                  unit: '-'
                  minItems: 1
                  items:
                    enum: [single, double]
            default:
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
          relative_change:
            type: number
            exclusiveMinimum: 0
            description: A refinement that changes v_extreme by less than this fraction counts as converged.
            unit: '-'
            default: 0.01
          max_wall_time_s:
            type: number
            exclusiveMinimum: 0
            description: Wall time limit per solve of the study (its finest meshes take longer than the sweep's limit).
            unit: s
            default: 300
          max_iterations:
            type: integer
            minimum: 1
            maximum: 100000
            description: IPOPT iteration limit per solve of the study (its finest meshes need more than the sweep's limit).
            unit: '-'
            default: 1000
  shaping:
    type: object
    description: Energy-shaping simulation of paper 002 (stages shaping_gaits, shaping_tables).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      gravity_mps2:
        type: number
        exclusiveMinimum: 0
        description: Gravitational acceleration of paper 002's biped ("g = 9.81 m/s^2").
        unit: m/s^2
        default: 9.81
      seed_state:
        type: object
        description: A post-heel-strike state (heel chart) near the passive orbit, from which the passive gait is
          found (the published model's state, docs/energy_shaping.md); q = (x, y, phi, theta_a, theta_k, theta_h, theta_sk, theta_sa).
        unit: m, rad; m/s, rad/s
        additionalProperties: false
        required: [q, qd]
        properties:
          q:
            type: array
            items: {type: number}
            minItems: 8
            maxItems: 8
            description: Configuration.
            unit: m, rad
            default: [0.0, 0.0, -0.25481, 0.25019, -0.16032, 0.49991, -0.03509, -0.2025]
          qd:
            type: array
            items: {type: number}
            minItems: 8
            maxItems: 8
            description: Velocities.
            unit: m/s, rad/s
            default: [0.0, 0.0, -15.09921, 18.83342, -3.058, 0.56038, -0.40946, -0.5144]
        default:
          q: [0.0, 0.0, -0.25481, 0.25019, -0.16032, 0.49991, -0.03509, -0.2025]
          qd: [0.0, 0.0, -15.09921, 18.83342, -3.058, 0.56038, -0.40946, -0.5144]
      cases:
        type: array
        description: Shaping cases (Table 3's rows, then the two total-energy cases of Figure 15); kappa scales the limb inertias (eq. 42), mu gravity in the
          actuated rows (eq. 43).
        unit: '-'
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [strategy, kappa, mu]
          properties:
            strategy:
              type: string
              enum: [passive, PE, KE, total]
            kappa:
              type: number
              minimum: 0
            mu:
              type: number
              exclusiveMinimum: 0
        default:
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
        type: object
        description: Integration of each step (scipy DOP853 with event location).
        unit: '-'
        default: {}
        additionalProperties: false
        properties:
          rtol:
            type: number
            exclusiveMinimum: 0
            maximum: 0.001
            description: Relative integration tolerance.
            unit: '-'
            default: 1.0e-10
          atol:
            type: number
            exclusiveMinimum: 0
            maximum: 0.001
            description: Absolute integration tolerance.
            unit: m, rad, m/s, rad/s
            default: 1.0e-10
          max_phase_s:
            type: number
            exclusiveMinimum: 0
            description: A contact phase lasting longer is a failure.
            unit: s
            default: 2.0
          min_hip_height_m:
            type: number
            exclusiveMinimum: 0
            description: The biped has fallen when its hip is lower above the slope.
            unit: m
            default: 0.4
          samples_per_second:
            type: number
            minimum: 10
            maximum: 100000
            description: Stored samples per second of the step on each orbit.
            unit: 1/s
            default: 500
      fixed_point:
        type: object
        description: Newton's method on the Poincare map, with continuation between cases.
        unit: '-'
        default: {}
        additionalProperties: false
        properties:
          seed_steps:
            type: integer
            minimum: 0
            description: Forward steps from the seed state before the first Newton solve.
            unit: steps
            default: 6
          tolerance:
            type: number
            exclusiveMinimum: 0
            description: Convergence when max |P(z) - z| is below this.
            unit: rad, rad/s
            default: 1.0e-08
          max_iterations:
            type: integer
            minimum: 1
            description: Newton iterations before the case is recorded as not converged.
            unit: '-'
            default: 8
          jacobian_step:
            type: number
            exclusiveMinimum: 0
            description: Relative finite-difference step of the map's Jacobian.
            unit: '-'
            default: 1.0e-06
          continuation_step:
            type: number
            exclusiveMinimum: 0
            description: Largest change of |kappa| + |mu| between the Newton-solved continuation substeps from one case
              to the next.
            unit: '-'
            default: 0.1
  pe_shaping:
    type: object
    description: PE shaping on the unilateral knee-ankle exoskeleton (paper 002 eq. 47, Table 5; stage pe_shaping).
    unit: '-'
    default: {}
    additionalProperties: false
    properties:
      heel_length_m:
        type: number
        exclusiveMinimum: 0
        description: Heel-to-ankle height of the Table 5 foot (not given in paper 002; Table 2's value assumed).
        unit: m
        default: 0.07
      settings:
        type: array
        description: Body-weight-support settings of the experiments (fractions; negative = added weight), mu = 1 - BWS.
        unit: '-'
        minItems: 1
        items:
          type: object
          additionalProperties: false
          required: [name, stance_bws, swing_bws]
          properties:
            name:
              type: string
            stance_bws:
              type: number
              exclusiveMaximum: 1
            swing_bws:
              type: number
              exclusiveMaximum: 1
        default:
        - {name: positive BWS, stance_bws: 0.1, swing_bws: 0.2}
        - {name: negative BWS, stance_bws: -0.05, swing_bws: -0.1}
  studies:
    type: object
    description: 'Studies beyond the papers (config/studies/<name>.yaml, given after config.yaml): per study name,
      the contact modes it solves and its variants of the paper run''s BSB stages. A variant whose BSB settings
      equal the paper run''s is the paper run (its results are results/bsb); every other variant is solved into
      results/studies/<study>/<variant>/bsb; stage study_compare draws them side by side.'
    unit: '-'
    default: {}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [title, variants]
      properties:
        title:
          type: string
          description: What the study asks (the figure's title).
        rows_m:
          type: array
          description: The grid rows (COM Y) the study solves; empty, the paper run's BSB rows (workspace.bsb_rows_m).
          items:
            type: number
            minimum: 0
            maximum: 2
          uniqueItems: true
          default: []
        modes:
          type: array
          description: The contact modes the study solves.
          items:
            enum: [single, double]
          minItems: 1
          uniqueItems: true
          default: [single, double]
        variants:
          type: object
          description: Per variant name, its label, what it changes and, optionally, the variant it loosens.
          minProperties: 1
          propertyNames:
            pattern: '^[A-Za-z0-9_.-]+$'
          additionalProperties:
            type: object
            additionalProperties: false
            required: [label]
            properties:
              label:
                type: string
                description: The variant's name in tables and figures.
              config:
                type: object
                description: The keys the variant changes, as in config.yaml (merged over it; lists replaced).
                default: {}
              tighter:
                type:
                - string
                - 'null'
                description: A variant of the same study whose every constraint implies this one's; its certified
                  solutions are candidates and starts here, so this boundary is nowhere below it.
                default: null
