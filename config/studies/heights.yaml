# Height study: how does the boundary change with the body's height? The BSBs of both contact modes
# on every 2 cm grid row from COM Y = 0.90 to 1.04 m (the rows the gait's COM passes through), and
# the gait's COM state tested against the boundary at its own height instead of the paper's
# Y = 1.00 m stand-in. Eight rows are eight times the paper run's BSB work: on 2 cores the study
# solves every other point of each row (bsb.grid_stride 2; about 1.5 h; set 1 for the full grid,
# e.g. on a cluster). Run: make study STUDY=heights (docs/studies.md).
studies:
  heights:
    title: COM height
    modes: [single, double]
    rows_m: [0.90, 0.92, 0.94, 0.96, 0.98, 1.00, 1.02, 1.04]
    variants:
      rows:
        label: "LLA, rows 0.90 to 1.04 m, every other point"
        config: {bsb: {grid_stride: 2}}
