"""IPOPT's linear solver for the BSB NLPs' KKT systems: the condensed KKT solver
(condensed_kkt.c, loaded through IPOPT's MA27 interface: it eliminates the slacks and the inactive
inequality rows onto the control points and factors the rest, banded in time order), MUMPS, or an
HSL solver from a library the user has."""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import casadi as ca
import numpy as np

from exobalance.core import codegen

SOURCE = Path(__file__).with_name("condensed_kkt.c")
HSL_SOLVERS = ("ma27", "ma57", "ma77", "ma86", "ma97")
NAMES = ("condensed", "mumps", *HSL_SOLVERS)


@dataclass(frozen=True)
class LinearSolver:
    """name: 'condensed', 'mumps' or an HSL solver (HSL_SOLVERS) from the library `hsllib`;
    condensed_threshold: see `configure`."""
    name: str = "mumps"
    hsllib: str | None = None
    condensed_threshold: float = 1e-5

    def __post_init__(self):
        if self.name not in NAMES:
            raise ValueError(f"linear solver must be one of {NAMES}, got {self.name!r}")
        if self.name in HSL_SOLVERS and not (self.hsllib and Path(self.hsllib).is_file()):
            raise ValueError(f"linear solver {self.name} needs the HSL library: hsllib = {self.hsllib!r} is not a file")

    @classmethod
    def from_config(cls, bsb: dict) -> "LinearSolver":
        return cls(bsb["linear_solver"], bsb.get("hsllib"), float(bsb["condensed_threshold"]))

    def ipopt_options(self) -> dict:
        if self.name == "condensed":
            return condensed_options()
        if self.name in HSL_SOLVERS:
            return {"ipopt.linear_solver": self.name, "ipopt.hsllib": self.hsllib}
        return {"ipopt.linear_solver": "mumps"}

    def before_solve(self, order: np.ndarray) -> None:
        """Tell the condensed solver the next solve's variables (no-op for the others)."""
        if self.name == "condensed":
            configure(order, self.condensed_threshold)


@cache
def library() -> tuple[str, ctypes.CDLL]:
    """(path, handle) of the compiled solver; IPOPT's dlopen of the same path gets this handle.
    It is linked to the BLAS of the CasADi wheel (for dsyrk), which IPOPT uses too."""
    blas = Path(ca.__file__).parent
    path = codegen.compile_library(SOURCE, "condensed_kkt", ("-O3",),
                                   (str(blas / "libcasadi-tp-openblas.so"), f"-Wl,-rpath,{blas}"))
    handle = ctypes.CDLL(str(path))
    handle.condensed_configure.argtypes = [ctypes.c_int, ctypes.POINTER(ctypes.c_int), ctypes.c_double]
    handle.condensed_configure.restype = ctypes.c_int
    return str(path), handle


def condensed_options() -> dict:
    """The nlpsol options that make IPOPT use the condensed solver."""
    return {"ipopt.linear_solver": "ma27", "ipopt.hsllib": library()[0], "ipopt.linear_system_scaling": "none"}


def configure(order: np.ndarray, threshold: float) -> None:
    """The next solves' variables: order[k] is the variable factored k-th (the n_x of the NLP),
    threshold the effective row diagonal above which (-threshold < d < 0) a row stays factorised."""
    order = np.ascontiguousarray(order, dtype=np.intc)
    pointer = order.ctypes.data_as(ctypes.POINTER(ctypes.c_int))
    if library()[1].condensed_configure(len(order), pointer, float(threshold)) != 0:
        raise ValueError("the order must be a permutation of the variables")


def time_order(n_control: int, n_coordinates: int) -> np.ndarray:
    """The control points in time order, for variables stored coordinate by coordinate
    (variable c n_control + k is coordinate c's k-th control point)."""
    return (np.arange(n_coordinates)[None, :] * n_control + np.arange(n_control)[:, None]).ravel()
