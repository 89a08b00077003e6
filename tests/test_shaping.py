"""Energy shaping (paper 002 eqs. 15-43) and the periodic gait: the printed law against its reduced
form, the kappa = 1 limit, matching, the closed loop against the desired dynamics (17), and a
converged fixed point of the Poincare map."""
import functools

import casadi as ca
import numpy as np
import pandas as pd
import pytest
from conftest import REPO
from exobalance.core.tables import load_table
from exobalance.shaping import biped, gaits, walking
from exobalance.shaping import control as shaping
from exobalance.shaping import tables as shaping_tables
from exobalance.shaping.control import B, Shaping
from conftest import SEED_Q, SEED_QD

TABLES = REPO / "config" / "tables" / "energy_shaping"
CASES = [Shaping(1.0, 1.1), Shaping(1.0, 0.9), Shaping(2.0, 1.0), Shaping(1.2, 1.0), Shaping(0.8, 1.0),
         Shaping(0.0, 1.0), Shaping(1.2, 1.2), Shaping(0.85, 0.85)]
RNG = np.random.default_rng(42)


@pytest.fixture(scope="module")
def params():
    return biped.BipedParameters.from_table(load_table(TABLES / "table2_biped_body.csv", "es_biped_body"), 9.81)


@pytest.fixture(scope="module")
def impedance():
    return biped.Impedance.from_table(load_table(TABLES / "table2_human_impedance.csv", "es_human_impedance"))


@pytest.fixture(scope="module")
def model(params):
    return biped.Biped(params)


def terms(model, phase, q, qd):
    mass = model.mass_matrix(q, phase.chart)
    gravity = model.gravity_vector(q, phase.chart)
    return mass, model.bias(q, qd, phase.chart) - gravity, gravity


def states(n):
    for _ in range(n):
        yield np.r_[0, 0, RNG.uniform(-0.4, 0.4, 6)], np.r_[0, 0, RNG.uniform(-3, 3, 6)]


def numeric(f, model, phase, q, qd, case):
    mass, cqd, gravity = terms(model, phase, q, qd)
    return np.asarray(f(ca.DM(mass), ca.DM(cqd), ca.DM(gravity), model.joint_rotational_inertia,
                        phase.n_constraints, case.kappa, case.mu)).ravel()


def test_printed_law_equals_the_reduced_form_used_in_simulation(model):
    for phase in walking.PHASES:
        for case in CASES:
            for q, qd in states(3):
                printed = numeric(shaping.control_law, model, phase, q, qd, case)
                reduced = numeric(shaping.exoskeleton_torque, model, phase, q, qd, case)
                np.testing.assert_allclose(printed, reduced, rtol=1e-6, atol=1e-6 * np.abs(reduced).max())


def test_with_kappa_one_the_law_is_weight_support(model):
    """kappa = 1: u = (1 - mu) N for the actuated rows (eq. 47's form), in every phase."""
    for phase in walking.PHASES:
        for mu in (1.1, 0.9, 0.5):
            for q, qd in states(3):
                gravity = model.gravity_vector(q, phase.chart)
                u = numeric(shaping.control_law, model, phase, q, qd, Shaping(1.0, mu))
                np.testing.assert_allclose(u, (1 - mu) * gravity[3:], rtol=1e-8, atol=1e-8)


def test_passive_case_applies_no_torque(model):
    for phase in walking.PHASES:
        q, qd = next(states(1))
        assert np.abs(numeric(shaping.control_law, model, phase, q, qd, Shaping())).max() < 1e-8


def test_matching_conditions_hold(model):
    """Eqs. 20-22 with an orthonormal left annihilator of B_lambda, relative to their terms: zero to
    the rounding of the solves with M and M~ (machine precision x both condition numbers; M's is ~5e5
    because of the light foot). A law that broke matching would leave residuals of order one."""
    for phase in walking.PHASES:
        for case in CASES:
            for q, qd in states(3):
                mass, cqd, gravity = terms(model, phase, q, qd)
                diag = shaping.diagnostics(mass, cqd, gravity, model.joint_rotational_inertia, phase.n_constraints,
                                           case)
                shaped_mass = np.asarray(shaping.shaped_terms(ca.DM(mass), ca.DM(gravity), model.joint_rotational_inertia,
                                                              case.kappa, case.mu)[0])
                assert diag.matching_residual < 1e-16 * np.linalg.cond(mass) * np.linalg.cond(shaped_mass)


def test_annihilator_annihilates():
    b_l = RNG.normal(size=(8, 5))
    perp = shaping.left_annihilator(b_l)
    assert perp.shape == (3, 8) and np.abs(perp @ b_l).max() < 1e-12 and np.linalg.matrix_rank(perp) == 3


def test_closed_loop_is_the_desired_constrained_dynamics(model, impedance):
    """Plant + eq. 41 gives the accelerations of eq. 17, M~_l qdd + C~_l qd + N~_l = B~_l v, solved
    here independently in full coordinates (least squares over the free accelerations)."""
    for case in CASES:
        walker = walking.Walker(model, impedance, case)
        for phase in walking.PHASES:
            q, qd = next(states(1))
            c = phase.n_constraints
            mass, cqd, gravity = terms(model, phase, q, qd)
            shaped_mass, shaped_gravity = (np.asarray(t) for t in shaping.shaped_terms(
                ca.DM(mass), ca.DM(gravity), model.joint_rotational_inertia, case.kappa, case.mu))
            a = shaping.constraint_matrix(c)
            p_shaped = np.asarray(shaping.projector(shaped_mass, a))
            shaped_b = np.zeros_like(B)
            shaped_b[c:] = shaped_mass[c:, c:] @ np.linalg.solve(mass[c:, c:], B[c:])  # eq. 39
            v = impedance.torque(q, qd)
            rhs = p_shaped @ (shaped_b @ v) - p_shaped @ (cqd + shaped_gravity.ravel())
            desired, *_ = np.linalg.lstsq(shaped_mass[:, c:], rhs, rcond=None)
            simulated = walker.evaluate(q, qd, phase)["xdot"][8 + c:]
            np.testing.assert_allclose(simulated, desired, rtol=1e-6, atol=1e-6 * np.abs(desired).max())


def test_compensating_limb_inertia_makes_the_underactuated_shaped_inertia_indefinite(model):
    """kappa < 1 lowers the joint block by (1 - kappa) M_I while phi keeps its inertia. With heel
    contact the motion (dphi, dtheta_a) ~ (1, -1) turns the light foot about the heel and moves the
    body only by the short heel-ankle lever (l_a = 7 cm): less kinetic energy than the removed limb
    inertia, so M4~ is indefinite (a finding, README). About the toe (lever 0.2 m) and with a flat
    foot (M4~ = M_D + kappa M_I) it stays positive definite; kappa > 1 is positive definite."""
    def smallest(phase, kappa):
        mass, cqd, gravity = terms(model, phase, SEED_Q, SEED_QD)
        return shaping.diagnostics(mass, cqd, gravity, model.joint_rotational_inertia, phase.n_constraints,
                                   Shaping(kappa, 1.0)).min_free_shaped_eigenvalue
    assert smallest(walking.HEEL, 0.8) < 0 < smallest(walking.HEEL, 1.2)
    assert smallest(walking.TOE, 0.8) > 0 and smallest(walking.FLAT, 0.8) > 0


@pytest.fixture(scope="module")
def passive_gait(params, impedance):
    options = walking.SimulationOptions(rtol=1e-9, atol=1e-9, samples_per_second=200)
    make = functools.partial(gaits.make_walker, params, impedance, options)
    solver = gaits.FixedPointSolver(make, gaits.FixedPointOptions(seed_steps=2, tolerance=1e-7), workers=2)
    seed = np.r_[SEED_Q, SEED_QD][gaits.REDUCED]
    return solver, solver.solve(Shaping(), seed)


def test_passive_fixed_point_converges_and_is_stable(passive_gait):
    solver, gait = passive_gait
    assert gait.converged and gait.residual < 1e-7
    again = gaits.poincare(solver.walker, gait.z).end[gaits.REDUCED]  # independent re-evaluation
    assert np.abs(again - gait.z).max() < 1e-7
    assert np.abs(gait.eigenvalues).max() < 1.0
    assert np.abs(gait.eigenvalues).min() < 1e-3  # the map lands on the heel-strike surface
    assert set(gait.step.phase_durations_s) == {"heel", "flat", "toe"}
    assert sum(gait.step.phase_durations_s.values()) == pytest.approx(gait.step.period_s)


def test_fixed_point_is_a_heel_strike_state(passive_gait, model):
    """At z* the stance heel is on the slope at the origin and the trailing toe on the slope, leaving it."""
    solver, gait = passive_gait
    x = gaits.full_state(gait.z)
    pts = model.points(x[:8], "heel")
    assert model.height(pts["swing_toe"], x[:2]) == pytest.approx(0.0, abs=1e-9)
    assert gaits.trailing_toe_lift(solver.walker, x) > 0


def test_metabolic_cost_matches_a_hand_integral(passive_gait, params):
    _, gait = passive_gait
    orbit = gaits.orbit_frame(gait, "passive")
    cost = shaping_tables.metabolic_cost(orbit, params.total_mass, 9.81, params.leg_length).iloc[0]
    t = np.asarray(gait.step.samples.t)
    v = np.asarray(gait.step.samples.human)[:, 0]  # stance ankle
    by_hand = np.sum(0.5 * (v[1:] ** 2 + v[:-1] ** 2) * np.diff(t)) / (
        gait.step.period_s * (60.75 * 9.81 * 0.856) ** 2)
    assert cost["cost_ankle"] == pytest.approx(by_hand)
    assert cost["cost_total"] == pytest.approx(sum(cost[f"cost_{j}"] for j in shaping_tables.JOINTS))


def test_a_failed_case_is_recorded(params, impedance):
    options = walking.SimulationOptions(max_phase_s=0.05)  # no phase ends this fast
    make = functools.partial(gaits.make_walker, params, impedance, options)
    solver = gaits.FixedPointSolver(make, gaits.FixedPointOptions(seed_steps=1), workers=1)
    gait = solver.solve(Shaping(), np.r_[SEED_Q, SEED_QD][gaits.REDUCED])
    assert not gait.converged and gait.status.startswith("failure: heel phase did not end")
    assert np.isnan(gait.z).all()


def test_tables_on_hand_made_gaits():
    gaits_frame = pd.DataFrame([
        {"strategy": "passive", "kappa": 1.0, "mu": 1.0, "status": "converged", "converged": True,
         "orbitally_stable": True, "max_abs_eigenvalue": 0.5, "heel_phase_s": 0.2, "flat_phase_s": 0.2,
         "toe_phase_s": 0.1, "step_length_m": 0.4, "step_velocity_mps": 0.8, "step_period_s": 0.5},
        {"strategy": "PE", "kappa": 1.0, "mu": 0.81, "status": "converged", "converged": True,
         "orbitally_stable": True, "max_abs_eigenvalue": 0.6, "heel_phase_s": 0.2, "flat_phase_s": 0.25,
         "toe_phase_s": 0.1, "step_length_m": 0.38, "step_velocity_mps": 0.76, "step_period_s": 0.55}])
    reference = pd.DataFrame([
        {"strategy": "passive", "kappa": 1.0, "mu": 1.0, "step_length_m": 0.5, "step_velocity_mps": 1.0,
         "step_period_s": 0.5},
        {"strategy": "PE", "kappa": 1.0, "mu": 0.81, "step_length_m": 0.5, "step_velocity_mps": 0.9,
         "step_period_s": 0.5556}])
    t3 = shaping_tables.table3(gaits_frame, reference).set_index("mu")
    assert t3.loc[0.81, "step_period_s_change"] == pytest.approx(0.1)
    assert t3.loc[0.81, "step_velocity_mps_change_paper"] == pytest.approx(-0.1)
    assert t3.loc[0.81, "step_period_s_difference"] == pytest.approx(0.55 / 0.5556 - 1)
    t4 = shaping_tables.table4(gaits_frame, pd.DataFrame([{"mu": 0.81, "step_velocity_mps": 0.9,
                                                             "predicted_velocity_mps": 0.9}])).iloc[0]
    assert t4.predicted_velocity_mps == pytest.approx(0.8 * 0.9)  # v_passive sqrt(mu)
    assert t4.prediction_error == pytest.approx(0.76 / 0.72 - 1)
    markdown = shaping_tables.to_markdown(shaping_tables.table3(gaits_frame, reference),
                                          shaping_tables.table4(gaits_frame, reference.iloc[:0].assign(
                                              predicted_velocity_mps=[])))
    assert "| PE (mu = 0.81) | 0.5000 / 0.3800 |" in markdown


def test_tables_need_a_passive_gait():
    frame = pd.DataFrame([{"strategy": "PE", "kappa": 1.0, "mu": 0.9, "converged": True}])
    with pytest.raises(ValueError, match="no converged passive gait"):
        shaping_tables.table4(frame, pd.DataFrame(columns=["mu", "step_velocity_mps", "predicted_velocity_mps"]))
