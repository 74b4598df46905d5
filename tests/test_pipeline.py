"""The pipeline description: a stage added through it alone runs in the batch path and in the
live graph (no edit to arm_bringup.batch or arm_bringup.live), and a broken description is
refused before anything runs."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import pytest
from conftest import bag_payloads, short_log

from arm_bringup.batch import process
from arm_bringup.live import run
from arm_bringup.stages import PIPELINE, Pipeline, PipelineDescriptionError, StageEntry
from arm_rostools.bags import verify

HELPERS = Path(__file__).parent / "ros_helpers"
PASSTHROUGH = "/test/passthrough"
PAIRED = "/test/paired"


@pytest.fixture
def extended(monkeypatch):
    """PIPELINE plus the pass-through stage of tests/ros_helpers (importable here and, via
    PYTHONPATH, in its node process)."""
    monkeypatch.syspath_prepend(str(HELPERS))
    path = os.pathsep.join([str(HELPERS), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    entry = StageEntry("passthrough_stage:PassThroughStage",
                       node={"module": "arm_pipeline.node",
                             "args": ["passthrough_stage:PassThroughStage"],
                             "env": {"PYTHONPATH": path}})
    return PIPELINE.extended(entry)


def _helper_entry(stage: str) -> StageEntry:
    path = os.pathsep.join([str(HELPERS), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return StageEntry(stage, node={"module": "arm_pipeline.node", "args": [stage],
                                   "env": {"PYTHONPATH": path}})


@pytest.fixture
def paired(monkeypatch):
    """PIPELINE plus the paired-input stage of tests/ros_helpers (kinematics + joint states)."""
    monkeypatch.syspath_prepend(str(HELPERS))
    return PIPELINE.extended(_helper_entry("paired_stage:PairedStage"))


def test_the_description_derives_topics_checks_and_errors(extended):
    assert extended.stage_names == ["arm_ik", "arm_dynamics", "arm_impedance", "passthrough"]
    assert extended.topics() == ["/inceptor/collective", "/airframe/acceleration",
                                 "/arm/joint_states",
                                 "/arm/joint_kinematics", "/arm/muscles/markers",
                                 "/diagnostics", "/arm/joint_torques", "/arm/muscle_activations",
                                 "/arm/reserve_torques", "/arm/impedance/lever",
                                 "/arm/impedance/stiffness", "/arm/impedance/damping",
                                 "/arm/impedance/variants", PASSTHROUGH]
    assert extended.per_sample_topics() == ["/inceptor/collective", "/arm/joint_states",
                                            "/arm/joint_kinematics", "/arm/joint_torques",
                                            "/arm/muscle_activations", "/arm/reserve_torques",
                                            PASSTHROUGH]
    assert extended.type_name(PASSTHROUGH) == "trajectory_msgs/msg/JointTrajectory"
    assert PIPELINE.topics() == extended.topics()[:-1]  # the default is untouched


def test_the_added_stage_follows_the_documented_steps(extended):
    """docs/architecture.md, "Adding a stage": what applies to a stage without kernels."""
    from arm_bringup.compile import KERNELS
    from arm_bringup.stages import settings

    last = extended.entries[-1]
    stage = last.stage_type
    # 1: its own topic's contract, declared by the stage
    assert [c.name for c in stage.contracts] == [PASSTHROUGH]
    # 2: no node module of its own: the generic runner with the stage path
    assert last.node_launch()["module"] == "arm_pipeline.node"
    # 3: no kernels, so no entry in the kernel table (nothing for the compile to keep)
    assert stage.__module__.split(".")[0] not in {e.name for e in KERNELS}
    # 4: the run settings reach only the Config fields a stage declares: none here
    assert last.parameters_for(settings()) == {}
    # 5: the last stage reads a per-sample topic (the run follows its samples_processed)
    assert all(extended.contract(t).per_sample for t in stage.input_topics())


def test_a_stage_whose_input_nobody_produces_is_refused(extended):
    with pytest.raises(PipelineDescriptionError, match="reads /arm/joint_kinematics, which "
                                                       "no earlier stage produces"):
        Pipeline((extended.entries[-1],))
    with pytest.raises(PipelineDescriptionError, match="not unique"):
        PIPELINE.extended(PIPELINE.entries[0])


def test_settings_reach_only_the_stages_that_have_them(extended):
    ik, dynamics, impedance, passthrough = extended.entries
    settings = {"preset": "ectomorph", "cockpit": "collective", "trunk_pitch_deg": 10.0,
                "lever_axis": (0.0, -1.0, 0.0)}
    # the IK's fixed parameter (markers off) stays; a setting a stage lacks is not passed
    assert ik.parameters_for(settings) == {"markers": False, "preset": "ectomorph",
                                           "cockpit": "collective"}
    assert dynamics.parameters_for(settings) == {"preset": "ectomorph",
                                                 "trunk_pitch_deg": 10.0}
    assert impedance.parameters_for(settings) == {"preset": "ectomorph",
                                                  "trunk_pitch_deg": 10.0,
                                                  "lever_axis": (0.0, -1.0, 0.0)}
    assert passthrough.parameters_for(settings) == {}
    assert ik.build(settings).config.preset == "ectomorph"


def test_a_paired_input_must_be_produced_earlier(paired, monkeypatch):
    from paired_stage import PairedStage

    assert paired.per_sample_topics()[-1] == PAIRED
    assert PairedStage.input_topics() == ("/arm/joint_kinematics", "/arm/joint_states")

    class Early(PairedStage):
        paired_inputs = ("/arm/muscle_activations",)

    monkeypatch.setattr("paired_stage.PairedStage", Early)
    with pytest.raises(PipelineDescriptionError, match="reads /arm/muscle_activations"):
        Pipeline((PIPELINE.entries[0], _helper_entry("paired_stage:PairedStage")))


@pytest.fixture(scope="module")
def added_runs(tmp_path_factory):
    """One batch run and one live run of PIPELINE plus both helper stages (the pass-through
    after the impedance, the paired-input stage reading two earlier topics), on 1 s of the
    sample: what the two tests below read (each live graph costs about 20 s of start-up)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(HELPERS))
        pipeline = PIPELINE.extended(_helper_entry("passthrough_stage:PassThroughStage"),
                                     _helper_entry("paired_stage:PairedStage"))
        tmp = tmp_path_factory.mktemp("added")
        log = short_log(tmp, 100)  # 1 s at 100 Hz -> 991 samples at 1 kHz
        batch = process(log, tmp / "batch", pipeline=pipeline)
        live = run(log, tmp / "live", rate=1000.0, pipeline=pipeline)
        yield pipeline, batch, live


@pytest.mark.ros
def test_a_stage_with_paired_inputs_runs_in_the_batch_and_the_live_path(added_runs):
    """Every sample paired with its own stamp's joint states, live (arrival order of two
    topics from one node) as in the batch path: the same bytes."""
    pipeline, batch, live = added_runs
    n = batch.counts["/inceptor/collective"]
    assert batch.counts[PAIRED] == n
    b = bag_payloads(batch.output, pipeline.per_sample_topics())
    assert b[PAIRED] == b["/arm/joint_kinematics"]
    assert not live.problems, live.text()
    assert live.counts[PAIRED] == n
    assert bag_payloads(live.output, pipeline.per_sample_topics()) == b


@pytest.mark.ros
def test_an_added_stage_runs_in_the_batch_and_the_live_path(added_runs):
    pipeline, batch, live = added_runs
    n = batch.counts["/inceptor/collective"]
    assert n == 991 and batch.counts[PASSTHROUGH] == n
    b = bag_payloads(batch.output, pipeline.per_sample_topics())
    assert b[PASSTHROUGH] == b["/arm/joint_kinematics"]  # passed through unchanged
    assert [s.name for s in batch.stages] == ["arm_ik", "arm_dynamics", "arm_impedance",
                                            "passthrough", "paired"]
    assert dataclasses.astuple(batch.stage("passthrough").stats) == (n, n, 0)

    assert not live.problems, live.text()
    assert live.counts[PASSTHROUGH] == n and PASSTHROUGH in live.text()
    assert bag_payloads(live.output, pipeline.per_sample_topics()) == b
    assert verify(live.output).ok and verify(batch.output).ok
