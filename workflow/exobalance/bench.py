"""Benchmark of the BSB sweep (`make bench`): the paper grid solved twice, by a plain baseline and
by the pipeline's method, with wall times, time per NLP, iterations, balanced points and the
largest difference in v_extreme.

baseline: the same formulation and mesh, one cold static start per point, no warm start, the NLP
          in CasADi MX with CasADi's automatic derivatives (no code generation), no per-solve time
          limit, one process: what a researcher would first write.
method:   the pipeline's: NLP built once per mode with compiled point derivatives
          (BSBProblem assembly 'compiled'), continuation sweeps both ways with multiplier warm
          starts plus the static start, the four (mode, direction) sweeps on two worker processes.
Run after the workspace stage (it reads results/workspace/*_grid.parquet):
    python -m exobalance.bench [--config config/config.yaml] [--stride K]
"""
from __future__ import annotations

import argparse
import concurrent.futures
import multiprocessing
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from . import bsb, tables

SWEEPS = [(mode, direction) for mode in ("single", "double") for direction in ("forward", "backward")]


def _sweep(task) -> tuple[pd.DataFrame, float]:
    """One (mode, direction) sweep in this process: (result rows, NLP build seconds)."""
    config, mode, direction, method, stride, root = task
    loaded = {name: tables.load_table(root / path, name) for name, path in config["tables"].items()}
    setup = bsb.Setup.from_config(loaded, config)
    start = time.perf_counter()
    assembly, options = ("compiled", {}) if method else ("plain", {"ipopt.max_wall_time": 1e6})
    problem = setup.problem(mode, bsb.mesh_from_config(config["bsb"]), assembly, **options)
    build_s = time.perf_counter() - start
    grid = pd.read_parquet(root / f"results/workspace/{mode}_grid.parquet")
    points, reach = bsb.grid_points(grid, config["bsb"]["x_window_m"])
    points, reach = points[::stride], reach[::stride]
    _, rows = setup.sweep(problem, points, reach, direction, continuation=method)
    return rows, build_s


def run(config: dict, method: bool, stride: int, root: Path, workers: int) -> dict:
    tasks = [(config, mode, direction, method, stride, root) for mode, direction in SWEEPS]
    start = time.perf_counter()
    if workers == 1:
        outputs = [_sweep(t) for t in tasks]
    else:
        context = multiprocessing.get_context("spawn")  # CasADi solvers are built inside each worker
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            outputs = list(pool.map(_sweep, tasks))
    wall = time.perf_counter() - start
    rows = pd.concat([o[0] for o in outputs], ignore_index=True)
    return {"rows": rows, "wall_s": wall, "build_s": sum(o[1] for o in outputs)}


def report(name: str, result: dict) -> str:
    rows = result["rows"]
    per_point = rows["solve_s"]
    return (f"{name:9s} wall {result['wall_s']:8.1f} s | NLP build {result['build_s']:6.1f} s | points {len(rows)} | "
            f"time per point median {per_point.median():6.2f} s, max {per_point.max():7.2f} s | "
            f"iterations {int(rows['iterations'].sum())} | balanced {int((rows['status'] == 'balanced').sum())}")


def compare(baseline: pd.DataFrame, method: pd.DataFrame) -> str:
    """Largest |v difference| where both are balanced, and whether the method's envelope is equal
    or larger everywhere (balanced wherever the baseline is, with d * v at least as large)."""
    key = ["mode", "direction", "com_x_m", "com_y_m"]
    both = baseline.merge(method, on=key, suffixes=("_base", "_method"))
    sign = np.where(both["direction"] == "forward", 1.0, -1.0)
    solved = (both["status_base"] == "balanced") & (both["status_method"] == "balanced")
    gain = sign * (both["v_extreme_mps_method"] - both["v_extreme_mps_base"])
    lost = (both["status_base"] == "balanced") & (both["status_method"] != "balanced")
    smaller = solved & (gain < -1e-6)
    return (f"largest |v_method - v_baseline| {np.abs(gain[solved]).max() if solved.any() else np.nan:.4f} m/s "
            f"over {int(solved.sum())} points; method envelope smaller at {int(smaller.sum())} points, "
            f"not balanced where the baseline is at {int(lost.sum())} points")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default="config/config.yaml")
    parser.add_argument("--stride", type=int, default=1, help="every K-th grid point only (a quicker look)")
    parser.add_argument("--skip-baseline", action="store_true")
    args = parser.parse_args(argv)
    root = Path.cwd()
    config = yaml.safe_load(Path(args.config).read_text())
    print(f"BSB benchmark: {bsb.mesh_from_config(config['bsb']).label()}, grid stride {args.stride}", flush=True)
    method = run(config, True, args.stride, root, workers=2)
    print(report("method", method), flush=True)
    if not args.skip_baseline:
        baseline = run(config, False, args.stride, root, workers=1)
        print(report("baseline", baseline), flush=True)
        print(f"speed-up {baseline['wall_s'] / method['wall_s']:.2f}x; " + compare(baseline["rows"], method["rows"]))


if __name__ == "__main__":
    main()
