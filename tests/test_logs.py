"""Collective-log import (arm_bringup.logs): format, validation, thesis pre-processing, messages."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from arm_bringup import logs
from arm_bringup.errors import ArmBringupError, LogFormatError, ParameterError
from arm_bringup.logs import (
    CausalCollectiveFilter,
    CausalLowPass,
    butterworth_gain,
    butterworth_sos,
    import_log,
    preprocess,
    resample_uniform,
)
from arm_bringup.logs.sample import SAMPLE_SEED, sample_csv_text, synthesize_collective_log
from arm_rostools.cdr import CdrLayoutError, canonical

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"
REF = math.radians(17.5)


def write(tmp_path: Path, text: str, name: str = "bad.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(path, **kwargs) -> str:
    with pytest.raises(LogFormatError) as info:
        import_log(path, **kwargs)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


def sine_fit(t, y, f):
    """Amplitude and phase (of sin) of the component at f, by least squares with an offset."""
    m = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)])
    c, *_ = np.linalg.lstsq(m, y, rcond=None)
    return math.hypot(c[0], c[1]), math.atan2(c[1], c[0])


# --------------------------------------------------------------------------- the shipped sample

def test_shipped_sample_parses():
    trace = import_log(SAMPLE)
    assert len(trace) == 60001                      # 0..60 s at 1 kHz
    assert trace.t[0] == 0.0 and trace.t[-1] == pytest.approx(60.0, abs=1e-12)
    np.testing.assert_allclose(np.diff(trace.t), 1e-3, atol=1e-12)
    deg = np.degrees(trace.angle) - 17.5            # around the 50 % reference, Fig. 38
    assert -2.3 < deg.min() < -1.9 and 1.6 < deg.max() < 2.1
    assert trace.airframe_z is not None and trace.airframe_acc is not None
    assert np.all(np.isfinite(trace.rate)) and np.all(np.isfinite(trace.acceleration))
    assert np.abs(trace.rate).max() < 0.2           # rad/s: slow pilot inputs
    src = trace.source
    assert src["provenance"].startswith("SYNTHETIC DATA - NOT A RECORDING")
    assert f"seed={SAMPLE_SEED}" in src["provenance"]
    assert src["collective_column"] == "collective_percent"
    assert src["raw_samples"] == "6001" and src["rate_hz"] == "1000.0"
    assert all(isinstance(v, str) for v in src.values())


def test_shipped_sample_is_what_the_generator_makes():
    assert SAMPLE.read_text(encoding="utf-8") == sample_csv_text()
    a, b = synthesize_collective_log(), synthesize_collective_log()
    np.testing.assert_array_equal(a.collective_percent, b.collective_percent)
    manoeuvre = a.t >= 25.0
    assert np.abs(a.collective_percent[~manoeuvre]).max() < 1.5       # small corrections
    assert a.collective_percent[manoeuvre].min() < -5.5                # about -6 %
    assert a.collective_percent[manoeuvre].max() > 4.5                 # about +5 %


# --------------------------------------------------------------------------- bad input

def test_empty_file(tmp_path):
    p = write(tmp_path, "")
    assert error_of(p) == f"{p}: empty file: no header row"


def test_only_comments(tmp_path):
    p = write(tmp_path, "# provenance\n\n# more\n")
    assert error_of(p) == f"{p}: empty file: only comment lines, no header row"


def test_header_without_data(tmp_path):
    p = write(tmp_path, "# c\ntime,collective_deg\n\n")
    assert error_of(p) == f"{p}: line 2: no data rows after the header"


def test_single_row(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n")
    assert error_of(p) == f"{p}: line 2: only 1 data row: at least 2 samples are needed"


def test_missing_file(tmp_path):
    p = tmp_path / "nope.csv"
    assert error_of(p) == f"{p}: no such file"


def test_directory(tmp_path):
    assert error_of(tmp_path) == f"{tmp_path}: is a directory, not a CSV log"


def test_not_utf8(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_bytes(b"time,collective_deg\n0,17.5\n\xff\xfe\n")
    assert error_of(p) == f"{p}: line 3: not UTF-8 text (byte 0xff): not a CSV log"


def test_missing_time_column(tmp_path):
    p = write(tmp_path, "# x\nseconds,collective_deg\n0,17.5\n0.01,17.5\n")
    assert error_of(p) == (f"{p}: line 2: missing time column (expected one of time, t, "
                           "time_s)")


def test_missing_collective_column(tmp_path):
    p = write(tmp_path, "time,airframe_z_m\n0,0\n0.01,0\n")
    assert error_of(p) == (f"{p}: line 1: missing collective column (expected one of "
                           "collective_percent, collective_deg, collective_rad)")


def test_unknown_collective_column(tmp_path):
    p = write(tmp_path, "time,collective\n0,17.5\n0.01,17.5\n")
    assert error_of(p) == (f"{p}: line 1, column 2 (collective): unknown collective column "
                           "'collective' (expected exactly one of collective_percent, "
                           "collective_deg, collective_rad)")


def test_two_collective_columns(tmp_path):
    p = write(tmp_path, "time,collective_deg,collective_rad\n0,17.5,0.3\n0.01,17.5,0.3\n")
    assert error_of(p) == (f"{p}: line 1, column 3 (collective_rad): two collective columns, "
                           "'collective_deg' (column 2) and 'collective_rad': expected exactly "
                           "one")


def test_two_time_columns(tmp_path):
    p = write(tmp_path, "time,t,collective_deg\n0,0,17.5\n0.01,0.01,17.5\n")
    assert error_of(p) == (f"{p}: line 1, column 2 (t): two time columns, 'time' (column 1) "
                           "and 't': expected exactly one")


def test_duplicate_column(tmp_path):
    p = write(tmp_path, "time,collective_deg,Collective_Deg\n0,17.5,17.5\n0.01,17.5,17.5\n")
    assert error_of(p) == (f"{p}: line 1, column 3 (collective_deg): duplicate column "
                           "'collective_deg' (also column 2)")


def test_unknown_airframe_column(tmp_path):
    p = write(tmp_path, "time,collective_deg,airframe_z\n0,17.5,0\n0.01,17.5,0\n")
    assert error_of(p) == (f"{p}: line 1, column 3 (airframe_z): unknown airframe column "
                           "'airframe_z' (the airframe vertical displacement column is "
                           "'airframe_z_m', in m)")


def test_truncated_row(tmp_path):
    p = write(tmp_path, "time,collective_deg,airframe_z_m\n0,17.5,0\n0.01,17.5\n")
    assert error_of(p) == f"{p}: line 3: 2 cells, but the header (line 1) has 3"


def test_non_numeric_cell(tmp_path):
    p = write(tmp_path, "# c\ntime,collective_deg\n0,17.5\n0.01,abc\n")
    assert error_of(p) == f"{p}: line 4, column 2 (collective_deg): non-numeric value 'abc'"


def test_empty_cell(tmp_path):
    p = write(tmp_path, "time,collective_deg,airframe_z_m\n0,17.5,0\n0.01,17.5,\n")
    assert error_of(p) == f"{p}: line 3, column 3 (airframe_z_m): empty cell"


def test_nan(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n0.01,nan\n")
    assert error_of(p) == (f"{p}: line 3, column 2 (collective_deg): non-finite value 'nan' "
                           "(NaN/inf are not allowed)")


def test_inf_time(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n-Inf,17.5\n")
    assert error_of(p) == (f"{p}: line 3, column 1 (time): non-finite value '-Inf' "
                           "(NaN/inf are not allowed)")


def test_overflow_is_inf(tmp_path):
    p = write(tmp_path, "time,collective_rad\n0,0.3\n0.01,1e999\n")
    assert error_of(p) == (f"{p}: line 3, column 2 (collective_rad): value '1e999' overflows "
                           "a double (inf)")


def test_time_not_increasing(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n0.02,17.5\n0.01,17.5\n")
    assert error_of(p) == (f"{p}: line 4, column 1 (time): time not increasing: 0.01 s comes "
                           "after 0.02 s (line 3)")


def test_duplicate_times(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n0.01,17.5\n0.01,17.6\n")
    assert error_of(p) == (f"{p}: line 4, column 1 (time): duplicate time 0.01 s (same as "
                           "line 3)")


def test_gap_larger_than_limit(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n0.02,17.5\n0.52,17.5\n0.54,17.5\n")
    assert error_of(p) == (f"{p}: line 4, column 1 (time): gap of 0.5 s after 0.02 s (line 3) "
                           "exceeds the limit of 0.1 s (max_gap_s)")
    assert len(import_log(p, max_gap_s=0.5)) == 541      # the limit is a parameter
    assert error_of(p, max_gap_s=0.25).endswith("exceeds the limit of 0.25 s (max_gap_s)")


def test_negative_time(tmp_path):
    p = write(tmp_path, "t,collective_deg\n-0.5,17.5\n0.0,17.5\n")
    assert error_of(p) == (f"{p}: line 2, column 1 (t): negative time -0.5 s (times become "
                           "message stamps and must be >= 0)")


def test_degrees_in_rad_column(tmp_path):
    p = write(tmp_path, "time_s,collective_rad\n0,0.3054\n0.01,17.5\n")
    assert error_of(p) == (f"{p}: line 3, column 2 (collective_rad): collective 17.5 rad is "
                           "1002.68 deg above horizontal, outside the lever travel 0..35 deg "
                           "(margin 2 deg): wrong unit (degrees in a _rad column)?")


def test_absolute_percent_in_relative_column(tmp_path):
    p = write(tmp_path, "time,collective_percent\n0,50\n0.01,57\n")
    assert error_of(p) == (f"{p}: line 3, column 2 (collective_percent): collective 57 % of "
                           "travel around the reference is 37.45 deg above horizontal, outside "
                           "the lever travel 0..35 deg (margin 2 deg): wrong unit or scale "
                           "(percent here is relative to the 50 % reference, -50..+50)?")


def test_degrees_below_travel(tmp_path):
    p = write(tmp_path, "time,collective_deg\n0,17.5\n0.01,-3\n")
    assert error_of(p) == (f"{p}: line 3, column 2 (collective_deg): collective -3 deg is -3 "
                           "deg above horizontal, outside the lever travel 0..35 deg (margin 2 "
                           "deg): wrong unit?")
    assert len(import_log(p, range_margin_deg=3.0)) == 11  # margin is a parameter


def test_errors_are_arm_bringup_errors(tmp_path):
    p = write(tmp_path, "")
    with pytest.raises(ArmBringupError):
        import_log(p)
    with pytest.raises(ValueError):
        import_log(p)


def test_bad_rate_is_reported_before_reading(tmp_path):
    with pytest.raises(ParameterError, match=r"rate 10.0 Hz must be finite and above twice "
                                             r"the 5 Hz cut-off"):
        import_log(tmp_path / "does_not_matter.csv", rate_hz=10.0)


def test_extra_columns_and_comments_are_kept_as_metadata(tmp_path):
    p = write(tmp_path, "# sim run 7\r\nTime , Collective_Deg, pedal\r\n0,17.5,1\r\n"
                        "# mid comment\r\n0.01,17.6,2\r\n")
    trace = import_log(p)
    assert trace.source["ignored_columns"] == "pedal"
    assert trace.source["provenance"] == "sim run 7\nmid comment"
    assert trace.airframe_z is None and trace.airframe_acc is None


# --------------------------------------------------------------------------- filter

FS = 1000.0


def sine_trace(f_hz, amp_rad, duration=20.0, zero_phase=True, **kw):
    t = np.arange(int(duration * FS) + 1) / FS     # already on the output grid: no interpolation
    return preprocess(t, REF + amp_rad * np.sin(2 * np.pi * f_hz * t), FS,
                      zero_phase=zero_phase, **kw)


def test_low_frequency_sine_unit_gain_zero_phase_and_analytic_derivatives():
    f, amp = 0.5, math.radians(2.0)
    w = 2 * np.pi * f
    tr = sine_trace(f, amp)
    t = tr.t
    inner = (t >= 1.0) & (t <= t[-1] - 1.0)
    # one zero-phase pass: |H|^2; central differences: sin(wh)/(wh)
    g = butterworth_gain(f, FS) ** 2
    cd = math.sin(w / FS) / (w / FS)
    gain, phase = sine_fit(t[inner], tr.angle[inner], f)
    assert gain / amp == pytest.approx(g, abs=1e-9)
    assert 1 - g < 1.1e-4                                       # "unit gain" below 5 Hz
    assert abs(phase) < 1e-9                                    # zero phase
    # one filtering of the angle, then d differentiations (default: derivatives of the
    # filtered angle, consistent with it)
    analytic = {"angle": (tr.angle - REF, amp * np.sin(w * t), amp, 0),
                "rate": (tr.rate, amp * w * np.cos(w * t), amp * w, 1),
                "acceleration": (tr.acceleration, -amp * w * w * np.sin(w * t), amp * w * w, 2)}
    for name, (y, exact, scale, d) in analytic.items():
        err = np.abs(y - exact)[inner].max() / scale
        # stated tolerance against the analytic derivative: 5e-4 of the amplitude (interior)
        assert err < 5e-4, (name, err)
        # and exactly the known filter gains (|H|^2 per filtering, central-difference gain)
        corrected = np.abs(y - g * cd ** d * exact)[inner].max() / scale
        assert corrected < 1e-8, (name, corrected)
        _, ph = sine_fit(t[inner], y[inner], f)
        expected_ph = {"angle": 0.0, "rate": np.pi / 2, "acceleration": np.pi}[name]
        assert abs((ph - expected_ph + np.pi) % (2 * np.pi) - np.pi) < 1e-9, name


def test_edges_of_zero_phase_filter():
    """Documented edge errors (docs/log_format.md): first/last 0.1 s of a 0.5 Hz sine."""
    f, amp = 0.5, math.radians(2.0)
    w = 2 * np.pi * f
    tr = sine_trace(f, amp)
    edge = np.r_[np.arange(100), np.arange(len(tr) - 100, len(tr))]
    t = tr.t[edge]
    assert np.abs(tr.angle[edge] - REF - amp * np.sin(w * t)).max() / amp < 1e-4
    assert np.abs(tr.rate[edge] - amp * w * np.cos(w * t)).max() / (amp * w) < 5e-3
    assert np.abs(tr.acceleration[edge] + amp * w * w * np.sin(w * t)).max() / (amp * w * w) < 0.1


def test_constant_and_ramp_pass_without_edge_transient():
    t = np.arange(2001) / FS
    tr = preprocess(t, np.full_like(t, REF), FS)
    np.testing.assert_allclose(tr.angle, REF, rtol=0, atol=1e-12)   # DC gain of the SOS: 1 - 4e-13
    np.testing.assert_allclose(tr.rate, 0.0, atol=1e-10)
    ramp = preprocess(t, REF + 0.01 * t, FS)
    np.testing.assert_allclose(ramp.angle, REF + 0.01 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ramp.rate, 0.01, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ramp.acceleration, 0.0, atol=1e-6)


def test_20hz_attenuated_by_second_order_butterworth():
    amp = math.radians(1.0)
    expected = 1.0 / math.sqrt(1.0 + (math.tan(math.pi * 20 / FS) / math.tan(math.pi * 5 / FS))
                               ** 4)          # |H(20 Hz)| of the bilinear 2nd-order Butterworth
    assert expected == pytest.approx(1 / math.sqrt(257), rel=3e-3)     # analog: 1/sqrt(1+4^4)
    for zero_phase, gain in ((True, expected ** 2), (False, expected)):
        tr = sine_trace(20.0, amp, duration=10.0, zero_phase=zero_phase)
        inner = (tr.t >= 1.0) & (tr.t <= tr.t[-1] - 1.0)
        g, _ = sine_fit(tr.t[inner], tr.angle[inner], 20.0)
        assert g / amp == pytest.approx(gain, rel=1e-6), zero_phase


def test_causal_low_frequency_delay():
    tr = sine_trace(0.5, math.radians(2.0), zero_phase=False)
    late = tr.t >= 5.0
    _, phase = sine_fit(tr.t[late], tr.angle[late], 0.5)
    delay = -phase / (2 * np.pi * 0.5)
    assert delay == pytest.approx(0.045, abs=1e-3)    # sqrt(2)/(2 pi 5 Hz)


def test_airframe_acceleration():
    f, a = 0.3, 2.0
    w = 2 * np.pi * f
    t = np.arange(20001) / FS
    tr = preprocess(t, np.full_like(t, REF), FS, airframe_z=a * np.sin(w * t))
    inner = (t >= 1.0) & (t <= t[-1] - 1.0)
    err = np.abs(tr.airframe_acc + a * w * w * np.sin(w * t))[inner].max() / (a * w * w)
    assert err < 5e-4
    assert np.abs(tr.airframe_z - a * np.sin(w * t))[inner].max() / a < 1e-4


def test_unfiltered_derivatives_option():
    t = np.arange(5001) / FS
    x = REF + 0.02 * np.sin(2 * np.pi * 0.7 * t)
    tr = preprocess(t, x, FS, filter_derivatives=False)
    np.testing.assert_array_equal(tr.rate, np.gradient(tr.angle, 1 / FS, edge_order=2))
    np.testing.assert_array_equal(tr.acceleration, np.gradient(tr.rate, 1 / FS, edge_order=2))


# --------------------------------------------------------------------------- resampling, units

def test_resampling_of_linear_ramp_is_exact():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.004, 0.016, size=800)) + 0.25   # jittered ~100 Hz log
    tg, xg = resample_uniform(t, 0.3 - 0.02 * t, 1000.0)
    assert tg[0] == t[0] and tg[-1] <= t[-1] < tg[-1] + 1e-3
    np.testing.assert_allclose(np.diff(tg), 1e-3, rtol=0, atol=1e-12)
    np.testing.assert_allclose(xg, 0.3 - 0.02 * tg, rtol=0, atol=1e-14)


def test_percent_deg_rad_give_the_same_trace(tmp_path):
    t = np.arange(1501) / 100.0
    angle = REF + math.radians(2.0) * np.sin(2 * np.pi * 0.4 * t) * np.exp(-t / 10)
    deg = np.degrees(angle)
    columns = {"collective_rad": angle, "collective_deg": deg,
               "collective_percent": (deg - 17.5) / 35.0 * 100.0}
    traces = []
    for col, values in columns.items():
        text = f"time,{col}\n" + "".join(f"{float(ti)!r},{float(v)!r}\n"
                                         for ti, v in zip(t, values))
        traces.append(import_log(write(tmp_path, text, f"{col}.csv")))
    for tr in traces[1:]:
        np.testing.assert_array_equal(tr.t, traces[0].t)
        # same up to the rounding of the unit conversion (an ulp of the angle, grown by the
        # IIR filter's state and by each differentiation at 1 kHz); measured 3e-14, 5e-12
        for name, tol in (("angle", 1e-12), ("rate", 1e-10), ("acceleration", 1e-8)):
            np.testing.assert_allclose(getattr(tr, name), getattr(traces[0], name),
                                       rtol=0, atol=tol, err_msg=name)
    assert logs.percent_to_deg(-50) == 0.0 and logs.percent_to_deg(50) == 35.0


# --------------------------------------------------------------------------- causal filter

def test_causal_low_pass_sample_by_sample_equals_sosfilt():
    sos = butterworth_sos(FS)
    x = REF + 0.01 * np.random.default_rng(2).standard_normal(3000)
    f = CausalLowPass(sos)
    y = np.array([f.step(v) for v in x])
    expected, _ = signal.sosfilt(sos, x, zi=signal.sosfilt_zi(sos) * x[0])
    np.testing.assert_array_equal(y, expected)


def test_causal_chain_step_equals_block_and_sosfilt():
    sos = butterworth_sos(FS)
    x = REF + 0.01 * np.random.default_rng(3).standard_normal(2000)
    stepper = CausalCollectiveFilter(FS)
    stepped = np.array([stepper.step(v) for v in x]).T
    blocks = CausalCollectiveFilter(FS)
    parts = [blocks.process(x[:700]), blocks.process(x[700:701]), blocks.process(x[701:])]
    blocked = np.array([np.concatenate([p[i] for p in parts]) for i in range(3)])
    # the chain written out with scipy on the whole array: derivatives of the filtered value
    v, _ = signal.sosfilt(sos, x, zi=signal.sosfilt_zi(sos) * x[0])
    r = np.r_[0.0, (v[1:] - v[:-1]) * FS]
    a = np.r_[0.0, (r[1:] - r[:-1]) * FS]
    for got in (stepped, blocked):
        np.testing.assert_array_equal(got[0], v)
        np.testing.assert_array_equal(got[1], r)
        np.testing.assert_array_equal(got[2], a)
    # the literal thesis chain filters each derivative once more
    literal_filter = CausalCollectiveFilter(FS, filter_derivatives=True)
    literal = np.array([literal_filter.step(v_) for v_ in x]).T
    r2 = signal.sosfilt(sos, np.r_[0.0, (v[1:] - v[:-1]) * FS])
    a2 = signal.sosfilt(sos, np.r_[0.0, (r2[1:] - r2[:-1]) * FS])
    np.testing.assert_array_equal(literal[1], r2)
    np.testing.assert_array_equal(literal[2], a2)
    # and it is what preprocess(zero_phase=False) publishes
    tr = preprocess(np.arange(2000) / FS, x, FS, zero_phase=False)
    np.testing.assert_array_equal(tr.angle, v)
    np.testing.assert_array_equal(tr.acceleration, a)


# --------------------------------------------------------------------------- messages

def test_joint_trajectory_round_trip():
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import JointTrajectory

    from arm_pipeline.codecs import collective as cm

    stamp = 12 * 10**9 + 345_678_901
    msg = cm.to_message(cm.CollectiveSample(stamp, 0.30543261909900765, -1.2345678901234567e-3,
                                            9.87e-7))
    assert msg.header.stamp.sec == 12 and msg.header.stamp.nanosec == 345_678_901
    assert list(msg.joint_names) == ["collective"] and len(msg.points) == 1
    p = msg.points[0]
    assert p.time_from_start.sec == 0 and p.time_from_start.nanosec == 0
    sample = cm.CollectiveSample(stamp, 0.30543261909900765, -1.2345678901234567e-3, 9.87e-7)
    data = cm.encode(sample)
    back = deserialize_message(data, JointTrajectory)
    assert back == msg
    assert canonical(serialize_message(back), JointTrajectory) == data  # bytes -> msg -> bytes
    assert cm.decode(data) == sample              # exact floats and stamp
    # rclpy's own bytes differ from ours only in padding (which rclpy leaves uninitialised)
    # and in the tail after the last field, which we cut
    raw = serialize_message(msg)
    assert len(raw) - 8 < len(data) <= len(raw)
    differing = [i for i in range(len(data)) if raw[i] != data[i]]
    assert all(data[i] == 0 for i in differing)
    assert deserialize_message(raw, JointTrajectory) == back


def test_canonical_bytes_keep_any_joint_trajectory():
    from builtin_interfaces.msg import Duration
    from rclpy.serialization import deserialize_message, serialize_message
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint


    msg = JointTrajectory(joint_names=["collective", "x2"])
    msg.header.frame_id = "ab"
    msg.header.stamp.sec = 7
    msg.points = [JointTrajectoryPoint(positions=[0.3, 0.4], accelerations=[0.2], effort=[1.0]),
                  JointTrajectoryPoint(velocities=[0.1], time_from_start=Duration(sec=3,
                                                                                   nanosec=9))]
    data = canonical(serialize_message(msg), JointTrajectory)
    assert deserialize_message(data, JointTrajectory) == msg
    assert canonical(data, JointTrajectory) == data
    with pytest.raises(CdrLayoutError, match="truncated"):
        canonical(data[:30], JointTrajectory)


def test_trace_messages_round_trip_exactly():
    from arm_bringup import inputs
    from arm_pipeline.codecs import collective as cm

    trace = import_log(SAMPLE, rate_hz=200.0)
    msgs = list(inputs.trace_messages(trace))
    assert len(msgs) == len(trace) == 12001
    stamps = np.array([s for s, _ in msgs])
    np.testing.assert_array_equal(stamps, np.arange(12001) * 5_000_000)
    samples = [cm.decode(b) for _, b in msgs]
    assert [s.stamp_ns for s in samples] == list(stamps)
    back = inputs.samples_to_trace(samples)
    np.testing.assert_array_equal(back.angle, trace.angle)
    np.testing.assert_array_equal(back.rate, trace.rate)
    np.testing.assert_array_equal(back.acceleration, trace.acceleration)
    np.testing.assert_array_equal(back.t, trace.t)


def test_wrong_message_shape_is_rejected():
    from arm_pipeline.codecs import collective as cm
    from arm_pipeline.errors import MessageContractError as CollectiveMessageError

    msg = cm.to_message(cm.CollectiveSample(0, REF, 0.0, 0.0))
    msg.joint_names = ["pedal"]
    with pytest.raises(CollectiveMessageError, match=r"joint_names \['pedal'\], expected "
                                                     r"\['collective'\]"):
        cm.from_message(msg)
    with pytest.raises(CollectiveMessageError, match="cannot deserialize"):
        cm.decode(b"\x00\x01")


@pytest.mark.integration
def test_import_bytes_are_reproducible_across_processes():
    """Same log -> same message bytes, in another process too (no uninitialised padding)."""
    import hashlib
    import subprocess
    import sys

    code = ("import hashlib, sys\n"
            "from arm_bringup.logs import import_log\n"
            "from arm_bringup.inputs import trace_messages\n"
            "h = hashlib.sha256()\n"
            "for stamp, data in trace_messages(import_log(sys.argv[1], rate_hz=100.0)):\n"
            "    h.update(stamp.to_bytes(8, 'little') + data)\n"
            "print(h.hexdigest())\n")
    from arm_bringup.inputs import trace_messages

    h = hashlib.sha256()
    for stamp, data in trace_messages(import_log(SAMPLE, rate_hz=100.0)):
        h.update(stamp.to_bytes(8, "little") + data)
    out = subprocess.run([sys.executable, "-c", code, str(SAMPLE)], capture_output=True,
                         text=True, timeout=120, check=True)
    assert out.stdout.strip() == h.hexdigest()
