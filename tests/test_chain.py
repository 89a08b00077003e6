"""The CasADi chain against Pinocchio (RNEA, centerOfMass, frame placements) and hand-derived cases."""
import numpy as np
import pinocchio as pin
import pytest
from exobalance.mina import pinocchio_model as pm

N_STATES = 250
RTOL = 1e-9


def _close(ours, ref, what):
    ours, ref = np.asarray(ours, float).ravel(), np.asarray(ref, float).ravel()
    scale = max(1.0, np.abs(ref).max())
    assert np.abs(ours - ref).max() <= RTOL * scale, f"{what}: {ours} vs {ref}"


@pytest.fixture(scope="module")
def states(params):
    """Random states over (and 10 % beyond) the DH ranges, with large rates and accelerations."""
    rng = np.random.default_rng(20181015)
    span = params.upper - params.lower
    q = rng.uniform(params.lower - 0.1 * span, params.upper + 0.1 * span, (N_STATES, 6))
    return q, rng.normal(0, 3, (N_STATES, 6)), rng.normal(0, 30, (N_STATES, 6))


def test_inverse_dynamics_and_ground_wrench_match_pinocchio_rnea(planar_chain, pin_model, states):
    data = pin_model.createData()
    for q, qd, qdd in zip(*states):
        tau_ref = pin.rnea(pin_model, data, pm.full_configuration(q), pm.full_velocity(qd), pm.full_velocity(qdd))
        tau, wrench = planar_chain.inverse_dynamics(q, qd, qdd, np.zeros(2), np.zeros(2), 0.0)
        _close(tau, tau_ref[3:], "joint torques")
        _close(wrench, tau_ref[:3], "ground wrench (planar root joint torque)")


def test_external_wrench_on_trailing_foot_matches_pinocchio(planar_chain, pin_model, states, points):
    """An external force at the left toe and a moment on the left foot (as in double contact)
    enter the torques and the ground wrench."""
    data = pin_model.createData()
    toe_frame = pin_model.getFrameId("left_toe")
    local_toe = points["left_toe"][1]
    rng = np.random.default_rng(7)
    for q, qd, qdd in list(zip(*states))[:60]:
        force, moment = rng.normal(0, 300, 2), rng.normal(0, 50)
        qf = pm.full_configuration(q)
        pin.framesForwardKinematics(pin_model, data, qf)
        placement = data.oMf[toe_frame]
        # the world-frame force at the toe, expressed in the parent joint's frame for RNEA
        joint = pin_model.frames[toe_frame].parentJoint
        f_world = pin.Force(np.array([force[0], force[1], 0.0]), np.array([0.0, 0.0, moment]))
        at_toe = pin.SE3(np.eye(3), placement.translation)
        f_joint = data.oMi[joint].actInv(at_toe.act(f_world))
        fext = [pin.Force.Zero() for _ in range(pin_model.njoints)]
        fext[joint] = f_joint
        tau_ref = pin.rnea(pin_model, data, qf, pm.full_velocity(qd), pm.full_velocity(qdd), fext)
        tau, wrench = planar_chain.inverse_dynamics(q, qd, qdd, force, local_toe, moment)
        _close(tau, tau_ref[3:], "joint torques with external force")
        _close(wrench, tau_ref[:3], "ground wrench with external force")


def test_com_matches_pinocchio(planar_chain, pin_model, states):
    data = pin_model.createData()
    for q, qd, _ in zip(*states):
        com = pin.centerOfMass(pin_model, data, pm.full_configuration(q), pm.full_velocity(qd))
        _close(planar_chain.com(q), com[:2], "COM")
        _close(planar_chain.com_velocity(q, qd), data.vcom[0][:2], "COM velocity")


def test_frames_match_pinocchio_placements(planar_chain, pin_model, states, points):
    data = pin_model.createData()
    for q in states[0]:
        pin.framesForwardKinematics(pin_model, data, pm.full_configuration(q))
        positions, angles = (np.asarray(x) for x in planar_chain.frames(q))
        for k in range(1, 8):
            placement = data.oMf[pin_model.getFrameId(f"link{k}_end")]
            _close(positions[:, k - 1], placement.translation[:2], f"frame {k} position")
            rot = placement.rotation
            _close([np.cos(angles[0, k - 1]), np.sin(angles[0, k - 1])], rot[:2, 0], f"frame {k} x axis")
        for name in ("left_toe", "left_heel", "left_sole"):
            _close(planar_chain.point(q, points[name][1]), data.oMf[pin_model.getFrameId(name)].translation[:2], name)


def test_upright_pose_by_hand(planar_chain, params, paper_tables):
    """Upright standing (all anatomical angles 0): links 1-3 up, link 4 forward, links 5-7 down."""
    from exobalance.mina.model import anatomical_to_dh
    zero = {f"{s}_{j}": 0.0 for s in ("right", "left") for j in ("ankle", "knee", "hip")}
    q = anatomical_to_dh(zero, paper_tables["dh_joint_map"])
    np.testing.assert_allclose(np.rad2deg(q), [0, 0, -90, -90, 0, 0], atol=1e-12)
    L, r, m = params.lengths, params.coms, params.masses
    up, fwd, down = np.array([0, 1.0]), np.array([1.0, 0]), np.array([0, -1.0])
    x_axes = [up, up, up, fwd, down, down, down]
    y_axes = [np.array([-a[1], a[0]]) for a in x_axes]  # x rotated by +90 deg
    ends, p = [], np.zeros(2)
    for i in range(7):
        p = p + L[i] * x_axes[i]
        ends.append(p)
    com = sum(m[i] * (ends[i] + r[i, 0] * x_axes[i] + r[i, 1] * y_axes[i]) for i in range(7)) / m.sum()
    _close(planar_chain.com(q), com, "upright COM")
    assert np.asarray(planar_chain.frames(q)[0])[1, 2] == pytest.approx(0.087 + 0.422 + 0.424)
    assert com == pytest.approx([-0.016, 0.999], abs=1e-3)  # docs/model.md: (-0.0165, 0.9991) m


def test_static_vertical_reaction_is_the_weight(planar_chain, params, states):
    """At rest the ground carries the weight, 1,124.9 N in the paper, in every pose."""
    for q in states[0][:50]:
        fx, fy, mz = planar_chain.static_wrench(q)
        assert fx == pytest.approx(0.0, abs=1e-9)
        assert fy == pytest.approx(params.total_mass * params.gravity, rel=1e-12)
        assert fy == pytest.approx(1124.9, abs=0.05)
        com = np.asarray(planar_chain.com(q)).ravel()
        assert mz / fy == pytest.approx(com[0], abs=1e-12)  # centre of pressure under the COM


def test_com_velocity_matches_finite_differences(planar_chain, states):
    for q, qd, _ in list(zip(*states))[:20]:
        h = 1e-6
        fd = (np.asarray(planar_chain.com(q + h * qd)) - np.asarray(planar_chain.com(q - h * qd))) / (2 * h)
        np.testing.assert_allclose(np.asarray(planar_chain.com_velocity(q, qd)), fd, atol=1e-7)


def test_power_balance(planar_chain, params, states):
    """d(kinetic + potential energy)/dt = tau . qd for the free chain (no external force)."""
    for q, qd, qdd in list(zip(*states))[:20]:
        def energy(qq, vv):
            c = np.asarray(planar_chain.masses(qq))
            h = 1e-6
            v = (np.asarray(planar_chain.masses(qq + h * vv)) - np.asarray(planar_chain.masses(qq - h * vv))) / (2 * h)
            return 0.5 * (params.masses * (v ** 2).sum(axis=0)).sum() + params.gravity * (params.masses * c[1]).sum()
        dt = 1e-4
        dE = (energy(q + dt * qd + 0.5 * dt ** 2 * qdd, qd + dt * qdd)
              - energy(q - dt * qd + 0.5 * dt ** 2 * qdd, qd - dt * qdd)) / (2 * dt)
        tau, _ = planar_chain.inverse_dynamics(q, qd, qdd, np.zeros(2), np.zeros(2), 0.0)
        assert float(np.dot(np.asarray(tau).ravel(), qd)) == pytest.approx(dE, rel=1e-4, abs=1e-3)


def test_urdf_round_trip(tmp_path, params, pin_model, points, states):
    path = tmp_path / "chain.urdf"
    pm.write_urdf(params, path, points)
    loaded = pm.load_urdf(path, params.gravity)
    assert loaded.nq == pin_model.nq and loaded.nv == pin_model.nv
    masses = sorted(i.mass for i in loaded.inertias if i.mass > 0)
    assert masses == pytest.approx(sorted(params.masses), abs=1e-12)
    assert sum(i.mass for i in loaded.inertias) == pytest.approx(params.total_mass, abs=1e-12)
    np.testing.assert_allclose(loaded.lowerPositionLimit[4:], params.lower)
    d_ref, d_loaded = pin_model.createData(), loaded.createData()
    for q, qd, qdd in list(zip(*states))[:50]:
        qf = pm.full_configuration(q)
        _close(pin.centerOfMass(loaded, d_loaded, qf), pin.centerOfMass(pin_model, d_ref, qf), "URDF COM")
        pin.framesForwardKinematics(loaded, d_loaded, qf)
        pin.framesForwardKinematics(pin_model, d_ref, qf)
        for name in points:
            _close(d_loaded.oMf[loaded.getFrameId(name)].translation,
                   d_ref.oMf[pin_model.getFrameId(name)].translation, f"URDF {name}")
        _close(pin.rnea(loaded, d_loaded, qf, pm.full_velocity(qd), pm.full_velocity(qdd)),
               pin.rnea(pin_model, d_ref, qf, pm.full_velocity(qd), pm.full_velocity(qdd)), "URDF RNEA")


def test_right_foot_points_are_on_the_ground(planar_chain, pin_model, points, states, foot):
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, pm.full_configuration(states[0][0]))
    toe = data.oMf[pin_model.getFrameId("right_toe")].translation
    heel = data.oMf[pin_model.getFrameId("right_heel")].translation
    np.testing.assert_allclose(toe[:2], [foot["toe_length_b_m"], 0.0], atol=1e-15)
    np.testing.assert_allclose(heel[:2], [-foot["heel_length_a_m"], 0.0], atol=1e-15)
