"""Stage actuator: gear ratio fit, LLA limits in DH joint space, Figure 3 (paper 000 eqs. 1-13)."""
from exobalance.core import figures, stage
from exobalance.mina import actuator, model


def main(smk):
    tables = stage.load_inputs(smk)
    data = tables["gear_ratio_data"]
    fit, lla = actuator.fit_table(data, tables["lla_actuator"].iloc[0], smk.params.degree,
                                  str(smk.input.gear_ratio_data))
    joints = actuator.dh_joints(tables["dh_joint_map"], tables["lla_joint_map"], tables["passive_torque"])
    bounds = model.dh_joint_bounds(model.combined_ranges(tables["joint_ranges"]), tables["dh_joint_map"])
    limits = actuator.joint_limit_samples(joints, lla, bounds, smk.params.limit_samples)
    fig = figures.actuator_limits(lla, smk.params.figure_angles_rad, data["output_angle_rad"], data["gear_ratio"])
    stage.write_outputs(smk, tables={"fit": fit, "limits": limits}, figures={"figure": fig})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
