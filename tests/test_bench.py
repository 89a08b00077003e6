"""The benchmark: its envelope comparison on hand-built rows, and the baseline
resuming after a kill."""
import copy
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import CONFIG
from exobalance import bsb
from exobalance.bsb import bench, summary
from exobalance.mina import workspace as ws


def _rows(entries):
    """entries: (direction, com_x_m, status, v_extreme_mps)."""
    return pd.DataFrame([{"mode": "single", "direction": d, "com_x_m": x, "com_y_m": 1.0, "status": s,
                          "v_extreme_mps": v, "best_start": "static", "iterations": 10, "solve_s": 1.0} for d, x, s, v in entries])


def test_the_envelope_comparison_flags_smaller_and_lost_points_in_the_directions_sense():
    nan = np.nan
    baseline = _rows([("forward", 0.0, "balanced", 0.50), ("forward", 0.02, "balanced", 0.40),
                      ("backward", 0.0, "balanced", -0.30), ("backward", 0.02, "balanced", -0.20),
                      ("backward", 0.04, "solver_failure", nan)])
    method = _rows([("forward", 0.0, "balanced", 0.55), ("forward", 0.02, "balanced", 0.35),
                    ("backward", 0.0, "balanced", -0.35), ("backward", 0.02, "solver_failure", nan),
                    ("backward", 0.04, "balanced", -0.10)])
    table = bench.compare(baseline, method).set_index(["direction", "com_x_m"])
    # forward: larger v is a larger envelope; backward: more negative v is
    np.testing.assert_allclose(table.loc[("forward", 0.0), "gain_mps"], 0.05)
    np.testing.assert_allclose(table.loc[("forward", 0.02), "gain_mps"], -0.05)
    np.testing.assert_allclose(table.loc[("backward", 0.0), "gain_mps"], 0.05)
    assert table["method_worse"].to_dict() == {("forward", 0.0): False, ("forward", 0.02): True,
                                               ("backward", 0.0): False, ("backward", 0.02): True,
                                               ("backward", 0.04): False}
    assert table["beyond_tolerance"].to_dict() == table["method_worse"].to_dict()  # 12.5 % smaller, and lost
    text = bench.summary(table.reset_index())
    assert "0.0500 m/s over 3 points" in text
    assert "smaller at 1 points (1 by over 0.5%), not balanced where the baseline is at 1 points" in text


def test_a_difference_within_the_tolerance_is_smaller_but_not_beyond_it():
    reference = _rows([("forward", 0.0, "balanced", 0.500), ("backward", 0.0, "balanced", -0.400)])
    method = _rows([("forward", 0.0, "balanced", 0.499), ("backward", 0.0, "balanced", -0.397)])
    table = bench.compare(reference, method, "reference").set_index("direction")
    assert table["method_worse"].all()
    assert table["beyond_tolerance"].to_dict() == {"forward": False, "backward": True}  # 0.2 % and 0.75 %
    assert "status_reference" in table


def test_the_reference_run_is_the_method_with_mumps(monkeypatch):
    calls = []
    monkeypatch.setattr(bench, "method_run", lambda *args: calls.append(args) or {})
    args = type("Args", (), {"config": "config/config.yaml", "stride": 2, "baseline_workers": 1,
                             "reference_revision": None})()
    for name in ("method", "reference"):
        bench.run(name, {}, args, None, None)
    assert [c[5:] for c in calls] == [("method", {}), ("reference", {"linear_solver": "mumps"}, None)]


def test_a_reference_revision_is_unpacked_with_its_own_pipeline(tmp_path):
    """--reference-revision: the pipeline at that commit, unpacked once, runs the reference."""
    root = Path(__file__).resolve().parents[1]
    code = bench.revision_code(root, "HEAD", tmp_path)
    assert (code / "Snakefile").is_file() and (code / "workflow/exobalance/bsb/bench.py").is_file()
    assert (code / "config/config.yaml").read_text() == subprocess.run(
        ["git", "-C", str(root), "show", "HEAD:config/config.yaml"], capture_output=True, text=True).stdout
    assert bench.revision_code(root, "HEAD", tmp_path) == code  # kept, not unpacked again
    with pytest.raises(SystemExit, match="not a commit"):
        bench.revision_code(root, "no-such-revision", tmp_path)


def test_balanced_ranges_span_the_balanced_points_of_each_row():
    rows = _rows([("forward", -0.1, "solver_failure", np.nan), ("forward", 0.0, "balanced", 0.5),
                  ("forward", 0.1, "balanced", 0.3), ("forward", 0.2, "no_balanced_state", np.nan)])
    ranges = summary.balanced_ranges(rows).iloc[0]
    assert (ranges["x_min_m"], ranges["x_max_m"], ranges["balanced"]) == (0.0, 0.1, 2)


def test_a_killed_baseline_resumes_where_it_stopped_and_other_settings_start_afresh(paper_tables, planar_chain,
                                                                                   tmp_path, monkeypatch):
    setup = bsb.Setup.from_config(paper_tables, CONFIG)
    problem = setup.solver(setup.transcription("single", bsb.Mesh(horizon=1.5, intervals=4, points_per_interval=3,
                                                                 grading=1.5)))
    reach = ws.COMReach(planar_chain, ws.ContactKinematics(planar_chain, setup.robot.geometry, "single"))
    points = np.array([[0.02, 0.98], [0.0, 0.98]])  # solved in the order of X: 0.0 first
    configurations = np.array([reach.solve(p, np.deg2rad([[0.0], [5.0], [-95.0], [-85.0], [-5.0], [0.0]]))
                               for p in points])
    solved, kill_at = [], [None]
    sweep_row = bsb.sweep_row

    def counted(problem, pin_model, row_points, *args, **kwargs):
        solved.append(float(row_points[0, 0]))
        if len(solved) == kill_at[0]:
            raise KeyboardInterrupt
        return sweep_row(problem, pin_model, row_points, *args, **kwargs)

    monkeypatch.setattr(bsb, "sweep_row", counted)

    def rows(part, settings):
        solved.clear()
        return bench.baseline_rows(setup, problem, points, configurations, "forward", part, settings)

    settings, part = {"bsb": {"intervals": 4}}, tmp_path / "parts" / "single_forward.parquet"
    kill_at[0] = 2
    with pytest.raises(KeyboardInterrupt):
        rows(part, settings)
    assert pd.read_parquet(part)["com_x_m"].tolist() == [0.0]  # the point solved before the kill
    kill_at[0] = None
    resumed = rows(part, settings)
    assert solved == [0.02]
    assert resumed["com_x_m"].tolist() == [0.02, 0.0] and (resumed["elapsed_s"] > 0).all()
    uninterrupted = rows(tmp_path / "fresh.parquet", settings)
    assert solved == [0.0, 0.02]
    pd.testing.assert_frame_equal(resumed[["status", "v_extreme_mps"]], uninterrupted[["status", "v_extreme_mps"]])
    assert rows(part, settings)["com_x_m"].tolist() == [0.02, 0.0] and solved == []
    rows(part, {"bsb": {"intervals": 8}})
    assert solved == [0.0, 0.02]


def test_runs_compare_across_configs_that_differ_only_in_the_methods_jobs_and_starts():
    """bench._solved_with, which decides whether a stored baseline and a method run may be compared:
    bsb.refine.parts (jobs, not results), the method's rest and better-neighbour start modes (not
    used by the baseline; also a config without the keys, as before they existed) and the
    convergence study do not count, a mesh or the iteration limit does."""
    parts, rest, no_rest_key, mesh, limit, study = (copy.deepcopy(CONFIG) for _ in range(6))
    parts["bsb"]["refine"]["parts"] = CONFIG["bsb"]["refine"]["parts"] + 3
    rest["bsb"]["refine"]["rest_start_modes"] = ["single", "double"]
    rest["bsb"]["refine"]["better_neighbour_modes"] = ["single", "double"]
    del no_rest_key["bsb"]["refine"]["rest_start_modes"], no_rest_key["bsb"]["refine"]["better_neighbour_modes"]
    mesh["bsb"]["refine"]["single"]["intervals"] += 1
    limit["bsb"]["refine"]["max_iterations"] += 1
    study["bsb"]["convergence"]["relative_change"] *= 2
    same = [bench._solved_with(c) for c in (parts, rest, no_rest_key, study)]
    assert all(s == bench._solved_with(CONFIG) for s in same)
    assert bench._solved_with(mesh) != bench._solved_with(CONFIG)
    assert bench._solved_with(limit) != bench._solved_with(CONFIG)


def test_the_report_counts_a_point_the_method_did_not_refine_once():
    """report on two method rows and a baseline row: a refined point has both levels' seconds and
    iterations (2 + 1 s, 30 + 10), a point the refinement did not reach only its sweep's, which its
    own columns repeat (4 s, 40); the baseline has one level."""
    method = pd.DataFrame({"status": ["balanced", "no_balanced_state"], "solve_s": [2.0, 4.0], "iterations": [30, 40],
                           "sweep_solve_s": [1.0, 4.0], "sweep_iterations": [10, 40], "refined": [True, False]})
    line = bench.report("method", {"rows": method, "wall_s": 9.0, "cpu_s": 8.0, "build_s": np.nan})
    assert "iterations 80 |" in line and "median   3.50 s, max    4.00 s" in line and "balanced 1" in line
    baseline = pd.DataFrame({"status": ["balanced"], "solve_s": [5.0], "iterations": [7]})
    assert "iterations 7 |" in bench.report("baseline", {"rows": baseline, "wall_s": 5.0, "cpu_s": 5.0, "build_s": 1.0})
