"""The ``recorder`` node: every topic of the graph, raw, into a rosbag2/MCAP bag (SPEC §3, §7, issue 6 item 2).

Subscriptions are raw (``raw=True``: the serialized CDR bytes are written as received, nothing is
deserialized) with the contract's QoS (reliable, keep-last 1000 for the 1 kHz streams), so nothing is
lost in lockstep. The log time of each message is its header stamp — simulation time — so a bag of a
lockstep run is identical from run to run; topics without a header are logged at the node's clock.

``/diagnostics`` has several publishers that report at the same sim-time stamps, in an order DDS does not
fix; the node holds those messages until the measurement stream is ``DIAGNOSTICS_HOLD_NS`` past them and
writes them sorted by stamp and bytes, so two lockstep runs give the same topic message for message.

Once per second (``report_period_s``) the node flushes the pending chunk (so a kill loses at most that
second, see :mod:`empact_ws.bag`) and publishes on ``/diagnostics`` what it wrote: messages per topic,
payload bytes, file size, and the messages it kept out. That status describes the file, which depends on
wall-clock flushes, so it is not recorded itself; it carries the execution time of the node's write
callbacks over the last second too (:mod:`empact_msgs_py.timing`, thresholds the ROS parameters
``diagnostics.execution_time.warn_us`` / ``error_us``, defaults for the 1 kHz streams). On close it
logs the same per-topic table. As its own
process (``main``) it stops on SIGINT or SIGTERM only after taking every message still in flight, then
closes the bag.

A recorder in a run's namespace (``namespace``, as ``empact run`` starts it) records a contract topic's
message only from a publisher of that namespace: another graph on the same domain is counted per topic
and sender, reported (a warning once per sender, WARN on ``/diagnostics``, a table on close) and kept
out of the bag. Extra topics are recorded from any publisher.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
import time
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path
from time import perf_counter_ns
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from empact_msgs_py import ros
from empact_msgs_py.cdr import header_stamp_ns
from empact_msgs_py.executor import DEFAULT_EXECUTOR, make_executor
from empact_msgs_py.timing import CallbackTiming, TimingThresholds, declare_thresholds
from empact_msgs_py.topics import DIAGNOSTICS, MEASUREMENT, TOPICS, QosKind, spec_for_topic
from empact_msgs_py.types import DiagnosticLevel, Diagnostics, DiagnosticStatus
from empact_ws.bag import DEFAULT_CHUNK_BYTES, DEFAULT_FLUSH_PERIOD_S, TYPESTORE, BagStats, BagWriter
from empact_ws.errors import BagError, ConfigError, EmpactError

__all__ = ["DIAGNOSTICS_HOLD_NS", "RecorderNode", "main"]

DIAGNOSTICS_HOLD_NS = 500_000_000
"""How far the measurement stream must be past a ``/diagnostics`` stamp before it is written [ns]."""
_DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"


def _message_class(msgtype: str) -> Any:
    """The rclpy message class of ``pkg/msg/Type``."""
    try:
        pkg, kind, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        raise ConfigError(f"recorder: message type {msgtype!r} cannot be imported (expected pkg/msg/Type)") from None


def _has_header(msgtype: str) -> bool:
    """Whether the CDR of ``msgtype`` starts with a std_msgs/Header (so the stamp sits at bytes 4–12)."""
    defs = TYPESTORE.fielddefs.get(msgtype)
    if not defs or not defs[1]:
        return False
    name, (_kind, ref) = defs[1][0]
    return name == "header" and ref == "std_msgs/msg/Header"


class RecorderNode(Node):
    """Record raw topics into a bag; ``bag`` is created (it must not exist)."""

    def __init__(self, *, bag: Path | str | None = None, extra_topics: Sequence[str] = (),
                 compression: str = "zstd", custom_data: dict[str, str] | None = None,
                 context: Context | None = None, node_name: str = "recorder", namespace: str = "") -> None:
        super().__init__(node_name, context=context, namespace=namespace or None)
        default_bag = bag or f"empact_{datetime.now(UTC).strftime('%Y%m%d_%H%M%S')}"
        self.declare_parameter("bag", str(default_bag))
        self.declare_parameter("extra_topics", list(extra_topics) or [""])
        self.declare_parameter("compression", compression)
        self.declare_parameter("chunk_bytes", DEFAULT_CHUNK_BYTES)
        self.declare_parameter("flush_period_s", DEFAULT_FLUSH_PERIOD_S)
        self.declare_parameter("report_period_s", 1.0)
        self.declare_parameter("config", "")
        self.declare_parameter("scenario", "")
        self.declare_parameter("case", "")
        self.declare_parameter("seed", "")
        self.declare_parameter("run_id", "")
        path = Path(self.get_parameter("bag").value)
        extras = [t for t in self.get_parameter("extra_topics").value if t]
        period = float(self.get_parameter("report_period_s").value)
        if not period > 0.0:
            raise ConfigError(f"recorder: report_period_s = {period!r}: must be > 0")
        self.timing = CallbackTiming(declare_thresholds(
            lambda key, default, description: ros.declare(self, key, default, description, read_only=True,
                                                          floating_range=(1.0, 1e7)),
            TimingThresholds(), node=node_name))
        """Execution time of the callbacks that record a contract topic's message."""
        self.timing.open()
        custom = dict(custom_data or {})
        for key in ("config", "scenario", "case", "seed", "run_id"):  # provenance the analysis and replay read
            value = str(self.get_parameter(key).value)
            if value:
                custom[f"empact.{key}"] = value
        self._bag = BagWriter(path, compression=str(self.get_parameter("compression").value),
                              chunk_bytes=int(self.get_parameter("chunk_bytes").value),
                              flush_period_s=float(self.get_parameter("flush_period_s").value),
                              custom_data=custom).open()
        self._held: list[tuple[int, bytes]] = []
        """``/diagnostics`` messages not yet written: (stamp, CDR)."""
        self._measurement_ns = -1
        """The newest measurement stamp [ns]: how far the run is (-1 before the first)."""
        self._closed: BagStats | None = None
        self.error: BagError | None = None
        """Why the recorder stopped writing (the bag could not be written), or None."""
        self.foreign: dict[tuple[str, str], int] = {}
        """Messages kept out of the bag because another run published them: (topic, sender) → count."""
        self._subs = []
        topics: list[tuple[str, str, Any]] = [(t.name, t.carrier, ros.qos_profile(t.qos)) for t in TOPICS]
        for extra in extras:
            name, _, msgtype = extra.partition("=")
            if any(name == t[0] for t in topics):
                continue
            try:
                spec = spec_for_topic(name)
                topics.append((name, spec.carrier, ros.qos_profile(spec.qos)))
            except KeyError:
                topics.append((name, msgtype or "sensor_msgs/msg/JointState", ros.qos_profile(QosKind.STREAM)))
        contract = {t.name for t in TOPICS}
        for name, msgtype, qos in topics:
            self._bag.add_topic(name, msgtype)
            write = self._writer_for(name, msgtype)
            if name in contract:
                self._subs.append(ros.create_input_subscription(self, name, self._ours(name, write)))
            else:
                self._subs.append(self.create_subscription(_message_class(msgtype), name, write, qos, raw=True))
        self._diag_pub = self.create_publisher(_message_class("diagnostic_msgs/msg/DiagnosticArray"), DIAGNOSTICS,
                                               ros.qos_profile(QosKind.DIAGNOSTICS))
        self._timer = self.create_timer(period, self._report)
        self.get_logger().info(f"recording {len(topics)} topics into {path}")

    @property
    def bag_path(self) -> Path:
        """The bag directory."""
        return self._bag.path

    def _writer_for(self, topic: str, msgtype: str) -> Any:
        write = self._bag.write
        if topic == DIAGNOSTICS:
            return self._on_diagnostics
        if topic == MEASUREMENT:  # the 1 kHz stream whose stamps say how far the run is
            def on_measurement(data: bytes) -> None:
                stamp = header_stamp_ns(data)
                if stamp is None:
                    stamp = self.get_clock().now().nanoseconds
                else:
                    self._measurement_ns = max(self._measurement_ns, stamp)
                write(topic, data, stamp)
                if self._held and self._held[0][0] <= self._measurement_ns - DIAGNOSTICS_HOLD_NS:
                    self._write_held(self._measurement_ns - DIAGNOSTICS_HOLD_NS)
            return on_measurement
        if _has_header(msgtype):
            def on_message(data: bytes) -> None:
                stamp = header_stamp_ns(data)
                if stamp is None:  # not little-endian CDR: log it at receive time
                    stamp = self.get_clock().now().nanoseconds
                write(topic, data, stamp)
        else:
            def on_message(data: bytes) -> None:
                write(topic, data, self.get_clock().now().nanoseconds)
        return on_message

    def _ours(self, topic: str, write: Any) -> Any:
        """``write`` for the messages of this run only; another run's are counted and reported."""
        def on_message(data: bytes, sender: str, foreign: bool) -> None:
            if not foreign:
                if self.error is None:
                    start = perf_counter_ns()
                    try:
                        write(data)
                    except BagError as exc:
                        self._fail(exc)
                    self.timing.record(start)
                return
            key = (topic, sender)
            n = self.foreign.get(key, 0)
            self.foreign[key] = n + 1
            if not n:
                self.get_logger().warning(f"{topic}: messages from {sender}, which is not of this run "
                                          f"({self.get_namespace()}), are kept out of the bag")
        return on_message

    def _fail(self, exc: BagError) -> None:
        """The bag cannot be written (a full disk): stop recording, say so once; the bag keeps what it had."""
        self.error = exc
        self._timer.cancel()
        self.get_logger().error(f"{exc}; recording stopped")

    def foreign_summary(self) -> str:
        """One line of what was kept out (``''`` when nothing was)."""
        return "; ".join(f"{n} on {topic} from {sender}" for (topic, sender), n in sorted(self.foreign.items()))

    def _on_diagnostics(self, data: bytes) -> None:
        """Hold a ``/diagnostics`` message for ordered writing; the recorder's own status is not recorded.

        The message is written re-serialized with zeroed alignment padding: rclpy's serializer leaves
        whatever was in memory in the padding bytes of a typed DiagnosticArray, so the same status would
        otherwise differ byte for byte from run to run. Its content is unchanged.
        """
        data = bytes(data)
        try:
            msg: Any = TYPESTORE.deserialize_cdr(data, _DIAGNOSTIC_ARRAY)
        except Exception:  # not a valid DiagnosticArray: recorded as received, the reader reports it
            msg = None
        if msg is not None:
            name = self.get_fully_qualified_name()
            if msg.status and all(st.hardware_id == name for st in msg.status):
                return
            data = bytes(TYPESTORE.serialize_cdr(msg, _DIAGNOSTIC_ARRAY))
        stamp = header_stamp_ns(data)
        if stamp is None:
            stamp = self.get_clock().now().nanoseconds
        self._held.append((stamp, data))
        self._held.sort()

    def _write_held(self, up_to_ns: int | None = None) -> None:
        """Write the held ``/diagnostics`` messages stamped at or before ``up_to_ns`` (all if None)."""
        keep = []
        for stamp, data in self._held:
            if up_to_ns is None or stamp <= up_to_ns:
                self._bag.write(DIAGNOSTICS, data, stamp)
            else:
                keep.append((stamp, data))
        self._held = keep

    def stats(self) -> BagStats:
        """What has been written so far (final figures after :meth:`close`)."""
        return self._closed or self._bag.stats()

    def _report(self) -> None:
        if self._closed is not None or self.error is not None:
            return
        try:
            self._bag.flush()
        except BagError as exc:
            self._fail(exc)
            return
        st = self._bag.stats()
        values = {t: str(n) for t, n in sorted(st.messages.items())}
        values.update(total_messages=str(st.total_messages), payload_bytes=str(sum(st.payload_bytes.values())),
                      file_bytes=str(st.file_bytes), chunks=str(st.chunks), bag=str(st.path))
        kept_out = self.foreign_summary()
        if kept_out:
            values["kept_out"] = kept_out
        level = DiagnosticLevel.WARN if kept_out else DiagnosticLevel.OK
        message = f"{st.total_messages} messages, {st.file_bytes} B" + (
            f"; kept out another run's {sum(self.foreign.values())}" if kept_out else "")
        status = DiagnosticStatus(name=self.get_name(), level=level, message=message, values=values,
                                  hardware_id=self.get_fully_qualified_name())
        statuses = self.timing.statuses(status)
        self._diag_pub.publish(ros.to_msg(Diagnostics(stamp_ns=max(self._measurement_ns, 0), status=statuses)))

    def close(self) -> BagStats:
        """Close the bag (summary, footer, metadata.yaml) and log what was written."""
        if self._closed is None:
            ros.release_held(self)  # a publisher discovery never named: kept out as foreign, not dropped
            if self.error is None:
                try:
                    self._write_held()
                except BagError as exc:
                    self._fail(exc)
            self._closed = self._bag.close()
            self.get_logger().info("bag closed:\n" + self._closed.summary())
            if self.foreign:
                self.get_logger().warning(f"kept out of the bag, not of this run: {self.foreign_summary()}")
        return self._closed

    def destroy_node(self) -> None:
        """Close the bag, then destroy the node."""
        self.close()
        super().destroy_node()


DRAIN_IDLE_S = 0.3
"""On stop, the recorder keeps taking messages until none has come for this long [s] …"""
DRAIN_MAX_S = 10.0
"""… or for at most this long [s]."""


def main(args: Sequence[str] | None = None) -> None:
    """``ros2 run``-style entry point: record until SIGINT, SIGTERM or shutdown, take what is still in flight,
    close the bag. A project error (the disk full) is one line on stderr and exit status 1."""
    stop: list[int] = []

    def on_signal(signum: int, _frame: Any) -> None:
        stop.append(signum)

    problem = ros.params_file_problem(list(args if args is not None else sys.argv))
    if problem:
        print(f"recorder: {problem}", file=sys.stderr)
        sys.exit(1)
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rclpy.init(args=list(args) if args is not None else None, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    status = 0
    try:
        node = RecorderNode()
        executor = make_executor(os.environ.get("EMPACT_EXECUTOR") or DEFAULT_EXECUTOR)
        executor.add_node(node)
        while rclpy.ok() and not stop and node.error is None:
            executor.spin_once(timeout_sec=0.1)
        if node.error is not None:
            raise node.error
        seen, idle_since, deadline = -1, time.monotonic(), time.monotonic() + DRAIN_MAX_S
        while rclpy.ok() and time.monotonic() < deadline and time.monotonic() - idle_since < DRAIN_IDLE_S:
            executor.spin_once(timeout_sec=0.05)
            total = node.stats().total_messages
            if total != seen or ros.holding(node):  # held messages wait for discovery to name their sender
                seen, idle_since = total, time.monotonic()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except EmpactError as exc:
        print(f"recorder: {exc}", file=sys.stderr)
        status = 1
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except EmpactError as exc:
                print(f"recorder: {exc}", file=sys.stderr)
                status = 1
        rclpy.try_shutdown()
    if status:
        sys.exit(status)


if __name__ == "__main__":  # pragma: no cover
    main(sys.argv)
