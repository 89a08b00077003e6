"""Stage gait: one step's joint and COM trajectories (generated or measured), checks, Figures 9-10."""
import pandas as pd
from exobalance.core import figures, stage
from exobalance.mina import gait, workspace


def main(smk):
    tables = stage.load_inputs(smk)
    p = smk.params
    planar, geometry = workspace.chain_and_geometry(tables, p.fixed_joint_1_deg, p.gravity_mps2, p.max_heel_up_deg)
    foot = tables["foot_and_gait"].iloc[0]
    joints = gait.JointMap(tables["dh_joint_map"])
    if p.source == "measured":
        trajectories = gait.from_measured(tables["measured_gait"], joints)
    else:
        spec = gait.GaitSpec.from_tables(foot, tables["gait_waypoints"], p.toe_off_plantarflexion_deg,
                                         p.trunk_lean_deg, p.samples_per_second, p.rest_at_phase_boundaries)
        trajectories = gait.generate(planar, joints, spec, geometry)
    com = gait.com_trajectory(planar, trajectories, geometry)
    contacts = {mode: workspace.ContactKinematics(planar, geometry, mode) for mode in workspace.MODES}
    ws = {f"{mode}_{kind}": pd.read_parquet(smk.input[f"{mode}_{kind}"])
          for mode in workspace.MODES for kind in ("cloud", "xrange", "grid")}
    duration = float(foot["swing_duration_s"] + foot["transfer_duration_s"])
    checks = gait.checks(planar, trajectories, com, contacts, geometry, duration)
    stage.write_outputs(smk, tables={"joints": trajectories, "com": com, "checks": checks},
                        figures={"fig09": figures.workspaces(ws, com, geometry),
                                 "fig10": figures.joint_trajectories(trajectories, joints.names)})


if __name__ == "__main__":
    stage.run(main, snakemake)  # noqa: F821 (injected by Snakemake)
