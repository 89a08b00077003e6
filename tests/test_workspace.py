"""COM workspaces: sampled configurations meet their constraints (checked with Pinocchio), the
optimized extremes bound the cloud, double contact lies inside single contact."""
import numpy as np
import pandas as pd
import pinocchio as pin
import pytest
from conftest import toe_off_pose
from exobalance.mina import pinocchio_model as pm
from exobalance.mina import workspace as ws

DRAWS = 60000


@pytest.fixture(scope="module")
def geometry(foot):
    return ws.ContactGeometry.from_table(foot, 90.0)


@pytest.fixture(scope="module")
def modes(planar_chain, geometry):
    """Per mode: (contact, sampled configurations, their COMs, x ranges by both methods)."""
    rng = np.random.default_rng(5)
    out = {}
    for mode in ws.MODES:
        contact = ws.ContactKinematics(planar_chain, geometry, mode)
        Q = ws.sample_configurations(planar_chain, contact, DRAWS, rng)
        coms = np.asarray(planar_chain.com(Q))
        ranges = ws.x_ranges(planar_chain, contact, Q, coms, 0.02, 0.0025, 3, rng)
        out[mode] = (contact, Q, coms, ranges)
    return out


def _pinocchio_points(pin_model, q):
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, pm.full_configuration(q))
    frame = {f.name: data.oMf[i] for i, f in enumerate(pin_model.frames)}
    return frame, data


@pytest.mark.parametrize("mode", ws.MODES)
def test_sampled_configurations_meet_their_constraints(modes, mode, pin_model, params, geometry):
    """Checked independently with Pinocchio frames on a subset of the samples."""
    _, Q, _, _ = modes[mode]
    assert Q.shape[1] > 1000
    assert np.all(Q >= params.lower[:, None] - 1e-12) and np.all(Q <= params.upper[:, None] + 1e-12)
    for q in Q[:, :: max(1, Q.shape[1] // 300)].T:
        frame, data = _pinocchio_points(pin_model, q)
        sole, toe = frame["left_sole"].translation[:2], frame["left_toe"].translation[:2]
        metatarsal = sole + (geometry.toe_b - geometry.patch_c) / geometry.toe_b * (toe - sole)
        heights = [frame[f"link{k}_end"].translation[1] for k in range(1, 8)]
        heights += [frame["left_heel"].translation[1], metatarsal[1]]
        heights += [(data.oMi[j].act(pin_model.inertias[j].lever))[1] for j in range(1, pin_model.njoints)]
        if mode == "single":  # the swing foot's front edge too (in double contact its toe patch bends flat)
            heights.append(toe[1])
        assert min(heights) >= -1e-9
        if mode == "double":
            np.testing.assert_allclose(metatarsal, [geometry.metatarsal_x, 0.0], atol=1e-9)
            sole_dir = (toe - sole) / np.linalg.norm(toe - sole)
            heel_up = -np.arctan2(sole_dir[1], sole_dir[0])
            assert -1e-9 <= heel_up <= geometry.max_heel_up + 1e-9


def test_a_swing_toe_below_the_ground_is_not_single_contact(planar_chain, params, geometry, pin_model):
    """The toe-off pose of double contact (metatarsal point on the ground, heel up 0.9 rad) with a
    straight plate has its front edge c sin(0.9) = 6.3 cm below the ground (Pinocchio): a double
    contact configuration, not a single contact one, and no sample or optimum of single contact."""
    q = toe_off_pose(planar_chain, params, geometry, 0.9)
    frame, _ = _pinocchio_points(pin_model, q)
    toe_depth = -frame["left_toe"].translation[1]
    assert toe_depth == pytest.approx(geometry.patch_c * np.sin(0.9), abs=1e-9)
    assert frame["left_heel"].translation[1] > 0.05
    single = ws.ContactKinematics(planar_chain, geometry, "single")
    assert single.violation(q[:, None])[0] == pytest.approx(toe_depth, abs=1e-9)
    assert ws.ContactKinematics(planar_chain, geometry, "double").violation(q[:, None])[0] <= 1e-9
    # the same plate with its toe patch bent flat (as the gait's swing foot just after toe-off) is clear
    assert single.violation(q[:, None], bend=0.9)[0] <= 1e-9
    com = np.asarray(planar_chain.com(q)).ravel()
    reached = ws.COMReach(planar_chain, single).solve(com, q[:, None])
    assert reached is None or single.violation(reached[:, None])[0] <= 1e-7  # never the toe-down pose itself


def test_pinned_point_is_where_the_paper_puts_it(geometry):
    """Paper: trailing front edge at -(l_s - b) = -0.165 m, metatarsal point at -(l_s - b + c) = -0.245 m."""
    assert geometry.front_edge_x == pytest.approx(-0.165)
    assert geometry.metatarsal_x == pytest.approx(-0.245)


@pytest.mark.parametrize("mode", ws.MODES)
def test_optimized_extremes_bound_the_cloud(modes, mode, planar_chain):
    """The most extreme cloud points of a few rows lie inside the optimum at their own exact height."""
    contact, Q, coms, ranges = modes[mode]
    extreme = ws.ExtremeCOM(planar_chain, contact)
    opt = ranges[(ranges.method == "optimized") & (ranges.status == "optimal")]
    for y in opt.y_m.to_numpy()[1:-1:3]:
        band = np.flatnonzero(np.abs(coms[1] - y) <= 0.01)
        for sign in (1.0, -1.0):
            i = band[np.argmin(sign * coms[0, band])]
            row = opt.iloc[np.argmin(np.abs(opt.y_m - coms[1, i]))]
            q_row = row[[f"q_{'min' if sign > 0 else 'max'}_{k}" for k in range(2, 8)]].to_numpy(float)
            best = extreme.solve(coms[1, i], sign, np.column_stack([Q[:, i], q_row]))
            assert best["status"] == "optimal"
            assert sign * best["x"] <= sign * coms[0, i] + 1e-7


def _gaps(planar_chain, contact, draws, seed) -> pd.DataFrame:
    """Per grid row: how far the sampled X extremes lie inside the optimized ones, and the band size."""
    rng = np.random.default_rng(seed)
    Q = ws.sample_configurations(planar_chain, contact, draws, rng)
    ranges = ws.x_ranges(planar_chain, contact, Q, np.asarray(planar_chain.com(Q)), 0.02, 0.0025, 3, rng)
    s = ranges[ranges.grid_row & (ranges.method == "sampled")].set_index("y_m")
    o = ranges[ranges.grid_row & (ranges.method == "optimized")].set_index("y_m")
    return pd.DataFrame({"min_side": s.x_min_m - o.x_min_m, "max_side": o.x_max_m - s.x_max_m, "n": s.n_samples})


@pytest.mark.parametrize("mode", ws.MODES)
def test_sampled_ranges_converge_to_the_optimized_ones(planar_chain, geometry, mode):
    """Sampling resolution: with 200,000 draws the sampled range lies within 6 cm inside the
    optimized one on every dense row (>= 300 band samples, top row excluded; a little outside is
    the +-2.5 mm band), and closer on average than with 50,000 draws on the same rows."""
    contact = ws.ContactKinematics(planar_chain, geometry, mode)
    coarse, fine = _gaps(planar_chain, contact, 50000, 1), _gaps(planar_chain, contact, 200000, 2)
    rows = fine.index[fine.n >= 300][:-1]
    fine_gaps = fine.loc[rows, ["min_side", "max_side"]].to_numpy()
    coarse_gaps = coarse.reindex(rows)[["min_side", "max_side"]].to_numpy()
    assert len(rows) >= 10
    assert fine_gaps.min() > -0.01 and fine_gaps.max() < 0.06
    assert np.nanmean(fine_gaps) < np.nanmean(coarse_gaps)


def test_double_contact_workspace_lies_inside_single(modes, planar_chain):
    contact_single, _, _, single = modes["single"]
    _, Q_double, _, double = modes["double"]
    # every double contact configuration is a single contact one whose toe patch is bent flat
    pitch = ws.heel_up_angle(np.asarray(planar_chain.frames(Q_double)[1]).reshape(-1, 7)[:, 6])
    assert contact_single.violation(Q_double, bend=pitch).max() <= 1e-9
    s = single[(single.method == "optimized") & (single.status == "optimal")].set_index("y_m")
    d = double[(double.method == "optimized") & (double.status == "optimal")].set_index("y_m")
    assert len(d) > 10
    common = d.index.intersection(s.index)
    assert len(common) == len(d)
    assert (s.loc[common, "x_min_m"] <= d.loc[common, "x_min_m"] + 1e-7).all()
    assert (s.loc[common, "x_max_m"] >= d.loc[common, "x_max_m"] - 1e-7).all()


@pytest.mark.slow
def test_grid_points_are_reached_and_flag_the_bsb_row(modes, planar_chain):
    contact, Q, coms, ranges = modes["single"]
    rows = ranges[(ranges.y_m >= 0.5) & (ranges.y_m <= 1.02)]
    g = ws.grid(planar_chain, contact, rows, Q, coms, 0.04, [1.0], False, 3)
    inside = g[g.in_workspace]
    q = inside[[f"theta_{k}_rad" for k in range(2, 8)]].to_numpy().T
    np.testing.assert_allclose(np.asarray(planar_chain.com(q)), inside[["com_x_m", "com_y_m"]].to_numpy().T,
                               atol=1e-7)
    assert contact.violation(q).max() <= 1e-7
    assert set(g[g.bsb].com_y_m) == {1.0} and g[g.bsb].in_workspace.all()
    assert 0.0 in set(g[g.bsb].com_x_m.round(10))
    # the hole of the single contact workspace (Y 0.56-0.76 m, around X = 0.1 m) is not reached
    hole = g[(g.com_y_m == 0.64) & (g.com_x_m.round(10) == 0.12)]
    assert len(hole) == 1 and not hole.in_workspace.iloc[0]
    assert ws.grid(planar_chain, contact, rows[rows.y_m == 1.0], Q, coms, 0.04, [1.0], True, 3).bsb.all()


def test_double_loop_closure_by_hand(planar_chain, params, geometry):
    """Upright right leg, heel-up 20 deg: the trailing foot's metatarsal point lands on its pin."""
    right = np.deg2rad([[-10.0], [5.0], [-95.0]])
    for Q in ws.close_double_loop(planar_chain, geometry, right, np.deg2rad([20.0])):
        if np.all(np.isfinite(Q)):
            point = np.asarray(planar_chain.point(Q[:, 0], geometry.metatarsal_local)).ravel()
            np.testing.assert_allclose(point, [geometry.metatarsal_x, 0.0], atol=1e-12)
            ang7 = np.asarray(planar_chain.frames(Q[:, 0])[1])[0, 6]
            assert ws.heel_up_angle(ang7) == pytest.approx(np.deg2rad(20.0))
