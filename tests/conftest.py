"""Shared test configuration: the isolated-domain ROS fixtures of :mod:`empact_ws.testing`."""

pytest_plugins = ("empact_ws.testing",)
