"""The checks of a BSB row, window or study point against the workspace grid, on hand-made grids."""
import numpy as np
import pandas as pd
import pytest
from exobalance import bsb
from exobalance.bsb.convergence import study_point_index
from exobalance.mina import workspace


def _grid(points_by_row: dict[float, list[float]], bsb_rows=(1.0,)) -> pd.DataFrame:
    rows = [{"com_x_m": x, "com_y_m": y, "in_workspace": True, "bsb": y in bsb_rows,
             **{f"theta_{k}_rad": 0.0 for k in range(2, 8)}} for y, xs in points_by_row.items() for x in xs]
    return pd.DataFrame(rows)


SINGLE = _grid({0.98: [-0.1, 0.0, 0.1], 1.0: [-0.1, 0.0, 0.1]})
DOUBLE = _grid({0.98: [0.0], 1.0: [0.0]})
WINDOW = {"x_window_m": [0.05, 0.2], "grid_stride": 1}


def test_a_row_without_single_contact_points_stops_naming_the_key_and_the_grids_span():
    with pytest.raises(ValueError, match=r"config workspace.bsb_rows_m: no grid point of any contact mode on the "
                                         r"row Y = 1.5 m .*span Y = 0.98 to 1 m"):
        workspace.check_bsb_rows(SINGLE, [1.0, 1.5], "single", print)


def test_a_row_without_double_contact_points_is_logged():
    said = []
    workspace.check_bsb_rows(DOUBLE, [1.0, 1.02], "double", said.append)
    assert len(said) == 1 and "no grid point of the double contact workspace on the row Y = 1.02 m" in said[0]
    workspace.check_bsb_rows(SINGLE, [0.98, 1.0], "single", said.append)  # every row has points: silent
    assert len(said) == 1


def test_a_window_without_single_contact_points_stops_and_one_without_double_contact_points_is_logged():
    with pytest.raises(ValueError, match=r"config bsb.x_window_m = \[0.2, 0.3\] holds no grid point of any contact "
                                         r"mode on the row Y = 1 m \(.* span X = -0.1 to 0.1 m\)"):
        bsb.check_window(SINGLE, {**WINDOW, "x_window_m": [0.2, 0.3]}, "single", print)
    said = []
    bsb.check_window(DOUBLE, WINDOW, "double", said.append)
    bsb.check_window(SINGLE, WINDOW, "single", said.append)  # 0.1 is inside
    assert len(said) == 1 and "holds no double contact grid point on the row Y = 1 m" in said[0]
    assert len(bsb.grid_points(DOUBLE, WINDOW)[0]) == 0


def test_a_study_point_is_the_grid_point_at_its_x_on_the_first_row_or_an_error():
    com, _ = bsb.grid_points(_grid({0.98: [0.0, 0.1], 1.0: [0.0, 0.1]}, bsb_rows=(0.98, 1.0)), WINDOW)
    assert np.allclose(com[study_point_index(com, {"mode": "single", "com_x_m": 0.1})], [0.1, 0.98])
    with pytest.raises(ValueError, match=r"key: com_x_m = 0 is no single contact grid point of the first BSB row "
                                         r"Y = 0.98 m inside bsb.x_window_m: those span X = 0.1 to 0.1 m"):
        study_point_index(com, {"mode": "single", "com_x_m": 0.0}, "key")


def test_a_studys_row_without_single_contact_points_stops_and_one_without_double_contact_points_is_logged():
    rows = {**WINDOW, "x_window_m": [-0.2, 0.2], "rows_m": [0.98, 1.02]}
    with pytest.raises(ValueError, match=r"config bsb.rows_m \(the study's rows_m\): no grid point of any contact "
                                         r"mode on the row Y = 1.02 m"):
        bsb.check_window(SINGLE, rows, "single", print)
    said = []
    bsb.check_window(DOUBLE, rows, "double", said.append)
    assert len(said) == 1 and "no double contact grid point on the row Y = 1.02 m" in said[0]
