"""Paper 002's biped: M, C, N from one symbolic derivation, checked independently (finite differences
of positions and energies, skew symmetry, energy balance along a simulated phase), impacts, relabelling."""
import casadi as ca
import numpy as np
import pytest
from conftest import REPO, SEED_Q, SEED_QD
from exobalance.core.tables import load_table
from exobalance.shaping import biped, walking
from exobalance.shaping.control import B, Shaping
from scipy.integrate import solve_ivp

TABLES = REPO / "config" / "tables" / "energy_shaping"
RNG = np.random.default_rng(2018)


@pytest.fixture(scope="module")
def model():
    body = load_table(TABLES / "table2_biped_body.csv", "es_biped_body")
    return biped.Biped(biped.BipedParameters.from_table(body, 9.81))


@pytest.fixture(scope="module")
def impedance():
    return biped.Impedance.from_table(load_table(TABLES / "table2_human_impedance.csv", "es_human_impedance"))


def random_states(n):
    for _ in range(n):
        q = np.r_[RNG.uniform(-0.3, 0.3, 2), RNG.uniform(-0.6, 0.6, 6)]
        yield q, RNG.uniform(-3, 3, 8)


def test_total_mass_and_conventions(model):
    """60.75 kg (docs/energy_shaping.md); the seed post-heel-strike state in our conventions has the
    trailing toe on the slope, the trailing heel just above it and the hip at a walking height."""
    assert model.params.total_mass == pytest.approx(60.75)
    pts = model.points(SEED_Q, "heel")
    assert model.height(pts["swing_toe"], SEED_Q[:2]) == pytest.approx(0.0, abs=1e-4)
    assert 0 < model.height(pts["swing_heel"], SEED_Q[:2]) < 1e-3
    assert 0.85 < model.height(pts["hip"], SEED_Q[:2]) < 0.92
    assert pts["swing_toe"][0] > pts["heel"][0]  # trailing foot behind: the walker progresses in -x


def test_flat_foot_lies_on_the_slope(model):
    q = np.r_[0, 0, model.params.slope, RNG.uniform(-0.5, 0.5, 5)]
    pts = model.points(q, "heel")
    assert model.height(pts["toe"], q[:2]) == pytest.approx(0.0, abs=1e-15)
    assert np.linalg.norm(pts["toe"] - pts["heel"]) == pytest.approx(model.params.foot_length)


def test_kinetic_energy_equals_the_sum_over_segments_by_finite_differences(model):
    """1/2 qd' M qd against sum 1/2 m |dp/dt|^2 + 1/2 I (d alpha/dt)^2 with the positions and angles
    differentiated numerically (central differences), in both charts."""
    p = model.params
    masses = {"foot_com": p.foot_mass, "shank_com": p.shank_mass, "thigh_com": p.thigh_mass, "hip": p.hip_mass,
              "swing_thigh_com": p.thigh_mass, "swing_shank_com": p.shank_mass, "swing_foot_com": p.foot_mass}
    inertias = [p.shank_inertia, p.thigh_inertia, p.thigh_inertia, p.shank_inertia]
    h = 1e-6
    for chart in biped.CHARTS:
        for q, qd in random_states(20):
            plus, minus = model.points(q + h * qd, chart), model.points(q - h * qd, chart)
            angles_plus = biped.absolute_angles(q + h * qd)[1:5]
            angles_minus = biped.absolute_angles(q - h * qd)[1:5]
            kinetic = sum(0.5 * m * np.sum(((plus[k] - minus[k]) / (2 * h)) ** 2) for k, m in masses.items())
            kinetic += sum(0.5 * i * ((a - b) / (2 * h)) ** 2 for i, a, b in zip(inertias, angles_plus, angles_minus))
            assert 0.5 * qd @ model.mass_matrix(q, chart) @ qd == pytest.approx(kinetic, rel=1e-7)


def test_gravity_vector_is_the_gradient_of_the_potential_energy(model):
    h = 1e-6
    for chart in biped.CHARTS:
        for q, _ in random_states(20):
            zero = np.zeros(8)
            numeric = [(model.functions[chart]["energy"](q + h * e, zero)[1]
                        - model.functions[chart]["energy"](q - h * e, zero)[1]) / (2 * h) for e in np.eye(8)]
            np.testing.assert_allclose(model.gravity_vector(q, chart), np.ravel(numeric), rtol=1e-7, atol=1e-6)


def test_mass_matrix_rate_minus_twice_coriolis_is_skew_symmetric(model):
    for chart in biped.CHARTS:
        for q, qd in random_states(20):
            mdot = np.asarray(model.functions[chart]["mass_matrix_rate"](q, qd))
            c = np.asarray(model.functions[chart]["coriolis"](q, qd))
            s = mdot - 2 * c
            assert np.abs(s + s.T).max() <= 1e-8 * np.abs(mdot).max()
            assert np.abs(s).max() > 1e-3  # not trivially zero


def test_energy_balance_along_a_simulated_phase(model, impedance):
    """H(t) - H(0) = integral of qd' tau (human and exoskeleton torques) along the heel-contact phase
    from the REFERENCE state, to 1e-8 of the energy exchanged; the contact does no work."""
    for shaping in (Shaping(), Shaping(1.0, 0.9), Shaping(1.2, 1.2)):
        walker = walking.Walker(model, impedance, shaping)
        function = walker.closed_loop["heel"]

        def rhs(_t, y):
            xdot, _, human, exo = function(y[:16], shaping.kappa, shaping.mu)
            power = float(y[8:16] @ (B @ (np.asarray(human) + np.asarray(exo)).ravel()))
            return np.r_[np.asarray(xdot).ravel(), power]

        sol = solve_ivp(rhs, (0, 0.1), np.r_[SEED_Q, SEED_QD, 0.0], method="DOP853", rtol=1e-12, atol=1e-12)
        end = sol.y[:, -1]
        change = model.energy(end[:8], end[8:16], "heel") - model.energy(SEED_Q, SEED_QD, "heel")
        assert change == pytest.approx(end[16], abs=1e-8 * max(1.0, abs(end[16])))
        assert abs(end[16]) > 1.0  # energy was exchanged


def test_contact_force_is_the_whole_body_momentum_change(model, impedance):
    """Ground force = m (a_com - g), with a_com differentiated numerically along the flat-foot dynamics."""
    walker = walking.Walker(model, impedance, Shaping(1.0, 0.9))
    q = np.r_[0, 0, model.params.slope, 0.1, -0.1, 0.4, 0.1, -0.2]
    qd = np.r_[0, 0, 0, 1.0, -0.5, -1.0, 2.0, 0.5]
    ev = walker.evaluate(q, qd, walking.FLAT)
    h = 1e-6
    _, v_plus = model.com(q + h * qd, qd + h * ev["xdot"][8:], "heel")
    _, v_minus = model.com(q - h * qd, qd - h * ev["xdot"][8:], "heel")
    acceleration = (v_plus - v_minus) / (2 * h)
    force = -ev["multipliers"][:2]
    np.testing.assert_allclose(force, model.params.total_mass * (acceleration - [0, -9.81]), rtol=1e-6, atol=1e-5)


def test_impacts_stop_the_contact_point_and_lose_energy(model):
    q, qd = SEED_Q.copy(), SEED_QD.copy()
    qd[0:2] = [0.3, -0.2]  # heel moving into the ground before the impact
    jac = model.point_jacobian(q, "heel", "heel")
    after, impulse = model.impact(model.mass_matrix(q, "heel"), jac, qd)
    assert np.abs(jac @ after).max() < 1e-12
    assert model.energy(q, after, "heel") < model.energy(q, qd, "heel")
    foot_slap, _ = model.impact(model.mass_matrix(q, "heel"), np.eye(8)[:3], SEED_QD)
    assert np.abs(foot_slap[:3]).max() < 1e-12


def test_relabelling_keeps_every_point_and_velocity(model):
    """After swapping the legs the same body is in the same place (translated to the new heel)."""
    for q, qd in random_states(10):
        pts = model.points(q, "toe")
        new_q, new_qd = model.relabel(q, qd, "toe")
        new_pts = model.points(new_q, "heel")
        shift = pts["swing_heel"]
        swaps = {"heel": "swing_heel", "toe": "swing_toe", "ankle": "swing_ankle", "knee": "swing_knee",
                 "hip": "hip", "swing_knee": "knee", "swing_ankle": "ankle", "swing_heel": "heel", "swing_toe": "toe"}
        for new, old in swaps.items():
            np.testing.assert_allclose(new_pts[new], pts[old] - shift, atol=1e-12)
        old_com, old_vcom = model.com(q, qd, "toe")
        new_com, new_vcom = model.com(new_q, new_qd, "heel")
        np.testing.assert_allclose(new_com, old_com - shift, atol=1e-12)
        # the old swing heel's velocity becomes the new root's velocity; everything else moves as before
        np.testing.assert_allclose(new_vcom, old_vcom, atol=1e-12)
        assert model.energy(new_q, new_qd, "heel") == pytest.approx(
            model.energy(q, qd, "toe") - model.params.total_mass * 9.81 * shift[1], rel=1e-12)


def test_contact_multipliers_are_eq_13(model, impedance):
    """lambda = W (Adot qd - A M^-1 C qd - A M^-1 N) + W A M^-1 tau with W = (A M^-1 A')^-1 and
    Adot = 0 (paper 002 eq. 13), against the multipliers of the simulated constrained dynamics."""
    walker = walking.Walker(model, impedance, Shaping(1.2, 0.9))
    for phase in walking.PHASES:
        for q, qd in random_states(3):
            qd[:phase.n_constraints] = 0.0
            ev = walker.evaluate(q, qd, phase)
            mass = model.mass_matrix(q, phase.chart)
            a = np.eye(8)[:phase.n_constraints]
            m_inv = np.linalg.inv(mass)
            w = np.linalg.inv(a @ m_inv @ a.T)
            tau = B @ (ev["human"] + ev["exo"])
            expected = w @ (-a @ m_inv @ model.bias(q, qd, phase.chart)) + w @ a @ m_inv @ tau
            np.testing.assert_allclose(ev["multipliers"], expected, rtol=1e-7, atol=1e-6)
            assert np.abs(ev["xdot"][8:8 + phase.n_constraints]).max() == 0.0  # A qdd = 0


def test_the_ode_solvers_state_rate_is_casadis_own_evaluation_of_the_closed_loop(model, impedance):
    """The compiled closed loop, and its state rate through the function buffer, give CasADi's own
    (virtual machine) evaluation of the symbolic closed loop bit for bit; each call a new array."""
    shaping = Shaping(1.2, 0.9)
    walker = walking.Walker(model, impedance, shaping)
    for phase in walking.PHASES:
        symbolic = walking.closed_loop_function(model, impedance, phase)
        rhs = walker._rhs(phase)
        for q, qd in random_states(3):
            x = np.r_[q, qd]
            expected = [np.asarray(v).ravel() for v in symbolic(x, shaping.kappa, shaping.mu)]
            compiled = [np.asarray(v).ravel() for v in walker.closed_loop[phase.name](x, shaping.kappa, shaping.mu)]
            for a, b in zip(compiled, expected):
                np.testing.assert_array_equal(a, b)
            first = rhs(0.0, x)
            second = rhs(0.0, -x)
            np.testing.assert_array_equal(first, expected[0])  # not overwritten by the second call
            assert np.abs(second - first).max() > 0.0


def test_a_buffered_call_needs_one_dense_output():
    x = ca.SX.sym("x", 2)
    with pytest.raises(ValueError, match="one dense output"):
        walking.BufferedCall(ca.Function("two", [x], [x, x]))
    with pytest.raises(ValueError, match="one dense output"):
        walking.BufferedCall(ca.Function("sparse", [x], [ca.SX(2, 1)]))
