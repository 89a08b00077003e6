"""Shared fixtures: the paper run's tables, chain parameters, the CasADi chain, the Pinocchio model."""
from pathlib import Path

import numpy as np
import pytest
import yaml
from exobalance.core import codegen, tables
from exobalance.mina import chain, model, pinocchio_model
from exobalance.mina import workspace as ws

REPO = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())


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
