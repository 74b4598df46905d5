"""The bounce loop in discrete time and over ROS topics (issue 21 item 5; arm_coupling.discrete,
arm_bringup.vehicle_loop): the sampled loop's roots against the continuous loop's, and the
topic loop of a vehicle node and a pilot node on simulated time against the batch simulation,
sample by sample, at two replay rates."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_coupling.discrete import DiscreteLoop
from arm_coupling.elements import Actuator, ForwardPath
from arm_coupling.loop import BounceLoop
from arm_coupling.pilots import second_order
from arm_coupling.rotorcraft import load_rotorcraft

#: The review's lever model at 22.5 s (tests/test_loop_elements.py).
ARM = second_order("arm 22.5 s", math.radians(-7.766) / 9.80665 * 9.274, 0.2887, 1.450, 9.274)
PATH = ForwardPath(0.01, Actuator(10.0, 0.7))


@pytest.fixture(scope="module")
def bo105():
    return load_rotorcraft("bo105")


def test_the_sampled_loop_has_the_continuous_loop_s_roots(bo105):
    """Every continuous root λ of the loop at G = 3 maps to a sampled root z = e^(λ dt): within
    1 % of |λ| for the slow roots (the two zero-order holds add about one sample of lag)."""
    g = 3.0
    continuous = BounceLoop(bo105, ARM, path=PATH).eigenvalues(g)
    sampled = DiscreteLoop(bo105, ARM, g, 1e-3, path=PATH).eigenvalues()
    for lam in continuous[np.abs(continuous) < 2 * np.pi * 5]:
        z = sampled[np.argmin(np.abs(sampled - np.exp(lam * 1e-3)))]
        assert abs(np.log(z) / 1e-3 - lam) < 0.01 * abs(lam)


def test_the_batch_follows_its_own_equations(bo105):
    loop = DiscreteLoop(bo105, ARM, 3.0, 1e-3, path=PATH)
    phi, acc = loop.batch(200, gust=0.01)
    assert phi[0] == 0.0  # the pilot at rest: its first angle is zero
    assert acc[0] == pytest.approx(loop.vehicle_step(loop.initial_vehicle(0.01), 0.0)[0])
    assert np.all(np.isfinite(phi)) and np.abs(phi).max() > 0


@pytest.mark.ros
@pytest.mark.parametrize("rate", [math.inf, 2.0])
def test_the_topic_loop_carries_the_batch_simulation_sample_by_sample(bo105, monkeypatch,
                                                                      rate):
    """The vehicle node and the pilot node in lockstep on simulated time: every lever angle and
    acceleration they published equals the batch's to the last bit, stamped k·dt, whatever the
    replay rate (as fast as possible, and twice real time)."""
    from arm_bringup.vehicle_loop import run_topic_loop
    from arm_rostools.ros_env import DomainLease, ros_environment

    loop = DiscreteLoop(bo105, ARM, 0.9 * BounceLoop(bo105, ARM, path=PATH).critical_gearing(),
                        1e-3, path=PATH)
    samples = 400
    with DomainLease() as lease:
        for key, value in ros_environment(lease.domain_id).items():
            if key.startswith("ROS_") or key == "RMW_IMPLEMENTATION":
                monkeypatch.setenv(key, value)
        record = run_topic_loop(loop, samples, 0.01, domain_id=lease.domain_id, rate=rate)
    phi, acc = loop.batch(samples, 0.01)
    assert np.array_equal(record.lever_angle, phi)
    assert np.array_equal(record.acceleration, acc)
    assert np.array_equal(record.stamps_ns, np.arange(samples) * 1_000_000)


@pytest.mark.ros
def test_the_recorded_bag_equals_the_batch_simulation(bo105, monkeypatch, tmp_path):
    """The project's recorder beside the two nodes: the bag holds every sample of both topics
    and of /clock, and its lever angles and accelerations, read back, are the batch's."""
    from arm_bringup.vehicle_loop import (
        ACCELERATION_TOPIC,
        LEVER_TOPIC,
        read_loop_bag,
        run_topic_loop,
    )
    from arm_rostools.bags import BagReader
    from arm_rostools.ros_env import DomainLease, ros_environment

    loop = DiscreteLoop(bo105, ARM, 3.0, 1e-3, path=PATH)
    samples = 300
    with DomainLease() as lease:
        for key, value in ros_environment(lease.domain_id).items():
            if key.startswith("ROS_") or key == "RMW_IMPLEMENTATION":
                monkeypatch.setenv(key, value)
        run_topic_loop(loop, samples, 0.01, domain_id=lease.domain_id, bag=str(tmp_path / "bag"))
    reader = BagReader(tmp_path / "bag")
    counts = {t.name: t.count for t in reader.topics}
    assert counts == {LEVER_TOPIC: samples, ACCELERATION_TOPIC: samples, "/clock": samples}
    record = read_loop_bag(tmp_path / "bag")
    batch_phi, batch_acc = loop.batch(samples, 0.01)
    assert np.array_equal(record.lever_angle, batch_phi)
    assert np.array_equal(record.acceleration, batch_acc)
    assert np.array_equal(record.stamps_ns, np.arange(samples) * 1_000_000)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """A run of the sample's first 3 s (one instant, 2.5 s), arm process."""
    from conftest import short_log

    from arm_bringup.batch import process

    tmp = tmp_path_factory.mktemp("loop_run")
    return process(short_log(tmp, 300), tmp / "run").output


@pytest.mark.ros
@pytest.mark.integration
def test_arm_vehicle_loop_records_the_batch_simulation_of_a_run_s_instant(short_run, tmp_path,
                                                                         monkeypatch, capsys):
    """``arm vehicle-loop RUN --factor 1.1``: the run's arm at 2.5 s closed over topics past
    its critical gearing; the bag it records is the batch simulation of the same loop, with
    the settings in its metadata, and the command says so."""
    import os

    from arm_bringup.cli.main import main
    from arm_bringup.studies.bounce.compute import instant_pilot
    from arm_bringup.vehicle_loop import read_loop_bag
    from arm_rostools.bags import BagReader
    from arm_rostools.ros_env import DomainLease

    before = {k: v for k, v in os.environ.items() if k.startswith("ROS_")}
    bag = tmp_path / "loop"
    with DomainLease() as probe:  # a free id, named as a user names one
        domain = probe.domain_id
    code = main(["vehicle-loop", str(short_run), "-o", str(bag), "--factor", "1.1",
                 "--seconds", "0.4", "--rate", "inf", "--delay", "0.01", "--actuator",
                 "10,0.7", "--domain-id", str(domain)])
    out = capsys.readouterr().out
    assert code == 0, out
    assert f"ROS_DOMAIN_ID={domain}" in out
    # the command set this process's ROS variables for its nodes, and put them back
    assert {k: v for k, v in os.environ.items() if k.startswith("ROS_")} == before
    assert "the bag equals the batch simulation sample by sample" in out
    t, pilot = instant_pilot(short_run)
    assert t == pytest.approx(2.5)
    craft = load_rotorcraft("bo105")
    g = 1.1 * BounceLoop(craft, pilot, path=PATH).critical_gearing()
    meta = BagReader(bag).custom_metadata
    assert float(meta["gearing"]) == pytest.approx(g, rel=1e-12)
    assert meta["loop_elements"] == \
        "quasi-steady inflow; delay 10 ms (Padé 6), actuator 10 Hz ζ 0.7"
    phi, acc = DiscreteLoop(craft, pilot, float(meta["gearing"]), 1e-3,
                            path=PATH).batch(400, 0.01)
    record = read_loop_bag(bag)
    assert np.array_equal(record.lever_angle, phi) and np.array_equal(record.acceleration, acc)


@pytest.mark.parametrize("argv, message", [
    (["--instant", "3"], "no recorded instant at 3 s"),
    (["--rate", "0"], "must be positive"),
    (["--seconds", "-1"], "must be positive"),
    (["--gearing", "1", "--factor", "1.1"], "not allowed with argument"),
    (["--actuator", "10,-1"], "give two positive numbers"),
    (["--domain-id", "300"], "a ROS domain id lies in 0-232"),
])
@pytest.mark.integration
def test_arm_vehicle_loop_refuses_bad_input_in_one_line(short_run, tmp_path, capsys, argv,
                                                        message):
    from arm_bringup.cli.main import main

    bag = tmp_path / "loop"
    try:
        code = main(["vehicle-loop", str(short_run), "-o", str(bag), *argv])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and message in err
    assert not bag.exists()
