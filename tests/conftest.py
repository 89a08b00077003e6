"""Shared fixtures: the paper run's tables, chain parameters, the CasADi chain, the Pinocchio model, a
small BSB NLP; and the constants several test modules use."""
from pathlib import Path

import numpy as np
import pytest
import yaml
from exobalance import bsb
from exobalance.bsb import check as bsb_check
from exobalance.core import codegen, tables
from exobalance.mina import actuator, chain, model, pinocchio_model
from exobalance.mina import workspace as ws

REPO = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
TOLERANCES = bsb_check.Tolerances(actuator_fraction=0.01, angle_rad=1e-3, force_N=1.0, moment_Nm=1.0,
                                  length_m=1e-3, rate=1e-3)
SMALL = bsb.Mesh(horizon=1.5, intervals=4, points_per_interval=3, grading=1.5)


@pytest.fixture(scope="session")
def robot(paper_tables, planar_chain, foot):
    """The paper's robot with the LLA actuator and a friction coefficient of 0.8."""
    geometry = ws.ContactGeometry.from_table(foot, 90.0)
    _, lla = actuator.fit_table(paper_tables["gear_ratio_data"], paper_tables["lla_actuator"].iloc[0], 3, "shipped")
    joints = actuator.dh_joints(paper_tables["dh_joint_map"], paper_tables["lla_joint_map"],
                                paper_tables["passive_torque"])
    limits = bsb.ContactLimits(0.8, geometry.heel_a, geometry.toe_b, geometry.patch_c)
    return bsb.Robot(planar_chain, joints, lla, geometry, limits)


def make_solver(robot, mode: str, mesh, options: dict | None = None, *, margins=None, retry_margins=None,
                assembly: str = "compiled", linear_solver=None, limit_scales=None) -> bsb.Solver:
    """IPOPT on the NLP of `mode` on `mesh` (MUMPS unless `linear_solver` is given)."""
    transcription = bsb.Transcription(bsb.ModeConstraints(robot, mode, limit_scales), mesh, margins, retry_margins,
                                      assembly)
    return bsb.Solver(transcription, linear_solver, options)


@pytest.fixture(scope="session")
def parts(robot, planar_chain, params):
    """(geometry, IPOPT on the single contact NLP on SMALL, the Pinocchio model with the foot points,
    contact)."""
    geometry = robot.geometry
    points = pinocchio_model.foot_points(geometry.heel_a, geometry.toe_b, params.lengths[0], geometry.patch_c)
    pin_model = pinocchio_model.build_model(params, points)
    contact = ws.ContactKinematics(planar_chain, geometry, "single")
    return geometry, make_solver(robot, "single", SMALL), pin_model, contact


# the biped's seed state of docs/energy_shaping.md
SEED_Q = np.array([0, 0, -0.25481, 0.25019, -0.16032, 0.49991, -0.03509, -0.2025])
SEED_QD = np.array([0, 0, -15.09921, 18.83342, -3.058, 0.56038, -0.40946, -0.5144])


def upright_near(planar_chain, contact, point):
    """A reaching configuration of COM `point` near the upright stance."""
    reach = ws.COMReach(planar_chain, contact)
    q = reach.solve(np.asarray(point), np.deg2rad([[0.0], [5.0], [-95.0], [-85.0], [-5.0], [0.0]]))
    assert q is not None
    return q


def pytest_sessionstart(session):
    """Most tests build compiled NLPs: without a working C compiler, say so once, first."""
    try:
        codegen.check_compiler()
    except (codegen.CompilerError, codegen.CacheError) as err:
        pytest.exit(f"the tests need a C compiler and a private build cache: {err}", returncode=2)


def table_path(name: str) -> Path:
    return REPO / CONFIG["tables"][name]


@pytest.fixture(scope="session")
def paper_tables():
    return {name: tables.load_table(table_path(name), name) for name in CONFIG["tables"]}


@pytest.fixture(scope="session")
def built(paper_tables):
    """(ChainParameters, equivalent links, DH bounds) of the paper run."""
    return model.build_parameters(paper_tables, CONFIG["model"]["fixed_joint_1_deg"],
                                  CONFIG["physics"]["gravity_mps2"])


@pytest.fixture(scope="session")
def params(built):
    return built[0]


@pytest.fixture(scope="session")
def planar_chain(params):
    return chain.PlanarChain(params)


@pytest.fixture(scope="session")
def foot(paper_tables):
    return paper_tables["foot_and_gait"].iloc[0]


@pytest.fixture(scope="session")
def points(params, foot):
    return pinocchio_model.foot_points(foot["heel_length_a_m"], foot["toe_length_b_m"], params.lengths[0])


@pytest.fixture(scope="session")
def pin_model(params, points):
    return pinocchio_model.build_model(params, points)


def toe_off_pose(planar_chain, params, geometry, heel_up):
    """The leading leg as at the reference gait's toe-off, the trailing foot pitched heel-up about its
    pinned metatarsal point."""
    for Q in ws.close_double_loop(planar_chain, geometry, np.deg2rad([[0.0], [8.0], [-98.0]]), np.array([heel_up])):
        q = Q[:, 0]
        if np.all(np.isfinite(q)) and np.all(q >= params.lower) and np.all(q <= params.upper):
            return q
    raise AssertionError("no toe-off pose within the joint limits")
