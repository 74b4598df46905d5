"""The dynamics stage (arm_dynamics.stage): bytes in, bytes out, as the node and the batch
path run it; its outputs decoded against the ROS-free core, and its bad-input contract."""

import numpy as np
import pytest
from conftest import IK_REFERENCE
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from arm_bringup.stages import PIPELINE, settings
from arm_dynamics.optimisation import StaticOptimisation
from arm_dynamics.stage import DynamicsStage
from arm_pipeline import topics
from arm_pipeline.codecs.kinematics import JointKinematics, encode
from arm_pipeline.diagnostics import read_status
from arm_pipeline.errors import MessageContractError, SampleTimeError, StageConfigError
from arm_pipeline.markers import colours


@pytest.fixture(scope="module")
def trajectory():
    d = np.load(IK_REFERENCE)
    return d["stamp_ns"][:50], d["q"][:50], d["qd"][:50], d["qdd"][:50]


def stage():
    """The stage as the pipeline builds it for the shipped collective run."""
    return next(e for e in PIPELINE.entries if e.name == "arm_dynamics").build(settings())


def message(st, stamp, q, qd, qdd, names=None):
    return encode(JointKinematics(int(stamp), tuple(names or st.joints), q, qd, qdd))


def by_topic(outputs):
    out = {}
    for topic, data in outputs:
        out.setdefault(topic, []).append(data)
    return out


def test_outputs_are_the_core_solution_with_the_input_stamp(trajectory):
    st = stage()
    core = StaticOptimisation(st.model)
    for stamp, q, qd, qdd in zip(*trajectory):
        out = by_topic(st.process(message(st, stamp, q, qd, qdd)))
        ref = core.solve(q, qd, qdd)
        torques = deserialize_message(out[topics.JOINT_TORQUES][0], JointState)
        acts = deserialize_message(out[topics.MUSCLE_ACTIVATIONS][0], JointState)
        reserves = deserialize_message(out[topics.RESERVE_TORQUES][0], JointState)
        for msg in (torques, acts, reserves):
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == stamp
            assert msg.header.frame_id == topics.WORLD_FRAME
        assert tuple(torques.name) == st.joints == tuple(reserves.name)
        assert tuple(acts.name) == st.muscles
        np.testing.assert_array_equal(torques.effort, ref.torque)
        np.testing.assert_array_equal(acts.position, ref.activation)
        np.testing.assert_array_equal(acts.effort, ref.force)
        np.testing.assert_array_equal(reserves.effort, ref.reserve)
        assert len(torques.position) == len(torques.velocity) == len(acts.velocity) == 0
    assert st.stats.processed == len(trajectory[0])


def test_the_seat_places_the_arm_as_the_ik_does():
    # the recline turns gravity in the shoulder frame: the stage must use the cockpit's
    from arm_ik.stage import IKStage

    ik = IKStage()
    st = stage()
    q = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
    np.testing.assert_array_equal(st.model.gravity_torque(q), ik.model.gravity_torque(q))
    assert st.config.trunk_pitch_deg == 10.0 and st.config.side == "left"
    # and the node's defaults are the default cockpit's, as the IK's are
    default = DynamicsStage()
    np.testing.assert_array_equal(default.model.gravity_torque(q), ik.model.gravity_torque(q))


def test_markers_are_coloured_by_activation(trajectory):
    st = stage()
    stamp, q, qd, qdd = (x[0] for x in trajectory)
    out = by_topic(st.process(message(st, stamp, q, qd, qdd)))
    markers = deserialize_message(out[topics.MARKERS][0], MarkerArray)
    acts = deserialize_message(out[topics.MUSCLE_ACTIVATIONS][0], JointState)
    muscles = next(m for m in markers.markers if m.ns == "arm/muscles")
    got = np.array([[c.r, c.g, c.b, c.a] for c in muscles.colors[::2]], dtype=np.float32)
    np.testing.assert_array_equal(got, colours(np.array(acts.position), 0.0, 1.0))


def report(data):
    return read_status(deserialize_message(data, DiagnosticArray), DynamicsStage.diagnostic_name)


@pytest.mark.parametrize("case, error, words", [
    ("names", MessageContractError, "joint names"),
    ("count", MessageContractError, "joint"),
    ("nan", Exception, "not finite"),
    ("backwards", SampleTimeError, "not increasing")])
def test_bad_input_publishes_nothing_and_an_error_naming_it(trajectory, case, error, words):
    st = stage()
    stamp, q, qd, qdd = (x[1] for x in trajectory)
    st.process(message(st, stamp, q, qd, qdd))
    bad = {"names": lambda: message(st, stamp + 10**6, q, qd, qdd,
                                    names=[n + "_x" for n in st.joints]),
           "count": lambda: encode(JointKinematics(stamp + 10**6, st.joints[:6], q[:6], qd[:6],
                                                   qdd[:6])),
           "nan": lambda: message(st, stamp + 10**6, q, np.r_[np.nan, qd[1:]], qdd),
           "backwards": lambda: message(st, stamp - 10**6, q, qd, qdd)}[case]()
    with pytest.raises(st.sample_errors(), match=words) as caught:
        st.process(bad)
    assert isinstance(caught.value, error)
    status = report(st.error_report(caught.value))
    assert status.level == "ERROR" and words in status.message
    # and the stage goes on with good samples afterwards
    out = by_topic(st.process(message(st, stamp + 2 * 10**6, q, qd, qdd)))
    assert topics.MUSCLE_ACTIVATIONS in out


def test_reserves_are_reported_in_the_diagnostics(trajectory):
    st = stage()
    stamp, q, qd, qdd = (x[2] for x in trajectory)
    qdd = qdd + np.array([0.0, 0.0, 0.0, 500.0, 0.0, 0.0, 0.0])
    out = by_topic(st.process(message(st, stamp, q, qd, qdd)))
    reserves = deserialize_message(out[topics.RESERVE_TORQUES][0], JointState)
    assert np.abs(reserves.effort).max() > 10.0
    status = report(out[topics.DIAGNOSTICS][0])
    assert status.level == "WARN" and "muscles fall short on 1 samples" in status.message
    assert float(status.values["max_reserve_torque"]) == pytest.approx(
        np.abs(reserves.effort).max(), rel=1e-3)
    assert int(status.values["samples_with_reserves"]) == 1


def test_a_qp_failure_publishes_the_reserve_solution_and_says_so(trajectory):
    st = stage()
    stamp, q, qd, qdd = (x[3] for x in trajectory)
    st.process(message(st, stamp, q, qd, qdd))
    # a real failure: daqp stopped by its iteration limit on a cold start
    st.optimisation = StaticOptimisation(st.model, iteration_limit=1)
    out = by_topic(st.process(message(st, stamp + 10**6, q, qd, qdd)))
    acts = deserialize_message(out[topics.MUSCLE_ACTIVATIONS][0], JointState)
    reserves = deserialize_message(out[topics.RESERVE_TORQUES][0], JointState)
    torques = deserialize_message(out[topics.JOINT_TORQUES][0], JointState)
    np.testing.assert_array_equal(acts.position, 0.0)
    np.testing.assert_allclose(reserves.effort,
                               np.array(torques.effort) - st.optimisation.passive_torque,
                               atol=1e-12)
    status = report(out[topics.DIAGNOSTICS][-1])  # immediately, at that sample
    assert status.level == "WARN" and "QP failed on 1 samples" in status.message
    assert "reserve solution" in status.message and status.values["qp_last_exitflag"] == "-4"


def test_weights_are_an_array_parameter():
    values = [1.0] * 25
    values[3] = 4
    st = DynamicsStage.from_parameters(muscle_weights=values, side="left")
    assert st.optimisation.weights[3] == 4.0
    with pytest.raises(StageConfigError, match="25 float"):
        DynamicsStage.from_parameters(muscle_weights=[1.0] * 24)
