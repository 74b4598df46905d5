"""The shipped Foxglove / Lichtblick layout (docs/rostools/foxglove_layout.json): its structure is
the app's layout format, every key is one the panels define, every topic is a pipeline topic or
/robot_description, and every message path resolves in the topic's type and, on a message the
pipeline's codec writes, to the value its label names."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from arm_bringup.stages import PIPELINE
from arm_pipeline import topics
from arm_rostools.msgtypes import message_class
from arm_rostools.state_publisher import ROBOT_DESCRIPTION, ROBOT_DESCRIPTION_TYPE

LAYOUT = Path(__file__).resolve().parents[1] / "docs" / "rostools" / "foxglove_layout.json"

# The keys the apps define (Lichtblick's sources, which Foxglove's layout files share):
# LayoutData (context/CurrentLayoutContext/actions.ts) and validateLayoutData (util/layout.ts);
# the react-mosaic layout tree; the 3D panel's RendererConfig (panels/ThreeDeeRender/IRenderer.ts)
# and CameraState (camera.ts); PlotConfig and PlotPath (panels/Plot/utils/config.ts);
# RawMessagesPanelConfig (panels/RawMessages/types.ts). name -> (required, optional).
LAYOUT_KEYS = ({"configById", "globalVariables", "playbackConfig"},
               {"layout", "userNodes", "version"})
MOSAIC_KEYS = ({"direction", "first", "second"}, {"splitPercentage"})
PANELS = {
    "3D": (set(), {"cameraState", "followTf", "followMode", "scene", "publish", "transforms",
                   "topics", "layers", "imageMode"}),
    "Plot": ({"paths", "showLegend", "legendDisplay", "showPlotValuesInLegend",
              "showXAxisLabels", "showYAxisLabels", "isSynced", "xAxisVal", "sidebarDimension"},
             {"minXValue", "maxXValue", "minYValue", "maxYValue", "xAxisPath",
              "followingViewWidth"}),
    "RawMessages": ({"diffEnabled", "diffMethod", "diffTopicPath", "showFullMessageForDiff",
                     "topicPath"}, {"expansion", "fontSize"}),
}
CAMERA_KEYS = {"distance", "perspective", "phi", "target", "targetOffset", "targetOrientation",
               "thetaOffset", "fovy", "near", "far"}
PLOT_PATH_KEYS = ({"value", "enabled", "timestampMethod"},
                  {"color", "label", "showLine", "lineSize"})
ENUMS = {"xAxisVal": {"timestamp", "index", "custom", "currentCustom"},
         "legendDisplay": {"floating", "top", "left", "none"},
         "timestampMethod": {"receiveTime", "headerStamp"},
         "followMode": {"follow-pose", "follow-position", "follow-none"},
         "diffMethod": {"custom", "previous message"}}
#: What the layout may name: the pipeline's topics and the state publisher's description.
TOPIC_TYPES = {**{t: PIPELINE.type_name(t) for t in PIPELINE.topics()},
               ROBOT_DESCRIPTION: ROBOT_DESCRIPTION_TYPE}
_STEP = re.compile(r"\.([A-Za-z_]\w*)|\[(\d+|:)\]")


@pytest.fixture(scope="module")
def layout() -> dict:
    return json.loads(LAYOUT.read_text())


def _keys(obj: dict, rule: tuple[set, set], where: str) -> None:
    required, optional = rule
    assert required <= set(obj), f"{where}: missing {sorted(required - set(obj))}"
    unknown = set(obj) - required - optional
    assert not unknown, f"{where}: unknown {sorted(unknown)}"
    for key, allowed in ENUMS.items():
        if key in obj:
            assert obj[key] in allowed, f"{where}.{key} = {obj[key]!r}"


def _leaves(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    _keys(node, MOSAIC_KEYS, "layout")
    assert node["direction"] in ("row", "column")
    assert 0 < node.get("splitPercentage", 50) < 100
    return _leaves(node["first"]) + _leaves(node["second"])


def _split(path: str) -> tuple[str, list[tuple[str, str]]]:
    """``(topic, [(kind, value), ...])`` of a message path ``/topic.field[0].field[:]``."""
    topic, dot, rest = path.partition(".")
    steps = [("field", m.group(1)) if m.group(1) else ("index", m.group(2))
             for m in _STEP.finditer(dot + rest)]
    assert "".join(f".{v}" if k == "field" else f"[{v}]" for k, v in steps) == dot + rest, path
    return topic, steps


def _resolve_type(type_name: str, steps) -> str:
    """The ROS type string a path's steps lead to from ``type_name`` (raises on a field the
    type does not have or an index into a non-array)."""
    current = type_name
    for kind, value in steps:
        if kind == "field":
            assert "/" in current, f"field {value} of the non-message {current}"
            pkg, _, name = current.partition("/")
            fields = message_class(f"{pkg}/msg/{name.split('/')[-1]}").get_fields_and_field_types()
            assert value in fields, f"{current} has no field {value!r} ({sorted(fields)})"
            current = fields[value]
        else:
            inner = re.fullmatch(r"sequence<(.+?)(, \d+)?>|(.+)\[\d+\]", current)
            assert inner, f"index [{value}] into the non-array {current}"
            current = inner.group(1) or inner.group(3)
    return current


def _evaluate(message, steps):
    value = message
    for kind, step in steps:
        if kind == "field":
            value = getattr(value, step)
        else:
            value = list(value) if step == ":" else value[int(step)]
    return value


def _paths(layout: dict) -> list[tuple[str, str]]:
    """``(panel id, message path)`` of every path the layout names."""
    out = []
    for panel, config in layout["configById"].items():
        kind = panel.split("!")[0]
        if kind == "Plot":
            out += [(panel, p["value"]) for p in config["paths"]]
        elif kind == "RawMessages":
            out.append((panel, config["topicPath"]))
        elif kind == "3D":
            out += [(panel, t) for t in config["topics"]]
    return out


def test_the_layout_is_the_apps_layout_format(layout):
    _keys(layout, LAYOUT_KEYS, "layout file")
    assert isinstance(layout["globalVariables"], dict)
    assert isinstance(layout["userNodes"], dict)
    assert isinstance(layout["playbackConfig"]["speed"], (int, float))
    leaves = _leaves(layout["layout"])
    assert sorted(leaves) == sorted(layout["configById"]), "every panel placed exactly once"
    for panel, config in layout["configById"].items():
        kind, sep, suffix = panel.partition("!")
        assert sep and suffix and kind in PANELS, panel
        _keys(config, PANELS[kind], panel)
        if kind == "Plot":
            for i, path in enumerate(config["paths"]):
                _keys(path, PLOT_PATH_KEYS, f"{panel}.paths[{i}]")
        if kind == "3D":
            assert set(config["cameraState"]) == CAMERA_KEYS
            assert config["cameraState"]["near"] < 0.1, "the arm is under a metre away"
            for settings in config["topics"].values():
                assert set(settings) <= {"visible", "frameLocked"}


def test_the_3d_panel_shows_the_arm_in_the_markers_frame(layout):
    (panel,) = [c for p, c in layout["configById"].items() if p.startswith("3D!")]
    assert panel["followTf"] == topics.WORLD_FRAME
    shown = {t for t, s in panel["topics"].items() if s.get("visible")}
    assert shown == {topics.MARKERS, ROBOT_DESCRIPTION}
    assert TOPIC_TYPES[topics.MARKERS] == "visualization_msgs/msg/MarkerArray"


def test_every_topic_and_path_resolves_in_its_type(layout):
    paths = _paths(layout)
    assert len(paths) == 6
    for panel, path in paths:
        topic, steps = _split(path)
        assert topic in TOPIC_TYPES, f"{panel}: {topic} is neither a pipeline topic nor "\
                                     f"{ROBOT_DESCRIPTION}"
        pkg, _, name = TOPIC_TYPES[topic].partition("/msg/")
        leaf = _resolve_type(f"{pkg}/{name}", steps)
        if panel.startswith("Plot!"):
            assert leaf in ("double", "float"), f"{panel}: {path} is {leaf}, not a number"
    matrices = {c["topicPath"] for p, c in layout["configById"].items()
                if p.startswith("RawMessages!")}
    assert matrices == {topics.IMPEDANCE_STIFFNESS, topics.IMPEDANCE_DAMPING}
    assert {TOPIC_TYPES[t] for t in matrices} == {"std_msgs/msg/Float64MultiArray"}


def test_the_plot_paths_read_k_lever_and_the_activations_from_the_codecs_messages(layout):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from arm_model.seat import seated_arm
    from arm_pipeline.codecs.dynamics import encode_activations
    from arm_pipeline.codecs.impedance import LEVER_NAMES, encode_lever

    plots = {p["label"]: p["value"] for panel, c in layout["configById"].items()
             if panel.startswith("Plot!") for p in c["paths"]}
    assert set(plots) == {"k_lever [N m/rad]", "activation (x: muscle index)"}
    lever = deserialize_message(encode_lever(5_000_000_000, [812.5, 9.5, 0.4, 31.0, 0.2]),
                                JointState)
    topic, steps = _split(plots["k_lever [N m/rad]"])
    assert topic == topics.IMPEDANCE_LEVER
    assert _evaluate(lever, steps) == 812.5
    # the index is k_lever's in the message's own names
    assert lever.name[int(steps[-1][1])] == "k_lever" == LEVER_NAMES[int(steps[-1][1])]
    muscles = seated_arm("collective_pilot", "left", 10.0).muscle_names
    activation = np.linspace(0.01, 0.99, len(muscles))
    msg = deserialize_message(encode_activations(1_000_000, muscles, activation,
                                                 200.0 * activation), JointState)
    topic, steps = _split(plots["activation (x: muscle index)"])
    assert topic == topics.MUSCLE_ACTIVATIONS
    assert _evaluate(msg, steps) == list(activation)  # 25 values, in muscle order
