"""The pipeline in a test harness (arm_bringup.testing) and as a launch description
(arm_bringup.launch.pipeline, arm launch): the harness's bag equals the batch path's, its
output and exit-code assertions fail when they should, a node that dies fails the block
naming it, and the example of docs/rostools/testing.md passes when pasted into a file."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from conftest import ROOT, bag_payloads, short_log, unreachable_cockpit

from arm_bringup.stages import PIPELINE
from arm_rostools.errors import GraphError

DOCS = ROOT / "docs" / "rostools" / "testing.md"


# -- the launch description (no ROS graph) ----------------------------------------------------

def test_the_launch_description_is_the_graph_arm_run_starts():
    """``arm_bringup.launch.pipeline`` with launch arguments: the same stage nodes, with the
    same parameters, as ``arm run``'s graph for those settings, and the recorder of every
    pipeline topic when ``output`` is given."""
    from arm_bringup.live import build_graphs
    from arm_bringup.stages import settings
    from arm_rostools.launch import load_description

    graph = load_description("arm_bringup.launch.pipeline",
                             {"preset": "ectomorph", "tlam": "0.5", "output": "/nonexistent/x"})
    live, _ = build_graphs(ROOT / "bags" / "x.csv", ROOT / "x", 1.0,
                           settings("ectomorph", "collective", tlam_level=0.5))
    live.validate()  # normalises the parameters as the description's graph was
    by_name = {n.name: n for n in graph.nodes}
    for node in live.nodes:
        if node.name == "recorder":
            assert by_name["recorder"].args[:len(PIPELINE.topics())] == PIPELINE.topics()
            continue
        assert (by_name[node.name].module, by_name[node.name].parameters) == (
            node.module, node.parameters)
    assert [n.name for n in graph.nodes] == [*PIPELINE.stage_names, "recorder"]
    without = load_description("arm_bringup.launch.pipeline", {})
    assert [n.name for n in without.nodes] == PIPELINE.stage_names


@pytest.mark.parametrize("arguments, message", [
    ({"tlam": "2"}, "tlam:=2 must lie in [0, 1]"),
    ({"tlam": "high"}, "tlam:='high' is not a number"),
    ({"colour": "red"}, "unknown launch argument 'colour' (its arguments: output, preset"),
    ({"preset": "giant"}, "giant"),
])
def test_bad_launch_arguments_are_one_line_errors(arguments, message):
    from arm_rostools.launch import load_description

    with pytest.raises(GraphError) as exc:
        load_description("arm_bringup.launch.pipeline", arguments)
    text = str(exc.value)
    assert message in text and "\n" not in text
    assert text.startswith("arm_bringup.launch.pipeline: ")


def test_arm_launch_takes_the_description_and_its_arguments(capsys, tmp_path):
    from arm_bringup.cli.main import main

    assert main(["launch", "arm_bringup.launch.pipeline", "--show-args"]) == 0
    shown = capsys.readouterr().out.split()
    assert shown == ["output:=''", "preset:='collective_pilot'", "cockpit:='collective'",
                     "tlam:='0'", "srs_gamma:='0'"]
    assert main(["launch", "arm_bringup.launch.pipeline", "tlam:=2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "tlam:=2 must lie in [0, 1]" in err
    assert main(["launch", "arm_bringup.launch.pipeline", "tlam=0.5"]) == 2
    assert "write NAME:=VALUE" in capsys.readouterr().err
    yaml_graph = tmp_path / "g.yaml"
    yaml_graph.write_text("nodes:\n  - name: a\n    module: json.tool\n")
    assert main(["launch", str(yaml_graph), "x:=1"]) == 2
    assert "a YAML graph takes no launch arguments" in capsys.readouterr().err


def test_a_description_file_defines_generate_graph(tmp_path):
    from arm_rostools.launch import load_description

    good = tmp_path / "two.py"
    good.write_text("from arm_rostools.launch import Graph, NodeSpec\n\n"
                    "def generate_graph(n='2'):\n"
                    "    return Graph([NodeSpec(f'n{i}', module='json.tool') "
                    "for i in range(int(n))])\n")
    assert [n.name for n in load_description(good, {"n": "3"}).nodes] == ["n0", "n1", "n2"]
    bad = tmp_path / "none.py"
    bad.write_text("x = 1\n")
    with pytest.raises(GraphError, match="defines no generate_graph"):
        load_description(bad)
    with pytest.raises(GraphError, match="no such file"):
        load_description(tmp_path / "missing.py")


# -- the harness with a ROS graph --------------------------------------------------------------

@pytest.mark.ros
@pytest.mark.integration
def test_the_harness_records_what_the_batch_path_computes(tmp_path):
    """Three seconds of the sample through the harness: every per-sample topic of its bag
    holds the batch path's bytes, the collector got the one frozen instant, the output wait
    finds a recorder line and times out on a line nobody prints, and after the block every
    node exited 0."""
    from arm_bringup.batch import process
    from arm_bringup.testing import pipeline
    from arm_rostools.testing import WaitTimeout

    log = short_log(tmp_path, 300)  # 2991 samples at 1 kHz
    with pipeline(log, record=tmp_path / "bag") as p:
        assert p.samples == 2991
        p.wait_until_processed(timeout=300)
        levers = p.collector.wait_for("/arm/impedance/lever", count=1, timeout=30)
        found = p.assert_wait_for("recorder", r"Subscribed to topic '(/arm/impedance/\w+)'")
        assert found.group(1).startswith("/arm/impedance/")
        with pytest.raises(WaitTimeout, match="printed no line matching"):
            p.assert_wait_for("arm_ik", r"no node prints this", timeout=0.3)
        with pytest.raises(AssertionError, match="has not stopped"):
            p.assert_exit_codes()
    p.assert_exit_codes()
    assert set(p.exit_codes) == {*PIPELINE.stage_names, "recorder", "player"}
    assert len(levers) == 1 and levers[0].name[0] == "k_lever"
    batch = process(log, tmp_path / "batch").output
    # the sample has the airframe's motion: its topic too, one message per sample
    per_sample = [*PIPELINE.per_sample_topics(), "/airframe/acceleration"]
    recorded = bag_payloads(p.bag, per_sample)
    assert len(recorded["/airframe/acceleration"]) == 2991
    assert recorded == bag_payloads(batch, per_sample)


@pytest.mark.ros
@pytest.mark.integration
def test_a_stage_that_dies_fails_the_block_naming_it(tmp_path):
    """The grip out of reach: the IK node exits 1 at its first sample; the wait ends at once
    with GraphFailed naming it, and its exit code is refused after the block."""
    from arm_bringup.testing import pipeline
    from arm_rostools.testing import GraphFailed

    with pytest.raises(GraphFailed, match="arm_ik") as exc:
        with pipeline(short_log(tmp_path, 30), cockpit=str(unreachable_cockpit(tmp_path))) as p:
            p.wait_until_processed(timeout=120)
    assert "beyond the arm's reach" in str(exc.value)
    assert p.exit_codes["arm_ik"] == 1
    with pytest.raises(GraphFailed, match=re.escape("'arm_ik': 1")):
        p.assert_exit_codes()


@pytest.mark.ros
@pytest.mark.integration
def test_the_example_of_the_docs_passes_when_pasted_into_a_file(tmp_path):
    """The code block of docs/rostools/testing.md, "The pipeline in a test", written to a new
    file and run by pytest from the repository's root, as the docs say."""
    text = DOCS.read_text()
    section = text.split("## The pipeline in a test", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    pasted = tmp_path / "test_my_pipeline.py"
    pasted.write_text(code)
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        str(pasted)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "1 passed" in r.stdout
