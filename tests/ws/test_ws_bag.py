"""Bag writer and reader: round trips read back with rosbags and with the mcap library; bad bags."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from test_ws_bag_samples import MS, command, diagnostics, ground_truth, measurement, references

from empact_msgs_py.layouts import MEASUREMENT
from empact_msgs_py.topics import QosKind
from empact_ws.bag import BagWriter, bag_info, mcap_path, qos_for, read_bag, serialize
from empact_ws.errors import BagError

TS = get_typestore(Stores.ROS2_JAZZY)
N = 300


def _write_sample_bag(path: Path, *, compression: str = "zstd", chunk_bytes: int = 16 * 1024) -> None:
    with BagWriter(path, compression=compression, chunk_bytes=chunk_bytes,
                   custom_data={"empact.config": "rig-p2"}) as bag:
        for topic in ("/empact/measurement", "/empact/ground_truth", "/empact/references",
                      "/empact/ratio_controller/command", "/diagnostics"):
            bag.add_topic(topic)
        for k in range(N):
            bag.write_message("/empact/measurement", measurement(k))
            bag.write_message("/empact/ground_truth", ground_truth(k))
            bag.write_message("/empact/ratio_controller/command", command(k, 0.01 * k))
            if k % 10 == 0:
                bag.write_message("/empact/references", references(k))
            if k % 100 == 0:
                bag.write_message("/diagnostics", diagnostics(k, "integrator-on" if k else "start"))


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_round_trip_through_read_bag(tmp_path: Path, compression: str) -> None:
    _write_sample_bag(tmp_path / "bag", compression=compression)
    log = read_bag(tmp_path / "bag", require=["/empact/measurement"])
    m = log["/empact/measurement"]
    assert m["stamp_ns"].dtype == np.int64
    np.testing.assert_array_equal(m["stamp_ns"], np.arange(N) * MS)
    for k in (0, 7, N - 1):
        ref = measurement(k)
        assert m["theta_mp"][k] == ref.theta_mp
        assert m["T_S2"][k] == ref.T_S2
    gt = log["/empact/ground_truth"]
    assert gt["nu"][5] == ground_truth(5).nu
    r = log["/empact/references"]
    assert len(r["stamp_ns"]) == N // 10
    np.testing.assert_array_equal(r["tc_locked"], [float(bool(k % 2)) for k in range(0, N, 10)])
    np.testing.assert_array_equal(r["shift_mode"], [float(k % 3) for k in range(0, N, 10)])
    np.testing.assert_allclose(log["/empact/ratio_controller/command"]["T"], 0.01 * np.arange(N))
    d = log["/diagnostics"]
    assert list(d["message"]) == ["start", "integrator-on", "integrator-on"]
    assert d["values"][1]["integrator"] == "on"
    info = bag_info(tmp_path / "bag")
    assert info.topics["/empact/measurement"] == ("sensor_msgs/msg/JointState", N)
    assert info.custom_data["empact.config"] == "rig-p2"


def test_read_back_with_rosbags_alone(tmp_path: Path) -> None:
    _write_sample_bag(tmp_path / "bag")
    with AnyReader([tmp_path / "bag"], default_typestore=TS) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert conns["/empact/measurement"].msgtype == "sensor_msgs/msg/JointState"
        assert conns["/diagnostics"].msgtype == "diagnostic_msgs/msg/DiagnosticArray"
        qos = conns["/empact/measurement"].ext.offered_qos_profiles  # type: ignore[union-attr]
        assert qos == [qos_for(QosKind.STREAM)]
        assert conns["/diagnostics"].ext.offered_qos_profiles == [qos_for(QosKind.DIAGNOSTICS)]  # type: ignore[union-attr]
        stamps = []
        for conn, t, raw in reader.messages(connections=[conns["/empact/measurement"]]):
            msg: Any = reader.deserialize(raw, conn.msgtype)
            stamps.append(t)
            if t == 3 * MS:
                assert next(iter(msg.name)) == "primary_servo"
                assert msg.position[0] == measurement(3).theta_mp
        assert stamps == [k * MS for k in range(N)]


def test_read_back_with_mcap_library_alone(tmp_path: Path) -> None:
    _write_sample_bag(tmp_path / "bag")
    with mcap_path(tmp_path / "bag").open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics is not None
        topics = {c.topic: c for c in summary.channels.values()}
        assert summary.schemas[topics["/empact/measurement"].schema_id].name == "sensor_msgs/msg/JointState"
        assert topics["/empact/measurement"].message_encoding == "cdr"
        assert "offered_qos_profiles" in topics["/empact/measurement"].metadata
        counts: dict[str, int] = {}
        for _schema, channel, message in reader.iter_messages(topics=["/empact/measurement"]):
            k = message.log_time // MS
            assert message.data == serialize(measurement(k))
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        assert counts == {"/empact/measurement": N}
        assert summary.statistics.message_count == 3 * N + N // 10 + 3


def test_vectorized_decoding_matches_typed_parser(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    names = list(MEASUREMENT.names)
    values = rng.normal(size=(200, len(names))) * 1e3
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/measurement")
        for k in range(200):
            bag.write_message("/empact/measurement", measurement(k, **dict(zip(names, values[k], strict=True))))
    log = read_bag(tmp_path / "bag")["/empact/measurement"]
    for i, n in enumerate(names):
        np.testing.assert_array_equal(log[n], values[:, i])


def test_missing_directory_file_and_metadata(tmp_path: Path) -> None:
    with pytest.raises(BagError, match=r"nowhere: no such file or directory"):
        read_bag(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match=r"empty: no \.mcap file"):
        read_bag(tmp_path / "empty")
    _write_sample_bag(tmp_path / "bag")
    (tmp_path / "bag" / "metadata.yaml").unlink()
    with pytest.raises(BagError, match=r"no metadata\.yaml .*recover"):
        read_bag(tmp_path / "bag")


def test_missing_needed_topic_is_named(tmp_path: Path) -> None:
    _write_sample_bag(tmp_path / "bag")
    with pytest.raises(BagError, match=r"needed topic /empact/driver is missing"):
        read_bag(tmp_path / "bag", require=["/empact/measurement", "/empact/driver"])


@pytest.mark.parametrize("cut", [9, 200, 5000, -2000, -37, -1])
def test_truncated_mcap_names_file_and_problem(tmp_path: Path, cut: int) -> None:
    _write_sample_bag(tmp_path / "bag")
    file = mcap_path(tmp_path / "bag")
    data = file.read_bytes()
    file.write_bytes(data[:cut])
    with pytest.raises(BagError, match=rf"bag {file}: (cannot be read|corrupt)"):
        read_bag(tmp_path / "bag")


def test_corrupt_chunk_data(tmp_path: Path) -> None:
    _write_sample_bag(tmp_path / "bag")
    file = mcap_path(tmp_path / "bag")
    data = bytearray(file.read_bytes())
    mid = len(data) // 3
    data[mid:mid + 64] = bytes(64)
    file.write_bytes(bytes(data))
    # every chunk carries the CRC of its records: the damage is one error naming the chunk, never changed values
    with pytest.raises(BagError, match=rf"bag {file}: chunk \d+ of \d+ \(bytes \d+–\d+\) is corrupt: .*; its "
                                       rf"messages on /empact/.* from \d+\.\d+ s to \d+\.\d+ s"):
        read_bag(tmp_path / "bag")


def _raw_joint_state(stamp_ns: int, names: list[str], position: list[float], velocity: list[float],
                     effort: list[float]) -> bytes:
    t = TS.types
    msg = t["sensor_msgs/msg/JointState"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=0, nanosec=stamp_ns), frame_id=""),
        name=names, position=np.array(position), velocity=np.array(velocity), effort=np.array(effort))
    return bytes(TS.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


@pytest.mark.parametrize(("bad", "expected"), [
    ("names", r"Measurement\.name = .*expected joints"),
    ("nan", r"Measurement\.secondary_shaft\.velocity \(omega_s\) = nan: is not finite"),
    ("short", rf"Measurement\.effort = .*expected {len(MEASUREMENT.joints)} values, got {len(MEASUREMENT.joints) - 1}"),
])
def test_malformed_message_is_reported_with_message_error_text(tmp_path: Path, bad: str, expected: str) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/measurement")
        for k in range(20):
            if k == 13:
                names, pos, vel, eff = measurement(k).to_arrays()
                if bad == "names":
                    names = [*names[:-1], "wrong"]
                elif bad == "nan":
                    vel = list(vel)
                    vel[3] = float("nan")
                else:
                    eff = list(eff)[:-1]
                bag.write("/empact/measurement", _raw_joint_state(k * MS, names, pos, vel, eff), k * MS)
            else:
                bag.write_message("/empact/measurement", measurement(k))
    with pytest.raises(BagError, match=rf"/empact/measurement: message #13 \(stamp 13000000 ns\): {expected}"):
        read_bag(tmp_path / "bag")


def test_bad_flag_value_in_signal_group(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/references")
        for k in range(5):
            names, pos, vel, eff = references(k).to_arrays()
            if k == 4:
                pos = list(pos)
                pos[names.index("tc_locked")] = 0.5
            bag.write("/empact/references", _raw_joint_state(k * MS, names, pos, vel, eff), k * MS)
    with pytest.raises(BagError, match=r"message #4 .*References\.tc_locked = 0\.5: must be 0 or 1"):
        read_bag(tmp_path / "bag")


def test_writer_refuses_existing_directory_and_unknown_topic(tmp_path: Path) -> None:
    _write_sample_bag(tmp_path / "bag")
    with pytest.raises(BagError, match="exists already"), BagWriter(tmp_path / "bag"):
        pass
    with BagWriter(tmp_path / "b2") as bag, pytest.raises(BagError, match="was not added"):
        bag.write("/empact/measurement", b"", 0)
    shutil.rmtree(tmp_path / "b2")


def test_stats_report_messages_and_bytes(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag", chunk_bytes=4096) as bag:
        bag.add_topic("/empact/measurement")
        for k in range(100):
            bag.write_message("/empact/measurement", measurement(k))
        mid = bag.stats()
    final = bag.stats()
    size = len(serialize(measurement(0)))
    assert final.messages == {"/empact/measurement": 100}
    assert final.payload_bytes == {"/empact/measurement": 100 * size}
    assert final.chunks >= 100 * size // 4096
    assert mid.chunks == final.chunks - 1 or mid.chunks == final.chunks
    assert final.file_bytes == mcap_path(tmp_path / "bag").stat().st_size
    assert "/empact/measurement: 100 messages" in final.summary()


def test_batched_decoding_keeps_order_and_global_message_index(tmp_path: Path,
                                                               monkeypatch: pytest.MonkeyPatch) -> None:
    import empact_ws.bag as bagmod

    monkeypatch.setattr(bagmod, "_BATCH", 7)
    _write_sample_bag(tmp_path / "bag")
    log = read_bag(tmp_path / "bag")
    np.testing.assert_array_equal(log["/empact/measurement"]["stamp_ns"], np.arange(N) * MS)
    assert log["/empact/measurement"]["omega_s"][123] == measurement(123).omega_s
    assert list(log["/diagnostics"]["message"]) == ["start", "integrator-on", "integrator-on"]
    with BagWriter(tmp_path / "bad") as bag:
        bag.add_topic("/empact/measurement")
        for k in range(30):
            names, pos, vel, eff = measurement(k).to_arrays()
            if k == 23:
                pos = list(pos)
                pos[names.index("load_motor")] = float("inf")
            bag.write("/empact/measurement", _raw_joint_state(k * MS, names, pos, vel, eff), k * MS)
    with pytest.raises(BagError, match=r"message #23 \(stamp 23000000 ns\): Measurement\.load_motor\.position"):
        read_bag(tmp_path / "bad")


def test_write_runlog_round_trip(tmp_path: Path) -> None:
    from empact_ws.bag import write_runlog

    _write_sample_bag(tmp_path / "bag")
    log = read_bag(tmp_path / "bag")
    stats = write_runlog(tmp_path / "copy", log, custom_data={"empact.config": "rig-p2"})
    assert stats.messages["/empact/measurement"] == N
    again = read_bag(tmp_path / "copy")
    assert set(again) == set(log)
    for topic, cols in log.items():
        for name, values in cols.items():
            if values.dtype == object:
                assert list(again[topic][name]) == list(values)
            else:
                np.testing.assert_array_equal(again[topic][name], values)
    # messages interleaved in stamp order, measurement first at equal stamps
    with mcap_path(tmp_path / "copy").open("rb") as f:
        order = [(m.log_time, c.topic) for _s, c, m in make_reader(f).iter_messages(log_time_order=False)]
    assert order[:2] == [(0, "/empact/measurement"), (0, "/empact/ground_truth")]
    assert [t for t, _ in order] == sorted(t for t, _ in order)
    with pytest.raises(BagError, match=r"RunLog topics \['/nope'\] are not topics of the graph"):
        write_runlog(tmp_path / "bad", {"/nope": {"stamp_ns": np.zeros(1, dtype=np.int64)}})


def test_direct_joint_state_cdr_equals_the_generic_serializers() -> None:
    """cdr.encode_joint_state (the fast path of bag.serialize) gives rosbags' bytes, and rclpy reads them back
    (rclpy's own bytes differ only in padding it leaves uninitialized)."""
    from hypothesis import given, settings
    from hypothesis import strategies as st
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from empact_msgs_py.cdr import encode_joint_state as joint_state_cdr
    from empact_msgs_py.ros import stamp_to_ns
    from empact_ws.bag import TYPESTORE

    floats = st.lists(st.floats(allow_nan=False, width=64), max_size=8)

    @settings(max_examples=80, deadline=None)
    @given(st.integers(0, 2**31 * 10**9 - 1), st.lists(st.text(max_size=9), max_size=6), floats, floats, floats)
    def check(stamp: int, names: list[str], pos: list[float], vel: list[float], eff: list[float]) -> None:
        names = [n.replace("\x00", "") for n in names]
        sec, nanosec = divmod(stamp, 10**9)
        t = TYPESTORE.types
        generic = t["sensor_msgs/msg/JointState"](
            header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                            frame_id=""),
            name=names, position=np.asarray(pos, float), velocity=np.asarray(vel, float),
            effort=np.asarray(eff, float))
        direct = joint_state_cdr(stamp, names, pos, vel, eff)
        assert direct == bytes(TYPESTORE.serialize_cdr(generic, "sensor_msgs/msg/JointState"))
        back = deserialize_message(direct, JointState)
        assert (stamp_to_ns(back.header.stamp), list(back.name), list(back.position), list(back.velocity),
                list(back.effort)) == (stamp, names, pos, vel, eff)

    check()


# -- what a read reports about a bag that lacks what is needed ---------------------------------------


def test_a_contract_topic_of_another_type_is_named_with_both_types(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/measurement", "std_msgs/msg/String")
        bag.add_topic("/empact/references")
        msg = TS.types["std_msgs/msg/String"](data="hello")
        bag.write("/empact/measurement", bytes(TS.serialize_cdr(msg, "std_msgs/msg/String")), 0)
        bag.write_message("/empact/references", references(0))
    with pytest.raises(BagError, match=r"needed topic /empact/measurement has type std_msgs/msg/String, not the "
                                       r"contract's sensor_msgs/msg/JointState") as err:
        read_bag(tmp_path / "bag", require=["/empact/measurement"])
    assert "missing" not in str(err.value)


def test_a_bag_with_topics_but_no_messages_says_so(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/measurement")
        bag.add_topic("/empact/references")
    with pytest.raises(BagError, match=r"needed topic /empact/measurement has no messages: the bag has 2 topics "
                                       r"but no messages") as err:
        read_bag(tmp_path / "bag", require=["/empact/measurement"])
    assert "present: none" not in str(err.value)
    assert bag_info(tmp_path / "bag").topics == {"/empact/measurement": ("sensor_msgs/msg/JointState", 0),
                                                 "/empact/references": ("sensor_msgs/msg/JointState", 0)}
    assert read_bag(tmp_path / "bag") == {}


def test_a_needed_topic_without_messages_among_others_with_messages(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "bag") as bag:
        bag.add_topic("/empact/measurement")
        bag.add_topic("/empact/references")
        bag.write_message("/empact/references", references(0))
    with pytest.raises(BagError, match=r"needed topic /empact/measurement has no messages \(contract topics with "
                                       r"messages: /empact/references\)"):
        read_bag(tmp_path / "bag", require=["/empact/measurement"])


@pytest.mark.parametrize("content", [b"\xff\xfe\x00\x01binary\x80\x81", b"rosbag2_bagfile_information: [unclosed",
                                     b"just a string", b"rosbag2_bagfile_information:\n  version: nine\n"])
def test_a_bad_metadata_yaml_is_blamed_on_metadata_yaml(tmp_path: Path, content: bytes) -> None:
    _write_sample_bag(tmp_path / "bag")
    meta = tmp_path / "bag" / "metadata.yaml"
    meta.write_bytes(content)
    for call in (read_bag, bag_info):
        with pytest.raises(BagError, match=rf"bag {meta}: ") as err:
            call(tmp_path / "bag")
        assert ".mcap" not in str(err.value)
