"""The live graph against the batch path on the whole shipped sample: every stage's bytes and
the 12 frozen instants (a file of its own, so that a test worker runs it beside the rest)."""

from __future__ import annotations

import pytest
from conftest import IMPEDANCE, SAMPLE, bag_payloads

from arm_bringup.batch import process
from arm_bringup.live import run

pytestmark = pytest.mark.ros


@pytest.mark.slow
def test_live_and_batch_are_equal_bit_for_bit_on_the_full_sample(tmp_path):
    """Every per-sample message of every stage (kinematics, torques, activations, reserves) and
    the impedance of the 12 frozen instants of the whole shipped sample, live (unthrottled)
    against ``arm process``."""
    batch_bag = process(SAMPLE, tmp_path / "batch").output
    summary = run(SAMPLE, tmp_path / "live", rate=1000.0)
    assert not summary.problems, summary.text()
    assert summary.input_samples == 60001
    assert bag_payloads(summary.output, summary.per_sample) == bag_payloads(
        batch_bag, summary.per_sample)
    live_impedance = bag_payloads(summary.output, IMPEDANCE)
    assert [len(live_impedance[t]) for t in IMPEDANCE] == [12, 12, 12]
    assert live_impedance == bag_payloads(batch_bag, IMPEDANCE)
