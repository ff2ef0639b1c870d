"""The simulator's HSR model: forward kinematics against the hsrb4s reference, and the hand.

The reference numbers are copied from ../shared/reference/hsrb_fk_reference.json (computed from
the public hsrb_description URDF); poses are relative to base_footprint with the base at the origin.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from capermoma_bt.robot import hsrb_model as hm
from capermoma_bt.sim import hsrb

FK_CASES = [
    # reference case 0
    (
        {
            "arm_lift_joint": 0.0,
            "arm_flex_joint": 0.0,
            "arm_roll_joint": 0.0,
            "wrist_flex_joint": 0.0,
            "wrist_roll_joint": 0.0,
            "head_pan_joint": 0.0,
            "head_tilt_joint": 0.0,
        },
        {
            "hand_palm_link": {
                "xyz": [0.158, 0.078, 0.8255],
                "R": [[-1.0, 0.0, 0.0], [-0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
            },
            "head_rgbd_sensor_link": {
                "xyz": [-0.059796, 0.022, 0.967172],
                "R": [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.752], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 42
    (
        {
            "arm_lift_joint": 0.123411,
            "arm_flex_joint": -0.045812,
            "arm_roll_joint": 0.833269,
            "wrist_flex_joint": 1.219175,
            "wrist_roll_joint": -0.370888,
            "head_pan_joint": 1.204462,
            "head_tilt_joint": -0.632291,
        },
        {
            "hand_palm_link": {
                "xyz": [0.081688, -0.0197, 0.870445],
                "R": [
                    [-0.52368, 0.589645, -0.61488],
                    [0.006144, -0.71913, -0.694849],
                    [-0.851893, -0.367656, 0.372971],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [0.009117, 0.085182, 1.034439],
                "R": [[0.933647, -0.211691, 0.288948], [-0.358195, -0.55178, 0.75315], [-0.0, -0.806676, -0.590994]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.813705], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 22
    (
        {
            "arm_lift_joint": 0.341786,
            "arm_flex_joint": -1.98908,
            "arm_roll_joint": -1.508744,
            "wrist_flex_joint": -1.336551,
            "wrist_roll_joint": 3.662685,
            "head_pan_joint": -0.983492,
            "head_tilt_joint": -1.391346,
        },
        {
            "hand_palm_link": {
                "xyz": [0.492316, -0.056359, 0.517563],
                "R": [[-0.977758, 0.093793, 0.187597], [-0.170044, 0.16911, -0.970818], [-0.12278, -0.981124, -0.1494]],
            },
            "head_rgbd_sensor_link": {
                "xyz": [0.13882, -0.168843, 1.039813],
                "R": [[-0.832437, -0.545221, 0.098904], [-0.554119, 0.81907, -0.148581], [-0.0, -0.178489, -0.983942]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.922893], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 21
    (
        {
            "arm_lift_joint": 0.42945,
            "arm_flex_joint": -0.297328,
            "arm_roll_joint": -0.237106,
            "wrist_flex_joint": -1.230232,
            "wrist_roll_joint": -1.909046,
            "head_pan_joint": -0.939489,
            "head_tilt_joint": -1.298119,
        },
        {
            "hand_palm_link": {
                "xyz": [0.381001, 0.036202, 1.109752],
                "R": [[0.223236, 0.04218, 0.973851], [0.890909, 0.396565, -0.2214], [-0.395534, 0.917037, 0.050949]],
            },
            "head_rgbd_sensor_link": {
                "xyz": [0.139183, -0.153094, 1.101521],
                "R": [[-0.807257, -0.568395, 0.158947], [-0.590201, 0.777431, -0.217403], [-0.0, -0.269311, -0.963053]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.966725], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 53
    (
        {
            "arm_lift_joint": 0.581448,
            "arm_flex_joint": -1.738183,
            "arm_roll_joint": -1.634085,
            "wrist_flex_joint": 0.598017,
            "wrist_roll_joint": 3.657665,
            "head_pan_joint": 1.517818,
            "head_tilt_joint": 0.466163,
        },
        {
            "hand_palm_link": {
                "xyz": [0.589105, 0.165927, 0.841028],
                "R": [
                    [0.408361, -0.422857, 0.80897],
                    [-0.748591, 0.352002, 0.561878],
                    [-0.522353, -0.835037, -0.172803],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [-0.029806, -0.146621, 1.199072],
                "R": [[0.998597, 0.023801, 0.047303], [-0.052954, 0.448831, 0.892046], [0.0, -0.893299, 0.449462]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 1.042724], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 31
    (
        {
            "arm_lift_joint": 0.002016,
            "arm_flex_joint": -1.640726,
            "arm_roll_joint": 0.142998,
            "wrist_flex_joint": -1.062161,
            "wrist_roll_joint": 0.980722,
            "head_pan_joint": 1.348601,
            "head_tilt_joint": 0.228069,
        },
        {
            "hand_palm_link": {
                "xyz": [0.538632, 0.105821, 0.185591],
                "R": [
                    [0.495264, -0.757467, 0.425391],
                    [-0.861035, -0.493078, 0.124471],
                    [0.115469, -0.427922, -0.896409],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [-0.044902, -0.098916, 0.944566],
                "R": [[0.975416, 0.049825, 0.214665], [-0.220372, 0.220539, 0.950157], [0.0, -0.974105, 0.226097]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.753008], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 39
    (
        {
            "arm_lift_joint": 0.545802,
            "arm_flex_joint": -1.389783,
            "arm_roll_joint": -2.061476,
            "wrist_flex_joint": 1.140169,
            "wrist_roll_joint": 2.17128,
            "head_pan_joint": 1.332605,
            "head_tilt_joint": -0.016398,
        },
        {
            "hand_palm_link": {
                "xyz": [0.545538, 0.18844, 0.883361],
                "R": [[0.354049, 0.797991, 0.487709], [0.180749, -0.57004, 0.801489], [0.917594, -0.195613, -0.346058]],
            },
            "head_rgbd_sensor_link": {
                "xyz": [-0.034652, -0.049478, 1.241353],
                "R": [[0.971766, -0.003869, 0.235914], [-0.235945, -0.015934, 0.971636], [-0.0, -0.999866, -0.016397]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 1.024901], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 10
    (
        {
            "arm_lift_joint": 0.357672,
            "arm_flex_joint": -0.039219,
            "arm_roll_joint": 1.870832,
            "wrist_flex_joint": 0.634247,
            "wrist_roll_joint": -1.469942,
            "head_pan_joint": -0.694062,
            "head_tilt_joint": -1.304717,
        },
        {
            "hand_palm_link": {
                "xyz": [0.199686, 0.002922, 1.154614],
                "R": [
                    [-0.928128, 0.309678, 0.206586],
                    [-0.371532, -0.735865, -0.566099],
                    [-0.023289, -0.602165, 0.798032],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [0.17289, -0.115256, 1.064404],
                "R": [[-0.639665, -0.741605, 0.202118], [-0.768654, 0.617154, -0.1682], [-0.0, -0.262951, -0.964809]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.930836], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 20
    (
        {
            "arm_lift_joint": 0.024194,
            "arm_flex_joint": -0.221427,
            "arm_roll_joint": 2.941711,
            "wrist_flex_joint": -0.882527,
            "wrist_roll_joint": -1.613108,
            "head_pan_joint": -2.464156,
            "head_tilt_joint": -1.111294,
        },
        {
            "hand_palm_link": {
                "xyz": [0.140207, 0.111232, 0.809888],
                "R": [[-0.226398, 0.76809, -0.598984], [-0.973878, -0.167465, 0.153352], [0.017479, 0.618056, 0.78594]],
            },
            "head_rgbd_sensor_link": {
                "xyz": [-0.124487, -0.128376, 0.931045],
                "R": [[-0.626798, 0.69836, -0.345569], [0.779182, 0.561782, -0.277986], [-0.0, -0.443502, -0.896273]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.764097], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 30
    (
        {
            "arm_lift_joint": 0.066532,
            "arm_flex_joint": -2.074664,
            "arm_roll_joint": -1.244433,
            "wrist_flex_joint": 0.907441,
            "wrist_roll_joint": 3.068258,
            "head_pan_joint": -1.03981,
            "head_tilt_joint": -0.392114,
        },
        {
            "hand_palm_link": {
                "xyz": [0.52609, 0.190123, 0.230785],
                "R": [
                    [0.626603, -0.412529, 0.661203],
                    [-0.605183, 0.277004, 0.746339],
                    [-0.491042, -0.867807, -0.076084],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [0.033396, -0.013424, 1.014601],
                "R": [[-0.862308, -0.193511, 0.467951], [-0.506384, 0.329525, -0.796862], [-0.0, -0.924103, -0.382143]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.785266], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 40
    (
        {
            "arm_lift_joint": 0.420094,
            "arm_flex_joint": -1.652082,
            "arm_roll_joint": 1.343151,
            "wrist_flex_joint": -1.276995,
            "wrist_roll_joint": 1.541286,
            "head_pan_joint": -2.716252,
            "head_tilt_joint": -0.365853,
        },
        {
            "hand_palm_link": {
                "xyz": [0.523153, 0.211817, 0.705196],
                "R": [
                    [-0.050762, -0.961213, 0.271097],
                    [-0.23391, 0.27534, 0.932456],
                    [-0.970932, -0.016079, -0.238814],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [-0.011383, -0.029308, 1.191525],
                "R": [[-0.412631, 0.32587, -0.850614], [0.910898, 0.147617, -0.385323], [-0.0, -0.933819, -0.357746]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.962047], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
    # reference case 50
    (
        {
            "arm_lift_joint": 0.121147,
            "arm_flex_joint": -2.408425,
            "arm_roll_joint": 2.508642,
            "wrist_flex_joint": 0.949266,
            "wrist_roll_joint": -0.931542,
            "head_pan_joint": 0.648978,
            "head_tilt_joint": -0.950633,
        },
        {
            "hand_palm_link": {
                "xyz": [0.356643, 0.020664, 0.073134],
                "R": [
                    [-0.17997, -0.978838, -0.097398],
                    [-0.852565, 0.204605, -0.480904],
                    [0.490655, -0.00351, -0.871347],
                ],
            },
            "head_rgbd_sensor_link": {
                "xyz": [0.105196, 0.107415, 1.002561],
                "R": [[0.604372, -0.648343, 0.463018], [-0.796702, -0.491828, 0.351242], [-0.0, -0.581168, -0.813784]],
            },
            "torso_lift_link": {"xyz": [0.0, 0.0, 0.812574], "R": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]},
        },
    ),
]


@pytest.fixture(scope="module")
def model():
    client = p.connect(p.DIRECT)
    body = p.loadURDF(
        str(hsrb.urdf_path()), useFixedBase=True, flags=p.URDF_USE_IMPLICIT_CYLINDER, physicsClientId=client
    )
    joints, links = {}, {}
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        info = p.getJointInfo(body, j, physicsClientId=client)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    yield client, body, joints, links
    p.disconnect(physicsClientId=client)


def _pose(client, body, link):
    st = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
    return np.array(st[4]), np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)


@pytest.mark.parametrize("q, expected", FK_CASES)
def test_fk_matches_reference(model, q, expected):
    client, body, joints, links = model
    for name, value in q.items():
        p.resetJointState(body, joints[name], value, physicsClientId=client)
    p.resetJointState(body, joints["torso_lift_joint"], 0.5 * q["arm_lift_joint"], physicsClientId=client)
    for link, ref in expected.items():
        xyz, R = _pose(client, body, links[link])
        assert np.allclose(xyz, ref["xyz"], atol=1e-3), (link, xyz, ref["xyz"])
        # rotation error angle from the relative rotation's trace
        cos = (np.trace(np.array(ref["R"]).T @ R) - 1.0) / 2.0
        assert math.degrees(math.acos(min(1.0, max(-1.0, cos)))) < 0.5, link


def _finger_separation(model, angle):
    client, body, joints, links = model
    for side in ("l", "r"):
        p.resetJointState(body, joints[f"hand_{side}_proximal_joint"], angle, physicsClientId=client)
        p.resetJointState(body, joints[f"hand_{side}_distal_joint"], -angle, physicsClientId=client)
    p.resetJointState(body, joints["hand_motor_joint"], angle, physicsClientId=client)
    palm_xyz, palm_R = _pose(client, body, links["hand_palm_link"])
    tips = [palm_R.T @ (_pose(client, body, links[f"hand_{s}_finger_tip_frame"])[0] - palm_xyz) for s in ("l", "r")]
    return tips


@pytest.mark.parametrize("angle, separation", [(0.0, 0.0), (0.5, 0.072), (1.24, 0.137)])
def test_fingertip_separation_matches_the_real_hand(model, angle, separation):
    tips = _finger_separation(model, angle)
    assert abs(np.linalg.norm(tips[0] - tips[1]) - separation) < 0.0035
    assert abs(hsrb.finger_separation(angle) - separation) < 0.0035
    for tip in tips:  # tips in front of the palm, along palm +z, within the real hand's range
        assert 0.044 <= tip[2] <= 0.095
        assert abs(tip[2] - hsrb.tip_offset_along_palm_z(angle)) < 1e-6
    # fingers close along the palm's y axis
    assert abs(tips[0][1] + tips[1][1]) < 1e-6


def test_gripper_opens_to_135_mm():
    angle = hsrb.hand_motor_for_width(hm.GRIPPER_MAX_OPENING)
    assert hm.HAND_MOTOR_LIMITS[0] <= angle <= hm.HAND_MOTOR_LIMITS[1]
    assert hsrb.finger_separation(angle) == pytest.approx(0.135, abs=1e-9)


def test_model_mass_and_joint_names(model):
    client, body, joints, links = model
    total = sum(
        p.getDynamicsInfo(body, j, physicsClientId=client)[0]
        for j in range(-1, p.getNumJoints(body, physicsClientId=client))
    )
    assert 33.0 < total < 40.0  # the HSR weighs about 37 kg
    for name in (
        "odom_x_joint",
        "odom_y_joint",
        "odom_t_joint",
        "torso_lift_joint",
        "arm_lift_joint",
        "arm_flex_joint",
        "arm_roll_joint",
        "wrist_flex_joint",
        "wrist_roll_joint",
        "head_pan_joint",
        "head_tilt_joint",
        "hand_motor_joint",
        "hand_l_proximal_joint",
        "hand_r_proximal_joint",
    ):
        assert name in joints
    lo, hi = p.getJointInfo(body, joints["hand_motor_joint"], physicsClientId=client)[8:10]
    assert (lo, hi) == pytest.approx((-0.798, 1.24))
    # the base collision cylinder has the HSR's 430 mm diameter
    shapes = p.getCollisionShapeData(body, links["base_link"], physicsClientId=client)
    assert any(s[2] == p.GEOM_CYLINDER and any(abs(d - 0.215) < 1e-9 for d in s[3]) for s in shapes)
