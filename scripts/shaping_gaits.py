"""Stage shaping_gaits: the periodic gait of paper 002's biped for every shaping case (Table 3's rows)."""
import functools

import numpy as np
import pandas as pd
from exobalance.core import stage
from exobalance.shaping import biped, gaits, walking
from exobalance.shaping.control import Shaping


def main(smk):
    tables = stage.load_inputs(smk)
    p = smk.params
    params = biped.BipedParameters.from_table(tables["es_biped_body"], p.gravity_mps2)
    make_walker = functools.partial(gaits.make_walker, params, biped.Impedance.from_table(tables["es_human_impedance"]),
                                    walking.SimulationOptions(**p.simulation))
    solver = gaits.FixedPointSolver(make_walker, gaits.FixedPointOptions(**p.fixed_point), workers=smk.threads)
    cases = [Shaping(float(c["kappa"]), float(c["mu"])) for c in p.cases]
    seed = np.concatenate([p.seed_state["q"], p.seed_state["qd"]])[gaits.REDUCED]
    results = gaits.solve_cases(solver, cases, seed)
    strategies = [c["strategy"] for c in p.cases]
    rows = pd.DataFrame([gaits.summary_row(g, solver.walker, s) for g, s in zip(results, strategies)])
    orbits = pd.concat([gaits.orbit_frame(g, s) for g, s in zip(results, strategies) if g.converged],
                       ignore_index=True)
    stage.write_outputs(smk, tables={"gaits": rows, "orbits": orbits})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
