"""The BSB summary on hand-made results: envelope, balanced range, inside test, gait table, paper rows."""
import numpy as np
import pandas as pd
import pytest
from exobalance.bsb import summary as bsb_summary


def results(mode, rows):
    """rows: (x, direction, status, v)."""
    return pd.DataFrame([{"mode": mode, "com_x_m": x, "com_y_m": 1.0, "direction": d, "status": s, "v_extreme_mps": v,
                          "final_vertical_reaction_N": 1124.9 if s == "balanced" else np.nan} for x, d, s, v in rows])


SINGLE = results("single", [(-0.1, "forward", "balanced", 1.0), (-0.1, "backward", "balanced", 0.2),
                            (0.0, "forward", "balanced", 0.6), (0.0, "backward", "balanced", -0.6),
                            (0.1, "forward", "balanced", -0.2), (0.1, "backward", "solver_failure", np.nan)])
DOUBLE = results("double", [(0.0, "forward", "balanced", 0.5), (0.0, "backward", "balanced", -0.4),
                            (-0.1, "forward", "no_balanced_state", np.nan), (-0.1, "backward", "balanced", 0.0)])


def test_envelope_and_balanced_range():
    env = bsb_summary.envelope(SINGLE, 1.0)
    assert env["com_x_m"].tolist() == [-0.1, 0.0, 0.1]
    assert env["balanced"].tolist() == [True, True, False]
    assert bsb_summary.balanced_range(env) == (-0.1, 0.0)


def test_the_sweep_level_envelope_reads_the_sweeps_columns():
    """A refined table carries the sweep's outcome beside its own: envelope(..., 'sweep_') and the
    summary's sweep rows use those columns."""
    refined = SINGLE.assign(refined=[True] * 4 + [False] * 2,
                            sweep_status=["balanced"] * 2 + ["solver_failure"] + ["balanced"] * 3,
                            sweep_v_extreme_mps=[0.9, 0.1, np.nan, -0.5, -0.3, -0.1])
    coarse = bsb_summary.envelope(refined, 1.0, "sweep_")
    assert coarse["balanced"].tolist() == [True, False, True]
    assert coarse["v_backward_mps"].tolist() == pytest.approx([0.1, -0.5, -0.1])
    xrange = pd.DataFrame({"y_m": [1.0], "method": ["optimized"], "x_min_m": [-0.2], "x_max_m": [0.2]})
    table = bsb_summary.summary({"single": refined, "double": DOUBLE}, {"single": xrange, "double": xrange}, 1.0)
    values = table.set_index(["mode", "quantity"])["value"]
    assert (values[("single", "balanced_x_min")], values[("single", "balanced_x_max")]) == (-0.1, 0.0)
    assert (values[("single", "sweep_balanced_x_min")], values[("single", "sweep_balanced_x_max")]) == (-0.1, 0.1)
    assert values[("single", "refined_points")] == 4
    assert ("double", "sweep_balanced_x_min") not in values.index  # no sweep columns: no sweep rows


def test_inside_interpolates_between_balanced_points_and_is_false_outside_them():
    env = bsb_summary.envelope(SINGLE, 1.0)
    # at x = -0.05 the band is [(0.2 - 0.6) / 2, (1.0 + 0.6) / 2] = [-0.2, 0.8]
    ok = bsb_summary.inside(env, [-0.05, -0.05, -0.05, 0.05, -0.2], [0.79, 0.81, -0.21, 0.0, 0.5])
    assert ok.tolist() == [True, False, False, False, False]


def test_gait_table_reports_fraction_and_first_exit():
    envs = {"single": bsb_summary.envelope(SINGLE, 1.0), "double": bsb_summary.envelope(DOUBLE, 1.0)}
    com = pd.DataFrame({"t_s": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5], "phase": ["transfer"] * 2 + ["swing"] * 4,
                        "com_x_m": [0.0, 0.0, -0.1, -0.05, 0.0, 0.05], "com_vx_mps": [0.1, 0.2, 0.5, 0.5, 0.7, 0.0]})
    table = bsb_summary.gait_against_bsb(com, envs).set_index("phase")
    assert table.loc["transfer", "inside_fraction"] == 1.0 and np.isnan(table.loc["transfer", "first_exit_s"])
    assert table.loc["swing", "inside_fraction"] == 0.5
    assert table.loc["swing", "first_exit_s"] == 0.4  # (0.4 - 0.2) / (0.5 - 0.2) of the phase
    assert table.loc["swing", "first_exit_phase_fraction"] == pytest.approx(2 / 3)


def test_summary_and_paper_rows():
    xranges = {mode: pd.DataFrame({"y_m": [1.0], "method": ["optimized"], "x_min_m": [lo], "x_max_m": [hi]})
               for mode, lo, hi in (("single", -0.42, 0.42), ("double", -0.01, 0.01))}
    summary = bsb_summary.summary({"single": SINGLE, "double": DOUBLE}, xranges, 1.0)
    value = summary.set_index(["mode", "quantity"])["value"]
    assert value[("single", "balanced_x_min")] == -0.1 and value[("double", "balanced_x_max")] == 0.0
    assert value[("both", "common_balanced_points")] == 1
    # at x = 0: forward 0.5 <= 0.6 and backward -0.4 >= -0.6, inside by 0.1 m/s
    assert value[("both", "double_outside_single_max")] == pytest.approx(-0.1)
    assert value[("both", "double_inside_single_fraction")] == 1.0
    numbers = pd.DataFrame({"quantity": ["single_bsb_x_min", "single_bsb_x_max", "weight"],
                            "value": [-0.1, 0.26, 1124.9]})
    paper = bsb_summary.paper_rows(summary, numbers, 0.02).set_index("quantity")
    assert paper.loc["single contact balanced X min", "agrees"]
    assert not paper.loc["single contact balanced X max", "agrees"]
    assert paper.loc["single contact balanced X max", "difference"] == pytest.approx(-0.26)
    # the sign reading: at X = -0.1 the interval [0.2, 1.0] holds no zero, at X = 0 [-0.6, 0.6] does; the
    # backward extremum crosses zero at -0.1 + 0.1 * 0.2 / 0.8; X = 0.1 is not balanced, so the range ends at 0
    at_rest = "single contact X {} where the velocity interval contains zero"
    assert paper.loc[at_rest.format("min"), "ours"] == pytest.approx(-0.075)
    assert paper.loc[at_rest.format("max"), "ours"] == pytest.approx(0.0)


def test_the_at_rest_range_ends_where_the_extrema_cross_zero():
    """Forward extrema 1.0, 0.6, 0.2, -0.2 and backward 0.2, -0.6, -0.8, -0.9 at X = -0.1..0.2: the
    velocity interval contains zero at X = 0 and 0.1; the backward extremum crosses zero at
    -0.1 + 0.1 * 0.2 / 0.8 = -0.075 and the forward one at 0.1 + 0.1 * 0.2 / 0.4 = 0.15 (by hand)."""
    rows = [(x, d, "balanced", v) for x, fwd, bwd in ((-0.1, 1.0, 0.2), (0.0, 0.6, -0.6), (0.1, 0.2, -0.8),
                                                     (0.2, -0.2, -0.9)) for d, v in (("forward", fwd), ("backward", bwd))]
    env = bsb_summary.envelope(results("single", rows), 1.0)
    assert bsb_summary.at_rest_range(env) == pytest.approx((-0.075, 0.15))
    inside_only = env[env["com_x_m"].between(-0.01, 0.11)]  # no crossing: the end points themselves
    assert bsb_summary.at_rest_range(inside_only) == pytest.approx((0.0, 0.1))
    never = env.assign(v_forward_mps=-1.0)
    assert np.isnan(bsb_summary.at_rest_range(never)).all()


def test_the_enclosure_table_says_where_and_by_how_much_the_double_bsb_leaves_the_single_one():
    """At X = 0 (the only point balanced in both modes): forward 0.5 inside 0.6 (-0.1), backward
    -0.4 inside -0.6 (-0.2); with the double contact backward at -0.7 it is 0.1 beyond, and the
    binding limits of each mode are named."""
    envs = {"single": bsb_summary.envelope(SINGLE, 1.0), "double": bsb_summary.envelope(DOUBLE, 1.0)}
    binding = pd.DataFrame({"mode": ["single", "double"], "direction": ["backward", "backward"], "com_x_m": [0.0, 0.0],
                            "limit": ["heel_cop", "torque_left_ankle"], "rank": [1, 1]})
    table = bsb_summary.enclosure(envs, binding).set_index("direction")
    assert table.loc["forward", "double_beyond_single_mps"] == pytest.approx(-0.1)
    assert table.loc["backward", "double_beyond_single_mps"] == pytest.approx(-0.2)
    envs["double"].loc[envs["double"]["com_x_m"] == 0.0, "v_backward_mps"] = -0.7
    table = bsb_summary.enclosure(envs, binding).set_index("direction")
    assert table.loc["backward", "double_beyond_single_mps"] == pytest.approx(0.1)
    assert (table.loc["backward", "binds_single"], table.loc["backward", "binds_double"]) == ("heel_cop",
                                                                                            "torque_left_ankle")
    assert table.loc["forward", "binds_single"] == ""


def _point(x, best_start, attempts, direction="forward", status="balanced"):
    """The starts table of one point whose solve_point result had these attempts (start, status,
    iterations, v, violation or None when not checked, seconds)."""
    from exobalance import bsb
    from exobalance.bsb import starts
    records = [starts.record({"start": s, "return_status": st, "iterations": it, "v": v, "solve_s": sec,
                              **({"check": {"max_violation": viol}} if viol is not None else {})})
               for s, st, it, v, viol, sec in attempts]
    result = {"status": status, "best_start": best_start, "attempts": records}
    return starts.table("sweep", "single", direction, [(x, 1.0)], [result], bsb.Mesh(2.0, 80, 4, 2.5))


def test_the_starts_table_holds_every_start_of_a_point():
    """Each start of a point is a row with its outcome, work, value and check, in order; the point's
    value is marked where it came from; the records read back unchanged; a point not solved (None)
    has no rows, an unbalanced one no best start."""
    from exobalance.bsb import starts
    attempts = [("sweep", "Solve_Succeeded", 245, 1.2, 0.5, 12.3), ("static", "error: a; b:c", 0, np.nan, None, 0.001),
                ("static", "Solve_Succeeded", 100, 1.3, 0.9, 5.0), ("retry", "Solve_Succeeded", 50, 1.4, 2.0, 3.0)]
    rows = _point(0.1, "static", attempts)
    assert list(rows.columns) == starts.COLUMNS
    assert rows["start"].tolist() == ["sweep", "static", "static", "retry"] and rows["order"].tolist() == [0, 1, 2, 3]
    assert rows["return_status"].tolist() == ["Solve_Succeeded", "error: a; b:c", "Solve_Succeeded", "Solve_Succeeded"]
    assert rows["iterations"].tolist() == [245, 0, 100, 50]
    assert rows["v_mps"].iloc[[0, 2, 3]].tolist() == [1.2, 1.3, 1.4] and np.isnan(rows["v_mps"].iloc[1])
    assert rows["passed"].tolist() == [True, False, True, False]  # the retry's 1.4 fails the check
    assert rows["best"].tolist() == [False, False, True, False]
    assert rows["solve_s"].tolist() == pytest.approx([12.3, 0.001, 5.0, 3.0])
    assert rows["intervals"].unique().tolist() == [80] and set(rows["level"]) == {"sweep"}
    back = starts.attempts(rows.iloc[::-1])
    assert [a["start"] for a in back] == ["sweep", "static", "static", "retry"] and back[1]["return_status"] == "error: a; b:c"
    assert not _point(0.1, "static", attempts, status="solver_failure")["best"].any()
    assert starts.table("sweep", "single", "forward", [(0.1, 1.0)], [None], None).empty


def test_start_summary_counts_work_and_what_only_that_start_found():
    """Hand-computed: at X = 0 rest is best by 0.05 over static; at X = 0.1 only static passes
    (sweep's optimum fails the check); backward at X = 0 the sweep's -0.8 beats static's -0.7
    by 0.1 in d x v."""
    table = pd.concat([
        _point(0.0, "rest", [("sweep", "Solve_Succeeded", 100, 1.0, 0.2, 10.0),
                             ("static", "Solve_Succeeded", 200, 1.2, 0.3, 20.0),
                             ("rest", "Solve_Succeeded", 150, 1.25, 0.1, 15.0)]),
        _point(0.1, "static", [("sweep", "Solve_Succeeded", 120, 1.5, 3.0, 12.0),
                               ("static", "Solve_Succeeded", 210, 0.9, 0.5, 21.0),
                               ("rest", "Infeasible_Problem_Detected", 90, np.nan, None, 9.0)]),
        _point(0.0, "sweep", [("sweep", "Solve_Succeeded", 80, -0.8, 0.0, 8.0),
                              ("static", "Solve_Succeeded", 300, -0.7, 0.0, 30.0)], direction="backward")])
    summary = bsb_summary.start_summary(table).set_index(["direction", "start"])
    rest, static, sweep = (summary.loc[("forward", s)] for s in ("rest", "static", "sweep"))
    assert (rest["solves"], rest["iterations"], rest["solve_s"]) == (2, 240, pytest.approx(24.0))
    assert (rest["best_points"], rest["sole_best_points"], rest["only_balanced_points"]) == (1, 1, 0)
    assert rest["largest_loss_mps"] == pytest.approx(0.05)
    assert (static["best_points"], static["sole_best_points"], static["only_balanced_points"]) == (1, 1, 1)
    assert np.isnan(static["largest_loss_mps"])  # its one sole point has no other balanced start
    assert (sweep["best_points"], sweep["sole_best_points"]) == (0, 0)
    backward = summary.loc[("backward", "sweep")]
    assert (backward["best_points"], backward["sole_best_points"]) == (1, 1)
    assert backward["largest_loss_mps"] == pytest.approx(0.1)


def test_the_results_page_shows_a_smaller_boundary_as_a_negative_change_in_both_directions():
    """The study's change is that of d * v_extreme: a backward value less negative than the reported
    one (a smaller boundary) shows as negative, like a forward value below the reported one."""
    from exobalance.core import results_page
    rows = []
    for direction, reported, coarse in (("forward", 0.50, 0.40), ("backward", -0.25, -0.20)):
        for mesh, v, is_reported in (("coarse", coarse, False), ("fine", reported, True)):
            rows.append({"mode": "single", "direction": direction, "com_x_m": 0.0, "mesh": mesh, "status": "balanced",
                         "v_extreme_mps": v, "reported_mesh": is_reported,
                         "relative_change_to_reported": (v - reported) / abs(reported)})
    table = results_page.convergence(pd.DataFrame(rows)).set_index("mesh")
    assert table.loc["coarse", "single X = 0.00 m forward"] == "0.400 (-20.0 %)"
    assert table.loc["coarse", "single X = 0.00 m backward"] == "-0.200 (-20.0 %)"


def test_binding_limits_rank_each_points_limits_by_their_sensitivity():
    rows = pd.DataFrame({"mode": "single", "direction": ["forward", "forward", "backward"], "com_x_m": [0.0, 0.02, 0.0],
                         "com_y_m": 1.0, "status": ["balanced", "balanced", "solver_failure"],
                         "v_extreme_mps": [0.8, 0.7, np.nan], "dv_dln_toe_cop_mps": [0.3, 0.0, np.nan],
                         "dv_dln_torque_right_hip_mps": [0.1, -0.05, np.nan], "dv_dln_friction_mps": [0.0, 0.0, np.nan]})
    table = bsb_summary.binding_limits(rows)
    assert len(table) == 2 * 3  # balanced points only, one row per limit
    first = table[table["com_x_m"] == 0.0].set_index("limit")
    assert first.loc["toe_cop", "rank"] == 1 and first.loc["torque_right_hip", "rank"] == 2
    assert first["share"].to_dict() == pytest.approx({"toe_cop": 0.75, "torque_right_hip": 0.25, "friction": 0.0})
    second = table[table["com_x_m"] == 0.02].set_index("limit")
    assert second.loc["torque_right_hip", "rank"] == 1 and second.loc["torque_right_hip", "share"] == 1.0
    # both modes in one table (a study's): a limit of the other mode only is not one of the point's
    double = rows.iloc[:1].assign(mode="double", dv_dln_trailing_patch_cop_mps=0.2)
    both = bsb_summary.binding_limits(pd.concat([rows, double], ignore_index=True))
    assert len(both) == 2 * 3 + 4 and both.loc[both["mode"] == "single", "limit"].nunique() == 3
    assert both[(both["mode"] == "double") & (both["rank"] == 1)]["limit"].tolist() == ["toe_cop"]


def test_a_com_state_is_tested_against_the_boundary_interpolated_between_the_rows_around_it():
    """Row 0.90 m: |v| <= 1 m/s, row 1.00 m: |v| <= 0.5 m/s, both over X in [-0.1, 0.1] m: at
    Y = 0.95 m the bound is 0.75 m/s; outside the rows' Y or X nothing is inside."""
    def env(limit):
        return pd.DataFrame({"com_x_m": [-0.1, 0.1], "v_forward_mps": [limit] * 2, "v_backward_mps": [-limit] * 2,
                             "balanced": True})
    envs = {0.90: env(1.0), 1.00: env(0.5)}
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.2, 0.05])
    y = np.array([0.95, 0.95, 0.95, 1.05, 0.95, 0.90])
    v = np.array([0.74, 0.76, -0.74, 0.1, 0.1, -0.99])
    ok, tested = bsb_summary.inside_between_rows(envs, x, y, v)
    assert ok.tolist() == [True, False, True, False, False, True]
    assert tested.tolist() == [True, True, True, False, True, True]


def test_the_most_binding_limit_is_the_one_ranked_first_at_the_most_points():
    binding = pd.DataFrame({"mode": "single", "direction": "forward", "com_x_m": [0.0, 0.0, 0.02, 0.02, 0.04, 0.04],
                            "limit": ["toe_cop", "friction"] * 3, "rank": [1, 2, 1, 2, 2, 1],
                            "share": [0.6, 0.4, 0.8, 0.2, 0.3, 0.7]})
    table = bsb_summary.most_binding(binding, ["mode", "direction"])
    assert table.to_dict("records") == [{"mode": "single", "direction": "forward", "binds most": "toe_cop",
                                         "points": "2 of 3", "mean share": 0.7}]


def test_study_ranges_count_the_points_whose_value_is_the_tighter_variants_stored_solution():
    """Per variant and direction: the balanced X range, the count, the largest |v| and how many of
    the balanced values are the tighter variant's solution as stored (a failed point never counts)."""
    from exobalance.bsb import study
    rows = [("loose", "forward", -0.02, "balanced", 1.2, "tighter_as_stored"),
            ("loose", "forward", 0.0, "balanced", 1.5, "static"),
            ("loose", "forward", 0.02, "solver_failure", np.nan, "tighter_as_stored"),
            ("loose", "backward", 0.0, "balanced", -0.9, "tighter_as_stored"),
            ("tight", "forward", 0.0, "balanced", 1.1, "sweep")]
    envelope = pd.DataFrame(rows, columns=["variant", "direction", "com_x_m", "status", "v_extreme_mps", "best_start"])
    envelope = envelope.assign(label=envelope["variant"], mode="single", com_y_m=1.0)
    out = study.ranges(envelope).set_index(["variant", "direction"])
    assert out.loc[("loose", "forward"), ["x_min_m", "x_max_m", "balanced", "max_abs_v_mps", "from_tighter"]].tolist() \
        == [-0.02, 0.0, 2, 1.5, 1]
    assert out.loc[("loose", "backward"), ["balanced", "max_abs_v_mps", "from_tighter"]].tolist() == [1, 0.9, 1]
    assert out.loc[("tight", "forward"), "from_tighter"] == 0


def test_a_height_studys_figure_names_each_row_by_its_height_and_only_where_the_mode_has_it():
    """One variant on several rows: a curve per row named by its COM height, the variant's label
    as the figure's title, and no legend entry for a row the mode has no points on."""
    from exobalance.core import figures
    rows = [(mode, y, x, d, v) for mode, heights in (("single", (0.9, 1.0)), ("double", (0.9,)))
            for y in heights for x in (-0.1, 0.0) for d, v in (("forward", 1.0 - x), ("backward", -1.0 - x))]
    envelope = pd.DataFrame(rows, columns=["mode", "com_y_m", "com_x_m", "direction", "v_extreme_mps"])
    envelope = envelope.assign(variant="rows", label="LLA, two rows", status="balanced", best_start="static")
    fig = figures.study_boundaries(envelope, "COM height", "tighter_as_stored")
    legends = [[t.get_text() for t in ax.get_legend().get_texts()] for ax in fig.axes]
    assert legends == [["Y = 0.90 m", "Y = 1.00 m"], ["Y = 0.90 m"]]
    assert fig.get_suptitle() == "LLA, two rows"


def test_the_gait_is_tested_at_its_own_height_and_against_the_paper_row_alone():
    """Single contact rows 0.90 m (|v| <= 1 m/s) and 1.00 m (|v| <= 0.5 m/s) over X in [-0.1, 0.1] m;
    swing states at Y = 0.95 m with v = 0.6 and 0.7 m/s: inside the interpolated 0.75 m/s at their own
    height, outside the Y = 1.00 m row alone (the paper's stand-in); a one-row variant gets only the
    stand-in."""
    from exobalance.bsb import study
    rows = [(y, x, d, s * limit) for y, limit in ((0.9, 1.0), (1.0, 0.5)) for x in (-0.1, 0.1)
            for d, s in (("forward", 1), ("backward", -1))]
    table = pd.DataFrame([{"mode": "single", "com_y_m": y, "com_x_m": x, "direction": d, "status": "balanced",
                           "v_extreme_mps": v} for y, x, d, v in rows])
    com = pd.DataFrame({"t_s": [0.0, 0.1], "phase": "swing", "com_x_m": 0.0, "com_y_m": 0.95,
                        "com_vx_mps": [0.6, 0.7]})
    gait = study.gait_inside(com, [table], [1.0]).set_index("against")
    assert gait.loc["own height", ["rows", "tested_fraction", "inside_fraction"]].tolist() == [2, 1.0, 1.0]
    assert gait.loc["Y = 1.00 m", ["rows", "tested_fraction", "inside_fraction"]].tolist() == [1, 1.0, 0.0]
    one_row = study.gait_inside(com, [table[table["com_y_m"] == 1.0]], [1.0])
    assert one_row["against"].tolist() == ["Y = 1.00 m"] and one_row["inside_fraction"].tolist() == [0.0]
