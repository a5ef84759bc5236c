"""Conversions between the typed messages and their common_interfaces carriers; QoS profiles.

This is the only module of :mod:`empact_msgs_py` that imports ROS message packages.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
from array import array as _array
from collections import deque
from typing import Any, TypeVar

import rclpy
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, KeyValue
from diagnostic_msgs.msg import DiagnosticStatus as RosDiagnosticStatus
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from empact_msgs_py import cdr
from empact_msgs_py.errors import ContractError, MessageError
from empact_msgs_py.executor import DEFAULT_EXECUTOR, make_executor
from empact_msgs_py.guard import Verdict
from empact_msgs_py.lockstep import is_due
from empact_msgs_py.topics import QosKind, spec_for_topic
from empact_msgs_py.types import (
    DiagnosticLevel,
    Diagnostics,
    DiagnosticStatus,
    JointGroup,
    SignalGroup,
    _Base,
)

__all__ = ["UNDISCOVERED_S", "AmbiguousSenderError", "carrier_type", "create_input_subscription",
           "due_from_cdr", "from_cdr", "from_msg", "holding", "is_foreign", "namespace_of", "parse_input",
           "qos_profile", "release_held", "sender_of", "stamp_from_ns", "stamp_to_ns", "to_msg"]

T = TypeVar("T", bound=_Base)
_new = object.__new__


def stamp_from_ns(stamp_ns: int) -> Time:
    """``builtin_interfaces/Time`` from integer nanoseconds."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def stamp_to_ns(stamp: Any) -> int:
    """Integer nanoseconds from ``builtin_interfaces/Time``."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def carrier_type(message: type[_Base]) -> type:
    """The ROS message class that carries ``message``."""
    if issubclass(message, Diagnostics):
        return DiagnosticArray
    if issubclass(message, (JointGroup, SignalGroup)):
        return JointState
    raise TypeError(f"{message.__name__} has no carrier")


def to_msg(obj: _Base) -> Any:
    """The carrier message for ``obj``."""
    if isinstance(obj, Diagnostics):
        return _diagnostics_to_msg(obj)
    if not isinstance(obj, (JointGroup, SignalGroup)):
        raise TypeError(f"{type(obj).__name__} has no carrier")
    names, position, velocity, effort = obj.to_arrays()
    if _FAST_CARRIER:
        return _joint_state(obj.stamp_ns, names, position, velocity, effort)
    msg = JointState()
    msg.header.stamp = stamp_from_ns(obj.stamp_ns)
    msg.name = names
    msg.position = position
    msg.velocity = velocity
    msg.effort = effort
    return msg


def to_cdr(obj: _Base) -> bytes:
    """The serialized carrier of ``obj`` — what ``serialize_message(to_msg(obj))`` gives, up to the padding
    bytes rclpy leaves uninitialized — for ``Publisher.publish(bytes)``: the 1 kHz publishers skip building
    a ``JointState`` that rclpy would convert and serialize (one fixed-layout ``struct`` per message class,
    :class:`empact_msgs_py.cdr.JointStateEncoder`). Other carriers (``Diagnostics``) go through rclpy's
    serializer."""
    if not isinstance(obj, (JointGroup, SignalGroup)):
        return bytes(serialize_message(to_msg(obj)))
    names, position, velocity, effort = obj.to_arrays()
    enc = _ENCODERS.get(type(obj))  # a class's names and column lengths are fixed (encode checks the lengths)
    if enc is None:
        enc = _ENCODERS[type(obj)] = cdr.JointStateEncoder(names, len(position), len(velocity), len(effort))
    return enc.encode(obj.stamp_ns, position, velocity, effort)


_ENCODERS: dict[type, cdr.JointStateEncoder] = {}


# The generated message classes' constructors import, build and copy defaults on every call (≈ 5 µs
# for a JointState, several per 1 ms tick). With field checks off (ROS_PYTHON_CHECK_FIELDS unset, the
# default) their setters store the value as is, so a carrier can be filled slot by slot instead; the
# slot layout is checked once here, and any other layout (or checks on) takes the constructors.
_FAST_CARRIER = (
    os.environ.get("ROS_PYTHON_CHECK_FIELDS", "") != "1"
    and list(JointState.__slots__) == ["_header", "_name", "_position", "_velocity", "_effort", "_check_fields"]
    and list(Header.__slots__) == ["_stamp", "_frame_id", "_check_fields"]
    and list(Time.__slots__) == ["_sec", "_nanosec", "_check_fields"]
)


def _joint_state(stamp_ns: int, names: list[str], position: list[float], velocity: list[float],
                 effort: list[float]) -> Any:
    """A ``JointState`` equal to the one the constructor and setters build (field checks off)."""
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    stamp = _new(Time)
    stamp._sec, stamp._nanosec, stamp._check_fields = sec, nanosec, False
    header = _new(Header)
    header._stamp, header._frame_id, header._check_fields = stamp, "", False
    msg = _new(JointState)
    msg._header, msg._name, msg._check_fields = header, names, False
    msg._position, msg._velocity, msg._effort = _array("d", position), _array("d", velocity), _array("d", effort)
    return msg


def from_msg(cls: type[T], msg: Any) -> T:
    """Parse ``msg`` as ``cls``; :class:`MessageError` names message, field and value if malformed."""
    if issubclass(cls, Diagnostics):
        if not isinstance(msg, DiagnosticArray):
            raise MessageError(cls.__name__, "<type>", type(msg).__name__, "expected diagnostic_msgs/DiagnosticArray")
        return _diagnostics_from_msg(msg)  # type: ignore[return-value]
    if not isinstance(msg, JointState):
        raise MessageError(cls.__name__, "<type>", type(msg).__name__, "expected sensor_msgs/JointState")
    if not issubclass(cls, (JointGroup, SignalGroup)):
        raise TypeError(f"{cls.__name__} has no carrier")
    return cls.from_arrays(  # type: ignore[return-value]
        stamp_to_ns(msg.header.stamp), msg.name, msg.position, msg.velocity, msg.effort
    )


_LAST_PARSED: dict[type, tuple[bytes, Any]] = {}
"""Per message class: (bytes, typed message) of the last :func:`from_cdr` that parsed through the fast path."""


def from_cdr(cls: type[T], data: bytes) -> T:
    """Parse the serialized carrier of a raw subscription as ``cls`` — what ``from_msg(cls,
    deserialize_message(data, JointState))`` gives (same checks, same :class:`MessageError`), without
    building the rclpy message objects first.

    The last message parsed per class is remembered: the graph's nodes in one process (K1, K2, K3, the
    source) each take the same measurement bytes, and the typed messages are immutable, so the second
    to fourth parse of the same bytes return the first's object (a failed parse is not remembered).
    """
    if issubclass(cls, (JointGroup, SignalGroup)):
        last = _LAST_PARSED.get(cls)
        if last is not None and last[0] == data:
            return last[1]  # type: ignore[no-any-return]
        parsed = cdr.decode_joint_state(data)
        if parsed is not None:
            obj = cls.from_arrays(*parsed)
            _LAST_PARSED[cls] = (bytes(data), obj)
            return obj  # type: ignore[return-value]
    try:
        msg = deserialize_message(data, carrier_type(cls))
    except RuntimeError as exc:  # rclpy's RMWError: truncated or not this carrier
        raise MessageError(cls.__name__, "<serialized>", f"{len(data)} bytes",
                           f"is not a serialized {carrier_type(cls).__name__} ({exc})") from None
    return from_msg(cls, msg)


def due_from_cdr(cls: type[T], data: bytes, period_ns: int) -> T | None:
    """The message in a raw subscription's bytes if its sample is due every ``period_ns``
    (:func:`empact_msgs_py.lockstep.is_due`), else ``None``. The stamp is read from the CDR header first,
    so a node answering every tenth 1 kHz sample parses only those (:func:`from_cdr`, its checks)."""
    stamp = cdr.header_stamp_ns(data)
    if stamp is not None and not is_due(stamp, period_ns):
        return None
    msg = from_cdr(cls, data)
    return msg if is_due(msg.stamp_ns, period_ns) else None


def _diagnostics_to_msg(obj: Diagnostics) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp_from_ns(obj.stamp_ns)
    for st in obj.status:
        ros = RosDiagnosticStatus()
        ros.level = bytes([int(st.level)])
        ros.name = st.name
        ros.message = st.message
        ros.hardware_id = st.hardware_id
        ros.values = [KeyValue(key=k, value=v) for k, v in st.values.items()]
        msg.status.append(ros)
    return msg


def _diagnostics_from_msg(msg: DiagnosticArray) -> Diagnostics:
    status = []
    for i, ros in enumerate(msg.status):
        raw = ros.level
        level_int = raw[0] if isinstance(raw, (bytes, bytearray)) else int(raw)
        try:
            level = DiagnosticLevel(level_int)
        except ValueError:
            raise MessageError("Diagnostics", f"status[{i}].level", level_int, "must be 0..3") from None
        status.append(DiagnosticStatus(name=ros.name, level=level, message=ros.message,
                                       hardware_id=ros.hardware_id,
                                       values={kv.key: kv.value for kv in ros.values}))
    return Diagnostics(stamp_ns=stamp_to_ns(msg.header.stamp), status=tuple(status))


def qos_profile(kind: QosKind) -> Any:
    """The rclpy QoS profile for a :class:`QosKind`."""
    if kind is QosKind.STREAM:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    if kind is QosKind.LATCHED:
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


# --------------------------------------------------------------------------------------------------
# Node-side helpers: every node of the graph creates its endpoints from the topic table, so names,
# carriers and QoS cannot drift apart.


def create_publisher(node: Any, topic: str) -> Any:
    """A publisher for a topic of :data:`empact_msgs_py.topics.TOPICS`."""
    spec = spec_for_topic(topic)
    return node.create_publisher(carrier_type(spec.message), spec.name, qos_profile(spec.qos))


def create_subscription(node: Any, topic: str, callback: Any, *, raw: bool = False) -> Any:
    """A subscription to a topic of the graph (``raw=True``: the callback gets serialized bytes)."""
    spec = spec_for_topic(topic)
    return node.create_subscription(carrier_type(spec.message), spec.name, callback, qos_profile(spec.qos),
                                    raw=raw)


def declare(node: Any, name: str, default: Any, description: str, *, read_only: bool = False,
            floating_range: tuple[float, float] | None = None, ignore_override: bool = False) -> Any:
    """Declare a ROS parameter with a description (and range) and return its value (``ignore_override``:
    ``default`` even if the node was given an override, for a caller that has checked and coerced it)."""
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if floating_range is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=float(floating_range[0]),
                                                              to_value=float(floating_range[1]), step=0.0)]
    return node.declare_parameter(name, default, descriptor, ignore_override=ignore_override).value


def params_file_problem(args: list[str]) -> str:
    """What is wrong with a ``--params-file`` of a node's command line (``''`` if nothing): rcl skips a file
    that parses as YAML but is no parameter file (plain text, a list), so the node would run silently
    without the parameters it was given."""
    for i, arg in enumerate(args):
        if arg != "--params-file" or i + 1 >= len(args):
            continue
        path = args[i + 1]
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f)
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            return f"--params-file {path}: cannot be read as YAML: {str(exc).splitlines()[0]}"
        sections = data.values() if isinstance(data, dict) else ()
        if not isinstance(data, dict) or not data or not all(
                isinstance(v, dict) and isinstance(v.get("ros__parameters", {}), dict) for v in sections):
            return (f"--params-file {path}: not a ROS parameter file (a YAML mapping of node names to "
                    f"{{ros__parameters: {{name: value}}}}), but {type(data).__name__} {str(data)[:60]!r}")
    return ""


def run_node(factory: Any, args: list[str] | None = None) -> None:
    """``main()`` of a node executable, in the ros2/demos style.

    ``factory(context)`` builds the node; it spins on the project's executor until SIGINT (Ctrl-C),
    SIGTERM, shutdown, or the node sets ``finished``. A signal stops the node between two passes of
    the executor, never inside a callback (the plant publishes a sample's measurement and ground truth
    together), and the process exits with status 0. A project error (a lockstep stall, a malformed
    message, a bad parameter) is logged as one line and the process exits with status 1.
    """
    problem = params_file_problem(list(args if args is not None else sys.argv))
    if problem:
        print(problem, file=sys.stderr)
        sys.exit(1)
    context = rclpy.Context()
    try:
        rclpy.init(args=args if args is not None else sys.argv, context=context)
    except RuntimeError as exc:  # rclpy's RCLError: a missing or malformed --params-file, a bad -p value
        print(str(exc).strip().splitlines()[0], file=sys.stderr)
        sys.exit(1)
    node = None
    status = 0
    try:
        node = factory(context)
        # empact run --processes passes its executor kind and, in free-run, the lean executor's busy-wait
        # margin for punctual timers (empact_ws.run.graph.timer_spin_us)
        executor: Any = make_executor(os.environ.get("EMPACT_EXECUTOR") or DEFAULT_EXECUTOR, context,
                                      timer_spin_us=float(os.environ.get("EMPACT_TIMER_SPIN_US", "0") or 0))
        executor.add_node(node)
        stop: list[int] = []

        def on_signal(signum: int, _frame: Any) -> None:
            stop.append(signum)

        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
        while context.ok() and not stop and not getattr(node, "finished", False):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception as exc:
        if not isinstance(exc, ContractError) and not type(exc).__module__.startswith("empact"):
            raise  # not a project error: a bug, keep the traceback
        # the messages of a failed start name the node already (the node does not exist yet)
        print(f"{node.get_name()}: {exc}" if node is not None else str(exc), file=sys.stderr)
        status = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    if status:
        sys.exit(status)


# --------------------------------------------------------------------------------------------------
# Who sent a message, and whether it belongs to this run (SPEC §11). Each run puts its nodes in a
# namespace of its own (topic names stay absolute); a node outside ``/`` takes input only from its
# own namespace. The sender is found from the message's publisher GID, which rmw reports with every
# message: Jazzy's rclpy leaves it out of the message info, so :class:`RawTaker` takes raw messages
# through rcl itself, and the project's executor passes the info on to two-argument callbacks.


_UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
"""rmw's node name for an endpoint whose node it has not discovered yet."""


def namespace_of(sender: str) -> str:
    """The node namespace of a node's full name (``/empact_run_1/plant`` → ``/empact_run_1``, ``/plant`` → ``/``)."""
    head = sender.rpartition("/")[0]
    return head or "/"


def is_foreign(own_namespace: str, sender: str) -> bool:
    """Whether a message from the node named ``sender`` (its full name) belongs to another run: a node in
    ``/`` (or ``""``) accepts every sender; any other node only senders of its own namespace. A sender
    that could not be identified (see :func:`sender_of`) counts as foreign there."""
    if own_namespace in ("", "/"):
        return False
    return not sender.startswith("/") or namespace_of(sender) != own_namespace


class _Senders:
    """Per node: publisher GID → the publishing node's full name, per topic, from the ROS graph."""

    def __init__(self, node: Any) -> None:
        self.node = node
        self.namespace = str(node.get_namespace())
        self.by_topic: dict[str, dict[bytes, tuple[str, bool]]] = {}
        self.unnamed: dict[str, int] = {}
        """Per topic: publishers matched whose node discovery has not named yet."""
        self.refreshed: dict[str, float] = {}
        """Per topic: when the publishers were last asked for [s, monotonic]."""

    def _refresh(self, topic: str) -> dict[bytes, tuple[str, bool]]:
        table: dict[bytes, tuple[str, bool]] = {}
        unnamed = 0
        for ep in self.node.get_publishers_info_by_topic(topic):
            if ep.node_name == _UNKNOWN_NODE:  # matched, but its node's name has not been discovered yet
                unnamed += 1
                continue
            ns = ep.node_namespace.rstrip("/")
            name = f"{ns}/{ep.node_name}"
            table[bytes(ep.endpoint_gid)] = (name, is_foreign(self.namespace, name))
        self.by_topic[topic] = table
        self.unnamed[topic] = unnamed
        self.refreshed[topic] = time.monotonic()
        return table

    def lookup(self, topic: str, gid: bytes) -> tuple[str, bool] | None:
        """(sender, foreign) of the publisher ``gid`` of ``topic``; ``None`` while discovery has not named
        its node (the graph is asked again each time)."""
        table = self.by_topic.get(topic)
        if table is None or gid not in table:
            table = self._refresh(topic)
        return table.get(gid)

    def identify(self, topic: str, info: Any) -> tuple[str, bool]:
        """(sender, foreign) of one message of ``topic`` with rclpy message info ``info``."""
        gid = info.get("publisher_gid") if isinstance(info, dict) else None
        if gid is None:  # the stock executors: Jazzy's message info has no GID
            return self._inferred(topic)
        found = self.lookup(topic, bytes(gid))
        if found is None:
            # DDS delivers a matched publisher's data before the graph names its node (that comes on a
            # discovery topic of its own, later, by seconds on a loaded machine): not foreign by this
            # answer; create_input_subscription holds such messages until discovery names the sender
            return f"unknown publisher {bytes(gid).hex()} (not yet discovered)", False
        return found

    def inferred(self, topic: str, *, final: bool = False) -> tuple[str, bool] | None:
        """Without a GID (rclpy's own executors pass none): the sender of a message of ``topic`` from the
        topic's publishers, asked again every :data:`INFER_REFRESH_S`. Their one namespace tells whether it
        is foreign; ``None`` (hold it) while none is known or some are not named yet.

        Raises :class:`AmbiguousSenderError` when the publishers are of this run *and* another — or, with
        ``final`` (the wait for names is over), of this run and unnamed ones: then no message can be told
        to be this run's.
        """
        table = self.by_topic.get(topic)
        if table is None or time.monotonic() - self.refreshed[topic] > INFER_REFRESH_S or self.unnamed[topic]:
            table = self._refresh(topic)
        names = sorted(set(table.values()))
        foreign = [n for n, f in names if f]
        ours = len(names) - len(foreign)
        if ours and foreign:
            raise AmbiguousSenderError(topic, foreign, self.namespace)
        if self.unnamed[topic] or not names:
            if final and ours:
                raise AmbiguousSenderError(topic, [f"{self.unnamed[topic]} not named by discovery"], self.namespace)
            return None
        if len(names) == 1:
            return names[0]
        return "one of " + ", ".join(n for n, _ in names), bool(foreign)

    def _inferred(self, topic: str) -> tuple[str, bool]:
        found = self.inferred(topic)
        return found if found is not None else ("unknown publisher", is_foreign(self.namespace, "unknown publisher"))


INFER_REFRESH_S = 0.1
"""How often a node without publisher ids asks the graph for a topic's publishers again [s]: a second run's
publisher that appears later is seen within this time."""


class AmbiguousSenderError(ContractError):
    """A topic has publishers of this run and of another, and the executor passes no publisher id (rclpy's
    ``events`` and ``single`` in Jazzy): their messages cannot be told apart, so the run stops."""

    def __init__(self, topic: str, foreign: list[str], namespace: str) -> None:
        self.topic = topic
        super().__init__(f"{topic}: another run publishes on this domain too ({', '.join(foreign)}, beside "
                         f"{namespace}); this executor passes no publisher id, so its messages cannot be told "
                         "from this run's: run on another --domain, or with --executor lean, which keeps them out")


def _senders(node: Any) -> _Senders:
    cache: _Senders | None = getattr(node, "_empact_senders", None)
    if cache is None:
        cache = _Senders(node)
        node._empact_senders = cache
    return cache


def sender_of(node: Any, topic: str, info: Any) -> str:
    """The full name (``/namespace/name``) of the node that published a message ``node`` received on
    ``topic``, from the message info (its ``publisher_gid``) and the graph's publishers of the topic
    (cached; refreshed for an unknown GID). Without a GID in ``info`` (rclpy's own executors) it is the
    topic's only publisher, or ``one of <names>``."""
    return _senders(node).identify(topic, info)[0]


UNDISCOVERED_S = 10.0
"""Wall time a message of a publisher that discovery has not named yet waits for its name [s]; after
that it counts as foreign (in a node outside ``/``)."""


def create_input_subscription(node: Any, topic: str, callback: Any) -> Any:
    """A raw subscription to a topic of the graph whose callback gets ``(data, sender, foreign)``:
    the serialized bytes, the sender (:func:`sender_of`) and whether it belongs to another run
    (:func:`is_foreign` against ``node``'s namespace).

    In a node outside ``/`` a message whose publisher discovery has not named yet (DDS delivers data
    before the node names: the first messages of a graph started next to another) is held, with every
    later message of the topic behind it to keep their order, until the name is known — then it is
    delivered as the run's or as foreign — or :data:`UNDISCOVERED_S` has passed (then it is foreign). A
    timer of the node re-checks while messages wait. A node in ``/`` accepts everyone and never waits.
    """
    senders = _senders(node)
    identify, lookup = senders.identify, senders.lookup
    strict = senders.namespace not in ("", "/")
    last: list[Any] = [None, None]  # the last GID and its (sender, foreign): one publisher per topic, mostly
    waiting: deque[tuple[bytes, bytes, float]] = deque()

    def release(now: float) -> bool:
        """Deliver the held messages whose sender is known (or that waited too long); whether none is left."""
        while waiting:
            data, gid, since = waiting[0]
            late = now - since >= UNDISCOVERED_S
            found = lookup(topic, gid) if gid else senders.inferred(topic, final=late)
            if found is None:
                if not late:
                    return False
                found = ("unknown publisher" + (f" {gid.hex()}" if gid else "") + " (not discovered "
                         + (f"in {UNDISCOVERED_S:g} s)" if now != math.inf else "by the end of the run)"), True)
            waiting.popleft()
            callback(data, *found)
        return True

    def on_message(data: bytes, info: Any) -> None:
        gid = info.get("publisher_gid") if info.__class__ is dict else None
        if gid is not None and gid == last[0] and not waiting:
            sender, foreign = last[1]
        elif gid is not None and strict:
            if waiting and not release(time.monotonic()):
                waiting.append((data, gid, time.monotonic()))
                return
            found = lookup(topic, gid)
            if found is None:
                waiting.append((data, gid, time.monotonic()))
                _watch_waiting(node, release)
                return
            sender, foreign = found
            last[0], last[1] = gid, found
        elif strict:  # no GID (rclpy's own executors): the topic's publishers name the sender
            if waiting and not release(time.monotonic()):
                waiting.append((data, b"", time.monotonic()))
                return
            found = senders.inferred(topic)
            if found is None:  # no publisher discovered yet: held as above
                waiting.append((data, b"", time.monotonic()))
                _watch_waiting(node, release)
                return
            sender, foreign = found
        else:
            sender, foreign = identify(topic, info)
            if gid is not None and not sender.startswith("unknown"):
                last[0], last[1] = gid, (sender, foreign)
        callback(data, sender, foreign)

    return create_subscription(node, topic, on_message, raw=True)


def holding(node: Any) -> bool:
    """Whether an input subscription of ``node`` holds messages whose publisher discovery has not named."""
    return bool(getattr(node, "_empact_waiting", None))


def release_held(node: Any) -> None:
    """Deliver every message ``node``'s input subscriptions still hold: a named sender's as usual, the
    others as foreign (the end of a run: nothing held is silently dropped)."""
    watch: dict[int, Any] = getattr(node, "_empact_waiting", None) or {}
    for key, fn in list(watch.items()):
        fn(math.inf)
        del watch[key]


def _watch_waiting(node: Any, release: Any) -> None:
    """Make ``node``'s timer re-check ``release`` (a subscription's held messages) every 20 ms until they
    are delivered; the timer is created the first time a message is held."""
    watch: dict[int, Any] | None = getattr(node, "_empact_waiting", None)
    if watch is None:
        watch = node._empact_waiting = {}

        def tick() -> None:
            now = time.monotonic()
            for key, fn in list(watch.items()):
                if fn(now):
                    del watch[key]

        node.create_timer(0.02, tick)
    watch[id(release)] = release


def report_rejection(node: Any, guard: Any, decision: Any, publish_diagnostics: Any, fallback_stamp_ns: int) -> None:
    """What every node does with an input its :class:`~empact_msgs_py.guard.InputGuard` did not accept: a
    ``STOP`` raises the guard's error; a new kind of rejection is logged once and published on /diagnostics
    (``publish_diagnostics(stamp_ns)``), stamped with the sample it concerns (else ``fallback_stamp_ns``)."""
    if decision.verdict is Verdict.STOP:
        raise guard.error(decision)
    new = guard.take_new()
    for r in new:
        node.get_logger().warning(f"rejected input {r}; using the last good value")
    if new:
        r = new[-1]
        publish_diagnostics(r.stamp_ns if r.stamp_ns is not None else fallback_stamp_ns)


def parse_input(cls: type[T], data: bytes) -> tuple[T | MessageError, int | None]:
    """(the typed message or the :class:`MessageError` parsing raised, the stamp [ns] or ``None`` if even
    the header is unreadable): what :meth:`empact_msgs_py.guard.InputGuard.check` takes."""
    try:
        msg = from_cdr(cls, data)
    except MessageError as exc:
        return exc, cdr.header_stamp_ns(data)
    return msg, msg.stamp_ns


