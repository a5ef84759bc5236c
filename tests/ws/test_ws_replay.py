"""``empact replay``: the bag source, re-runs reproducing a recording, playback over DDS, bad input."""

from __future__ import annotations

import shutil
import threading
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from empact_msgs_py.types import Measurement
from empact_plant.params import load_params
from empact_ws.bag import bag_info, mcap_path, read_bag, write_runlog
from empact_ws.cli import main
from empact_ws.errors import BagError, ConfigError
from empact_ws.run.batch import run_case
from empact_ws.run.replay import play, rerun
from empact_ws.scenario import load_scenario
from empact_ws.scenario.bagsource import BagSource
from empact_ws.testing import cli_fails as _fails

SOURCE_TOPICS = ("/empact/references", "/empact/motor_command", "/empact/tc_command", "/empact/disturbance",
                 "/empact/driver")


def _recording(path: Path, scenario: str, duration_s: float, case_index: int = 0, **custom: str) -> Path:
    """A bag of a batch run (message for message what the graph records, see test_ros_graph)."""
    scen = load_scenario(scenario)
    case = dict(scen["cases"][case_index], duration_s=duration_s)
    log, _ = run_case(load_params(scen["config"]), case, seed=int(scen.get("seed") or 0), progress=False)
    data = {"empact.config": str(scen["config"]), "empact.scenario": scenario, "empact.case": case["name"]}
    data.update(custom)
    write_runlog(path, log, custom_data=data)
    return path


@pytest.fixture(scope="module")
def ftp_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _recording(tmp_path_factory.mktemp("ftp") / "ftp", "ftp72", 0.6)


@pytest.fixture(scope="module")
def rig_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    # r_g = 1 (T_ICE ≈ 33 N·m): K3 regulates the slip, so new K3 gains change the loop
    return _recording(tmp_path_factory.mktemp("rig") / "rig", "disturbance", 0.3, case_index=1)


def _same(a: dict[str, Any], b: dict[str, Any], topics: Any = None) -> None:
    for topic in topics or sorted(set(a) - {"/diagnostics"}):
        assert topic in b, topic
        assert set(a[topic]) == set(b[topic]), topic
        for name, values in a[topic].items():
            np.testing.assert_array_equal(values, b[topic][name], err_msg=f"{topic}.{name}")


def test_bag_source_answers_the_recorded_outputs_at_their_stamps(ftp_bag: Path) -> None:
    log = read_bag(ftp_bag)
    src = BagSource.from_bag(ftp_bag)
    assert src.rate_hz == 100.0  # strategy + driver of the drive cycle
    assert src.samples == 600
    assert src.duration == pytest.approx(0.6)
    zero = {f.name: 0.0 for f in fields(Measurement) if f.name != "stamp_ns"}
    out = src.update(Measurement(stamp_ns=50_000_000, **zero), None)
    i = int(np.flatnonzero(log["/empact/references"]["stamp_ns"] == 50_000_000)[0])
    assert out.references is not None
    assert out.references.stamp_ns == 50_000_000
    assert out.references.nu_ref == log["/empact/references"]["nu_ref"][i]
    assert out.motor is not None
    assert log["/empact/motor_command"]["T_S1"][i] == out.motor.T_S1
    assert out.driver is not None
    assert out.driver.v_ref == log["/empact/driver"]["v_ref"][i]
    between = src.update(Measurement(stamp_ns=53_000_000, **zero), None)  # not a recorded source sample
    assert between.references is None
    assert between.motor is None
    assert not src.done(599_000_000)
    assert src.done(600_000_000)


@pytest.mark.parametrize("which", ["ftp", "rig"])
def test_batch_rerun_with_unchanged_controllers_reproduces_the_recording(which: str, ftp_bag: Path, rig_bag: Path,
                                                                         tmp_path: Path) -> None:
    bag = ftp_bag if which == "ftp" else rig_bag
    res = rerun(bag, out=tmp_path / "re", batch=True, progress=False)
    original, again = read_bag(bag), read_bag(tmp_path / "re")
    assert sorted(original) == sorted(again)
    _same(original, again)  # every message of every topic, bit for bit
    assert res.samples == len(original["/empact/measurement"]["stamp_ns"])
    custom = bag_info(tmp_path / "re").custom_data
    assert custom["empact.rerun_of"] == str(bag)
    assert custom["empact.scenario"] == res.scenario


def test_rerun_with_new_controller_parameters_keeps_the_inputs_and_changes_the_loop(rig_bag: Path) -> None:
    res = rerun(rig_bag, controller={"k1_gain": 0.5 * 0.1763, "k3_gain": 2.0 * 71.14}, batch=True, progress=False)
    assert res.log is not None
    original = read_bag(rig_bag)
    _same(original, res.log, topics=SOURCE_TOPICS[:4])  # the recorded inputs, replayed as they were
    k3 = "/empact/slip_controller/command"
    assert not np.array_equal(original[k3]["T"], res.log[k3]["T"])  # a different K3 answers differently
    # the plant answers the new clamping (the run starts settled, with no ratio error for K1 to act on)
    dm = np.abs(original["/empact/measurement"]["theta_ms"] - res.log["/empact/measurement"]["theta_ms"])
    assert dm[0] == 0.0
    assert dm.max() > 0.0


def test_rerun_cli_batch_prints_json_and_records(rig_bag: Path, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    params = tmp_path / "k.yaml"
    params.write_text("/**:\n  ros__parameters:\n    k3_gain: 80.0\n")
    out = tmp_path / "cli"
    code = main(["replay", str(rig_bag), "--rerun", "--batch", "--bag", str(out), "--controller-params", str(params),
                 "--json", "--no-progress"])
    assert code == 0
    import json

    figures = json.loads(capsys.readouterr().out)
    assert figures["controller"] == {"k3_gain": 80.0}
    assert figures["samples"] == 300
    assert figures["mode"] == "batch"
    assert bag_info(out).topics["/empact/measurement"][1] == 300


# -- bad input: one line, exit 2, no traceback -----------------------------------------------------


def test_a_missing_bag_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = str(tmp_path / "nope")
    _fails(["replay", missing, "--rerun", "--batch"], capsys, missing, "no such file")
    _fails(["replay", missing, "--lockstep"], capsys, missing, "no such file")


def test_a_corrupt_or_truncated_bag_is_one_line(rig_bag: Path, tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    corrupt = tmp_path / "corrupt"
    shutil.copytree(rig_bag, corrupt)
    mcap_path(corrupt).write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 40)
    _fails(["replay", str(corrupt), "--rerun", "--batch"], capsys, str(corrupt))
    truncated = tmp_path / "truncated"
    shutil.copytree(rig_bag, truncated)
    data = mcap_path(truncated).read_bytes()
    mcap_path(truncated).write_bytes(data[: len(data) // 2])
    _fails(["replay", str(truncated), "--rerun", "--batch"], capsys, str(truncated), "truncated")
    _fails(["replay", str(truncated), "--lockstep"], capsys, str(truncated), "truncated")


def test_a_bag_without_the_source_topics_cannot_be_rerun(rig_bag: Path, tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    log = read_bag(rig_bag)
    partial = {t: log[t] for t in ("/empact/measurement", "/empact/ground_truth", "/empact/references")}
    write_runlog(tmp_path / "partial", partial, custom_data=bag_info(rig_bag).custom_data)
    _fails(["replay", str(tmp_path / "partial"), "--rerun", "--batch"], capsys, "/empact/motor_command",
           "missing", str(tmp_path / "partial"))
    with pytest.raises(BagError, match="needed topic /empact/motor_command"):
        BagSource.from_bag(tmp_path / "partial")


def test_a_bag_that_names_no_scenario_asks_for_one(rig_bag: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    write_runlog(tmp_path / "anon", read_bag(rig_bag))
    _fails(["replay", str(tmp_path / "anon"), "--rerun", "--batch"], capsys, "empact.scenario", "--scenario")
    # ... and given one, it re-runs that scenario's case from the recording
    res = rerun(tmp_path / "anon", scenario="disturbance", case="r_g-1.0", batch=True, progress=False)
    assert res.log is not None
    _same(read_bag(rig_bag), res.log)


def test_bad_options_are_one_line(rig_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = str(rig_bag)
    _fails(["replay", bag, "--topics", "/empact/nope"], capsys, "/empact/nope", "not a topic of bag")
    _fails(["replay", bag, "--remap", "/empact/measurement=/x"], capsys, "FROM:=TO")
    _fails(["replay", bag, "--topics", "/empact/measurement", "--remap", "/empact/references:=/x"], capsys,
           "/empact/references")
    _fails(["replay", bag, "--rate", "0"], capsys, "--rate")
    _fails(["replay", bag, "--rerun", "--topics", "/empact/measurement"], capsys, "--rerun")
    _fails(["replay", bag, "--batch"], capsys, "--rerun only")
    bad = tmp_path / "bad.yaml"
    bad.write_text("k9_gain: 1.0\n")
    _fails(["replay", bag, "--rerun", "--batch", "--controller-params", str(bad)], capsys, "k9_gain")
    _fails(["replay", bag, "--rerun", "--batch", "--controller-params", str(tmp_path / "none.yaml")], capsys,
           "no such file")
    with pytest.raises(ConfigError, match="--rate"):
        play(rig_bag, rate=float("nan"))


# -- over DDS ---------------------------------------------------------------------------------------


def _raw_messages(bag: Path, topics: tuple[str, ...]) -> dict[str, list[bytes]]:
    from rosbags.highlevel import AnyReader

    from empact_ws.bag import TYPESTORE

    out: dict[str, list[bytes]] = {t: [] for t in topics}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        conns = [c for c in reader.connections if c.topic in topics]
        for conn, _t, raw in reader.messages(connections=conns):
            out[conn.topic].append(bytes(raw))
    return out


@pytest.mark.ros
def test_play_republishes_every_selected_message_in_order(rig_bag: Path, ros_domain: int, ros_context: Any,
                                                         ros_executor: Any) -> None:
    import rclpy
    from sensor_msgs.msg import JointState

    from empact_msgs_py import ros
    from empact_msgs_py.topics import QosKind
    from empact_ws.testing import spin_until

    selected = ("/empact/measurement", "/empact/references")
    expected = _raw_messages(rig_bag, selected)
    got: dict[str, list[bytes]] = {"/rig/measurement": [], "/empact/references": []}
    node = rclpy.create_node("replay_probe", context=ros_context)
    for name, into in got.items():
        node.create_subscription(JointState, name, into.append, ros.qos_profile(QosKind.STREAM), raw=True)
    unselected: list[bytes] = []
    node.create_subscription(JointState, "/empact/ground_truth", unselected.append, ros.qos_profile(QosKind.STREAM),
                             raw=True)
    ros_executor.add_node(node)
    result: dict[str, Any] = {}

    def player() -> None:
        try:
            result["r"] = play(rig_bag, topics=list(selected), remap={"/empact/measurement": "/rig/measurement"},
                               lockstep=True, domain_id=ros_domain, wait_for_subscribers_s=10.0)
        except Exception as exc:  # reported by the main thread
            result["error"] = exc

    thread = threading.Thread(target=player)
    thread.start()
    total = sum(len(v) for v in expected.values())
    spin_until(ros_executor, lambda: sum(len(v) for v in got.values()) >= total or "error" in result, timeout_s=30.0,
               what=f"{total} replayed messages", seen=lambda: {k: len(v) for k, v in got.items()})
    thread.join(timeout=10.0)
    assert "error" not in result, result.get("error")
    assert got["/rig/measurement"] == expected["/empact/measurement"]  # every message, raw bytes, in order
    assert got["/empact/references"] == expected["/empact/references"]
    assert unselected == []
    assert result["r"].published == {"/rig/measurement": 300, "/empact/references": 300}


@pytest.mark.ros
def test_play_paces_at_the_rate_times_the_recorded_rate(rig_bag: Path, ros_domain: int) -> None:
    result = play(rig_bag, topics=["/empact/tc_command"], rate=2.0, domain_id=ros_domain)
    assert result.span_s == pytest.approx(0.299)
    assert result.published == {"/empact/tc_command": 300}
    assert result.span_s / 2.0 <= result.wall_s < result.span_s / 2.0 + 1.5  # at 2x: >= 0.15 s wall


@pytest.mark.ros
def test_graph_rerun_reproduces_a_graph_run(tmp_path: Path, ros_domain: int) -> None:
    from empact_ws.run.graph import GraphOptions, run_graph

    original = tmp_path / "orig"
    run_graph(GraphOptions(scenario="ftp72", bag=original, duration_s=0.3, seed=2, progress=False,
                           domain_id=ros_domain))
    assert bag_info(original).custom_data["empact.seed"] == "2"  # the rerun takes the recorded seed
    res = rerun(original, out=tmp_path / "again", progress=False, domain_id=ros_domain)
    assert res.seed == 2
    assert res.samples == 300
    _same(read_bag(original), read_bag(tmp_path / "again"))
    # new controller parameters reach the graph's controller nodes as they reach the batch loop
    detuned = {"k3_gain": 2.0 * 71.14}
    rerun(original, out=tmp_path / "graph", controller=detuned, progress=False, domain_id=ros_domain)
    batch = rerun(original, controller=detuned, batch=True, progress=False)
    assert batch.log is not None
    graph = read_bag(tmp_path / "graph")
    _same(batch.log, graph)
    k3 = "/empact/slip_controller/command"
    assert not np.array_equal(graph[k3]["T"], read_bag(original)[k3]["T"])


@pytest.mark.ros
def test_ctrl_c_stops_playback_cleanly(rig_bag: Path, ros_domain: int) -> None:
    import os
    import select
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen([sys.executable, "-m", "empact_ws.cli", "replay", str(rig_bag), "--rate", "0.02",
                             "--domain", str(ros_domain)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stderr is not None
    seen = b""
    deadline = time.monotonic() + 30.0
    while b"replay rig" not in seen:  # the progress bar: playing (15 s of wall time at 0.02x)
        assert time.monotonic() < deadline, seen
        if select.select([proc.stderr], [], [], 0.1)[0]:
            seen += os.read(proc.stderr.fileno(), 4096)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=20)
    text = (seen + err).decode()
    assert proc.returncode == 130, text
    assert "interrupted after" in text
    assert "Traceback" not in text


def test_rerun_refuses_to_overwrite_a_bag(rig_bag: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fails(["replay", str(rig_bag), "--rerun", "--batch", "--bag", str(rig_bag)], capsys, "already exists")


def test_a_bag_without_messages_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from empact_ws.bag import BagWriter

    with BagWriter(tmp_path / "empty") as bag:
        bag.add_topic("/empact/measurement")
        bag.add_topic("/empact/references")
    err = _fails(["replay", str(tmp_path / "empty")], capsys, str(tmp_path / "empty"), "2 topics but no messages")
    assert "e+09" not in err
    assert "published" not in err
    _fails(["replay", str(tmp_path / "empty"), "--lockstep"], capsys, "no messages")


@pytest.mark.ros
def test_playing_a_bag_with_a_corrupt_chunk_names_the_chunk(rig_bag: Path, tmp_path: Path, ros_domain: int,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    from mcap.reader import make_reader

    corrupt = tmp_path / "corrupt"
    shutil.copytree(rig_bag, corrupt)
    file = mcap_path(corrupt)
    with file.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    chunk = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[1]
    data = bytearray(file.read_bytes())
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0x20
    file.write_bytes(bytes(data))
    _fails(["replay", str(corrupt), "--lockstep", "--no-progress", "--domain", str(ros_domain)], capsys, str(file),
           "chunk 2 of", "is corrupt", "/empact/measurement", "--recover")
