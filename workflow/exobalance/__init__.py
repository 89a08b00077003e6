"""exobalance: balance stability boundaries (paper 000) and energy-shaping control (paper 002)
of lower-limb exoskeletons, as a reproducible Snakemake pipeline."""
import os

# IPOPT's linear algebra (CasADi's OpenBLAS, loaded with the IPOPT plugin) would start a thread per
# core in every process; with one solver process per core they contend (docs/measurements.md, Adopted)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
