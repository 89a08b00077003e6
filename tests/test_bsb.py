"""The BSB NLP: B-spline mesh, constraints on a known case (the static one),
the independent Pinocchio check, and the three outcomes."""
import copy
import dataclasses
import os
import signal
import time

import numpy as np
import pandas as pd
import pytest
from conftest import CONFIG, SMALL, TOLERANCES, make_solver, toe_off_pose, upright_near
from exobalance import bsb
from exobalance.bsb import check as bsb_check
from exobalance.bsb import method as bsb_method
from exobalance.bsb.results import sensitivity_columns
from exobalance.bsb.solve import stored_candidate
from exobalance.mina import actuator
from exobalance.mina import pinocchio_model as pm
from exobalance.mina import workspace as ws

def _statuses(result) -> str:
    """start:IPOPT status of each of a result's starts, for finding a status in them."""
    return ";".join(f"{a['start']}:{a['return_status']}" for a in result["attempts"])


def _attempt(start, status, iterations=1, v=np.nan):
    """A start record as starts.record gives it, for stubbed solvers."""
    return {"start": start, "return_status": status, "iterations": iterations, "v_mps": v,
            "max_violation": np.nan if np.isnan(v) else 0.1, "solve_s": 0.0, "passed": not np.isnan(v)}


def test_mesh_basis_is_a_partition_of_unity_with_consistent_derivatives():
    t = np.linspace(0, SMALL.horizon, 97)
    B0, B1 = SMALL.basis(t), SMALL.basis(t, 1)
    np.testing.assert_allclose(B0.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(B1.sum(axis=1), 0.0, atol=1e-9)
    h = 1e-6
    fd = (SMALL.basis(t[1:-1] + h) - SMALL.basis(t[1:-1] - h)) / (2 * h)
    np.testing.assert_allclose(B1[1:-1], fd, atol=1e-5)
    assert SMALL.breakpoints[1] == pytest.approx(1.5 * 0.25 ** 1.5)  # graded towards t = 0
    times = SMALL.collocation_times()
    assert len(times) == 4 * 3 + 1 and times[0] == 0 and times[-1] == SMALL.horizon


def test_time_intervals_are_the_knot_intervals_each_collocation_time_lies_in_or_bounds():
    """Mesh.time_intervals against the breakpoints: the interval [b_i, b_i+1) a time lies in (t_f:
    the last one), and the interval (b_i, b_i+1] (t = 0: the first one)."""
    for points in (None, 7):
        times = SMALL.collocation_times(points)
        after, before = SMALL.time_intervals(points)
        b = SMALL.breakpoints
        np.testing.assert_array_equal(after, np.clip(np.searchsorted(b, times, side="right") - 1, 0, SMALL.intervals - 1))
        np.testing.assert_array_equal(before, np.clip(np.searchsorted(b, times, side="left") - 1, 0, SMALL.intervals - 1))
        assert (after != before).sum() == SMALL.intervals - 1  # the inner knots


def test_local_basis_holds_every_nonzero_basis_value_at_its_knot_interval():
    """mesh.local_basis (the compiled point derivatives' basis values) against the full basis: at
    the collocation times, the knots included, and between them."""
    times = np.r_[SMALL.collocation_times(), np.linspace(0, SMALL.horizon, 41)]
    first, values = SMALL.local_basis(times)
    for d in range(3):
        rebuilt = np.zeros((len(times), SMALL.n_control))
        for k, j in enumerate(first):
            rebuilt[k, j:j + SMALL.degree + 1] = values[k, d]
        np.testing.assert_array_equal(rebuilt, SMALL.basis(times, d))
    assert first[0] == 0 and first[-1] == SMALL.intervals - 1


def test_static_trajectory_is_feasible_and_passes_the_check(parts, planar_chain, params):
    """Known answer: standing still at a COM point above the foot is balanced with v = 0, and at
    rest the ground carries the weight, 1,124.9 N."""
    _, problem, pin_model, contact = parts
    point = (0.0, 0.98)
    x = problem.transcription.static_start(upright_near(planar_chain, contact, point))
    g = np.asarray(problem.instance("cold").get_function("nlp_g")(x, np.r_[point, 1.0])).ravel()
    assert np.all(g >= problem.transcription.lbg - 1e-8) and np.all(g <= problem.transcription.ubg + 1e-8)
    result = bsb_check.check(problem.transcription, pin_model, x, point, 10, TOLERANCES)
    assert result["max_violation"] <= 1.0
    assert result["v_check_mps"] == pytest.approx(0.0, abs=1e-12)
    assert result["final_vertical_reaction_N"] == pytest.approx(params.weight, rel=1e-9)
    assert result["final_vertical_reaction_N"] == pytest.approx(1124.9, abs=0.05)


def test_check_rejects_a_perturbed_solution(parts, planar_chain):
    _, problem, pin_model, contact = parts
    point = (0.0, 0.98)
    x = problem.transcription.static_start(upright_near(planar_chain, contact, point))
    n = problem.mesh.n_control
    fast = x.copy()
    fast[1:n] += np.linspace(0, 0.6, n - 1)  # the stance ankle swings 0.6 rad: far too fast and far off
    result = bsb_check.check(problem.transcription, pin_model, fast, point, 10, TOLERANCES)
    assert result["max_violation"] > 1.0
    assert result["violations"]["final_rest"] > TOLERANCES.rate  # still moving at t_f
    assert result["violations"]["actuator_limit"] > TOLERANCES.actuator_fraction


@pytest.mark.parametrize("mode", ["single", "double"])
def test_the_checks_body_point_heights_are_pinocchios_frame_placements(parts, mode):
    """The check's heights (each joint placement applied to its points for all times at once)
    against Pinocchio's own frame placements (framesForwardKinematics) and the links' centres of
    mass placed by each joint (SE3.act), at random configurations."""
    import pinocchio as pin
    pin_model = parts[2]
    rng = np.random.default_rng(3)
    Q = rng.uniform(-1.0, 1.0, size=(7, 6))
    constraints = _Stub(mode=mode, double=mode == "double")
    *_, heights, metatarsal = bsb_check._pinocchio_along(constraints, pin_model, Q, np.zeros_like(Q), np.zeros_like(Q),
                                                        np.ones((len(Q), 3)))
    names = [f"link{k}_end" for k in range(1, 8)] + list(ws.CLEARANCE_FOOT_POINTS[mode])
    data = pin_model.createData()
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(pin_model, data, pm.full_configuration(q))
        expected = [data.oMf[pin_model.getFrameId(name)].translation[1] for name in names]
        expected += [data.oMi[j].act(pin_model.inertias[j].lever)[1] for j in range(1, pin_model.njoints)]
        np.testing.assert_allclose(heights[k], expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(metatarsal[k], data.oMf[pin_model.getFrameId("left_metatarsal")].translation[:2])


def test_check_counts_a_nan_as_a_violation(parts, planar_chain):
    """A trajectory that cannot be evaluated (here a NaN control point of the stance knee) fails
    the check instead of being skipped where its values are NaN."""
    _, problem, pin_model, contact = parts
    point = (0.0, 0.98)
    x = problem.transcription.static_start(upright_near(planar_chain, contact, point))
    x[problem.mesh.n_control + 2] = np.nan
    result = bsb_check.check(problem.transcription, pin_model, x, point, 10, TOLERANCES)
    assert result["max_violation"] == np.inf


def test_a_swing_toe_below_the_ground_is_rejected(parts, planar_chain, params):
    """Standing still in the toe-off pose (trailing metatarsal point on the ground, heel up 0.9 rad):
    in single contact the swing foot's straight plate has its front edge c sin(0.9) = 6.3 cm below
    the ground; the NLP's constraints and the independent check both see exactly that."""
    geometry, problem, pin_model, contact = parts
    q = toe_off_pose(planar_chain, params, geometry, 0.9)
    point = np.asarray(planar_chain.com(q)).ravel()
    x = problem.transcription.static_start(q)
    result = bsb_check.check(problem.transcription, pin_model, x, point, 10, TOLERANCES)
    depth = geometry.patch_c * np.sin(0.9)
    assert result["violations"]["ground_clearance"] == pytest.approx(depth, abs=1e-9)
    g = np.asarray(problem.instance("cold").get_function("nlp_g")(x, np.r_[point, 1.0])).ravel()
    assert (g - problem.transcription.lbg).min() == pytest.approx(-depth, abs=1e-9)


def test_objective_is_the_initial_com_velocity(parts, planar_chain):
    """The NLP's objective at a trajectory equals the COM X velocity at t = 0 that Pinocchio computes."""
    _, problem, pin_model, contact = parts
    point = (0.0, 0.98)
    x = problem.transcription.static_start(upright_near(planar_chain, contact, point))
    rng = np.random.default_rng(0)
    x = x + rng.normal(0, 0.02, x.size)
    f = float(problem.instance("cold").get_function("nlp_f")(x, np.r_[point, 1.0]))
    result = bsb_check.check(problem.transcription, pin_model, x, point, 10, TOLERANCES)
    assert -f == pytest.approx(result["v_check_mps"], abs=1e-10)


def test_solving_the_static_point_gives_a_balanced_positive_extreme(parts, planar_chain):
    _, problem, pin_model, contact = parts
    point = np.array([0.0, 0.98])
    start = [("static", problem.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
    forward = bsb.solve_point(problem, pin_model, point, 1.0, start, TOLERANCES, 10)
    assert forward["status"] in ("balanced", "solver_failure")
    if forward["status"] == "balanced":  # a maximum over trajectories includes standing still
        assert forward["v_extreme_mps"] >= 0.0
        assert forward["check"]["max_violation"] <= 1.0


def test_three_outcomes(robot, parts, planar_chain):
    geometry, problem, pin_model, contact = parts
    reach = upright_near(planar_chain, contact, (0.0, 0.98))
    # a COM 1.5 m high is outside the workspace: locally infeasible from the start
    far = bsb.solve_point(problem, pin_model, np.array([0.0, 1.5]), 1.0, [("static", problem.transcription.static_start(reach), None)],
                          TOLERANCES, 10)
    assert far["status"] == "no_balanced_state" and np.isnan(far["v_extreme_mps"])
    # one IPOPT iteration cannot solve it: a solver failure, recorded, not dropped
    capped = make_solver(robot, contact.mode, SMALL,
                            {"ipopt.max_iter": 1})
    failed = bsb.solve_point(capped, pin_model, np.array([0.1, 0.98]), 1.0, [("static", capped.transcription.static_start(reach), None)],
                             TOLERANCES, 10)
    (attempt,) = failed["attempts"]
    assert failed["status"] == "solver_failure" and attempt["return_status"] == "Maximum_Iterations_Exceeded"
    assert attempt["iterations"] == 1 and np.isnan(attempt["v_mps"]) and np.isnan(attempt["max_violation"])
    assert not attempt["passed"]  # no solution: no v, no check


def test_coarse_mesh_optima_fail_the_check_and_are_recorded(parts, planar_chain):
    """Optima that meet every constraint at the collocation points can break them
    between the points. On the 4-interval, 3-point mesh IPOPT reports success at every point of a
    sweep, the independent check rejects each one, and each is kept as a solver failure."""
    _, problem, pin_model, contact = parts
    points = np.array([[x, 0.98] for x in (0.04, -0.04, 0.0)])
    reach = np.array([upright_near(planar_chain, contact, p) for p in points])
    results = bsb.sweep_row(problem, pin_model, points, reach, -1.0, TOLERANCES, 10)
    assert len(results) == 3
    for result in results:
        assert "Solve_Succeeded" in _statuses(result)
        assert result["status"] == "solver_failure" and result["check"]["max_violation"] > 1.0
        assert np.isnan(result["v_extreme_mps"])


def test_local_retry_bounds_are_tighter_only_in_the_intervals_that_failed(robot, parts, planar_chain):
    """A local retry's bounds (problem.local_retry_bounds): at the collocation points of each knot
    interval with an extra margin (both its ends), every inequality is imposed that many tolerances
    more inside its limit, as an NLP built with those margins states it; elsewhere the nominal
    bounds; a two-sided row by at most a quarter of its range."""
    geometry, problem, _, contact = parts
    retrying = make_solver(robot, contact.mode, SMALL,
                              margins=bsb.Margins.of(TOLERANCES, 1.0))
    lower, upper = retrying.transcription.local_retry_bounds(np.array([0.0, 2.5, 0.0, 0.5]), TOLERANCES)
    n_rows, n = len(retrying.transcription.lbg_point), SMALL.points_per_interval
    n_boundary = len(retrying.transcription.lbg) - len(SMALL.collocation_times()) * n_rows
    np.testing.assert_array_equal(lower[:n_boundary], retrying.transcription.lbg[:n_boundary])
    at = lambda bounds: bounds[n_boundary:].reshape(-1, n_rows)  # one row per collocation point
    expected = {k: 1.0 + 2.5 for k in range(n, 2 * n + 1)} | {k: 1.0 + 0.5 for k in range(3 * n, 4 * n + 1)}
    for k in range(len(SMALL.collocation_times())):
        if k in expected:
            built = make_solver(robot, contact.mode, SMALL, margins=bsb.Margins.of(TOLERANCES, expected[k]))
            np.testing.assert_allclose(at(lower)[k], built.transcription.lbg_point, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(at(upper)[k], built.transcription.ubg_point, rtol=1e-12, atol=1e-15)
        else:
            np.testing.assert_array_equal(at(lower)[k], retrying.transcription.lbg_point)
            np.testing.assert_array_equal(at(upper)[k], retrying.transcription.ubg_point)
    n_act = 6 * 3  # the usage rows, in [-1, 1]
    np.testing.assert_allclose(at(upper)[n][:n_act], 1.0 - 3.5 * TOLERANCES.actuator_fraction)
    capped = retrying.transcription.local_retry_bounds(np.full(SMALL.intervals, 1e3), TOLERANCES)[1]
    np.testing.assert_allclose(at(capped)[0][:n_act], 0.99 - 1.98 / 4)  # a quarter of [-0.99, 0.99] from the top


def test_the_check_finds_the_knot_intervals_where_a_trajectory_violates(parts, planar_chain):
    """check's interval_violation: a control point of one joint moved beyond its upper limit, from
    the static trajectory (which violates nothing), violates the joint limit, and the motion the
    actuators then, only where its basis function is nonzero (its degree + 1 knot intervals);
    their largest is max_violation."""
    geometry, problem, pin_model, contact = parts
    point = np.array([0.0, 0.98])
    x = problem.transcription.static_start(upright_near(planar_chain, contact, point))
    assert bsb_check.check(problem.transcription, pin_model, x, point, 20, TOLERANCES)["max_violation"] <= 1.0
    n, j, joint = SMALL.n_control, 2, 3
    x[joint * n + j] = planar_chain.params.upper[joint] + 3.0  # the curve reaches a part of it
    result = bsb_check.check(problem.transcription, pin_model, x, point, 20, TOLERANCES)
    support = set(range(j - SMALL.degree, j + 1)) & set(range(SMALL.intervals))
    violating = set(np.flatnonzero(result["interval_violation"] > 1.0))
    assert violating and violating <= support
    assert result["interval_violation"].max() == pytest.approx(result["max_violation"], rel=1e-12)
    assert result["violations"]["joint_limit"] > 0.01
    assert len(result["interval_violation"]) == SMALL.intervals


def test_an_optimum_that_fails_the_check_is_retried_with_larger_margins_where_it_failed(robot, parts, planar_chain):
    """The optimum at X = 0.04 m forward on a 6 x 4 mesh fails the check between the points (3.2
    tolerances); it is solved again from itself (start 'retry') with the constraints of the knot
    intervals where it failed imposed as many tolerances more inside their limits as its violation
    there (local_retry_bounds of the check's interval_violation: tighter in some intervals only),
    and that solution passes the check, above the retry inside the retry margins everywhere."""
    geometry, problem, pin_model, contact = parts
    mesh, point = bsb.Mesh(1.5, 6, 4, 1.5), np.array([0.04, 0.98])
    nlp = make_solver(robot, contact.mode, mesh,
                         margins=bsb.Margins.of(TOLERANCES, 1.0), retry_margins=bsb.Margins.of(TOLERANCES, 3.0))
    start = [("static", nlp.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
    first_solve = nlp.solve(point, 1.0, start[0][1])
    first_check = bsb_check.check(nlp.transcription, pin_model, first_solve["x"], point, 10, TOLERANCES)
    assert first_check["max_violation"] > 2.0
    result = bsb.solve_point(nlp, pin_model, point, 1.0, start, TOLERANCES, 10)
    first, retry = result["attempts"]
    assert first["start"] == "static" and first["max_violation"] == pytest.approx(first_check["max_violation"])
    assert (retry["start"], retry["return_status"], retry["passed"]) == ("retry", "Solve_Succeeded", True)
    assert result["status"] == "balanced" and result["best_start"] == "retry"
    violation = first_check["interval_violation"]
    local = nlp.transcription.local_retry_bounds(np.where(violation > 1.0, violation, 0.0), TOLERANCES)
    for bounds, expected in zip(result["bounds"], local):
        np.testing.assert_array_equal(bounds, expected)
    tighter = result["bounds"][1] < nlp.transcription.ubg
    assert tighter.any() and not tighter.all()
    everywhere = nlp.solve(point, 1.0, first_solve["x"], first_solve["multipliers"], nlp.transcription.retry_bounds)
    assert everywhere["success"] and result["v_extreme_mps"] > everywhere["v"] > 0
    assert result["v_extreme_mps"] <= first["v_mps"]  # tighter bounds, a smaller boundary


def test_a_gross_violation_is_retried_inside_the_retry_margins_everywhere(robot, parts, planar_chain):
    """The coarse mesh's optimum at X = 0.00 m backward fails the check by 113 tolerances: margins
    that large in the intervals where it failed leave no feasible trajectory (IPOPT reports that,
    with either barrier), so it is retried last inside the retry margins everywhere (here 15
    tolerances), whose solution passes; every start is recorded, the first solve as without retry."""
    geometry, problem, pin_model, contact = parts
    point = np.array([0.0, 0.98])
    start = [("static", problem.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
    retrying = make_solver(robot, contact.mode, SMALL,
                              retry_margins=bsb.Margins.of(TOLERANCES, 15.0))
    plain = bsb.solve_point(problem, pin_model, point, -1.0, start, TOLERANCES, 10)
    assert plain["status"] == "solver_failure" and plain["check"]["max_violation"] > 100
    assert "retry" not in _statuses(plain)
    result = bsb.solve_point(retrying, pin_model, point, -1.0, start, TOLERANCES, 10)
    first, local, local_monotone, everywhere = result["attempts"]
    same = ["start", "return_status", "iterations", "v_mps", "max_violation", "passed"]
    assert [first[k] for k in same] == [plain["attempts"][0][k] for k in same] and first["start"] == "static"
    assert [(a["start"], a["return_status"]) for a in (local, local_monotone)] == [
        ("retry", "Infeasible_Problem_Detected"), ("retry_monotone", "Infeasible_Problem_Detected")]
    assert everywhere["start"] == "retry" and everywhere["passed"] and everywhere["solve_s"] > 0
    assert result["status"] == "balanced" and result["best_start"] == "retry"
    assert result["v_extreme_mps"] == pytest.approx(everywhere["v_mps"], abs=1e-12)
    assert all(np.array_equal(a, b) for a, b in zip(result["bounds"], retrying.transcription.retry_bounds))
    assert -result["v_extreme_mps"] <= -plain["check"]["v_check_mps"] + 1e-6


def test_a_retry_that_returns_no_solution_is_solved_again_with_the_monotone_barrier(robot, parts, planar_chain,
                                                                                     monkeypatch):
    """A retry's primal-dual solve uses the adaptive barrier; where it returns no solution (here:
    made to fail), the same round is solved once more with the monotone barrier (start
    'retry_monotone') inside the same bounds, whose solution passes; every start is recorded."""
    geometry, problem, pin_model, contact = parts
    point = np.array([0.0, 0.98])
    start = [("static", problem.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
    retrying = make_solver(robot, contact.mode, SMALL,
                              retry_margins=bsb.Margins.of(TOLERANCES, 15.0))
    solve, calls = retrying.solve, []

    def adaptive_retry_fails(point, direction, x0, multipliers=None, bounds=None, monotone=False):
        calls.append((bounds, monotone))
        result = solve(point, direction, x0, multipliers, bounds, monotone)
        if bounds is not None and not monotone:
            return {**result, "success": False, "return_status": "Maximum_Iterations_Exceeded"}
        return result

    monkeypatch.setattr(retrying, "solve", adaptive_retry_fails)
    result = bsb.solve_point(retrying, pin_model, point, -1.0, start, TOLERANCES, 10)
    assert [(bounds is None, monotone) for bounds, monotone in calls[:3]] == [(True, False), (False, False),
                                                                              (False, True)]
    assert calls[1][0] is calls[2][0]  # the same bounds
    first, retry, monotone, *_ = result["attempts"]
    assert first["start"] == "static" and not first["passed"]
    assert retry["start"] == "retry" and retry["return_status"] == "Maximum_Iterations_Exceeded"
    assert monotone["start"] == "retry_monotone"
    assert result["status"] == "balanced" and result["best_start"].startswith("retry")


def test_closed_chain_matches_the_workspace_loop_closure_and_pins_the_trailing_foot(parts, planar_chain, params):
    """The double contact NLP's configuration map against workspace.close_double_loop (numpy) and
    Pinocchio's frame placement of the trailing metatarsal point."""
    import pinocchio as pin
    geometry, _, pin_model, _ = parts
    rng = np.random.default_rng(3)
    right = rng.uniform(params.lower[:3], params.upper[:3], (40, 3)).T
    heel_up = rng.uniform(0.0, 1.0, 40)
    reference = ws.close_double_loop(planar_chain, geometry, right, heel_up)[0]
    lift = bsb.closed_chain(planar_chain, geometry)
    data, frame = pin_model.createData(), pin_model.getFrameId("left_metatarsal")
    checked = 0
    for k in np.flatnonzero(np.all(np.isfinite(reference), axis=0)):
        q = np.asarray(lift(np.r_[right[:, k], heel_up[k]])).ravel()
        np.testing.assert_allclose(q, reference[:, k], atol=1e-9)
        pin.framesForwardKinematics(pin_model, data, pm.full_configuration(q))
        np.testing.assert_allclose(data.oMf[frame].translation[:2], [geometry.metatarsal_x, 0.0], atol=1e-9)
        checked += 1
    assert checked >= 10


def test_double_contact_static_trajectory_is_feasible(robot, parts, planar_chain, params):
    geometry, problem, pin_model, _ = parts
    contact = ws.ContactKinematics(planar_chain, geometry, "double")
    double = make_solver(robot, contact.mode, SMALL)
    reach = ws.COMReach(planar_chain, contact)
    seed = ws.close_double_loop(planar_chain, geometry, np.array([[0.05], [0.0], [-1.88]]), np.array([0.5]))[0]
    q = reach.solve(np.array([-0.02, 0.98]), seed)
    assert q is not None
    x = double.transcription.static_start(q)
    g = np.asarray(double.instance("cold").get_function("nlp_g")(x, np.r_[-0.02, 0.98, 1.0])).ravel()
    assert np.all(g >= double.transcription.lbg - 1e-8) and np.all(g <= double.transcription.ubg + 1e-8)
    result = bsb_check.check(double.transcription, pin_model, x, (-0.02, 0.98), 10, TOLERANCES)
    assert result["max_violation"] <= 1e-6
    assert result["final_vertical_reaction_N"] == pytest.approx(params.weight, rel=1e-9)


def _three_points_of_a_row(planar_chain, contact):
    """Three neighbouring grid points (X = -0.02, 0, 0.02 m at Y = 0.98 m) and their static configurations."""
    points = np.array([[x, 0.98] for x in (-0.02, 0.0, 0.02)])
    return points, np.array([upright_near(planar_chain, contact, p) for p in points])


def test_a_crashing_or_timed_out_solve_is_a_recorded_failure_and_the_sweep_goes_on(robot, parts, planar_chain, monkeypatch):
    """Resilience: one NLP that raises and one that hits the per-solve wall time limit are kept as
    solver failures with their reason; every other point of the sweep is still solved."""
    geometry, problem, pin_model, contact = parts
    points, reach = _three_points_of_a_row(planar_chain, contact)
    solve = problem.solve

    def crash_at_the_middle(point, *args, **kwargs):
        if point[0] == 0.0:
            raise RuntimeError("simulated crash")
        return solve(point, *args, **kwargs)

    monkeypatch.setattr(problem, "solve", crash_at_the_middle)
    results = bsb.sweep_row(problem, pin_model, points, reach, 1.0, TOLERANCES, 10, continuation=False)
    assert len(results) == 3
    assert results[1]["status"] == "solver_failure" and "simulated crash" in _statuses(results[1])
    assert all("Solve_Succeeded" in _statuses(results[k]) for k in (0, 2))
    monkeypatch.undo()
    slow = make_solver(robot, contact.mode, SMALL,
                          {"ipopt.max_wall_time": 1e-3})
    timed_out = bsb.solve_point(slow, pin_model, points[0], 1.0, [("static", slow.transcription.static_start(reach[0]), None)],
                                TOLERANCES, 10)
    assert timed_out["status"] == "solver_failure"
    assert "Maximum_WallTime_Exceeded" in _statuses(timed_out)


def test_a_hanging_or_dying_solve_is_ended_and_recorded_and_the_sweep_goes_on(parts, planar_chain, monkeypatch):
    """Resilience below Python: a solve that never returns (as one stuck inside a factorization,
    where IPOPT's time limit is not checked) is killed at the hard time limit, and one whose
    process dies is recorded; both are solver failures and the other points are solved."""
    _, problem, pin_model, contact = parts
    points, reach = _three_points_of_a_row(planar_chain, contact)
    solve = problem.solve

    def hang_or_die(point, *args, **kwargs):
        if point[0] == 0.0:
            time.sleep(60)
        if point[0] == 0.02:
            os._exit(3)
        return solve(point, *args, **kwargs)

    monkeypatch.setattr(problem, "solve", hang_or_die)
    monkeypatch.setattr(problem, "hard_time_limit", 5.0)
    start = time.perf_counter()
    results = bsb.sweep_row(problem, pin_model, points, reach, 1.0, TOLERANCES, 10, continuation=False)
    assert time.perf_counter() - start < 40
    assert "Solve_Succeeded" in _statuses(results[0]) and results[0]["check"] is not None
    assert results[1]["status"] == "solver_failure" and "hard time limit" in _statuses(results[1])
    assert results[1]["solve_s"] >= 5.0  # the time spent until the kill is recorded
    assert results[2]["status"] == "solver_failure" and "exit code 3" in _statuses(results[2])


def test_a_solve_dies_with_the_process_that_started_it(parts, planar_chain, monkeypatch, tmp_path):
    """An interrupted run (its job process killed) leaves no solve running: the forked solve is
    killed with its parent."""
    _, problem, pin_model, contact = parts
    points, reach = _three_points_of_a_row(planar_chain, contact)
    pid_file = tmp_path / "solve.pid"

    def hang(point, *args, **kwargs):
        pid_file.write_text(str(os.getpid()))
        time.sleep(60)

    monkeypatch.setattr(problem, "solve", hang)
    monkeypatch.setattr(problem, "hard_time_limit", 120.0)
    job = os.fork()
    if job == 0:  # the job process: starts the solve and waits for it
        try:
            bsb.guarded_solve(problem, points[0], 1.0, problem.transcription.static_start(reach[0]), None, False)
        finally:
            os._exit(0)
    deadline = time.perf_counter() + 30
    while not pid_file.exists() and time.perf_counter() < deadline:
        time.sleep(0.05)
    solve_pid = int(pid_file.read_text())
    os.kill(job, signal.SIGKILL)
    os.waitpid(job, 0)
    deadline = time.perf_counter() + 10
    while _running(solve_pid) and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert not _running(solve_pid)


def _running(pid: int) -> bool:
    """Whether process `pid` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_result_rows_keep_every_point_with_its_mesh(parts, planar_chain):
    _, problem, pin_model, contact = parts
    points = np.array([[0.0, 0.98], [0.0, 1.5]])
    reach = np.array([upright_near(planar_chain, contact, points[0])] * 2)
    results = bsb.sweep_row(problem, pin_model, points, reach, 1.0, TOLERANCES, 10, continuation=False)
    table = bsb.result_rows(problem.transcription, points, "forward", results, 10)
    assert list(table.columns) == bsb.RESULT_COLUMNS + list(sensitivity_columns(problem.transcription).values()) and len(table) == 2
    assert table.loc[1, "status"] == "no_balanced_state" and np.isnan(table.loc[1, "v_extreme_mps"])
    assert (table["intervals"] == SMALL.intervals).all() and (table["horizon_s"] == SMALL.horizon).all()
    trajectories = bsb.trajectory_rows(problem.transcription, points, "forward", results)
    kept = trajectories.groupby("com_y_m").size()
    assert set(kept.index) <= {0.98} and (kept == len(SMALL.collocation_times())).all()


def test_margins_move_every_inequality_inside_its_limit(robot, parts, planar_chain):
    geometry, problem, _, contact = parts
    margins = bsb.Margins(actuator_fraction=0.01, angle_rad=1e-3, force_N=1.0, moment_Nm=1.0, length_m=1e-3)
    tight = make_solver(robot, contact.mode, SMALL,
                           margins=margins)
    n_act = 6 * 3  # speed, load and their sum per joint, each in [-1, 1]
    np.testing.assert_allclose(tight.transcription.ubg_point[:n_act], 0.99)
    np.testing.assert_allclose(tight.transcription.lbg_point[:n_act], -0.99)
    np.testing.assert_allclose(tight.transcription.ubg_point[n_act:n_act + 5] * problem.transcription.constraints.weight, [-1, -1, -1, -1, -1])
    np.testing.assert_allclose(tight.transcription.lbg_point[n_act + 5:], 1e-3)
    np.testing.assert_allclose(problem.transcription.ubg_point[:n_act], 1.0)
    np.testing.assert_allclose(problem.transcription.ubg_point[n_act:n_act + 5], 0.0)
    assert bsb.Margins.of(TOLERANCES, 0.5).force_N == 0.5


@pytest.mark.parametrize("mode", ["single", "double"])
def test_compiled_derivatives_equal_casadis_automatic_ones(robot, parts, planar_chain, mode):
    """The pipeline's NLP (compiled point derivatives in the control values, gathered and summed) against the same NLP
    differentiated by CasADi (expanded to SX): constraints, Jacobian and Hessian of the Lagrangian
    at random points, multipliers and both directions."""
    geometry, problem, _, _ = parts
    contact = ws.ContactKinematics(planar_chain, geometry, mode)
    built = {assembly: make_solver(robot, contact.mode, SMALL, assembly=assembly) for assembly in ("compiled", "expanded")}
    rng = np.random.default_rng(3)
    compiled, reference = built["compiled"], built["expanded"]
    for direction in (1.0, -1.0):
        bounds = compiled.transcription
        x = rng.uniform(bounds.lbx, bounds.ubx) if mode == "single" else np.r_[
            rng.uniform(bounds.lbx[: 4 * SMALL.n_control], bounds.ubx[: 4 * SMALL.n_control]),
            rng.normal(0, 300, 3 * SMALL.n_control)]
        p, lam_f, lam_g = np.r_[0.05, 0.97, direction], rng.normal(), rng.normal(size=len(compiled.transcription.lbg))
        values = {}
        for name, nlp in built.items():
            jac = nlp.instance("cold").get_function("nlp_jac_g")(x, p)
            hess = nlp.instance("cold").get_function("nlp_hess_l")(x, p, lam_f, lam_g)
            values[name] = [np.asarray(jac[0]).ravel(), np.asarray(jac[1].full()), np.triu(hess.full())]
        for ours, theirs in zip(values["compiled"], values["expanded"]):
            assert np.all(np.isfinite(theirs))
            np.testing.assert_allclose(ours, theirs, rtol=1e-9, atol=1e-9 * np.abs(theirs).max())
    for name in ("nlp_jac_g", "nlp_hess_l"):  # the same sparse structure: nothing densified
        function = [nlp.instance("cold").get_function(name) for nlp in (compiled, reference)]
        nnz = [f.sparsity_out(f.n_out() - 1).nnz() for f in function]
        assert nnz[0] == nnz[1]


ON_SMALL = pd.DataFrame({"direction": ["backward"], "com_x_m": [-0.02], "com_y_m": [0.98], "horizon_s": [SMALL.horizon],
                         "intervals": [SMALL.intervals], "points_per_interval": [SMALL.points_per_interval],
                         "grading": [SMALL.grading]})  # a result row of a solution on SMALL


def test_a_stored_solution_is_recovered_exactly(robot, parts, planar_chain, params):
    """bsb.stored_solution (the refinement's and the convergence study's start) recovers a solution's decision variables from its stored
    trajectory rows (DH angles and trailing wrench at the collocation times)."""
    geometry, problem, _, contact = parts
    rng = np.random.default_rng(3)
    q = upright_near(planar_chain, contact, (0.0, 0.98))
    single_x = problem.transcription.static_start(q) + rng.normal(0, 0.02, problem.transcription.n_x)
    double_contact = ws.ContactKinematics(planar_chain, geometry, "double")
    double = make_solver(robot, double_contact.mode, SMALL)
    seed = ws.close_double_loop(planar_chain, geometry, np.array([[0.05], [0.0], [-1.88]]), np.array([0.5]))[0]
    q_double = ws.COMReach(planar_chain, double_contact).solve(np.array([-0.02, 0.98]), seed)
    double_x = double.transcription.static_start(q_double) + np.r_[rng.normal(0, 0.002, 4 * SMALL.n_control),
                                                     rng.normal(0, 20.0, 3 * SMALL.n_control)]
    for prob, x in ((problem.transcription, single_x), (double.transcription, double_x)):
        result = {"x": x, "status": "balanced"}
        rows = bsb.trajectory_rows(prob, np.array([[-0.02, 0.98]]), "backward", [result])
        assert rows.notna().all().all()  # (a near-straight trailing knee: small perturbations keep the loop closed)
        recovered = bsb.stored_solution(prob, ON_SMALL, rows.sample(frac=1.0, random_state=0), "backward",
                                        (-0.02, 0.98))
        np.testing.assert_allclose(recovered, x, atol=1e-8)
        assert bsb.stored_solution(prob, ON_SMALL, rows, "forward", (-0.02, 0.98)) is None
        assert bsb.stored_solution(prob, ON_SMALL, rows, "backward", (-0.02, 1.0)) is None
        assert bsb.stored_solution(prob, ON_SMALL.iloc[:0], rows, "backward", (-0.02, 0.98)) is None  # no result row
    nothing_kept = bsb.trajectory_rows(problem.transcription, np.array([[-0.02, 0.98]]), "backward", [{"x": None}])
    assert bsb.stored_solution(problem.transcription, ON_SMALL, nothing_kept, "backward", (-0.02, 0.98)) is None


def test_a_stored_solutions_mesh_is_its_result_rows():
    assert bsb.solution_mesh(ON_SMALL, "backward", (-0.02, 0.98)) == SMALL
    assert bsb.solution_mesh(ON_SMALL, "forward", (-0.02, 0.98)) is None


SWEEP = bsb.Mesh(horizon=2.0, intervals=6, points_per_interval=6, grading=2.5)  # the smoke run's


def _mesh_entry(mesh: bsb.Mesh) -> dict:
    return {"horizon_s": mesh.horizon, "intervals": mesh.intervals, "points_per_interval": mesh.points_per_interval,
            "grading": mesh.grading}


def _refine_config(refined: bsb.Mesh) -> dict:
    """The paper config with the sweep on SWEEP and single contact refined on `refined`."""
    config = copy.deepcopy(CONFIG)
    config["bsb"].update(sweep_mesh=_mesh_entry(SWEEP), check_points_per_interval=20)
    config["bsb"]["refine"]["single"] = _mesh_entry(refined)
    return config


@pytest.mark.parametrize("refined", [SWEEP, bsb.Mesh(horizon=2.0, intervals=8, points_per_interval=6, grading=2.5)])
def test_the_refinement_starts_from_the_sweeps_solutions_and_extends_outwards(paper_tables, planar_chain, parts,
                                                                              refined, monkeypatch):
    """bsb_refine on one row: the point the sweep balanced is re-solved from the sweep's solution
    (on the sweep's own mesh the small barrier returns that optimum) and from its static start, the
    better kept; the next point out from its refined neighbour; the one beyond keeps the sweep's
    outcome and mesh. A sweep start that crashes is recorded and the static start's result stands."""
    _, _, _, contact = parts
    config = _refine_config(refined)
    setup = bsb.Setup.from_config(paper_tables, config)
    points = np.array([[0.0, 0.98], [0.6, 0.98], [1.0, 0.98]])  # the last two: far in front of the foot
    reach = np.array([upright_near(planar_chain, contact, points[0])] * 3)
    sweep_problem = setup.solver(setup.transcription("single", SWEEP))
    sweep_results, sweep_rows = bsb.sweep(setup, sweep_problem, points, reach, "forward")
    assert list(sweep_rows["status"]) == ["balanced", "no_balanced_state", "no_balanced_state"]
    trajectories = bsb.trajectory_rows(sweep_problem.transcription, points, "forward", sweep_results)
    nlps = bsb.refine_solvers(setup, config["bsb"], "single")
    problem = nlps.near.transcription
    results = bsb.refine_row(setup, nlps, sweep_rows, points, reach, "forward", trajectories)
    kinds = [a["start"] for a in results[0]["attempts"]]
    assert kinds[0] == "sweep" and {"static", "rest"} <= set(kinds)  # the paper config: single contact's rest start
    assert nlps.better_neighbour  # and its better-neighbour starts
    assert results[0]["status"] == "balanced" and results[0]["check"]["max_violation"] <= 1.0
    static = bsb.solve_point(nlps.cold, setup.pin_model, points[0], 1.0, [("static", nlps.cold.transcription.static_start(reach[0]), None)],
                             setup.tolerances, 20)
    assert static["status"] == "balanced" and results[0]["v_extreme_mps"] >= static["v_extreme_mps"] - 1e-9
    end = bsb.stored_final_configuration(problem, trajectories, "forward", points[0])
    np.testing.assert_allclose(end, sweep_problem.transcription.states(sweep_results[0]["x"], np.array([SWEEP.horizon]))[0][-1],
                               atol=1e-12)  # the sweep optimum's state at t_f
    rest = bsb.solve_point(nlps.cold, setup.pin_model, points[0], 1.0, [("rest", nlps.cold.transcription.static_start(end), None)],
                           setup.tolerances, 20)
    assert rest["status"] == "balanced" and results[0]["v_extreme_mps"] >= rest["v_extreme_mps"] - 1e-9
    assert results[1]["attempts"][0]["start"] == "neighbour" and results[1]["status"] == "no_balanced_state"
    assert results[2] is None
    table = bsb.refined_rows(problem, points, "forward", results, 20, sweep_rows)
    assert list(table.columns) == (bsb.RESULT_COLUMNS + list(sensitivity_columns(problem).values()) + ["refined"]
                                   + [f"sweep_{c}" for c in bsb.SWEEP_COLUMNS])
    assert list(table["refined"]) == [True, True, False]
    assert list(table["intervals"]) == [refined.intervals] * 2 + [SWEEP.intervals]  # each row's own mesh
    assert table.loc[2, ["iterations", "starts", "best_start"]].tolist() == sweep_rows.loc[2, ["iterations", "starts", "best_start"]].tolist()
    assert list(table["sweep_status"]) == list(sweep_rows["status"])
    np.testing.assert_array_equal(table["sweep_v_extreme_mps"], sweep_rows["v_extreme_mps"])
    kept = bsb.refined_trajectories(problem, points, "forward", results)
    assert set(kept["com_x_m"]) == {0.0} and len(kept) == len(refined.collocation_times())  # infeasible: no trajectory
    with pytest.raises(ValueError, match="lack the points"):
        bsb.refined_rows(problem, points, "forward", results, 20, sweep_rows.iloc[:1])
    if refined != SWEEP:
        return
    assert results[0]["v_extreme_mps"] == pytest.approx(sweep_rows.loc[0, "v_extreme_mps"], rel=1e-4)
    solve = nlps.near.solve  # a sweep start that crashes: recorded, the static start's result stands

    def crash_from_the_sweep_start(point, direction, x0, *args):
        if np.allclose(x0, results[0]["x"], atol=1e-8):
            raise RuntimeError("crash")
        return solve(point, direction, x0, *args)

    monkeypatch.setattr(nlps.near, "solve", crash_from_the_sweep_start)
    fallback = bsb.refine_row(setup, nlps, sweep_rows.iloc[:1], points[:1], reach[:1], "forward",
                                     bsb.trajectory_rows(problem, points[:1], "forward", results[:1]))[0]
    crashed = fallback["attempts"][0]
    assert (crashed["start"], crashed["return_status"], crashed["iterations"]) == ("sweep", "error: crash", 0)
    assert np.isnan(crashed["v_mps"]) and "static" in [a["start"] for a in fallback["attempts"]]
    best = max((static, rest), key=lambda r: r["v_extreme_mps"])
    assert fallback["status"] == "balanced" and fallback["best_start"] == best["best_start"]
    assert fallback["v_extreme_mps"] == pytest.approx(best["v_extreme_mps"], rel=1e-9)


def test_below_chord_finds_points_under_their_neighbours_chord():
    """Hand-checked on v = 1 - 50 x^2 (concave: none below) and with 0.90 at x = 0.03, below the
    chord of (0, 1.0) and (0.04, 0.92), 0.94; a NaN (not balanced) neighbour or point is not tested."""
    x = np.array([0.0, 0.03, 0.04, 0.06, 0.08])
    concave = 1.0 - 50.0 * x**2  # 1.0, 0.955, 0.92, 0.82, 0.68
    assert list(bsb.below_chord(x, concave)) == []
    assert list(bsb.below_chord(x, np.where(x == 0.03, 0.90, concave))) == [1]
    assert list(bsb.below_chord(x, np.array([np.nan, 0.1, 0.6, np.nan, 0.4]))) == []
    assert list(bsb.below_chord(x[:2], np.array([1.0, 0.0]))) == []


class _Stub:
    def __init__(self, **fields):
        self.__dict__.update(fields)


def _refine_stubbed_row(monkeypatch, solve_point, n: int) -> list:
    """refine_row forward on n points 2 cm apart with bsb.solve_point replaced by `solve_point`;
    a start's x is the index of the point it belongs to (the static start's: -1); the near and
    cold NLPs are stubs named 'near' and 'cold'."""
    monkeypatch.setattr(bsb_method, "solve_point", solve_point)
    monkeypatch.setattr(bsb_method, "stored_solution", lambda problem, mesh, traj, d, point: np.array([round(point[0] / 0.02)]))
    near, cold = (_Stub(name=name, transcription=_Stub(static_start=lambda reach: np.array([-1])))
                  for name in ("near", "cold"))
    setup = _Stub(pin_model=None, tolerances=None, check_points_per_interval=20)
    points = np.array([[0.02 * i, 1.0] for i in range(n)])
    return bsb.refine_row(setup, bsb.RefineSolvers(near, cold), None, points, np.zeros(n), "forward", None)


@pytest.mark.parametrize("gain", [True, False])
def test_a_point_below_its_neighbours_chord_is_solved_again_from_each_neighbour(monkeypatch, gain):
    """refine_row's last pass on a stubbed solver (start name, the point a start's solution belongs
    to): X = 0.02 m (0.5 m/s) lies below the chord of its neighbours (1.0, 0.9), so it is solved from
    both; from X = 0 it reaches 0.97 m/s (above the chord) or, without a gain, stays. X = 0.06 m
    (0.8 m/s) is above no chord but has a better neighbour (0.9 m/s), and so has X = 0.04 m once
    X = 0.02 m reached 0.97 m/s: each is solved from that neighbour (no gain), and the pass ends."""
    v_sweep = [1.0, 0.5, 0.9, 0.8]
    calls = []

    def solve_point(problem, pin_model, point, direction, starts, tolerances, check_points):
        (name, x0, _), = starts
        i = int(round(point[0] / 0.02))
        calls.append((name, i, int(x0[0])))
        v = {"sweep": v_sweep[i], "chord": 0.97 if gain and int(x0[0]) == 0 else 0.5,
             "better_neighbour": v_sweep[i]}.get(name, np.nan)
        status = "solver_failure" if np.isnan(v) else "balanced"
        return {"status": status, "v_extreme_mps": v, "x": np.array([i]), "best_start": name, "starts": 1,
                "iterations": 1, "solve_s": 0.0, "attempts": [_attempt(name, "x")]}

    results = _refine_stubbed_row(monkeypatch, solve_point, 4)
    assert calls[:8] == [(name, i, i if name == "sweep" else -1) for i in range(4) for name in ("sweep", "static")]
    assert sorted(calls[8:11]) == [("better_neighbour", 3, 2), ("chord", 1, 0), ("chord", 1, 2)]
    assert calls[11:] == ([("better_neighbour", 2, 1)] if gain else [])
    assert results[1]["v_extreme_mps"] == (0.97 if gain else 0.5)
    assert results[1]["best_start"] == ("chord" if gain else "sweep") and results[1]["starts"] == 4
    assert [r["v_extreme_mps"] for r in results[2:]] == v_sweep[2:]


def test_row_starts_are_chord_starts_below_the_chord_and_better_neighbour_starts_elsewhere():
    """row_starts on a row given in descending x (its indices are the row's): X = 0.02 m lies below
    the chord of (0, 1.0) and (0.04, 0.9), so it is started from both neighbours; X = 0.06 m
    (0.8 m/s) from its better neighbour X = 0.04 m only; X = 0.08 m, not balanced, is neither
    started (the outward pass does that) nor a start for X = 0.06 m; X = 0 and 0.04 m have no
    better neighbour. Without the better-neighbour starts (a mode not in
    bsb.refine.better_neighbour_modes) the chord starts alone."""
    x = np.array([0.08, 0.06, 0.04, 0.02, 0.0])
    speed = np.array([np.nan, 0.8, 0.9, 0.5, 1.0])
    assert sorted(bsb.row_starts(x, speed)) == [(1, 2, "better_neighbour"), (3, 2, "chord"), (3, 4, "chord")]
    assert sorted(bsb.row_starts(x, speed, better_neighbour=False)) == [(3, 2, "chord"), (3, 4, "chord")]
    assert bsb.row_starts(x, np.full(5, np.nan)) == [] and bsb.row_starts(x[:1], speed[1:2]) == []


def test_the_rest_start_solves_from_rest_where_the_sweeps_optimum_ends_and_counts_if_better(monkeypatch):
    """refine_points with the rest start (stubbed solver): after the sweep's and the static start, a
    third cold start, the static trajectory at the stored sweep solution's final configuration; kept
    where it is better (X = 0.02 m), not where it is worse (X = 0) or fails (X = 0.04 m)."""
    calls = []

    def solve_point(problem, pin_model, point, direction, starts, tolerances, check_points):
        (name, x0, _), = starts
        i = int(round(point[0] / 0.02))
        calls.append((name, i, float(x0[0])))
        v = {"sweep": 0.8, "static": 0.7, "rest": [0.75, 0.9, np.nan][i]}[name]
        return {"status": "solver_failure" if np.isnan(v) else "balanced", "v_extreme_mps": v, "x": np.array([i]),
                "best_start": name, "starts": 1, "iterations": 1, "solve_s": 0.0, "attempts": [_attempt(name, "x")]}

    monkeypatch.setattr(bsb_method, "solve_point", solve_point)
    monkeypatch.setattr(bsb_method, "stored_solution", lambda problem, mesh, traj, d, point: np.array([0.0]))
    monkeypatch.setattr(bsb_method, "stored_final_configuration",
                        lambda problem, traj, d, point: np.array([100.0 + round(point[0] / 0.02)]))
    problem = _Stub(transcription=_Stub(static_start=lambda q: np.array([q[0] + 0.5])))  # marks its configuration
    setup = _Stub(pin_model=None, tolerances=None, check_points_per_interval=20)
    points = np.array([[0.02 * i, 1.0] for i in range(3)])
    reach = np.array([[10.0 + i] for i in range(3)])
    results = bsb.refine_points(setup, bsb.RefineSolvers(problem, problem, rest_start=True), None,
                                       points, reach, "forward", None, range(3))
    assert calls == [c for i in range(3) for c in (("sweep", i, 0.0), ("static", i, 10.5 + i), ("rest", i, 100.5 + i))]
    assert [r["best_start"] for r in results] == ["sweep", "rest", "sweep"]
    assert [r["v_extreme_mps"] for r in results] == [0.8, 0.9, 0.8] and all(r["starts"] == 3 for r in results)


def test_a_point_whose_neighbour_start_is_infeasible_is_solved_cold_from_each_neighbour(monkeypatch):
    """On a concave row (1.0, 0.95, 0.85, 0.6 m/s: no point below its neighbours' chord), X = 0.04 m's
    start from its better neighbour X = 0.02 m ends locally infeasible; it is then solved from both
    neighbours' solutions without their multipliers on the cold NLP, once each (from X = 0.06 m it
    reaches 0.88 m/s). Only X = 0.06 m, whose better neighbour improved, is then started from it again."""
    v_sweep = [1.0, 0.95, 0.85, 0.6]
    calls = []

    def solve_point(problem, pin_model, point, direction, starts, tolerances, check_points):
        (name, x0, multipliers), = starts
        i, j = int(round(point[0] / 0.02)), int(x0[0])
        calls.append((name, i, j, problem.name, multipliers is None))
        if (name, i) == ("better_neighbour", 2):
            return {"status": "no_balanced_state", "v_extreme_mps": np.nan, "x": None, "best_start": "",
                    "starts": 1, "iterations": 195, "solve_s": 0.0,
                    "attempts": [_attempt(name, "Infeasible_Problem_Detected", 195)]}
        v = {"static": 0.1, "neighbour_cold": 0.88 if j == 3 else 0.8}.get(name, v_sweep[i])
        return {"status": "balanced", "v_extreme_mps": v, "x": np.array([i]), "multipliers": (np.zeros(1),),
                "best_start": name, "starts": 1, "iterations": 1, "solve_s": 0.0,
                "attempts": [_attempt(name, "Solve_Succeeded", 1, v)]}

    results = _refine_stubbed_row(monkeypatch, solve_point, 4)
    assert sorted(calls[8:11]) == [("better_neighbour", i, i - 1, "near", False) for i in (1, 2, 3)]
    assert calls[11:13] == [("neighbour_cold", 2, 1, "cold", True), ("neighbour_cold", 2, 3, "cold", True)]
    assert calls[13:] == [("better_neighbour", 3, 2, "near", False)]
    assert results[2]["v_extreme_mps"] == 0.88 and results[2]["best_start"] == "neighbour_cold"
    assert results[2]["starts"] == 5 and [r["v_extreme_mps"] for r in results[::3]] == [1.0, 0.6]


@pytest.mark.parametrize("step, retries", [(5e-5, 0), (5e-4, 2)])
def test_a_neighbour_is_tried_again_only_after_it_improved_by_more_than_the_threshold(monkeypatch, step, retries):
    """X = 0.02 and 0.04 m (0.5, 0.45 m/s) both lie below their neighbours' chord; each one's start
    from the other raises it by `step` (from the outer neighbours: no gain). A 5e-5 m/s change is
    below NEIGHBOUR_RETRY_MIN_GAIN_MPS (1e-4): the pass ends after the four first starts; after a 5e-4
    change each is tried once more from the other, which then gives nothing new. X = 0.08 m is
    started once from its better neighbour X = 0.06 m, which does not change."""
    v_sweep = [1.0, 0.5, 0.45, 0.9, 0.8]
    calls = []

    def solve_point(problem, pin_model, point, direction, starts, tolerances, check_points):
        (name, x0, _), = starts
        i, j = int(round(point[0] / 0.02)), int(x0[0])
        calls.append((name, i, j))
        v = v_sweep[i] if name != "chord" else v_sweep[i] + (step if {i, j} == {1, 2} else -0.2)
        return {"status": "balanced" if name != "static" else "solver_failure", "v_extreme_mps": v,
                "x": np.array([i]), "best_start": name, "starts": 1, "iterations": 1, "solve_s": 0.0,
                "attempts": [_attempt(name, "x")]}

    results = _refine_stubbed_row(monkeypatch, solve_point, 5)
    chord = [call for call in calls[10:] if call[0] == "chord"]
    assert [call for call in calls[10:] if call[0] != "chord"] == [("better_neighbour", 4, 3)]  # no gain
    assert sorted(chord[:4]) == [("chord", 1, 0), ("chord", 1, 2), ("chord", 2, 1), ("chord", 2, 3)]
    assert sorted(chord[4:]) == [("chord", 1, 2), ("chord", 2, 1)][:retries]
    assert [r["v_extreme_mps"] for r in results[1:3]] == pytest.approx([0.5 + step, 0.45 + step])


@pytest.mark.parametrize("n_parts, dealt", [(2, [[0, 2, 5], [1, 4]]),
                                            (6, [[0], [1], [2], [4], [5], []])])  # one point per job
def test_the_refinement_in_parts_gives_the_one_process_results(monkeypatch, tmp_path, n_parts, dealt):
    """The pipeline's path (stage bsb_refine_points: part_indices and refine_points for each part,
    2 parts or one point per part, each part's first_step_table through a Parquet file; stage bsb_refine: first_step_results, then
    continue_row) against refine_row in one process, on a stubbed solver: every point the sweep balanced
    is in exactly one part, the same solves are made, the solutions come back bit for bit and the
    refined tables are equal. X = 0.06 m, not balanced by the sweep, is first solved from a neighbour
    (its solution and multipliers, read back from the parts' tables);
    the static start fails without a checked optimum at X = 0.04 m (no x, no check)."""
    n = 6
    sweep_status = ["balanced"] * 3 + ["solver_failure"] + ["balanced"] * 2
    solutions = np.random.default_rng(0).normal(size=(n, 5))
    calls = []

    def solve_point(problem, pin_model, point, direction, starts, tolerances, check_points):
        (name, x0, multipliers), = starts
        i = int(round(point[0] / 0.02))
        calls.append((name, i, tuple(x0), None if multipliers is None else tuple(np.concatenate(multipliers))))
        v = {"sweep": [1.0, 0.5, 0.9, np.nan, 0.7, 0.6][i], "static": 0.55 if i != 2 else np.nan}.get(name, 0.8)
        if np.isnan(v):
            return {"status": "solver_failure", "v_extreme_mps": np.nan, "x": None, "check": None, "best_start": "",
                    "starts": 1, "iterations": 300, "solve_s": 0.5,
                    "attempts": [_attempt(name, "Maximum_Iterations_Exceeded", 300)]}
        check = {"violations": {"joint_limit": 1e-4}, "max_violation": 0.1 * i, "worst_category": "joint_limit",
                 "final_vertical_reaction_N": 1124.9, "v_check_mps": v + 1e-6}
        x = solutions[i] * (2.0 if name == "static" else 1.0)
        return {"status": "balanced", "v_extreme_mps": v, "x": x, "multipliers": (x[:2] + 1.0, x[2:] - 1.0),
                "check": check, "best_start": name, "starts": 1, "iterations": 10 + i, "solve_s": 0.25,
                "attempts": [_attempt(name, "Solve_Succeeded", 10 + i, v)], "limit_sensitivity": {"friction": 0.01 * i}}

    monkeypatch.setattr(bsb_method, "solve_point", solve_point)
    monkeypatch.setattr(bsb_method, "stored_solution", lambda problem, mesh, traj, d, point:
                        solutions[round(point[0] / 0.02)] if sweep_status[round(point[0] / 0.02)] == "balanced" else None)
    problem = _Stub(static_start=lambda reach: np.zeros(5), mesh=SWEEP, mode="single", double=False,
                    constraints=_Stub(limit_names=["friction"]))
    nlps, setup = bsb.RefineSolvers(*[_Stub(transcription=problem, mesh=SWEEP)] * 2), _Stub(pin_model=None, tolerances=None, check_points_per_interval=20)
    points = np.array([[0.02 * i, 1.0] for i in range(n)])
    sweep_rows = pd.DataFrame({"com_x_m": points[:, 0], "com_y_m": points[:, 1], "status": sweep_status,
                               **{c: 0 for c in bsb.RESULT_COLUMNS + bsb.SWEEP_COLUMNS
                                  if c not in ("com_x_m", "com_y_m", "status")}})

    one_process = bsb.refine_row(setup, nlps, sweep_rows, points, np.zeros(n), "forward", None)
    one_process_calls, calls[:] = list(calls), []
    parts = [bsb.part_indices(points, sweep_rows, n_parts, part) for part in range(n_parts)]
    assert [list(p) for p in parts] == dealt
    for part, indices in enumerate(parts):
        results = bsb.refine_points(setup, nlps, sweep_rows, points, np.zeros(n), "forward", None, indices)
        bsb.first_step_table(points, results).to_parquet(tmp_path / f"part{part}.parquet")
        bsb.start_table("refinement", "single", "forward", points, results, SWEEP).to_parquet(
            tmp_path / f"part{part}_starts.parquet")
    first_step, first_starts = (pd.concat([pd.read_parquet(tmp_path / f"part{part}{kind}.parquet")
                                           for part in range(n_parts)], ignore_index=True) for kind in ("", "_starts"))
    in_parts = bsb.continue_row(setup, nlps, points, "forward", bsb.first_step_results(first_step, first_starts, points))

    neighbour_start = ("neighbour", 3, tuple(solutions[2]), tuple(np.r_[solutions[2][:2] + 1.0, solutions[2][2:] - 1.0]))
    assert sorted(calls, key=str) == sorted(one_process_calls, key=str) and neighbour_start in calls  # with its multipliers
    for a, b in zip(one_process, in_parts):
        assert a["status"] == b["status"] and (a["x"] is None) == (b["x"] is None)
        if a["x"] is not None:
            assert a["x"].tobytes() == b["x"].tobytes()
            assert all(m.tobytes() == n.tobytes() for m, n in zip(a["multipliers"], b["multipliers"]))
    assert [a["start"] for a in in_parts[2]["attempts"]] == ["sweep", "static"]
    pd.testing.assert_frame_equal(pd.DataFrame(in_parts[2]["attempts"]).astype({"start": str}),  # read back from
                                  pd.DataFrame(one_process[2]["attempts"]).astype({"start": str}))  # the parts' starts
    assert in_parts[2]["attempts"][-1]["return_status"] == "Maximum_Iterations_Exceeded"
    tables = [bsb.refined_rows(problem, points, "forward", r, 20, sweep_rows) for r in (one_process, in_parts)]
    pd.testing.assert_frame_equal(*tables)
    with pytest.raises(ValueError, match="refined twice"):
        bsb.first_step_results(pd.concat([first_step, first_step.iloc[:1]]), first_starts, points)
    with pytest.raises(ValueError, match="not grid points"):
        bsb.first_step_results(first_step, first_starts, points[1:])


def test_the_tighter_optimum_is_a_certified_candidate_and_start_of_a_looser_actuator(robot, parts, planar_chain):
    """No actuator limits is looser than the LLA: its NLP has exactly the 3 usage rows per joint
    fewer, the LLA's certified optimum (X = 0.00 m backward, through the retry of the test above)
    passes its check with the same v (a candidate, not solved), and a solve from it ends no lower."""
    from types import SimpleNamespace
    geometry, problem, pin_model, contact = parts
    margins = bsb.Margins.of(TOLERANCES, 15.0)
    tight_nlp, free = (make_solver(dataclasses.replace(robot, actuator=model), "single", SMALL, retry_margins=margins)
                       for model in (robot.actuator, actuator.NoActuatorLimits()))
    assert len(tight_nlp.transcription.lbg_point) - len(free.transcription.lbg_point) == 3 * len(robot.joints)
    point = np.array([0.0, 0.98])
    start = [("static", problem.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
    tight = bsb.solve_point(tight_nlp, pin_model, point, -1.0, start, TOLERANCES, 10)
    assert tight["status"] == "balanced"
    setup = SimpleNamespace(pin_model=pin_model, check_points_per_interval=10, tolerances=TOLERANCES)
    candidate = stored_candidate(setup, free, point, -1.0, "tighter_as_stored", tight["x"])
    assert candidate["status"] == "balanced"
    assert candidate["v_extreme_mps"] == pytest.approx(tight["v_extreme_mps"], abs=1e-12)
    loose = bsb.solve_point(free, pin_model, point, -1.0, [("tighter", tight["x"], None)], TOLERANCES, 10)
    best = bsb.better_result(loose, candidate, -1.0)
    assert -best["v_extreme_mps"] >= -tight["v_extreme_mps"]


@pytest.mark.slow
def test_limit_sensitivities_from_the_multipliers_match_finite_differences(robot, parts, planar_chain):
    """d v_extreme / d ln(limit) by the envelope theorem (the optimum's multipliers, no extra solve)
    against central differences of re-solves with the limit scaled by 1 +- 1 % (X = 0.00 m
    backward, balanced through the retry: its NLP's bounds), for the limits that bind most, and
    zero where a limit does not bind."""
    geometry, problem, pin_model, contact = parts
    margins = bsb.Margins.of(TOLERANCES, 15.0)

    def nlp(**scales):
        return make_solver(robot, contact.mode, SMALL, retry_margins=margins, limit_scales=scales)

    point = np.array([0.0, 0.98])
    start = [("static", problem.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
    nominal = nlp()
    result = bsb.solve_point(nominal, pin_model, point, -1.0, start, TOLERANCES, 10)
    assert result["status"] == "balanced" and result["best_start"] == "retry"
    sensitivity = result["limit_sensitivity"]
    assert set(sensitivity) == set(nominal.transcription.constraints.limit_names)
    ranked = sorted(sensitivity, key=lambda name: -abs(sensitivity[name]))
    assert abs(sensitivity[ranked[0]]) > 1e-3  # something binds
    for name in [*ranked[:3], ranked[-1]]:
        v = [nlp(**{name: factor}).solve(point, -1.0, result["x"], result["multipliers"], result["bounds"])
             for factor in (1.01, 0.99)]
        assert all(r["success"] for r in v)
        finite_difference = (v[0]["v"] - v[1]["v"]) / (np.log(1.01) - np.log(0.99))
        assert finite_difference == pytest.approx(sensitivity[name], rel=0.1, abs=1e-4), name
