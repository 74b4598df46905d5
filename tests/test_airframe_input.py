"""The airframe's vertical acceleration as a pipeline input (issue 22 item 4): imported from a
log's airframe displacement onto /airframe/acceleration, paired by the dynamics and impedance
stages as the base acceleration (inertial field g − a), in batch and live alike; a log without
the column, or --no-airframe, runs as the cockpit standing still."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLE, bag_payloads, short_log

from arm_bringup.batch import process
from arm_bringup.inputs import read_collective
from arm_pipeline import topics as T
from arm_pipeline.codecs import airframe, kinematics
from arm_pipeline.errors import MessageContractError
from arm_rostools.bags import BagReader

G = 9.80665


def test_the_message_round_trips_and_its_contract_is_checked():
    data = airframe.encode(1_234_000_000, -0.75)
    assert airframe.decode(data) == (1_234_000_000, -0.75)
    from geometry_msgs.msg import AccelStamped
    from rclpy.serialization import deserialize_message, serialize_message

    msg = deserialize_message(data, AccelStamped)
    assert msg.header.frame_id == "cockpit" and msg.accel.linear.z == -0.75
    msg.accel.linear.x = 0.1
    with pytest.raises(MessageContractError, match="only the vertical acceleration"):
        airframe.decode(serialize_message(msg))
    msg.accel.linear.x, msg.header.frame_id = 0.0, "base_link"
    with pytest.raises(MessageContractError, match="frame 'base_link'"):
        airframe.decode(serialize_message(msg))
    msg.header.frame_id, msg.accel.linear.z = "cockpit", float("nan")
    with pytest.raises(MessageContractError, match="not finite"):
        airframe.decode(serialize_message(msg))


def test_a_log_s_airframe_acceleration_is_one_message_per_sample():
    """The sample's airframe_z_m, filtered and differentiated by the import: one message at
    every lever stamp, carrying the trace's own a_z."""
    from arm_bringup.logs import import_log

    src = read_collective(SAMPLE)
    trace = import_log(SAMPLE)
    assert len(src.airframe) == len(src.messages) == len(trace)
    decoded = [airframe.decode(d) for d in src.airframe]
    assert [s for s, _ in decoded] == [s.stamp_ns for s, _ in src.messages]
    assert np.array_equal([a for _, a in decoded], trace.airframe_acc)
    assert 0.3 < np.abs(trace.airframe_acc).max() < 5.0  # m/s²: a real, small motion


def test_the_dynamics_stage_solves_each_sample_in_the_cockpit_s_field():
    """Paired by stamp: the kinematics alone compute nothing; with its airframe message the
    sample's torques are StaticOptimisation's with that base acceleration. At a static posture
    the torque is gravity's in g − a, so an upward 4 m/s² scales it by (g + 4)/g."""
    from arm_dynamics.stage import DynamicsConfig, DynamicsStage
    from arm_pipeline.codecs import dynamics as joint_state

    stage = DynamicsStage(DynamicsConfig(airframe_acceleration=True, marker_rate=-1.0))
    still = DynamicsStage(DynamicsConfig(marker_rate=-1.0))
    q = np.array([0.3, 0.2, 0.1, 0.9, 0.4, 0.1, 0.0])
    kin = kinematics.encode(kinematics.JointKinematics(1_000_000, stage.joints, q, np.zeros(7),
                                                       np.zeros(7)))
    assert stage.offer(T.JOINT_KINEMATICS, kin) == []  # waits for its airframe part
    out = dict(stage.offer(T.AIRFRAME_ACCELERATION, airframe.encode(1_000_000, 4.0)))
    torque = joint_state.decode(out[T.JOINT_TORQUES], T.JOINT_TORQUES).effort
    base = dict(still.offer(T.JOINT_KINEMATICS, kin))
    torque0 = joint_state.decode(base[T.JOINT_TORQUES], T.JOINT_TORQUES).effort
    np.testing.assert_allclose(torque, torque0 * (G + 4.0) / G, rtol=1e-12, atol=1e-12)
    expected = still.optimisation.solve(q, np.zeros(7), np.zeros(7), [0.0, 0.0, 4.0])
    np.testing.assert_array_equal(torque, expected.torque)


def test_the_impedance_stage_takes_gravity_s_stiffness_in_the_same_field():
    """At a frozen instant with its airframe message, gravity's stiffness K_g (reported apart
    from the thesis' K_θ, and in every variant with it) is the linearisation's with that base
    acceleration: K_g scales with the field's size, (g − 3)/g for a 3 m/s² downward motion; the
    published lever model, the thesis' K_θ, does not depend on it at given activations."""
    from arm_impedance.linearisation import linearise
    from arm_impedance.stage import ImpedanceConfig, ImpedanceStage
    from arm_pipeline.codecs import dynamics as joint_state
    from arm_pipeline.codecs import impedance as codec

    def instant(config):
        stage = ImpedanceStage(config)
        kin = kinematics.encode(kinematics.JointKinematics(0, stage.joints, q, np.zeros(7),
                                                           np.zeros(7)))
        act = joint_state.encode_activations(0, stage.muscles, a, np.zeros(25))
        out = stage.offer(T.JOINT_KINEMATICS, kin) + stage.offer(T.MUSCLE_ACTIVATIONS, act)
        if config.airframe_acceleration:
            assert out == []  # waits for its airframe part
            out = stage.offer(T.AIRFRAME_ACCELERATION, airframe.encode(0, -3.0))
        return stage, dict(out)

    q = np.array([0.3, 0.2, 0.1, 0.9, 0.4, 0.1, 0.0])
    a = np.full(25, 0.05)
    stage, moving = instant(ImpedanceConfig(airframe_acceleration=True, frozen_first=0.0))
    still_stage, still = instant(ImpedanceConfig(frozen_first=0.0))
    k_g = stage.last_result.impedance.joint.gravity
    direct = linearise(stage.model, q, np.zeros(7), a, stage.lever_twist(q),
                       base_acceleration=[0.0, 0.0, -3.0])
    np.testing.assert_array_equal(k_g, direct.joint.gravity)
    np.testing.assert_allclose(k_g, still_stage.last_result.impedance.joint.gravity
                               * (G - 3.0) / G, rtol=1e-12, atol=1e-12)
    assert moving[T.IMPEDANCE_VARIANTS] != still[T.IMPEDANCE_VARIANTS]
    assert codec.decode_lever(moving[T.IMPEDANCE_LEVER]).stiffness == \
        codec.decode_lever(still[T.IMPEDANCE_LEVER]).stiffness


@pytest.mark.integration
def test_arm_process_records_it_and_no_airframe_equals_a_log_without_the_column(tmp_path):
    """With the column the bag has /airframe/acceleration and its metadata says so; a log
    without the column, and --no-airframe on the log with it, give the same bytes on every
    arm topic (the cockpit standing still), and differ from the default run."""
    log = short_log(tmp_path, 300)
    lines = log.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time,"))
    bare = tmp_path / "bare.csv"
    bare.write_text("\n".join([*lines[:header], "time,collective_percent",
                               *(",".join(x.split(",")[:2]) for x in lines[header + 1:])]) + "\n")
    with_it = process(log, tmp_path / "with").output
    without = process(log, tmp_path / "without",
                      parameters={"airframe_acceleration": False}).output
    no_column = process(bare, tmp_path / "bare").output
    reader = BagReader(with_it)
    assert reader.custom_metadata["airframe_acceleration"] == "True"
    counts = {t.name: t.count for t in reader.topics}
    assert counts[T.AIRFRAME_ACCELERATION] == counts[T.COLLECTIVE] == 2991
    assert T.AIRFRAME_ACCELERATION not in {t.name for t in BagReader(no_column).topics}
    assert "airframe_acceleration" not in BagReader(no_column).custom_metadata
    arm = [T.JOINT_TORQUES, T.MUSCLE_ACTIVATIONS, T.IMPEDANCE_LEVER, T.IMPEDANCE_VARIANTS]
    assert bag_payloads(without, arm) == bag_payloads(no_column, arm)
    assert bag_payloads(with_it, [T.JOINT_TORQUES]) != bag_payloads(no_column, [T.JOINT_TORQUES])
    # the studies rebuild a run's instants with its airframe messages (the lever bytes match)
    from arm_bringup.studies.bounce.compute import analyse_run
    from arm_coupling.rotorcraft import load_rotorcraft

    assert len(analyse_run(with_it, load_rotorcraft("bo105")).instants) == 1
    # the comparison's "without" is what a --no-airframe run records, to the QP's tolerance
    # (its own solve at the instant, not warm-started along the trace)
    from arm_bringup.studies.airframe import compare
    from arm_pipeline.codecs import impedance as codec

    row, = compare(with_it)
    recorded = codec.decode_lever(next(BagReader(without).messages([T.IMPEDANCE_LEVER])).data)
    assert row.k_without == pytest.approx(recorded.stiffness, rel=1e-6)
    again = codec.decode_lever(next(BagReader(with_it).messages([T.IMPEDANCE_LEVER])).data)
    assert row.k_with == again.stiffness and row.t == pytest.approx(2.5)
    assert compare(without) == []
    # arm study airframe writes the run's table; its report shows it, and the lever figure's
    # CSV carries a_z beside the lever, sample by sample
    from conftest import run_study_cli

    from arm_bringup.studies.report.page import write_report

    assert run_study_cli(["study", "airframe", str(with_it)]) == 0
    index = write_report(with_it, tmp_path / "report")
    text = index.read_text()
    assert 'id="airframe"' in text and "arm study airframe" in text
    lever_csv = (tmp_path / "report" / "lever.csv").read_text().splitlines()
    assert lever_csv[0].endswith(",airframe acceleration [m/s^2]") and len(lever_csv) == 2992
    first = airframe.decode(next(BagReader(with_it).messages([T.AIRFRAME_ACCELERATION])).data)
    assert float(lever_csv[1].split(",")[-1]) == first[1]


def test_asking_for_it_without_airframe_data_is_refused(tmp_path):
    from arm_bringup.errors import ParameterError

    log = tmp_path / "bare.csv"
    log.write_text("time,collective_percent\n" + "".join(f"{k * 0.01:.2f},50\n"
                                                         for k in range(50)))
    with pytest.raises(ParameterError, match="no airframe motion"):
        process(log, tmp_path / "out", parameters={"airframe_acceleration": True})
    assert not (tmp_path / "out").exists()
