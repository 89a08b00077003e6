"""The config schema: every key described with unit and default; the configs validate; bad values fail."""
import copy

import pytest
import yaml
from conftest import CONFIG, REPO
from snakemake.utils import validate

SCHEMA = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())


def _properties(schema, prefix="", parent_default=None):
    """(dotted key, schema, default) of every key; a key without a default of its own takes its
    object's (a mesh's four keys are all required, its default is the object's)."""
    for key, sub in schema.get("properties", {}).items():
        default = sub.get("default", (parent_default or {}).get(key))
        yield f"{prefix}{key}", sub, default
        yield from _properties(sub, f"{prefix}{key}.", default if isinstance(default, dict) else None)


def test_every_key_has_description_unit_and_default():
    keys = list(_properties(SCHEMA))
    assert len(keys) > 20
    for key, sub, default in keys:
        for field in ("description", "unit"):
            assert field in sub, f"schema key {key} has no {field}"
        assert default is not None, f"schema key {key} has no default"


def test_schema_defaults_are_the_paper_config():
    """The paper config spells out every default, so reading config.yaml tells the whole run."""
    for key, sub, default in _properties(SCHEMA):
        if sub.get("type") == "object":
            continue
        value = CONFIG
        for part in key.split("."):
            value = value[part]
        assert value == default, key


def test_shipped_configs_validate():
    validate(copy.deepcopy(CONFIG), str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
    smoke = yaml.safe_load((REPO / "config" / "smoke.yaml").read_text())
    validate(smoke, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
    assert smoke["tables"]["links"] == CONFIG["tables"]["links"]  # defaults filled in


@pytest.mark.parametrize("section, key, value", [
    ("physics", "gravity_mps2", -9.81),
    ("physics", "gravity_mps2", "9.81"),
    ("actuator", "gear_ratio_degree", 0),
    ("actuator", "figure_angles_rad", []),
    ("model", "fixed_joint_1_deg", 400),
])
def test_bad_values_are_rejected(section, key, value):
    config = copy.deepcopy(CONFIG)
    config[section][key] = value
    with pytest.raises(Exception) as err:
        validate(config, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))
    assert key in str(err.value)


def test_unknown_key_is_rejected():
    config = copy.deepcopy(CONFIG)
    config["physics"]["gravity"] = 9.81
    with pytest.raises(Exception, match="gravity"):
        validate(config, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))


def test_a_moved_mesh_key_names_its_new_place(tmp_path):
    """An earlier config's flat sweep mesh keys (bsb.intervals ...) stop the run with the new key's name."""
    import subprocess
    import sys
    from pathlib import Path
    old = tmp_path / "old.yaml"
    old.write_text("bsb:\n  intervals: 20\n")
    snakemake = str(Path(sys.executable).parent / "snakemake")
    done = subprocess.run([snakemake, "-n", "--cores", "1", "--configfile", str(old)], cwd=REPO,
                          capture_output=True, text=True)
    assert done.returncode != 0
    assert "config key bsb.intervals was moved" in done.stderr + done.stdout
    assert "set bsb.sweep_mesh.intervals" in done.stderr + done.stdout


def test_an_hsl_solver_without_its_library_stops_the_run_naming_the_key(tmp_path):
    import subprocess
    import sys
    from pathlib import Path
    config = tmp_path / "hsl.yaml"
    config.write_text(f"bsb:\n  linear_solver: ma57\n  hsllib: {tmp_path / 'missing' / 'libhsl.so'}\n")
    snakemake = str(Path(sys.executable).parent / "snakemake")
    done = subprocess.run([snakemake, "-n", "--cores", "1", "--configfile", str(config)], cwd=REPO,
                          capture_output=True, text=True)
    assert done.returncode != 0
    assert "bsb.hsllib" in done.stderr + done.stdout and "is not a file" in done.stderr + done.stdout


def test_config_readme_is_the_schema():
    """config/README.md is generated from the schema; regenerate it after editing the schema."""
    from exobalance.core import config_docs
    assert (REPO / "config" / "README.md").read_text() == config_docs.markdown(SCHEMA), (
        "config/README.md is out of date: python -m exobalance.core.config_docs > config/README.md")


def test_the_ci_workflow_is_a_valid_github_actions_workflow():
    """.github/workflows/ci.yml against the GitHub Actions workflow schema (check-jsonschema's
    vendored copy), and it runs the README's test command."""
    import subprocess
    import sys
    from pathlib import Path
    workflow = REPO / ".github" / "workflows" / "ci.yml"
    checker = str(Path(sys.executable).parent / "check-jsonschema")
    done = subprocess.run([checker, "--builtin-schema", "vendor.github-workflows", str(workflow)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    steps = yaml.safe_load(workflow.read_text())["jobs"]["test"]["steps"]
    assert any("make test" in step.get("run", "") for step in steps)
    assert any(step.get("with", {}).get("python-version") == "3.11" for step in steps)


def _config_with(**changes) -> dict:
    """The paper config with (section, key) = value changes, e.g. bsb__x_window_m=[1, 0]."""
    config = copy.deepcopy(CONFIG)
    for name, value in changes.items():
        section, key = name.split("__")
        config[section][key] = value
    return config


def test_the_paper_and_smoke_configs_keep_the_rules_the_schema_cannot_state():
    from exobalance.core import config_checks
    smoke = yaml.safe_load((REPO / "config" / "smoke.yaml").read_text())
    config_checks.check(CONFIG)
    config_checks.check({**CONFIG, **{k: {**CONFIG[k], **v} for k, v in smoke.items() if k in ("workspace", "bsb")}})


@pytest.mark.parametrize("changes, message", [
    ({"bsb__x_window_m": [0.3, -0.3]}, r"bsb.x_window_m = \[0.3, -0.3\]: the window \[min, max\] needs min < max"),
    ({"bsb__x_window_m": [0.1, 0.1]}, r"needs min < max"),
    ({"workspace__bsb_rows_m": [1.0, 1.01]}, r"workspace.bsb_rows_m\[1\] = 1.01: a BSB row is a grid row, a multiple "
                                              r"of workspace.grid_spacing_m = 0.02 m \(the nearest: 1\)"),
    ({"workspace__grid_spacing_m": 0.03}, r"bsb.convergence.points\[0\].com_x_m = 0.14: a study point is a grid point"),
])
def test_a_config_breaking_a_rule_is_refused_naming_the_key_value_and_rule(changes, message):
    from exobalance.core import config_checks
    config = _config_with(**changes)
    if "workspace__grid_spacing_m" in changes:
        config["workspace"]["bsb_rows_m"] = [0.99]  # on the new spacing: the study points are checked next
    with pytest.raises(config_checks.ConfigError, match=message):
        config_checks.check(config)


def test_an_empty_row_list_is_refused_by_the_schema():
    config = _config_with(workspace__bsb_rows_m=[])
    with pytest.raises(Exception, match=r"\[\] should be non-empty"):
        validate(config, str(REPO / "workflow" / "schemas" / "config.schema.yaml"))


def test_a_studys_row_off_the_grid_is_refused():
    from exobalance.core import config_checks
    config = copy.deepcopy(CONFIG)
    config["bsb"]["rows_m"] = [0.95, 0.97]
    with pytest.raises(config_checks.ConfigError, match=r"bsb.rows_m\[0\] \(the study's rows_m\) = 0.95: a BSB row "
                                                        r"is a grid row"):
        config_checks.check(config)
