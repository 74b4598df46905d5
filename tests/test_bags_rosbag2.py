"""Bags written by rosbag2 itself (Humble, Iron, Jazzy: metadata versions 4-9) are read,
decoded, verified, inspected and replayed.

Two kinds of input: real bags from rosbag2's test resources (``tests/data/rosbag2``, see its
README for provenance), and bags built here with the ``mcap`` writer in exactly the layout a
rosbag2 version wrote, for the cases no real bag covers (split bags, missing definitions,
service events of Iron and of Jazzy, a not-installed type, empty types). rosbag2 sources cited
are at https://github.com/ros2/rosbag2, branches humble d256a5ba, iron a269cd41, jazzy
64717ee8.
"""

from __future__ import annotations

import shutil
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ros_node

from arm_rostools.bags import BagReader, verify, yamlfmt
from arm_rostools.bags import metadata as meta_mod
from arm_rostools.bags import qos as qos_mod
from arm_rostools.bags.errors import BagCorruptError, BagDecodeError
from arm_rostools.bags.schema import SEPARATOR, message_definition
from arm_rostools.msgtypes import is_installed
from arm_rostools.ros_env import DomainLease, ros_environment

DATA = Path(__file__).resolve().parent / "data" / "rosbag2"
TALKER = DATA / "humble" / "talker"
REWRITER_A = DATA / "humble" / "rewriter_a"
SEEK = DATA / "humble" / "test_bag_for_seek"
CDR_TEST = DATA / "iron" / "cdr_test"
SERVICES = DATA / "jazzy" / "bag_with_topics_and_service_events"
ONLY_SERVICES = DATA / "jazzy" / "bare" / "only_services.mcap"
ARM = Path(sys.executable).parent / "arm"
T0 = 1_700_000_000_000_000_000


def _arm(*args: str, env=None, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run([str(ARM), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env)


def _decoded(bag: BagReader, topic: str) -> list:
    return [bag.decode(m) for m in bag.messages([topic])]


# =========================================================================== real rosbag2 bags

def test_the_fixtures_are_not_installed_types():
    # The point of most fixtures: their types are decoded from the bag's schemas.
    for name in ("test_msgs/msg/BasicTypes", "test_msgs/msg/Empty", "test_msgs/msg/Arrays",
                 "test_msgs/srv/BasicTypes_Event", "example_interfaces/srv/AddTwoInts_Event"):
        assert not is_installed(name), name


def test_v4_talker_reads_decodes_and_verifies_with_notes_only():
    bag = BagReader(TALKER)
    assert bag.metadata.version == 4
    assert [(t.name, t.type, t.count) for t in bag.topics] == [
        ("/topic", "std_msgs/msg/String", 10), ("/rosout", "rcl_interfaces/msg/Log", 10),
        ("/parameter_events", "rcl_interfaces/msg/ParameterEvent", 0)]
    assert bag.message_count == 20 and bag.ros_distro == ""
    # rosbag2_py/test/test_sequential_reader.py: 'Hello, world! {n}'
    assert [m.data for m in _decoded(bag, "/topic")] == [f"Hello, world! {n}" for n in range(10)]
    logs = _decoded(bag, "/rosout")
    assert [m.msg for m in logs] == [f"Publishing: 'Hello, world! {n}'" for n in range(10)]
    assert {m.name for m in logs} == {"minimal_publisher"} and {m.level for m in logs} == {20}
    # v4 QoS: YAML text, integer policies; history 3 = unknown, zero durations
    (profile,) = bag.topic("/rosout").offered_qos_profiles
    assert profile["history"] == "unknown" and profile["reliability"] == "reliable"
    assert profile["durability"] == "transient_local"
    assert profile["lifespan"] == {"sec": 10, "nsec": 0}
    report = verify(TALKER)
    assert report.ok, report.problems
    assert report.decoded == report.messages == 20
    assert report.topics == {"/topic": 10, "/rosout": 10, "/parameter_events": 0}
    text = "\n".join(report.notes)
    for needle in ("version 4 has no 'files'", "version 4 has no 'custom_data'",
                   "version 4 has no 'ros_distro'",
                   "no topic_type_hash on the channels of 3 topic(s)",
                   "'type_description_hash' for 3 topic(s)", "integer policies"):
        assert needle in text, (needle, report.notes)


def test_v5_bag_with_inconsistent_statistics_fails_verify_but_reads():
    # rewriter_a: 0-byte ros2msg schema of test_msgs/msg/Empty (valid), and a Statistics
    # record starting at 1 ms although the first message is at log time 0 (a real fault).
    bag = BagReader(REWRITER_A)
    assert bag.metadata.version == 5
    assert bag.schemas()["test_msgs/msg/Empty"] == ("ros2msg", b"")
    empties = _decoded(bag, "a_empty")
    assert len(empties) == 100 and all(vars(m) == {} for m in empties)
    basic = _decoded(bag, "b_basictypes")
    assert len(basic) == 50 and {m.uint8_value for m in basic} == {100}
    report = verify(REWRITER_A)
    assert not report.ok
    assert report.problems == ["rewriter_a_0.mcap: log time 0 outside the statistics range"]
    assert report.decoded == report.messages == 150
    assert not any("not a ros2msg" in n or "Empty" in n for n in report.notes + report.problems)
    assert any("version 5 has no 'custom_data'" in n for n in report.notes)


def test_v6_type_name_without_msg_and_no_qos():
    bag = BagReader(SEEK)
    assert bag.metadata.version == 6
    (topic,) = bag.topics
    assert (topic.name, topic.type, topic.count, topic.offered_qos_profiles) == (
        "topic1", "test_msgs/BasicTypes", 5, [])
    # rosbag2_transport test_play_seek: int32_value 1..5, 100 ms apart from 1 s
    msgs = list(bag.messages())
    assert [bag.decode(m).int32_value for m in msgs] == [1, 2, 3, 4, 5]
    assert [m.log_time_ns for m in msgs] == [1_000_000_000 + k * 100_000_000 for k in range(5)]
    report = verify(SEEK)
    assert report.ok and report.decoded == 5, report.problems
    assert any("no offered QoS recorded for 1 topic(s) (topic1)" in n for n in report.notes)


def test_v7_iron_cdr_test_decodes_the_values_rosbag2_tests_expect():
    bag = BagReader(CDR_TEST)
    assert bag.metadata.version == 7
    assert {t.name: t.type_hash for t in bag.topics} == {"/array_topic": "", "/test_topic": ""}
    # rosbag2_tests/test/rosbag2_tests/test_rosbag2_play_end_to_end.cpp
    assert [m.int32_value for m in _decoded(bag, "/test_topic")] == [123] * 3
    arrays = _decoded(bag, "/array_topic")
    assert len(arrays) == 4
    assert all(list(m.bool_values) == [True, False, True] for m in arrays)
    assert all(list(m.string_values) == ["Complex Hello1", "Complex Hello2", "Complex Hello3"]
               for m in arrays)
    report = verify(CDR_TEST)
    assert report.ok and report.decoded == report.messages == 7, report.problems
    assert any("version 7 has no 'ros_distro'" in n for n in report.notes)
    assert not any("topic_type_hash" in n for n in report.notes)  # present (empty) since Iron


def test_v8_service_events_decode_and_info_lists_services():
    bag = BagReader(SERVICES)
    assert bag.metadata.version == 8
    events = _decoded(bag, "/test_service1/_service_event")
    # client: REQUEST_SENT (0) then RESPONSE_RECEIVED (3), for sequence numbers 1 and 2
    assert [(e.info.event_type, e.info.sequence_number) for e in events] == [
        (0, 1), (3, 1), (0, 2), (3, 2)]
    assert [len(e.request) for e in events] == [1, 0, 1, 0]
    assert [len(e.response) for e in events] == [0, 1, 0, 1]
    assert events[0].request[0].string_value == events[1].response[0].string_value
    assert [m.string_value_default1 for m in _decoded(bag, "/test_topic1")] == ["Hello world!"]
    report = verify(SERVICES)
    assert report.ok and report.decoded == report.messages == 10, report.problems
    result = _arm("bag", "info", SERVICES)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert "Messages:          2" in lines  # service events are not counted, as rosbag2_py
    assert "Service:           2" in lines
    assert ("Service information: Service: /test_service1 | Type: test_msgs/srv/BasicTypes | "
            "Event Count: 4 | Serialization Format: cdr") in lines
    assert ("                     Service: /test_service2 | Type: test_msgs/srv/BasicTypes | "
            "Event Count: 4 | Serialization Format: cdr") in lines
    assert not any("/_service_event" in line for line in lines)


def test_bare_mcap_with_srv_text_schema_and_two_rosbag2_records():
    bag = BagReader(ONLY_SERVICES)
    assert bag.metadata["version"] == 8 and bag.metadata["message_count"] == 12  # the last one
    assert bag.ros_distro == "rolling"
    events = _decoded(bag, "/add_two_ints/_service_event")
    requests = [e.request[0] for e in events if e.request]
    responses = [e.response[0] for e in events if e.response]
    assert [(r.a, r.b) for r in requests] == [(k, 3) for k in range(1, 7)]
    assert [r.sum for r in responses] == [k + 3 for k in range(1, 7)]
    report = verify(ONLY_SERVICES)
    assert report.ok and report.decoded == 12, report.problems


@pytest.mark.parametrize("bag", [TALKER, SEEK, CDR_TEST, SERVICES, ONLY_SERVICES],
                         ids=lambda p: p.name)
def test_cli_info_and_verify_exit_0(bag):
    info = _arm("bag", "info", bag)
    assert info.returncode == 0 and info.stderr == "", info.stderr
    assert "Storage id:        mcap" in info.stdout
    ver = _arm("bag", "verify", bag)
    assert ver.returncode == 0, ver.stderr
    assert ": OK: " in ver.stdout.splitlines()[0]
    assert "  note: " in ver.stdout and "problem" not in ver.stdout


@pytest.mark.integration
def test_cli_verify_fails_on_the_inconsistent_bag():
    result = _arm("bag", "verify", REWRITER_A)
    assert result.returncode == 2
    assert "  problem: rewriter_a_0.mcap: log time 0 outside the statistics range" in \
        result.stdout
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("arm: error: ") and "verification failed" in line


def test_counts_that_disagree_stay_a_failure(tmp_path):
    copy = tmp_path / "talker"
    shutil.copytree(TALKER, copy)
    text = (copy / "metadata.yaml").read_text()
    (copy / "metadata.yaml").write_text(text.replace("message_count: 20", "message_count: 21"))
    report = verify(copy)
    assert not report.ok
    assert report.problems == ["metadata.yaml message_count 21 != MCAP statistics 20"]


# =========================================================================== built layouts

STRING_DEF = message_definition("std_msgs/msg/String")[1]
#: A type that is not installed here (decoded only from the schema in the bag).
SAMPLE_TYPE = "arm_legacy_msgs/msg/Sample"
SAMPLE_DEF = ("float64 x\nstring label\nbuiltin_interfaces/Time stamp\n" + SEPARATOR
              + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n")
#: What a Humble/Iron recorder offered (rclcpp defaults, durations 0 = unspecified), as
#: Recorder::serialized_offered_qos_profiles_for_topic wrote it: YAML::Dump of integer
#: policies (humble rosbag2_transport/src/rosbag2_transport/qos.cpp convert<Rosbag2QoS>).
QOS_V8 = ("- history: 1\n  depth: 10\n  reliability: 1\n  durability: 2\n  deadline:\n"
          "    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n"
          "  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n"
          "  avoid_ros_namespace_conventions: false")


def _sample_cdr(x: float, label: str, sec: int, nanosec: int) -> bytes:
    """Plain little-endian CDR of SAMPLE_TYPE, built by hand (alignment from after the
    4-byte encapsulation header)."""
    raw = label.encode() + b"\x00"
    body = struct.pack("<d", x) + struct.pack("<I", len(raw)) + raw
    body += b"\x00" * (-len(body) % 4)
    body += struct.pack("<iI", sec, nanosec)
    return b"\x00\x01\x00\x00" + body


def _string_cdr(text: str) -> bytes:
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    return serialize_message(String(data=text))


def _write_mcap(path: Path, *, library: str, distro_record: dict | None,
                topics: list[tuple[str, str, str, bytes, dict]],
                messages: list[tuple[str, int, bytes]]) -> dict:
    """One MCAP file as rosbag2's MCAP plugin writes it: profile ros2, no chunk compression
    (McapWriterOptions set in mcap_storage.cpp open_impl), the rosbag2 metadata record at open,
    schema+channel per topic (create_topic), publish_time = log_time (Humble write_lock_free).
    ``topics``: (name, type, schema encoding, schema data, channel metadata)."""
    from mcap.writer import CompressionType, Writer
    with open(path, "wb") as fh:
        w = Writer(fh, compression=CompressionType.NONE)
        w.start(profile="ros2", library=library)
        if distro_record is not None:
            w.add_metadata("rosbag2", distro_record)
        schema_ids, channels = {}, {}
        for name, type_name, encoding, data, metadata in topics:
            if type_name not in schema_ids:
                schema_ids[type_name] = w.register_schema(type_name, encoding, data)
            channels[name] = w.register_channel(name, "cdr", schema_ids[type_name], metadata)
        for topic, t, data in messages:
            w.add_message(channels[topic], log_time=t, data=data, publish_time=t)
        w.finish()
    times = [t for _, t, _ in messages]
    return {"path": path.name, "starting_time": {"nanoseconds_since_epoch": min(times)},
            "duration": {"nanoseconds": max(times) - min(times)},
            "message_count": len(messages)}


def _write_metadata(bag: Path, version: int, files: list[dict],
                    topics: list[tuple[str, str, object, int]], extra: dict) -> None:
    """metadata.yaml of ``version`` with only the fields that version wrote (rosbag2_storage
    yaml.hpp convert<BagMetadata>::encode of that release), in yaml-cpp's format."""
    starts = [f["starting_time"]["nanoseconds_since_epoch"] for f in files]
    ends = [s + f["duration"]["nanoseconds"] for s, f in zip(starts, files)]
    meta = {"version": version, "storage_identifier": "mcap",
            "duration": {"nanoseconds": max(ends) - min(starts)},
            "starting_time": {"nanoseconds_since_epoch": min(starts)},
            "message_count": sum(f["message_count"] for f in files),
            "topics_with_message_count": []}
    for name, type_name, qos, count in topics:
        tm = {"name": name, "type": type_name, "serialization_format": "cdr",
              "offered_qos_profiles": qos}
        if version >= 7:
            tm["type_description_hash"] = extra.get("hashes", {}).get(name, "")
        meta["topics_with_message_count"].append({"topic_metadata": tm, "message_count": count})
    meta["compression_format"] = ""
    meta["compression_mode"] = ""
    meta["relative_file_paths"] = [f["path"] for f in files]
    if version >= 5:
        meta["files"] = files
    if version >= 6:
        meta["custom_data"] = extra.get("custom_data", {})
    if version >= 8:
        meta["ros_distro"] = extra.get("ros_distro", "")
    (bag / "metadata.yaml").write_text(yamlfmt.dump({"rosbag2_bagfile_information": meta}))


def _humble_split_bag(root: Path, version: int = 5) -> Path:
    """A Humble (v5) or Foxy-layout (v4) recording split in two files. Humble's MCAP plugin
    (humble rosbag2_storage_mcap/src/mcap_storage.cpp): channel metadata only
    offered_qos_profiles (line ~776), a 'rosbag2' record {ROS_DISTRO} (line ~812), schema
    encoding "" when no definition was found (line ~762), library libmcap 0.8.0."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Empty
    bag = root / f"humble_v{version}"
    bag.mkdir()
    topics = [("/chatter", "std_msgs/msg/String", "ros2msg", STRING_DEF.encode(),
               {"offered_qos_profiles": QOS_V8}),
              ("/legacy/sample", SAMPLE_TYPE, "ros2msg", SAMPLE_DEF.encode(),
               {"offered_qos_profiles": QOS_V8}),
              ("/tick", "std_msgs/msg/Empty", "ros2msg", b"", {"offered_qos_profiles": QOS_V8}),
              # the recorder found no definition: Humble writes encoding "" and no data
              ("/point", "geometry_msgs/msg/Point", "", b"", {"offered_qos_profiles": QOS_V8})]
    from geometry_msgs.msg import Point
    msgs = []
    for k in range(10):
        t = T0 + k * 10_000_000
        msgs.append(("/chatter", t, _string_cdr(f"hello {k}")))
        msgs.append(("/legacy/sample", t + 1, _sample_cdr(k * 0.5, f"s{k}", 100 + k, 7 * k)))
        msgs.append(("/tick", t + 2, serialize_message(Empty())))
        msgs.append(("/point", t + 3, serialize_message(Point(x=float(k), y=-1.0, z=2.5))))
    files = []
    for index, part in enumerate((msgs[:20], msgs[20:])):  # split: each file has its topics
        files.append(_write_mcap(bag / f"humble_v{version}_{index}.mcap",
                                 library="libmcap 0.8.0", distro_record={"ROS_DISTRO": "humble"},
                                 topics=topics, messages=part))
    _write_metadata(bag, version, files, [(n, t, QOS_V8, 10) for n, t, _, _, _ in topics], {})
    return bag


@pytest.mark.parametrize("version", [4, 5])
def test_humble_split_bag_reads_in_order_and_decodes(tmp_path, version):
    bag_dir = _humble_split_bag(tmp_path, version)
    bag = BagReader(bag_dir)
    assert [p.name for p in bag.files] == [f"humble_v{version}_0.mcap",
                                           f"humble_v{version}_1.mcap"]
    assert bag.message_count == 40 and bag.ros_distro == "humble"  # from the MCAP record
    assert [t.count for t in bag.topics] == [10, 10, 10, 10]
    times = [m.log_time_ns for m in bag.messages()]
    assert times == sorted(times) and len(times) == 40
    assert [m.data for m in _decoded(bag, "/chatter")] == [f"hello {k}" for k in range(10)]
    samples = _decoded(bag, "/legacy/sample")
    assert [(s.x, s.label, s.stamp.sec, s.stamp.nanosec) for s in samples] == [
        (k * 0.5, f"s{k}", 100 + k, 7 * k) for k in range(10)]
    assert all(vars(m) == {} for m in _decoded(bag, "/tick"))
    points = _decoded(bag, "/point")  # no definition in the bag: the installed one
    assert [(p.x, p.y, p.z) for p in points] == [(float(k), -1.0, 2.5) for k in range(10)]
    assert bag.topic("/chatter").offered_qos_profiles == [qos_mod.make_profile(
        depth=10, deadline_ns=0, lifespan_ns=0, liveliness_lease_duration_ns=0)]

    report = verify(bag_dir)
    assert report.ok, report.problems
    assert report.decoded == report.messages == 40
    notes = "\n".join(report.notes)
    assert "no topic_type_hash on the channels of 4 topic(s)" in notes
    assert "no usable definition of geometry_msgs/msg/Point" in notes
    assert ("version 4 has no 'files'" in notes) == (version == 4)
    assert f"version {version} has no 'custom_data'" in notes
    result = _arm("bag", "verify", bag_dir)
    assert result.returncode == 0 and "OK: 40/40" in result.stdout, result.stderr
    assert result.stdout.count("  note: ") == len(report.notes)


def test_split_bag_files_with_different_schema_ids(tmp_path):
    # rosbag2 numbers schemas per file: the same id names different types in two files
    bag = tmp_path / "ids"
    bag.mkdir()
    qos = {"offered_qos_profiles": QOS_V8}
    a = _write_mcap(bag / "ids_0.mcap", library="libmcap 0.8.0", distro_record=None,
                    topics=[("/chatter", "std_msgs/msg/String", "ros2msg", STRING_DEF.encode(),
                             qos)], messages=[("/chatter", T0, _string_cdr("first"))])
    b = _write_mcap(bag / "ids_1.mcap", library="libmcap 0.8.0", distro_record=None,
                    topics=[("/legacy/sample", SAMPLE_TYPE, "ros2msg", SAMPLE_DEF.encode(), qos),
                            ("/chatter", "std_msgs/msg/String", "ros2msg",
                             STRING_DEF.encode(), qos)],
                    messages=[("/legacy/sample", T0 + 5, _sample_cdr(1.5, "x", 1, 2)),
                              ("/chatter", T0 + 6, _string_cdr("second"))])
    _write_metadata(bag, 5, [a, b], [("/chatter", "std_msgs/msg/String", QOS_V8, 2),
                                     ("/legacy/sample", SAMPLE_TYPE, QOS_V8, 1)], {})
    report = verify(bag)
    assert report.ok and report.decoded == 3, report.problems
    reader = BagReader(bag)
    assert [m.data for m in _decoded(reader, "/chatter")] == ["first", "second"]


def _iron_bag(root: Path) -> Path:
    """Iron (v7): channels with offered_qos_profiles (integer text) and topic_type_hash (iron
    mcap_storage.cpp lines 799-801), 'rosbag2' record {ROS_DISTRO: iron} (line 835). A
    service-event topic gets no definition: Iron's LocalMessageDefinitionSource looks for
    msg/Name_Event.msg, finds none and SequentialWriter::create_topic stores
    empty_message_definition_for (encoding "" and no data)."""
    from rclpy.serialization import serialize_message
    from service_msgs.msg import ServiceEventInfo
    from std_srvs.srv import SetBool, SetBool_Event
    bag = root / "iron"
    bag.mkdir()
    hash_ = "RIHS01_" + "ab" * 32
    meta = {"offered_qos_profiles": QOS_V8, "topic_type_hash": hash_}
    topics = [("/enable/_service_event", "std_srvs/srv/SetBool_Event", "", b"", meta),
              ("/other/_service_event", "arm_legacy_srvs/srv/Compute_Event", "", b"", meta),
              ("/chatter", "std_msgs/msg/String", "ros2msg", STRING_DEF.encode(), meta)]
    msgs = []
    for k in range(3):
        t = T0 + k * 1_000_000
        request = SetBool_Event(info=ServiceEventInfo(event_type=1, sequence_number=k + 1),
                                request=[SetBool.Request(data=bool(k % 2))])
        response = SetBool_Event(info=ServiceEventInfo(event_type=2, sequence_number=k + 1),
                                 response=[SetBool.Response(success=True, message=f"ok {k}")])
        msgs += [("/enable/_service_event", t, serialize_message(request)),
                 ("/enable/_service_event", t + 1, serialize_message(response)),
                 ("/other/_service_event", t + 2, b"\x00\x01\x00\x00" + bytes(40)),
                 ("/chatter", t + 3, _string_cdr(f"iron {k}"))]
    f = _write_mcap(bag / "iron_0.mcap", library="libmcap 1.1.0",
                    distro_record={"ROS_DISTRO": "iron"}, topics=topics, messages=msgs)
    _write_metadata(bag, 7, [f], [("/enable/_service_event", "std_srvs/srv/SetBool_Event",
                                   QOS_V8, 6),
                                  ("/other/_service_event", "arm_legacy_srvs/srv/Compute_Event",
                                   QOS_V8, 3),
                                  ("/chatter", "std_msgs/msg/String", QOS_V8, 3)],
                    {"hashes": {"/chatter": hash_}, "custom_data": {"pilot": "A"}})
    return bag


def test_iron_service_events_without_definition(tmp_path):
    bag_dir = _iron_bag(tmp_path)
    bag = BagReader(bag_dir)
    assert bag.ros_distro == "iron" and bag.custom_metadata == {"pilot": "A"}
    events = _decoded(bag, "/enable/_service_event")
    assert [(e.info.event_type, e.info.sequence_number) for e in events] == [
        (1, 1), (2, 1), (1, 2), (2, 2), (1, 3), (2, 3)]
    assert [e.request[0].data for e in events if e.request] == [False, True, False]
    assert [e.response[0].message for e in events if e.response] == ["ok 0", "ok 1", "ok 2"]
    with pytest.raises(BagDecodeError) as info:
        _decoded(bag, "/other/_service_event")
    assert "\n" not in str(info.value) and "arm_legacy_srvs/srv/Compute" in str(info.value)
    report = verify(bag_dir)
    assert report.ok, report.problems  # not decodable here is not a fault of the bag
    assert report.messages == 12 and report.decoded == 9
    notes = "\n".join(report.notes)
    assert "3 message(s) on '/other/_service_event' not decoded" in notes
    assert "no usable definition of std_srvs/srv/SetBool_Event" in notes
    assert "topic_type_hash" not in notes
    assert "version 7 has no 'ros_distro'" in notes
    info = _arm("bag", "info", bag_dir)
    assert info.returncode == 0, info.stderr
    assert "ROS Distro:        iron" in info.stdout and "Service:           2" in info.stdout
    assert "Messages:          3" in info.stdout


def test_jazzy_service_event_schema_in_srv_form(tmp_path):
    """Jazzy (rosbag2 0.26): the schema of pkg/srv/Name_Event is the .srv text after a
    separator and 'SRV: pkg/srv/Name' (jazzy local_message_definition_source.cpp
    get_full_text, service branch); metadata v9 with QoS lists, channels with v9 QoS text."""
    from rclpy.serialization import serialize_message
    from service_msgs.msg import ServiceEventInfo
    from std_srvs.srv import SetBool, SetBool_Event
    srv = (Path(sys.prefix) / "share" / "std_srvs" / "srv" / "SetBool.srv").read_text()
    schema = f"{SEPARATOR}\nSRV: std_srvs/srv/SetBool\n{srv}"
    profile = qos_mod.make_profile(depth=1000)
    meta = {"offered_qos_profiles": qos_mod.dump_profiles([profile]),
            "topic_type_hash": "RIHS01_" + "cd" * 32}
    bag = tmp_path / "jazzy"
    bag.mkdir()
    msgs = [("/enable/_service_event", T0 + k, serialize_message(SetBool_Event(
        info=ServiceEventInfo(event_type=0, sequence_number=k),
        request=[SetBool.Request(data=True)]))) for k in range(4)]
    f = _write_mcap(bag / "jazzy_0.mcap", library="libmcap 1.1.0", distro_record=None,
                    topics=[("/enable/_service_event", "std_srvs/srv/SetBool_Event",
                             "ros2msg", schema.encode(), meta)], messages=msgs)
    _write_metadata(bag, 9, [f], [("/enable/_service_event", "std_srvs/srv/SetBool_Event",
                                   [profile], 4)],
                    {"hashes": {"/enable/_service_event": meta["topic_type_hash"]},
                     "ros_distro": "jazzy"})
    reader = BagReader(bag)
    assert [(e.info.sequence_number, e.request[0].data)
            for e in _decoded(reader, "/enable/_service_event")] == [(k, True) for k in range(4)]
    report = verify(bag)
    assert report.ok and report.decoded == 4, report.problems
    # all that is missing is the serialized_metadata record of our hand-built file
    assert len(report.notes) == 1 and "serialized_metadata" in report.notes[0], report.notes


def test_version_9_without_what_version_9_writes_is_a_problem(tmp_path):
    bag_dir = _humble_split_bag(tmp_path, 5)
    text = (bag_dir / "metadata.yaml").read_text().replace("version: 5", "version: 9")
    (bag_dir / "metadata.yaml").write_text(text)
    bag = BagReader(bag_dir)  # still readable
    assert bag.message_count == 40
    report = verify(bag_dir)
    assert not report.ok
    problems = "\n".join(report.problems)
    assert "version 9 lacks 'custom_data'" in problems
    assert "version 9 lacks 'type_description_hash' for 4 topic(s)" in problems
    assert "version 9 stores offered_qos_profiles as text" in problems


def test_file_compressed_bag_is_a_one_line_error(tmp_path):
    bag_dir = _humble_split_bag(tmp_path, 5)
    text = (bag_dir / "metadata.yaml").read_text()
    text = text.replace('compression_format: ""', "compression_format: zstd").replace(
        'compression_mode: ""', "compression_mode: FILE")
    (bag_dir / "metadata.yaml").write_text(text)
    with pytest.raises(BagCorruptError) as info:
        BagReader(bag_dir)
    assert "\n" not in str(info.value) and "metadata.yaml" in str(info.value)
    assert "FILE-compressed" in str(info.value)


# =========================================================================== QoS forms

def test_qos_forms_of_every_version():
    v9 = qos_mod.make_profile(depth=5, reliability="best_effort")
    assert qos_mod.parse_profiles([v9]) == [v9]
    assert qos_mod.parse_profiles(qos_mod.dump_profiles([v9])) == [v9]
    v8 = QOS_V8.replace("reliability: 1", "reliability: 2").replace("depth: 10", "depth: 5")
    v8 = v8.replace("sec: 0\n    nsec: 0", "sec: 9223372036\n    nsec: 854775807")
    assert qos_mod.parse_profiles(v8) == [v9]
    assert qos_mod.stored_form(v8) == "v4-v8" and qos_mod.stored_form([v9]) == "v9"
    assert qos_mod.parse_profiles("") == [] and qos_mod.stored_form("") == "none"
    # Foxy-era "infinite" (Fast DDS, Connext) read as RMW_DURATION_INFINITE (jazzy qos.cpp)
    foxy = QOS_V8.replace("deadline:\n    sec: 0\n    nsec: 0",
                          "deadline:\n    sec: 2147483647\n    nsec: 4294967295").replace(
        "lifespan:\n    sec: 0\n    nsec: 0",
        "lifespan:\n    sec: 2147483647\n    nsec: 2147483647")
    (p,) = qos_mod.parse_profiles(foxy)
    assert p["deadline"] == p["lifespan"] == qos_mod.INFINITE
    assert qos_mod.parse_profiles(QOS_V8.replace("history: 1", "history: 3"))[0]["history"] \
        == "unknown"
    with pytest.raises(ValueError):
        qos_mod.parse_profiles("- history: 1\n  depth: 3")


def test_metadata_review_by_version():
    for version, lacking in ((4, {"files", "custom_data", "ros_distro"}),
                             (5, {"custom_data", "ros_distro"}), (6, {"ros_distro"}),
                             (7, {"ros_distro"}), (8, set())):
        raw = {"version": version, "topics_with_message_count": []}
        raw.update({k: [] for k, v in meta_mod.BAG_FIELDS.items() if v <= version})
        notes, problems = meta_mod.review(raw)
        assert problems == []
        assert {n.split("'")[1] for n in notes} == lacking, (version, notes)


# =========================================================================== replay

def _ros(domain_id: int, monkeypatch, name="rosbag2_replay_test"):
    return ros_node(domain_id, monkeypatch, name)


@pytest.mark.ros
def test_arm_play_replays_the_v4_talker_bag(monkeypatch):
    from rcl_interfaces.msg import Log
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String
    bag = BagReader(TALKER)
    expected = {t: [m.data for m in bag.messages([t])] for t in ("/topic", "/rosout")}
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
        got: dict[str, list[bytes]] = {"/topic": [], "/rosout": []}
        node.create_subscription(String, "/topic", got["/topic"].append, qos, raw=True)
        node.create_subscription(Log, "/rosout", got["/rosout"].append, qos, raw=True)
        result: dict = {}
        args = ["play", TALKER, "--rate", "4", "--topics", "/topic", "/rosout",
                "--wait-for-subscribers", "1"]
        runner = threading.Thread(target=lambda: result.setdefault(
            "r", _arm(*args, env=ros_environment(lease.domain_id), timeout=90)))
        runner.start()

        def complete() -> bool:
            # /rosout also carries the live nodes' own log lines: look for the recorded ones
            return (len(got["/topic"]) >= 10
                    and all(d in got["/rosout"] for d in expected["/rosout"]))
        deadline = time.monotonic() + 90
        while not complete() and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
            if "r" in result:  # the player ended: drain what is queued, then stop
                end = time.monotonic() + 2.0
                while not complete() and time.monotonic() < end:
                    ex.spin_once(timeout_sec=0.05)
                break
        runner.join(90)
    r = result["r"]
    assert r.returncode == 0, r.stderr
    assert got["/topic"] == expected["/topic"]  # every message, byte-identical, in order
    recorded = [d for d in got["/rosout"] if d in expected["/rosout"]]
    assert recorded == expected["/rosout"]
