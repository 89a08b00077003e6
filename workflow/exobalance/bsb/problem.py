"""The NLP of one contact mode and mesh (paper 000, constraints I-IV), built once, with the grid
point and the direction as parameters.

For a sampled initial COM position r* and a direction d (+1 forward, -1 backward), find joint
trajectories q(t) on [0, t_f] (and in double contact the trailing foot's contact wrench) that
maximize d * COM X velocity at t = 0 subject to
  I   the combined torque-velocity limits (eqs. 9, 12, 13, passive human torque included) and the
      DH joint limits;
  II  contact kinematics (single: leading foot fixed, every body point above the ground; double:
      also the trailing foot pinned at its metatarsal point, heel-up pitch in range);
  III unilateral normal force, friction cone and centre of pressure within the contact (a + b at
      the leading foot, c at the trailing toe patch);
  IV  COM(q(0)) = r*, contacts kept for the whole horizon, static equilibrium at t_f
      (zero joint velocities and accelerations).
Joint trajectories (and the trailing wrench) are clamped B-splines: their convex-hull property
keeps q(t) within the joint limits between the collocation points too, and the constraints are
imposed on a collocation grid denser than the knots (node-only transcriptions
chatter). Torques and the leading foot's wrench come from the chain's inverse dynamics.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from exobalance.bsb.linear_solver import LinearSolver, time_order
from exobalance.bsb.mesh import Mesh
from exobalance.core import codegen
from exobalance.mina.actuator import DHJoint
from exobalance.mina.chain import PlanarChain
from exobalance.mina.workspace import ContactGeometry, ContactKinematics, heel_up_angle

DIRECTIONS = {"forward": 1.0, "backward": -1.0}
_COMPILED_POINT_FUNCTIONS: dict = {}  # see BSBProblem._compiled_point_functions


@dataclass(frozen=True)
class ContactLimits:
    friction: float  # Coulomb coefficient at both feet
    heel_a: float  # m, leading foot sole behind the ankle projection
    toe_b: float  # m, ... in front of it
    patch_c: float  # m, trailing toe patch length, in front of the metatarsal point


@dataclass(frozen=True)
class Margins:
    """How far inside each limit the constraints are imposed at the collocation points (units of
    bsb_check.Tolerances); zero: exactly at the limits."""
    actuator_fraction: float = 0.0
    angle_rad: float = 0.0
    force_N: float = 0.0
    moment_Nm: float = 0.0
    length_m: float = 0.0

    @classmethod
    def of(cls, tolerances, fraction: float) -> "Margins":
        return cls(*(fraction * getattr(tolerances, f) for f in cls.__dataclass_fields__))


def hard_time_limit(max_wall_time_s: float) -> float:
    """The time after which `solve.guarded_solve` kills a solve: IPOPT checks its own wall time limit
    only between iterations, so a solve stuck inside one factorization needs this one."""
    return 2.0 * max_wall_time_s + 10.0


def _wrapped(angle):
    """The angle in (-pi, pi], smoothly (every DH joint range lies inside it)."""
    return ca.atan2(ca.sin(angle), ca.cos(angle))


def closed_chain(chain: PlanarChain, geometry: ContactGeometry) -> ca.Function:
    """Double contact: the configuration q (6) as a function of the independent coordinates
    u = (theta_2, theta_3, theta_4, heel-up pitch of the trailing foot): the trailing foot pinned at
    its metatarsal point, the left leg by two-link inverse kinematics on the knee branch of the
    workspace configurations (workspace.close_double_loop, branch +1)."""
    u = ca.SX.sym("u", 4)
    ang7 = -np.pi / 2 - u[3]
    x7, y7 = ca.vertcat(ca.cos(ang7), ca.sin(ang7)), ca.vertcat(-ca.sin(ang7), ca.cos(ang7))
    ankle = ca.DM([geometry.metatarsal_x, 0.0]) - geometry.metatarsal_local[1] * y7 - chain.params.lengths[6] * x7
    positions, angles = chain.frames(ca.vertcat(u[:3], ca.DM.zeros(3)))
    hip, ang4 = positions[:, 3], angles[3]
    L5, L6 = chain.params.lengths[4:6]
    d = ankle - hip
    dist = ca.norm_2(d)
    ang5 = ca.atan2(d[1], d[0]) + ca.acos((L5 ** 2 + dist ** 2 - L6 ** 2) / (2 * L5 * dist))
    knee = hip + L5 * ca.vertcat(ca.cos(ang5), ca.sin(ang5))
    ang6 = ca.atan2(ankle[1] - knee[1], ankle[0] - knee[0])
    q = ca.vertcat(u[:3], _wrapped(ang5 - ang4), _wrapped(ang6 - ang5), _wrapped(ang7 - ang6))
    return ca.Function("closed_chain", [u], [q])


def limit_names(joints: list[DHJoint], actuator, mode: str) -> list[str]:
    """The limits of an NLP that limit_scales and limit_sensitivities name: each joint's actuator
    torque and speed limit (if the actuator has limits), the friction coefficient (both feet), the
    leading foot's COP limits behind (heel) and ahead of the ankle (toe) and in double contact the
    trailing toe patch's length."""
    names = []
    if actuator.usage(0.0, 0.0, 0.0):
        names += [f"{kind}_{j.name}" for kind in ("torque", "speed") for j in joints]
    names += ["friction", "heel_cop", "toe_cop"]
    return names + (["trailing_patch_cop"] if mode == "double" else [])


def _divided(value, factor):
    """value / factor, and value itself for a factor of exactly 1 (the nominal NLP keeps its graph)."""
    return value if isinstance(factor, float) and factor == 1.0 else value / factor


class BSBProblem:
    """The NLP of one contact mode and mesh, built once; grid point and direction are parameters.
    The splines are over the mode's independent coordinates u: the six DH angles in single contact,
    (theta_2..4, heel-up pitch) in double contact, where `closed_chain` gives the rest.
    At collocation point k the constraints depend on z_k = (u, u', u'', trailing wrench) = A_k x
    only, linear in the control points x.
    assembly: how the derivatives IPOPT needs are made:
      'compiled'  C code for the point constraints g(z) and, in the control values c of the
                  point's knot interval (z = B c), g's Jacobian and the Hessian of lambda' g,
                  gathered and summed into the NLP's (the pipeline's);
      'expanded'  CasADi's automatic derivatives of the NLP expanded to SX (the reference);
      'plain'     CasADi's automatic derivatives of the MX NLP (the benchmark's baseline).
    A cold solver starts from a trajectory alone, a warm one also from a neighbour's multipliers.
    hard_time_limit_s: when `solve.guarded_solve` kills a solve (default: hard_time_limit of IPOPT's
    max_wall_time)."""

    ASSEMBLIES = ("compiled", "expanded", "plain")
    # the adaptive barrier from a primal-dual start too (fewer iterations, the same or larger values:
    # docs/measurements.md); the monotone one stays for a retry whose adaptive solve fails the check
    # (it ends further inside the margins)
    WARM = {"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-6,
            "ipopt.warm_start_mult_bound_push": 1e-6, "ipopt.mu_init": 1e-4, "ipopt.mu_strategy": "adaptive"}
    MONOTONE = {"ipopt.mu_strategy": "monotone"}

    def __init__(self, chain: PlanarChain, joints: list[DHJoint], actuator, contact: ContactKinematics,
                 geometry: ContactGeometry, limits: ContactLimits, mesh: Mesh, ipopt_options: dict | None = None,
                 margins=None, assembly: str = "compiled", retry_margins=None,
                 linear_solver: LinearSolver | None = None, limit_scales: dict | None = None,
                 hard_time_limit_s: float | None = None):
        if assembly not in self.ASSEMBLIES:
            raise ValueError(f"assembly must be one of {self.ASSEMBLIES}, got {assembly!r}")
        self.chain, self.joints, self.actuator, self.contact = chain, joints, actuator, contact
        self.geometry, self.limits, self.mesh = geometry, limits, mesh
        self._arguments = (chain, joints, actuator, contact, geometry, limits, mesh, ipopt_options, margins, assembly,
                           retry_margins)
        self.limit_names = limit_names(joints, actuator, contact.mode)
        unknown = sorted(set(limit_scales or {}) - set(self.limit_names))
        if unknown:
            raise ValueError(f"limit_scales: unknown limits {unknown} (known: {self.limit_names})")
        self.limit_scales = {name: float((limit_scales or {}).get(name, 1.0)) for name in self.limit_names}
        self._sensitivity = None
        self._with_mumps = None
        self.margins = margins or Margins()
        self.double = contact.mode == "double"
        self.weight = chain.params.weight
        self.lift = self._lift()
        n = mesh.n_control
        self.n_u, self.n_wrench = (4, 3) if self.double else (6, 0)
        self.n_x = n * (self.n_u + self.n_wrench)
        self.n_z = 3 * self.n_u + self.n_wrench
        self.control_index, self.local_basis = self._local_collocation()
        self.collocation = self._collocation_matrix()
        self.point, self.lbg_point, self.ubg_point = self._point_constraints(self.margins)
        self.boundary = self._boundary()
        self.lbg, self.ubg = self._bounds(self.lbg_point, self.ubg_point)
        # the bounds of a retry with larger margins everywhere (the same NLP: only the bounds differ)
        self.retry_margins = retry_margins
        self.retry_bounds = self._bounds(*self._point_constraints(retry_margins)[1:]) if retry_margins else None
        self._per_tolerance = {}  # tolerances: the point bounds' change per tolerance of margin (local_retry_bounds)
        # SX, the adaptive barrier, MUMPS's AMF ordering without MC64's permuting scaling: each chosen
        # on measurements (docs/measurements.md, Adopted)
        options = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 500,
                   "ipopt.tol": 1e-8, "ipopt.acceptable_tol": 1e-6, "ipopt.mu_strategy": "adaptive",
                   "ipopt.mumps_pivot_order": 2, "ipopt.mumps_permuting_scaling": 0, **(ipopt_options or {})}
        self.hard_time_limit = (hard_time_limit(float(options.get("ipopt.max_wall_time", np.inf)))
                                if hard_time_limit_s is None else float(hard_time_limit_s))
        self.linear_solver = linear_solver or LinearSolver()
        self.variable_order = time_order(n, self.n_u + self.n_wrench)
        options.update(self.linear_solver.ipopt_options())
        nlp, derivatives = self._assemble(assembly)
        self.solver = ca.nlpsol(f"bsb_{contact.mode}", "ipopt", nlp, {**options, **derivatives})
        self.warm_solver = ca.nlpsol(f"bsb_{contact.mode}_warm", "ipopt", nlp,
                                     {**options, **self.WARM, **derivatives})
        self.monotone_warm_solver = ca.nlpsol(f"bsb_{contact.mode}_warm_monotone", "ipopt", nlp,
                                              {**options, **self.WARM, **self.MONOTONE, **derivatives})
        lower, upper = chain.params.lower, chain.params.upper
        if self.double:  # the convex hull keeps u within its bounds between the points too
            lower, upper = np.r_[lower[:3], 0.0], np.r_[upper[:3], geometry.max_heel_up]
        self.lbx = np.r_[np.repeat(lower, n), np.full(n * self.n_wrench, -np.inf)]
        self.ubx = np.r_[np.repeat(upper, n), np.full(n * self.n_wrench, np.inf)]

    def with_mumps(self) -> "BSBProblem":
        """The same NLP solved with MUMPS (built on first use, then kept; the same hard time limit)."""
        if self._with_mumps is None:
            self._with_mumps = BSBProblem(*self._arguments, linear_solver=LinearSolver("mumps"),
                                          limit_scales=self.limit_scales, hard_time_limit_s=self.hard_time_limit)
        return self._with_mumps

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
            zero, one = (self._point_constraints(m)[1:] for m in (Margins(), Margins.of(tolerances, 1.0)))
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

    def _split(self, z):
        """(u, u', u'', trailing wrench) of a point's z (the wrench is zero in single contact)."""
        n_u = self.n_u
        w = z[3 * n_u:] if self.double else ca.DM.zeros(3)
        return z[:n_u], z[n_u:2 * n_u], z[2 * n_u:3 * n_u], w

    def _boundary(self) -> ca.Function:
        """(x, p) -> (objective, boundary constraints): -d * COM X velocity at t = 0, and COM(q(0))
        = r* and rest at t_f (zero rates of u, hence of q), all = 0."""
        x, p = ca.SX.sym("x", self.n_x), ca.SX.sym("p", 3)  # p: COM X, COM Y at t = 0; direction
        A, n_z = self.collocation, self.n_z
        u0, ud0, udd0, _ = self._split(A[:n_z, :] @ x)
        _, ud_end, udd_end, _ = self._split(A[-n_z:, :] @ x)
        q0, qd0, _ = self.lift(u0, ud0, udd0)
        objective = -p[2] * self.chain.com_velocity(q0, qd0)[0]
        g = ca.vertcat(self.chain.com(q0) - p[:2], ud_end, udd_end)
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
        key = (self.point.serialize(), self.contact.mode, self.control_index.shape[1], self.local_basis[0].size)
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
        name = f"bsb_{self.contact.mode}"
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

    def _lift(self) -> ca.Function:
        """(u, u', u'') -> (q, q', q''): identity in single contact, the closed chain in double."""
        n_u = 4 if self.double else 6
        u, ud, udd = ca.SX.sym("u", n_u), ca.SX.sym("ud", n_u), ca.SX.sym("udd", n_u)
        if not self.double:
            return ca.Function("lift", [u, ud, udd], [u, ud, udd])
        q = closed_chain(self.chain, self.geometry)(u)
        qd = ca.jtimes(q, u, ud)
        qdd = ca.jtimes(qd, u, ud) + ca.jtimes(q, u, udd)
        return ca.Function("lift", [u, ud, udd], [q, qd, qdd])

    def _point_constraints(self, m: Margins, relative=None):
        """g(z) at one collocation point, with its bounds `m` inside the limits: actuator limits,
        leading foot unilateral / friction / COP, body heights, and in double contact the limits of
        the dependent left leg joints and the trailing wrench's. Forces are scaled by the weight.
        The limits are the model's times limit_scales; `relative` (an SX vector over limit_names):
        g(z, relative) with every limit times its entry as well (for limit_sensitivities)."""
        z = ca.SX.sym("z", self.n_z)

        def scale(name):
            factor = self.limit_scales[name]
            return factor if relative is None else factor * relative[self.limit_names.index(name)]

        u, ud, udd, w = self._split(z)  # w: trailing force X, Y (N) at the metatarsal point, moment about it (Nm)
        q, qd, qdd = self.lift(u, ud, udd)
        g, lo, hi = [], [], []

        def add(expr, lower, upper):
            g.append(expr)
            size = expr.shape[0]
            lo.extend(np.broadcast_to(lower, size))
            hi.extend(np.broadcast_to(upper, size))

        # m: imposed at the points, so that the check between them has room
        wrench_upper = -np.r_[[m.force_N] * 3, [m.moment_Nm] * 2] / self.weight
        local = ca.DM(self.geometry.metatarsal_local)
        tau, wrench = self.chain.inverse_dynamics(q, qd, qdd, w[:2], local, w[2])
        # two-sided rows (-1 <= usage <= 1): half the rows of the six one-sided limits, the same set
        usage = []
        for k, j in enumerate(self.joints):
            usage += self.actuator.usage(*self.scaled_actuator_state(j, q[k], qd[k], tau[k], scale))
        add(ca.vertcat(*usage), -1 + m.actuator_fraction, 1 - m.actuator_fraction)
        friction = self.limits.friction * scale("friction")
        add(self._foot_wrench(wrench[0], wrench[1], wrench[2], -self.limits.heel_a * scale("heel_cop"),
                              self.limits.toe_b * scale("toe_cop"), friction), -np.inf, wrench_upper)
        # body points above the ground (workspace.CLEARANCE_FOOT_POINTS: the swing foot plate in single contact)
        add(self.contact.heights(q, 0.0), m.length_m, np.inf)
        if self.double:
            add(q[3:], self.chain.params.lower[3:] + m.angle_rad, self.chain.params.upper[3:] - m.angle_rad)
            # the moment about the metatarsal point of a ground force with its COP on the toe patch
            add(self._foot_wrench(w[0], w[1], w[2], 0.0, self.limits.patch_c * scale("trailing_patch_cop"), friction),
                -np.inf, wrench_upper)
        inputs = [z] if relative is None else [z, relative]
        function = ca.Function("point_constraints", inputs, [ca.vertcat(*g)])
        return function, np.array(lo), np.array(hi)

    def scaled_actuator_state(self, joint: DHJoint, theta, theta_dot, tau, scale=None):
        """joint.actuator_state with its speed and torque limits scaled (`scale`: limit name -> factor,
        default limit_scales): a limit of 2 is half as much usage. The NLP's and the check's."""
        scale = scale or self.limit_scales.__getitem__
        theta_a, rate, tau_a = joint.actuator_state(theta, theta_dot, tau)
        if f"torque_{joint.name}" in self.limit_names:
            rate, tau_a = _divided(rate, scale(f"speed_{joint.name}")), _divided(tau_a, scale(f"torque_{joint.name}"))
        return theta_a, rate, tau_a

    def limit_sensitivities(self, x: np.ndarray, lam_g, direction: float) -> dict[str, float]:
        """d v_extreme / d ln(limit) at the optimum x with its constraint multipliers lam_g, for each
        of limit_names (m/s for a 100 % larger limit; 0: the limit does not bind): by the envelope
        theorem d f* / d s = lam_g' dg/ds, no extra solve; v = -d f."""
        n_points = self.collocation.shape[0] // self.n_z
        if self._sensitivity is None:
            z, relative = ca.SX.sym("z", self.n_z), ca.SX.sym("s", len(self.limit_names))
            lam = ca.SX.sym("lam", len(self.lbg_point))
            g = self._point_constraints(self.margins, relative)[0](z, relative)
            self._sensitivity = ca.Function("limit_sensitivity", [z, lam, relative],
                                            [ca.jacobian(g, relative).T @ lam]).map(n_points)
        Z = np.reshape(np.asarray(self.collocation @ x).ravel(), (n_points, self.n_z)).T
        lam_points = np.asarray(lam_g).ravel()[self.boundary.numel_out(1):]
        per_point = self._sensitivity(Z, lam_points.reshape(n_points, -1).T, np.ones(len(self.limit_names)))
        total = -direction * np.asarray(per_point).sum(axis=1)
        return dict(zip(self.limit_names, map(float, total)))

    def _foot_wrench(self, fx, fy, moment, cop_min, cop_max, mu):
        """Unilateral, friction cone and COP in [cop_min, cop_max] as g <= 0, scaled by the weight.
        `moment` is about the point from which the COP is measured: COP = moment / fy."""
        W = self.weight
        return ca.vertcat(-fy, fx - mu * fy, -fx - mu * fy, moment - cop_max * fy, cop_min * fy - moment) / W

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """The independent coordinates u of a configuration q of this mode."""
        if not self.double:
            return np.asarray(q, float)
        return np.r_[q[:3], heel_up_angle(np.sum(q) + self.chain.params.fixed_joint_1_rad)]

    def static_start(self, q: np.ndarray) -> np.ndarray:
        """Decision variables of the trajectory that stays at q, the trailing foot carrying a third
        of the weight at the middle of its patch."""
        n = self.mesh.n_control
        x = np.repeat(self.coordinates(q), n)
        if self.double:
            share = self.weight / 3
            x = np.r_[x, np.zeros(n), np.full(n, share), np.full(n, share * self.limits.patch_c / 2)]
        return x

    def solve(self, point, direction: float, x0: np.ndarray, multipliers: tuple | None = None,
              bounds: tuple | None = None, monotone: bool = False) -> dict:
        """One IPOPT solve from x0 (and the multipliers (lam_x, lam_g) of a neighbour's solution);
        bounds: (lbg, ubg) other than the nominal ones (a retry's); monotone: a primal-dual start with
        the monotone barrier."""
        start = time.perf_counter()
        lbg, ubg = bounds if bounds is not None else (self.lbg, self.ubg)
        args = {"x0": x0, "p": np.r_[point, direction], "lbx": self.lbx, "ubx": self.ubx, "lbg": lbg, "ubg": ubg}
        solver = self.solver
        if multipliers is not None:
            solver = self.monotone_warm_solver if monotone else self.warm_solver
            args.update(lam_x0=multipliers[0], lam_g0=multipliers[1])
        self.linear_solver.before_solve(self.variable_order)
        sol = solver(**args)
        stats = solver.stats()
        return {"x": np.asarray(sol["x"]).ravel(), "multipliers": (sol["lam_x"], sol["lam_g"]),
                "v": -float(sol["f"]) * direction, "return_status": stats["return_status"],
                "success": bool(stats["success"]), "iterations": int(stats["iter_count"]),
                "solve_s": time.perf_counter() - start}

    def splines(self, x: np.ndarray):
        """(u spline, trailing wrench spline or None) of a solution."""
        n = self.mesh.n_control
        u = self.mesh.spline(x[: self.n_u * n].reshape(self.n_u, n).T)
        w = self.mesh.spline(x[self.n_u * n:].reshape(3, n).T) if self.double else None
        return u, w

    def states(self, x: np.ndarray, times) -> tuple[np.ndarray, ...]:
        """Q, Qd, Qdd (len(times) x 6) and the trailing wrench W (len(times) x 3) of a solution."""
        u, w = self.splines(x)
        lifted = self.lift.map(len(times))(u(times).T, u.derivative(1)(times).T, u.derivative(2)(times).T)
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
