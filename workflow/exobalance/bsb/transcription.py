"""The BSB NLP of one contact mode transcribed onto a mesh, built once with the grid point and the
direction as parameters.

Joint trajectories (and in double contact the trailing wrench) are clamped B-splines over the
mode's independent coordinates: their convex-hull property keeps u(t) within its bounds between
the collocation points too, and ModeConstraints are imposed on a collocation grid denser than the
knots (node-only transcriptions chatter). At collocation point k the constraints depend on
z_k = A_k x only, linear in the control points x.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp

from exobalance.bsb.constraints import Margins, ModeConstraints
from exobalance.bsb.mesh import Mesh
from exobalance.core import codegen

_COMPILED_POINT_FUNCTIONS: dict = {}  # see Transcription._compiled_point_functions


class Transcription:
    """ModeConstraints on `mesh`: the decision variables x (the splines' control points, coordinate
    by coordinate, then the wrench's), the constraint rows (the boundary equalities, then every
    collocation point's), their bounds inside the limits by `margins` (and by `retry_margins` for a
    retry: the same NLP, other bounds), the NLP (x, p) -> (f, g) with p = (r*, d) and the
    derivatives IPOPT needs, by `assembly`:
      'compiled'  C code for the point constraints g(z) and, in the control values c of the
                  point's knot interval (z = B c), g's Jacobian and the Hessian of lambda' g,
                  gathered and summed into the NLP's (the pipeline's);
      'expanded'  CasADi's automatic derivatives of the NLP expanded to SX (the reference);
      'plain'     CasADi's automatic derivatives of the MX NLP (the benchmark's baseline)."""

    ASSEMBLIES = ("compiled", "expanded", "plain")

    def __init__(self, constraints: ModeConstraints, mesh: Mesh, margins: Margins | None = None,
                 retry_margins: Margins | None = None, assembly: str = "compiled"):
        if assembly not in self.ASSEMBLIES:
            raise ValueError(f"assembly must be one of {self.ASSEMBLIES}, got {assembly!r}")
        self.constraints, self.mesh, self.assembly = constraints, mesh, assembly
        self.mode, self.double = constraints.mode, constraints.double
        self.margins, self.retry_margins = margins or Margins(), retry_margins
        n = mesh.n_control
        self.n_u, self.n_wrench, self.n_z = constraints.n_u, constraints.n_wrench, constraints.n_z
        self.n_x = n * (self.n_u + self.n_wrench)
        self.control_index, self.local_basis = self._local_collocation()
        self.collocation = self._collocation_matrix()
        self.point, self.lbg_point, self.ubg_point = constraints.point_constraints(self.margins)
        self.boundary = self._boundary()
        self.lbg, self.ubg = self._bounds(self.lbg_point, self.ubg_point)
        self.retry_bounds = (self._bounds(*constraints.point_constraints(retry_margins)[1:]) if retry_margins
                             else None)
        self._per_tolerance = {}  # tolerances: the point bounds' change per tolerance of margin (local_retry_bounds)
        self._sensitivity = None
        self.nlp, self.derivatives = self._assemble(assembly)
        params, geometry = constraints.chain.params, constraints.geometry
        lower, upper = params.lower, params.upper
        if self.double:  # the convex hull keeps u within its bounds between the points too
            lower, upper = np.r_[lower[:3], 0.0], np.r_[upper[:3], geometry.max_heel_up]
        self.lbx = np.r_[np.repeat(lower, n), np.full(n * self.n_wrench, -np.inf)]
        self.ubx = np.r_[np.repeat(upper, n), np.full(n * self.n_wrench, np.inf)]

    def _bounds(self, lower_point, upper_point) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) of the NLP: the boundary equalities, then the point bounds at every point
        (one row of lower_point, upper_point for all points, or one per point)."""
        n_boundary, n_points = self.boundary.numel_out(1), len(self.mesh.collocation_times())
        return tuple(np.r_[np.zeros(n_boundary), np.broadcast_to(b, (n_points, len(self.lbg_point))).ravel()]
                     for b in (lower_point, upper_point))

    def local_retry_bounds(self, extra: np.ndarray, tolerances) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) of a local retry (the same NLP, other bounds): at the collocation points of each
        knot interval i with extra[i] > 0 (both its ends) every inequality is imposed extra[i]
        tolerances more inside its limit than the nominal margins (a two-sided row by at most a
        quarter of its range from each side), elsewhere as nominal. The bounds are affine in the
        margins, so the bounds without margins and with one tolerance give every extra."""
        if tolerances not in self._per_tolerance:
            zero, one = (self.constraints.point_constraints(m)[1:] for m in (Margins(), Margins.of(tolerances, 1.0)))
            with np.errstate(invalid="ignore"):  # an infinite bound stays infinite
                self._per_tolerance[tolerances] = [np.where(np.isfinite(z), o - z, 0.0) for z, o in zip(zero, one)]
        d_lower, d_upper = self._per_tolerance[tolerances]
        after, before = self.mesh.time_intervals()
        at_point = np.maximum(extra[after], extra[before])[:, None]
        with np.errstate(invalid="ignore"):  # inf - inf of a one-sided row: fmin and fmax skip the NaN
            quarter = (self.ubg_point - self.lbg_point) / 4
            return self._bounds(np.fmin(self.lbg_point + at_point * d_lower, self.lbg_point + quarter),
                                np.fmax(self.ubg_point + at_point * d_upper, self.ubg_point - quarter))

    def _collocation_matrix(self) -> ca.DM:
        """A (n_z len(times) x n_x, sparse): z_k = A[k n_z:(k + 1) n_z] x, from the points' local
        basis values (`_local_collocation`; the basis values that vanish left out). The control
        points are stored coordinate by coordinate (x = vec of the n_control x n_u matrix, then
        the wrench's)."""
        n_points, span = len(self.control_index), self.mesh.degree + 1
        # z's rows: (u, u', u'') of each coordinate, then the wrench's values
        coordinate = np.r_[np.tile(np.arange(self.n_u), 3), self.n_u + np.arange(self.n_wrench)]
        derivative = np.r_[np.repeat(np.arange(3), self.n_u), np.zeros(self.n_wrench, dtype=int)]
        controls = self.control_index.reshape(n_points, -1, span)[:, coordinate, :]
        values = self.local_basis[:, derivative, :]
        rows = np.broadcast_to((np.arange(n_points)[:, None] * self.n_z + np.arange(self.n_z)[None, :])[:, :, None],
                               values.shape)
        kept = values != 0.0
        A = sp.csc_matrix((values[kept], (rows[kept], controls[kept])), shape=(n_points * self.n_z, self.n_x))
        A.sort_indices()
        return ca.DM(_sparsity(A), A.data)

    def _boundary(self) -> ca.Function:
        """(x, p) -> (objective, boundary constraints) of ModeConstraints.objective_and_boundary, at
        the first and last collocation points (t = 0 and t_f)."""
        x, p = ca.SX.sym("x", self.n_x), ca.SX.sym("p", 3)  # p: COM X, COM Y at t = 0; direction
        A, n_z = self.collocation, self.n_z
        objective, g = self.constraints.objective_and_boundary(A[:n_z, :] @ x, A[-n_z:, :] @ x, p)
        return ca.Function("boundary", [x, p], [objective, g])

    def _assemble(self, assembly: str):
        """The NLP (x, p) -> (f, g) and the nlpsol options with its derivatives."""
        x, p = ca.MX.sym("x", self.n_x), ca.MX.sym("p", 3)
        n_points = self.collocation.shape[0] // self.n_z
        Z = ca.reshape(self.collocation @ x, self.n_z, n_points)
        objective, g_boundary = self.boundary(x, p)
        point = self.point
        if assembly == "compiled":
            point, jacobian, hessian, jacobian_in_z, hessian_in_z = self._compiled_point_functions()
        nlp = ca.Function("nlp", [x, p], [objective, ca.vertcat(g_boundary, ca.vec(point.map(n_points)(Z)))],
                          ["x", "p"], ["f", "g"])
        if assembly != "compiled":
            return (nlp.expand() if assembly == "expanded" else nlp), {}
        n_b = g_boundary.shape[0]
        controls = ca.reshape(x[self.control_index.ravel().tolist()], self.control_index.shape[1], n_points)
        basis = ca.DM(self.local_basis.reshape(n_points, -1).T)
        jacobian_pattern, hessian_pattern = self._structural_products(jacobian_in_z, hessian_in_z)
        jac_g = ca.Function("jac_g", [x, p], [nlp(x, p)[1], self._gathered_jacobian(
            ca.jacobian(g_boundary, x), jacobian.map(n_points)(controls, basis), jacobian.sparsity_out(0),
            jacobian_pattern)], ["x", "p"], ["g", "jac_g_x"])
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp.numel_out(1))
        multipliers = ca.reshape(lam_g[n_b:], len(self.lbg_point), n_points)
        lagrangian = lam_f * objective + ca.dot(lam_g[:n_b], g_boundary)
        hess_l = self._summed_hessian(ca.triu(ca.hessian(lagrangian, x)[0]),
                                      hessian.map(n_points)(controls, basis, multipliers), hessian.sparsity_out(0),
                                      hessian_pattern)
        hess_lag = ca.Function("hess_lag", [x, p, lam_f, lam_g], [hess_l],
                               ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        # nlp_grad (for lam_p) would differentiate g again, through the compiled function: it has no derivatives
        return nlp, {"jac_g": jac_g, "hess_lag": hess_lag, "no_nlp_grad": True,
                             "calc_lam_p": False}

    def _local_collocation(self):
        """(control_index, local_basis): at collocation point k, z_k depends on the control points
        of its knot interval only, x[control_index[k]] (coordinate by coordinate, degree + 1 each),
        through the basis values local_basis[k] (3 derivatives x degree + 1, mesh.local_basis)."""
        first, values = self.mesh.local_basis(self.mesh.collocation_times())
        span, n = self.mesh.degree + 1, self.mesh.n_control
        coordinates = np.arange(self.n_u + self.n_wrench)
        index = (coordinates[None, :, None] * n + first[:, None, None] + np.arange(span)[None, None, :])
        return index.reshape(len(first), -1), values

    def _z_of_controls(self, c, b):
        """z = B(b) c at one point: c its interval's control values (coordinate by coordinate),
        b its local basis values (row by row: derivative d's degree + 1 values, d = 0, 1, 2)."""
        span = self.mesh.degree + 1

        def spline(coordinate, derivative):
            return ca.dot(b[span * derivative:span * (derivative + 1)], c[span * coordinate:span * (coordinate + 1)])

        rows = [spline(i, d) for d in range(3) for i in range(self.n_u)]
        rows += [spline(self.n_u + i, 0) for i in range(self.n_wrench)]
        return ca.vertcat(*rows)

    def _compiled_point_functions(self):
        """Compiled: the point constraints g(z); at a point with z = B c (`_z_of_controls`), the
        Jacobian of g in c and the upper triangle of the Hessian of lambda' g in c, so that the
        NLP's Jacobian is a gather of their nonzeros and its Hessian a sum (cheaper than the products
        blockdiag(J_k) A and A' blockdiag(H_k) A: docs/measurements.md). Common subexpressions are
        eliminated first. Kept per process: the NLPs of one job (its meshes and starts) share them.
        Also the sparsity of g's Jacobian and of the Hessian in z (for `_structural_products`)."""
        key = (self.point.serialize(), self.mode, self.control_index.shape[1], self.local_basis[0].size)
        if key not in _COMPILED_POINT_FUNCTIONS:
            _COMPILED_POINT_FUNCTIONS[key] = self._compile_point_functions()
        return _COMPILED_POINT_FUNCTIONS[key]

    def _compile_point_functions(self):
        """(g, Jacobian, Hessian, the sparsity of g's Jacobian in z, of the Hessian in z)."""
        z, lam = ca.SX.sym("z", self.n_z), ca.SX.sym("lam", len(self.lbg_point))
        c = ca.SX.sym("c", self.control_index.shape[1])
        b = ca.SX.sym("b", self.local_basis[0].size)
        g = self.point(z)
        jacobian = ca.Function("jacobian", [z], [ca.jacobian(g, z)])
        hessian = ca.Function("hessian", [z, lam], [ca.hessian(ca.dot(lam, g), z)[0]])
        z_c = self._z_of_controls(c, b)
        B = ca.jacobian(z_c, c)
        name = f"bsb_{self.mode}"
        functions = [ca.Function(f"{name}_g", [z], [ca.cse(g)]),
                     ca.Function(f"{name}_jac", [c, b], [ca.cse(ca.mtimes(jacobian(z_c), B))]),
                     ca.Function(f"{name}_hess", [c, b, lam], [ca.cse(ca.triu(ca.mtimes([B.T, hessian(z_c, lam), B])))])]
        compiled = codegen.compile_functions(functions, name)
        return (*[compiled[f.name()] for f in functions], jacobian.sparsity_out(0), hessian.sparsity_out(0))

    def _structural_products(self, jacobian_in_z: ca.Sparsity, hessian_in_z: ca.Sparsity):
        """The sparsity patterns (scipy CSC) of blockdiag(J_k) A and triu(A' blockdiag(H_k) A): the
        NLP's derivatives keep exactly these nonzeros (those of a basis value that is zero at a
        point, at the knots, are zero and left out)."""
        n_points = self.collocation.shape[0] // self.n_z
        A = _pattern(self.collocation.sparsity())
        jacobian = (sp.block_diag([_pattern(jacobian_in_z)] * n_points, format="csc") @ A).tocsc()
        hessian = sp.triu(A.T @ sp.block_diag([_pattern(hessian_in_z)] * n_points) @ A).tocsc()
        for m in (jacobian, hessian):
            m.sort_indices()
        return jacobian, hessian

    def _gathered_jacobian(self, boundary: ca.MX, points: ca.MX, point_sparsity: ca.Sparsity,
                           points_pattern) -> ca.MX:
        """The NLP Jacobian: the boundary rows' Jacobian over the points' rows (`points_pattern`),
        its nonzeros gathered in one step from the boundary's and the mapped point Jacobians'
        (`points`, each of point_sparsity; a vertcat of sparse matrices costs two transposes)."""
        n_b, n_rows = boundary.shape[0], len(self.lbg_point)
        target = sp.vstack([_pattern(boundary.sparsity()), points_pattern], format="csc")
        target.sort_indices()
        rows, cols = _triplets(target)
        source = np.empty(target.nnz, dtype=np.int64)
        top = rows < n_b
        source[top] = _nonzero_positions(boundary.sparsity())[rows[top], cols[top]]
        point, local_row = np.divmod(rows[~top] - n_b, n_rows)
        local = _nonzero_positions(point_sparsity)[local_row, self._local_column(point, cols[~top])]
        if np.any(local < 0):
            raise AssertionError("a nonzero of the NLP Jacobian is not one of the point Jacobians'")
        source[~top] = boundary.nnz() + point * point_sparsity.nnz() + local
        return ca.MX(_sparsity(target), ca.vertcat(boundary.nz[:], points.nz[:])[source.tolist()])

    def _summed_hessian(self, boundary: ca.MX, points: ca.MX, point_sparsity: ca.Sparsity, points_pattern) -> ca.MX:
        """The upper triangle of the NLP's Hessian of the Lagrangian: the boundary part's (`boundary`,
        upper triangle) plus the points', each nonzero summed by one constant sparse matrix from theirs
        (`points`: the mapped point Hessians, each of point_sparsity; entries outside points_pattern
        are products with a zero basis value, zero, and left out)."""
        target = ((points_pattern + _pattern(boundary.sparsity())) != 0).astype(float).tocsc()
        target.sort_indices()
        rows, cols = _triplets(target)
        where = -np.ones(target.shape, dtype=np.int64)
        where[rows, cols] = np.arange(target.nnz)
        r, c = _triplets(_pattern(boundary.sparsity()))
        destination = [where[r, c]]
        r, c = _triplets(_pattern(point_sparsity))
        destination.append(where[self.control_index[:, r], self.control_index[:, c]].ravel())
        destination = np.concatenate(destination)
        kept = np.flatnonzero(destination >= 0)
        summation = sp.csc_matrix((np.ones(len(kept)), (destination[kept], kept)), shape=(target.nnz, len(destination)))
        summation.sort_indices()
        values = ca.mtimes(ca.DM(_sparsity(summation), summation.data), ca.vertcat(boundary.nz[:], points.nz[:]))
        return ca.MX(_sparsity(target), values)

    def _local_column(self, point: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """The column of NLP variable `cols` among the control values of collocation point `point`."""
        span = self.mesh.degree + 1
        coordinate, control = np.divmod(cols, self.mesh.n_control)
        offset = control - self.control_index[point, 0]
        if np.any((offset < 0) | (offset >= span)):
            raise AssertionError("a point's constraint depends on a control point outside its interval")
        return coordinate * span + offset

    def limit_sensitivities(self, x: np.ndarray, lam_g, direction: float) -> dict[str, float]:
        """d v_extreme / d ln(limit) at the optimum x with its constraint multipliers lam_g, for each
        of limit_names (m/s for a 100 % larger limit; 0: the limit does not bind): by the envelope
        theorem d f* / d s = lam_g' dg/ds, no extra solve; v = -d f."""
        n_points = self.collocation.shape[0] // self.n_z
        if self._sensitivity is None:
            z, relative = ca.SX.sym("z", self.n_z), ca.SX.sym("s", len(self.constraints.limit_names))
            lam = ca.SX.sym("lam", len(self.lbg_point))
            g = self.constraints.point_constraints(self.margins, relative)[0](z, relative)
            self._sensitivity = ca.Function("limit_sensitivity", [z, lam, relative],
                                            [ca.jacobian(g, relative).T @ lam]).map(n_points)
        Z = np.reshape(np.asarray(self.collocation @ x).ravel(), (n_points, self.n_z)).T
        lam_points = np.asarray(lam_g).ravel()[self.boundary.numel_out(1):]
        per_point = self._sensitivity(Z, lam_points.reshape(n_points, -1).T, np.ones(len(self.constraints.limit_names)))
        total = -direction * np.asarray(per_point).sum(axis=1)
        return dict(zip(self.constraints.limit_names, map(float, total)))

    def static_start(self, q: np.ndarray) -> np.ndarray:
        """Decision variables of the trajectory that stays at q, the trailing foot carrying a third
        of the weight at the middle of its patch."""
        n = self.mesh.n_control
        x = np.repeat(self.constraints.coordinates(q), n)
        if self.double:
            share = self.constraints.weight / 3
            x = np.r_[x, np.zeros(n), np.full(n, share), np.full(n, share * self.constraints.limits.patch_c / 2)]
        return x

    def splines(self, x: np.ndarray):
        """(u spline, trailing wrench spline or None) of a solution."""
        n = self.mesh.n_control
        u = self.mesh.spline(x[: self.n_u * n].reshape(self.n_u, n).T)
        w = self.mesh.spline(x[self.n_u * n:].reshape(3, n).T) if self.double else None
        return u, w

    def states(self, x: np.ndarray, times) -> tuple[np.ndarray, ...]:
        """Q, Qd, Qdd (len(times) x 6) and the trailing wrench W (len(times) x 3) of a solution."""
        u, w = self.splines(x)
        lifted = self.constraints.lift.map(len(times))(u(times).T, u.derivative(1)(times).T, u.derivative(2)(times).T)
        Q, Qd, Qdd = (np.asarray(v).T for v in lifted)
        W = w(times) if w is not None else np.zeros((len(times), 3))
        return Q, Qd, Qdd, W


def _sparsity(matrix) -> ca.Sparsity:
    """The CasADi sparsity of a scipy CSC matrix (sorted indices)."""
    return ca.Sparsity(matrix.shape[0], matrix.shape[1], matrix.indptr.tolist(), matrix.indices.tolist())


def _pattern(sparsity: ca.Sparsity):
    """A CasADi sparsity as a scipy CSC matrix of ones."""
    r, c = sparsity.get_triplet()
    return sp.csc_matrix((np.ones(len(r)), (r, c)), shape=(sparsity.size1(), sparsity.size2()))


def _triplets(matrix) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of a scipy CSC matrix's nonzeros, in its (column-major) order."""
    return matrix.indices, np.repeat(np.arange(matrix.shape[1]), np.diff(matrix.indptr))


def _nonzero_positions(sparsity: ca.Sparsity) -> np.ndarray:
    """(rows x cols) array: the nonzero number of each entry of `sparsity`, -1 for a structural zero."""
    r, c = sparsity.get_triplet()
    positions = -np.ones((sparsity.size1(), sparsity.size2()), dtype=np.int64)
    positions[r, c] = np.arange(len(r))
    return positions
