"""Benchmark of the BSB stage (`make bench`): the paper grid solved twice, by a plain baseline and
by the pipeline's method, with wall times, time per point, iterations, balanced points and the
largest difference in v_extreme, all on the converged meshes (bsb.refine).

baseline: the same formulation on the converged mesh, one cold static start per point, no warm
          start, no retry, the NLP in CasADi MX with CasADi's automatic derivatives (no code
          generation), no IPOPT time limit (only the refinement's hard limit on a solve stuck
          inside the linear algebra), the refinement's iteration limit, IPOPT's default
          MUMPS ordering and scaling, one process: what a researcher would first write.
method:   the pipeline's own BSB stages (sweeps, refinement in parts, along the rows; the
          convergence study left out), run by Snakemake on `--cores 2` in a folder of their
          own (results/bench/stride<K>/method_run/) from a copy of the workspace stage's
          results: the same jobs and the same scheduler as `make run`.
Run after the workspace stage (it reads results/workspace/*_grid.parquet):
    python -m exobalance.bsb.bench [--config config/config.yaml] [--stride K] [--run method baseline]
                               [--baseline-workers 2]
Each run's rows go to results/bench/stride<K>/<run>.parquet (wall time and config in the metadata);
the baseline saves every point as it is solved (stride<K>/baseline_parts/), so a killed baseline
run resumes where it stopped when started again with the same settings;
with both present, comparison.parquet there has one row per point and direction, and the points
where the method's envelope is smaller than the baseline's are printed.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from exobalance import bsb
from exobalance.core import processes, provenance, tables

RUNS = {"method": 2, "baseline": 1}  # run name: cores (method: Snakemake's) or worker processes (baseline)
MODES = ("single", "double")
SWEEPS = [(mode, direction) for mode in MODES for direction in ("forward", "backward")]


def _baseline_task(task) -> tuple[pd.DataFrame, float]:
    """The baseline's (mode, direction) task in this process: (its rows, NLP build seconds)."""
    config, mode, direction, stride, root, out = task
    setup, points, reach = _grid_setup(config, mode, stride, root)
    start = time.perf_counter()
    problem = baseline_problem(setup, config["bsb"], mode)
    build_s = time.perf_counter() - start
    part = out / "baseline_parts" / f"{mode}_{direction}.parquet"
    return baseline_rows(setup, problem, points, reach, direction, part, _solved_with(config)), build_s


def _grid_setup(config: dict, mode: str, stride: int, root: Path):
    """(bsb.Setup, grid points, reaching configurations) of a mode's paper grid (every stride-th point)."""
    loaded = {name: tables.load_table(root / path, name) for name, path in config["tables"].items()}
    grid = pd.read_parquet(root / f"results/workspace/{mode}_grid.parquet")
    points, reach = bsb.grid_points(grid, config["bsb"], stride)
    return bsb.Setup.from_config(loaded, config), points, reach


def method_run(config_path: Path, stride: int, root: Path, out: Path, cores: int) -> dict:
    """The pipeline's BSB stages on the grid (every stride-th point, `bsb.grid_stride`), run by
    Snakemake in out/method_run from a copy of root's workspace results: the refined rows of both
    modes, the wall time of that Snakemake call (no NLP build time apart: it is in the jobs)."""
    workdir = (out / "method_run").resolve()
    shutil.rmtree(workdir, ignore_errors=True)
    (workdir / "results").mkdir(parents=True)
    (workdir / "config").symlink_to(root / "config")
    shutil.copytree(root / "results" / "workspace", workdir / "results" / "workspace")
    override = workdir / "bench.yaml"
    override.write_text(yaml.safe_dump({"bsb": {"grid_stride": stride}}))
    def snakemake(*args):  # targets first: --configfile takes every name after it
        subprocess.run([str(Path(sys.executable).parent / "snakemake"), *args, "--snakefile", str(root / "Snakefile"),
                        "--directory", str(workdir), "--cores", str(cores),
                        "--configfile", str(config_path.resolve()), str(override)], check=True)

    snakemake(*[f"results/workspace/MANIFEST.{mode}.sha256" for mode in MODES], "--touch")  # the copy is up to date
    start = time.perf_counter()
    snakemake(*[f"results/bsb/MANIFEST.{mode}.sha256" for mode in MODES])
    wall_s = time.perf_counter() - start
    rows = pd.concat([pd.read_parquet(workdir / f"results/bsb/{mode}.parquet") for mode in MODES], ignore_index=True)
    return {"rows": rows, "wall_s": wall_s, "build_s": np.nan}


def baseline_problem(setup: bsb.Setup, bsb_config: dict, mode: str) -> bsb.BSBProblem:
    """The baseline's NLP: the converged mesh, CasADi's automatic derivatives in MX ("plain"), no
    retry, IPOPT's default MUMPS ordering and permuting scaling (7: automatic choice), the
    refinement's iteration limit, no IPOPT time limit."""
    options = {"ipopt.max_wall_time": 1e6, "ipopt.mumps_pivot_order": 7, "ipopt.mumps_permuting_scaling": 7,
               "ipopt.max_iter": int(bsb_config["refine"]["max_iterations"])}
    problem = dataclasses.replace(setup, retry_margins=None).problem(
        mode, bsb.Mesh.from_config(bsb_config["refine"][mode]), "plain", **options)
    # but the refinement's hard limit: a solve stuck inside one MUMPS factorization (single
    # X = -0.32 m forward: over 100 min) would otherwise never end
    problem.hard_time_limit = bsb.hard_time_limit(float(bsb_config["refine"]["max_wall_time_s"]))
    return problem


def baseline_rows(setup: bsb.Setup, problem: bsb.BSBProblem, points: np.ndarray, reach: np.ndarray,
                  direction: str, part: Path, solved_with: dict) -> pd.DataFrame:
    """The baseline's rows: one cold static start per point (bsb.sweep_row without continuation),
    each point's row with its seconds (`elapsed_s`: solve and check) saved to `part` as soon as it
    is solved, so that a killed benchmark (the full grid takes hours) resumes where it stopped;
    a part from other settings (`solved_with`) is discarded."""
    key = ["com_x_m", "com_y_m"]
    settings = json.loads(json.dumps(solved_with, sort_keys=True, default=str))  # as stored
    rows = pd.read_parquet(part) if part.is_file() and provenance.read_provenance(part) == settings else None
    for i in np.argsort(points[:, 0]):
        if rows is not None and (np.isclose(rows[key].to_numpy(), points[i]).all(axis=1)).any():
            continue
        start = time.perf_counter()
        result = bsb.sweep_row(problem, setup.pin_model, points[i:i + 1], reach[i:i + 1], bsb.DIRECTIONS[direction],
                               setup.tolerances, setup.check_points_per_interval, continuation=False)
        row = bsb.result_rows(problem, points[i:i + 1], direction, result, setup.check_points_per_interval)
        rows = pd.concat([rows, row.assign(elapsed_s=time.perf_counter() - start)], ignore_index=True)
        part.parent.mkdir(parents=True, exist_ok=True)
        provenance.write_table(rows, part, solved_with)
    order = pd.DataFrame(points, columns=key).round(9)
    rounded = rows.assign(**{k: rows[k].round(9) for k in key})
    return order.merge(rounded, on=key, how="left", validate="one_to_one")[rows.columns]


def baseline_run(config: dict, stride: int, root: Path, workers: int, out: Path) -> dict:
    """The baseline's rows, wall time and NLP build seconds: its build time plus its points' seconds
    (one process: the wall time, also when resumed)."""
    tasks = [(config, mode, direction, stride, root, out) for mode, direction in SWEEPS]
    if workers == 1:
        outputs = [_baseline_task(t) for t in tasks]
    else:
        context = multiprocessing.get_context("spawn")  # CasADi solvers are built inside each worker
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context, initializer=processes.die_with_parent,
                                                    initargs=(os.getpid(),)) as pool:
            outputs = list(pool.map(_baseline_task, tasks))
    rows = pd.concat([o[0] for o in outputs], ignore_index=True)
    build_s = sum(o[1] for o in outputs)
    return {"rows": rows, "wall_s": build_s + rows["elapsed_s"].sum(), "build_s": build_s}


def report(name: str, result: dict) -> str:
    """One line: wall time, build time, time and iterations per point (both levels' for the method)."""
    rows = result["rows"]
    sweep = [c for c in ("sweep_solve_s", "sweep_iterations") if c in rows]
    per_point = rows["solve_s"] + (rows["sweep_solve_s"] if sweep else 0.0)
    iterations = rows["iterations"].sum() + (rows["sweep_iterations"].sum() if sweep else 0)
    build = "in the jobs" if np.isnan(result["build_s"]) else f"{result['build_s']:6.1f} s"
    return (f"{name:9s} wall {result['wall_s']:8.1f} s | NLP build {build} | points {len(rows)} | "
            f"time per point median {per_point.median():6.2f} s, max {per_point.max():7.2f} s | "
            f"iterations {int(iterations)} | balanced {int((rows['status'] == 'balanced').sum())}")


def compare(baseline: pd.DataFrame, method: pd.DataFrame) -> pd.DataFrame:
    """One row per point and direction of both runs: statuses, v_extreme, gain = d * (v_method -
    v_baseline), and `method_worse` where the baseline is balanced and the method is not or has
    a smaller d * v."""
    key = ["mode", "direction", "com_x_m", "com_y_m"]
    columns = key + ["status", "v_extreme_mps", "best_start", "iterations", "solve_s"]
    both = baseline[columns].merge(method[columns], on=key, suffixes=("_baseline", "_method"))
    sign = np.where(both["direction"] == "forward", 1.0, -1.0)
    both["gain_mps"] = sign * (both["v_extreme_mps_method"] - both["v_extreme_mps_baseline"])
    base_balanced = both["status_baseline"] == "balanced"
    lost = base_balanced & (both["status_method"] != "balanced")
    both["method_worse"] = lost | (base_balanced & (both["gain_mps"] < -1e-6))
    return both


def summary(comparison: pd.DataFrame) -> str:
    solved = comparison["gain_mps"].notna()
    smaller = comparison["method_worse"] & solved
    lost = comparison["method_worse"] & ~solved
    largest = comparison["gain_mps"][solved].abs().max() if solved.any() else np.nan
    return (f"largest |v_method - v_baseline| {largest:.4f} m/s over {int(solved.sum())} points; method envelope "
            f"smaller at {int(smaller.sum())} points, not balanced where the baseline is at {int(lost.sum())} points")


# bsb.refine keys that are not part of the problem both runs solve: how many jobs the pipeline
# splits the refinement into, and which modes the method adds its rest start in (the baseline has
# one cold start whatever they say)
METHOD_ONLY_REFINE_KEYS = ("parts", "rest_start_modes")


def _solved_with(config: dict) -> dict:
    """The parts of a config that the BSB problems depend on (not the convergence study's, other
    stages' or METHOD_ONLY_REFINE_KEYS)."""
    parts = {k: config[k] for k in ("tables", "physics", "model", "actuator", "workspace")}
    bsb_config = {k: v for k, v in config["bsb"].items() if k != "convergence"}
    bsb_config["refine"] = {k: v for k, v in bsb_config.get("refine", {}).items()
                            if k not in METHOD_ONLY_REFINE_KEYS}
    return {**parts, "bsb": bsb_config}


def save(rows: pd.DataFrame, path: Path, info: dict) -> None:
    provenance.write_table(rows, path, {"stage": "bench", "dependencies": provenance.dependency_versions(), **info})
    provenance.write_manifest(path.parent / f"MANIFEST.{path.stem}.sha256", [path])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default="config/config.yaml")
    parser.add_argument("--stride", type=int, default=1, help="every K-th grid point only (a quicker look)")
    parser.add_argument("--run", nargs="+", choices=RUNS, default=list(RUNS), help="which runs (default both)")
    parser.add_argument("--out", default="results/bench", help="folder for the rows (stride<K>/<run>.parquet)")
    parser.add_argument("--baseline-workers", type=int, default=RUNS["baseline"],
                        help="processes for the baseline's four (mode, direction) tasks; its wall time stays "
                             "one process's (build plus the points' seconds), this only gets it sooner")
    args = parser.parse_args(argv)
    root, out = Path.cwd(), Path(args.out) / f"stride{args.stride}"
    config = yaml.safe_load(Path(args.config).read_text())
    meshes = "; ".join(f"{mode} {bsb.Mesh.from_config(config['bsb']['refine'][mode]).label()}" for mode in ("single", "double"))
    print(f"BSB benchmark on the converged meshes ({meshes}), grid stride {args.stride}", flush=True)
    for name in args.run:
        workers = args.baseline_workers if name == "baseline" else RUNS[name]
        result = (method_run(Path(args.config), args.stride, root, out, workers) if name == "method"
                  else baseline_run(config, args.stride, root, workers, out))
        print(report(name, result), flush=True)
        save(result["rows"], out / f"{name}.parquet", {"run": name, "stride": args.stride, "wall_s": result["wall_s"],
                                                      "build_s": result["build_s"], "config": config})
        if name == "baseline":  # complete: a new baseline run starts afresh
            shutil.rmtree(out / "baseline_parts", ignore_errors=True)
    if all((out / f"{name}.parquet").is_file() for name in RUNS):
        runs = {name: pd.read_parquet(out / f"{name}.parquet") for name in RUNS}
        info = {name: provenance.read_provenance(out / f"{name}.parquet") for name in RUNS}
        if _solved_with(info["method"]["config"]) != _solved_with(info["baseline"]["config"]):
            print(f"not compared: {out}'s method and baseline rows come from different configs; rerun both")
            return
        walls = {name: info[name]["wall_s"] for name in RUNS}
        comparison = compare(runs["baseline"], runs["method"])
        save(comparison, out / "comparison.parquet", {"stride": args.stride})
        print(f"speed-up {walls['baseline'] / walls['method']:.2f}x; " + summary(comparison))
        worse = comparison[comparison["method_worse"]]
        if len(worse):
            print("where the method's envelope is smaller:")
            print(worse[["mode", "direction", "com_x_m", "status_baseline", "v_extreme_mps_baseline", "status_method",
                         "v_extreme_mps_method", "gain_mps"]].to_string(index=False))


if __name__ == "__main__":
    main()
