"""The condensed KKT solver: its factorization and solve against numpy on KKT systems of IPOPT's
form, its inertia against the eigenvalues, and the BSB optimum it gives against MUMPS's (the
optima on the paper's meshes are compared in the benchmark)."""
import ctypes

import numpy as np
import pytest
from conftest import SMALL, TOLERANCES, upright_near
from exobalance import bsb
from exobalance.bsb import check as bsb_check
from exobalance.bsb import linear_solver
from exobalance.mina import workspace as ws


def ipopt_kkt(rng, n_control=12, n_coordinates=3, inequalities=40, equalities=4, active=0.3, indefinite=0.0,
              extra_slacks=False):
    """A KKT matrix laid out as IPOPT's (x, slacks, equality rows, inequality rows), the variables
    stored coordinate by coordinate, each row on four neighbouring control points; `active` of the
    slacks with barrier weights 1e6-1e9 (nearly active rows), the rest 1e-3-1e2. extra_slacks:
    after x, two more slack-like variables per row (coupled to it by -1 and +1, a positive
    diagonal), as a problem with elastic variables per row would have."""
    n_x = n_control * n_coordinates
    var = lambda k, c: c * n_control + k  # noqa: E731
    n_p = 2 * (inequalities + equalities) if extra_slacks else 0
    n = n_x + n_p + 2 * inequalities + equalities
    K = np.zeros((n, n))
    for k in range(n_control):
        for c in range(n_coordinates):
            for k2 in range(max(0, k - 3), k + 1):
                for c2 in range(n_coordinates):
                    if (k, c) != (k2, c2):
                        K[var(k, c), var(k2, c2)] = K[var(k2, c2), var(k, c)] = 0.3 * rng.normal()
    K[:n_x, :n_x] += np.diag(5.0 + rng.random(n_x) - indefinite * 10 * rng.random(n_x))
    for r in range(inequalities + equalities):
        k0 = rng.integers(0, n_control - 3)
        variables = [var(k, c) for k in range(k0, k0 + 4) for c in range(n_coordinates) if rng.random() < 0.7]
        row = n_x + n_p + r  # an equality row (r >= inequalities)
        if r < inequalities:
            slack, row = n_x + n_p + r, n_x + n_p + inequalities + equalities + r
            K[slack, slack] = 10 ** rng.uniform(6, 9) if rng.random() < active else 10 ** rng.uniform(-3, 2)
            K[row, slack] = K[slack, row] = -1.0
            K[row, row] = -1e-9 * rng.integers(0, 2)
        for v in variables or [var(k0, 0)]:
            K[row, v] = K[v, row] = rng.normal()
        if extra_slacks:
            for sign, p in ((-1.0, n_x + 2 * r), (1.0, n_x + 2 * r + 1)):
                K[p, p] = 10 ** rng.uniform(-2, 4)
                K[row, p] = K[p, row] = sign
    return K, linear_solver.time_order(n_control, n_coordinates)


def factor_and_solve(K, order, rhs, threshold=1e-5):
    """(solution, negative eigenvalues, flag) through the MA27 calls IPOPT makes, on K's lower
    triangle with every diagonal entry in the structure."""
    handle = linear_solver.library()[1]
    linear_solver.configure(order, threshold)
    n = K.shape[0]
    rows, cols = np.nonzero(np.tril(K) + np.eye(n))
    values = np.ascontiguousarray(K[rows, cols])
    irn, icn = (rows + 1).astype(np.intc), (cols + 1).astype(np.intc)
    ints = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_int))  # noqa: E731
    doubles = lambda a: a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))  # noqa: E731
    icntl, cntl, info = np.zeros(30, np.intc), np.zeros(5), np.zeros(20, np.intc)
    iw, ikeep, iw1 = np.zeros(len(values) + 8, np.intc), np.zeros(3 * n, np.intc), np.zeros(2 * n, np.intc)
    N, NZ, LIW, LA = (ctypes.c_int(v) for v in (n, len(values), len(iw), len(values)))
    nsteps, iflag, maxfrt, ops = ctypes.c_int(), ctypes.c_int(0), ctypes.c_int(), ctypes.c_double()
    by = ctypes.byref
    handle.ma27ad_(by(N), by(NZ), ints(irn), ints(icn), ints(iw), by(LIW), ints(ikeep), ints(iw1), by(nsteps),
                   by(iflag), ints(icntl), doubles(cntl), ints(info), by(ops))
    assert info[0] == 0
    handle.ma27bd_(by(N), by(NZ), ints(irn), ints(icn), doubles(values), by(LA), ints(iw), by(LIW), ints(ikeep),
                   by(nsteps), by(maxfrt), ints(iw1), ints(icntl), doubles(cntl), ints(info))
    negatives, flag = int(info[14]), int(info[0])
    x, work = np.array(rhs, float), np.zeros(n)
    handle.ma27cd_(by(N), doubles(values), by(LA), ints(iw), by(LIW), doubles(work), by(maxfrt), doubles(x),
                   ints(iw1), by(nsteps), ints(icntl), ints(info))
    return x, negatives, flag


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("indefinite", [0.0, 1.0])
@pytest.mark.parametrize("extra_slacks", [False, True])
def test_solution_and_inertia_equal_numpys(seed, indefinite, extra_slacks):
    rng = np.random.default_rng(seed)
    K, order = ipopt_kkt(rng, indefinite=indefinite, extra_slacks=extra_slacks)
    rhs = rng.normal(size=K.shape[0])
    x, negatives, flag = factor_and_solve(K, order, rhs)
    assert flag == 0
    assert negatives == int(np.sum(np.linalg.eigvalsh(K) < 0))
    reference = np.linalg.solve(K, rhs)
    np.testing.assert_allclose(x, reference, atol=1e-9 * np.abs(reference).max())


def test_the_threshold_moves_rows_between_the_band_and_the_condensation_without_changing_the_solution():
    rng = np.random.default_rng(11)
    K, order = ipopt_kkt(rng)
    rhs = rng.normal(size=K.shape[0])
    for threshold in (1e-12, 1e-5, 1.0):
        x, negatives, _ = factor_and_solve(K, order, rhs, threshold)
        np.testing.assert_allclose(x, np.linalg.solve(K, rhs), atol=1e-8 * np.abs(x).max())


def test_a_singular_system_is_reported_so_that_ipopt_perturbs_it():
    rng = np.random.default_rng(3)
    K, order = ipopt_kkt(rng, equalities=2)
    n_x, equality_rows = len(order), slice(len(order) + 40, len(order) + 42)
    K[equality_rows, :] = 0.0
    K[:, equality_rows] = 0.0
    K[n_x + 40, :n_x] = K[:n_x, n_x + 40] = K[n_x + 41, :n_x] = K[:n_x, n_x + 41] = 1.0  # two equal rows
    _, _, flag = factor_and_solve(K, order, np.ones(K.shape[0]))
    assert flag == 3


def test_the_order_must_be_a_permutation():
    with pytest.raises(ValueError, match="permutation"):
        linear_solver.configure(np.array([0, 0, 1]), 1e-5)


def test_an_hsl_solver_without_its_library_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="hsllib"):
        linear_solver.LinearSolver("ma57", str(tmp_path / "libhsl.so"))
    assert linear_solver.LinearSolver("mumps").ipopt_options() == {"ipopt.linear_solver": "mumps"}


@pytest.mark.parametrize("mode,point,direction,options", [
    ("single", (0.0, 0.98), 1.0, {}), ("single", (0.02, 0.98), -1.0, {}), ("double", (-0.02, 0.98), 1.0, {}),
    ("single", (0.0, 0.98), 1.0, {"ipopt.start_with_resto": "yes"})])  # through IPOPT's restoration phase
def test_the_bsb_optimum_equals_mumpss(parts, planar_chain, mode, point, direction, options):
    geometry, problem, pin_model, contact = parts
    mesh = bsb.Mesh(horizon=1.5, intervals=8, points_per_interval=3, grading=1.5)
    contact = ws.ContactKinematics(planar_chain, geometry, mode)
    if mode == "double":
        seed = ws.close_double_loop(planar_chain, geometry, np.array([[0.05], [0.0], [-1.88]]), np.array([0.5]))[0]
        q = ws.COMReach(planar_chain, contact).solve(np.array(point), seed)
    else:
        q = upright_near(planar_chain, contact, point)
    results, violations = {}, {}
    for name in ("mumps", "condensed"):
        nlp = bsb.BSBProblem(planar_chain, problem.joints, problem.actuator, contact, geometry, problem.limits, mesh,
                             options, linear_solver=linear_solver.LinearSolver(name))
        results[name] = nlp.solve(np.array(point), direction, nlp.static_start(q))
        assert results[name]["success"], (name, results[name]["return_status"])
        violations[name] = bsb_check.check(nlp, pin_model, results[name]["x"], point, 10, TOLERANCES)["max_violation"]
    assert results["condensed"]["v"] == pytest.approx(results["mumps"]["v"], abs=1e-4)
    assert violations["condensed"] == pytest.approx(violations["mumps"], rel=0.05, abs=0.01)  # the same trajectory


def test_a_breakdown_of_the_condensed_solver_is_solved_again_with_mumps_and_recorded(parts, planar_chain,
                                                                                     monkeypatch):
    """Where every start ends in a breakdown of the step computation (a status IPOPT gives when its
    linear solver fails), the point is solved once more with MUMPS (start "mumps") and not lost;
    where a start passed, or ended otherwise (an iteration limit), there is no such start."""
    geometry, problem, pin_model, contact = parts
    condensed = bsb.BSBProblem(planar_chain, problem.joints, problem.actuator, contact, geometry, problem.limits, SMALL,
                               linear_solver=linear_solver.LinearSolver("condensed"))
    point = np.array([0.0, 0.98])
    start = [("static", condensed.static_start(upright_near(planar_chain, contact, point)), None)]
    solve = condensed.solve
    monkeypatch.setattr(condensed, "solve", lambda *args, **kwargs: {**solve(*args, **kwargs), "success": False,
                                                                     "return_status": "Error_In_Step_Computation"})
    result = bsb.solve_point(condensed, pin_model, point, 1.0, start, TOLERANCES, 10)
    assert [a["start"] for a in result["attempts"]] == ["static", "mumps"]
    assert result["attempts"][1]["return_status"] == "Solve_Succeeded"
    assert condensed.with_mumps().linear_solver.name == "mumps"
    passed = result["attempts"][1]["max_violation"] <= 1.0  # the check decides, as for any start
    assert (result["status"] == "balanced") == passed and (not passed or result["best_start"] == "mumps")
    monkeypatch.setattr(condensed, "solve", lambda *args, **kwargs: {**solve(*args, **kwargs), "success": False,
                                                                     "return_status": "Maximum_Iterations_Exceeded"})
    result = bsb.solve_point(condensed, pin_model, point, 1.0, start, TOLERANCES, 10)
    assert [a["start"] for a in result["attempts"]] == ["static"] and result["status"] == "solver_failure"
