"""Parameter tables: the shipped ones load; a wrong one fails naming the file, the row and the rule."""
import re

import pytest
from conftest import CONFIG, table_path
from exobalance.core import tables
from exobalance.core.tables import TableError


@pytest.mark.parametrize("name", sorted(CONFIG["tables"]))
def test_shipped_tables_are_valid(name):
    df = tables.load_table(table_path(name), name)
    assert len(df) > 0


def _broken(tmp_path, name, edit):
    """A copy of the shipped table `name` with `edit(lines)` applied to its data lines."""
    lines = table_path(name).read_text().splitlines()
    data = [i for i, line in enumerate(lines) if line and not line.startswith("#")]
    edit(lines, data)
    path = tmp_path / f"{name}.csv"
    path.write_text("\n".join(lines) + "\n")
    return path


def _set_cell(lines, data, row, column, value):
    header = lines[data[0]].split(",")
    cells = lines[data[row]].split(",")
    cells[header.index(column)] = value
    lines[data[row]] = ",".join(cells)


def test_negative_mass_names_file_row_and_rule(tmp_path):
    path = _broken(tmp_path, "links", lambda lines, data: _set_cell(lines, data, 4, "human_mass_kg", "-57.177"))
    with pytest.raises(TableError) as err:
        tables.load_table(path, "links")
    message = str(err.value)
    assert str(path) in message
    assert "data row 4 (link=4)" in message
    assert "'human_mass_kg'" in message and ">= 0" in message


def test_negative_length_is_rejected(tmp_path):
    path = _broken(tmp_path, "links", lambda lines, data: _set_cell(lines, data, 2, "length_m", "-0.422"))
    with pytest.raises(TableError, match=r"data row 2 \(link=2\): column 'length_m' = '-0.422' must be a finite number > 0"):
        tables.load_table(path, "links")


@pytest.mark.parametrize("value", ["", "NaN", "nan"])
def test_missing_or_nan_value_is_rejected(tmp_path, value):
    path = _broken(tmp_path, "passive_torque", lambda lines, data: _set_cell(lines, data, 3, "k2_per_rad", value))
    with pytest.raises(TableError, match=r"data row 3 \(joint=hip\): column 'k2_per_rad'"):
        tables.load_table(path, "passive_torque")


def test_missing_column_is_rejected(tmp_path):
    def drop_column(lines, data):
        for i in data:
            lines[i] = ",".join(lines[i].split(",")[:-1])
    path = _broken(tmp_path, "joint_ranges", drop_column)
    with pytest.raises(TableError, match="missing column.*robot_max_deg"):
        tables.load_table(path, "joint_ranges")


def test_lower_bound_above_upper_bound_is_rejected(tmp_path):
    path = _broken(tmp_path, "joint_ranges", lambda lines, data: _set_cell(lines, data, 2, "robot_min_deg", "130"))
    with pytest.raises(TableError, match=re.escape("data row 2 (joint=knee): 'robot_min_deg' = 130 is above "
                                                   "'robot_max_deg' = 118")):
        tables.load_table(path, "joint_ranges")


def test_out_of_range_angle_is_rejected(tmp_path):
    path = _broken(tmp_path, "lla_actuator", lambda lines, data: _set_cell(lines, data, 1, "output_min_rad", "-23"))
    with pytest.raises(TableError, match=r"'output_min_rad' = '-23' must be an angle in \[-2 pi, 2 pi\] rad"):
        tables.load_table(path, "lla_actuator")


def test_missing_row_is_rejected(tmp_path):
    path = _broken(tmp_path, "links", lambda lines, data: lines.pop(data[7]))
    with pytest.raises(TableError, match="lacks the row"):
        tables.load_table(path, "links")


@pytest.mark.parametrize("name, row, column, value, message", [
    ("dh_joint_map", 2, "dh_joint", "2", "more than once"),
    ("links", 1, "robot_com_x_cm", "abc", "'abc' is not a number"),
    ("contact_sequence", 1, "left_foot", "maybe", "must be 'off' or a positive placement number"),
    ("dh_joint_map", 1, "side", "middle", "must be one of right, left"),
])
def test_bad_cell_is_rejected(tmp_path, name, row, column, value, message):
    path = _broken(tmp_path, name, lambda lines, data: _set_cell(lines, data, row, column, value))
    with pytest.raises(TableError, match=re.escape(message)):
        tables.load_table(path, name)


def test_missing_file_and_unknown_key_are_rejected(tmp_path):
    with pytest.raises(TableError, match="does not exist"):
        tables.load_table(tmp_path / "nope.csv", "links")
    with pytest.raises(TableError, match="unknown table key"):
        tables.load_all({"linkz": str(table_path("links"))})
