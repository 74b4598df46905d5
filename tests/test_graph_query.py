"""The graph queries the recorder, the Foxglove bridge and the inspection commands share
(arm_rostools.graph_query): the topic filter's selection semantics (pure) and every query
against a fake graph, so no ROS process starts here."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from arm_rostools.errors import MessageTypeError
from arm_rostools.graph_query import (
    TopicFilter,
    TopicSelectionError,
    TopicTypeError,
    message_type,
    node_names,
    offered_type_hash,
    publisher_type,
    selected_topics,
    single_type,
    topic_names_and_types,
)
from arm_rostools.names import is_hidden, qualify

JS_TYPE = "sensor_msgs/msg/JointState"


@dataclass
class Endpoint:
    """What ``get_publishers_info_by_topic`` returns, as far as the queries read it."""

    topic_type: str
    topic_type_hash: str = "RIHS01_ab"


@dataclass
class FakeGraph:
    """A graph as an rclpy node shows it (the three methods of ``graph_query.Graph``)."""

    topics: list[tuple[str, list[str]]] = field(default_factory=list)
    publishers: dict[str, list[Endpoint]] = field(default_factory=dict)
    nodes: list[tuple[str, str]] = field(default_factory=list)

    def get_topic_names_and_types(self):
        return [(name, list(types)) for name, types in self.topics]

    def get_publishers_info_by_topic(self, topic_name):
        return list(self.publishers.get(topic_name, []))

    def get_node_names_and_namespaces(self):
        return list(self.nodes)


GRAPH = FakeGraph(topics=[("/rosout", ["rcl_interfaces/msg/Log"]),
                          ("/arm/joint_states", [JS_TYPE]),
                          ("/arm/_debug", ["std_msgs/msg/String"]),
                          ("/arm/mixed", ["std_msgs/msg/String", "std_msgs/msg/Float64"]),
                          ("/b/drop", ["std_msgs/msg/Empty"])],
                  nodes=[("arm_ik", "/"), ("_arm_cli_1", "/"), ("relay", "/test"),
                         ("me", "/ns")])


# --------------------------------------------------------------------------- the filter (pure)

def test_filter_explicit_list_is_qualified_and_exact():
    f = TopicFilter.create(["arm/joint_states", "/diagnostics"])
    assert f.topics == ("/arm/joint_states", "/diagnostics")
    assert f.selects("/arm/joint_states") and f.selects("/diagnostics")
    assert not f.selects("/arm/joint_states_extra") and not f.selects("/arm")
    assert qualify("a/b") == "/a/b" and qualify("/a/b") == "/a/b"


def test_filter_regex_matches_the_whole_name():
    f = TopicFilter.create(regex="/arm/.*_states")
    assert f.selects("/arm/joint_states")
    assert not f.selects("/x/arm/joint_states")     # fullmatch: not a search
    assert not f.selects("/arm/joint_states/raw")
    assert TopicFilter.create(regex="arm").selects("arm") and \
        not TopicFilter.create(regex="arm").selects("/arm")


def test_filter_all_skips_hidden_topics_unless_included():
    f = TopicFilter.create(all_topics=True)
    assert f.selects("/arm/joint_states") and f.selects("/rosout")
    assert not f.selects("/t/c/_hidden") and not f.selects("/_internal/x")
    assert TopicFilter.create(all_topics=True, include_hidden=True).selects("/t/c/_hidden")
    assert is_hidden("/a/_b/c") and not is_hidden("/a/b_c") and not is_hidden("/")


def test_filter_hidden_only_affects_all():
    # an explicit name or a regex match selects a hidden topic
    assert TopicFilter.create(["/t/_hidden"]).selects("/t/_hidden")
    assert TopicFilter.create(regex="/t/.*").selects("/t/_hidden")


def test_filter_exclude_wins_over_list_regex_and_all():
    f = TopicFilter.create(["/a/keep", "/a/drop"], regex="/b/.*", all_topics=True,
                           exclude_regex=".*/drop")
    assert f.selects("/a/keep") and f.selects("/b/x") and f.selects("/c")
    assert not f.selects("/a/drop") and not f.selects("/b/drop") and not f.selects("/c/drop")
    # exclude is a whole-name match too
    assert TopicFilter.create(all_topics=True, exclude_regex="drop").selects("/drop")


def test_filter_without_a_selection_or_with_a_bad_regex_is_a_one_line_error():
    for kwargs, needle in (({}, "nothing to record"), ({"regex": "("}, "invalid topic regex"),
                           ({"all_topics": True, "exclude_regex": "["}, "invalid topic regex")):
        with pytest.raises(TopicSelectionError) as err:
            TopicFilter.create(**kwargs)
        assert needle in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(TopicSelectionError):
        TopicFilter.create(regex="")                 # an empty regex selects nothing
    with pytest.raises(TopicSelectionError, match="^nothing to serve: give topics"):
        TopicFilter.create(purpose="serve")          # the bridge's word for it


# --------------------------------------------------------------------------- against a graph

def test_discovery_yields_what_the_selection_selects_in_graph_order():
    selection = TopicFilter.create(["/arm/_debug"], regex="/arm/.*", all_topics=True,
                                   exclude_regex="/b/.*")
    assert [t for t, _ in selected_topics(GRAPH, selection)] == [
        "/rosout", "/arm/joint_states", "/arm/_debug", "/arm/mixed"]
    assert selected_topics(GRAPH, TopicFilter.create(["arm/joint_states"])) == [
        ("/arm/joint_states", [JS_TYPE])]
    # --all alone leaves the hidden topic out; an explicit name brings it back
    assert "/arm/_debug" not in dict(selected_topics(GRAPH, TopicFilter.create(all_topics=True)))


def test_discovery_skips_the_topics_a_tool_already_serves():
    selection = TopicFilter.create(all_topics=True)
    served = {"/rosout": object(), "/arm/joint_states": object()}
    assert [t for t, _ in selected_topics(GRAPH, selection, served)] == [
        "/arm/mixed", "/b/drop"]


def test_a_topic_of_several_types_has_no_single_type():
    assert single_type("/arm/joint_states", [JS_TYPE]) == JS_TYPE
    with pytest.raises(TopicTypeError) as err:
        single_type("/arm/mixed", dict(GRAPH.topics)["/arm/mixed"])
    assert str(err.value) == ("topic '/arm/mixed' has several types "
                              "['std_msgs/msg/Float64', 'std_msgs/msg/String']")
    with pytest.raises(TopicTypeError, match="no type yet"):
        single_type("/x", [])


def test_publisher_type_and_type_hash():
    pubs = [Endpoint(JS_TYPE, "TypeHash(version=0)"), Endpoint(JS_TYPE, "RIHS01_12"),
            Endpoint(JS_TYPE, "RIHS01_34")]
    assert publisher_type("/js", pubs) == JS_TYPE
    assert offered_type_hash(pubs) == "RIHS01_12"       # the first RIHS hash offered
    assert offered_type_hash([Endpoint(JS_TYPE, "")]) is None
    with pytest.raises(TopicTypeError, match="several types"):
        publisher_type("/js", [Endpoint(JS_TYPE), Endpoint("std_msgs/msg/String")])


def test_listing_topics_and_nodes():
    assert topic_names_and_types(GRAPH) == [
        ("/arm/joint_states", [JS_TYPE]),
        ("/arm/mixed", ["std_msgs/msg/Float64", "std_msgs/msg/String"]),
        ("/b/drop", ["std_msgs/msg/Empty"]), ("/rosout", ["rcl_interfaces/msg/Log"])]
    assert "/arm/_debug" in dict(topic_names_and_types(GRAPH, include_hidden=True))
    assert node_names(GRAPH, own=("me", "/ns")) == ["/arm_ik", "/test/relay"]
    assert node_names(GRAPH, include_hidden=True) == ["/_arm_cli_1", "/arm_ik", "/ns/me",
                                                      "/test/relay"]


def test_message_type_lookup():
    from sensor_msgs.msg import JointState

    assert message_type(JS_TYPE) is JointState and message_type("sensor_msgs/JointState") \
        is JointState
    assert message_type("std_srvs/srv/Trigger_Event").__name__ == "Trigger_Event"
    with pytest.raises(MessageTypeError, match="is not a message type"):
        message_type("std_srvs/srv/Trigger_Event", messages_only=True)
    with pytest.raises(MessageTypeError, match="not installed"):
        message_type("nope_msgs/msg/Nope")
