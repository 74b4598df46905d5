"""Shared test helpers."""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

import pytest

# every test that starts ROS leases its own domain; a ROS_DOMAIN_ID of the shell (arm run and
# arm vehicle-loop honour it) must not put two test runs, or a test and the user, in one domain
os.environ.pop("ROS_DOMAIN_ID", None)

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"
#: The impedance stage's outputs, published at the frozen instants (every 5 s from 2.5 s).
IMPEDANCE = ["/arm/impedance/lever", "/arm/impedance/stiffness", "/arm/impedance/damping",
             "/arm/impedance/variants"]
COCKPIT_YAML = ROOT / "ros_ws" / "src" / "arm_ik" / "arm_ik" / "cockpits" / "collective.yaml"


def short_log(tmp_path: Path, rows: int) -> Path:
    """The shipped sample's comment header and its first ``rows`` samples (100 Hz rows)."""
    lines = SAMPLE.read_text().splitlines()
    header = [i for i, line in enumerate(lines) if line.startswith("time,")][0]
    path = tmp_path / "short.csv"
    path.write_text("\n".join(lines[:header + 1 + rows]) + "\n")
    return path


def unreachable_cockpit(tmp_path: Path) -> Path:
    """The collective cockpit with its pivot moved 44 cm forward: the grip is out of reach."""
    far = tmp_path / "far.yaml"
    text = COCKPIT_YAML.read_text()
    assert "pivot_m: [-0.035, -0.059, -0.592]" in text
    far.write_text(text.replace("pivot_m: [-0.035, -0.059, -0.592]",
                                "pivot_m: [0.4, -0.059, -0.592]"))
    return far


#: The IK trajectory recorded on the full shipped sample, every 50th sample (tests/data).
IK_REFERENCE = ROOT / "tests" / "data" / "ik_reference" / "collective_pilot_sample.npz"
#: The thesis' frozen instants (4.3.3): every 5 s from t = 2.5 s.
FROZEN_FIRST_NS, FROZEN_PERIOD_NS = 2_500_000_000, 5_000_000_000
#: Lever rotation axis per unit positive lever angle: -θ about +y (arm_ik.cockpit).
LEVER_AXIS = (0.0, -1.0, 0.0)


def lever_twists(model, cockpit, q):
    """g = [ω × (p - pivot); ω] per unit lever rotation at the grip point p of each posture
    (N, 7) -> (N, 6), written here from the lever's geometry (not the cockpit's code)."""
    import numpy as np

    axis = np.array(LEVER_AXIS)
    grip = model.hand_pose(q)[0]
    return np.hstack([np.cross(axis, grip - cockpit.pivot), np.tile(axis, (len(q), 1))])


def frozen_instants():
    """The collective pilot's left arm placed in the collective cockpit, and (t [s], q, q̇, a,
    g) at the 12 frozen instants of the shipped sample (activations from the static
    optimisation, g from :func:`lever_twists`)."""
    import numpy as np

    from arm_dynamics.optimisation import StaticOptimisation
    from arm_ik.cockpit import load_cockpit
    from arm_model import ArmModel

    cockpit = load_cockpit("collective")
    model = cockpit.place(ArmModel.preset("collective_pilot", "left"))
    d = np.load(IK_REFERENCE)
    rows = np.flatnonzero((d["stamp_ns"] - FROZEN_FIRST_NS) % FROZEN_PERIOD_NS == 0)
    assert len(rows) == 12
    q, qd, qdd = d["q"][rows], d["qd"][rows], d["qdd"][rows]
    a = StaticOptimisation(model).solve_many(q, qd, qdd).activation
    return model, (d["stamp_ns"][rows] * 1e-9, q, qd, a, lever_twists(model, cockpit, q))


@pytest.fixture(scope="session")
def instants():
    """:func:`frozen_instants`, computed once for every test module that uses it."""
    return frozen_instants()


def run_study_cli(argv):
    """``arm study ...`` in this process (the study subcommands' own parser): its exit code."""
    import argparse

    from arm_bringup.cli import study as cli_study

    parser = argparse.ArgumentParser(prog="arm")
    sub = parser.add_subparsers(dest="command", required=True)
    cli_study.register(sub)
    args = parser.parse_args(argv)
    return args.func(args)


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) of a PNG file, which must be whole (signature, IHDR first, IEND last)."""
    import struct

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    assert data[12:16] == b"IHDR" and data[-8:-4] == b"IEND", path
    return struct.unpack(">II", data[16:24])


@contextmanager
def ros_node(domain_id: int, monkeypatch, name: str = "test_node"):
    """An rclpy node and executor in this process, in their own context in ``domain_id`` with
    localhost discovery; torn down on exit."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from arm_rostools.ros_env import ros_environment

    for key, value in ros_environment(domain_id).items():
        if key.startswith("ROS_") or key == "RMW_IMPLEMENTATION":
            monkeypatch.setenv(key, value)
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    node = rclpy.create_node(name, context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        yield node, ex
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def bag_payloads(bag: Path, topics) -> dict[str, list[bytes]]:
    """Serialized messages per topic of a bag, in bag (log time) order."""
    from arm_rostools.bags import BagReader

    out: dict[str, list[bytes]] = {t: [] for t in topics}
    for m in BagReader(bag).messages(list(topics)):
        out[m.topic].append(bytes(m.data))
    return out
