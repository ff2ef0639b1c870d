"""The honesty guard (issue 10): whole trials with the simulator's ground truth fenced off from the skills.

The fence (capermoma_bt.experiments.honesty) hands the skills a robot that offers only what the HSR
senses and commands, a fenced world and a clock with only ``now()``; every other read is recorded
and raised. The unit tests show that the fence catches reads (it can fail); the trials, one per
scenario of Experiment 1 with every realism step on and the color detector, must record none
(``slow``: about a minute each; CI runs them with the rest of ``make test``).
"""

from __future__ import annotations

import numpy as np
import pytest

from capermoma_bt.experiments.honesty import GroundTruthFence, GroundTruthRead
from capermoma_bt.experiments.trial import run_trial
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.robot.standin import StandinRobot


class _SimLike(StandinRobot):
    """The stand-in with the simulated robot's ground-truth accessors."""

    client = 0

    def ground_truth_base_pose(self):
        return self.base_pose()

    def localisation_error(self):
        return (0.0, 0.0)


def _fenced(allow_segmentation: bool = False) -> tuple[SkillContext, GroundTruthFence]:
    robot = _SimLike()
    context = SkillContext(robot=robot, clock=robot, world=object(), rng=np.random.default_rng(0))
    fence = GroundTruthFence(allow_segmentation=allow_segmentation)
    fence.install(context)
    return context, fence


def test_the_fence_lets_sensors_through_and_records_every_read_of_ground_truth():
    context, fence = _fenced()
    robot = context.robot
    assert robot.base_pose() is not None and robot.joint_positions()  # sensed: through
    robot.laser_scan()
    assert context.clock.now() == 0.0
    for read in (
        lambda: robot.ground_truth_base_pose(),
        lambda: robot.client,
        lambda: context.world.ground_truth,
        lambda: context.clock.world,
    ):
        with pytest.raises(GroundTruthRead):
            read()
    try:  # a skill that swallows the exception still leaves the record
        robot.localisation_error()
    except Exception:  # noqa: BLE001
        pass
    assert getattr(robot, "no_such_sensor", None) is None  # absent is absent, not a read
    assert len(fence.reads) == 5
    assert "robot.ground_truth_base_pose" in fence.reads[0] and "test_honesty_guard.py" in fence.reads[0]


def test_camera_frames_come_without_segmentation_except_for_the_oracle():
    context, fence = _fenced()
    frame = context.robot.camera_frame()
    assert frame.depth.shape == frame.rgb.shape[:2]  # what the camera measures: through
    with pytest.raises(GroundTruthRead):
        np.asarray(frame.segmentation)
    with pytest.raises(GroundTruthRead):
        dict(frame.instance_labels)
    assert len(fence.reads) == 2
    context, fence = _fenced(allow_segmentation=True)
    assert np.asarray(context.robot.camera_frame().segmentation).ndim == 2
    assert fence.reads == []


@pytest.mark.slow
@pytest.mark.parametrize("world", ["scenario1", "scenario2", "scenario3", "scenario4"])
def test_a_whole_honest_trial_reads_no_ground_truth(world):
    trial = run_trial(
        "trees/capermoma.xml",
        world,
        pose=0,
        seed=0,
        detector="color",
        sensing="honest",
        fence_ground_truth=True,
        oracle_bound=False,
        write_csv=False,
        max_sim_time=300.0,  # a bound on the test's time: the guard needs the pipeline run, not its success
    )
    assert trial.outcome != "error", trial.failure_reason
    assert trial.stages["mapping"].sim_s > 0.0  # the pipeline got as far as mapping the target at least
    assert trial.metrics["ground_truth_reads"] == [], trial.metrics["ground_truth_reads"][:5]
