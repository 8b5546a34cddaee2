"""Balance feedback that helps (issue 14): pushed while walking in place, each gait with its gyro feedback on
survives a chest impulse that, with the feedback off, knocks it over. The short version of
benches/push_recovery.py, which bisects the largest impulse survived per direction (figures in the README)."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benches"))
from push_recovery import survives  # noqa: E402  (the benchmark's own trial, one source for both)


@pytest.mark.parametrize(
    "name, direction, impulse",
    [("backward", (-1.0, 0.0), 3.0), ("left", (0.0, 1.0), 2.5)],
)
def test_feedback_on_survives_a_push_that_feedback_off_does_not(name, direction, impulse):
    # Seed 0, the push at the same gait phase in both runs (measured: on survives 3.0 N s backward at all four
    # quarter phases, off at none; 2.5 N s left: on at all four, off falls at two, this one among them).
    assert survives(impulse, direction, True, seed=0, phase=0.0), f"{name} {impulse} N s, feedback on"
    assert not survives(impulse, direction, False, seed=0, phase=0.0), f"{name} {impulse} N s, feedback off"


@pytest.mark.parametrize(
    "name, direction, impulse",
    [("right", (0.0, -1.0), 2.0), ("forward", (1.0, 0.0), 3.0)],
)
def test_zmp_feedback_on_survives_a_push_that_feedback_off_does_not(name, direction, impulse):
    # Seed 0, phase 0 (measured: 2.0 N s right, on survives at all four quarter phases, off falls at three;
    # 3.0 N s forward, on at all four, off falls at three, this one among them).
    assert survives(impulse, direction, True, seed=0, phase=0.0, gait="zmp"), f"{name} {impulse} N s, on"
    assert not survives(impulse, direction, False, seed=0, phase=0.0, gait="zmp"), f"{name} {impulse} N s, off"
