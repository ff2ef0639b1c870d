"""The manipulation skills' failure paths on the stand-in robot, and one slow end-to-end grasp in PyBullet."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from capermoma_bt.framework.builder import build_tree
from capermoma_bt.framework.context import SkillContext
from capermoma_bt.framework.registry import load_plugins
from capermoma_bt.framework.runner import run_built
from capermoma_bt.framework.treefile import load_tree
from capermoma_bt.grasping import GraspCandidate
from capermoma_bt.grasping.pads import centred_on_pads
from capermoma_bt.robot.interface import GripperState, Pose2D
from capermoma_bt.robot.standin import StandinRobot
from capermoma_bt.testing import standin_context
from capermoma_bt_manipulation_skills.placement import excluded

ROOT = Path(__file__).resolve().parents[3]
PLACE_TREE = ROOT / "trees" / "place.xml"


def run(tmp_path: Path, body: str, values: dict, max_sim_time: float = 120.0):
    """Run ``body`` on the stand-in robot with ``values`` on the blackboard; the result and the blackboard."""
    path = tmp_path / "t.xml"
    path.write_text(
        f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree></root>'
    )
    context, robot = standin_context(seed=0)
    context.params.update({"target_label": "apple", "detector": "oracle"})
    plugins = load_plugins()
    # the values are seeded below, which the validator cannot know of
    built = build_tree(load_tree(path), plugins.catalog(), plugins.skill_classes(), context, validate=False)
    for key, value in values.items():
        built.blackboard.set("/" + key, value, record=False)
    result = run_built(built, robot, max_sim_time=max_sim_time)
    return result, built.blackboard


def top_grasp(center, score: float = 1.0) -> GraspCandidate:
    """A grasp from above at ``center`` (palm 4.5 cm above it, closing along map y)."""
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = [-1, 0, 0], [0, 1, 0], [0, 0, -1]
    pose[:3, 3] = np.asarray(center, float) + [0, 0, 0.045]
    return GraspCandidate(pose, 0.08, score, pose[:3, 2].copy(), 1.0, {"center_depth": 0.045})


def test_empty_cloud_fails_with_empty_cloud(tmp_path):
    cloud = (np.zeros((5, 3)), np.zeros((5, 3)))
    result, _ = run(tmp_path, '<SynthesizeGrasps target_cloud="{tc}" grasps="{g}"/>', {"tc": cloud})
    assert result.outcome == "FAILURE"
    assert result.failures[0]["reason"].startswith("empty_cloud: the target's map has 5 points")


def test_no_grasps_fails_placement(tmp_path):
    result, _ = run(tmp_path, '<PlanBasePlacement grasps="{g}" base_goal="{b}" grasp="{x}"/>', {"g": []})
    assert result.outcome == "FAILURE" and result.failures[0]["reason"] == "no_grasps: the grasp list is empty"


def test_unreachable_grasp_fails_placement_with_reason(tmp_path):
    # 2.5 m above the floor: no cell of the reachability map is that high
    result, _ = run(
        tmp_path, '<PlanBasePlacement grasps="{g}" base_goal="{b}" grasp="{x}"/>', {"g": [top_grasp([1.0, 0.0, 2.5])]}
    )
    assert result.outcome == "FAILURE"
    assert result.failures[0]["reason"].startswith("no_placement: no_reachable_base_pose")


def test_reachable_grasp_gets_a_base_pose_within_reach(tmp_path):
    target = np.array([1.0, 0.5, 0.6])
    result, bb = run(
        tmp_path,
        '<PlanBasePlacement grasps="{g}" base_goal="{b}" grasp="{x}" grasp_index="{i}"/>',
        {"g": [top_grasp(target)]},
    )
    assert result.outcome == "SUCCESS"
    base = bb.get("/b")
    assert 0.25 <= np.hypot(base.x - target[0], base.y - target[1]) <= 1.0
    assert bb.get("/i") == 0


def test_grasp_out_of_reach_fails_with_ik_failed(tmp_path):
    # 3 m in front of a base that may move 5 cm: no IK
    result, bb = run(
        tmp_path, '<GraspObject grasp="{g}" base_motion="0.05" failure="{f}"/>', {"g": top_grasp([3.0, 0.0, 0.6])}
    )
    assert result.outcome == "FAILURE"
    assert bb.get("/f") == "ik_failed"
    assert result.failures[-1]["reason"].startswith("ik_failed: no pre-grasp IK")


def test_failures_exclude_grasps_and_base_poses():
    base = Pose2D(1.0, 2.0, 0.0)
    drop, bases = excluded(
        [
            {"reason": "missed", "grasp_index": 3, "base": base},
            {"reason": "ik_failed", "grasp_index": 1, "base": base},
            {"reason": "collision", "grasp_index": 2, "base": base},
            {"reason": "plan_failed", "grasp_index": 2, "base": Pose2D(0.0, 0.0, 0.0)},
        ]
    )
    assert drop == {3, 2}  # missed once, or its placement failed twice
    assert [g for g, _ in bases] == [1, 2, 2]


def test_failure_is_branches_on_the_reason(tmp_path):
    body = '<FailureIs failure="{f}" one_of="missed, slipped"/>'
    assert run(tmp_path, body, {"f": "slipped"})[0].outcome == "SUCCESS"
    assert run(tmp_path, body, {"f": "ik_failed"})[0].outcome == "FAILURE"


def test_note_and_clear_failures(tmp_path):
    body = (
        '<Sequence><NoteGraspFailure failure="{f}" grasp_index="{i}" failures="{fl}"/>'
        '<NoteGraspFailure failure="{f}" grasp_index="{i}" failures="{fl}"/></Sequence>'
    )
    result, bb = run(tmp_path, body, {"f": "missed", "i": 4})
    assert result.outcome == "SUCCESS"
    assert [e["grasp_index"] for e in bb.get("/fl")] == [4, 4]
    result, bb = run(tmp_path, '<ClearGraspFailures failures="{fl}"/>', {"fl": [{"grasp_index": 1}]})
    assert bb.get("/fl") == []


@pytest.mark.slow
def test_grasps_carries_and_places_the_apple_in_scenario1_pose0():
    from capermoma_bt.experiments.trial import run_trial

    trial = run_trial(
        ROOT / "trees" / "capermoma.xml",
        "scenario1",
        pose=0,
        seed=0,
        max_sim_time=240.0,
        oracle_bound=False,
        write_csv=False,
    )
    assert trial.outcome == "success", trial.failure_reason
    assert trial.metrics["grasped"] and trial.metrics["placed"]  # ground truth: lifted, then at rest
    assert trial.stage("place").sim_s < 60.0  # in the region, off the hand
    assert not [c for c in trial.metrics.get("base_contacts", []) if "table" in str(c)]


# ------------------------------------------------------------------------------------ holding and placing


class HoldingStandin(StandinRobot):
    """The stand-in robot with an object in the hand until it opens, or until ``drop_at`` (sim s)."""

    def __init__(self, drop_at: float | None = None, **kwargs) -> None:
        super().__init__(**kwargs)
        self.drop_at = drop_at
        self.holding = True

    def open_gripper(self, width: float = 0.135) -> None:
        self.holding = False
        super().open_gripper(width)

    def gripper_state(self) -> GripperState:
        if self.drop_at is not None and self.now() >= self.drop_at:
            self.holding = False
        if self.holding:
            return GripperState(width=0.074, moving=False, contact_bodies=(7,), both_fingers_in_contact=True)
        return super().gripper_state()


def run_place(robot, place_target, max_sim_time: float = 150.0, log=None):
    """The PlaceObject subtree (trees/place.xml) alone on ``robot``, holding the apple as grasped from above
    at (0.8, 0, 0.54)."""
    context = SkillContext(
        robot=robot,
        clock=robot,
        rng=np.random.default_rng(0),
        params={"seed": 0, "target_label": "apple", "detector": "oracle", "place_target": place_target},
        **({"log": log} if log else {}),
    )
    plugins = load_plugins()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "place_alone.xml"
        shutil.copy(PLACE_TREE, Path(tmp) / "place.xml")  # includes stay inside the including file's folder
        path.write_text(
            '<root BTCPP_format="4" main_tree_to_execute="Main"><include path="place.xml"/>'
            '<BehaviorTree ID="Main"><SubTree ID="PlaceObject" grasp="{g}" support_height="{h}" '
            'placed_at="{p}"/></BehaviorTree></root>'
        )
        doc = load_tree(path)
    built = build_tree(doc, plugins.catalog(), plugins.skill_classes(), context, validate=False)
    grasp = centred_on_pads(top_grasp([0.8, 0.0, 0.5375]))
    built.blackboard.set("/g", grasp, record=False)
    built.blackboard.set("/h", 0.5, record=False)
    return run_built(built, robot, max_sim_time=max_sim_time)


PLACE = {"center": (1.5, 1.0), "size": (0.3, 0.3), "yaw": 0.0, "height": 0.45}


def test_place_without_a_target_fails():
    result = run_place(HoldingStandin(), None, max_sim_time=5.0)
    assert result.outcome == "FAILURE"
    assert result.failures[-1]["reason"].startswith("no_place_target")


def test_place_with_an_empty_hand_fails_not_holding():
    result = run_place(StandinRobot(), PLACE, max_sim_time=5.0)
    assert result.outcome == "FAILURE" and result.failures[-1]["reason"] == "not_holding: nothing between the fingers"


def test_an_object_lost_on_the_way_fails_dropped():
    result = run_place(HoldingStandin(drop_at=4.0), PLACE, max_sim_time=30.0)
    assert result.outcome == "FAILURE"
    assert result.failures[-1]["reason"].startswith("dropped: the object fell out of the hand")
    assert result.sim_time == pytest.approx(4.0, abs=0.15)


def test_a_place_target_out_of_reach_fails_place_unreachable():
    result = run_place(HoldingStandin(), {**PLACE, "height": 2.5}, max_sim_time=60.0)
    assert result.outcome == "FAILURE"
    assert result.failures[-1]["reason"].startswith("place_unreachable: no base pose reaches the place target")


def test_an_object_the_camera_does_not_find_after_release_fails_not_placed():
    # the stand-in's room is empty: the whole put-down runs, then nothing is seen where the hand let go
    robot = HoldingStandin()
    result = run_place(robot, PLACE)
    assert result.outcome == "FAILURE"
    assert result.failures[-1]["reason"].startswith("not_placed: the camera does not see the object")
    assert not robot.holding and result.sim_time < 60.0


def test_a_region_whose_centre_is_out_of_reach_gets_a_reachable_spot_inside_it():
    # a 2 m long region across the stand-in room's wall (x = 3): its centre (3.7, 0) lies 0.7 m behind the
    # wall, out of reach of every base pose in the room (only the region's centre used to be tried); its
    # part near the wall is within reach
    robot = HoldingStandin()
    region = {"center": (3.7, 0.0), "size": (2.0, 0.3), "yaw": 0.0, "height": 0.45}
    result = run_place(robot, region)
    assert result.outcome == "FAILURE"
    reason = result.failures[-1]["reason"]
    # the put-down ran (the stand-in's empty room has nothing to see afterwards) at a spot in the region
    assert reason.startswith("not_placed: the camera does not see the object near where it was released"), reason
    released = [float(v) for v in reason.split("released (")[1].rstrip(")").strip("[]").split(",")]
    # inside the region (x from 2.7, |y| <= 0.15), on the side the robot reaches, far from the centre
    assert 2.7 <= released[0] <= 3.7 - 0.4 and abs(released[1]) <= 0.15 + 0.02
    assert not robot.holding


class PutDownCheckerStandin(HoldingStandin):
    """Holding; counts the collision checkers made with the object attached (the carry fold's is the first)
    and lets :meth:`put_down_checker` replace the one made at that count."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.attached_checkers = 0

    def collision_checker(self, ignore_bodies=(), attached_body=None):
        check = super().collision_checker(ignore_bodies, attached_body)
        if attached_body is None:
            return check
        self.attached_checkers += 1
        return self.put_down_checker(self.attached_checkers, check)

    def put_down_checker(self, count, check):
        return check


class BlockedPutDownStandin(PutDownCheckerStandin):
    """Every configuration but the present one collides for the ``blocked_checkers`` put-down checkers
    after the fold's."""

    def __init__(self, blocked_checkers: int, **kwargs) -> None:
        super().__init__(**kwargs)
        self.blocked_checkers = blocked_checkers

    def put_down_checker(self, count, check):
        if not 2 <= count < 2 + self.blocked_checkers:
            return check
        calls = [0]

        def pre_place_blocked(q):
            calls[0] += 1
            return calls[0] == 1  # the present configuration (checked first) is free, the pre-place one not

        return pre_place_blocked


def test_a_base_pose_the_arm_cannot_place_from_gives_way_to_the_next():
    messages: list[str] = []
    robot = BlockedPutDownStandin(blocked_checkers=1)
    result = run_place(robot, PLACE, log=messages.append)
    assert any("place base failed: the pre-place configuration collides; trying the next" in m for m in messages)
    assert robot.attached_checkers == 3  # the fold, the first base pose, the second
    # the put-down ran from the second base pose (the stand-in's room has nothing to see afterwards)
    assert result.failures[-1]["reason"].startswith("not_placed: the camera does not see the object"), result.failures
    assert not robot.holding


def test_when_every_base_pose_fails_the_place_fails_place_unreachable():
    robot = BlockedPutDownStandin(blocked_checkers=100)
    result = run_place(robot, PLACE)
    assert result.outcome == "FAILURE"
    assert result.failures[-1]["reason"] == (
        "place_unreachable: every base pose for the place target failed (the pre-place configuration collides)"
    )
    assert robot.holding  # it never let go


def test_the_arm_folds_for_carrying_after_the_base_backed_off_the_support():
    # folding where the grasp ended swings the object down across the support it was lifted from
    messages: list[str] = []
    robot = HoldingStandin()
    result = run_place(robot, PLACE, log=messages.append)
    assert result.failures[-1]["reason"].startswith("not_placed: the camera does not see the object"), result.failures
    assert any("backing off 0.25 m from the support before folding the arm" in m for m in messages), messages


class NoBaseMoveStandin(HoldingStandin):
    """Holding; with the object attached, every configuration whose base is off the present pose collides."""

    def collision_checker(self, ignore_bodies=(), attached_body=None):
        check = super().collision_checker(ignore_bodies, attached_body)
        if attached_body is None:
            return check
        pose = self.base_pose()

        def here(q) -> bool:
            x, y = q.get("odom_x_joint", pose.x), q.get("odom_y_joint", pose.y)
            return abs(x - pose.x) < 1e-6 and abs(y - pose.y) < 1e-6 and check(q)

        return here


def test_the_arm_folds_where_it_stands_when_backing_off_would_collide():
    messages: list[str] = []
    result = run_place(NoBaseMoveStandin(), PLACE, max_sim_time=20.0, log=messages.append)
    assert not any("backing off" in m for m in messages)
    assert not [f for f in result.failures if f["node"].endswith("CarryPose")]  # the fold itself went on
    assert any("PlanBase: place base:" in m for m in messages), messages  # and the put-down after it


def run_carry_step(body: str, values: dict, log, max_sim_time: float = 60.0):
    """``body`` (steps of the place subtree) on a stand-in that holds the object, with the place target PLACE."""
    robot = HoldingStandin()
    context = SkillContext(
        robot=robot,
        clock=robot,
        rng=np.random.default_rng(0),
        params={"seed": 0, "target_label": "apple", "detector": "oracle", "place_target": PLACE},
        log=log,
    )
    plugins = load_plugins()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.xml"
        path.write_text(
            f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}</BehaviorTree></root>'
        )
        doc = load_tree(path)
    built = build_tree(doc, plugins.catalog(), plugins.skill_classes(), context, validate=False)
    for key, value in values.items():
        built.blackboard.set("/" + key, value, record=False)
    return run_built(built, robot, max_sim_time=max_sim_time), robot


def test_a_drive_near_the_place_region_that_fails_drives_to_a_new_stop():
    # the first stop, 0.9 m from the region's point, lies behind the room's wall (x = 3): the map blocks it
    # (goal_blocked); a stop chosen anew on the map as it is now, on the same circle, is reached
    messages: list[str] = []
    result, robot = run_carry_step(
        '<DriveNearPlace stop="{s}" near_point="{n}"/>',
        {"s": Pose2D(3.2, 1.0, np.pi), "n": np.array([2.3, 1.0])},
        messages.append,
    )
    assert any("drive near the place target failed" in m and "a new stop at" in m for m in messages), messages
    assert result.outcome == "SUCCESS", result.failures
    pose = robot.base_pose()
    assert pose.x < 2.7 and np.hypot(pose.x - 2.3, pose.y - 1.0) == pytest.approx(0.9, abs=0.15)


class UnseenPathStandin(PutDownCheckerStandin):
    """The first put-down checker finds the present and the pre-place configuration free but every state
    between blocked (the space there not yet seen); later checkers are free."""

    def put_down_checker(self, count, check):
        if count != 2:
            return check
        calls = [0]

        def unseen_between(q):
            calls[0] += 1  # the start, the goal, then start and goal again in the planner
            return calls[0] <= 4 and bool(check(q))

        return unseen_between


def test_no_free_path_to_the_pre_place_pose_looks_there_then_plans_again_from_the_same_base():
    messages: list[str] = []
    robot = UnseenPathStandin()
    result = run_place(robot, PLACE, log=messages.append)
    assert any("looking between the hand and it, then planning again" in m for m in messages), messages
    assert not any("place base failed" in m for m in messages), messages  # the same base pose, planned again
    assert robot.attached_checkers == 3  # the fold, the first plan, the plan after looking
    assert result.failures[-1]["reason"].startswith("not_placed: the camera does not see the object"), result.failures
    assert not robot.holding


class HeadInTheWayStandin(HoldingStandin):
    """Holding; for the put-down checkers, a head tilted down below -0.2 rad collides with the carried hand."""

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.tilts_checked: list[float] = []

    def collision_checker(self, ignore_bodies=(), attached_body=None):
        check = super().collision_checker(ignore_bodies, attached_body)
        if attached_body is None:
            return check

        def head_clear(q):
            self.tilts_checked.append(float(q["head_tilt_joint"]))
            return q["head_tilt_joint"] > -0.2 and bool(check(q))

        return head_clear


def test_a_head_in_the_carried_hands_way_is_raised_before_the_put_down_is_planned_again():
    messages: list[str] = []
    robot = HeadInTheWayStandin()
    result = run_place(robot, PLACE, log=messages.append)
    assert min(robot.tilts_checked) < -0.2  # it looked down at the region on the way
    assert any("raising the head, then planning again" in m for m in messages), messages
    assert not any("place base failed" in m for m in messages), messages
    assert result.failures[-1]["reason"].startswith("not_placed: the camera does not see the object"), result.failures
    assert not robot.holding
