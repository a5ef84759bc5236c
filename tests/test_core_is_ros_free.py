"""The ROS-free cores, and the workspace outside its ROS layer, import no ROS module (STYLE §1): checked in a clean
interpreter."""

from __future__ import annotations

import json
import pkgutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE_PACKAGES = {
    "empact_msgs_py": ROOT / "src/empact_msgs_py/empact_msgs_py",
    "empact_plant": ROOT / "src/empact_plant/empact_plant",
    "empact_control": ROOT / "src/empact_control/empact_control",
    "empact_strategy": ROOT / "src/empact_strategy/empact_strategy",
}
# Modules that are the thin ROS layer by design.
ROS_LAYER = ("nodes", "ros", "cli", "testing", "executor")
# The workspace's ROS modules: its nodes, the graph and the replay over DDS, and the pytest plugin that starts
# graphs. Everything else of empact_ws (scenarios, the batch runner, the analysis, the results, the ``empact``
# command's modules) runs without ROS.
WS_PACKAGE = ROOT / "empact_ws/empact_ws"
WS_ROS_LAYER = ("empact_ws.nodes", "empact_ws.run.graph", "empact_ws.run.replay", "empact_ws.testing")
ROS_MODULES = ("rclpy", "sensor_msgs", "std_msgs", "diagnostic_msgs", "builtin_interfaces", "rosidl_parser")


def core_modules() -> list[str]:
    found = []
    for package, path in CORE_PACKAGES.items():
        found.append(package)
        for info in pkgutil.walk_packages([str(path)], prefix=package + "."):
            parts = info.name.split(".")
            if any(p in ROS_LAYER for p in parts[1:]):
                continue
            found.append(info.name)
    found.append("empact_ws")
    for info in pkgutil.walk_packages([str(WS_PACKAGE)], prefix="empact_ws."):
        if info.name.endswith(".__main__"):
            continue  # ``python -m empact_ws.cli``: importing it runs the command
        if not any(info.name == m or info.name.startswith(m + ".") for m in WS_ROS_LAYER):
            found.append(info.name)
    return found


def test_core_modules_import_no_ros() -> None:
    modules = core_modules()
    assert "empact_plant.geometry" in modules
    assert {"empact_ws.scenario", "empact_ws.run.batch", "empact_ws.results.reproduce", "empact_ws.cli.run"} <= set(
        modules)
    code = (
        "import importlib, json, sys\n"
        f"mods = {modules!r}\n"
        "for m in mods: importlib.import_module(m)\n"
        f"print(json.dumps(sorted(k for k in sys.modules if k.split('.')[0] in {ROS_MODULES!r})))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == [], f"ROS imported by the cores ({len(modules)} modules checked)"
