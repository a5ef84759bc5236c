"""Input files that are not UTF-8 YAML text: one line naming the file, exit code 2, on every command that reads one."""

from __future__ import annotations

from pathlib import Path

import pytest

from empact_ws.testing import cli_fails

BINARY = b"\xff\xfe\x00binary\x80\x81 not: [text"
"""Bytes that no UTF-8 decoder accepts (as a Latin-1 or UTF-16 file, or a file copied by mistake, has)."""


@pytest.fixture
def binary_file(tmp_path: Path) -> Path:
    path = tmp_path / "params.yaml"
    path.write_bytes(BINARY)
    return path


def test_a_binary_parameter_set_is_one_line(binary_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cli_fails(["plant", "modes", "--config", str(binary_file)], capsys, str(binary_file), "UTF-8")


def test_a_binary_controller_model_is_one_line(binary_file: Path, tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    controller = tmp_path / "controller.yaml"
    controller.write_text(f"k1_model: {binary_file}\n")
    cli_fails(["control", "loops", "--controller", str(controller)], capsys, "k1_model", str(binary_file))


def test_a_binary_controller_file_is_one_line(binary_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cli_fails(["control", "loops", "--controller", str(binary_file)], capsys, str(binary_file))


def test_a_binary_scenario_is_one_line(binary_file: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cli_fails(["batch", str(binary_file)], capsys, str(binary_file))


@pytest.mark.parametrize("module", ["empact_plant.nodes.plant_node", "empact_ws.nodes.recorder_node",
                                    "empact_control.nodes.slip_controller"])
@pytest.mark.parametrize("text", ["this is not a parameter file\n", "- a\n- list\n", "plant: 3\n"])
def test_a_params_file_that_is_no_parameter_file_stops_the_node_with_one_line(module: str, text: str, tmp_path: Path,
                                                                            ros_domain: int) -> None:
    """rcl skips such a file silently: the node would run without the parameters it was given."""
    import os
    import subprocess
    import sys

    path = tmp_path / "params.yaml"
    path.write_text(text)
    proc = subprocess.run([sys.executable, "-m", module, "--ros-args", "--params-file", str(path)],
                          env={**os.environ, "ROS_DOMAIN_ID": str(ros_domain)}, capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"--params-file {path}: not a ROS parameter file" in lines[0]
