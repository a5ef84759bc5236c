"""The identification core is ROS-free: importing every ident module does not import rclpy."""

from __future__ import annotations

import subprocess
import sys

MODULES = [
    "empact_control.ident",
    "empact_control.ident.pretreat",
    "empact_control.ident.realization",
    "empact_control.ident.example",
    "empact_control.ident.closedloop",
    "empact_control.ident.interaction",
    "empact_control.ident.design",
    "empact_control.ident.rig",
    "empact_control.ident.cli",
]


def test_ident_modules_do_not_import_ros() -> None:
    code = (
        "import sys, importlib\n"
        f"for m in {MODULES!r}: importlib.import_module(m)\n"
        "bad = [m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.') or m.endswith('_msgs')]\n"
        "print(bad); sys.exit(1 if bad else 0)\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert res.returncode == 0, res.stdout + res.stderr
