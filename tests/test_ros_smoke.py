"""The ROS stack works on a bare machine: JointState between two processes, isolated."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from arm_rostools.ros_env import DomainLease, ros_environment

pytestmark = pytest.mark.ros

HELPERS = Path(__file__).parent / "ros_helpers"


def _listen(env, count, timeout=30.0):
    return subprocess.run([sys.executable, str(HELPERS / "joint_state_listener.py"), str(count)],
                          env=env, capture_output=True, text=True, timeout=timeout)


def test_joint_state_crosses_processes():
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        talker = subprocess.Popen([sys.executable, str(HELPERS / "token_talker.py")],
                                  env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            result = _listen(env, 20)
        finally:
            talker.terminate()
            talker.wait(timeout=10)
    assert result.returncode == 0, result.stderr
    msgs = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(msgs) == 20
    stamps = [m["stamp"] for m in msgs]
    assert stamps == list(range(stamps[0], stamps[0] + 20)), "messages lost or reordered"
    for m in msgs:
        assert m["name"] == [f"j{i}" for i in range(7)]
        assert m["position"] == [m["stamp"] + 0.125 * i for i in range(7)]
        assert m["velocity"] == [-float(m["stamp"])] * 7


def test_domains_are_isolated():
    """A listener in another domain hears nothing from the talker."""
    with DomainLease() as talk_lease, DomainLease() as listen_lease:
        assert talk_lease.domain_id != listen_lease.domain_id
        talker = subprocess.Popen([sys.executable, str(HELPERS / "token_talker.py")],
                                  env=ros_environment(talk_lease.domain_id),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        try:
            try:
                result = _listen(ros_environment(listen_lease.domain_id), 1, timeout=4.0)
                heard = result.stdout.strip()
            except subprocess.TimeoutExpired as exc:
                heard = (exc.stdout or b"").strip()
        finally:
            talker.terminate()
            talker.wait(timeout=10)
    assert not heard
