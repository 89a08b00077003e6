"""Stage model: equivalent DH model, DH joint bounds, summary and URDF (paper 000 Table 2-3, eq. 7)."""
from exobalance import chain, model, pinocchio_model, provenance, stage


def main(smk):
    tables = stage.load_inputs(smk)
    params, equivalent, bounds = model.build_parameters(tables, smk.params.fixed_joint_1_deg,
                                                        smk.params.gravity_mps2)
    foot = tables["foot_and_gait"].iloc[0]
    points = pinocchio_model.foot_points(foot["heel_length_a_m"], foot["toe_length_b_m"], params.lengths[0])
    prov = provenance.job_provenance(smk, "model")
    provenance.write_table(equivalent, smk.output.equivalent, prov)
    provenance.write_table(bounds, smk.output.bounds, prov)
    provenance.write_table(chain.upright_summary(params, tables["dh_joint_map"]), smk.output.summary, prov)
    pinocchio_model.write_urdf(params, smk.output.urdf, points)
    provenance.write_manifest(smk.output.manifest, smk.output)


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
