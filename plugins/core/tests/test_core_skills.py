"""The core skills on the stand-in robot, through the public API only."""

from __future__ import annotations

from pathlib import Path

import pytest

from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.runner import run_tree
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.testing import standin_context


def run(tmp_path: Path, body: str, **kw):
    path = tmp_path / "t.xml"
    path.write_text(
        f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree></root>'
    )
    context, robot = standin_context(seed=0)
    result = run_tree(load_tree(path), context, robot, viz="none", plugins=load_plugins(), **kw)
    return result, robot


def test_move_base_reaches_the_goal_at_the_robots_speed(tmp_path):
    result, robot = run(tmp_path, '<MoveBase x="1.5" y="-0.9" theta="1.0"/>')
    assert result.outcome == "SUCCESS"
    pose = robot.base_pose()
    assert abs(pose.x - 1.5) <= 0.05 and abs(pose.y + 0.9) <= 0.05 and abs(pose.theta - 1.0) <= 0.05
    distance = (1.5**2 + 0.9**2) ** 0.5
    assert result.sim_time >= (distance - 0.05) / 0.3  # no faster than 0.3 m/s, diagonals included
    robot.step(1.0)
    assert robot.base_velocity() == (0.0, 0.0, 0.0)  # MoveBase stopped the base


def test_move_base_fails_when_it_bumps_a_wall(tmp_path):
    result, _ = run(tmp_path, '<MoveBase x="9" y="0"/>')
    assert result.outcome == "FAILURE"
    assert result.failures[-1]["reason"] == "the base bumped into something"


def test_move_joints_parses_targets_and_waits(tmp_path):
    result, robot = run(tmp_path, '<MoveJoints targets="arm_lift_joint=0.4; head_pan_joint=-0.5" reached="{r}"/>')
    assert result.outcome == "SUCCESS"
    assert result.sim_time == pytest.approx(2.0)  # arm_lift at 0.2 m/s is the slowest
    assert robot.joint_positions()["arm_lift_joint"] == pytest.approx(0.4)


@pytest.mark.parametrize(
    "targets, reason",
    [
        ("arm_lift_joint", "targets: 'arm_lift_joint' is not joint=value"),
        ("arm_lift_joint=up", "targets: 'up' (for arm_lift_joint) is not a number"),
    ],
)
def test_move_joints_bad_targets_fail_with_reason(tmp_path, targets, reason):
    result, _ = run(tmp_path, f'<MoveJoints targets="{targets}"/>')
    assert result.outcome == "FAILURE" and result.failures[0]["reason"] == reason


def test_gripper_wait_log_and_check(tmp_path):
    result, robot = run(
        tmp_path,
        """<Sequence>
        <CloseGripper width="{w}"/>
        <OpenGripper width="0.08"/>
        <Wait seconds="1.5"/>
        <Log message="hello"/>
        <SetBlackboard output_key="mode" value="3.0"/>
        <CheckBlackboard key="{mode}" equals="3"/>
        <Inverter><CheckBlackboard key="{mode}" equals="4"/></Inverter>
      </Sequence>""",
    )
    assert result.outcome == "SUCCESS"
    assert robot.gripper_state().width == pytest.approx(0.08)
    assert result.sim_time_by_skill["Wait"] == pytest.approx(1.5)
