"""Parameter tables: one CSV per paper table, validated before any job runs.

Every table has a spec: its columns, their kind and the rule each value must meet, and the
column pairs that must be ordered (lower bound <= upper bound). `load_table` reads a CSV
(lines starting with '#' are comments) and raises `TableError` naming the file, the row and the
rule broken, so a wrong table stops the workflow at parse time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd


class TableError(ValueError):
    """A parameter table that breaks its spec."""


RULES = {
    "finite": lambda v: math.isfinite(v),
    "positive": lambda v: math.isfinite(v) and v > 0,
    "nonnegative": lambda v: math.isfinite(v) and v >= 0,
    "fraction": lambda v: math.isfinite(v) and 0 <= v <= 1,
    "angle_deg": lambda v: math.isfinite(v) and -360 <= v <= 360,
    "angle_rad": lambda v: math.isfinite(v) and -2 * math.pi <= v <= 2 * math.pi,
    "sign": lambda v: v in (-1, 1),
    "dh_joint": lambda v: v in (2, 3, 4, 5, 6, 7),
    "link": lambda v: v in (1, 2, 3, 4, 5, 6, 7),
    "text": lambda v: isinstance(v, str) and v.strip() != "",
}
RULE_TEXT = {
    "finite": "must be a finite number",
    "positive": "must be a finite number > 0",
    "nonnegative": "must be a finite number >= 0",
    "fraction": "must be a number in [0, 1]",
    "angle_deg": "must be an angle in [-360, 360] deg",
    "angle_rad": "must be an angle in [-2 pi, 2 pi] rad",
    "sign": "must be +1 or -1",
    "dh_joint": "must be a DH joint number 2..7",
    "link": "must be a link number 1..7",
    "text": "must be a non-empty text",
}


@dataclass(frozen=True)
class Column:
    name: str
    rule: str = "finite"
    optional: bool = False  # an empty cell is allowed (the paper does not give the value)
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class TableSpec:
    columns: tuple[Column, ...]
    ordered: tuple[tuple[str, str], ...] = ()  # (lower, upper) column pairs
    key: str | None = None  # column that names a row in messages; must be unique
    rows: int | None = None  # exact number of rows, if fixed
    expected_keys: tuple = ()  # the key values that must all be present


def _contact(v) -> bool:
    return v == "off" or (str(v).isdigit() and int(v) > 0)


def _angle(name, rule="angle_deg"):
    return Column(name, rule)


SPECS: dict[str, TableSpec] = {
    "passive_torque": TableSpec(
        columns=(Column("joint", "text", choices=("ankle", "knee", "hip")),
                 Column("B1_Nm"), Column("k1_per_rad"), Column("B2_Nm"), Column("k2_per_rad")),
        key="joint", expected_keys=("ankle", "knee", "hip")),
    "links": TableSpec(
        columns=(Column("link", "link"), Column("body_part", "text"), Column("length_m", "positive"),
                 Column("robot_mass_kg", "nonnegative"), Column("robot_payload_mass_kg", "nonnegative"),
                 Column("human_mass_kg", "nonnegative"),
                 Column("robot_com_x_cm"), Column("robot_com_y_cm"),
                 Column("human_com_x_cm"), Column("human_com_y_cm")),
        key="link", expected_keys=(1, 2, 3, 4, 5, 6, 7)),
    "joint_ranges": TableSpec(
        columns=(Column("joint", "text", choices=("ankle", "knee", "hip")),
                 _angle("human_min_deg"), _angle("human_max_deg"),
                 _angle("robot_min_deg"), _angle("robot_max_deg")),
        ordered=(("human_min_deg", "human_max_deg"), ("robot_min_deg", "robot_max_deg")),
        key="joint", expected_keys=("ankle", "knee", "hip")),
    "dh_joint_map": TableSpec(
        columns=(Column("dh_joint", "dh_joint"), Column("side", "text", choices=("right", "left")),
                 Column("anatomical_joint", "text", choices=("ankle", "knee", "hip")),
                 Column("sign", "sign"), _angle("offset_deg")),
        key="dh_joint", expected_keys=(2, 3, 4, 5, 6, 7)),
    "lla_actuator": TableSpec(
        columns=(Column("no_load_speed_rpm", "positive"), Column("stall_torque_Nm", "positive"),
                 Column("output_min_rad", "angle_rad"), Column("output_max_rad", "angle_rad"),
                 Column("mid_stroke_rad", "angle_rad"), Column("bus_voltage_V", "positive")),
        ordered=(("output_min_rad", "output_max_rad"), ("output_min_rad", "mid_stroke_rad"),
                 ("mid_stroke_rad", "output_max_rad")),
        rows=1),
    "lla_joint_map": TableSpec(
        columns=(Column("joint", "text", choices=("ankle", "knee", "hip")), Column("sign", "sign"),
                 Column("offset_rad", "angle_rad")),
        key="joint", expected_keys=("ankle", "knee", "hip")),
    "gear_ratio_data": TableSpec(
        columns=(Column("output_angle_rad", "angle_rad"), Column("gear_ratio", "positive"))),
    "foot_and_gait": TableSpec(
        columns=(Column("heel_length_a_m", "positive"), Column("toe_length_b_m", "positive"),
                 Column("toe_patch_c_m", "positive"), Column("step_length_m", "positive"),
                 Column("swing_height_m", "positive"), Column("swing_back_fraction", "fraction"),
                 Column("swing_front_fraction", "fraction"), Column("swing_duration_s", "positive"),
                 Column("transfer_duration_s", "positive")),
        ordered=(("toe_patch_c_m", "toe_length_b_m"),), rows=1),
    "contact_sequence": TableSpec(
        columns=(Column("step", "positive"), Column("phase", "text", choices=("swing", "transfer")))
        + tuple(Column(c, "contact") for c in ("left_foot", "right_foot", "left_crutch", "right_crutch"))),
    "gait_waypoints": TableSpec(
        columns=(Column("waypoint", "text", choices=("swing_start", "back_mid", "front_mid", "foothold")),
                 Column("time_fraction", "fraction"), _angle("stance_ankle_deg"), _angle("stance_knee_deg"),
                 Column("swing_foot_pitch_deg", "angle_deg", optional=True)),
        key="waypoint", expected_keys=("swing_start", "back_mid", "front_mid", "foothold")),
    "measured_gait": TableSpec(
        columns=(Column("t_s", "nonnegative"), Column("phase", "text", choices=("transfer", "swing")))
        + tuple(_angle(f"{side}_{joint}_deg") for side in ("right", "left") for joint in ("ankle", "knee", "hip"))),
    # paper 002
    "es_exoskeleton_mass": TableSpec(
        columns=(Column("component", "text"), Column("mass_kg", "positive")), key="component"),
    "es_biped_body": TableSpec(
        columns=tuple(Column(c, "positive") for c in (
            "hip_mass_kg", "thigh_mass_kg", "shank_mass_kg", "foot_mass_kg", "thigh_inertia_kgm2",
            "shank_inertia_kgm2", "shank_length_m", "thigh_length_m", "heel_length_m",
            "foot_length_m")) + (Column("slope_rad", "angle_rad"),),
        ordered=(("heel_length_m", "foot_length_m"),), rows=1),
    "es_human_impedance": TableSpec(
        columns=(Column("joint", "text", choices=("hip", "swing_knee", "swing_ankle", "stance_ankle",
                                                  "stance_knee")),
                 Column("equilibrium_rad", "angle_rad"), Column("stiffness_Nm_per_rad", "nonnegative"),
                 Column("damping_Nms_per_rad", "nonnegative")),
        key="joint", expected_keys=("hip", "swing_knee", "swing_ankle", "stance_ankle", "stance_knee")),
    "es_pe_shaping_model": TableSpec(
        columns=tuple(Column(c, "positive") for c in (
            "hip_upper_body_mass_kg", "thigh_mass_kg", "shank_mass_kg", "foot_mass_kg",
            "knee_exo_mass_kg", "ankle_exo_mass_kg", "shoe_insert_mass_kg", "shank_length_m",
            "thigh_length_m", "foot_length_m")), rows=1),
    "es_actuator_generations": TableSpec(
        columns=(Column("generation", "nonnegative"), Column("device", "text"),
                 Column("motor_peak_torque_Nm", "positive", optional=True),
                 Column("motor_peak_power_W", "positive", optional=True),
                 Column("transmission_ratio", "positive"),
                 Column("efficiency_min", "fraction", optional=True),
                 Column("efficiency_max", "fraction", optional=True),
                 Column("continuous_torque_Nm", "positive", optional=True),
                 Column("peak_torque_limit_Nm", "positive", optional=True),
                 Column("peak_output_speed_rpm", "positive", optional=True),
                 Column("driver_current_A", "positive", optional=True)),
        ordered=(("efficiency_min", "efficiency_max"),), key="generation"),
    # reference results (paper values to compare with, never inputs to a computation)
    "ref_table2_equivalent": TableSpec(
        columns=(Column("link", "link"), Column("mass_kg", "positive"), Column("com_x_cm"),
                 Column("com_y_cm")), key="link", expected_keys=(1, 2, 3, 4, 5, 6, 7)),
    "ref_table3_combined": TableSpec(
        columns=(Column("joint", "text"), _angle("min_deg"), _angle("max_deg")),
        ordered=(("min_deg", "max_deg"),), key="joint"),
    "ref_table3_dh": TableSpec(
        columns=(Column("dh_joint", "dh_joint"), _angle("lower_deg"), _angle("upper_deg")),
        ordered=(("lower_deg", "upper_deg"),), key="dh_joint"),
    "ref_mina_numbers": TableSpec(
        columns=(Column("quantity", "text"), Column("value"), Column("unit", "text"),
                 Column("source", "text")), key="quantity"),
    "ref_es_claims": TableSpec(
        columns=(Column("quantity", "text"), Column("value"), Column("unit", "text"),
                 Column("source", "text")), key="quantity"),
    "ref_es_table3": TableSpec(
        columns=(Column("strategy", "text", choices=("passive", "PE", "KE", "total")),
                 Column("kappa", "nonnegative"), Column("mu", "positive"),
                 Column("step_length_m", "positive"), Column("step_velocity_mps", "positive"),
                 Column("step_period_s", "positive"))),
    "ref_es_table4": TableSpec(
        columns=(Column("mu", "positive"), Column("step_velocity_mps", "positive"),
                 Column("predicted_velocity_mps", "positive"))),
}
RULES["contact"] = _contact
RULE_TEXT["contact"] = "must be 'off' or a positive placement number"
TEXT_RULES = {"text", "contact"}


def _fail(path, message: str):
    raise TableError(f"{path}: {message}")


def _row_name(spec: TableSpec, df: pd.DataFrame, i: int) -> str:
    name = f"data row {i + 1}"
    if spec.key and spec.key in df.columns:
        name += f" ({spec.key}={df[spec.key].iloc[i]})"
    return name


def _check_column(path, spec: TableSpec, df: pd.DataFrame, col: Column):
    text = col.rule in TEXT_RULES
    for i, raw in enumerate(df[col.name]):
        missing = pd.isna(raw) or (isinstance(raw, str) and raw.strip() == "")
        if missing:
            if col.optional:
                continue
            _fail(path, f"{_row_name(spec, df, i)}: column '{col.name}' is missing (empty or NaN); "
                        f"it {RULE_TEXT[col.rule]}")
        value = str(raw).strip() if text else raw
        if not text:
            try:
                value = float(raw)
            except (TypeError, ValueError):
                _fail(path, f"{_row_name(spec, df, i)}: column '{col.name}' = {raw!r} is not a number")
        if not RULES[col.rule](value):
            _fail(path, f"{_row_name(spec, df, i)}: column '{col.name}' = {raw!r} {RULE_TEXT[col.rule]}")
        if col.choices and value not in col.choices:
            _fail(path, f"{_row_name(spec, df, i)}: column '{col.name}' = {raw!r} must be one of "
                        f"{', '.join(col.choices)}")


def validate(df: pd.DataFrame, spec: TableSpec, path) -> pd.DataFrame:
    """Check `df` against `spec`; return it with numeric columns as floats (ints for keys)."""
    missing = [c.name for c in spec.columns if c.name not in df.columns]
    if missing:
        _fail(path, f"missing column(s) {', '.join(missing)}; the table needs "
                    f"{', '.join(c.name for c in spec.columns)}")
    if df.empty:
        _fail(path, "has no data rows")
    if spec.rows is not None and len(df) != spec.rows:
        _fail(path, f"has {len(df)} data rows; it must have exactly {spec.rows}")
    for col in spec.columns:
        _check_column(path, spec, df, col)
    df = df.copy()
    for col in spec.columns:
        if col.rule not in TEXT_RULES:
            df[col.name] = df[col.name].astype(float)
        else:
            df[col.name] = df[col.name].astype(str).str.strip()
    for lower, upper in spec.ordered:
        for i in range(len(df)):
            lo, hi = df[lower].iloc[i], df[upper].iloc[i]
            if pd.notna(lo) and pd.notna(hi) and lo > hi:
                _fail(path, f"{_row_name(spec, df, i)}: '{lower}' = {lo:g} is above '{upper}' = {hi:g}; "
                            f"the lower bound must not exceed the upper bound")
    if spec.key:
        dup = df[spec.key][df[spec.key].duplicated()]
        if len(dup):
            _fail(path, f"column '{spec.key}' has the value {dup.iloc[0]!r} more than once")
        present = set(df[spec.key])
        absent = [k for k in spec.expected_keys if k not in present]
        if absent:
            _fail(path, f"column '{spec.key}' lacks the row(s) {', '.join(map(str, absent))}")
    return df


def load_table(path, kind: str) -> pd.DataFrame:
    """Read and validate one parameter table; `kind` names its spec in SPECS."""
    path = Path(path)
    if not path.is_file():
        _fail(path, f"the {kind} table does not exist")
    try:
        df = pd.read_csv(path, comment="#", skipinitialspace=True, dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        _fail(path, f"is not a valid CSV table: {err}")
    df = df.replace({"": None})
    table = validate(df, SPECS[kind], path)
    if SPECS[kind].key and SPECS[kind].columns[0].rule in ("link", "dh_joint"):
        table[SPECS[kind].key] = table[SPECS[kind].key].astype(int)
    return table


def load_all(paths: dict[str, str]) -> dict[str, pd.DataFrame]:
    """Load every table named in the config's `tables` section (key = spec name)."""
    unknown = sorted(set(paths) - set(SPECS))
    if unknown:
        raise TableError(f"config 'tables': unknown table key(s) {', '.join(unknown)}")
    return {kind: load_table(path, kind) for kind, path in paths.items()}
