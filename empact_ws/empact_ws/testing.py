"""Test harness for in-process ROS tests: an isolated DDS domain, a fresh context, an executor.

Use it from any pytest suite with ``pytest_plugins = ("empact_ws.testing",)`` in a ``conftest.py``.

Isolation: every test *process* (a pytest run, or each pytest-xdist worker) takes a ROS domain id of its
own by holding an exclusive ``flock`` on ``<tmp>/empact-ros-domains/<id>.lock`` for its lifetime, so two
runs started at the same time on one machine never share a domain, and discovery is limited to this
host (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), so they never reach another machine either. The
domain is exported as ``ROS_DOMAIN_ID`` and ``EMPACT_TEST_DOMAIN`` for subprocesses a test starts.

Fixtures:

* ``ros_domain`` — the process's domain id (session scope).
* ``ros_context`` — a fresh ``rclpy.Context`` initialised on that domain, shut down after the test.
* ``ros_executor`` — a ``SingleThreadedExecutor`` on that context; nodes added to it are destroyed and
  the executor shut down after the test.

Helper: :func:`spin_until` spins an executor until a condition holds, or fails with a message that says
what was awaited and what was seen.
"""

from __future__ import annotations

import fcntl
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from empact_ws import cli

__all__ = [
    "DOMAIN_RANGE",
    "DomainLease",
    "cli_fails",
    "lease_domain",
    "ros_context",
    "ros_domain",
    "ros_executor",
    "spin_until",
]

DOMAIN_RANGE = range(1, 102)
"""Domain ids handed out (Fast DDS supports 0–232 on Linux; 0 is left to interactive use)."""

_LOCK_DIR = Path(tempfile.gettempdir()) / "empact-ros-domains"


class DomainLease:
    """An exclusively held ROS domain id; released when :meth:`release` is called or the process ends."""

    def __init__(self, domain_id: int, handle: IO[str]) -> None:
        self.domain_id = domain_id
        self._handle: IO[str] | None = handle

    def release(self) -> None:
        """Give the domain back."""
        if self._handle is not None:
            fcntl.flock(self._handle, fcntl.LOCK_UN)
            self._handle.close()
            self._handle = None


def lease_domain(start: int | None = None) -> DomainLease:
    """Take the first free domain id, scanning from a PID-derived start so parallel runs spread out."""
    _LOCK_DIR.mkdir(parents=True, exist_ok=True)
    ids = list(DOMAIN_RANGE)
    first = (os.getpid() if start is None else start) % len(ids)
    for i in range(len(ids)):
        domain_id = ids[(first + i) % len(ids)]
        handle = (_LOCK_DIR / f"{domain_id}.lock").open("w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.close()
            continue
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        return DomainLease(domain_id, handle)
    raise RuntimeError(f"no free ROS domain id in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1}: "
                       f"every lock in {_LOCK_DIR} is held")


# Discovery stays on this host; must be set before the first rclpy.init of the process.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)

_LEASE: DomainLease | None = None


def _process_lease() -> DomainLease:
    global _LEASE  # noqa: PLW0603 - one lease per process, held until it exits
    if _LEASE is None:
        _LEASE = lease_domain()
        os.environ["ROS_DOMAIN_ID"] = str(_LEASE.domain_id)
        os.environ["EMPACT_TEST_DOMAIN"] = str(_LEASE.domain_id)
    return _LEASE


@pytest.fixture(scope="session")
def ros_domain() -> int:
    """This test process's own ROS domain id."""
    return _process_lease().domain_id


@pytest.fixture
def ros_context(ros_domain: int) -> Iterator[Any]:
    """A fresh rclpy context on the process's domain."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@pytest.fixture
def ros_executor(ros_context: Any) -> Iterator[Any]:
    """A single-threaded executor on ``ros_context``; its nodes are destroyed afterwards."""
    executor = SingleThreadedExecutor(context=ros_context)
    try:
        yield executor
    finally:
        for node in list(executor.get_nodes()):
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)


def spin_until(
    executor: Any,
    condition: Callable[[], bool],
    *,
    timeout_s: float,
    what: str,
    seen: Callable[[], object] | None = None,
    step_s: float = 0.01,
) -> None:
    """Spin ``executor`` until ``condition()`` is true; after ``timeout_s`` of wall time fail the test.

    The failure message says ``what`` was awaited and, if ``seen`` is given, what was seen instead.
    """
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            detail = f"; seen: {seen()!r}" if seen is not None else ""
            pytest.fail(f"timed out after {timeout_s:.1f} s waiting for {what}{detail}")
        executor.spin_once(timeout_sec=step_s)


def pytest_configure(config: pytest.Config) -> None:
    """Lease the domain before test modules are imported, so they can read ``EMPACT_TEST_DOMAIN``."""
    _process_lease()
    config.addinivalue_line("markers", "ros: spins rclpy nodes on an isolated DDS domain")


def cli_fails(argv: list[str], capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    """Run ``empact <argv>`` and assert the project's bad-input rule: exit code 2 and one line on stderr, no
    traceback, containing each of ``needles``; returns that line."""
    code = cli.main(argv)
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err, err
    for needle in needles:
        assert needle in err, err
    return err
