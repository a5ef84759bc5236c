"""Bags that detect their own corruption: CRCs written and checked, a damaged chunk named, recovery around it.

Every bag is written to ``tmp_path`` and read back with the project's reader, with rosbags' AnyReader and
with the ``mcap`` library validating every CRC.
"""

from __future__ import annotations

import random
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Chunk, DataEnd, Footer, Header, Metadata
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader
from test_ws_bag_samples import MS, command, measurement

from empact_ws.bag import CUSTOM_DATA_RECORD, BagWriter, bag_info, mcap_path, read_bag, recover
from empact_ws.errors import BagError

PROVENANCE = {"empact.config": "rig-p1", "empact.scenario": "shift-rig", "empact.case": "up", "empact.seed": "7"}
N = 600


def _bag(path: Path, *, chunk_bytes: int = 8 * 1024, compression: str = "zstd", n: int = N) -> Path:
    with BagWriter(path, chunk_bytes=chunk_bytes, compression=compression, custom_data=PROVENANCE) as bag:
        bag.add_topic("/empact/measurement")
        bag.add_topic("/empact/ratio_controller/command")
        for k in range(n):
            bag.write_message("/empact/measurement", measurement(k))
            bag.write_message("/empact/ratio_controller/command", command(k, 0.5 * k))
    return path


def _records(file: Path) -> list[Any]:
    with file.open("rb") as f:
        return list(StreamReader(f, emit_chunks=True, validate_crcs=True).records)


def _chunks(file: Path) -> list[tuple[int, int, Chunk]]:
    """``(offset of the chunk's data inside the file, its length, the chunk)`` of every chunk, in file order."""
    with file.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        out = []
        for ci in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            f.seek(ci.chunk_start_offset)
            head = f.read(9 + 8 + 8 + 8 + 4 + 4)
            (n_comp,) = struct.unpack_from("<I", head, 9 + 28)
            data_at = ci.chunk_start_offset + 9 + 28 + 4 + n_comp + 8
            f.seek(ci.chunk_start_offset + 9)
            from mcap.data_stream import ReadDataStream

            chunk = Chunk.read(ReadDataStream(f))
            out.append((data_at, len(chunk.data), chunk))
        return out


# -- what is written ---------------------------------------------------------------------------------


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_every_crc_is_written_and_valid(tmp_path: Path, compression: str) -> None:
    file = mcap_path(_bag(tmp_path / "bag", compression=compression))
    records = _records(file)  # validate_crcs: chunk CRCs and the data-section CRC are checked on the way
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert len(chunks) > 3
    assert all(c.uncompressed_crc != 0 for c in chunks)
    assert {c.compression for c in chunks} == {"zstd" if compression == "zstd" else ""}
    (data_end,) = [r for r in records if isinstance(r, DataEnd)]
    assert data_end.data_section_crc != 0
    (footer,) = [r for r in records if isinstance(r, Footer)]
    raw = file.read_bytes()
    footer_at = len(raw) - 8 - 29
    assert footer.summary_crc != 0
    assert footer.summary_crc == zlib.crc32(raw[footer.summary_start:footer_at + 1 + 8 + 8 + 8])
    assert data_end.data_section_crc == zlib.crc32(raw[:raw.rindex(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00", 0,
                                                                  footer.summary_start)])


def test_layout_is_what_rosbag2_and_rosbags_expect(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    assert file == bag / "bag.mcap"
    records = _records(file)
    header = records[0]
    assert isinstance(header, Header)
    assert header.profile == "ros2"
    with file.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert summary.schemas[channel.schema_id].encoding == "ros2msg"
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["reliability"] == "reliable"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["ros_distro"] == "jazzy"
    assert meta["version"] == 9
    assert meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag.mcap"]
    assert meta["message_count"] == 2 * N
    assert meta["custom_data"] == PROVENANCE
    assert meta["compression_format"] == ""
    assert meta["compression_mode"] == ""
    topics = {t["topic_metadata"]["name"]: t for t in meta["topics_with_message_count"]}
    assert topics["/empact/measurement"]["message_count"] == N
    assert topics["/empact/measurement"]["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    assert meta["starting_time"]["nanoseconds_since_epoch"] == 0
    assert meta["duration"]["nanoseconds"] == (N - 1) * MS


def test_independent_readers_accept_the_bag(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    with file.open("rb") as f:
        seeking = [(c.topic, m.log_time, m.data) for _s, c, m in make_reader(f, validate_crcs=True).iter_messages()]
    with file.open("rb") as f:
        linear = [(c.topic, m.log_time, m.data)
                  for _s, c, m in NonSeekingReader(f, validate_crcs=True).iter_messages(log_time_order=False)]
    with AnyReader([bag]) as reader:
        assert reader.message_count == 2 * N
        by_rosbags = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    assert len(seeking) == 2 * N
    assert sorted(seeking) == sorted(linear) == sorted(by_rosbags)
    log = read_bag(bag)
    np.testing.assert_array_equal(log["/empact/measurement"]["stamp_ns"], np.arange(N) * MS)
    np.testing.assert_array_equal(log["/empact/ratio_controller/command"]["T"], 0.5 * np.arange(N))


def test_messages_are_numbered_per_channel(tmp_path: Path) -> None:
    with mcap_path(_bag(tmp_path / "bag")).open("rb") as f:
        seqs: dict[str, list[int]] = {}
        for _s, channel, message in make_reader(f).iter_messages(log_time_order=False):
            seqs.setdefault(channel.topic, []).append(message.sequence)
    assert seqs == {"/empact/measurement": list(range(1, N + 1)),
                    "/empact/ratio_controller/command": list(range(1, N + 1))}


def test_custom_data_is_a_metadata_record_right_after_the_header(tmp_path: Path) -> None:
    file = mcap_path(_bag(tmp_path / "bag"))
    records = _records(file)
    assert isinstance(records[1], Metadata)
    assert records[1].name == CUSTOM_DATA_RECORD
    assert records[1].metadata == PROVENANCE
    # a writer killed after its first chunk leaves it in the file
    cut = tmp_path / "cut"
    cut.mkdir()
    first_chunk_end = _chunks(file)[0][0] + _chunks(file)[0][1]
    (cut / "cut.mcap").write_bytes(file.read_bytes()[:first_chunk_end + 100])
    report = recover(cut)
    assert report.custom_data == PROVENANCE
    assert bag_info(cut).custom_data == PROVENANCE


# -- corruption is detected and named ----------------------------------------------------------------


def test_a_flipped_byte_in_chunk_data_is_one_clear_error(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    chunks = _chunks(file)
    assert len(chunks) >= 5
    at, length, chunk = chunks[2]
    data = bytearray(file.read_bytes())
    data[at + length // 2] ^= 0x10
    file.write_bytes(bytes(data))
    with pytest.raises(BagError) as err:
        read_bag(bag)
    text = str(err.value)
    assert str(file) in text
    assert "chunk 3 of" in text
    assert "corrupt" in text
    assert "/empact/measurement" in text
    assert "/empact/ratio_controller/command" in text
    t0, t1 = chunk.message_start_time * 1e-9, chunk.message_end_time * 1e-9
    assert f"{t0:.6f} s" in text
    assert f"{t1:.6f} s" in text
    assert "--recover" in text
    assert "\n" not in text


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_no_single_bit_flip_in_chunk_data_goes_unnoticed(tmp_path: Path, compression: str) -> None:
    bag = _bag(tmp_path / "bag", compression=compression, n=200)
    file = mcap_path(bag)
    clean = file.read_bytes()
    chunks = _chunks(file)
    rng = random.Random(20)
    for _trial in range(30):
        at, length, _chunk = chunks[rng.randrange(len(chunks))]
        bit = rng.randrange(length * 8)
        data = bytearray(clean)
        data[at + bit // 8] ^= 1 << (bit % 8)
        file.write_bytes(bytes(data))
        with pytest.raises(BagError, match=rf"bag {file}: chunk \d+ of \d+ .*corrupt"):
            read_bag(bag)


def test_a_flipped_bit_in_a_torque_value_fails_analyze(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The issue's case: one bit of one T_d value in an uncompressed chunk used to give altered figures, exit 0."""
    from empact_ws.testing import cli_fails

    bag = _bag(tmp_path / "bag", compression="none")
    file = mcap_path(bag)
    data = bytearray(file.read_bytes())
    value = struct.pack("<d", measurement(321).T_d)
    at = data.index(value)
    data[at + 3] ^= 0x01
    file.write_bytes(bytes(data))
    cli_fails(["analyze", str(bag), "--json"], capsys, str(file), "corrupt", "/empact/measurement")


def test_recover_keeps_every_chunk_but_the_damaged_one(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    chunks = _chunks(file)
    at, _length, chunk = chunks[3]
    data = bytearray(file.read_bytes())
    data[at + 10:at + 20] = bytes(10)
    file.write_bytes(bytes(data))
    lost = {k for k in range(N) if chunk.message_start_time <= k * MS <= chunk.message_end_time}
    report = recover(bag)
    assert len(report.lost) == 1
    assert "chunk 4" in report.lost[0]
    assert "/empact/measurement" in report.lost[0]
    assert report.custom_data == PROVENANCE
    assert (bag / "bag.mcap.damaged").read_bytes() == bytes(data)
    log = read_bag(bag)
    kept = log["/empact/measurement"]["stamp_ns"] // MS
    assert set(kept.tolist()) == set(range(N)) - lost
    assert 0 < len(lost) < N // 2
    assert bag_info(bag).custom_data == PROVENANCE
    with AnyReader([bag]) as reader:
        assert reader.message_count == report.total_messages
    with mcap_path(bag).open("rb") as f:
        assert sum(1 for _ in make_reader(f, validate_crcs=True).iter_messages()) == report.total_messages
    # the recovered bag keeps the original sequence numbers: the gap shows what was lost
    with mcap_path(bag).open("rb") as f:
        seqs = [m.sequence for _s, c, m in make_reader(f).iter_messages(log_time_order=False)
                if c.topic == "/empact/measurement"]
    assert seqs == [k + 1 for k in sorted(set(range(N)) - lost)]


def test_cli_recover_salvages_a_corrupt_bag_and_reads_its_provenance(tmp_path: Path,
                                                                      capsys: pytest.CaptureFixture[str]) -> None:
    from empact_ws.cli import main

    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    at, length, _chunk = _chunks(file)[1]
    data = bytearray(file.read_bytes())
    data[at + length - 5] ^= 0xFF
    file.write_bytes(bytes(data))
    (bag / "metadata.yaml").unlink()
    assert main(["analyze", str(bag), "--json", "--recover"]) == 0
    captured = capsys.readouterr()
    assert "recovered" in captured.err
    assert "chunk 2" in captured.err
    import json

    assert json.loads(captured.out)["config"] == "rig-p1"


def test_recover_leaves_an_intact_bag_alone(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    before = file.read_bytes()
    meta = (bag / "metadata.yaml").read_text()
    report = recover(bag)
    assert report.intact
    assert report.total_messages == 2 * N
    assert not (bag / "bag.mcap.damaged").exists()
    assert file.read_bytes() == before
    assert (bag / "metadata.yaml").read_text() == meta
    # an intact .mcap whose metadata.yaml was lost: only metadata.yaml is rebuilt
    (bag / "metadata.yaml").unlink()
    report = recover(bag)
    assert report.intact
    assert file.read_bytes() == before
    assert not (bag / "bag.mcap.damaged").exists()
    assert yaml.safe_load((bag / "metadata.yaml").read_text()) == yaml.safe_load(meta)


def test_recover_of_a_killed_bag_keeps_config_scenario_case_and_seed(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    (bag / "metadata.yaml").unlink()
    file.write_bytes(file.read_bytes()[: file.stat().st_size * 2 // 3])
    report = recover(bag)
    assert not report.intact
    assert report.custom_data == PROVENANCE
    assert bag_info(bag).custom_data == PROVENANCE
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["custom_data"] == PROVENANCE
    assert meta["ros_distro"] == "jazzy"


def test_a_corrupt_summary_is_named_and_recoverable(tmp_path: Path) -> None:
    bag = _bag(tmp_path / "bag")
    file = mcap_path(bag)
    with file.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
    raw = bytearray(file.read_bytes())
    (footer,) = [r for r in _records(file) if isinstance(r, Footer)]
    raw[footer.summary_start + 40] ^= 0x04
    file.write_bytes(bytes(raw))
    with pytest.raises(BagError, match=rf"bag {file}: .*summary.*CRC"):
        read_bag(bag)
    report = recover(bag)
    assert report.total_messages == 2 * N
    assert report.lost == ()
    assert read_bag(bag)["/empact/measurement"]["stamp_ns"].size == N
