"""The benchmark's envelope comparison (issue 4, item 8) on hand-built rows."""
import numpy as np
import pandas as pd

from exobalance import bench


def _rows(entries):
    """entries: (direction, com_x_m, status, v_extreme_mps)."""
    return pd.DataFrame([{"mode": "single", "direction": d, "com_x_m": x, "com_y_m": 1.0, "status": s,
                          "v_extreme_mps": v, "best_start": "static", "iterations": 10, "solve_s": 1.0,
                          "return_statuses": ""} for d, x, s, v in entries])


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
    text = bench.summary(table.reset_index())
    assert "0.0500 m/s over 3 points" in text
    assert "smaller at 1 points, not balanced where the baseline is at 1 points" in text
