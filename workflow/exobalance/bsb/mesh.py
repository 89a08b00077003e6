"""The trajectory space of the BSB NLPs: clamped B-splines on a graded knot mesh, with the
collocation times at which the constraints are imposed.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline


@dataclass(frozen=True)
class Mesh:
    horizon: float  # s, t_f
    intervals: int  # B-spline knot intervals
    points_per_interval: int  # collocation points per interval (constraints)
    grading: float = 1.0  # knot i at t_f (i / intervals)^grading: > 1 refines near t = 0, where the action is
    degree: int = 3

    @property
    def breakpoints(self) -> np.ndarray:
        return self.horizon * np.linspace(0.0, 1.0, self.intervals + 1) ** self.grading

    @property
    def knots(self) -> np.ndarray:
        return np.r_[[0.0] * self.degree, self.breakpoints, [self.horizon] * self.degree]

    @property
    def n_control(self) -> int:
        return self.intervals + self.degree

    def collocation_times(self, points_per_interval: int | None = None) -> np.ndarray:
        """`points_per_interval` equally spaced times in every knot interval, both ends included."""
        k = points_per_interval or self.points_per_interval
        b = self.breakpoints
        inner = (b[:-1, None] + (b[1:] - b[:-1])[:, None] * np.arange(k)[None, :] / k).ravel()
        return np.r_[inner, self.horizon]

    def time_intervals(self, points_per_interval: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """For each of collocation_times(points_per_interval): the knot interval it lies in or begins,
        and the one it lies in or ends (the two differ only at an inner knot)."""
        k = np.arange(len(self.collocation_times(points_per_interval)))
        n = points_per_interval or self.points_per_interval
        return np.minimum(k // n, self.intervals - 1), np.maximum((k - 1) // n, 0)

    def basis(self, times, derivative: int = 0) -> np.ndarray:
        """Values (len(times) x n_control) of the B-spline basis functions or their derivative."""
        out = np.empty((len(times), self.n_control))
        for j in range(self.n_control):
            coeffs = np.zeros(self.n_control)
            coeffs[j] = 1.0
            spline = BSpline(self.knots, coeffs, self.degree, extrapolate=False)
            out[:, j] = spline.derivative(derivative)(times) if derivative else spline(times)
        return np.nan_to_num(out)

    def local_basis(self, times) -> tuple[np.ndarray, np.ndarray]:
        """(first, values): at times[k] only the basis functions first[k] .. first[k] + degree can
        be nonzero (those of its knot interval; t_f counts to the last one), and values[k, d, j]
        is the d-th derivative (d = 0, 1, 2) of function first[k] + j there."""
        times = np.asarray(times, float)
        first = np.minimum(np.searchsorted(self.breakpoints, times, side="right") - 1, self.intervals - 1)
        local = first[:, None] + np.arange(self.degree + 1)[None, :]
        values = np.empty((len(times), 3, self.degree + 1))
        for d in range(3):
            full = self.basis(times, d)
            values[:, d, :] = np.take_along_axis(full, local, axis=1)
            np.put_along_axis(full, local, 0.0, axis=1)
            if np.any(full):
                raise AssertionError("a basis function is nonzero outside its knot intervals")
        return first, values

    def spline(self, control: np.ndarray) -> BSpline:
        """The trajectory with control points `control` (n_control x k)."""
        return BSpline(self.knots, control, self.degree)

    @classmethod
    def of_row(cls, row) -> "Mesh":
        """The mesh a result table's row was solved on, from its columns horizon_s, intervals,
        points_per_interval, grading (a row of a namedtuple, Series or dict)."""
        return cls.from_config(row._asdict() if hasattr(row, "_asdict") else row)

    @classmethod
    def from_config(cls, mesh: dict) -> "Mesh":
        """The mesh of a config entry {horizon_s, intervals, points_per_interval, grading} (bsb.sweep_mesh,
        bsb.refine.<mode>, an entry of bsb.convergence.meshes; other keys are ignored)."""
        return cls(float(mesh["horizon_s"]), int(mesh["intervals"]), int(mesh["points_per_interval"]),
                   float(mesh["grading"]))

    def label(self) -> str:
        return (f"t_f={self.horizon:g}s, {self.intervals} intervals (grading {self.grading:g}) x "
                f"{self.points_per_interval} points, degree {self.degree}")


MODES = ("single", "double")


@dataclass(frozen=True)
class Meshes:
    """A run's meshes, from its config's bsb section (the one place they are built): the sweep's,
    the refinement's per contact mode (the converged meshes) and the convergence study's per mode,
    in its order. A job's config may hold only some sections (a sweep's has no refinement): the
    others are then empty."""
    sweep: Mesh
    refine: dict  # mode -> Mesh
    convergence: dict  # mode -> list[Mesh]

    @classmethod
    def from_config(cls, bsb: dict) -> "Meshes":
        refine = bsb.get("refine", {})
        study = bsb.get("convergence", {}).get("meshes", [])
        return cls(Mesh.from_config(bsb["sweep_mesh"]),
                   {mode: Mesh.from_config(refine[mode]) for mode in MODES if mode in refine},
                   {mode: [Mesh.from_config(m) for m in study if mode in m.get("modes", MODES)] for mode in MODES})
