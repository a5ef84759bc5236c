"""A controller node's ROS parameter file carries the node's own parameters beside the controller's:
:meth:`ControllerConfig.from_yaml` takes the controller's, checked against the schema, and leaves the node's
alone."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from empact_control.config import ControllerConfig
from empact_control.errors import ConfigError


def test_the_nodes_own_parameters_are_skipped(tmp_path: Path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"ratio_controller": {"ros__parameters": {
        "k1_gain": 0.25, "config": "rig-p2", "use_sim_time": False, "input_policy": "stop", "stale_after_s": 0.5,
        "diagnostics.execution_time.warn_us": 400.0,  # flat, as `ros2 param dump` writes dotted names ...
        "diagnostics": {"execution_time": {"error_us": 900.0}},  # ... or nested, as people write them
    }}}))
    assert ControllerConfig.from_yaml(path).k1_gain == 0.25


def test_a_controller_key_that_is_unknown_still_fails(tmp_path: Path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"ratio_controller": {"ros__parameters": {"k1_gian": 0.25}}}))
    with pytest.raises(ConfigError, match="k1_gian"):
        ControllerConfig.from_yaml(path)


def test_a_bad_value_in_the_file_is_the_schemas_one_line_naming_the_key(tmp_path: Path) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump({"slip_controller": {"ros__parameters": {"carry_factor": -1, "k3_gain": 250}}}))
    with pytest.raises(ConfigError) as err:
        ControllerConfig.from_yaml(path)
    assert str(err.value) == "controller parameter carry_factor = -1.0: must be >= 0 (0 = no floor)"
