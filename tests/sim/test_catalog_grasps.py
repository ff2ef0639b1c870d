"""Every graspable catalogue kind can be picked up by the simulated HSR's hand (scripted, no planning).

For each kind a small world puts it on a 0.40 m table in front of the robot so that a fixed arm
posture brings the open hand around it: a *side* grasp (arm forward, ``arm_flex = -pi/2``, the palm
at (0.6265, 0.078, 0.323 + lift) in the base frame, approach +x, fingers closing along y) or a *top*
grasp (``wrist_flex = -pi/2`` as well, the palm at (0.474, 0.078, 0.1945 + lift) pointing down). The
hand goes down onto it, closes with the grasp skill's default 12 N, lifts 10 cm; the ground truth
must say ``lifted`` (>= 5 cm up, between both fingers). Kinds in ``UNGRASPABLE_KINDS`` are exempt
and must say why. 80 x 60 camera, no depth noise: a few tenths of a second per kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from capermoma_bt.robot.sensing import parse_sensing
from capermoma_bt.sim.catalog import CATALOG, MAX_PARTS, UNGRASPABLE_KINDS
from capermoma_bt.sim.session import open_session

#: What these tests check is a scripted grasp on the ideal robot (contact-based grasp state, true base pose), named: the default sensing is honest.
IDEAL = parse_sensing("ideal")

TABLE_H = 0.40
ARM_Y = 0.078  # the arm's offset to the left of the base centre
SIDE_PALM = (0.6265, 0.323)  # palm x and z at lift 0, arm forward
TOP_PALM = (0.474, 0.1945)  # palm x and z at lift 0, palm pointing down
PAD_DEPTH = 0.0755  # the pads' centre in front of the palm (the apple test's geometry)
FORCE = 12.0  # the Grasp skill's default closing force


def pad_depth(width: float) -> float:
    """How far in front of the palm the pads' centres are when they hold ``width`` (m).

    The proximal links (0.073 m, pivots 0.0175 m behind the palm) swing in as the hand closes, so a
    thin object is held deeper than a wide one (``capermoma_bt.sim.hsrb``'s finger geometry).
    """
    return -0.0175 + 0.073 * math.cos(math.asin(min(1.0, width / 0.146))) + 0.0385


def top_height(width: float, clearance: float = 0.006) -> float:
    """Palm height above the table for a top grasp of a low object: the closed pads just clear the top."""
    return pad_depth(width) + 0.0225 + clearance


@dataclass(frozen=True)
class Scripted:
    """How the test holds one kind.

    Attributes:
        mode: ``side`` or ``top``.
        yaw: The object's yaw on the table (0: its x axis along the approach).
        height: Side grasp: the pads' centre above the table top. Top grasp: the palm above the top.
        depth: Side grasp: the grasp point in front of the palm (default: the pads' centre).
        part: Index of the primitive to hold (its centre is the grasp point; default the CoM).
    """

    mode: str
    yaw: float = 0.0
    height: float = 0.0
    depth: float = PAD_DEPTH
    part: int | None = None


HOLD: dict[str, Scripted] = {
    "apple": Scripted("side", height=0.0375),
    "mustard_bottle": Scripted("side", yaw=math.pi / 2, height=0.09),
    "coffee_cup": Scripted("side", height=0.045, part=0),
    "green_box": Scripted("side", yaw=math.pi / 2, height=0.11, depth=0.012 + 0.08),
    "white_cup": Scripted("side", height=0.05),
    "grey_can": Scripted("side", height=0.06),
    "orange_box": Scripted("side", height=0.05),
    "green_ball": Scripted("side", height=0.035),
    "red_block": Scripted("side", height=0.03),
    "banana": Scripted("top", height=top_height(0.036), part=3),
    "bowl": Scripted("top", height=top_height(0.019, clearance=0.008), part=4),  # the rim rod at +y (90 deg)
    "tomato_soup_can": Scripted("side", height=0.05),
    "cracker_box": Scripted("side", yaw=math.pi / 2, height=0.11, depth=0.012 + 0.079),
    "sugar_box": Scripted("side", yaw=math.pi / 2, height=0.09),
    "tuna_can": Scripted("top", height=top_height(0.085)),
    "pitcher": Scripted("side", height=0.12, part=0),
    "mug": Scripted("side", height=0.045, part=0),
    "marker": Scripted("top", height=top_height(0.018), part=0),
    "potted_meat_can": Scripted("side", yaw=math.pi / 2, height=0.042),
    "gelatin_box": Scripted("side", yaw=math.pi / 2, height=0.038),
    "pudding_box": Scripted("side", yaw=math.pi / 2, height=0.045),
    "master_chef_can": Scripted("side", height=0.07),
    "chips_can": Scripted("side", height=0.125),
    "tennis_ball": Scripted("side", height=0.0324),
    "foam_brick": Scripted("top", yaw=math.pi / 2, height=top_height(0.05)),
    "wood_block": Scripted("side", height=0.10),
    "bleach_cleanser": Scripted("side", yaw=math.pi / 2, height=0.11, part=0),
}


def _world_text(kind_name: str, hold: Scripted) -> tuple[str, float, float]:
    """A world with the kind where the posture's pads close; returns (YAML, grasp lift, start lift)."""
    kind = CATALOG[kind_name]
    prims = kind.primitives()
    off = prims[hold.part].offset if hold.part is not None else (0.0, 0.0, 0.0)
    c, s = math.cos(hold.yaw), math.sin(hold.yaw)
    if hold.mode == "side":
        gx = SIDE_PALM[0] + hold.depth
        lift = TABLE_H + hold.height - SIDE_PALM[1]
        start_lift = lift + 0.26
        wrist = 0.0
    else:
        gx = TOP_PALM[0]
        lift = TABLE_H + hold.height - TOP_PALM[1]
        start_lift = lift + 0.2
        wrist = -1.5708
    ox = gx - (c * off[0] - s * off[1])
    oy = ARM_Y - (s * off[0] + c * off[1])
    table_cx = 0.40 + 0.35  # near edge 0.40 m ahead of the base centre
    text = f"""\
name: grasp_{kind_name}
walls:
  - {{from: [-1.5, -1.5], to: [2.0, -1.5]}}
  - {{from: [2.0, -1.5], to: [2.0, 1.5]}}
  - {{from: [2.0, 1.5], to: [-1.5, 1.5]}}
  - {{from: [-1.5, 1.5], to: [-1.5, -1.5]}}
tables:
  - {{name: table, center: [{table_cx}, 0.0], size: [0.7, 0.7], height: {TABLE_H}}}
target:
  kind: {kind_name}
  on: table
  poses:
    - [{ox - table_cx:.5f}, {oy:.5f}, {hold.yaw:.5f}]
robot:
  start: [0.0, 0.0, 0.0]
  joints: {{arm_flex_joint: -1.5708, wrist_flex_joint: {wrist}, arm_roll_joint: 0.0, arm_lift_joint: {start_lift:.4f}}}
"""
    return text, lift, start_lift


def test_every_kind_is_scripted_or_documented_as_ungraspable():
    assert set(HOLD) | set(UNGRASPABLE_KINDS) == set(CATALOG)
    assert not set(HOLD) & set(UNGRASPABLE_KINDS)
    assert all(len(why) > 20 for why in UNGRASPABLE_KINDS.values())
    # PyBullet builds compounds of at most 16 shapes
    assert all(len(kind.primitives()) <= MAX_PARTS for kind in CATALOG.values())


@pytest.mark.parametrize("kind_name", sorted(HOLD))
def test_scripted_grasp_lifts_the_kind(tmp_path, kind_name):
    hold = HOLD[kind_name]
    text, lift, _ = _world_text(kind_name, hold)
    path = tmp_path / f"grasp_{kind_name}.yaml"
    path.write_text(text)
    with open_session(path, seed=None, camera_size=(40, 30), depth_noise=False, laser_rays=31, sensing=IDEAL) as sim:
        r, gt = sim.robot, sim.world.ground_truth
        r.open_gripper()
        sim.run_until(lambda: not r.gripper_state().moving, timeout=3.0)
        r.command_joints({"arm_lift_joint": lift})
        assert sim.run_until(lambda: not r.joints_moving(), timeout=5.0)
        sim.step(0.2)
        # the hand went down around the object without pushing it off its spot
        assert gt.displacement(gt.target_name) < 0.01, "the open hand pushed the object"
        r.close_gripper(FORCE)
        sim.step(1.5)
        state = r.gripper_state()
        assert state.both_fingers_in_contact and gt.target_body in state.contact_bodies
        assert state.width < 0.135
        r.command_joints({"arm_lift_joint": lift + 0.10})
        sim.run_until(lambda: not r.joints_moving(), timeout=3.0)
        sim.step(0.5)
        assert gt.lifted(), f"{kind_name} was not lifted (width {state.width:.3f})"
        assert not gt.fell_to_floor(gt.target_name)
