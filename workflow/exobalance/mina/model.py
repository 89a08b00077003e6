"""The equivalent DH model of the combined human-exoskeleton system (paper 000, Table 2-3, eq. 7).

The robot and human link parameters combine into one point mass per link,
m_i = m_i^R + m_i^H and r_i = (m_i^R r_i^R + m_i^H r_i^H) / m_i; the combined joint range is the
intersection of the human and robot ranges, mapped to DH joint bounds through eq. 7.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

CM = 0.01
N_LINKS = 7
DH_JOINTS = (2, 3, 4, 5, 6, 7)


def equivalent_links(links: pd.DataFrame) -> pd.DataFrame:
    """One row per link: the equivalent point mass and its local COM, beside the robot and human inputs."""
    links = links.sort_values("link").reset_index(drop=True)
    robot_mass = links["robot_mass_kg"] + links["robot_payload_mass_kg"]
    human_mass = links["human_mass_kg"]
    mass = robot_mass + human_mass
    if (mass <= 0).any():
        bad = links.loc[mass <= 0, "link"].tolist()
        raise ValueError(f"links {bad}: robot plus human mass must be positive")
    out = pd.DataFrame({"link": links["link"].astype(int), "body_part": links["body_part"],
                        "length_m": links["length_m"], "mass_kg": mass})
    for axis in ("x", "y"):
        robot = links[f"robot_com_{axis}_cm"] * CM
        human = links[f"human_com_{axis}_cm"] * CM
        out[f"com_{axis}_m"] = (robot_mass * robot + human_mass * human) / mass
    out["robot_mass_kg"] = robot_mass
    out["human_mass_kg"] = human_mass
    for who in ("robot", "human"):
        for axis in ("x", "y"):
            out[f"{who}_com_{axis}_m"] = links[f"{who}_com_{axis}_cm"] * CM
    return out


def combined_ranges(ranges: pd.DataFrame) -> pd.DataFrame:
    """The combined system's anatomical range: the intersection of the human and robot ranges."""
    out = pd.DataFrame({
        "joint": ranges["joint"],
        "min_deg": np.maximum(ranges["human_min_deg"], ranges["robot_min_deg"]),
        "max_deg": np.minimum(ranges["human_max_deg"], ranges["robot_max_deg"]),
    })
    empty = out[out["min_deg"] > out["max_deg"]]
    if len(empty):
        raise ValueError(f"joint {empty['joint'].iloc[0]}: the human and robot ranges do not overlap")
    return out


def dh_joint_bounds(combined: pd.DataFrame, joint_map: pd.DataFrame) -> pd.DataFrame:
    """DH bounds from anatomical ranges via eq. 7: theta_anat = sign * theta_DH + offset."""
    rng = combined.set_index("joint")
    rows = []
    for m in joint_map.sort_values("dh_joint").itertuples():
        lo, hi = rng.loc[m.anatomical_joint, "min_deg"], rng.loc[m.anatomical_joint, "max_deg"]
        ends = sorted(((lo - m.offset_deg) / m.sign + 0.0, (hi - m.offset_deg) / m.sign + 0.0))  # + 0.0: no -0
        rows.append({"dh_joint": int(m.dh_joint), "side": m.side, "anatomical_joint": m.anatomical_joint,
                     "sign": int(m.sign), "offset_deg": m.offset_deg,
                     "anatomical_min_deg": lo, "anatomical_max_deg": hi,
                     "lower_deg": ends[0], "upper_deg": ends[1],
                     "lower_rad": np.deg2rad(ends[0]), "upper_rad": np.deg2rad(ends[1])})
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class ChainParameters:
    """Everything the planar chain needs: link lengths, point masses, local COMs, joint 1, gravity."""
    lengths: np.ndarray  # (7,) m
    masses: np.ndarray  # (7,) kg
    coms: np.ndarray  # (7, 2) m, local COM of link i in frame i (distal end of link i)
    fixed_joint_1_rad: float
    gravity: float  # m/s^2, acting along -Y
    lower: np.ndarray  # (6,) DH bounds of joints 2..7, rad
    upper: np.ndarray

    @property
    def total_mass(self) -> float:
        return float(self.masses.sum())

    @property
    def weight(self) -> float:
        return self.total_mass * self.gravity

    @classmethod
    def from_tables(cls, equivalent: pd.DataFrame, bounds: pd.DataFrame, fixed_joint_1_deg: float,
                    gravity: float) -> "ChainParameters":
        eq = equivalent.sort_values("link")
        b = bounds.sort_values("dh_joint")
        return cls(lengths=eq["length_m"].to_numpy(float), masses=eq["mass_kg"].to_numpy(float),
                   coms=eq[["com_x_m", "com_y_m"]].to_numpy(float),
                   fixed_joint_1_rad=float(np.deg2rad(fixed_joint_1_deg)), gravity=float(gravity),
                   lower=b["lower_rad"].to_numpy(float), upper=b["upper_rad"].to_numpy(float))


def anatomical_to_dh(anatomical_rad: dict[str, float], joint_map: pd.DataFrame) -> np.ndarray:
    """DH angles theta_2..7 from anatomical angles keyed '<side>_<joint>' (eq. 7 inverted)."""
    out = []
    for m in joint_map.sort_values("dh_joint").itertuples():
        value = anatomical_rad[f"{m.side}_{m.anatomical_joint}"]
        out.append((value - np.deg2rad(m.offset_deg)) / m.sign)
    return np.array(out)


def build_parameters(tables: dict[str, pd.DataFrame], fixed_joint_1_deg: float,
                     gravity: float) -> tuple[ChainParameters, pd.DataFrame, pd.DataFrame]:
    """The equivalent links, DH bounds and chain parameters from the loaded tables."""
    equivalent = equivalent_links(tables["links"])
    bounds = dh_joint_bounds(combined_ranges(tables["joint_ranges"]), tables["dh_joint_map"])
    return ChainParameters.from_tables(equivalent, bounds, fixed_joint_1_deg, gravity), equivalent, bounds
