"""Trace player: the scheduling core (fake time), QoS adaptation, input errors, and the live
node (separate processes, isolated ROS domain): delivery, /clock, services, round trip."""

from __future__ import annotations

import bisect
import math
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ros_node

from arm_rostools import play as pl
from arm_rostools.bags import errors as bag_errors
from arm_rostools.errors import ParameterError
from arm_rostools.play import (
    Playback,
    PlaybackClock,
    PlayMessage,
    PlayOptions,
    SpinTimer,
    jitter_stats,
    load_source,
)
from arm_rostools.qos_adapt import adapt_offer_to_recorded_offers as adapt_qos
from arm_rostools.ros_env import DomainLease, ros_environment

MS = 1_000_000
T0 = 5_000 * MS          # fake steady clock at construction
BAG0 = 1_700_000_000 * 1_000_000_000  # bag start (log time of the first message)


# --------------------------------------------------------------------------- fake time

class FakeTimer:
    """Steady clock that only moves when the play loop waits; scripted events fire on the way."""

    def __init__(self, t0: int = T0) -> None:
        self.t = t0
        self._events: list[tuple[int, int, object]] = []
        self._seq = 0

    def now(self) -> int:
        return self.t

    def at(self, t_ns: int, fn) -> None:
        bisect.insort(self._events, (t_ns, self._seq, fn))
        self._seq += 1

    def wait_until(self, deadline, wake) -> bool:
        while True:
            if wake.is_set():
                return False
            nxt = self._events[0][0] if self._events else None
            if deadline is not None and (nxt is None or deadline <= nxt):
                self.t = max(self.t, deadline)
                return True
            if nxt is None:
                raise AssertionError("the play loop would wait forever")
            t, _, fn = self._events.pop(0)
            self.t = max(self.t, t)
            fn()


def _messages(times_ms=(0, 10, 20, 30), topic="/a"):
    return [PlayMessage(topic, f"m{k}".encode(), BAG0 + int(t * MS))
            for k, t in enumerate(times_ms)]


def _play(options=None, times_ms=(0, 10, 20, 30), script=(), start_time_ns=None, **kw):
    """Run a Playback on fake time; returns (playback, [(t_ms after T0, log_ms)])."""
    timer = FakeTimer()
    out = []
    pb = Playback(_messages(times_ms), options or PlayOptions(),
                  lambda m: out.append(((timer.t - T0) / MS, (m.log_time_ns - BAG0) / MS)),
                  timer=timer, start_time_ns=start_time_ns, **kw)
    for t_ms, action in script:
        timer.at(T0 + int(t_ms * MS), (lambda a=action: a(pb)))
    pb.run()
    return pb, out


# --------------------------------------------------------------------------- schedule

def test_rate_1_follows_the_log_times():
    _, out = _play()
    assert out == [(0, 0), (10, 10), (20, 20), (30, 30)]


def test_rate_2_halves_the_intervals():
    _, out = _play(PlayOptions(rate=2.0))
    assert out == [(0, 0), (5, 10), (10, 20), (15, 30)]


def test_rate_below_one_stretches_the_intervals():
    _, out = _play(PlayOptions(rate=0.5))
    assert [t for t, _ in out] == [0, 20, 40, 60]


def test_start_offset_skips_earlier_messages():
    _, out = _play(PlayOptions(start_offset_s=0.015))
    assert out == [(5, 20), (15, 30)]
    _, out = _play(PlayOptions(start_offset_s=0.015, rate=2.0))
    assert out == [(2.5, 20), (7.5, 30)]


def test_start_offset_counts_from_the_bag_start_not_the_first_played_message():
    # A topic filter can drop the bag's first message: time still starts at the bag start.
    _, out = _play(times_ms=(10, 20), start_time_ns=BAG0)
    assert out == [(10, 10), (20, 20)]
    _, out = _play(PlayOptions(start_offset_s=0.015), times_ms=(10, 20), start_time_ns=BAG0)
    assert out == [(5, 20)]


def test_start_offset_past_the_end_plays_nothing():
    pb, out = _play(PlayOptions(start_offset_s=1.0))
    assert out == [] and pb.finished.is_set()


def test_delay_shifts_everything():
    _, out = _play(PlayOptions(delay_s=0.1))
    assert [t for t, _ in out] == [100, 110, 120, 130]


def test_loop_repeats_until_stopped_and_delays_each_iteration():
    pb, out = _play(PlayOptions(loop=True), script=[(75, lambda p: p.stop())])
    assert [log for _, log in out] == [0, 10, 20, 30] * 2 + [0, 10]
    assert [t for t, _ in out] == [0, 10, 20, 30, 30, 40, 50, 60, 60, 70]
    assert pb.loops_started == 3
    _, out = _play(PlayOptions(loop=True, delay_s=0.005), script=[(55, lambda p: p.stop())])
    assert [t for t, _ in out] == [5, 15, 25, 35, 40, 50]


def test_loop_with_start_offset_restarts_at_the_offset():
    _, out = _play(PlayOptions(loop=True, start_offset_s=0.015),
                   script=[(40, lambda p: p.stop())])
    assert out == [(5, 20), (15, 30), (20, 20), (30, 30), (35, 20)]


def test_pause_resume_shifts_the_schedule_by_the_paused_time():
    _, out = _play(script=[(12, lambda p: p.pause()), (112, lambda p: p.resume())])
    assert out == [(0, 0), (10, 10), (120, 20), (130, 30)]


def test_pause_with_rate_keeps_bag_time_continuous():
    # rate 2: at 6 ms the bag clock is at 12 ms; paused 100 ms; msg 20 ms due 4 ms after resume.
    _, out = _play(PlayOptions(rate=2.0),
                   script=[(6, lambda p: p.pause()), (106, lambda p: p.resume())])
    assert out == [(0, 0), (5, 10), (110, 20), (115, 30)]


def test_toggle_paused():
    states = []
    _, out = _play(script=[(12, lambda p: states.append(p.toggle_paused())),
                           (62, lambda p: states.append(p.toggle_paused()))])
    assert states == [True, False]
    assert out == [(0, 0), (10, 10), (70, 20), (80, 30)]


def test_start_paused_waits_for_resume():
    pb, out = _play(PlayOptions(start_paused=True), script=[(50, lambda p: p.resume())])
    assert out == [(50, 0), (60, 10), (70, 20), (80, 30)]


def test_set_rate_applies_from_the_current_bag_time():
    _, out = _play(script=[(15, lambda p: p.set_rate(2.0))])
    assert out == [(0, 0), (10, 10), (17.5, 20), (22.5, 30)]
    with pytest.raises(ParameterError):
        Playback(_messages()).set_rate(0.0)


def test_step_publishes_exactly_one_message_and_moves_the_clock():
    seen = {}
    requests = []

    def step(p, key):
        requests.append(p.request_step())
        seen[key] = sum(p.published.values())

    def count(p, key):
        seen[key] = sum(p.published.values())

    script = [(5, lambda p: step(p, "a")), (6, lambda p: count(p, "after_a")),
              (7, lambda p: step(p, "b")), (8, lambda p: count(p, "after_b")),
              (100, lambda p: p.resume())]
    pb, out = _play(PlayOptions(start_paused=True), script=script)
    # step 1 at 5 ms publishes message 0 only, step 2 at 7 ms message 1 only; the bag clock is
    # then at 10 ms, so after resuming at 100 ms message 2 (20 ms) is due at 110 ms.
    assert (seen["a"], seen["after_a"], seen["b"], seen["after_b"]) == (0, 1, 1, 2)
    assert out == [(5, 0), (7, 10), (110, 20), (120, 30)]
    assert [r.published.log_time_ns - BAG0 for r in requests] == [0, 10 * MS]
    assert pb.jitter().count == 2  # steps are not scheduled publishes


def test_step_is_refused_while_playing_and_at_the_end():
    results = {}
    script = [(5, lambda p: results.setdefault("playing", p.request_step())),
              (25, lambda p: p.pause()),
              (26, lambda p: results.setdefault("last", p.request_step())),
              (27, lambda p: results.setdefault("end", p.request_step())),
              (50, lambda p: p.stop())]
    pb, out = _play(script=script)
    assert out == [(0, 0), (10, 10), (20, 20), (26, 30)]
    assert results["playing"].done and not results["playing"].wait(0)
    assert results["last"].wait(0) and results["last"].published.log_time_ns == BAG0 + 30 * MS
    assert results["end"].done and not results["end"].wait(0)


def test_paused_at_the_end_does_not_finish_until_resumed():
    finished_at = []
    pb, out = _play(script=[(25, lambda p: p.pause()),
                            (26, lambda p: p.request_step()),
                            (80, lambda p: finished_at.append(p.finished.is_set())),
                            (90, lambda p: p.resume())])
    assert len(out) == 4 and finished_at == [False] and pb.finished.is_set()


def test_on_clock_gets_the_log_time_before_each_publish():
    timer = FakeTimer()
    events = []
    pb = Playback(_messages(), PlayOptions(), lambda m: events.append(("msg", m.log_time_ns)),
                  timer=timer, on_clock=lambda t: events.append(("clock", t)))
    pb.run()
    expected = []
    for m in _messages():
        expected += [("clock", m.log_time_ns), ("msg", m.log_time_ns)]
    assert events == expected


def test_lateness_is_recorded_per_scheduled_publish():
    pb, _ = _play()
    assert list(pb.lateness_ns) == [0, 0, 0, 0]
    assert pb.published == {"/a": 4}


def test_unordered_messages_and_bad_options_are_rejected():
    with pytest.raises(ValueError):
        Playback(list(reversed(_messages())))
    for bad in (PlayOptions(rate=0), PlayOptions(rate=-1), PlayOptions(rate=math.inf),
                PlayOptions(start_offset_s=-1), PlayOptions(delay_s=math.nan)):
        with pytest.raises(ParameterError):
            Playback(_messages(), bad)


# --------------------------------------------------------------------------- clock, timer, stats

def test_playback_clock_rate_pause_jump():
    t = [0]
    clock = PlaybackClock(1000, rate=2.0, now_ns=lambda: t[0])
    t[0] = 10
    assert clock.now() == 1020
    assert clock.steady_time_of(1100) == 50
    clock.pause()
    t[0] = 500
    assert clock.now() == 1020 and clock.steady_time_of(1100) is None
    clock.resume()
    t[0] = 510
    assert clock.now() == 1040
    clock.jump(7)
    assert clock.now() == 7
    clock.set_rate(0.5)
    t[0] = 530
    assert clock.now() == 17


def test_spin_timer_is_never_early_and_wakes_at_once():
    timer = SpinTimer(spin_ns=200_000)
    wake = threading.Event()
    start = time.monotonic_ns()
    lateness = []
    for k in range(1, 41):
        deadline = start + k * 1_000_000
        assert timer.wait_until(deadline, wake) is True
        lateness.append(time.monotonic_ns() - deadline)
    assert min(lateness) >= 0
    wake.set()
    assert timer.wait_until(time.monotonic_ns() + 10 * 1_000_000_000, wake) is False


def test_jitter_stats_percentiles():
    s = jitter_stats([i * 1000 for i in range(1, 101)])  # 1..100 us
    assert (s.count, s.p50_us, s.p99_us, s.max_us) == (100, 50.0, 99.0, 100.0)
    assert jitter_stats([]).count == 0


# --------------------------------------------------------------------------- QoS

def _profile(**kw):
    from arm_rostools.bags.qos import make_profile
    return make_profile(**kw)


def test_qos_follows_the_recorded_offer():
    out = adapt_qos([_profile(depth=1000, reliability="reliable", durability="volatile")] * 2)
    assert (out["history"], out["depth"], out["reliability"]) == ("keep_last", 1000, "reliable")
    out = adapt_qos([_profile(depth=1, reliability="best_effort",
                              durability="transient_local")])
    assert (out["depth"], out["reliability"], out["durability"]) == (10, "best_effort",
                                                                     "transient_local")
    assert adapt_qos([_profile(history="keep_all")])["history"] == "keep_all"


def test_qos_mixed_or_missing_offers_fall_back_to_rosbag2_default():
    for profiles in ([], [_profile(reliability="reliable"), _profile(reliability="best_effort")]):
        out = adapt_qos(profiles)
        assert (out["history"], out["depth"], out["reliability"], out["durability"]) == (
            "keep_last", 10, "reliable", "volatile")


def test_qos_overrides():
    be = [_profile(reliability="best_effort", depth=5)]
    assert adapt_qos(be, reliable=True)["reliability"] == "reliable"
    assert adapt_qos(be, depth=5000)["depth"] == 5000
    assert adapt_qos(be, keep_all=True)["history"] == "keep_all"


# --------------------------------------------------------------------------- input errors

def _write_csv(path: Path, seconds: float = 1.0, hz: float = 100.0) -> Path:
    n = int(round(seconds * hz))
    lines = ["# synthetic test log", "time,collective_deg"]
    for k in range(n + 1):
        t = k / hz
        lines.append(f"{t:.4f},{17.5 + 1.5 * math.sin(2 * math.pi * 0.7 * t):.6f}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _write_bag(path: Path, topic="/inceptor/collective", n=50, period_ms=10.0, extra=None):
    """A bag of ``n`` collective messages (and optional extra topics); returns the payloads."""
    from arm_pipeline.codecs import collective
    from arm_rostools.bags import BagWriter, make_profile
    payloads = []
    with BagWriter(path) as writer:
        writer.add_topic(topic, collective.MSG_TYPE, [make_profile(depth=1000)])
        for name in (extra or []):
            writer.add_topic(name, collective.MSG_TYPE, [make_profile(depth=1000)])
        for k in range(n):
            stamp = BAG0 + int(k * period_ms * MS)
            data = collective.encode(
                collective.CollectiveSample(stamp, 0.3 + 1e-3 * k, 0.01 * k, -0.1))
            writer.write(topic, data, stamp)
            payloads.append(data)
    return payloads


def test_missing_input_is_a_one_line_bag_error(tmp_path):
    with pytest.raises(bag_errors.BagError) as err:
        load_source(tmp_path / "nope")
    assert "nope" in str(err.value) and "\n" not in str(err.value)


def test_corrupt_bag_is_a_one_line_bag_error(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"garbage" * 20)
    with pytest.raises(bag_errors.BagError) as err:
        load_source(bad)
    assert str(bad) in str(err.value) and "\n" not in str(err.value)


def test_unknown_topic_is_a_one_line_error_naming_it(tmp_path):
    csv = _write_csv(tmp_path / "log.csv")
    with pytest.raises(bag_errors.UnknownTopicError) as err:
        load_source(csv, ["/nope"])
    assert "/nope" in str(err.value) and "log.csv" in str(err.value)
    _write_bag(tmp_path / "bag", n=3)
    with pytest.raises(bag_errors.UnknownTopicError) as err:
        load_source(tmp_path / "bag", ["/inceptor/collective", "/nope"])
    assert "/nope" in str(err.value) and "\n" not in str(err.value)


def test_load_bag_filters_topics_and_keeps_the_bag_start(tmp_path):
    from arm_rostools.bags import BagWriter, make_profile
    with BagWriter(tmp_path / "bag") as w:
        w.add_topic("/a", "std_msgs/msg/String", [make_profile(depth=7)])
        w.add_topic("/b", "std_msgs/msg/String", [make_profile()])
        w.write("/a", b"\x00\x01\x00\x00\x02\x00\x00\x00x\x00", BAG0 + 5 * MS)
        w.write("/b", b"\x00\x01\x00\x00\x02\x00\x00\x00y\x00", BAG0)
    src = load_source(tmp_path / "bag", ["/a"])
    assert [t.name for t in src.topics] == ["/a"] and src.start_time_ns == BAG0
    assert [m.log_time_ns for m in src.messages] == [BAG0 + 5 * MS]
    assert src.topics[0].offered_qos_profiles[0]["depth"] == 7


def test_csv_is_imported_on_the_fly(tmp_path):
    from arm_bringup import inputs, logs
    from arm_pipeline.codecs import collective
    csv = _write_csv(tmp_path / "log.csv", seconds=0.5)
    src = load_source(csv, import_rate_hz=1000.0)
    expected = list(inputs.trace_messages(logs.import_log(csv, rate_hz=1000.0)))
    assert [(m.log_time_ns, m.data) for m in src.messages] == expected
    assert [t.name for t in src.topics] == [collective.TOPIC]


# --------------------------------------------------------------------------- live (processes)

PLAYER = [sys.executable, "-m", "arm_rostools.play"]


def _player_cmd(bag, **params):
    cmd = PLAYER + ["--ros-args", "-p", f"bag:={bag}"]
    for name, value in params.items():
        if isinstance(value, bool):
            value = "true" if value else "false"
        elif isinstance(value, list):
            value = "[" + ",".join(f"'{v}'" for v in value) + "]"
        cmd += ["-p", f"{name}:={value}"]
    return cmd


def _ros(domain_id: int, monkeypatch, name="player_test"):
    return ros_node(domain_id, monkeypatch, name)


def _spin_until(ex, cond, timeout, proc=None):
    deadline = time.monotonic() + timeout
    while not cond() and time.monotonic() < deadline:
        ex.spin_once(timeout_sec=0.02)
        if proc is not None and proc.poll() is not None and not cond():
            # the player ended: drain what is still queued
            end = time.monotonic() + 1.0
            while not cond() and time.monotonic() < end:
                ex.spin_once(timeout_sec=0.02)
            break
    return cond()


def _reliable(depth=10000):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE)


def _call(node, ex, srv_type, name, request=None, timeout=10.0):
    client = node.create_client(srv_type, name)
    try:
        assert _spin_until(ex, client.service_is_ready, timeout), f"service {name} not found"
        future = client.call_async(request or srv_type.Request())
        assert _spin_until(ex, future.done, timeout), f"service {name} did not answer"
        return future.result()
    finally:
        node.destroy_client(client)


def _finish(proc, timeout=30.0):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"player did not finish: {err[-2000:]}") from None
    return proc.returncode, out, err


@pytest.mark.ros
def test_live_csv_every_message_byte_identical_in_order_with_clock(tmp_path, monkeypatch):
    from rosgraph_msgs.msg import Clock

    from arm_bringup import inputs, logs
    from arm_pipeline.codecs import collective
    csv = _write_csv(tmp_path / "log.csv", seconds=1.0)
    expected = list(inputs.trace_messages(logs.import_log(csv, rate_hz=1000.0)))
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
        got, clocks = [], []
        node.create_subscription(Clock, "/clock", lambda m: clocks.append(
            m.clock.sec * 1_000_000_000 + m.clock.nanosec), _clock_sub_qos())
        node.create_subscription(_jt(), collective.TOPIC,
                                 got.append, _reliable(), raw=True)
        proc = subprocess.Popen(_player_cmd(csv, wait_for_subscribers=1,
                                            clock_publish_on_topic_publish=True),
                                env=ros_environment(lease.domain_id), text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            _spin_until(ex, lambda: len(got) >= len(expected), 60.0, proc)
            code, out, err = _finish(proc)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert code == 0, err
    assert len(got) == len(expected)
    assert got == [data for _, data in expected]  # byte-identical, in order
    stamps = {s for s, _ in expected}
    assert clocks and all(c in stamps for c in clocks) and clocks == sorted(clocks)
    assert f"{collective.TOPIC}: {len(expected)}" in out
    assert f"/clock: {len(expected)}" in out
    assert "publish-time jitter: p50" in out


def _jt():
    from trajectory_msgs.msg import JointTrajectory
    return JointTrajectory


def _clock_sub_qos():
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


@pytest.mark.ros
def test_live_services_pause_resume_play_next_and_rate(tmp_path, monkeypatch):
    from rcl_interfaces.msg import Parameter as ParamMsg
    from rcl_interfaces.msg import ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import Trigger

    payloads = _write_bag(tmp_path / "bag", n=60, period_ms=20.0)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
        got = []
        node.create_subscription(_jt(), "/inceptor/collective", got.append, _reliable(),
                                 raw=True)
        proc = subprocess.Popen(_player_cmd(tmp_path / "bag", start_paused=True,
                                            wait_for_subscribers=1),
                                env=ros_environment(lease.domain_id), text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            assert _call(node, ex, Trigger, "/player/is_paused").success is True
            for k in range(3):
                r = _call(node, ex, Trigger, "/player/play_next")
                assert r.success, r.message
                assert _spin_until(ex, lambda k=k: len(got) == k + 1, 5.0)
            _spin_until(ex, lambda: False, 0.3)  # nothing else may arrive while paused
            assert len(got) == 3
            rate = SetParameters.Request(parameters=[ParamMsg(
                name="rate", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                  double_value=-1.0))])
            assert not _call(node, ex, SetParameters,
                             "/player/set_parameters", rate).results[0].successful
            assert _call(node, ex, Trigger, "/player/resume").success
            assert _call(node, ex, Trigger, "/player/is_paused").success is False
            assert not _call(node, ex, Trigger, "/player/play_next").success
            assert _spin_until(ex, lambda: len(got) >= 10, 10.0)
            assert _call(node, ex, Trigger, "/player/pause").success
            _spin_until(ex, lambda: False, 0.1)
            held = len(got)
            _spin_until(ex, lambda: False, 0.4)  # 0.4 s = 20 periods: none may come
            assert len(got) == held < len(payloads)
            rate.parameters[0].value.double_value = 4.0
            assert _call(node, ex, SetParameters,
                         "/player/set_parameters", rate).results[0].successful
            assert _call(node, ex, Trigger, "/player/toggle_paused").message == "playing"
            assert _spin_until(ex, lambda: len(got) >= len(payloads), 20.0, proc)
            code, out, err = _finish(proc)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert code == 0, err
    assert got == payloads
    assert "rate 4" in out


@pytest.mark.ros
def test_live_player_stops_cleanly_on_sigterm_and_sigint(tmp_path, monkeypatch):
    import signal
    _write_bag(tmp_path / "bag", n=20, period_ms=1000.0)  # 20 s: would outlive the test
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
        got = []
        node.create_subscription(_jt(), "/inceptor/collective", got.append, _reliable(),
                                 raw=True)
        for sig in (signal.SIGTERM, signal.SIGINT):
            got.clear()
            proc = subprocess.Popen(_player_cmd(tmp_path / "bag", loop=True,
                                                wait_for_subscribers=1),
                                    env=ros_environment(lease.domain_id), text=True,
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            try:
                # the first message is due at once: playing, so the signal handlers are set
                assert _spin_until(ex, lambda: len(got) >= 1, 30.0, proc), "nothing played"
                proc.send_signal(sig)
                code, out, err = _finish(proc, timeout=15.0)
            finally:
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
            assert code == 0, err
            assert "stopped" in out and "Traceback" not in err


@pytest.mark.ros
def test_live_subscriber_wait_times_out_with_exit_1(tmp_path):
    _write_bag(tmp_path / "bag", n=3)
    with DomainLease() as lease:
        proc = subprocess.Popen(_player_cmd(tmp_path / "bag", wait_for_subscribers=1,
                                            wait_for_subscribers_timeout=1.0),
                                env=ros_environment(lease.domain_id), text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        code, out, err = _finish(proc)
    assert code == 1
    assert "/inceptor/collective: 0 matched subscription(s)" in err
    assert "/inceptor/collective: 0" in out  # nothing published


# --------------------------------------------------------------------------- command line

def _arm(args, env=None):
    """``arm ARGS`` through the real command-line entry point."""
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *map(str, args)], env=env,
                          capture_output=True, text=True, timeout=60)


@pytest.mark.ros
@pytest.mark.parametrize("case", ["missing", "corrupt", "unknown_topic", "bad_csv"])
def test_cli_bad_input_one_line_exit_2(tmp_path, case):
    if case == "missing":
        target, extra, needle = tmp_path / "missing_bag", [], "missing_bag"
    elif case == "corrupt":
        target = tmp_path / "broken.mcap"
        target.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 64)
        extra, needle = [], "broken.mcap"
    elif case == "unknown_topic":
        _write_bag(tmp_path / "bag", n=3)
        target, extra, needle = tmp_path / "bag", ["--topics", "/no/such"], "/no/such"
    else:
        target = tmp_path / "bad.csv"
        target.write_text("time,collective_deg\n0,17\n0.01,abc\n")
        extra, needle = [], "bad.csv"
    with DomainLease() as lease:
        result = _arm(["play", target, *extra], env=ros_environment(lease.domain_id))
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("arm: error: ") and needle in lines[0], \
        result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""


@pytest.mark.ros
def test_player_entry_bad_input_one_line_exit_2(tmp_path):
    _write_bag(tmp_path / "bag", n=3)
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        for cmd, needle in ((_player_cmd(tmp_path / "nothing"), "nothing"),
                            (_player_cmd(tmp_path / "bag", topics=["/zz"]), "/zz"),
                            (_player_cmd(tmp_path / "bag", rate=-2.0), "rate")):
            r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
            lines = r.stderr.strip().splitlines()
            assert r.returncode == 2 and len(lines) == 1 and needle in lines[0], r.stderr


@pytest.mark.ros
def test_cli_play_bag_end_to_end(tmp_path, monkeypatch):
    payloads = _write_bag(tmp_path / "bag", n=40, period_ms=2.0,
                          extra=["/other"])
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
        got = []
        node.create_subscription(_jt(), "/inceptor/collective", got.append, _reliable(),
                                 raw=True)
        script_args = ["play", tmp_path / "bag", "--rate", "2", "--topics",
                       "/inceptor/collective", "--wait-for-subscribers", "1",
                       "--start-offset", "0.02"]
        result = {}
        t = threading.Thread(target=lambda: result.setdefault(
            "r", _arm(script_args, env=ros_environment(lease.domain_id))))
        t.start()
        _spin_until(ex, lambda: len(got) >= 30, 60.0)
        t.join(60)
    r = result["r"]
    assert r.returncode == 0, r.stderr
    assert got == payloads[10:]  # start offset 20 ms = 10 messages skipped
    assert "/inceptor/collective: 30" in r.stdout and "/other" not in r.stdout


# --------------------------------------------------------------------------- round trip

#: The fastest lossless rate, measured (see docs/rostools/player.md, "Throughput"): rate
#: 1000 on 1 kHz data is unthrottled (every message already due: the player publishes as fast
#: as it can, 30-50k msg/s to the recorder here), and it is lossless when the offered history
#: holds the burst: `arm import-log` records keep-last 100000 (the pipeline QoS), or, for a bag
#: recorded with a small depth, `--qos-keep-all` (flow control). With keep-last 1000, rate 10
#: was lossless in every trial, rates 20-50 lost single messages in some.
FASTEST_LOSSLESS_RATE = 1000.0


@pytest.mark.ros
@pytest.mark.parametrize("rate, seconds, recorded_depth, extra", [
    (1.0, 3.0, None, {}),
    (FASTEST_LOSSLESS_RATE, 10.0, None, {}),
    (FASTEST_LOSSLESS_RATE, 10.0, 1000, {"qos_keep_all": True}),
], ids=["rate1", "fastest", "fastest-keep-all"])
def test_round_trip_csv_import_bag_play_record_bag(tmp_path, rate, seconds, recorded_depth,
                                                   extra):
    """CSV -> import -> bag -> player process -> recorder process -> bag: the same count and
    byte-identical payloads on /inceptor/collective at 1 kHz."""
    import signal

    from arm_bringup.batch import import_to_bag
    from arm_pipeline.codecs import collective
    from arm_rostools.bags import BagReader, BagWriter, make_profile
    csv = _write_csv(tmp_path / "log.csv", seconds=seconds)
    bag, count = import_to_bag(csv, tmp_path / "imported", rate_hz=1000.0)  # `arm import-log`
    imported = [(m.log_time_ns, m.data) for m in BagReader(bag).messages()]
    assert count == len(imported) == int(seconds * 1000) + 1
    if recorded_depth is not None:  # the same messages, recorded with a small history depth
        bag = tmp_path / "small_depth"
        with BagWriter(bag) as writer:
            writer.add_topic(collective.TOPIC, collective.MSG_TYPE,
                             [make_profile(depth=recorded_depth)])
            for stamp, data in imported:
                writer.write(collective.TOPIC, data, stamp)
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        recorder = subprocess.Popen([sys.executable, "-m", "arm_rostools.record",
                                     collective.TOPIC, "-o", str(tmp_path / "recorded")],
                                    env=env, text=True, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE)
        try:
            played = subprocess.run(_player_cmd(bag, rate=rate, wait_for_subscribers=1,
                                                **extra),
                                    env=env, capture_output=True, text=True, timeout=120)
        finally:
            recorder.send_signal(signal.SIGINT)
            rec_out, rec_err = recorder.communicate(timeout=60)
    assert played.returncode == 0, played.stderr
    assert recorder.returncode == 0, rec_err
    assert f"{collective.TOPIC}: {len(imported)}" in played.stdout
    reader = BagReader(tmp_path / "recorded")
    recorded = [m.data for m in reader.messages([collective.TOPIC])]
    assert len(recorded) == len(imported)
    assert recorded == [data for _, data in imported]


@pytest.mark.ros
def test_blocked_publish_is_retried_not_lost(tmp_path, monkeypatch):
    """A keep-all writer whose history is full makes publish fail after blocking: the player
    retries the same sample (flow control) instead of dropping it or dying."""
    from rclpy.impl.implementation_singleton import rclpy_implementation

    src = pl.PlaySource("mem", [pl.TopicInfo("/a", "std_msgs/msg/String")], _messages(), BAG0)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, _):
        player = pl.TracePlayer("retry_player", source=src, context=node.context)
        calls = []

        class Full:
            def publish(self, data):
                calls.append(data)
                if len(calls) <= 2:
                    raise rclpy_implementation.RCLError("cannot publish data")

        player._topic_pubs["/a"] = Full()
        try:
            player._publish(_messages()[0])
        finally:
            player.destroy_node()
    assert calls == [b"m0"] * 3 and player.publish_retries == 2


@pytest.mark.ros
def test_missing_message_type_is_a_player_error_naming_the_topic(monkeypatch):
    src = pl.PlaySource("mem", [pl.TopicInfo("/a", "no_such_pkg/msg/Nope")], _messages(), BAG0)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, _):
        with pytest.raises(pl.PlayerError) as err:
            pl.TracePlayer("type_player", source=src, context=node.context)
    assert str(err.value).startswith("/a: ") and "no_such_pkg/msg/Nope" in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.ros
def test_the_player_core_imports_without_rclpy():
    """The ROS-free modules (and a source loader importing play.source) stay light."""
    code = ("import sys; import arm_rostools.play, arm_rostools.play.playback, "
            "arm_rostools.play.source; assert 'rclpy' not in sys.modules, 'rclpy imported'")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 0, result.stderr


@pytest.mark.ros
def test_player_under_the_launcher_and_harness(tmp_path):
    """The player as a launched node: parameters through the launcher's params file, node name
    from the launcher (services follow it), the collector sees every payload, exit 0 ends the
    graph, nothing is left behind."""
    from std_srvs.srv import Trigger

    from arm_rostools.launch import Graph, NodeSpec
    from arm_rostools.testing import Topic, launch_graph
    payloads = _write_bag(tmp_path / "bag", n=30, period_ms=5.0)
    graph = Graph([NodeSpec("replay", module="arm_rostools.play", on_exit="shutdown",
                            parameters={"bag": str(tmp_path / "bag"), "rate": 2,
                                        "topics": ["/inceptor/collective"],
                                        "start_paused": True, "wait_for_subscribers": 1})])
    with launch_graph(graph, [Topic("/inceptor/collective", _jt(), raw=True)],
                      require_subscribers=False, timeout=30) as g:
        node = g.collector.node
        client = node.create_client(Trigger, "/replay/play_next")
        assert client.wait_for_service(timeout_sec=20)
        # the collector spins in its own thread: a blocking-ish wait on the future is fine
        future = client.call_async(Trigger.Request())
        answered = threading.Event()
        future.add_done_callback(lambda _f: answered.set())
        assert answered.wait(10), "play_next did not answer"
        assert future.result().success
        assert g.collector.wait_for("/inceptor/collective", 1, timeout=10)
        resume = node.create_client(Trigger, "/replay/resume")
        assert resume.wait_for_service(timeout_sec=10)
        resume.call_async(Trigger.Request())
        got = g.collector.wait_for("/inceptor/collective", len(payloads), timeout=20)
        result = g.run.wait(20)  # the player exits at the end: on_exit shutdown ends the graph
        assert result is not None and result.failed_node is None
        assert any("/inceptor/collective: 30" in line for line in g.output("replay"))
    assert [bytes(m) for m in got] == payloads
    assert g.processes_alive() == []


# --------------------------------------------------------------------------- node name

def test_one_node_name_whatever_starts_the_player(tmp_path):
    """`arm play`, `python -m arm_rostools.play` and `arm run`'s graph name the node alike, so
    its services are /player/... in every case (docs/decisions.md)."""
    import argparse
    import inspect

    from arm_bringup.live import build_graphs
    from arm_rostools.cli import play as cli_play
    from arm_rostools.launch.command import node_command
    from arm_rostools.play import node as play_node

    assert pl.DEFAULT_NODE_NAME == "player"
    parser = argparse.ArgumentParser()
    cli_play.register(parser.add_subparsers())
    assert parser.parse_args(["play", "bag"]).node_name == pl.DEFAULT_NODE_NAME
    default = inspect.signature(play_node.TracePlayer.__init__).parameters["node_name"].default
    assert default == pl.DEFAULT_NODE_NAME
    _, player_graph = build_graphs(tmp_path / "in", tmp_path / "out", 1.0, {})
    (spec,) = player_graph.nodes
    assert spec.module == "arm_rostools.play"
    assert f"__node:={pl.DEFAULT_NODE_NAME}" in node_command(spec, tmp_path)


# --------------------------------------------------------------------------- lag warning

def _slow_play(publish_ms: float, n: int, rate: float = 1.0, threshold_s: float = 0.05,
               stall: dict | None = None):
    """Messages 10 ms apart on fake time, each publish taking ``publish_ms`` (a subscriber
    that blocks the publisher; ``stall``: {message index: ms} for single long ones); returns
    (playback, warnings, live lags seen during each publish [ms])."""
    timer = FakeTimer()
    warnings, live = [], []
    stall = stall or {}
    holder = {}

    def publish(m):
        k = (m.log_time_ns - BAG0) // (10 * MS)
        timer.t += int(stall.get(k, publish_ms) * MS)
        live.append(holder["pb"].lag_ns() / MS)

    pb = Playback(_messages([10 * k for k in range(n)]), PlayOptions(rate=rate), publish,
                  timer=timer, lag_warning_s=threshold_s, on_lag_warning=warnings.append)
    holder["pb"] = pb
    pb.run()
    return pb, warnings, live


def test_slow_subscribers_warn_rate_limited_with_the_rate_they_keep_up_with():
    # 30 ms per publish, due every 10 ms: message k is 20k ms late; above 50 ms from k = 3
    pb, warnings, _ = _slow_play(publish_ms=30, n=400)
    assert list(pb.lateness_ns[:5]) == [0, 20 * MS, 40 * MS, 60 * MS, 80 * MS]
    # one warning per 5 s of (fake) wall time: at k = 3 (90 ms), 170 (5.10 s), 337 (10.11 s)
    assert len(warnings) == pb.lag.warnings == 3
    assert warnings[0].startswith("playback is 0.06 s behind its clock at rate 1 ")
    assert "warning threshold 0.05 s" in warnings[0]
    assert warnings[0].endswith("if it does not catch up, try a lower rate")  # not measured yet
    assert warnings[1].startswith("playback is 3.40 s behind its clock at rate 1 ")
    # 10 ms of bag time per 30 ms: they keep up with rate 1/3
    assert warnings[1].endswith("they keep up with about rate 0.33: try a lower rate, e.g. 0.33")
    assert pb.lag.late_messages == 397 and pb.lag.max_lag_ns == 20 * 399 * MS
    assert pb.lag.summary() == ("lag behind the clock: max 7.980 s; 397 messages more than "
                                "0.05 s late (3 warnings); they keep up with about rate 0.33: "
                                "try a lower rate, e.g. 0.33")


def test_lag_at_a_high_rate_suggests_the_rate_that_was_achieved():
    # rate 5: due every 2 ms, 6 ms per publish: 10 ms of bag time per 6 ms = rate 1.67
    # message k is 4k ms late: above 0.5 s from k = 126 (at 756 ms), again at k = 960 (5.76 s)
    pb, warnings, _ = _slow_play(publish_ms=6, n=1000, rate=5.0, threshold_s=0.5)
    assert len(warnings) == 2
    assert warnings[0].startswith("playback is 0.50 s behind its clock at rate 5 (2.52 s of "
                                  "bag time; warning threshold 0.5 s)")
    assert warnings[1] == ("playback is 3.84 s behind its clock at rate 5 (19.20 s of bag "
                           "time; warning threshold 0.5 s): the subscribers or the machine "
                           "cannot keep up; they keep up with about rate 1.6: try a lower "
                           "rate, e.g. 1.6")
    assert pb.lag.summary() == (  # as docs/rostools/player.md shows it
        "lag behind the clock: max 3.996 s; 874 messages more than 0.5 s late (2 warnings); "
        "they keep up with about rate 1.6: try a lower rate, e.g. 1.6")


def test_a_stall_is_reported_as_a_stall_and_on_time_playback_never_warns():
    # on time but for one publish blocked for 1 s: late until it has caught up again
    pb, warnings, live = _slow_play(publish_ms=1, n=200, threshold_s=0.5, stall={50: 1000})
    assert len(warnings) == 1 and "0.99 s behind" in warnings[0]
    # the live lag, read at the end of each publish, grows while the publish blocks
    assert (live[49], live[50], live[51]) == (1.0, 1000.0, 991.0)
    assert pb.lag.summary().endswith("it is catching up: a stall rather than a rate too high")
    pb, warnings, _ = _slow_play(publish_ms=5, n=100, threshold_s=0.05)
    assert warnings == [] and pb.lag.late_messages == 0
    assert pb.lag.summary() == "lag behind the clock: max 0.0 ms (warning threshold 0.05 s)"


def test_lag_warnings_off_and_bad_thresholds():
    pb, warnings, _ = _slow_play(publish_ms=30, n=50, threshold_s=0.0)
    assert warnings == []
    assert pb.lag.summary() == "lag behind the clock: max 980.0 ms (warnings off)"
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ParameterError, match="lag_warning_threshold"):
            Playback(_messages(), lag_warning_s=bad)


def test_paused_time_is_not_lag():
    pb, out = _play(script=[(12, lambda p: p.pause()), (5000, lambda p: p.resume())],
                    lag_warning_s=0.5, on_lag_warning=lambda line: pytest.fail(line))
    assert list(pb.lateness_ns) == [0, 0, 0, 0] and pb.lag.max_lag_ns == 0


# --------------------------------------------------------------------------- status line

def test_status_line_renders_a_known_state():
    from arm_rostools.play import PlayerStatus, render_status
    s = PlayerStatus("RUNNING", BAG0 + 12_345 * MS, BAG0, 60_000 * MS, 5.0, 250 * MS)
    assert render_status(s) == ("[RUNNING]  Bag Time 1700000012.345  Duration 12.35/60.00  "
                                "Rate 5  Lag 0.25 s")
    s = PlayerStatus("PAUSED", BAG0 - MS, BAG0, 60_000 * MS, 1.1 * 1.1, -5)
    assert render_status(s) == ("[PAUSED]  Bag Time 1699999999.999  Duration 0.00/60.00  "
                                "Rate 1.21  Lag 0.00 s")


def test_status_line_redraws_in_place_at_its_rate_and_gives_way_to_log_lines():
    import io

    from arm_rostools.play import PlayerStatus, StatusLine
    state = {"phase": "RUNNING"}
    t = [100.0]

    def status():
        return PlayerStatus(state["phase"], BAG0, BAG0, 1_000 * MS, 1.0)

    out = io.StringIO()
    line = StatusLine(out, status, hz=4.0, tty=True, now=lambda: t[0])
    running = "\r[RUNNING]  Bag Time 1700000000.000  Duration 0.00/1.00  Rate 1  Lag 0.00 s\x1b[K"
    line.tick()
    assert out.getvalue() == running
    t[0] += 0.2
    line.tick()  # 0.2 s < 0.25 s: not yet
    assert out.getvalue() == running
    t[0] += 0.05
    line.tick()
    assert out.getvalue() == running * 2
    with line.cleared():
        out.write("a log line\n")
    assert out.getvalue().endswith("\r\x1b[Ka log line\n")
    line.tick()  # at once after a log line, whatever the period
    assert out.getvalue().endswith("a log line\n" + running)
    state["phase"] = "DONE"
    line.close()
    assert out.getvalue().endswith("[DONE]  Bag Time 1700000000.000  Duration 0.00/1.00  Rate 1"
                                   "  Lag 0.00 s\x1b[K\n")
    end = out.getvalue()
    line.tick()
    line.draw()
    assert out.getvalue() == end  # closed


def test_no_status_line_when_not_a_terminal():
    import io

    from arm_rostools.play import PlayerStatus, StatusLine
    out = io.StringIO()  # isatty() is False: a pipe or a file
    line = StatusLine(out, lambda: PlayerStatus("RUNNING", BAG0, BAG0, 0, 1.0))
    off = StatusLine(out, lambda: PlayerStatus("RUNNING", BAG0, BAG0, 0, 1.0), hz=0, tty=True)
    for s in (line, off):
        s.tick()
        s.draw()
        with s.cleared():
            pass
        s.close()
        assert not s.enabled
    assert out.getvalue() == ""


# --------------------------------------------------------------------------- keyboard

def test_key_parser_keys_and_sequences_across_reads():
    from arm_rostools.play import KeyParser
    p = KeyParser()
    assert p.feed(b" ") == ["space"]
    assert p.feed(b"\x1b[C\x1b[A\x1b[B\x1b[D") == ["right", "up", "down", "left"]
    assert p.feed(b"\x1bOC\x1bOA") == ["right", "up"]  # application cursor mode
    assert p.feed(b"\x1b") == [] and p.feed(b"[") == [] and p.feed(b"C ") == ["right", "space"]
    assert p.feed(b"\x1b[1;5C") == []          # ctrl+right: another key, consumed whole
    assert p.feed(b"\x1b[15~x") == ["x"]       # F5, then x
    assert p.feed(b"\x1bq") == ["escape", "q"]
    assert p.feed(b"\x1b[1;") == [] and p.feed(b"2A ") == ["space"]
    assert p.feed(b"\n\x7f\x03") == ["enter", "backspace"]  # Ctrl-C is a signal, not a key


def _pty():
    import os
    import pty
    import termios
    master, slave = pty.openpty()
    return master, slave, termios.tcgetattr(slave), os


def _wait(cond, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not cond() and time.monotonic() < deadline:
        time.sleep(0.01)
    return cond()


def test_keyboard_controls_on_a_pty_read_keys_and_restore_the_terminal():
    import termios

    from arm_rostools.play import KeyboardControls
    master, slave, before, os = _pty()
    keys = []
    try:
        controls = KeyboardControls(keys.append, fd=slave)
        assert controls.start() and controls.active
        lflag = termios.tcgetattr(slave)[3]
        assert not lflag & (termios.ICANON | termios.ECHO) and lflag & termios.ISIG
        os.write(master, b" \x1b[C\x1b")
        os.write(master, b"[A\x1b[B")
        assert _wait(lambda: len(keys) == 4), keys
        assert keys == ["space", "right", "up", "down"]
        controls.stop()
        assert not controls.active and termios.tcgetattr(slave) == before
        controls.stop()  # idempotent
        assert termios.tcgetattr(slave) == before
    finally:
        os.close(master)
        os.close(slave)


def test_keyboard_controls_restore_the_terminal_on_errors():
    import termios

    from arm_rostools.play import KeyboardControls
    master, slave, before, os = _pty()
    try:
        def fail(key):
            raise RuntimeError(f"handler failed on {key}")

        controls = KeyboardControls(fail, fd=slave)
        assert controls.start()
        os.write(master, b" ")
        assert _wait(lambda: not controls.active)  # the thread ended ...
        assert isinstance(controls.error, RuntimeError)
        assert termios.tcgetattr(slave) == before  # ... and put the terminal back
        controls.stop()
        with pytest.raises(ValueError):
            with KeyboardControls(lambda key: None, fd=slave) as inside:
                assert inside.active and termios.tcgetattr(slave) != before
                raise ValueError("an error while playing")
        assert termios.tcgetattr(slave) == before
    finally:
        os.close(master)
        os.close(slave)


def test_keyboard_controls_need_a_terminal():
    import os

    from arm_rostools.play import KeyboardControls
    r, w = os.pipe()
    try:
        controls = KeyboardControls(lambda key: None, fd=r)
        assert controls.start() is False and not controls.active
        controls.stop()
    finally:
        os.close(r)
        os.close(w)


@pytest.mark.ros
def test_keys_make_the_same_calls_as_the_services(monkeypatch):
    """SPACE, RIGHT, UP, DOWN through TracePlayer.handle_key: pause state, one message per
    step, the rate parameter (as ~/set_parameters) by rosbag2's factors 1.1 and 0.9."""
    from rclpy.parameter import Parameter
    src = pl.PlaySource("mem", [pl.TopicInfo("/a", "std_msgs/msg/String")], _messages(), BAG0)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, _):
        player = pl.TracePlayer("keys_player", source=src, context=node.context,
                                parameter_overrides=[Parameter("start_paused", value=True)])
        try:
            assert player.status().phase == "WAITING"
            player.start()
            assert player.playback.started.wait(10)
            assert player.status().phase == "PAUSED"
            ok, text = player.handle_key("right")
            assert ok and text == f"played /a at {BAG0} ns" and player.playback.published["/a"] == 1
            assert player.handle_key("right")[0] and player.playback.published["/a"] == 2
            assert player.status().bag_time_ns == BAG0 + 10 * MS  # the clock moved to it
            assert player.handle_key("up") == (True, "rate 1.1")
            assert player.get_parameter("rate").value == pytest.approx(1.1)
            assert player.handle_key("down") == (True, "rate 0.99")
            assert player.get_parameter("rate").value == pytest.approx(0.99)
            assert player.playback.clock.rate == pytest.approx(0.99)
            assert player.handle_key("x") is None and player.handle_key("left") is None
            assert player.handle_key("space") == (True, "playing")
            assert not player.playback.is_paused()
            assert player.handle_key("right") == (False, "play next: not paused")
            assert player.handle_key("space") == (True, "paused")
        finally:
            player.stop()
            player.join(10)
            player.destroy_node()


@pytest.mark.ros
def test_node_logs_the_lag_warning_and_summarises_the_lag(monkeypatch, capfd):
    """The node's lag warning goes to its logger (stderr), its summary has the largest lag:
    a publisher whose every publish takes 30 ms of fake time for messages 10 ms apart."""
    from rclpy.parameter import Parameter
    timer = FakeTimer()
    msgs = _messages([10 * k for k in range(20)])
    src = pl.PlaySource("mem", [pl.TopicInfo("/a", "std_msgs/msg/String")], msgs, BAG0)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, _):
        player = pl.TracePlayer(
            "lag_player", source=src, context=node.context, timer=timer,
            parameter_overrides=[Parameter("lag_warning_threshold", value=0.05)])

        class Slow:
            def publish(self, data):
                timer.t += 30 * MS

        player._topic_pubs["/a"] = Slow()
        try:
            player.start()
            assert player.done.wait(30)
            summary = player.summary()
        finally:
            player.stop()
            player.join(10)
            player.destroy_node()
    err = capfd.readouterr().err
    assert "[lag_player]: playback is 0.06 s behind its clock at rate 1" in err
    assert err.count("behind its clock") == 1  # rate-limited: 0.6 s of fake time
    assert ("lag behind the clock: max 380.0 ms; 17 messages more than 0.05 s late "
            "(1 warnings); they keep up with about rate 0.33") in summary


@pytest.mark.ros
def test_bad_status_and_lag_parameters_are_one_line_errors(monkeypatch):
    from rclpy.parameter import Parameter
    src = pl.PlaySource("mem", [pl.TopicInfo("/a", "std_msgs/msg/String")], _messages(), BAG0)
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, _):
        for name, value in (("status_hz", -1.0), ("lag_warning_threshold", -0.5)):
            with pytest.raises(ParameterError) as err:
                pl.TracePlayer("bad_player", source=src, context=node.context,
                               parameter_overrides=[Parameter(name, value=value)])
            assert name in str(err.value) and "\n" not in str(err.value)


def test_cli_options_for_status_lag_and_keys(capsys):
    from arm_bringup.cli.main import build_parser
    from arm_rostools.cli.play import parameters_from_args
    params = parameters_from_args(build_parser().parse_args(
        ["play", "bag", "--lag-warning", "2", "--status-hz", "0",
         "--disable-keyboard-controls"]))
    assert (params["lag_warning_threshold"], params["status_hz"],
            params["disable_keyboard_controls"]) == (2.0, 0.0, True)
    params = parameters_from_args(build_parser().parse_args(["play", "bag"]))
    assert (params["lag_warning_threshold"], params["status_hz"],
            params["disable_keyboard_controls"]) == (0.5, 4.0, False)
    for bad in (["--lag-warning", "-1"], ["--status-hz", "-2"], ["--status-hz", "fast"]):
        with pytest.raises(SystemExit) as exit_:
            build_parser().parse_args(["play", "bag", *bad])
        assert exit_.value.code == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("arm play: error: "), lines


class _PtyReader:
    """Everything a child writes to the pty, read in a thread (a full pty would block it)."""

    def __init__(self, master: int) -> None:
        import os
        self._os, self.master, self.data = os, master, bytearray()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            try:
                chunk = self._os.read(self.master, 4096)
            except OSError:  # the child closed its side
                return
            if not chunk:
                return
            self.data += chunk

    def text(self) -> str:
        return bytes(self.data).decode(errors="replace")


@pytest.mark.ros
def test_live_keyboard_and_status_line_on_a_terminal(tmp_path, monkeypatch):
    """`python -m arm_rostools.play` with stdin and stdout on a pty: keys pause, step and
    change the rate as the services do, a status line is redrawn in place, and the terminal's
    settings are restored on SIGINT."""
    import signal
    import termios

    from rcl_interfaces.srv import GetParameters
    from std_srvs.srv import Trigger

    payloads = _write_bag(tmp_path / "bag", n=20, period_ms=1000.0)  # 19 s: outlives the test
    master, slave, before, os = _pty()
    with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
        got = []
        node.create_subscription(_jt(), "/inceptor/collective", got.append, _reliable(),
                                 raw=True)

        def rate():
            r = _call(node, ex, GetParameters, "/player/get_parameters",
                      GetParameters.Request(names=["rate"]))
            return r.values[0].double_value

        def paused():
            return _call(node, ex, Trigger, "/player/is_paused").success

        proc = subprocess.Popen(_player_cmd(tmp_path / "bag", start_paused=True,
                                            wait_for_subscribers=1),
                                env=ros_environment(lease.domain_id), stdin=slave,
                                stdout=slave, stderr=slave)
        reader = _PtyReader(master)
        try:
            # the keys are read once the player has put the terminal in non-canonical mode
            assert _wait(lambda: not termios.tcgetattr(slave)[3] & termios.ICANON, 30.0), \
                reader.text()
            assert paused()
            os.write(master, b"\x1b[C")
            assert _spin_until(ex, lambda: len(got) == 1, 10.0), reader.text()
            os.write(master, b"\x1b[C")
            assert _spin_until(ex, lambda: len(got) == 2, 10.0)
            _spin_until(ex, lambda: False, 0.3)  # a step publishes one message, no more
            assert got == payloads[:2]
            os.write(master, b"\x1b[A")
            assert _spin_until(ex, lambda: abs(rate() - 1.1) < 1e-9, 10.0)
            os.write(master, b"\x1b[B")
            assert _spin_until(ex, lambda: abs(rate() - 0.99) < 1e-9, 10.0)
            os.write(master, b" ")
            assert _spin_until(ex, lambda: not paused(), 10.0)
            assert _wait(lambda: "[RUNNING]" in reader.text(), 10.0), reader.text()
            proc.send_signal(signal.SIGINT)
            code = proc.wait(30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    after = termios.tcgetattr(slave)
    os.close(slave)
    reader._thread.join(5)
    os.close(master)
    text = reader.text()
    assert code == 0, text
    assert after == before  # echo and line editing are back
    assert "Press SPACE for Pause/Resume" in text and "Press CURSOR_RIGHT" in text
    assert "\r[PAUSED]  Bag Time 1700000000.000  Duration 0.00/19.00  Rate 1  Lag" in text
    assert "Rate 1.1  " in text and "Rate 0.99  " in text
    assert "\r[STOPPED]" in text and "(rate 0.99, stopped)" in text
    assert "Traceback" not in text


@pytest.mark.ros
def test_live_no_status_line_and_no_keys_when_piped(tmp_path, monkeypatch):
    """stdout and stdin not terminals (as under `arm run`): no status line, no key help; and a
    terminal on stdin with disable_keyboard_controls (--disable-keyboard-controls) is left
    alone."""
    import signal
    import termios

    from std_srvs.srv import Trigger
    _write_bag(tmp_path / "bag", n=5, period_ms=2.0)
    master, slave, before, os = _pty()
    try:
        with DomainLease() as lease, _ros(lease.domain_id, monkeypatch) as (node, ex):
            env = ros_environment(lease.domain_id)
            piped = subprocess.run(_player_cmd(tmp_path / "bag"), env=env, capture_output=True,
                                   text=True, timeout=60, stdin=subprocess.DEVNULL)
            proc = subprocess.Popen(_player_cmd(tmp_path / "bag", start_paused=True,
                                                disable_keyboard_controls=True),
                                    env=env, stdin=slave, stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
            try:
                # a service answers once the process spins, i.e. after it set up (or not)
                # the keyboard controls
                assert _call(node, ex, Trigger, "/player/is_paused", timeout=30).success
                untouched = termios.tcgetattr(slave) == before
                proc.send_signal(signal.SIGINT)
                out, err = proc.communicate(timeout=30)
            finally:
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
    finally:
        os.close(master)
        os.close(slave)
    assert piped.returncode == 0, piped.stderr
    assert "/inceptor/collective: 5" in piped.stdout
    assert "\r" not in piped.stdout and "[RUNNING]" not in piped.stdout
    assert "Press SPACE" not in piped.stderr and "behind its clock" not in piped.stderr
    assert proc.returncode == 0, err
    assert untouched and "Press SPACE" not in err


def test_per_topic_subscriber_counts_parse_and_refuse_in_one_line():
    """``wait_for_topic_subscribers``: 'TOPIC=N' entries (a topic more stages read waits for
    more subscribers than the others); anything else is a ParameterError naming the entry."""
    from arm_rostools.errors import ParameterError
    from arm_rostools.play.parameters import topic_counts

    assert topic_counts(["/airframe/acceleration=3", "/a/b=0"]) == {
        "/airframe/acceleration": 3, "/a/b": 0}
    for bad in ("/a", "/a=-1", "/a=x", "=2"):
        with pytest.raises(ParameterError, match=re.escape(repr(bad))):
            topic_counts([bad])
