"""The condensed KKT solver: its factorization and solve against numpy on KKT systems of IPOPT's
form, its inertia against the eigenvalues, and the BSB optimum it gives against MUMPS's (the
optima on the paper's meshes are compared in the benchmark)."""
import ctypes

import numpy as np
import pytest
from conftest import SMALL, TOLERANCES, make_solver, upright_near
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


class MA27Instance:
    """One linear solver instance driven as IPOPT's MA27 interface drives it: the symbolic
    factorization with a temporary IW; then IW and A of the sizes it asks for (times the init
    factors); a factorization that returns -3 or -4 gets new, larger IW and A (their contents
    lost, the values given again) and is called again; the solves use the last IW and A."""

    def __init__(self, K, order, threshold=1e-5, la_init_factor=5.0, liw_init_factor=5.0):
        self.handle = linear_solver.library()[1]
        linear_solver.configure(order, threshold)
        n = K.shape[0]
        rows, cols = np.nonzero(np.tril(K) + np.eye(n))
        self.values = np.ascontiguousarray(K[rows, cols])
        self.irn, self.icn = (rows + 1).astype(np.intc), (cols + 1).astype(np.intc)
        self.n, self.nz = n, len(self.values)
        self.icntl, self.cntl, self.info = np.zeros(30, np.intc), np.zeros(5), np.zeros(20, np.intc)
        self.ikeep, self.iw1 = np.zeros(3 * n, np.intc), np.zeros(2 * n, np.intc)
        temporary_iw = np.zeros(2 * (2 * self.nz + 3 * n + 1), np.intc)
        self.nsteps, self.maxfrt = ctypes.c_int(), ctypes.c_int()
        iflag, ops = ctypes.c_int(0), ctypes.c_double()
        self.handle.ma27ad_(*self._sizes(), _ints(self.irn), _ints(self.icn), _ints(temporary_iw),
                            ctypes.byref(ctypes.c_int(len(temporary_iw))), _ints(self.ikeep), _ints(self.iw1),
                            ctypes.byref(self.nsteps), ctypes.byref(iflag), _ints(self.icntl), _doubles(self.cntl),
                            _ints(self.info), ctypes.byref(ops))
        assert self.info[0] == 0
        del temporary_iw  # freed, as IPOPT frees it
        self.iw = np.zeros(int(liw_init_factor * self.info[5]), np.intc)
        self.a = np.zeros(max(self.nz, int(la_init_factor * self.info[4])))
        self.reallocations = 0

    def _sizes(self):
        return ctypes.byref(ctypes.c_int(self.n)), ctypes.byref(ctypes.c_int(self.nz))

    def factor(self) -> tuple[int, int]:
        """(negative eigenvalues, flag) of the factorization."""
        while True:
            self.a[:self.nz] = self.values
            self.handle.ma27bd_(*self._sizes(), _ints(self.irn), _ints(self.icn), _doubles(self.a),
                                ctypes.byref(ctypes.c_int(len(self.a))), _ints(self.iw),
                                ctypes.byref(ctypes.c_int(len(self.iw))), _ints(self.ikeep), ctypes.byref(self.nsteps),
                                ctypes.byref(self.maxfrt), _ints(self.iw1), _ints(self.icntl), _doubles(self.cntl),
                                _ints(self.info))
            if self.info[0] not in (-3, -4):
                return int(self.info[14]), int(self.info[0])
            liw = 2 * self.info[1] if self.info[0] == -3 else 2 * len(self.iw)
            la = 2 * self.info[1] if self.info[0] == -4 else 2 * len(self.a)
            self.iw, self.a = np.full(liw, -7, np.intc), np.full(la, np.nan)  # new arrays, not IPOPT's old ones
            self.reallocations += 1

    def solve(self, rhs) -> np.ndarray:
        x, work = np.array(rhs, float), np.zeros(max(1, self.maxfrt.value))
        self.handle.ma27cd_(ctypes.byref(ctypes.c_int(self.n)), _doubles(self.a), ctypes.byref(ctypes.c_int(len(self.a))),
                            _ints(self.iw), ctypes.byref(ctypes.c_int(len(self.iw))), _doubles(work),
                            ctypes.byref(self.maxfrt), _doubles(x), _ints(self.iw1), ctypes.byref(self.nsteps),
                            _ints(self.icntl), _ints(self.info))
        return x


def _ints(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_int))


def _doubles(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def factor_and_solve(K, order, rhs, threshold=1e-5):
    """(solution, negative eigenvalues, flag) through the MA27 calls IPOPT makes."""
    instance = MA27Instance(K, order, threshold)
    negatives, flag = instance.factor()
    return instance.solve(rhs), negatives, flag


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


def test_a_factorization_short_of_memory_asks_for_more_and_then_equals_one_with_enough():
    rng = np.random.default_rng(5)
    K, order = ipopt_kkt(rng, active=0.6)
    rhs = rng.normal(size=K.shape[0])
    reference = factor_and_solve(K, order, rhs)
    short = MA27Instance(K, order, la_init_factor=0.0, liw_init_factor=0.01)
    negatives, flag = short.factor()
    assert short.reallocations >= 2  # IW, then A
    assert (negatives, flag) == reference[1:]
    np.testing.assert_array_equal(short.solve(rhs), reference[0])


def test_live_instances_interleaved_each_give_what_they_give_alone():
    """More instances alive at once than any fixed number of kept states, each factored and solved
    again in turn with new values (as IPOPT's iterations do): every solution equals that of the same
    system solved by a fresh instance alone, bit for bit."""
    rng = np.random.default_rng(7)
    systems = [ipopt_kkt(rng, n_control=8 + k % 5, inequalities=20 + k, active=0.4) for k in range(20)]
    rhs = [rng.normal(size=K.shape[0]) for K, _ in systems]
    rounds = [1.0, 2.0, 0.5]

    def scaled(K, factor):  # new values on the same structure: the variables' diagonal
        K = K.copy()
        K[np.diag_indices(K.shape[0])] *= np.where(np.diag(K) > 0, factor, 1.0)
        return K

    alone = [[factor_and_solve(scaled(K, f), order, b)[0] for f in rounds] for (K, order), b in zip(systems, rhs)]
    live = [MA27Instance(K, order) for K, order in systems]
    for r, f in enumerate(rounds):
        for k in np.random.default_rng(r).permutation(len(live)):
            live[k].values = np.ascontiguousarray(scaled(systems[k][0], f)[live[k].irn - 1, live[k].icn - 1])
            assert live[k].factor()[1] == 0
            np.testing.assert_array_equal(live[k].solve(rhs[k]), alone[k][r])


def test_ipopt_solves_interleaved_with_the_condensed_solver_each_give_what_they_give_alone():
    """Twenty NLPs built at once, each solved in turn with the condensed solver (and configured
    before each solve, as the BSB solver does), give what each gives solved alone."""
    import casadi as ca
    x, c = ca.SX.sym("x", 12), ca.SX.sym("c", 12)
    g = ca.vertcat(*[x[k] + x[k + 1] - x[k + 2] for k in range(10)], ca.sum1(x))
    nlp = {"x": x, "p": c, "f": ca.sumsqr(x - c) + 0.1 * ca.sum1(x ** 4), "g": g}
    options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", **linear_solver.condensed_options()}
    solver = linear_solver.LinearSolver("condensed")
    order = linear_solver.time_order(4, 3)
    bounds = {"lbg": np.r_[np.full(10, -np.inf), 1.0], "ubg": np.r_[np.full(10, 0.5), 1.0]}
    targets = [np.random.default_rng(k).normal(size=12) for k in range(20)]

    def solve(nlpsol, target):
        solver.before_solve(order)
        result = nlpsol(p=target, x0=np.zeros(12), **bounds)
        assert nlpsol.stats()["success"]
        return np.asarray(result["x"]).ravel()

    alone = [solve(ca.nlpsol(f"alone_{k}", "ipopt", nlp, options), t) for k, t in enumerate(targets)]
    live = [ca.nlpsol(f"live_{k}", "ipopt", nlp, options) for k in range(len(targets))]
    for _ in range(2):
        for k in np.random.default_rng(3).permutation(len(live)):
            np.testing.assert_array_equal(solve(live[k], targets[k]), alone[k])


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
def test_the_bsb_optimum_equals_mumpss(robot, parts, planar_chain, mode, point, direction, options):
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
        nlp = make_solver(robot, contact.mode, mesh,
                             options, linear_solver=linear_solver.LinearSolver(name))
        results[name] = nlp.solve(np.array(point), direction, nlp.transcription.static_start(q))
        assert results[name]["success"], (name, results[name]["return_status"])
        violations[name] = bsb_check.check(nlp.transcription, pin_model, results[name]["x"], point, 10, TOLERANCES)["max_violation"]
    assert results["condensed"]["v"] == pytest.approx(results["mumps"]["v"], abs=1e-4)
    assert violations["condensed"] == pytest.approx(violations["mumps"], rel=0.05, abs=0.01)  # the same trajectory


def test_a_breakdown_of_the_condensed_solver_is_solved_again_with_mumps_and_recorded(robot, parts, planar_chain,
                                                                                     monkeypatch):
    """Where every start ends in a breakdown of the step computation (a status IPOPT gives when its
    linear solver fails), the point is solved once more with MUMPS (start "mumps") and not lost;
    where a start passed, or ended otherwise (an iteration limit), there is no such start."""
    geometry, problem, pin_model, contact = parts
    condensed = make_solver(robot, contact.mode, SMALL,
                               linear_solver=linear_solver.LinearSolver("condensed"))
    point = np.array([0.0, 0.98])
    start = [("static", condensed.transcription.static_start(upright_near(planar_chain, contact, point)), None)]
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
