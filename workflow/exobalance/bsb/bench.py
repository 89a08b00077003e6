"""Benchmark of the BSB stage (`make bench`): the paper grid solved three times, by a plain
baseline, by the pipeline's method with IPOPT's MUMPS (the reference: the method before the
condensed KKT solver) and by the pipeline's method as configured, with wall and CPU seconds, time
per point, iterations, balanced points and the differences in v_extreme, all on the converged
meshes (bsb.refine).

baseline: the same formulation on the converged mesh, one cold static start per point, no warm
          start, no retry, the NLP in CasADi MX with CasADi's automatic derivatives (no code
          generation), no IPOPT time limit (only the refinement's hard limit on a solve stuck
          inside the linear algebra), the refinement's iteration limit, IPOPT's default
          MUMPS ordering and scaling, one process: what a researcher would first write.
method:   the pipeline's own BSB stages (sweeps, refinement in parts, along the rows; the
          convergence study left out), run by Snakemake on `--cores 2` in a folder of their
          own (results/bench/stride<K>/method_run/) from a copy of the workspace stage's
          results: the same jobs and the same scheduler as `make run`.
reference: the same with bsb.linear_solver = mumps (results/bench/stride<K>/reference_run/), by
          this checkout's code or, with --reference-revision REV, by the pipeline at git revision
          REV (its Snakefile, config, tables and package, unpacked into stride<K>/reference_code/):
          the method as it was before a change, on the same machine as the method now.
CPU seconds are those of the run's process and all its descendants (getrusage).
Run after the workspace stage (it reads results/workspace/*_grid.parquet):
    python -m exobalance.bsb.bench [--config config/config.yaml] [--stride K] [--run method reference baseline]
                               [--baseline-workers 2] [--reference-revision REV]
Each run's rows go to results/bench/stride<K>/<run>.parquet (wall time and config in the metadata);
the baseline saves every point as it is solved (stride<K>/baseline_parts/), so a killed baseline
run resumes where it stopped when started again with the same settings;
with the method and another run present, comparison_<run>.parquet there has one row per point
and direction, and the points where the method's envelope is smaller are printed.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import json
import multiprocessing
import os
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from exobalance import bsb
from exobalance.bsb.mesh import MODES
from exobalance.bsb.summary import balanced_ranges
from exobalance.core import processes, provenance, tables

RUNS = {"method": 2, "reference": 2, "baseline": 1}  # run: Snakemake's cores, or the baseline's worker processes
REFERENCE_SOLVER = "mumps"  # the reference run's bsb.linear_solver
TOLERANCE = 0.005  # the method's v_extreme may be this fraction below the reference's
SWEEPS = [(mode, direction) for mode in MODES for direction in ("forward", "backward")]


def _baseline_task(task) -> tuple[pd.DataFrame, float]:
    """The baseline's (mode, direction) task in this process: (its rows, NLP build seconds)."""
    config, mode, direction, stride, root, out = task
    setup, points, reach = _grid_setup(config, mode, stride, root)
    start = time.perf_counter()
    solver = baseline_solver(setup, config["bsb"], mode)
    build_s = time.perf_counter() - start
    part = out / "baseline_parts" / f"{mode}_{direction}.parquet"
    return baseline_rows(setup, solver, points, reach, direction, part, _solved_with(config)), build_s


def _grid_setup(config: dict, mode: str, stride: int, root: Path):
    """(bsb.Setup, grid points, reaching configurations) of a mode's paper grid (every stride-th point)."""
    loaded = {name: tables.load_table(root / path, name) for name, path in config["tables"].items()}
    grid = pd.read_parquet(root / f"results/workspace/{mode}_grid.parquet")
    points, reach = bsb.grid_points(grid, config["bsb"], stride)
    return bsb.Setup.from_config(loaded, config), points, reach


def cpu_seconds() -> float:
    """User and system CPU seconds of this process and its waited-for descendants so far."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def method_run(config_path: Path, stride: int, root: Path, out: Path, cores: int, name: str = "method",
               bsb_overrides: dict | None = None, code: Path | None = None) -> dict:
    """The pipeline's BSB stages on the grid (every stride-th point, `bsb.grid_stride`; and
    `bsb_overrides`), run by Snakemake in out/<name>_run from a copy of root's workspace results:
    the refined rows of both modes, the wall and CPU seconds of that Snakemake call (no NLP build
    time apart: it is in the jobs). code: the checkout whose Snakefile, config (config_path within
    it) and package run it (default root)."""
    code = (code or root).resolve()
    workdir = (out / f"{name}_run").resolve()
    shutil.rmtree(workdir, ignore_errors=True)
    (workdir / "results").mkdir(parents=True)
    (workdir / "config").symlink_to(code / "config")
    shutil.copytree(root / "results" / "workspace", workdir / "results" / "workspace")
    override = workdir / "bench.yaml"
    override.write_text(yaml.safe_dump({"bsb": {"grid_stride": stride, **(bsb_overrides or {})}}))
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(code / "workflow"),
                                                                             os.environ.get("PYTHONPATH")]))}

    def snakemake(*args):  # targets first: --configfile takes every name after it
        subprocess.run([str(Path(sys.executable).parent / "snakemake"), *args, "--snakefile", str(code / "Snakefile"),
                        "--directory", str(workdir), "--cores", str(cores),
                        "--configfile", str(code / config_path), str(override)], check=True, env=environment)

    snakemake(*[f"results/workspace/MANIFEST.{mode}.sha256" for mode in MODES], "--touch")  # the copy is up to date
    start, cpu = time.perf_counter(), cpu_seconds()
    snakemake(*[f"results/bsb/MANIFEST.{mode}.sha256" for mode in MODES])
    wall_s, cpu_s = time.perf_counter() - start, cpu_seconds() - cpu
    rows = pd.concat([pd.read_parquet(workdir / f"results/bsb/{mode}.parquet") for mode in MODES], ignore_index=True)
    return {"rows": rows, "wall_s": wall_s, "cpu_s": cpu_s, "build_s": np.nan}


def baseline_solver(setup: bsb.Setup, bsb_config: dict, mode: str) -> bsb.Solver:
    """The baseline's NLP: the converged mesh, CasADi's automatic derivatives in MX ("plain"), no
    retry, IPOPT's default MUMPS ordering and permuting scaling (7: automatic choice), the
    refinement's iteration limit, no IPOPT time limit."""
    options = {"ipopt.max_wall_time": 1e6, "ipopt.mumps_pivot_order": 7, "ipopt.mumps_permuting_scaling": 7,
               "ipopt.max_iter": int(bsb_config["refine"]["max_iterations"])}
    # but the refinement's hard limit: a solve stuck inside one MUMPS factorization would otherwise never end
    hard_limit = bsb.hard_time_limit(float(bsb_config["refine"]["max_wall_time_s"]))
    without_retry = dataclasses.replace(setup, retry_margins=None)
    transcription = without_retry.transcription(mode, setup.meshes.refine[mode], "plain")
    return without_retry.solver(transcription, hard_time_limit_s=hard_limit, **options)


def baseline_rows(setup: bsb.Setup, solver: bsb.Solver, points: np.ndarray, reach: np.ndarray,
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
        result = bsb.sweep_row(solver, setup.pin_model, points[i:i + 1], reach[i:i + 1], bsb.DIRECTIONS[direction],
                               setup.tolerances, setup.check_points_per_interval, continuation=False)
        row = bsb.result_rows(solver.transcription, points[i:i + 1], direction, result, setup.check_points_per_interval)
        rows = pd.concat([rows, row.assign(elapsed_s=time.perf_counter() - start)], ignore_index=True)
        part.parent.mkdir(parents=True, exist_ok=True)
        provenance.write_table(rows, part, solved_with)
    order = pd.DataFrame(points, columns=key).round(9)
    rounded = rows.assign(**{k: rows[k].round(9) for k in key})
    return order.merge(rounded, on=key, how="left", validate="one_to_one")[rows.columns]


def baseline_run(config: dict, stride: int, root: Path, workers: int, out: Path) -> dict:
    """The baseline's rows, wall time and NLP build seconds: its build time plus its points' seconds
    (one process: the wall time, also when resumed); CPU seconds of this call (not of a resumed
    run's earlier calls)."""
    tasks = [(config, mode, direction, stride, root, out) for mode, direction in SWEEPS]
    cpu = cpu_seconds()
    if workers == 1:
        outputs = [_baseline_task(t) for t in tasks]
    else:
        context = multiprocessing.get_context("spawn")  # CasADi solvers are built inside each worker
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context, initializer=processes.die_with_parent,
                                                    initargs=(os.getpid(),)) as pool:
            outputs = list(pool.map(_baseline_task, tasks))
    rows = pd.concat([o[0] for o in outputs], ignore_index=True)
    build_s = sum(o[1] for o in outputs)
    return {"rows": rows, "wall_s": build_s + rows["elapsed_s"].sum(), "cpu_s": cpu_seconds() - cpu, "build_s": build_s}


def report(name: str, result: dict) -> str:
    """One line: wall time, build time, time and iterations per point (both levels' for the method;
    a point it did not refine has only the sweep's, which its own columns repeat)."""
    rows = result["rows"]
    refined = rows["refined"] if "refined" in rows else pd.Series(True, index=rows.index)
    per_point = rows["solve_s"].where(refined, 0.0) + rows.get("sweep_solve_s", 0.0)
    iterations = rows["iterations"].where(refined, 0).sum() + rows.get("sweep_iterations", pd.Series(0)).sum()
    build = "in the jobs" if np.isnan(result["build_s"]) else f"{result['build_s']:6.1f} s"
    return (f"{name:9s} wall {result['wall_s']:8.1f} s | CPU {result['cpu_s']:8.1f} s | NLP build {build} | "
            f"points {len(rows)} | "
            f"time per point median {per_point.median():6.2f} s, max {per_point.max():7.2f} s | "
            f"iterations {int(iterations)} | balanced {int((rows['status'] == 'balanced').sum())}")


def compare(other: pd.DataFrame, method: pd.DataFrame, other_name: str = "baseline") -> pd.DataFrame:
    """One row per point and direction of both runs: statuses, v_extreme, gain = d * (v_method -
    v_other), and `method_worse` where the other run is balanced and the method is not or has a
    smaller d * v; `beyond_tolerance` where it is not or is over TOLERANCE smaller."""
    key = ["mode", "direction", "com_x_m", "com_y_m"]
    columns = key + ["status", "v_extreme_mps", "best_start", "iterations", "solve_s"]
    both = other[columns].merge(method[columns], on=key, suffixes=(f"_{other_name}", "_method"))
    sign = np.where(both["direction"] == "forward", 1.0, -1.0)
    both["gain_mps"] = sign * (both["v_extreme_mps_method"] - both[f"v_extreme_mps_{other_name}"])
    other_balanced = both[f"status_{other_name}"] == "balanced"
    lost = other_balanced & (both["status_method"] != "balanced")
    both["method_worse"] = lost | (other_balanced & (both["gain_mps"] < -1e-6))
    allowed = TOLERANCE * both[f"v_extreme_mps_{other_name}"].abs()
    both["beyond_tolerance"] = lost | (other_balanced & (both["gain_mps"] < -allowed))
    return both


def summary(comparison: pd.DataFrame, other_name: str = "baseline") -> str:
    solved = comparison["gain_mps"].notna()
    smaller = comparison["method_worse"] & solved
    lost = comparison["method_worse"] & ~solved
    beyond = comparison["beyond_tolerance"] & solved
    largest = comparison["gain_mps"][solved].abs().max() if solved.any() else np.nan
    return (f"largest |v_method - v_{other_name}| {largest:.4f} m/s over {int(solved.sum())} points; method envelope "
            f"smaller at {int(smaller.sum())} points ({int(beyond.sum())} by over {TOLERANCE:.1%}), "
            f"not balanced where the {other_name} is at {int(lost.sum())} points")


# bsb.refine keys that are not part of the problem both runs solve: how many jobs the pipeline
# splits the refinement into, and which modes the method adds its rest and better-neighbour starts
# in (the baseline has one cold start whatever they say)
METHOD_ONLY_REFINE_KEYS = ("parts", "rest_start_modes", "better_neighbour_modes")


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


def run(name: str, config: dict, args, root: Path, out: Path) -> dict:
    if name == "baseline":
        return baseline_run(config, args.stride, root, args.baseline_workers, out)
    if name == "method":
        return method_run(Path(args.config), args.stride, root, out, RUNS[name], name, {})
    code = revision_code(root, args.reference_revision, out) if args.reference_revision else None
    result = method_run(Path(args.config), args.stride, root, out, RUNS[name], name,
                        {"linear_solver": REFERENCE_SOLVER}, code)
    if code is not None:  # the reference's own config, which compare_runs holds against the method's
        result["config"] = yaml.safe_load((code / args.config).read_text())
        result["revision"] = args.reference_revision
    return result


def revision_code(root: Path, revision: str, out: Path) -> Path:
    """The pipeline at git revision `revision` of root's repository, unpacked (git archive) into
    out/reference_code/<commit>: its Snakefile, config, tables and package."""
    commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--verify", f"{revision}^{{commit}}"],
                            capture_output=True, text=True)
    if commit.returncode != 0:
        raise SystemExit(f"--reference-revision {revision}: not a commit of {root}'s git repository")
    target = out / "reference_code" / commit.stdout.strip()
    if not (target / "Snakefile").is_file():
        shutil.rmtree(target, ignore_errors=True)
        target.mkdir(parents=True)
        archive = subprocess.run(["git", "-C", str(root), "archive", "--format=tar", commit.stdout.strip()],
                                 capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(target)], input=archive.stdout, check=True)
    return target.resolve()


def compare_runs(out: Path) -> None:
    """The method against each other run present in `out` (from the same config): the CPU and wall
    ratios, the envelope comparison and the balanced ranges."""
    if not (out / "method.parquet").is_file():
        return
    method, method_info = pd.read_parquet(out / "method.parquet"), provenance.read_provenance(out / "method.parquet")
    for other in ("reference", "baseline"):
        path = out / f"{other}.parquet"
        if not path.is_file():
            continue
        info = provenance.read_provenance(path)
        if _solved_with(method_info["config"]) != _solved_with(info["config"]):
            print(f"not compared: {out}'s method and {other} rows come from different configs; rerun both")
            continue
        rows = pd.read_parquet(path)
        comparison = compare(rows, method, other)
        save(comparison, out / f"comparison_{other}.parquet", {"stride": method_info["stride"]})
        print(f"method against {other}: CPU {info['cpu_s'] / method_info['cpu_s']:.2f}x fewer seconds, "
              f"wall {info['wall_s'] / method_info['wall_s']:.2f}x; " + summary(comparison, other))
        ranges = balanced_ranges(rows).merge(balanced_ranges(method), on=["mode", "direction", "com_y_m"],
                                             how="outer", suffixes=(f"_{other}", "_method"))
        print(ranges.to_string(index=False))
        worse = comparison[comparison["method_worse"]]
        if len(worse):
            print("where the method's envelope is smaller:")
            print(worse[["mode", "direction", "com_x_m", f"status_{other}", f"v_extreme_mps_{other}", "status_method",
                         "v_extreme_mps_method", "gain_mps", "beyond_tolerance"]].to_string(index=False))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default="config/config.yaml")
    parser.add_argument("--stride", type=int, default=1, help="every K-th grid point only (a quicker look)")
    parser.add_argument("--run", nargs="+", choices=RUNS, default=list(RUNS), help="which runs (default all)")
    parser.add_argument("--out", default="results/bench", help="folder for the rows (stride<K>/<run>.parquet)")
    parser.add_argument("--reference-revision", default=None,
                        help="run the reference by the pipeline at this git revision (default: this checkout)")
    parser.add_argument("--baseline-workers", type=int, default=RUNS["baseline"],
                        help="processes for the baseline's four (mode, direction) tasks; its wall time stays "
                             "one process's (build plus the points' seconds), this only gets it sooner")
    args = parser.parse_args(argv)
    root, out = Path.cwd(), Path(args.out) / f"stride{args.stride}"
    config = yaml.safe_load(Path(args.config).read_text())
    run_meshes = bsb.Meshes.from_config(config["bsb"]).refine
    meshes = "; ".join(f"{mode} {mesh.label()}" for mode, mesh in run_meshes.items())
    print(f"BSB benchmark on the converged meshes ({meshes}), grid stride {args.stride}", flush=True)
    for name in args.run:
        result = run(name, config, args, root, out)
        print(report(name, result), flush=True)
        save(result["rows"], out / f"{name}.parquet", {"run": name, "stride": args.stride, "wall_s": result["wall_s"],
                                                      "cpu_s": result["cpu_s"], "build_s": result["build_s"],
                                                      "config": result.get("config", config),
                                                      "revision": result.get("revision")})
        if name == "baseline":  # complete: a new baseline run starts afresh
            shutil.rmtree(out / "baseline_parts", ignore_errors=True)
    compare_runs(out)


if __name__ == "__main__":
    main()
