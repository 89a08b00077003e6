# Friction study: paper 000 gives no friction coefficient; the paper run assumes 0.8. Does that
# assumption change the boundaries? Run: make study STUDY=friction (docs/studies.md).
studies:
  friction:
    title: friction coefficient at both feet
    modes: [single, double]
    variants:
      mu_0.5:
        label: "friction 0.5"
        config: {bsb: {friction_coefficient: 0.5}}
      mu_0.8:
        label: "friction 0.8 (paper run)"
      mu_1.2:
        label: "friction 1.2"
        config: {bsb: {friction_coefficient: 1.2}}
        tighter: mu_0.8
