"""The whole workflow on the smoke config, in a copy of the repository: outputs, provenance,
manifests, what reruns after an edit, and errors before any job runs.

The smoke run is made once per session (`smoke_run`, shared by pytest-xdist's workers) and only
read; the tests that run Snakemake in place or edit files share a copy of it (`smoke_workdir`) and
one worker (the xdist group IN_PLACE); every other run works in a copy of its own."""
import fcntl
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pinocchio as pin
import pytest
import yaml
from conftest import REPO
from exobalance.core import provenance, same_results

pytestmark = pytest.mark.slow  # every test here runs the workflow

SMOKE = yaml.safe_load((REPO / "config/smoke.yaml").read_text())

SMOKE_TOLERANCE_M = 1e-3  # bsb.tolerances.length_m of config.yaml (smoke.yaml keeps it)
SNAKEMAKE = str(Path(sys.executable).parent / "snakemake")
IGNORE = shutil.ignore_patterns(".venv", ".git", "results", "logs", ".snakemake", "__pycache__", "*.egg-info",
                                ".pytest_cache")
STAGE_OUTPUTS = {
    "model": ["results/model/equivalent_model.parquet", "results/model/joint_bounds.parquet",
              "results/model/summary.parquet"],
    "actuator": ["results/actuator/gear_ratio_fit.parquet", "results/actuator/joint_limits.parquet"],
    "workspace": [f"results/workspace/{mode}_{kind}.parquet" for mode in ("single", "double")
                  for kind in ("cloud", "xrange", "boundary", "grid")],
    "gait": ["results/gait/joint_trajectories.parquet", "results/gait/com_trajectory.parquet",
             "results/gait/checks.parquet"],
    "bsb": [f"results/bsb/{mode}_{direction}{kind}.parquet" for mode in ("single", "double")
            for direction in ("forward", "backward") for kind in ("", "_trajectories", "_starts")],
    "bsb_refine_points": [f"results/bsb/{mode}_{direction}_refine_points_{part}{kind}.parquet" for mode in ("single", "double")
                          for direction in ("forward", "backward") for part in range(2)  # smoke: 2 parts
                          for kind in ("", "_starts")],
    "bsb_refine": [f"results/bsb/{mode}_{direction}_refined{kind}.parquet" for mode in ("single", "double")
                   for direction in ("forward", "backward") for kind in ("", "_trajectories", "_starts")],
    "bsb_table": [f"results/bsb/{mode}{kind}.parquet" for mode in ("single", "double") for kind in ("", "_trajectories")],
    "bsb_summary": ["results/bsb/summary.parquet", "results/bsb/gait_inside.parquet",
                    "results/bsb/paper_vs_ours.parquet", "results/bsb/starts.parquet",
                    "results/bsb/start_summary.parquet", "results/bsb/binding_limits.parquet",
                    "results/bsb/enclosure.parquet"],
    "balance_measures": ["results/balance/lip_comparison.parquet", "results/balance/lip_agreement.parquet",
                         "results/balance/gait_margins.parquet", "results/balance/area_sensitivities.parquet"],
    "bsb_convergence_point": ["results/bsb/convergence_0.parquet", "results/bsb/convergence_0_starts.parquet"],
    "bsb_convergence": ["results/bsb/convergence.parquet", "results/bsb/convergence_starts.parquet"],
    "actuator_designs": ["results/shaping/actuator_designs.parquet", "results/shaping/exoskeleton_mass.parquet"],
    "shaping_gaits": ["results/shaping/gaits.parquet", "results/shaping/orbits.parquet"],
    "shaping_tables": ["results/shaping/table3.parquet", "results/shaping/table4.parquet",
                       "results/shaping/metabolic_cost.parquet"],
    "pe_shaping": ["results/shaping/pe_shaping_torques.parquet"],
    "compare": ["results/compare/paper_vs_ours.parquet"],
}
FIGURES = ["fig03_actuator_limits", "fig09_workspaces", "fig10_joint_trajectories", "fig11_bsb", "fig12_gait_bsb",
           "bsb_convergence", "bsb_binding_limits", "balance_measures", "gait_margins", "bsb_area_sensitivity",
           "fig13_nominal_gait", "fig14_phase_portraits", "fig15_metabolic_cost",
           "fig18_pe_shaping_torques"]


def copy_repo(dest: Path) -> Path:
    shutil.copytree(REPO, dest, ignore=IGNORE)
    return dest


def snakemake(workdir: Path, *args, configs=(), check=True, env=None):
    """Run snakemake on the smoke config (plus `configs` on top of it) in `workdir`, with the
    environment variables `env` set."""
    cmd = [SNAKEMAKE, "--cores", "2", *args, "--configfile", "config/smoke.yaml", *map(str, configs)]
    done = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env={**os.environ, **(env or {})})
    if check and done.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed:\n{done.stdout}\n{done.stderr}")
    return done


def planned_jobs(workdir: Path, *args, configs=()) -> set[str]:
    """The rules a dry run would execute (its 'Job stats' table)."""
    out = snakemake(workdir, "--dry-run", *args, configs=configs).stdout
    if "Nothing to be done" in out:
        return set()
    table = out.split("Job stats:", 1)[1].split("total", 1)[0]
    return {m.group(1) for m in re.finditer(r"^(\w+)\s+\d+\s*$", table, re.M)} - {"job"}


IN_PLACE = pytest.mark.xdist_group("in_place")  # the tests that run Snakemake in smoke_workdir, on one worker
STUDY = pytest.mark.xdist_group("study")  # the tests of study_run, on one worker (it is made once per worker)


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
    """The smoke workflow's run in a copy of the repository, made once for all xdist workers (the
    first makes it under a lock, the others wait for it); read only."""
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # the folder the workers' temporary folders share
    workdir, done = root / "smoke" / "repo", root / "smoke" / "done"
    with open(root / "smoke.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            shutil.rmtree(workdir.parent, ignore_errors=True)
            snakemake(copy_repo(workdir))
            done.touch()
    return workdir


@pytest.fixture(scope="module")
def smoke_workdir(smoke_run, tmp_path_factory):
    """A copy of the smoke run for the tests that run Snakemake in place or edit its files (IN_PLACE)."""
    return _copy_of_run(smoke_run, tmp_path_factory.mktemp("in_place") / "run")


class EditedFile:
    """Edit a file's bytes for the length of a `with` block, then restore its content and mtime."""

    def __init__(self, path: Path, edit_bytes):
        self.path, self.edit = path, edit_bytes

    def __enter__(self):
        self.data, self.stat = self.path.read_bytes(), self.path.stat()
        self.path.write_bytes(self.edit(self.data))
        return self.path

    def __exit__(self, *exc):
        self.path.write_bytes(self.data)
        os.utime(self.path, ns=(self.stat.st_atime_ns, self.stat.st_mtime_ns))


def text_edit(edit):
    return lambda data: edit(data.decode()).encode()


@IN_PLACE
def test_smoke_run_writes_every_output(smoke_workdir):
    for outputs in STAGE_OUTPUTS.values():
        for out in outputs:
            assert (smoke_workdir / out).is_file(), out
    for extra in ("results/model/mina_v2_equivalent.urdf", "results/compare/paper_vs_ours.md",
                  "results/compare/key_results.md", "results/page/results.md",
                  *(f"results/figures/{fig}.{ext}" for fig in FIGURES for ext in ("pdf", "png"))):
        assert (smoke_workdir / extra).stat().st_size > 0
    assert planned_jobs(smoke_workdir) == set()


@IN_PLACE
def test_report_registers_every_figure_and_table(smoke_workdir):
    """The zipped report holds exactly the registered files: every figure and table, no manifest."""
    snakemake(smoke_workdir, "--report", "results/report.zip")
    with zipfile.ZipFile(smoke_workdir / "results/report.zip") as report:
        files = {Path(name).name for name in report.namelist() if "/data/raw/" in name}
    produced = {p.name for p in (smoke_workdir / "results").rglob("*") if p.suffix in (".parquet", ".pdf", ".png")}
    assert produced <= files
    assert {"mina_v2_equivalent.urdf", "paper_vs_ours.md"} <= files  # compare's and bsb_summary's
    assert "MANIFEST.sha256" not in files


def test_paper_comparison(smoke_run):
    """Model, tables and actuator agree with the paper; workspace and gait rows are there, finite,
    and their differences explained in the README."""
    table = pd.read_parquet(smoke_run / "results/compare/paper_vs_ours.parquet")
    exact = table[table.group.isin(["model", "Table 2", "Table 3", "actuator"])]
    assert len(exact) == 2 + 21 + 18 + 8
    assert exact["agrees"].all(), exact[~exact["agrees"]]
    designs = table[table.group == "paper 002 actuators"].set_index("quantity")["agrees"]
    assert len(designs) == 6
    assert not designs["Generation Zero peak output torque"]  # 50.7 Nm from the specs (README)
    assert designs.drop("Generation Zero peak output torque").all()
    rest = table[table.group.isin(["workspace", "gait"])]
    assert len(rest) == 6 and rest.ours.notna().all()


def test_the_convergence_study_keeps_the_pipelines_values_on_its_own_meshes(smoke_run):
    """On the sweep mesh and on the reported mesh the study's value is at least the one the pipeline
    reports there (the pipeline's solution is one of the study's candidates, checked again, and not
    a start: solving from it would be the pipeline's solve again)."""
    study = pd.read_parquet(smoke_run / "results/bsb/convergence.parquet")
    study_starts = pd.read_parquet(smoke_run / "results/bsb/convergence_starts.parquet")
    for point in SMOKE["bsb"]["convergence"]["points"]:
        pipeline = pd.read_parquet(smoke_run / f"results/bsb/{point['mode']}.parquet")
        row = pipeline[np.isclose(pipeline["com_x_m"], point["com_x_m"]) & (pipeline["direction"] == point["direction"])]
        sign = 1.0 if point["direction"] == "forward" else -1.0
        at = study[(study["mode"] == point["mode"]) & np.isclose(study["com_x_m"], point["com_x_m"])
                   & (study["direction"] == point["direction"])]
        sweep_mesh = (at["intervals"] == SMOKE["bsb"]["sweep_mesh"]["intervals"]) & (at["points_per_interval"] == SMOKE["bsb"]["sweep_mesh"]["points_per_interval"])
        for level, name, mesh_rows in (("sweep_", "sweep", at[sweep_mesh]), ("", "refined", at[at["reported_mesh"]])):
            assert row[f"{level}status"].item() == "balanced" and len(mesh_rows) == 1
            assert sign * mesh_rows["v_extreme_mps"].item() >= sign * row[f"{level}v_extreme_mps"].item() - 1e-9
            on_mesh = study_starts[(study_starts["mode"] == point["mode"]) & np.isclose(study_starts["com_x_m"], point["com_x_m"])
                                   & (study_starts["direction"] == point["direction"])
                                   & (study_starts["intervals"] == mesh_rows["intervals"].item())
                                   & (study_starts["points_per_interval"] == mesh_rows["points_per_interval"].item())]
            assert f"{name}_as_stored" in set(on_mesh["start"]) and name not in set(on_mesh["start"])


def test_every_balanced_single_contact_solution_keeps_the_swing_foot_above_the_ground(smoke_run, pin_model):
    """Each balanced single contact trajectory, refitted from its stored samples as the clamped cubic
    B-spline on its mesh's knots (exact: the samples lie in that space) and evaluated on the check's
    fine grid: the swing foot's heel, metatarsal point and front edge (Pinocchio frames of the
    straight plate) stay above the ground to the check's length tolerance."""
    from exobalance.mina import pinocchio_model as pm
    from scipy.interpolate import make_lsq_spline
    results = pd.read_parquet(smoke_run / "results/bsb/single.parquet")
    trajectories = pd.read_parquet(smoke_run / "results/bsb/single_trajectories.parquet")
    frames = [pin_model.getFrameId(name) for name in ("left_heel", "left_toe")]
    data = pin_model.createData()
    balanced = results[results.status == "balanced"]
    assert len(balanced) > 0
    for r in balanced.itertuples():
        samples = trajectories[(trajectories.direction == r.direction) & np.isclose(trajectories.com_x_m, r.com_x_m)]
        t = samples.t_s.to_numpy()
        breaks = r.horizon_s * np.linspace(0.0, 1.0, r.intervals + 1) ** r.grading
        knots = np.r_[[0.0] * 3, breaks, [r.horizon_s] * 3]
        spline = make_lsq_spline(t, samples[[f"theta_{k}_rad" for k in range(2, 8)]].to_numpy(), knots, k=3)
        np.testing.assert_allclose(spline(t), samples[[f"theta_{k}_rad" for k in range(2, 8)]], atol=1e-9)
        fine = np.unique(np.concatenate([np.linspace(a, b, r.check_points_per_interval + 1)
                                         for a, b in zip(breaks[:-1], breaks[1:])]))
        lowest = np.inf
        for q in spline(fine):
            pin.framesForwardKinematics(pin_model, data, pm.full_configuration(q))
            lowest = min(lowest, *(data.oMf[f].translation[1] for f in frames))
        assert lowest >= -SMOKE_TOLERANCE_M, (r.direction, r.com_x_m, lowest)


def test_the_starts_table_holds_every_start_and_each_points_value(smoke_run):
    """starts.parquet, joined from the solving stages' starts tables: as many starts and iterations per
    point as the tables count, and the start marked best has the point's value and passes."""
    starts = pd.read_parquet(smoke_run / "results/bsb/starts.parquet")
    key = ["mode", "direction", "com_x_m", "com_y_m"]
    for level, tables in (("sweep", [f"{m}_{d}" for m in ("single", "double") for d in ("forward", "backward")]),
                          ("refinement", ["single", "double"])):
        table = pd.concat([pd.read_parquet(smoke_run / f"results/bsb/{name}.parquet") for name in tables])
        if level == "refinement":
            table = table[table["refined"]]
        ours = starts[starts["level"] == level]
        work = ours.groupby(key).agg(starts=("start", "size"), iterations=("iterations", "sum")).reset_index()
        merged = table.merge(work, on=key, suffixes=("", "_read"))
        assert len(merged) == len(table) > 0
        assert (merged["starts"] == merged["starts_read"]).all()
        assert (merged["iterations"] == merged["iterations_read"]).all()
        best = table[table["status"] == "balanced"].merge(ours[ours["best"]], on=key)
        assert len(best) == (table["status"] == "balanced").sum() and best["passed"].all()
        assert np.allclose(best["v_mps"], best["v_extreme_mps"], atol=1e-6)


def test_readme_shows_the_generated_comparison(smoke_run):
    """The README's key results and docs/results.md's first table are the generated ones (the smoke
    run's, which equal the paper run's: these stages do not depend on what smoke.yaml changes)."""
    key = (smoke_run / "results/compare/key_results.md").read_text()
    assert key in (REPO / "README.md").read_text(), "README's key results table is out of date"
    table = (smoke_run / "results/compare/paper_vs_ours.md").read_text()
    assert table in (REPO / "docs/results.md").read_text(), "docs/results.md's paper-versus-ours table is out of date"


def test_outputs_carry_provenance(smoke_run):
    for stage, outputs in STAGE_OUTPUTS.items():
        for out in outputs:
            meta = provenance.read_provenance(smoke_run / out)
            assert meta["stage"] == stage
            assert meta["source_sha256"] == provenance.code_hash(smoke_run / "scripts" / f"{stage}.py",
                                                                 smoke_run / "workflow" / "exobalance")
            assert len(meta["config_sha256"]) == 64
            assert meta["dependencies"]["casadi"] and meta["dependencies"]["pin"]
            for path, digest in meta["inputs"].items():
                assert provenance.sha256_file(smoke_run / path) == digest
    assert provenance.read_provenance(smoke_run / STAGE_OUTPUTS["actuator"][1])["params"]["limit_samples"] == 11


@IN_PLACE
def test_verify_passes_then_names_a_changed_file(smoke_workdir):
    ok = snakemake(smoke_workdir, "verify")
    assert "0 problem(s)" in ok.stderr
    target = smoke_workdir / "results/actuator/joint_limits.parquet"
    with EditedFile(target, lambda data: data + b"x"):
        bad = snakemake(smoke_workdir, "verify", check=False)
    assert bad.returncode != 0
    assert "results/actuator/joint_limits.parquet: changed since it was written" in bad.stderr
    assert "0 problem(s)" in snakemake(smoke_workdir, "verify").stderr


def _bump_first_number(column):
    def edit(text):
        lines = text.splitlines()
        i = next(k for k, line in enumerate(lines) if line and not line.startswith("#"))
        col = lines[i].split(",").index(column)
        cells = lines[i + 1].split(",")
        cells[col] = str(float(cells[col]) * 1.01)
        lines[i + 1] = ",".join(cells)
        return "\n".join(lines) + "\n"
    return edit


MODEL, ACTUATOR, WORKSPACE, GAIT, DESIGNS = "model", "actuator", "workspace", "gait", "actuator_designs"
CONVERGENCE = {"bsb_convergence_point", "bsb_convergence"}
BALANCE = "balance_measures"
BSB = {"bsb", "bsb_refine_points", "bsb_refine", "bsb_table", "bsb_summary", BALANCE} | CONVERGENCE  # every NLP and what follows
REFINED = BSB - {"bsb"}  # the refined NLPs and what follows from them
SUMMARY = {"bsb_summary", BALANCE}  # the gait against the BSBs
SHAPING = {"shaping_gaits", "shaping_tables", "pe_shaping"}


def compare_if_upstream(stages: set) -> set:
    """compare reads the model, actuator, workspace, gait and actuator_designs outputs (not the BSB
    ones); results_page the comparisons, the BSB summary and study, the gait checks, the shaping tables."""
    stages = stages | ({"compare"} if stages & {MODEL, ACTUATOR, WORKSPACE, GAIT, DESIGNS} else set())
    page_inputs = {"compare", "bsb_summary", "bsb_convergence", "shaping_tables", GAIT, BALANCE}
    return stages | ({"results_page"} if stages & page_inputs else set())


@IN_PLACE
@pytest.mark.parametrize("path, edit, expected", [
    ("config/tables/mina_v2/lla_gear_ratio_data.csv", _bump_first_number("gear_ratio"), {ACTUATOR} | BSB),
    ("config/tables/mina_v2/table2_links.csv", _bump_first_number("human_mass_kg"), {MODEL, WORKSPACE, GAIT} | BSB),
    ("config/tables/mina_v2/table1_passive_torque.csv", _bump_first_number("B2_Nm"), {ACTUATOR} | BSB),
    ("config/tables/mina_v2/table3_joint_ranges.csv", _bump_first_number("robot_max_deg"),
     {MODEL, ACTUATOR, WORKSPACE, GAIT} | BSB),
    ("config/tables/mina_v2/gait_waypoints.csv", _bump_first_number("stance_knee_deg"), {GAIT} | SUMMARY),
    ("config/smoke.yaml", lambda t: t.replace("limit_samples: 11", "limit_samples: 12"), {ACTUATOR, BALANCE}),
    ("config/smoke.yaml", lambda t: t.replace("samples_per_second: 50", "samples_per_second: 60"), {GAIT} | SUMMARY),
    ("config/smoke.yaml", lambda t: t.replace("grid_spacing_m: 0.05", "grid_spacing_m: 0.04"),
     {WORKSPACE, GAIT} | BSB),
    ("config/smoke.yaml", lambda t: t.replace("check_points_per_interval: 20", "check_points_per_interval: 21"), BSB),
    ("config/smoke.yaml", lambda t: t.replace("- {horizon_s: 2.0, intervals: 6, points_per_interval: 6",
                                              "- {horizon_s: 2.0, intervals: 6, points_per_interval: 5"), CONVERGENCE),
    ("config/smoke.yaml", lambda t: t.replace("sweep_mesh: {horizon_s: 2.0, intervals: 6, points_per_interval: 6",
                                              "sweep_mesh: {horizon_s: 2.0, intervals: 6, points_per_interval: 5"), BSB),
    ("config/smoke.yaml", lambda t: t.replace("  refine:\n", "  refine:\n    max_wall_time_s: 100\n"), REFINED),
    ("workflow/exobalance/mina/actuator.py", lambda t: t + "\n# edited\n", {ACTUATOR} | BSB),
    ("workflow/exobalance/mina/chain.py", lambda t: t + "\n# edited\n", {MODEL, WORKSPACE, GAIT} | BSB),
    ("workflow/exobalance/mina/gait.py", lambda t: t + "\n# edited\n", {GAIT} | SUMMARY),
    ("workflow/exobalance/bsb/summary.py", lambda t: t + "\n# edited\n", SUMMARY),
    ("workflow/exobalance/core/compare.py", lambda t: t + "\n# edited\n", {"compare"} | SUMMARY),  # its table format
    ("workflow/exobalance/core/provenance.py", lambda t: t + "\n# edited\n",
     {MODEL, ACTUATOR, WORKSPACE, GAIT, DESIGNS} | BSB | SHAPING),
    ("config/tables/energy_shaping/table2_human_impedance.csv", _bump_first_number("stiffness_Nm_per_rad"), SHAPING),
    ("config/smoke.yaml", lambda t: t.replace("seed_steps: 2", "seed_steps: 3"), SHAPING),
    ("workflow/exobalance/shaping/tables.py", lambda t: t + "\n# edited\n", {"shaping_tables"}),
    ("config/tables/energy_shaping/table5_pe_shaping_model.csv", _bump_first_number("thigh_mass_kg"), {"pe_shaping"}),
    ("config/tables/energy_shaping/actuator_generations.csv", _bump_first_number("motor_peak_torque_Nm"), {DESIGNS}),
])
def test_an_edit_reruns_exactly_the_stages_that_depend_on_it(smoke_workdir, path, edit, expected):
    with EditedFile(smoke_workdir / path, text_edit(edit)):
        assert planned_jobs(smoke_workdir) == expected | {"all"} | compare_if_upstream(expected)


@IN_PLACE
def test_the_edits_undone_leave_nothing_to_rerun(smoke_workdir):
    """After the edits above, each undone (its bytes and modification time), the run is up to date."""
    assert planned_jobs(smoke_workdir) == set()


def config_file(tmp_path, text: str) -> Path:
    path = tmp_path / "override.yaml"
    path.write_text(text)
    return path


@IN_PLACE
def test_a_physics_config_value_reruns_only_its_stage(smoke_workdir, tmp_path):
    override = config_file(tmp_path, "physics:\n  gravity_mps2: 9.81\n")
    assert planned_jobs(smoke_workdir, configs=[override]) == {MODEL, WORKSPACE, GAIT, "compare", "results_page",
                                                           "all"} | BSB


def _bad_links(tmp_path: Path) -> str:
    """tables.links with a negative robot mass in row 4."""
    bad = tmp_path / "links.csv"
    text = (REPO / "config/tables/mina_v2/table2_links.csv").read_text()
    bad.write_text(text.replace("4,upper_body,0.001,2.953,11.2,57.177", "4,upper_body,0.001,-2.953,11.2,57.177"))
    return f"tables:\n  links: {bad}\n"


def _links_without_a_column(tmp_path: Path) -> str:
    """tables.joint_ranges without its robot_max_deg column."""
    bad = tmp_path / "joint_ranges.csv"
    lines = (REPO / "config/tables/mina_v2/table3_joint_ranges.csv").read_text().splitlines()
    header = next(k for k, line in enumerate(lines) if not line.startswith("#"))
    column = lines[header].split(",").index("robot_max_deg")
    bad.write_text("\n".join(line if line.startswith("#") else ",".join(c for k, c in enumerate(line.split(","))
                                                                          if k != column) for line in lines) + "\n")
    return f"tables:\n  joint_ranges: {bad}\n"


def _study_point(com_x_m: float, mode: str = "single") -> str:
    return f"bsb:\n  convergence:\n    points:\n    - {{mode: {mode}, com_x_m: {com_x_m}, direction: forward}}\n"


BAD_INPUTS = {  # case: (override text, or a function of tmp_path giving it; the message; the rule that stops, None: no job runs)
    "a misspelt key": ("bsb:\n  friction: 0.5\n", "Additional properties are not allowed ('friction' was unexpected)", None),
    "an out-of-range value": ("physics:\n  gravity_mps2: -1.0\n",
                              "-1.0 is less than or equal to the minimum of 0", None),
    "a wrong table value": (_bad_links, "links.csv: data row 4 (link=4): column 'robot_mass_kg' = '-2.953' must "
                                        "be a finite number >= 0", None),
    "a missing table column": (_links_without_a_column, "missing column", None),
    "a missing HSL library": ("bsb:\n  linear_solver: ma57\n  hsllib: /no/such/libhsl.so\n",
                              "config bsb.linear_solver / bsb.hsllib: linear solver ma57 needs the HSL library", None),
    "an empty row list": ("workspace:\n  bsb_rows_m: []\n", "[] should be non-empty", None),
    "a row off the grid": ("workspace:\n  bsb_rows_m: [1.01]\n", "config workspace.bsb_rows_m[0] = 1.01: a BSB row is "
                           "a grid row, a multiple of workspace.grid_spacing_m = 0.05 m (the nearest: 1)", None),
    "a reversed window": ("bsb:\n  x_window_m: [0.3, -0.3]\n",
                          "config bsb.x_window_m = [0.3, -0.3]: the window [min, max] needs min < max", None),
    "a study point off the grid": (_study_point(0.137), "config bsb.convergence.points[0].com_x_m = 0.137: a study "
                                   "point is a grid point of the first BSB row", None),
    "a study point's unknown mode": (_study_point(0.0, "triple"), "'triple' is not one of ['single', 'double']", None),
    "a row above every workspace": ("workspace:\n  bsb_rows_m: [2.5]\n", "config workspace.bsb_rows_m: no grid point "
                                    "of any contact mode on the row Y = 2.5 m", "workspace"),
    "a window without points": ("bsb:\n  x_window_m: [5.0, 6.0]\n",
                                "config bsb.x_window_m = [5, 6] holds no grid point of any contact mode", "bsb"),
    "a study point outside the window": (_study_point(0.25), "config bsb.convergence.points[0]: com_x_m = 0.25 is no "
                                         "single contact grid point of the first BSB row", "bsb_convergence_point"),
}


@IN_PLACE
@pytest.mark.parametrize("case", BAD_INPUTS)
def test_bad_input_stops_with_its_message_and_leaves_no_partial_output(smoke_workdir, tmp_path, case):
    """Each bad input stops the run with a message naming the key or file and the rule: before any
    job where the config alone decides it, else at the first stage that has the workspace grid
    (its log holds the message); either way every manifest's files are intact afterwards."""
    text, message, stage = BAD_INPUTS[case]
    override = config_file(tmp_path, text(tmp_path) if callable(text) else text)
    workdir = smoke_workdir if stage is None else _copy_of_run(smoke_workdir, tmp_path / "run")
    before = _files(workdir / "results")
    done = snakemake(workdir, configs=[override], check=False)
    said = done.stdout + done.stderr
    assert done.returncode != 0
    if stage is None:
        assert "localrule" not in said and not re.search(r"^rule \w+:", said, re.M)
        assert _files(workdir / "results") == before  # nothing written, nothing removed
    else:
        assert set(re.findall(r"^Error in rule (\w+):", said, re.M)) == {stage}
        said += "".join(log.read_text() for log in (workdir / "logs").glob(f"{stage}*.log"))
        assert "0 problem(s)" in snakemake(workdir, "verify").stderr
    assert message in said


def _files(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under `folder`: (size, modification time in ns) by path."""
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*") if p.is_file()}


def test_a_window_without_double_contact_points_runs_to_the_end_with_that_modes_tables_empty(smoke_run, tmp_path):
    """A BSB window beside the double contact workspace but inside the single contact one (as a
    study's high row): double contact's BSB tables are empty, its sweeps say so in their logs, every
    stage after them completes, and the run verifies."""
    workdir = _copy_of_run(smoke_run, tmp_path / "run")
    override = "bsb:\n  x_window_m: [0.1, 0.12]\n" + _study_point(0.1).removeprefix("bsb:\n")
    snakemake(workdir, configs=[config_file(tmp_path, override)])
    single, double = (pd.read_parquet(workdir / f"results/bsb/{mode}.parquet") for mode in ("single", "double"))
    assert len(double) == 0 and sorted(set(single["com_x_m"].round(9))) == [0.1]
    assert (single["status"] == "balanced").any()
    for direction in ("forward", "backward"):
        assert "holds no double contact grid point on the row Y = 1 m" in (
            workdir / f"logs/bsb_double_{direction}.log").read_text()
    assert "0 problem(s)" in snakemake(workdir, "verify").stderr


def _copy_of_run(workdir: Path, dest: Path) -> Path:
    """A copy of a finished run (results, logs, Snakemake's records), for a run that may change them."""
    shutil.copytree(workdir, dest, symlinks=True, ignore=shutil.ignore_patterns("lock"))
    return dest


@IN_PLACE
def test_a_missing_compiler_stops_before_any_job(smoke_workdir, tmp_path):
    env = {"CC": "no-such-cc", "EXOBALANCE_CACHE": str(tmp_path / "cache")}
    done = snakemake(smoke_workdir, "--forceall", check=False, env=env)
    message = done.stdout + done.stderr
    assert done.returncode != 0
    assert "before any job: the C compiler 'no-such-cc'" in message and "apt-get install gcc" in message
    assert "localrule" not in message and "rule model" not in message


@IN_PLACE
def test_measured_gait_feeds_the_same_stage(smoke_workdir, tmp_path):
    """gait.source: measured reads the example trajectories and writes the same tables."""
    override = config_file(tmp_path, "gait:\n  source: measured\n")
    assert planned_jobs(smoke_workdir, configs=[override]) == {GAIT, "compare", "results_page", "all"} | SUMMARY
    workdir = copy_repo(tmp_path / "repo")
    shutil.copytree(smoke_workdir / "results" / "workspace", workdir / "results" / "workspace")
    snakemake(workdir, "results/gait/checks.parquet", "--touch")  # the copied workspace counts as up to date
    snakemake(workdir, "results/gait/checks.parquet", "--force", configs=[override])
    com = pd.read_parquet(workdir / "results/gait/com_trajectory.parquet")
    generated = pd.read_parquet(smoke_workdir / "results/gait/com_trajectory.parquet")
    assert len(com) == 30 and set(com.phase) == {"transfer", "swing"}  # the 20 Hz example
    assert com.com_y_m.mean() == pytest.approx(generated.com_y_m.mean(), abs=0.005)
    meta = provenance.read_provenance(workdir / "results/gait/checks.parquet")
    assert meta["params"]["source"] == "measured"


def without_wall_times(table: pd.DataFrame) -> pd.DataFrame:
    """The table without its wall times: the only values that differ between two runs."""
    return table.drop(columns=[c for c in same_results.WALL_TIME_COLUMNS if c in table])


def test_a_killed_run_resumes_to_the_same_results(smoke_run, tmp_path):
    """Kill -9 a run of the BSB tables (and the stages they need) while the BSB jobs run; --unlock and
    --rerun-incomplete finish it with the uninterrupted run's results: the workspace stage
    byte-identical (same manifests), every BSB table equal but for its wall times; verify passes.
    The paper 002 stages are left out: they take most of the smoke run and no BSB job needs them."""
    workdir = copy_repo(tmp_path / "repo")
    targets = [f"results/bsb/MANIFEST.{name}.sha256" for name in ("single", "double", "convergence")]
    cmd = [SNAKEMAKE, "--cores", "2", *targets, "--configfile", "config/smoke.yaml"]  # --configfile takes a list
    run = subprocess.Popen(cmd, cwd=workdir, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)
    deadline, log = time.monotonic() + 600, workdir / "logs" / "bsb_single_forward.log"
    while run.poll() is None and not (log.exists() and " x=" in log.read_text()) and time.monotonic() < deadline:
        time.sleep(0.02)  # the first point solved: the job is mid-stage (the smoke job takes seconds)
    assert run.poll() is None, f"the run to be killed ended by itself (exit code {run.returncode})"
    os.killpg(run.pid, signal.SIGKILL)
    run.wait()
    assert not (workdir / "results" / "bsb" / "MANIFEST.single_forward.sha256").exists()  # killed mid-stage
    snakemake(workdir, "--unlock")  # a kill -9 leaves Snakemake's lock behind
    snakemake(workdir, "--rerun-incomplete", *targets)
    upstream = sorted(p.relative_to(workdir) for p in (workdir / "results").glob("*/MANIFEST*.sha256")
                      if p.parent.name != "bsb")
    assert {p.parts[1] for p in upstream} == {"workspace"}
    for manifest in upstream:
        assert (workdir / manifest).read_text() == (smoke_run / manifest).read_text(), manifest
    for out in [out for stage in ("bsb", "bsb_refine_points", "bsb_refine", "bsb_table", "bsb_convergence_point",
                                  "bsb_convergence")
                for out in STAGE_OUTPUTS[stage]]:
        expected, resumed = (without_wall_times(pd.read_parquet(root / out)) for root in (smoke_run, workdir))
        pd.testing.assert_frame_equal(resumed, expected)
    assert "0 problem(s)" in snakemake(workdir, "verify").stderr


def test_measured_gear_ratio_data_changes_downstream_results(tmp_path):
    """A user's own gear ratio CSV (here: a synthetic flatter curve) replaces the shipped table."""
    workdir = copy_repo(tmp_path / "repo")
    measured = workdir / "config/tables/mina_v2/my_measured_gear_ratio.csv"
    measured.write_text("output_angle_rad,gear_ratio\n" + "".join(
        f"{a:.3f},{45 + 2 * a + 0.5 * a * a:.4f}\n" for a in [-2.3 + 0.1 * k for k in range(24)]))
    override = config_file(tmp_path, f"tables:\n  gear_ratio_data: {measured}\n")
    snakemake(workdir, "results/actuator/gear_ratio_fit.parquet", configs=[override])
    fit = pd.read_parquet(workdir / "results/actuator/gear_ratio_fit.parquet").iloc[0]
    assert [fit.c0, fit.c1, fit.c2, fit.c3] == pytest.approx([45, 2, 0.5, 0], abs=1e-3)
    limits = pd.read_parquet(workdir / "results/actuator/joint_limits.parquet")
    knee = limits[(limits.dh_joint == 3) & (limits.theta_rad == 0)].iloc[0]
    assert knee.gear_ratio == pytest.approx(45.0, abs=1e-3)  # theta_3 = 0 is theta_A = 0
    assert str(measured) in provenance.read_provenance(workdir / "results/actuator/gear_ratio_fit.parquet")["inputs"]


def test_the_bench_runs_the_pipelines_own_bsb_stages_on_a_reduced_grid(smoke_run, tmp_path):
    """make bench's method run: the pipeline's BSB stages by Snakemake in a folder of their own, on
    every third grid point (bsb.grid_stride 3: one point per row here), from a copy of the smoke
    run's workspace stage (not run again); its rows are those stages' refined tables."""
    from snakemake.utils import update_config

    from exobalance.bsb import bench
    config = yaml.safe_load((smoke_run / "config/config.yaml").read_text())
    update_config(config, SMOKE)
    full = tmp_path / "smoke_full.yaml"
    full.write_text(yaml.safe_dump(config))
    result = bench.method_run(full, 3, smoke_run, tmp_path / "bench", 2)
    rows, run = result["rows"], tmp_path / "bench" / "method_run"
    assert result["wall_s"] > 0 and result["cpu_s"] > 0 and len(rows) == 4 and set(rows["com_x_m"].round(9)) == {-0.05}
    assert set(rows["status"]) <= {"balanced", "no_balanced_state", "solver_failure"}
    assert (rows.loc[rows["status"] == "balanced", "max_violation"] <= 1.0).all()
    for mode in ("single", "double"):
        assert provenance.read_provenance(run / f"results/bsb/{mode}.parquet")["stage"] == "bsb_table"
        assert (run / f"results/workspace/{mode}_grid.parquet").read_bytes() == \
            (smoke_run / f"results/workspace/{mode}_grid.parquet").read_bytes()
    assert not (run / "logs" / "workspace_single.log").exists()  # the copied workspace was not run again


def test_a_stopped_job_leaves_none_of_its_worker_processes(tmp_path):
    """Interrupting a run during shaping_gaits as an operator or a scheduler does (SIGINT to
    Snakemake, SIGTERM to the running job) ends the job's worker pool too: no process of the job
    is left running."""
    import psutil
    workdir = copy_repo(tmp_path / "repo")
    run = subprocess.Popen([SNAKEMAKE, "--cores", "2", "results/shaping/gaits.parquet", "--configfile",
                            "config/smoke.yaml"], cwd=workdir, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)
    try:
        job, workers = None, []
        deadline = time.time() + 300
        while time.time() < deadline and len(workers) < 2:
            time.sleep(0.5)
            for process in psutil.Process(run.pid).children(recursive=True):
                try:
                    if "shaping_gaits" in " ".join(process.cmdline()) and "shaping_gaits" not in " ".join(
                            process.parent().cmdline()):
                        job, workers = process, process.children()
                except psutil.NoSuchProcess:
                    continue
        assert job is not None and len(workers) >= 2, "the job's worker pool did not start"
        run.send_signal(signal.SIGINT)
        job.terminate()
        gone, alive = psutil.wait_procs([job, *workers], timeout=30)
        assert not alive, [p.pid for p in alive]
        run.wait(timeout=60)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGKILL)
            run.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A one-node SLURM cluster on localhost (tests/slurm_cluster.py), stopped by its pids at the end."""
    import slurm_cluster
    reason = slurm_cluster.unavailable()
    if reason:
        pytest.skip(reason)
    running = slurm_cluster.Cluster(tmp_path_factory.mktemp("slurm"))
    running.start()
    yield running
    running.stop()
    assert all(process.poll() is not None for process in running.processes.values())


def slurm_command(*args) -> list[str]:
    """snakemake through the SLURM executor with the project's profile on the smoke config (job
    states from squeue: the test cluster has no accounting database)."""
    return [SNAKEMAKE, *args, "--profile", "profiles/slurm", "--slurm-status-command", "squeue",
            "--seconds-between-status-checks", "2", "--slurm-init-seconds-before-status-checks", "1",
            "--configfile", "config/smoke.yaml"]


def slurm_snakemake(cluster, workdir: Path, *args, timeout: float = 1800) -> subprocess.CompletedProcess:
    return subprocess.run(slurm_command(*args), cwd=workdir, capture_output=True, text=True, timeout=timeout,
                          env=cluster.env)


# the stages whose outputs the cluster test removes from its copy of the smoke run: these and the
# stages after them run on the cluster
SLURM_STAGES = ("shaping_gaits", "bsb_convergence_point", "bsb_convergence")


def test_the_workflow_runs_on_a_slurm_cluster_with_the_local_results(cluster, smoke_run, tmp_path):
    """snakemake --profile profiles/slurm on a real (one-node) cluster, on a copy of the smoke run
    without the outputs of SLURM_STAGES: a job cancelled with scancel while it runs (shaping_gaits,
    tens of seconds) is reported as failed and the other jobs go on (the profile's keep-going: the
    convergence study completes); the rerun completes with nothing lost: every job is a SLURM job
    (its job id in its log), the stages after the removed ones ran too, the results equal the local
    smoke run's (every table but its wall times, every figure byte for byte), verify passes."""
    workdir = _copy_of_run(smoke_run, tmp_path / "run")
    for stage in SLURM_STAGES:
        for out in STAGE_OUTPUTS[stage]:
            (workdir / out).unlink()
    run = subprocess.Popen(slurm_command("--retries", "0"), cwd=workdir, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, env=cluster.env, start_new_session=True)
    try:
        deadline, cancelled = time.time() + 900, None
        while time.time() < deadline and cancelled is None and run.poll() is None:
            time.sleep(1)
            running = [job for job, comment, state in cluster.jobs()
                       if state == "RUNNING" and comment.startswith("rule_shaping_gaits")]
            if running:
                cancelled = running[0]
                subprocess.run(["scancel", cancelled], check=True, env=cluster.env)
        assert cancelled is not None, "shaping_gaits did not start"
        output, _ = run.communicate(timeout=1200)
    finally:
        if run.poll() is None:
            os.killpg(run.pid, signal.SIGINT)
            run.wait(timeout=60)
    assert run.returncode != 0 and "Error in rule shaping_gaits" in output, output[-3000:]
    assert (workdir / STAGE_OUTPUTS["bsb_convergence"][0]).is_file()  # a job that does not need it went on
    again = slurm_snakemake(cluster, workdir)
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    logs = workdir / ".snakemake" / "slurm_logs"
    ran = {p.name.removeprefix("rule_") for p in logs.iterdir()}
    assert {*SLURM_STAGES, "shaping_tables", "pe_shaping", "results_page"} <= ran, ran
    for rule in ran:
        job_logs = list((logs / f"rule_{rule}").rglob("*.log"))
        assert job_logs and all(re.fullmatch(r"\d+", p.stem) for p in job_logs), rule  # named by SLURM job id
    assert "0 problem(s)" in snakemake(workdir, "verify").stderr
    differences, _ = same_results.compare(smoke_run / "results", workdir / "results")
    assert differences == []


# the studies on the smoke config, on one point of the single contact row (the smoke variant of each):
# X = -0.05 m, whose forward sweep solution passes the check alone (at X = 0 it needs a neighbour)
STUDY_SMOKE = """bsb:
  x_window_m: [-0.06, -0.04]
  refine: {parts: 1}
studies:
  friction: {modes: [single]}
  actuators: {modes: [single]}
  heights: {modes: [single], rows_m: [0.95, 1.0]}
"""
STUDIES = ("friction", "actuators", "heights")


@pytest.fixture(scope="module")
def study_run(smoke_run, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    workdir = copy_repo(tmp / "repo")
    for stage in ("workspace", "gait"):
        shutil.copytree(smoke_run / "results" / stage, workdir / "results" / stage)
    snakemake(workdir, "results/workspace/MANIFEST.single.sha256", "results/gait/MANIFEST.sha256", "--touch")
    configs = [*(f"config/studies/{s}.yaml" for s in STUDIES), config_file(tmp, STUDY_SMOKE)]
    snakemake(workdir, *(f"results/studies/{s}/MANIFEST.study.sha256" for s in STUDIES), configs=configs)
    return workdir


def _study_table(workdir, study, name):
    return pd.read_parquet(workdir / f"results/studies/{study}/{name}.parquet")


@STUDY
def test_a_study_solves_its_new_variants_and_reads_the_paper_runs_results(study_run):
    assert sorted(p.name for p in (study_run / "results/studies/friction").iterdir() if p.is_dir()) == ["mu_0.5", "mu_1.2"]
    assert sorted(p.name for p in (study_run / "results/studies/actuators").iterdir() if p.is_dir()) == [
        "generation_one", "lla_twice_stall", "no_limits"]
    paper = pd.read_parquet(study_run / "results/bsb/single.parquet")
    for study, variant in (("friction", "mu_0.8"), ("actuators", "lla")):
        env = _study_table(study_run, study, "envelopes")
        rows = env[env["variant"] == variant].merge(paper, on=["direction", "com_x_m", "com_y_m"], suffixes=("", "_paper"))
        assert len(rows) == len(paper) == 2  # one point, both directions
        assert (rows["status"] == rows["status_paper"]).all()
        np.testing.assert_array_equal(rows["v_extreme_mps"], rows["v_extreme_mps_paper"])
        assert (study_run / f"results/studies/{study}/bsb.png").stat().st_size > 0
    meta = provenance.read_provenance(study_run / "results/studies/friction/mu_1.2/bsb/single_forward_refined.parquet")
    assert meta["params"]["setup"]["bsb"]["friction_coefficient"] == 1.2
    meta = provenance.read_provenance(study_run / "results/studies/actuators/no_limits/bsb/single_backward.parquet")
    assert meta["params"]["setup"]["bsb"]["actuator"]["model"] == "none"


@STUDY
def test_a_looser_variant_is_nowhere_below_its_tighter_one(study_run):
    """Twice the stall torque and no actuator limits start from (and keep) the tighter variant's
    certified optima, so their boundaries are nowhere below it; likewise friction 1.2 over 0.8."""
    for study, pairs in (("friction", [("mu_1.2", "mu_0.8")]),
                         ("actuators", [("lla_twice_stall", "lla"), ("no_limits", "lla_twice_stall")])):
        assert _study_table(study_run, study, "nesting").empty
        assert "holds at every point" in (study_run / f"results/studies/{study}/summary.md").read_text()
        env = _study_table(study_run, study, "envelopes").set_index(["variant", "direction"])
        for looser, tighter in pairs:
            tight = env.loc[tighter]
            balanced = tight.index[tight["status"] == "balanced"]
            assert len(balanced) > 0  # the comparison is not empty
            d = np.where(balanced == "forward", 1.0, -1.0)
            # a kept tighter optimum's v is its objective evaluated again: equal up to rounding
            assert np.all(d * env.loc[looser].loc[balanced, "v_extreme_mps"]
                          >= d * tight.loc[balanced, "v_extreme_mps"] - 1e-9)


@IN_PLACE
@pytest.mark.parametrize("study_text, message", [
    ("studies:\n  friction:\n    variants:\n      mu_1.2: {tighter: mu_9}\n",
     "studies.friction.variants.mu_1.2.tighter: 'mu_9' is not another variant of the study"),
    ("studies:\n  friction:\n    variants:\n      mu_0.5:\n        config: {bsb: {friction_coefficient: -0.5}}\n",
     "studies.friction.variants.mu_0.5.config: Error validating config file.\n"
     "ValidationError: -0.5 is less than or equal to the minimum of 0"),
    ("studies:\n  friction:\n    variants:\n      mu_0.8: {tighter: mu_0.5}\n",
     "studies.friction.variants.mu_0.8.tighter: this variant is the paper run"),
    ("studies:\n  friction:\n    variants:\n      mu_0.5:\n        config: {bsb: {actuator: {model: fixed_ratio, generation: 2}}}\n",
     "studies.friction.variants.mu_0.5.config: es_actuator_generations: generation 2 (powered knee exoskeleton) "
     "gives no motor_peak_torque_Nm"),
])
def test_a_bad_study_stops_before_any_job(smoke_workdir, tmp_path, study_text, message):
    override = config_file(tmp_path, study_text)
    done = snakemake(smoke_workdir, "--dry-run", "results/studies/friction/MANIFEST.study.sha256",
                     configs=["config/studies/friction.yaml", override], check=False)
    assert done.returncode != 0
    assert message in done.stdout + done.stderr
    assert "localrule" not in done.stdout + done.stderr


@IN_PLACE
def test_an_actuator_model_without_its_table_values_stops_before_any_job(smoke_workdir, tmp_path):
    override = config_file(tmp_path, "bsb:\n  actuator: {model: fixed_ratio, generation: 0}\n")
    done = snakemake(smoke_workdir, "--dry-run", configs=[override], check=False)
    assert done.returncode != 0
    assert ("config bsb.actuator: es_actuator_generations: generation 0 (powered ankle exoskeleton) gives no "
            "peak_torque_limit_Nm, peak_output_speed_rpm") in done.stdout + done.stderr


@STUDY
def test_the_height_study_solves_its_rows_and_tests_the_gait_at_its_own_height(study_run):
    env = _study_table(study_run, "heights", "envelopes")
    assert sorted(set(env["com_y_m"])) == [0.95, 1.0] and set(env["variant"]) == {"rows"}
    assert (study_run / "results/studies/heights/rows/bsb/single.parquet").is_file()  # not the paper run's
    gait = _study_table(study_run, "heights", "gait_inside")
    swing, stand_in = (gait[(gait["phase"] == "swing") & (gait["against"] == against)].iloc[0]
                       for against in ("own height", "Y = 1.00 m"))
    assert set(gait["phase"]) == {"swing"} and swing["rows"] == 2  # single contact only: the swing phase
    assert stand_in["rows"] == 1 and stand_in["tested_fraction"] == 1.0  # the paper's row alone, for comparison
    com = pd.read_parquet(study_run / "results/gait/com_trajectory.parquet")
    heights = com.loc[com["phase"] == "swing", "com_y_m"]
    assert swing["tested_fraction"] == pytest.approx(heights.between(0.95, 1.0).mean())
    assert 0.0 <= swing["inside_fraction"] <= swing["tested_fraction"]
