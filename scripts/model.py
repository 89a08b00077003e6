"""Stage model: equivalent DH model, DH joint bounds, summary and URDF (paper 000 Table 2-3, eq. 7)."""
from exobalance.core import stage
from exobalance.mina import chain, model, pinocchio_model


def main(smk):
    tables = stage.load_inputs(smk)
    params, equivalent, bounds = model.build_parameters(tables, smk.params.fixed_joint_1_deg,
                                                        smk.params.gravity_mps2)
    foot = tables["foot_and_gait"].iloc[0]
    points = pinocchio_model.foot_points(foot["heel_length_a_m"], foot["toe_length_b_m"], params.lengths[0])
    pinocchio_model.write_urdf(params, smk.output.urdf, points)
    stage.write_outputs(smk, tables={"equivalent": equivalent, "bounds": bounds,
                                     "summary": chain.upright_summary(params, tables["dh_joint_map"])})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
