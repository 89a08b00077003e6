"""exobalance: balance stability boundaries (paper 000) and energy-shaping control (paper 002)
of lower-limb exoskeletons, as a reproducible Snakemake pipeline."""

__version__ = "0.1.0"
