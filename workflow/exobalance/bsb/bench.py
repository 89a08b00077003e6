"""Benchmark of the BSB stage (`make bench`): the paper grid solved twice, by a plain baseline and
by the pipeline's method, with wall times, time per point, iterations, balanced points and the
largest difference in v_extreme, all on the converged meshes (bsb.refine).

baseline: the same formulation on the converged mesh, one cold static start per point, no warm
          start, no retry, the NLP in CasADi MX with CasADi's automatic derivatives (no code
          generation), no IPOPT time limit (only the refinement's hard limit on a solve stuck
          inside the linear algebra), the refinement's iteration limit, IPOPT's default
          MUMPS ordering and scaling, one process: what a researcher would first write.
method:   the pipeline's two levels: continuation sweeps both ways on the coarse sweep mesh (NLP
          built once per mode with compiled point derivatives, multiplier warm starts plus the
          static start, a retry with larger margins for optima that fail the check), then every
          point re-solved on the converged mesh from its sweep solution and from its static
          configuration, the outward continuation and the points below their neighbours' chord
          from the neighbours (stage bsb_refine), on two worker processes: each (mode, direction)'s
          sweep, then a task per point for the refinement's first step (bsb.refine_points:
          independent per point), then its continue_row, whichever is possible and most urgent first
          (the same solves as the pipeline's jobs, in finer tasks, so that no process idles while the
          longest row's refinement runs alone).
Run after the workspace stage (it reads results/workspace/*_grid.parquet):
    python -m exobalance.bench [--config config/config.yaml] [--stride K] [--run method baseline]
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
import heapq
import itertools
import json
import multiprocessing
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from exobalance import bsb
from exobalance.core import provenance, tables

RUNS = {"method": 2, "baseline": 1}  # run name: worker processes
SWEEPS = [(mode, direction) for mode in ("single", "double") for direction in ("forward", "backward")]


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
    points, reach = bsb.grid_points(grid, config["bsb"]["x_window_m"])
    return bsb.Setup.from_config(loaded, config), points[::stride], reach[::stride]


@dataclasses.dataclass
class _MethodNLPs:
    setup: bsb.Setup
    points: np.ndarray
    reach: np.ndarray
    sweep_mesh: bsb.Mesh
    sweep: bsb.BSBProblem
    refine: bsb.RefineNLPs


_BUILT: dict = {}  # the method's NLPs per (mode, stride, root), built once in each worker process


def _method_nlps(config: dict, mode: str, stride: int, root: Path) -> tuple[_MethodNLPs, float]:
    """This process's NLPs of a mode (built on first use) and the seconds spent building them now."""
    key = (mode, stride, str(root))
    if key in _BUILT:
        return _BUILT[key], 0.0
    setup, points, reach = _grid_setup(config, mode, stride, root)
    start = time.perf_counter()
    sweep_mesh = bsb.Mesh.from_config(config["bsb"]["sweep_mesh"])
    built = _MethodNLPs(setup, points, reach, sweep_mesh, setup.problem(mode, sweep_mesh),
                        bsb.refine_problems(setup, config["bsb"], mode))
    _BUILT[key] = built
    return built, time.perf_counter() - start


def _method_sweep(config, mode, direction, stride, root):
    """Stage bsb's continuation sweeps of one (mode, direction): (rows, trajectories, build seconds)."""
    nlps, build_s = _method_nlps(config, mode, stride, root)
    results, rows = bsb.sweep(nlps.setup, nlps.sweep, nlps.points, nlps.reach, direction)
    return rows, bsb.trajectory_rows(nlps.sweep, nlps.points, direction, results), build_s


def _method_point(config, mode, direction, stride, root, i, trajectories):
    """bsb.refine_points at point i alone: (its result or None, build seconds)."""
    nlps, build_s = _method_nlps(config, mode, stride, root)
    results = bsb.refine_points(nlps.setup, nlps.refine, nlps.sweep_mesh, nlps.points, nlps.reach, direction,
                                       trajectories, [i])
    return results[i], build_s


def _method_finish(config, mode, direction, stride, root, results, sweep_rows):
    """bsb.continue_row after all points' first step, and the rows: (rows, build seconds)."""
    nlps, build_s = _method_nlps(config, mode, stride, root)
    results = bsb.continue_row(nlps.setup, nlps.refine, nlps.points, direction, results)
    return bsb.refined_rows(nlps.refine.near, nlps.points, direction, results,
                                   nlps.setup.check_points_per_interval, sweep_rows), build_s


@dataclasses.dataclass
class _MethodRun:
    """What the method's tasks hand back: each (mode, direction)'s rows, by its rank in SWEEPS, and
    the NLP build seconds of all processes."""
    rows: dict = dataclasses.field(default_factory=dict)
    build_s: float = 0.0


def _method_tasks(config: dict, stride: int, root: Path, rank: int, mode: str, direction: str,
                  collected: _MethodRun) -> list:
    """The first task of one (mode, direction) of the method, whose completion hands out the next
    (see _run_by_priority): the sweep; then each point's first refinement step (refine_points, a task
    per point: they are independent); then continue_row once all are in. Priority: a row's last step
    first, the sweeps last, and between rows the order of SWEEPS."""
    task = (config, mode, direction, stride, root)
    row: dict = {}

    def then(step):  # the handler of one task's output, which also counts its build seconds
        def handle(output):
            collected.build_s += output[-1]
            return step(*output[:-1])
        return handle

    def finish_when_complete():
        if row["missing"]:
            return []
        return [((0, rank), _method_finish, task + (row["results"], row["sweep_rows"]), then(finished))]

    def swept(sweep_rows, trajectories):
        row.update(sweep_rows=sweep_rows, results=[None] * len(sweep_rows), missing=set(range(len(sweep_rows))))
        return [((1, rank, i), _method_point, task + (i, trajectories), then(point_done(i)))
                for i in range(len(sweep_rows))] or finish_when_complete()

    def point_done(i):
        def store(result):
            row["results"][i] = result
            row["missing"].discard(i)
            return finish_when_complete()
        return store

    def finished(rows):
        collected.rows[rank] = rows
        return []

    return [((2, rank), _method_sweep, task, then(swept))]


def _run_by_priority(workers: int, tasks: list) -> None:
    """Run tasks (priority, function, arguments, then) on `workers` processes, the lowest priority
    first whenever a process is free; then(output) returns the tasks that output makes possible."""
    queue, order = [], itertools.count()

    def push(new):
        for priority, function, arguments, then in new:
            heapq.heappush(queue, (priority, next(order), function, arguments, then))

    push(tasks)
    context = multiprocessing.get_context("spawn")  # CasADi solvers are built inside each worker
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
        running = {}
        while queue or running:
            while queue and len(running) < workers:
                _, _, function, arguments, then = heapq.heappop(queue)
                running[pool.submit(function, *arguments)] = then
            finished, _ = concurrent.futures.wait(running, return_when=concurrent.futures.FIRST_COMPLETED)
            for future in finished:
                push(running.pop(future)(future.result()))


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


def run(config: dict, method: bool, stride: int, root: Path, workers: int, out: Path) -> dict:
    """Both levels' rows of one run, its wall time and NLP build seconds; the baseline's wall time is
    its build time plus its points' seconds (one process: the wall time, also when resumed)."""
    start = time.perf_counter()
    if method:
        collected = _MethodRun()
        _run_by_priority(workers, [task for rank, (mode, direction) in enumerate(SWEEPS)
                                   for task in _method_tasks(config, stride, root, rank, mode, direction, collected)])
        rows = pd.concat([collected.rows[rank] for rank in sorted(collected.rows)], ignore_index=True)
        return {"rows": rows, "wall_s": time.perf_counter() - start, "build_s": collected.build_s}
    tasks = [(config, mode, direction, stride, root, out) for mode, direction in SWEEPS]
    if workers == 1:
        outputs = [_baseline_task(t) for t in tasks]
    else:
        context = multiprocessing.get_context("spawn")  # CasADi solvers are built inside each worker
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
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
    return (f"{name:9s} wall {result['wall_s']:8.1f} s | NLP build {result['build_s']:6.1f} s | points {len(rows)} | "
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
        result = run(config, name == "method", args.stride, root, workers, out)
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
