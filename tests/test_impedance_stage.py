"""The impedance stage (arm_impedance.stage): kinematics and activations in, paired by stamp;
at the frozen instants the lever model and the hand's K and R out, decoded against the ROS-free
core; its schedule, its TLAM level and its bad-input contract."""

import dataclasses

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from arm_bringup.stages import PIPELINE, settings
from arm_impedance import stage as stage_module
from arm_impedance.errors import ImpedanceConfigError
from arm_impedance.linearisation import linearise
from arm_impedance.stage import COLLECTIVE_AXIS, COLLECTIVE_PIVOT, ImpedanceStage
from arm_impedance.tlam import sweep
from arm_impedance.variants import variants
from arm_pipeline import topics
from arm_pipeline.codecs import impedance as codec
from arm_pipeline.codecs.dynamics import encode_activations
from arm_pipeline.codecs.kinematics import JointKinematics, encode
from arm_pipeline.diagnostics import read_status
from arm_pipeline.errors import MessageContractError, SampleTimeError, StageConfigError

OUTPUTS = (topics.IMPEDANCE_LEVER, topics.IMPEDANCE_STIFFNESS, topics.IMPEDANCE_DAMPING,
           topics.IMPEDANCE_VARIANTS)


def build(**parameters):
    """The stage as the pipeline builds it for the shipped collective run (plus overrides)."""
    entry = next(e for e in PIPELINE.entries if e.name == "arm_impedance")
    return entry.build(settings(**parameters))


def messages(st, stamp, q, qd, a, muscles=None):
    kin = encode(JointKinematics(int(stamp), st.joints, q, qd, np.zeros(7)))
    act = encode_activations(int(stamp), muscles or st.muscles, a, np.zeros(len(a)))
    return kin, act


def feed(st, stamp, q, qd, a, activations_first=False):
    kin, act = messages(st, stamp, q, qd, a)
    order = [(topics.MUSCLE_ACTIVATIONS, act), (topics.JOINT_KINEMATICS, kin)]
    if not activations_first:
        order.reverse()
    out = []
    for topic, data in order:
        out += st.offer(topic, data)
    return out


def by_topic(outputs):
    out = {}
    for topic, data in outputs:
        out.setdefault(topic, []).append(data)
    return out


def test_the_pipeline_stage_reads_kinematics_and_activations_and_has_the_cockpit_s_lever():
    st = build()
    # its node subscribes to the airframe's acceleration too; this configuration needs only
    # the kinematics and the activations to complete a sample
    assert st.input_topics() == (topics.JOINT_KINEMATICS, topics.MUSCLE_ACTIVATIONS,
                                 topics.AIRFRAME_ACCELERATION)
    assert st.required_inputs() == (topics.JOINT_KINEMATICS, topics.MUSCLE_ACTIVATIONS)
    assert PIPELINE.stage_names[-1] == "arm_impedance"
    # the node's defaults are the shipped cockpit's lever and seat, as arm run passes them
    default = ImpedanceStage()
    assert default.config.lever_pivot_m == st.config.lever_pivot_m == COLLECTIVE_PIVOT
    assert default.config.lever_axis == st.config.lever_axis == COLLECTIVE_AXIS
    assert default.config.trunk_pitch_deg == st.config.trunk_pitch_deg


def test_outputs_at_a_frozen_instant_are_the_core_linearisation(instants):
    model, (t, q, qd, a, g) = instants
    st = build()
    unstable = 0
    for i in range(len(t)):
        stamp = int(round(t[i] * 1e9))
        out = by_topic(feed(st, stamp, q[i], qd[i], a[i], activations_first=bool(i % 2)))
        assert set(out) == {*OUTPUTS, topics.DIAGNOSTICS}
        ref = linearise(model, q[i], qd[i], a[i], g[i])
        lever = codec.decode_lever(out[topics.IMPEDANCE_LEVER][0])
        assert lever.stamp_ns == stamp
        # the stage's own lever twist equals the one written from the lever's geometry
        np.testing.assert_allclose(st.lever_twist(q[i]), g[i], rtol=0, atol=1e-15)
        assert lever.stiffness == pytest.approx(ref.lever.stiffness, rel=1e-12)
        assert lever.damping == pytest.approx(ref.lever.damping, rel=1e-12)
        assert lever.inertia == pytest.approx(ref.lever.inertia, rel=1e-12)
        assert lever.natural_frequency == pytest.approx(ref.lever.natural_frequency, rel=1e-12)
        assert lever.damping_ratio == pytest.approx(ref.lever.damping_ratio, rel=1e-12)
        for topic, matrix in ((topics.IMPEDANCE_STIFFNESS, ref.hand.stiffness),
                              (topics.IMPEDANCE_DAMPING, ref.hand.damping)):
            got_stamp, got = codec.decode_matrix(out[topic][0], topic)
            assert got_stamp == stamp
            np.testing.assert_allclose(got, matrix, rtol=1e-12, atol=1e-12 * abs(matrix).max())
        # every linearisation term, the core's, on its own topic
        terms = variants(ref)
        table = codec.decode_variants(out[topics.IMPEDANCE_VARIANTS][0])
        assert table.stamp_ns == stamp
        np.testing.assert_allclose(table.column("k_lever"), terms.lever_stiffness, rtol=1e-12)
        np.testing.assert_allclose(table.column("lowest_stiffness"), terms.lowest_stiffness,
                                   rtol=1e-12)
        np.testing.assert_allclose(table.values[:, 5:], terms.hand_stiffness_eigenvalues,
                                   rtol=1e-12, atol=1e-9)
        unstable += not terms.stable[-1]
        report = read_status(deserialize_message(out[topics.DIAGNOSTICS][-1], DiagnosticArray),
                             st.diagnostic_name)
        # flagged, not hidden: WARN once the full static stiffness fails on the lever
        assert report.level == ("WARN" if unstable else "OK"), report.message
        assert report.values["instants_not_statically_stable"] == str(unstable)
        if unstable:
            assert "not positive on the lever" in report.message
        assert float(report.values["k_lever_full"]) == pytest.approx(
            terms.lever_stiffness[-1], rel=1e-3)
        assert float(report.values["k_lever"]) == pytest.approx(ref.lever.stiffness, rel=1e-3)
        eig = [float(report.values[f"stiffness_eigenvalue_{j}"]) for j in range(1, 7)]
        np.testing.assert_allclose(eig, ref.hand.stiffness_eigenvalues, rtol=1e-3)
        sv = [float(report.values[f"damping_singular_value_{j}"]) for j in range(1, 7)]
        np.testing.assert_allclose(sv, ref.hand.damping_singular_values, rtol=1e-3)
        # the geometric term is reported apart: with it the joint stiffness is indefinite
        assert float(report.values["joint_stiffness_with_geometric_min_eigenvalue"]) < 0.0
        assert float(report.values["joint_stiffness_min_eigenvalue"]) > 0.0
    assert st.instants == len(t) and st.last_result.stamp_ns == int(round(t[-1] * 1e9))


def test_the_messages_are_labelled_and_typed_as_the_topics_say(instants):
    model, (t, q, qd, a, g) = instants
    st = build()
    out = by_topic(feed(st, 2_500_000_000, q[0], qd[0], a[0]))
    lever = deserialize_message(out[topics.IMPEDANCE_LEVER][0], JointState)
    assert tuple(lever.name) == codec.LEVER_NAMES and lever.header.frame_id == "cockpit"
    assert len(lever.velocity) == len(lever.effort) == 0
    k = deserialize_message(out[topics.IMPEDANCE_STIFFNESS][0], Float64MultiArray)
    assert [d.size for d in k.layout.dim] == [6, 6] and [d.stride for d in k.layout.dim] == [36, 6]
    assert k.layout.dim[0].label.endswith("stamp_ns=2500000000")
    assert "grip" in k.layout.dim[0].label and "displacement" in k.layout.dim[1].label
    r = deserialize_message(out[topics.IMPEDANCE_DAMPING][0], Float64MultiArray)
    assert "velocity" in r.layout.dim[1].label
    # row-major: element (i, j) at i * 6 + j, and the matrix is not symmetric by accident
    ref = linearise(model, q[0], qd[0], a[0], g[0]).hand.stiffness
    assert k.data[0 * 6 + 3] == pytest.approx(ref[0, 3], rel=1e-12)


def stream(st, q, qd, a, stamps):
    """Feed the same posture at every stamp; the stamps of the instants computed."""
    done = []
    for stamp in stamps:
        if topics.IMPEDANCE_LEVER in by_topic(feed(st, int(stamp), q, qd, a)):
            done.append(int(stamp))
    return done


def test_the_schedule_is_every_5_s_from_2_5_s_and_optionally_every_n_samples(instants):
    model, (t, q, qd, a, g) = instants
    stamps = np.arange(0, 12_001) * 1_000_000  # 12 s at 1 kHz
    assert stream(build(), q[0], qd[0], a[0], stamps) == [2_500_000_000, 7_500_000_000]
    every = stream(build(every_samples=3000), q[0], qd[0], a[0], stamps)
    assert every == sorted({0, 3_000_000_000, 6_000_000_000, 9_000_000_000, 12_000_000_000,
                            2_500_000_000, 7_500_000_000})
    # a missing frozen sample: the first one after it
    gappy = stamps[(stamps != 2_500_000_000) & (stamps != 2_501_000_000)]
    assert stream(build(), q[0], qd[0], a[0], gappy) == [2_502_000_000, 7_500_000_000]
    only = stream(build(frozen_period=0.0, every_samples=5000), q[0], qd[0], a[0], stamps)
    assert only == [0, 5_000_000_000, 10_000_000_000]


def test_samples_between_the_instants_are_only_counted(instants):
    model, (t, q, qd, a, g) = instants
    st = build()
    assert stream(st, q[0], qd[0], a[0], np.arange(1, 2000) * 1_000_000) == []
    assert st.stats.processed == 1999 and st.unpaired == 0
    assert st.instants == 0 and st.last_result is None


def test_a_tlam_level_keeps_the_torques_and_stiffens_the_arm(instants):
    model, (t, q, qd, a, g) = instants
    i = int(np.argmin(abs(t - 27.5)))
    st = build(tlam_level=0.5)
    out = by_topic(feed(st, int(round(t[i] * 1e9)), q[i], qd[i], a[i]))
    ref = sweep(model, q[i], qd[i], a[i], g[i], levels=np.array([0.0, 0.5]))
    result = st.last_result
    assert result.k_max == pytest.approx(ref.k_max, rel=1e-12)
    _, k = codec.decode_matrix(out[topics.IMPEDANCE_STIFFNESS][0], topics.IMPEDANCE_STIFFNESS)
    np.testing.assert_allclose(k, ref.impedance.hand.stiffness[1], rtol=1e-12,
                               atol=1e-12 * abs(k).max())
    # the same joint torques from the co-contracted activations, to 1e-9 N m
    tlam = result.impedance.joint
    relaxed = result.relaxed.joint
    torque = -tlam.length_jacobian.T @ tlam.forces
    np.testing.assert_allclose(torque, -relaxed.length_jacobian.T @ relaxed.forces, rtol=0,
                               atol=1e-9)
    assert np.all(tlam.activation >= 0.0) and np.all(tlam.activation <= 1.0)
    report = read_status(deserialize_message(out[topics.DIAGNOSTICS][-1], DiagnosticArray),
                         st.diagnostic_name)
    assert float(report.values["tlam_mean_stiffness_gain"]) > 1.2
    assert float(report.values["tlam_mean_damping_gain"]) > 2.0
    assert report.values["tlam_saturating_muscle"] == model.muscle_names[ref.saturating_muscle]
    lever = codec.decode_lever(out[topics.IMPEDANCE_LEVER][0])
    assert lever.stiffness > 1.2 * result.relaxed.lever.stiffness


def test_a_negative_eigenvalue_is_flagged_not_hidden(instants, monkeypatch):
    model, (t, q, qd, a, g) = instants
    real = stage_module.linearise

    def indefinite(*args, **kwargs):
        imp = real(*args, **kwargs)
        k = imp.hand.stiffness - 2.0 * imp.hand.stiffness_eigenvalues[0] * np.eye(6) \
            - np.diag([0, 0, 0, 0, 0, 1e3])
        return dataclasses.replace(imp, hand=dataclasses.replace(imp.hand, stiffness=k))

    monkeypatch.setattr(stage_module, "linearise", indefinite)
    st = build()
    out = by_topic(feed(st, 2_500_000_000, q[0], qd[0], a[0]))
    report = read_status(deserialize_message(out[topics.DIAGNOSTICS][-1], DiagnosticArray),
                         st.diagnostic_name)
    assert report.level == "WARN" and "negative eigenvalue" in report.message
    assert report.values["instants_with_negative_eigenvalues"] == "1"
    assert float(report.values["stiffness_eigenvalue_1"]) < 0.0
    # and still published: the matrix as computed, never a cleaned one
    _, k = codec.decode_matrix(out[topics.IMPEDANCE_STIFFNESS][0], topics.IMPEDANCE_STIFFNESS)
    assert np.linalg.eigvalsh(k)[0] < 0.0


@pytest.mark.parametrize("case, error, words", [
    ("muscles", MessageContractError, "muscles"),
    ("nan", MessageContractError, "not finite"),
    ("joints", MessageContractError, "joint names"),
])
def test_bad_input_at_the_first_sample_or_an_instant_is_refused(instants, case, error, words):
    model, (t, q, qd, a, g) = instants
    st = build()
    muscles = st.muscles[::-1] if case == "muscles" else None
    qq = np.where(np.arange(7) == 2, np.nan, q[0]) if case == "nan" else q[0]
    kin, act = messages(st, 0, qq, qd[0], a[0], muscles)
    if case == "joints":
        kin = encode(JointKinematics(0, tuple(reversed(st.joints)), q[0], qd[0], np.zeros(7)))
    st.offer(topics.MUSCLE_ACTIVATIONS, act)
    with pytest.raises(error, match=words):
        st.offer(topics.JOINT_KINEMATICS, kin)


def test_time_going_backwards_is_refused(instants):
    model, (t, q, qd, a, g) = instants
    st = build()
    feed(st, 3_000_000, q[0], qd[0], a[0])
    with pytest.raises(SampleTimeError):
        feed(st, 2_000_000, q[0], qd[0], a[0])


@pytest.mark.parametrize("parameters, words", [
    ({"lever_axis": (0.0, -2.0, 0.0)}, "unit vector"),
    ({"tlam_level": 1.5}, "tlam_level"),
    ({"frozen_period": 0.0}, "no instant"),
    ({"every_samples": -1}, "every_samples"),
])
def test_bad_parameters_are_refused_with_one_line(parameters, words):
    with pytest.raises(ImpedanceConfigError, match=words):
        ImpedanceStage.from_parameters(**parameters)


def test_parameter_types_are_checked():
    with pytest.raises(StageConfigError, match="lever_pivot_m"):
        ImpedanceStage.from_parameters(lever_pivot_m=(0.0, 1.0))


def test_the_matrix_bytes_are_the_canonical_cdr_of_the_message(instants):
    from arm_rostools import cdr

    model, (t, q, qd, a, g) = instants
    k = linearise(model, q[3], qd[3], a[3], g[3]).hand.stiffness
    for topic in (topics.IMPEDANCE_STIFFNESS, topics.IMPEDANCE_DAMPING):
        data = codec.encode_matrix(topic, 17_500_000_123, k)
        assert data == cdr.serialize(codec.matrix_message(topic, 17_500_000_123, k))
        stamp, back = codec.decode_matrix(data, topic)
        assert stamp == 17_500_000_123
        np.testing.assert_array_equal(back, k)
