"""The config schema: every key described with unit and default; the configs validate; bad values fail."""
import copy

import pytest
import yaml
from snakemake.utils import validate

from conftest import CONFIG, REPO

SCHEMA = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())


def _properties(schema, prefix=""):
    for key, sub in schema.get("properties", {}).items():
        yield f"{prefix}{key}", sub
        yield from _properties(sub, f"{prefix}{key}.")


def test_every_key_has_description_unit_and_default():
    keys = list(_properties(SCHEMA))
    assert len(keys) > 20
    for key, sub in keys:
        for field in ("description", "unit", "default"):
            assert field in sub, f"schema key {key} has no {field}"


def test_schema_defaults_are_the_paper_config():
    """The paper config spells out every default, so reading config.yaml tells the whole run."""
    for key, sub in _properties(SCHEMA):
        if sub.get("type") == "object":
            continue
        value = CONFIG
        for part in key.split("."):
            value = value[part]
        assert value == sub["default"], key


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
